// The follow planner against Limiters with known limits: targets that jump,
// reverse, move and stop. It never leaves its limits or the software limits,
// never becomes infeasible, lands exactly, and settles close to the time-optimal
// motion; the stream file's refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "allocation_counter.hpp"
#include "planner_test_support.hpp"
#include "twin/planner/target_follower.hpp"
#include "twin/planner/target_stream.hpp"

namespace twin::planner {
namespace {

constexpr double kDt = 0.004;

FollowerOptions wide_options(double margin = 1.0) {
  FollowerOptions o;
  o.margin = o.jerk_margin = margin;
  o.lower.fill(-3);
  o.upper.fill(3);
  return o;
}

struct FollowRun {
  Result last = Result::kWorking;
  bool infeasible = false;
  int cycles = 0, settled_at = -1;  // the first cycle from which it stays finished
  AxisState at_mark{};              // axis 0's command at the cycle `mark` of follow()
  double lowest = 1e9, highest = -1e9;  // of axis 0
  WorstRatios worst;
  JointVector final{};
};

// Steps the follower with target(t) for `cycles` cycles.
template <typename TargetAt>
FollowRun follow(limiter::Limiter& truth, const FollowerOptions& options, const JointVector& start, const JointVector& extent,
           int axes, TargetAt target_at, int cycles, int mark = 0) {
  TargetFollower planner(options);
  LimiterBounds bounds(truth);
  InputParameter in;
  in.start = start;
  in.target = extent;
  for (int i = 0; i < kAxes; ++i) in.current[i].q = start[i], in.active[i] = i < axes;
  FollowRun run;
  EXPECT_EQ(planner.begin(in, bounds), Result::kWorking);
  std::vector<JointVector> q = {start, start, start};
  OutputParameter out;
  for (int k = 0; k < cycles; ++k) {
    target_at(k * kDt, &in.target);
    run.last = planner.step(in, bounds, &out);
    run.infeasible = run.infeasible || (run.last != Result::kWorking && run.last != Result::kFinished);
    if (run.infeasible) break;
    in.current = out.next;
    if (k + 1 == mark) run.at_mark = out.next[0];
    JointVector now;
    for (int i = 0; i < kAxes; ++i) now[i] = out.next[i].q;
    q.push_back(now);
    run.worst.judge(q, kDt, truth);
    run.lowest = std::min(run.lowest, now[0]), run.highest = std::max(run.highest, now[0]);
    if (run.last != Result::kFinished) run.settled_at = -1;
    else if (run.settled_at < 0) run.settled_at = k + 1;
    ++run.cycles;
  }
  run.final = q.back();
  return run;
}

TEST(TargetFollower, KnownStopsAndTimeOptimalMotions) {
  // Braking from 1 m/s at a = 0, jerk 10, deceleration 2: v^2/2A + vA/2J = 0.35 m.
  const AxisPlanLimits l{1.0, 2.0, 2.0, 10.0};
  double duration = 0;
  EXPECT_NEAR(highest_stop(0, 1, 0, l, &duration), 0.35, 1e-12);
  EXPECT_NEAR(duration, 0.2 + 0.3 + 0.2, 1e-12);
  EXPECT_NEAR(lowest_stop(0, -1, 0, l), -0.35, 1e-12);
  EXPECT_EQ(highest_stop(0.5, -1, 0, l), 0.5);  // moving down: never higher than now
  // Rest to rest over 2 m: D/V + V/A + A/J = 2.7 s (velocity and acceleration plateaus).
  EXPECT_NEAR(time_optimal_to_rest({0, 0, 0, 0}, 2.0, l), 2.7, 2e-4);
  EXPECT_NEAR(time_optimal_to_rest({0, 0, 0, 0}, -2.0, l), 2.7, 2e-4);
}

TEST(TargetFollower, LandsExactlyNearTheTimeOptimalMotion) {
  PoseLimiter truth(2.0, 5.0, 40.0, 1.0, 0.0);
  const double bound = time_optimal_to_rest({0, 0, 0, 0}, 1.5, {2.0, 5.0, 5.0, 40.0});
  const FollowRun run = follow(truth, wide_options(), {}, JointVector{1.5}, 1, [](double, JointVector* t) { (*t)[0] = 1.5; }, 2000);
  ASSERT_FALSE(run.infeasible);
  ASSERT_GT(run.settled_at, 0);
  EXPECT_EQ(run.final[0], 1.5);
  const double t = run.settled_at * kDt;
  std::printf("[ measured ] fixed target: settled at %.3f s against the time-optimal %.3f s; worst v %.4f a %.4f j %.4f\n",
              t, bound, run.worst.v, run.worst.a, run.worst.j);
  EXPECT_GE(t, bound - kDt);
  EXPECT_LT(t, bound + 0.05);
  EXPECT_LE(run.worst.v, 1 + 1e-9);
  EXPECT_LE(run.worst.a, 1 + 1e-6);
  EXPECT_LE(run.worst.j, 1 + 1e-6);
}

TEST(TargetFollower, BrakesTowardsATargetThatReversesAndKeepsTheSoftwareLimits) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.6, 0.0);
  FollowerOptions options = wide_options();
  options.upper[0] = 1.0;
  // Past the upper software limit, then back behind the start while the axis is fast.
  auto target = [](double t, JointVector* q) { (*q)[0] = t < 0.7 ? 2.5 : -0.8; };
  const FollowRun run = follow(truth, options, {}, JointVector{2.5}, 1, target, 3000);
  ASSERT_FALSE(run.infeasible);
  EXPECT_LE(run.highest, 1.0);
  EXPECT_GT(run.highest, 0.5);
  ASSERT_GT(run.settled_at, 0);
  EXPECT_NEAR(run.final[0], -0.8, 1e-12);
  EXPECT_LE(run.worst.a, 1 + 1e-6);
  EXPECT_LE(run.worst.j, 1 + 1e-6);
}

