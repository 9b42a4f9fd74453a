// The PTP generator on its own, against Limiters whose answers we know.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>

#include "twin/sim/ptp.hpp"

namespace twin::sim {
namespace {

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

struct Profile {
  std::vector<CycleSetpoint> cycles;
  CycleSetpoint final;
};

Profile run(PtpMotion& motion) {
  Profile p;
  CycleSetpoint sp;
  PtpStatus st;
  while ((st = motion.step(&sp)) == PtpStatus::kOk) {
    p.cycles.push_back(sp);
    if (p.cycles.size() > 100000) break;
  }
  EXPECT_EQ(st, PtpStatus::kFinished);
  p.final = sp;
  return p;
}

int property_count() {
  const char* env = std::getenv("TWIN_PROPERTY_COUNT");
  return env ? std::atoi(env) : 60;
}

// Checks the four properties every PTP must have, for one random case.
void check_properties(const JointVector& start, const JointVector& target, limiter::Limiter& lim,
                      double speed, int* cycles_checked) {
  PtpOptions options;
  options.speed = speed;
  PtpMotion motion(start, target, lim, options);
  ASSERT_EQ(motion.status(), PtpStatus::kOk) << motion.error();
  const Profile p = run(motion);
  ASSERT_FALSE(p.cycles.empty());
  const double dt = options.cycle;
  // 1. Lands exactly on the target, at rest.
  for (int i = 0; i < kAxes; ++i) {
    const AxisSetpoint end = p.cycles.back().at(i, dt);
    EXPECT_NEAR(end.q, target[i], 1e-9);
    EXPECT_NEAR(end.v, 0, 1e-9);
    EXPECT_NEAR(end.a, 0, 1e-7);
    EXPECT_EQ(p.final.axis[i].q, target[i]);
  }
  // Each cycle: its state, limits at that state (from the Limiter itself).
  const size_t n = p.cycles.size();
  const double tol = 1e-6;
  for (size_t k = 0; k < n; ++k) {
    const CycleSetpoint& c = p.cycles[k];
    limiter::LimiterInput in;
    for (int i = 0; i < kAxes; ++i) in.q[i] = c.axis[i].q;
    limiter::Limits l;
    lim.limits(in, &l);
    double best = 0;
    std::string detail;
    for (int i = 0; i < kAxes; ++i) {
      if (!motion.moving(i)) {
        EXPECT_EQ(c.axis[i].v, 0);
        continue;
      }
      const limiter::AxisLimits& a = l.axis[i];
      // Every piece of the cycle: its jerk, and the state at its start and end.
      for (int k2 = 0; k2 <= c.pieces; ++k2) {
        const AxisSetpoint s = c.at(i, k2 * c.piece_duration);
        const double acc_lim = a.accel_towards(s.a) * speed;
        const double jerk = k2 < c.pieces ? c.jerk[k2][i] : 0.0;
        // 2. Never exceeds its own limits (with the interpolation of the limit table).
        EXPECT_LE(std::abs(s.v), a.velocity * speed * (1 + 1e-3) + tol) << "cycle " << k << " axis " << i;
        EXPECT_LE(std::abs(s.a), acc_lim * (1 + 5e-3) + tol) << "cycle " << k << " axis " << i;
        EXPECT_LE(std::abs(jerk), a.jerk * speed * (1 + 1e-3) + tol) << "cycle " << k << " axis " << i;
        best = std::max({best, std::abs(s.v) / (a.velocity * speed), std::abs(s.a) / acc_lim,
                         std::abs(jerk) / (a.jerk * speed)});
      }
      char buf[160];
      std::snprintf(buf, sizeof buf, " [axis %d v %.3f a %.3f j %.3f]", i, c.axis[i].v / (a.velocity * speed),
                    c.axis[i].a / a.accel_towards(c.axis[i].a) / speed, c.axis[i].j / (a.jerk * speed));
      detail += buf;
    }
    // 3. Rides a limit: within 2 % of one, except in the final landing cycles.
    if (k + 3 < n) {
      EXPECT_GE(best, 0.98) << "cycle " << k << " of " << n << detail;
      ++*cycles_checked;
    }
  }
  // 4. Synchronized: every moving axis is a fixed fraction of its travel.
  for (const CycleSetpoint& c : p.cycles) {
    double s_ref = -1;
    for (int i = 0; i < kAxes; ++i) {
      if (!motion.moving(i)) continue;
      const double s = (c.axis[i].q - start[i]) / (target[i] - start[i]);
      if (s_ref < 0) s_ref = s;
      EXPECT_NEAR(s, s_ref, 1e-9);
    }
  }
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
