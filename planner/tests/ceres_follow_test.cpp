// ceres-horizon after a moving target, against Limiters with known limits and
// beside follow on the same targets: it tracks a ramp, follows a step that
// reverses, settles exactly, stays within its limits, counts its fallbacks to
// follow, is smoother than follow on a sine, and allocates nothing on a step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "allocation_counter.hpp"
#include "planner_test_support.hpp"
#include "twin/planner/ceres_follow.hpp"

namespace twin::planner {
namespace {

constexpr double kDt = 0.004;
using TargetAt = std::function<double(double)>;  // axis 0's target at t

FollowerOptions follow_options(double margin) {
  FollowerOptions o;
  o.margin = o.jerk_margin = margin;
  o.lower.fill(-3);
  o.upper.fill(3);
  return o;
}

CeresFollowOptions horizon_options(double margin) {
  CeresFollowOptions o;
  o.follow = follow_options(margin);
  return o;
}

struct Tracked {
  bool failed = false;
  int cycles = 0, settled_at = -1;  // the first cycle from which it stays finished
  WorstRatios worst;
  double final = 0, error_rms = 0, error_late = 0, jerk_rms = 0;  // axis 0; late: over the last third
};

// `cycles` cycles of `planner` on axis 0 after target(t); the error is against
// the target of the same cycle until `stop` s, the jerk the commands' third differences.
Tracked drive_after(Planner& planner, limiter::Limiter& truth, double extent, const TargetAt& target, int cycles,
                double stop) {
  LimiterBounds bounds(truth);
  InputParameter in;
  in.active[0] = true;
  in.target[0] = extent;
  Tracked run;
  EXPECT_EQ(planner.begin(in, bounds), Result::kWorking);
  std::vector<JointVector> q = {{}, {}, {}};
  OutputParameter out;
  double squares = 0, jerks = 0;
  int moving = 0;
  for (int k = 0; k < cycles; ++k) {
    const double t = (k + 1) * kDt;
    in.target[0] = target(t);
    const Result r = planner.step(in, bounds, &out);
    if (r != Result::kWorking && r != Result::kFinished) return run.failed = true, run;
    in.current = out.next;
    q.push_back({out.next[0].q});
    run.worst.judge(q, kDt, truth);
    const size_t n = q.size();
    const double j = (q[n - 1][0] - 3 * q[n - 2][0] + 3 * q[n - 3][0] - q[n - 4][0]) / (kDt * kDt * kDt);
    jerks += j * j;
    const double e = std::abs(out.next[0].q - in.target[0]);
    if (t <= stop) squares += e * e, ++moving;
    if (t <= stop && k >= 2 * cycles / 3) run.error_late = std::max(run.error_late, e);
    run.settled_at = r != Result::kFinished ? -1 : run.settled_at < 0 ? k + 1 : run.settled_at;
    ++run.cycles;
  }
  run.final = q.back()[0];
  run.error_rms = std::sqrt(squares / std::max(1, moving));
  run.jerk_rms = std::sqrt(jerks / std::max(1, run.cycles));
  return run;
}

// The same target after ceres-horizon and after follow, at 97.5 % of the limits.
struct Compared {
  Tracked horizon, follow;
  long fallbacks = 0;
};
Compared against_follow(limiter::Limiter& truth, double extent, const TargetAt& target, int cycles, double stop) {
  Compared c;
  CeresFollowPlanner planner(horizon_options(0.975));
  c.horizon = drive_after(planner, truth, extent, target, cycles, stop);
  c.fallbacks = planner.fallbacks();
  TargetFollower follow(follow_options(0.975));
  c.follow = drive_after(follow, truth, extent, target, cycles, stop);
  return c;
}

void expect_within(const Tracked& run, double limit) {
  EXPECT_LE(run.worst.v, limit);
  EXPECT_LE(run.worst.a, limit);
  EXPECT_LE(run.worst.j, limit);
}

TEST(CeresFollow, TracksARampWithinTheLimits) {
  PoseLimiter truth(2.0, 5.0, 40.0, 1.0, 0.0);
  CeresFollowPlanner planner(horizon_options(0.975));
  const auto ramp = [](double t) { return 0.3 * t; };
  const Tracked run = drive_after(planner, truth, 1.0, ramp, 750, 10);  // 3 s at 0.3 rad/s
  ASSERT_FALSE(run.failed);
  std::printf("[ measured ] ramp at 0.3 rad/s: error after 2 s %.2e rad, rms %.2e; %ld of %d cycles fell back, "
              "%ld solves; worst v %.4f a %.4f j %.4f\n",
              run.error_late, run.error_rms, planner.fallbacks(), run.cycles, planner.solves(), run.worst.v,
              run.worst.a, run.worst.j);
  EXPECT_LT(run.error_late, 1e-4);
  expect_within(run, 0.975 + 1e-6);
  EXPECT_LT(planner.fallbacks(), run.cycles / 100 + 1);
  EXPECT_GT(planner.solves(), run.cycles / 2);
}

// The target jumps ahead, then, while the axis is fast, behind the start: the
// axis brakes, turns, comes back and settles on it exactly, as follow does.
TEST(CeresFollow, FollowsAReversingStepAndSettles) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.6, 0.2);
  const Compared c = against_follow(truth, 1.5, [](double t) { return t < 0.7 ? 1.5 : -0.8; }, 1500, 0.7);
  const Tracked &run = c.horizon, &reference = c.follow;
  ASSERT_FALSE(run.failed);
  ASSERT_GT(run.settled_at, 0);
  EXPECT_EQ(run.final, -0.8);
  std::printf("[ measured ] reversing step: settled at %.3f s (follow %.3f s), jerk rms %.1f (follow %.1f), %ld of %d "
              "cycles fell back; worst v %.4f a %.4f j %.4f\n",
              run.settled_at * kDt, reference.settled_at * kDt, run.jerk_rms, reference.jerk_rms, c.fallbacks,
              run.cycles, run.worst.v, run.worst.a, run.worst.j);
  expect_within(run, 0.975 * 1.01);
  EXPECT_LT(run.settled_at, reference.settled_at * 1.1);
  EXPECT_LT(c.fallbacks, run.cycles / 100 + 1);
}