// Seeded random targets on 1..7 axes: jumps at random times (reversals, targets
// past the software limits), moving stretches, then a last target that stays.
// Planned at 98 %: no cycle leaves the limits, none the software limits, every
// run settles exactly within the time-optimal motion from where the target
// stopped plus a little.
TEST(TargetFollower, RandomMovingTargetsUnderPoseDependentLimits) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> place(-3.5, 3.5), vel(0.5, 3), acc(1, 20), jerk_ratio(3, 30), asym(0.4, 1.0),
      gain(0, 0.4), when(0, 2), speed(-1, 1);
  std::uniform_int_distribution<int> axes(1, kAxes), jumps(1, 6);
  for (int k = 0; k < property_count(); ++k) {
    const double a = acc(rng);
    PoseLimiter truth(vel(rng), a, a * jerk_ratio(rng), asym(rng), gain(rng), 0.2);
    FollowerOptions options = wide_options(0.98);
    const int moving = axes(rng);
    std::vector<double> times(jumps(rng));
    std::vector<JointVector> targets(times.size());
    for (size_t s = 0; s < times.size(); ++s) {
      times[s] = s == 0 ? 0 : times[s - 1] + when(rng);
      for (int i = 0; i < kAxes; ++i) targets[s][i] = place(rng);
    }
    const double drift = speed(rng);
    const double stop_time = times.back() + 0.5;
    auto target = [&](double t, JointVector* q) {
      size_t s = 0;
      while (s + 1 < times.size() && times[s + 1] <= t) ++s;
      for (int i = 0; i < moving; ++i)  // the last stretch drifts, then stops
        (*q)[i] = std::clamp(targets[s][i] + (s + 1 == times.size() ? drift * std::min(t - times[s], 0.5) : 0), -3.5, 3.5);
    };
    const FollowRun run = follow(truth, options, {}, JointVector{3, 3, 3, 3, 3, 3, 3}, moving, target, 4000);
    ASSERT_FALSE(run.infeasible) << "case " << k;
    ASSERT_GT(run.settled_at, 0) << "case " << k << " never settled";
    EXPECT_GE(run.lowest, -3.0) << "case " << k;
    EXPECT_LE(run.highest, 3.0) << "case " << k;
    // Planned at 98 %: the limits change along the way faster than the two poses
    // the planner reads them at (here and its stop) can tell, by a little.
    EXPECT_LE(run.worst.v, 0.99) << "case " << k;
    EXPECT_LE(run.worst.a, 0.99) << "case " << k;
    EXPECT_LE(run.worst.j, 0.99) << "case " << k;
    JointVector last{};
    target(stop_time, &last);
    for (int i = 0; i < moving; ++i)
      EXPECT_NEAR(run.final[i], std::clamp(last[i], -3 + options.clearance, 3 - options.clearance), 1e-12) << "case " << k;
  }
}

