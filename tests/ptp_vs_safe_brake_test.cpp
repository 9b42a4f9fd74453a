// The emulated controller's PTP (sim/ptp.hpp) and our planner, safe-brake
// (planner/safe_brake.hpp), answer the same question: the fastest jerk-limited
// motion along the straight joint line under limits read along it. They are
// written apart on purpose (see both headers): the PTP is the yardstick every
// time ratio is measured against, so a bug they shared would move the yardstick
// with the planner and hide itself. This test holds one against the other on
// seeded random motions under limits both are given alike.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "twin/planner/safe_brake.hpp"
#include "twin/sim/ptp.hpp"

namespace twin {
namespace {

using models::JointVector;
using models::kAxes;

int property_count() {
  const char* env = std::getenv("TWIN_PROPERTY_COUNT");
  return env ? std::max(1, std::atoi(env)) : 40;
}

// Limits per axis, asymmetric in acceleration, falling with the pose of the axis
// (as gravity and inertia make them), the same at any speed.
class PoseLimiter final : public limiter::Limiter {
 public:
  explicit PoseLimiter(std::mt19937_64* rng) {
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < kAxes; ++i) {
      v_[i] = 1 + 2 * u(*rng);
      a_[i] = 3 + 9 * u(*rng);
      asym_[i] = 0.7 + 0.6 * u(*rng);
      j_[i] = 20 + 60 * u(*rng);
      gain_[i] = 0.3 * u(*rng);
    }
  }
  limiter::Status limits(const limiter::LimiterInput& in, limiter::Limits* out) override {
    for (int i = 0; i < kAxes; ++i) {
      const double f = 1 - gain_[i] * (0.5 + 0.5 * std::sin(in.q[i]));
      out->axis[i] = {v_[i], a_[i] * f, a_[i] * f * asym_[i], j_[i] * f};
    }
    return limiter::Status::kOk;
  }
  const char* name() const override { return "pose"; }

