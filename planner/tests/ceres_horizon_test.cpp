// ceres-horizon against Limiters with known limits: it lands exactly at rest,
// never leaves its limits on seeded random motions, counts its fallbacks to
// safe-brake, and allocates nothing of its own on a step (what Ceres allocates in
// a solve is measured and printed).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "allocation_counter.hpp"
#include "planner_test_support.hpp"
#include "twin/planner/ceres_horizon.hpp"

namespace twin::planner {
namespace {

CeresHorizonOptions at_full_limits() {
  CeresHorizonOptions o;
  o.safe_brake.margin = 1.0;
  o.safe_brake.jerk_margin = 1.0;
  return o;
}

TEST(CeresHorizon, LandsExactlyWithinConstantLimitsAsFastAsSafeBrake) {
  PoseLimiter truth(2.0, 5.0, 40.0, 1.0, 0.0);
  JointVector start{}, target{};
  target[0] = 1.5;
  CeresHorizonPlanner planner(at_full_limits());
  const Outcome o = drive(planner, start, target, truth);
  SafeBrakePlanner reference(at_full_limits().safe_brake);
  const Outcome sb = drive(reference, start, target, truth);
  ASSERT_EQ(o.result, Result::kFinished);
  EXPECT_LT(o.final_error, 1e-9);
  std::printf("[ measured ] constant limits: %d cycles (safe-brake %d), jerk rms %.2f (safe-brake %.2f), %ld of %ld "
              "solves fell back, %.1f iterations a solve; worst v %.4f a %.4f j %.4f\n",
              o.cycles, sb.cycles, o.jerk_rms, sb.jerk_rms, planner.fallbacks(), planner.solves(),
              static_cast<double>(planner.iterations()) / std::max(1L, planner.solves()), o.worst_v, o.worst_a,
              o.worst_j);
  EXPECT_LE(o.cycles, sb.cycles * 1.02);
  EXPECT_LT(o.jerk_rms, sb.jerk_rms);
  EXPECT_LE(o.worst_v, 1 + 1e-6);
  EXPECT_LE(o.worst_a, 1 + 1e-3);
  EXPECT_LE(o.worst_j, 1 + 1e-3);
  EXPECT_LT(planner.fallbacks(), planner.solves() / 100 + 1);
}

// Seeded random motions of 1..7 axes, asymmetric limits that change with the
// pose and fall with speed, planned at 98 %: each lands and stays within them.
TEST(CeresHorizon, RandomMotionsNeverExceedTheLimits) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> dist(-2.5, 2.5), vel(0.5, 3), acc(1, 20), jerk_ratio(3, 30),
      asym(0.4, 1.0), gain(0, 0.4), loss(0, 0.4);
  std::uniform_int_distribution<int> axes(1, kAxes);
  const int n = std::max(1, property_count() / 4);
  long fallbacks = 0, solves = 0;
  for (int k = 0; k < n; ++k) {
    const double a = acc(rng);
    PoseLimiter truth(vel(rng), a, a * jerk_ratio(rng), asym(rng), gain(rng), loss(rng));
    JointVector start{}, target{};
    const int moving = axes(rng);
    for (int i = 0; i < moving; ++i) start[i] = dist(rng), target[i] = dist(rng);
    CeresHorizonOptions options;
    options.safe_brake.margin = 0.98;
    options.safe_brake.jerk_margin = 0.98;
    CeresHorizonPlanner planner(options);
    const Outcome o = drive(planner, start, target, truth);
    EXPECT_EQ(o.result, Result::kFinished) << "motion " << k;
    EXPECT_LT(o.final_error, 1e-9) << "motion " << k;
    EXPECT_LE(o.worst_v, 0.98 + 1e-6) << "motion " << k;
    EXPECT_LE(o.worst_a, 0.99) << "motion " << k;
    EXPECT_LE(o.worst_j, 0.99) << "motion " << k;
    fallbacks += planner.fallbacks(), solves += planner.solves();
  }
  std::printf("[ measured ] %d random motions: %ld of %ld solves fell back\n", n, fallbacks, solves);
}

// Without its penalties the problem drives at the target with no regard for
// braking: the proposals stop being viable, safe-brake's jerk is taken and
// counted, and the motion still lands within the limits.
TEST(CeresHorizon, AProblemBlindToTheLimitsFallsBackAndIsCounted) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.7, 0.2);
  JointVector start{}, target{};
  target[0] = 1.5;
  CeresHorizonOptions options = at_full_limits();
  options.penalty_weight = 0;
  CeresHorizonPlanner planner(options);
  const Outcome o = drive(planner, start, target, truth);
  ASSERT_EQ(o.result, Result::kFinished);
  EXPECT_LT(o.final_error, 1e-9);
  EXPECT_GT(planner.fallbacks(), 0);
  EXPECT_LE(o.worst_a, 1 + 1e-3);
  EXPECT_LE(o.worst_j, 1 + 1e-3);
  std::printf("[ measured ] penalties off: %ld of %ld solves fell back\n", planner.fallbacks(), planner.solves());
}

// Its own code allocates nothing on a step: the steps without a solve (the
// landing) allocate nothing; what a solve allocates is Ceres's, and printed.
TEST(CeresHorizon, StepsAllocateNothingOfOursOnceBegun) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.7, 0.3);
  LimiterBounds bounds(truth);
  CeresHorizonPlanner planner;
  InputParameter in = two_axis_motion();
  ASSERT_EQ(planner.begin(in, bounds), Result::kWorking);
  OutputParameter out;
  Result r = Result::kWorking;
  long without_solve = 0, least = 1L << 40, most = 0, total = 0;
  int landing_cycles = 0;
  for (int cycles = 0; r == Result::kWorking && cycles < 5000; ++cycles) {
    const long solves = planner.solves();
    long allocations;
    {
      twin::testing::CountAllocations counting;
      r = planner.step(in, bounds, &out);
      allocations = counting.count();
    }
    in.current = out.next;
    if (planner.solves() == solves) {
      without_solve += allocations, ++landing_cycles;
    } else {
      least = std::min(least, allocations), most = std::max(most, allocations), total += allocations;
    }
  }
  EXPECT_EQ(r, Result::kFinished);
  EXPECT_GT(landing_cycles, 0);
  EXPECT_EQ(without_solve, 0);
  std::printf("[ measured ] Ceres allocates %ld..%ld times a solve (mean %.1f over %ld solves)\n", least, most,
              static_cast<double>(total) / std::max(1L, planner.solves()), planner.solves());
  EXPECT_LT(most, 5000);
}

TEST(CeresHorizon, OptionsSayWhatIsWrong) {
  CeresHorizonOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why));
  o.max_iterations = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("max_iterations"), std::string::npos);
  o = {};
  o.safe_brake.margin = 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("safe_brake: margin"), std::string::npos);
  EXPECT_THROW(CeresHorizonPlanner{o}, std::invalid_argument);
}

}  // namespace
}  // namespace twin::planner