// A sine that stops where it moves fastest: the axis brakes past it and comes
// back, as fast as the time-optimal motion from that state under the largest
// limits anywhere (a lower bound) allows, and a little more.
TEST(TargetFollower, FollowsASineAndStopsWithIt) {
  const double v = 2, a = 5, j = 40, asym = 0.8, gain = 0.2, margin = 0.975;
  PoseLimiter truth(v, a, j, asym, gain);
  auto target = [](double t, JointVector* q) { (*q)[0] = t < 4 ? 0.5 * std::sin(2 * M_PI * 0.5 * t) : 0.0; };
  const int stop_cycle = 1000;  // 4 s
  const FollowRun run = follow(truth, wide_options(margin), {}, JointVector{0.5}, 1, target, 2000, stop_cycle);
  ASSERT_FALSE(run.infeasible);
  EXPECT_GT(run.highest, 0.45);
  EXPECT_LT(run.lowest, -0.45);
  ASSERT_GT(run.settled_at, 0);
  EXPECT_EQ(run.final[0], 0.0);
  const double top = margin * (1 + gain);
  const double bound = time_optimal_to_rest(run.at_mark, 0.0, {margin * v, top * a, top * a * asym, top * j});
  const double settle = (run.settled_at - stop_cycle) * kDt;
  std::printf("[ measured ] sine stopped at %.3f rad/s: settled %.3f s after, the time-optimal bound %.3f s\n",
              run.at_mark.v, settle, bound);
  EXPECT_GE(settle, bound - kDt);
  EXPECT_LT(settle, 1.25 * bound + 0.02);
}

// A target moving at constant speed is landed on where it will be, at its
// speed: once caught up, the axis moves with it, without the lag of stopping on
// each cycle's target.
TEST(TargetFollower, TracksARampWithoutLagOnceCaughtUp) {
  PoseLimiter truth(2.0, 5.0, 40.0, 1.0, 0.0);
  TargetFollower planner(wide_options(0.975));
  LimiterBounds bounds(truth);
  InputParameter in;
  in.active[0] = true;
  in.target[0] = 1.0;
  ASSERT_EQ(planner.begin(in, bounds), Result::kWorking);
  OutputParameter out;
  double worst_late = 0;
  for (int k = 0; k < 750; ++k) {  // 3 s at 0.3 rad/s
    in.target[0] = 0.3 * (k + 1) * kDt;
    ASSERT_EQ(planner.step(in, bounds, &out), Result::kWorking);
    in.current = out.next;
    if (k >= 500) worst_late = std::max(worst_late, std::abs(out.next[0].q - in.target[0]));
  }
  std::printf("[ measured ] ramp at 0.3 rad/s: largest error after 2 s %.2e rad\n", worst_late);
  EXPECT_LT(worst_late, 1e-6);
}