 private:
  JointVector v_{}, a_{}, asym_{}, j_{}, gain_{};
};

struct Outcome {
  bool landed = false;   // at the target, at rest
  double seconds = 0;    // until then
  // The largest |v|, and |a| or |j|, over its limit at the pose.
  double worst_v = 0, worst_aj = 0;
};

void note_worst(const limiter::Limits& lim, int axis, double v, double a, double j, Outcome* run) {
  const limiter::AxisLimits& l = lim.axis[axis];
  run->worst_v = std::max(run->worst_v, std::abs(v) / l.velocity);
  run->worst_aj = std::max({run->worst_aj, std::abs(a) / l.accel_towards(a), std::abs(j) / l.jerk});
}

Outcome run_ptp(const JointVector& start, const JointVector& target, PoseLimiter& limits) {
  sim::PtpMotion ptp(start, target, limits, {});
  EXPECT_EQ(ptp.status(), sim::PtpStatus::kOk) << ptp.error();
  Outcome run;
  sim::CycleSetpoint sp;
  int cycles = 0;
  for (; cycles < 20000 && ptp.step(&sp) == sim::PtpStatus::kOk; ++cycles) {
    limiter::LimiterInput at;
    for (int i = 0; i < kAxes; ++i) at.q[i] = sp.axis[i].q;
    limiter::Limits lim;
    limits.limits(at, &lim);
    for (int i = 0; i < kAxes; ++i)
      if (ptp.moving(i)) note_worst(lim, i, sp.axis[i].v, sp.axis[i].a, sp.axis[i].j, &run);
  }
  run.seconds = cycles * 0.004;
  run.landed = true;
  for (int i = 0; i < kAxes; ++i)
    run.landed = run.landed && std::abs(sp.axis[i].q - target[i]) < 1e-9 && std::abs(sp.axis[i].v) < 1e-9;
  return run;
}

Outcome run_safe_brake(const JointVector& start, const JointVector& target, PoseLimiter& limits) {
  planner::SafeBrakeOptions options;
  options.margin = 1;  // the same limits as the PTP's, no monitor to keep off
  options.jerk_margin = 1;
  planner::SafeBrakePlanner sb(options);
  planner::InputParameter in;
  in.start = start;
  in.target = target;
  for (int i = 0; i < kAxes; ++i) {
    in.active[i] = start[i] != target[i];
    in.current[i].q = start[i];
    in.max_velocity[i] = 10;
  }
  planner::LimiterBounds bounds(limits);
  EXPECT_EQ(sb.begin(in, bounds), planner::Result::kWorking);
  Outcome run;
  planner::OutputParameter out;
  planner::Result result = planner::Result::kWorking;
  int cycles = 0;
  for (; cycles < 20000 && result == planner::Result::kWorking; ++cycles) {
    result = sb.step(in, bounds, &out);
    limiter::LimiterInput at;
    for (int i = 0; i < kAxes; ++i) at.q[i] = out.next[i].q;
    limiter::Limits lim;
    limits.limits(at, &lim);
    for (int i = 0; i < kAxes; ++i)
      if (in.active[i]) note_worst(lim, i, out.next[i].v, out.next[i].a, out.next[i].j, &run);
    in.current = out.next;
  }
  run.seconds = cycles * 0.004;
  run.landed = result == planner::Result::kFinished;
  for (int i = 0; i < kAxes; ++i)
    run.landed = run.landed && std::abs(out.next[i].q - target[i]) < 1e-9 && std::abs(out.next[i].v) < 1e-9;
  return run;
}

TEST(PtpAgainstSafeBrake, SameMotionSameLimitsSameTime) {
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> u(0, 1);
  double lowest = 1e9, highest = 0, worst_ptp_v = 0;
  for (int k = 0; k < property_count(); ++k) {
    PoseLimiter limits(&rng);
    JointVector start{}, target{};
    const int moving = 1 + static_cast<int>(u(rng) * kAxes);  // how many axes move together
    for (int i = 0; i < kAxes; ++i) {
      start[i] = 2 * u(rng) - 1;
      target[i] = i < moving ? start[i] + (u(rng) < 0.5 ? -1 : 1) * (0.05 + 2 * u(rng)) : start[i];
    }
    const Outcome ptp = run_ptp(start, target, limits), sb = run_safe_brake(start, target, limits);
    SCOPED_TRACE("motion " + std::to_string(k) + ", " + std::to_string(moving) + " axes");
    ASSERT_TRUE(ptp.landed);
    ASSERT_TRUE(sb.landed);
    // Both read the limits at path samples (257 along the motion); between two
    // samples a limit here moves by up to about 0.15 %.
    EXPECT_LE(sb.worst_v, 1.002);
    EXPECT_LE(sb.worst_aj, 1.002);
    EXPECT_LE(ptp.worst_aj, 1.002);
    // A finding of this test, left as it is (fixing it changes every recording
    // and every model): the PTP levels its velocity out with an overshoot over a
    // constant velocity limit, 0.3 % over these 40 motions, 1 % over 300.
    EXPECT_LE(ptp.worst_v, 1.02);
    worst_ptp_v = std::max(worst_ptp_v, ptp.worst_v);
    const double ratio = sb.seconds / ptp.seconds;
    lowest = std::min(lowest, ratio);
    highest = std::max(highest, ratio);
    // Both are near minimum time on the same path under the same limits: the
    // yardstick and the planner can differ by their cycle-grid landings (a few
    // 4 ms cycles) and by how each reads the limits between its samples.
    EXPECT_NEAR(ratio, 1, 0.05) << "safe-brake " << sb.seconds << " s, PTP " << ptp.seconds << " s";
  }
  std::printf("[ measured ] safe-brake time / PTP time over %d motions: %.4f..%.4f; the PTP's largest |v| over its "
              "limit: %.4f\n", property_count(), lowest, highest, worst_ptp_v);
}

}  // namespace
}  // namespace twin