// What the objective adds: on a sine follow catches up as hard as it may every
// cycle; the horizon is smoother, at a tracking error of the same order. A sine
// of 0.2 Hz, as the shipped stream's: its horizon (384 ms) takes the target to
// keep its speed, which at 0.5 Hz (a fifth of a period ahead) it does not, and
// 0.5 rad at 0.5 Hz asked 4.9 of the 4 rad/s^2 the axis has: no planner tracks that.
TEST(CeresFollow, SmootherThanFollowOnASine) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.8, 0.2);
  const auto sine = [](double t) { return t < 5 ? 0.5 * std::sin(2 * M_PI * 0.2 * t) : 0.0; };
  const Compared c = against_follow(truth, 0.5, sine, 1750, 5);
  const Tracked &run = c.horizon, &reference = c.follow;
  ASSERT_FALSE(run.failed);
  ASSERT_GT(run.settled_at, 0);
  EXPECT_EQ(run.final, 0.0);
  std::printf("[ measured ] sine: jerk rms %.2f (follow %.2f), error rms %.2e (follow %.2e), settled at %.3f s "
              "(follow %.3f s), %ld of %d cycles fell back\n",
              run.jerk_rms, reference.jerk_rms, run.error_rms, reference.error_rms, run.settled_at * kDt,
              reference.settled_at * kDt, c.fallbacks, run.cycles);
  EXPECT_LT(run.jerk_rms, reference.jerk_rms);
  EXPECT_LT(run.error_rms, 2 * reference.error_rms + 1e-3);
  EXPECT_LT(run.settled_at, reference.settled_at + 50);
  expect_within(run, 0.975 * 1.01);
  EXPECT_LT(c.fallbacks, run.cycles / 100 + 1);
}

// Without its penalties the problem chases a target that sets off fast with no
// regard for the limits: its proposals stop being viable, follow's jerk is taken
// and counted, and the run still keeps the limits and settles once it stops.
TEST(CeresFollow, AProblemBlindToTheLimitsFallsBackAndIsCounted) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.7, 0.0);
  CeresFollowOptions options = horizon_options(1.0);
  options.penalty_weight = 0;
  options.jerk_weight = 0;
  options.constraint_margin = 0;
  CeresFollowPlanner planner(options);
  const auto ramp = [](double t) { return std::min(1.5, 1.5 * t); };
  const Tracked run = drive_after(planner, truth, 1.5, ramp, 1500, 0);
  ASSERT_FALSE(run.failed);
  ASSERT_GT(run.settled_at, 0);
  EXPECT_EQ(run.final, 1.5);
  EXPECT_GT(planner.fallbacks(), 0);
  expect_within(run, 1 + 1e-6);
  std::printf("[ measured ] penalties off: %ld of %d cycles fell back\n", planner.fallbacks(), run.cycles);
}

// A step allocates nothing, with a solve (TinySolver on fixed-size matrices) or
// without one (every axis on follow).
TEST(CeresFollow, StepsAllocateNothingOfOursOnceBegun) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.7, 0.3);
  LimiterBounds bounds(truth);
  CeresFollowPlanner planner(horizon_options(0.975));
  InputParameter in = two_axis_motion();
  ASSERT_EQ(planner.begin(in, bounds), Result::kWorking);
  OutputParameter out;
  long without_solve = 0, least = 1L << 40, most = 0, total = 0;
  int quiet_cycles = 0;
  for (int k = 0; k < 1500; ++k) {
    in.target[0] = k < 300 ? 1.2 : k < 900 ? -0.4 + 0.1 * std::sin(k * 0.01) : -0.4 + 0.1 * std::sin(9.0);
    const long solves = planner.solves();
    long allocations;
    {
      twin::testing::CountAllocations counting;
      const Result r = planner.step(in, bounds, &out);
      allocations = counting.count();
      ASSERT_TRUE(r == Result::kWorking || r == Result::kFinished);
    }
    in.current = out.next;
    if (planner.solves() == solves) without_solve += allocations, ++quiet_cycles;
    else least = std::min(least, allocations), most = std::max(most, allocations), total += allocations;
  }
  EXPECT_GT(quiet_cycles, 0);
  EXPECT_EQ(without_solve, 0);
  std::printf("[ measured ] %ld..%ld allocations a cycle with a solve (%ld solves); %d cycles without one\n", least, most,
              planner.solves(), quiet_cycles);
  EXPECT_GT(planner.solves(), 0);
  EXPECT_EQ(total, 0);
}

TEST(CeresFollow, OptionsSayWhatIsWrong) {
  CeresFollowOptions o = horizon_options(0.975);
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.horizon = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("horizon"), std::string::npos);
  o = horizon_options(0.975);
  o.follow.margin = 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("follow: margin"), std::string::npos);
  EXPECT_THROW(CeresFollowPlanner{o}, std::invalid_argument);
}

}  // namespace
}  // namespace twin::planner
