// The PTP generator on its own, against Limiters whose answers we know.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>

#include "ptp_properties.hpp"
#include "twin/sim/ptp.hpp"

namespace twin::sim {
namespace {

using testing::check_properties;
using testing::Profile;
using testing::run;

// Limits that vary with the pose the way gravity makes them vary: the acceleration
// limit of each axis in each direction depends on the positions, smoothly.
class SyntheticLimiter : public limiter::Limiter {
 public:
  explicit SyntheticLimiter(const limiter::AxisLimits& constant) : variation_(0) { base_.fill(constant); }
  SyntheticLimiter(double variation, std::uint64_t seed) : variation_(variation) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.5, 1.5);
    for (int i = 0; i < kAxes; ++i) {
      base_[i] = {u(rng) * 2.0, u(rng) * 8.0, u(rng) * 8.0, u(rng) * 50.0};
      phase_[i] = u(rng) * 3;
    }
  }
  limiter::Status limits(const limiter::LimiterInput& in, limiter::Limits* out) override {
    for (int i = 0; i < kAxes; ++i) {
      double sum = 0;
      for (int k = 0; k < kAxes; ++k) sum += in.q[k];
      const double g = variation_ * std::sin(sum + phase_[i]);
      out->axis[i] = base_[i];
      out->axis[i].accel_pos *= 1 + g;
      out->axis[i].accel_neg *= 1 - g;
    }
    return limiter::Status::kOk;
  }
  const char* name() const override { return "synthetic"; }

 private:
  double variation_;
  std::array<limiter::AxisLimits, kAxes> base_{};
  std::array<double, kAxes> phase_{};
};

int property_count() {
  const char* env = std::getenv("TWIN_PROPERTY_COUNT");
  return env ? std::atoi(env) : 60;
}

TEST(Ptp, RandomMotionsKeepEveryProperty) {
  std::mt19937_64 rng(20231);
  std::uniform_real_distribution<double> pos(-3, 3), var(0, 0.3), speed(0.2, 1.0);
  int checked = 0;
  const int count = property_count();
  for (int c = 0; c < count; ++c) {
    SyntheticLimiter lim(var(rng), rng());
    JointVector start{}, target{};
    const int moving = 1 + static_cast<int>(rng() % kAxes);
    for (int i = 0; i < kAxes; ++i) {
      start[i] = pos(rng);
      target[i] = (i < moving) ? pos(rng) : start[i];
    }
    const double sp = (c % 3 == 0) ? speed(rng) : 1.0;
    SCOPED_TRACE("case " + std::to_string(c));
    check_properties(start, target, lim, sp, &checked);
    if (HasFailure()) break;
  }
  std::printf("[ measured ] %d random PTPs, %d cycles checked against the 2 %% rule\n", count, checked);
}

TEST(Ptp, ConstantLimitsMatchTheClosedFormMinimumTime) {
  // Rest-to-rest with constant V, A, J long enough to cruise: T = D/V + V/A + A/J.
  const limiter::AxisLimits a{2.0, 8.0, 8.0, 50.0};
  SyntheticLimiter lim(a);
  const double distance = 3.0 * (a.velocity * (a.velocity / a.accel_pos + a.accel_pos / a.jerk));
  JointVector start{}, target{};
  target[0] = distance;
  PtpMotion motion(start, target, lim, {});
  const Profile p = run(motion);
  const double t = p.cycles.size() * 0.004;
  const double expected = distance / a.velocity + a.velocity / a.accel_pos + a.accel_pos / a.jerk;
  std::printf("[ measured ] duration %.4f s, closed-form minimum %.4f s\n", t, expected);
  EXPECT_GE(t, expected - 1e-9);
  EXPECT_LE(t, expected + 2.5 * 0.004);
}

TEST(Ptp, TinyAndZeroMotions) {
  SyntheticLimiter lim(0.1, 3);
  JointVector start{}, target{};
  PtpMotion none(start, target, lim, {});
  CycleSetpoint sp;
  EXPECT_EQ(none.step(&sp), PtpStatus::kFinished);
  target[2] = 1e-4;
  PtpMotion tiny(start, target, lim, {});
  const Profile p = run(tiny);
  EXPECT_LE(p.cycles.size(), 12u);
  EXPECT_EQ(p.final.axis[2].q, 1e-4);
}

TEST(Ptp, RejectsBadOptions) {
  SyntheticLimiter lim(0.1, 3);
  PtpOptions o;
  o.speed = 1.5;
  PtpMotion m({}, {}, lim, o);
  EXPECT_EQ(m.status(), PtpStatus::kInvalidRequest);
  EXPECT_NE(m.error().find("speed"), std::string::npos);
}

}  // namespace
}  // namespace twin::sim