TEST(TargetFollower, StepsAllocateNothingOnceBegun) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.7, 0.3);
  LimiterBounds bounds(truth);
  TargetFollower planner(wide_options(0.975));
  InputParameter in;
  in.active = {true, true, false, false, false, false, false};
  in.target = {1.2, -0.7};
  ASSERT_EQ(planner.begin(in, bounds), Result::kWorking);
  OutputParameter out;
  long allocations;
  int finished = 0;
  {
    twin::testing::CountAllocations counting;
    for (int k = 0; k < 3000; ++k) {
      in.target[0] = k < 300 ? 1.2 : -0.4 + 0.1 * std::sin(k * 0.01);
      finished += planner.step(in, bounds, &out) == Result::kFinished;
      in.current = out.next;
    }
    allocations = counting.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(planner.landing_cycles(), 0);
  EXPECT_GT(planner.search_cycles(), 0);
}

TEST(TargetFollower, RefusesBadOptions) {
  FollowerOptions o = wide_options();
  o.upper[2] = o.lower[2];
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_EQ(why, "lower, upper: expected lower < upper on every axis");
  EXPECT_THROW(TargetFollower{o}, std::invalid_argument);
}

JointVector limits(double value) {
  JointVector q;
  q.fill(value);
  return q;
}

TEST(TargetStream, InterpolatesJumpsAndHolds) {
  const TargetStream s = parse_target_stream("# a stream\r\nt, A1 ,E1\n0,10,100\n\n1,20,100\n1,-30,200\n2,-30,300\n", "s.csv",
                                             limits(-10), limits(10));
  ASSERT_EQ(s.axes, (std::vector<int>{0, 6}));
  JointVector q{};
  q[3] = 7;
  s.at(0.5, &q);
  EXPECT_NEAR(core::to_kuka(0, q[0]), 15, 1e-12);
  EXPECT_NEAR(core::to_kuka(6, q[6]), 100, 1e-12);
  EXPECT_EQ(q[3], 7);  // not a column: left alone
  s.at(1.0, &q);
  EXPECT_NEAR(core::to_kuka(0, q[0]), -30, 1e-12);  // the jump
  s.at(1.5, &q);
  EXPECT_NEAR(core::to_kuka(6, q[6]), 250, 1e-12);
  s.at(9.0, &q);
  EXPECT_NEAR(core::to_kuka(6, q[6]), 300, 1e-12);
  EXPECT_EQ(s.end_time(), 2.0);
  EXPECT_NEAR(core::to_kuka(0, s.farthest_from({})[0]), -30, 1e-12);
}

TEST(TargetStream, RefusesBadFilesNamingTheLine) {
  const JointVector lo = limits(-1), hi = limits(1);  // about -57 .. 57 deg
  const std::pair<const char*, const char*> cases[] = {
      {"", "s.csv: no header t,<axis>,... (the file is empty)"},
      {"time,A1\n0,1\n", "s.csv line 1: expected the header t,<axis>,... (e.g. t,A1,A3), got \"time,A1\""},
      {"t\n0\n", "s.csv line 1: the header names no axis after t"},
      {"t,A7\n", "s.csv line 1: unknown axis \"A7\" (expected A1..A6 or E1)"},
      {"t,A1,A1\n", "s.csv line 1: axis A1 twice"},
      {"t,A1\n", "s.csv: the header is not followed by any row"},
      {"t,A1\n0,1,2\n", "s.csv line 2: expected 2 fields, got 3"},
      {"t,A1\n0.5,1\n", "s.csv line 2, t: the first row must be at t = 0, got 0.5"},
      {"t,A1\n0,1\n2,1\n1,1\n", "s.csv line 4, t: 1 s is before the row above (2 s)"},
      {"t,A1\n0,nan\n", "s.csv line 2, A1: expected a finite number, got \"nan\""},
      {"t,A1\n0,1e308x\n", "s.csv line 2, A1: expected a finite number, got \"1e308x\""},
      {"t,A1\n0,x\n", "s.csv line 2, A1: expected a finite number, got \"x\""},
      {"t,A1\n0,60\n", "s.csv line 2, A1: 60 deg is outside the software limits -57.2958 .. 57.2958 deg"},
  };
  for (const auto& [text, message] : cases) {
    try {
      parse_target_stream(text, "s.csv", lo, hi);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()), message);
    }
  }
}

}  // namespace
}  // namespace twin::planner
