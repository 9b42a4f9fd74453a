// The safe-brake planner against Limiters with known limits: it lands exactly at
// rest, never leaves its limits, never becomes infeasible, and is close to the
// minimum time; seeded random motions with asymmetric, pose-dependent limits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <atomic>
#include <new>
#include <random>

#include "allocation_counter.hpp"
#include "planner_test_support.hpp"
#include "twin/planner/safe_brake.hpp"


namespace twin::planner {
namespace {

Outcome drive(const JointVector& start, const JointVector& target, limiter::Limiter& truth,
              const SafeBrakeOptions& options = {}) {
  SafeBrakePlanner planner(options);
  return drive(planner, start, target, truth);
}

// Minimum time of a rest-to-rest motion of distance d under constant limits
// (jerk-limited, closed form).
double minimum_time(double d, double v, double a, double j) {
  // Acceleration phase reaching velocity w: with a plateau if w >= a^2 / j.
  auto accel_time = [&](double w) { return w >= a * a / j ? w / a + a / j : 2 * std::sqrt(w / j); };
  auto accel_distance = [&](double w) { return w * accel_time(w) / 2; };  // symmetric phase
  if (2 * accel_distance(v) <= d) return 2 * accel_time(v) + (d - 2 * accel_distance(v)) / v;
  double lo = 0, hi = v;
  for (int k = 0; k < 100; ++k) {
    const double mid = (lo + hi) / 2;
    (2 * accel_distance(mid) <= d ? lo : hi) = mid;
  }
  return 2 * accel_time(lo);
}

TEST(SafeBrake, LandsExactlyWithinTheLimitsNearTheMinimumTime) {
  PoseLimiter truth(2.0, 5.0, 40.0, 1.0, 0.0);
  JointVector start{}, target{};
  target[0] = 1.5;
  SafeBrakeOptions options;
  options.margin = 1.0;
  options.jerk_margin = 1.0;
  const Outcome o = drive(start, target, truth, options);
  ASSERT_EQ(o.result, Result::kFinished);
  EXPECT_LT(o.final_error, 1e-9);
  const double t_min = minimum_time(1.5, 2.0, 5.0, 40.0);
  const double t = o.cycles * 0.004;
  std::printf("[ measured ] constant limits: %.3f s against the minimum %.3f s (x%.4f); worst v %.4f a %.4f j %.4f\n", t,
              t_min, t / t_min, o.worst_v, o.worst_a, o.worst_j);
  EXPECT_LT(t / t_min, 1.02);
  EXPECT_LE(o.worst_v, 1 + 1e-6);
  EXPECT_LE(o.worst_a, 1 + 1e-3);
  EXPECT_LE(o.worst_j, 1 + 1e-3);
}

// Seeded random motions of 1..7 axes under random limits, planned at 98 % of
// them: each lands exactly and stays within them. `max_loss` > 0: the limits
// fall by up to that share at the velocity limit. Returns the largest share of
// the acceleration limit used.
double drive_random_motions(std::uint64_t seed, double max_loss) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dist(-2.5, 2.5), vel(0.5, 3), acc(1, 20), jerk_ratio(3, 30),
      asym(0.4, 1.0), gain(0, 0.4), loss(0, max_loss);
  std::uniform_int_distribution<int> axes(1, kAxes);
  const int n = property_count();
  double largest = 0;
  for (int k = 0; k < n; ++k) {
    const double a = acc(rng);
    PoseLimiter truth(vel(rng), a, a * jerk_ratio(rng), asym(rng), gain(rng), max_loss > 0 ? loss(rng) : 0.0);
    JointVector start{}, target{};
    const int moving = axes(rng);
    for (int i = 0; i < moving; ++i) {
      start[i] = dist(rng);
      target[i] = dist(rng);
    }
    SafeBrakeOptions options;
    options.margin = 0.98;
    options.jerk_margin = 0.98;
    const Outcome o = drive(start, target, truth, options);
    EXPECT_EQ(o.result, Result::kFinished) << "motion " << k;
    EXPECT_LT(o.final_error, 1e-9) << "motion " << k;
    // Planned at 98 % of the limits; the monitor's differences may see a little more
    // where the limits change within a cycle.
    EXPECT_LE(o.worst_v, 0.98 + 1e-6) << "motion " << k;
    EXPECT_LE(o.worst_a, 0.99) << "motion " << k;
    EXPECT_LE(o.worst_j, 0.99) << "motion " << k;
    largest = std::max(largest, o.worst_a);
  }
  return largest;
}

TEST(SafeBrake, RandomMotionsWithAsymmetricPoseDependentLimits) { drive_random_motions(11, 0); }

// The limits fall by up to 40 % at the velocity limit: a motion planned under
// the limits at rest would run over them at speed.
TEST(SafeBrake, RandomMotionsWithLimitsThatFallWithSpeed) {
  std::printf("[ measured ] limits falling with speed: largest share of the acceleration limit %.4f\n",
              drive_random_motions(12, 0.4));
}

TEST(SafeBrake, StepsAllocateNothingOnceBegun) {
  PoseLimiter truth(2.0, 5.0, 40.0, 0.7, 0.3);
  LimiterBounds bounds(truth);
  SafeBrakePlanner planner;
  InputParameter in = two_axis_motion();
  ASSERT_EQ(planner.begin(in, bounds), Result::kWorking);
  OutputParameter out;
  Result r = Result::kWorking;
  long allocations;
  {
    twin::testing::CountAllocations counting;
    for (int cycles = 0; r == Result::kWorking && cycles < 5000; ++cycles) {
      r = planner.step(in, bounds, &out);
      in.current = out.next;
    }
    allocations = counting.count();
  }
  EXPECT_EQ(r, Result::kFinished);
  EXPECT_EQ(allocations, 0);
}

TEST(SafeBrake, ABoundsSourceThatFailsIsAResultNotAnException) {
  class Failing final : public BoundsSource {
   public:
    limiter::Status next_bounds(const State&, int, Bounds*) override { return limiter::Status::kOutsideModel; }
  } failing;
  SafeBrakePlanner planner;
  InputParameter in;
  in.active[0] = true;
  in.target[0] = 1;
  ASSERT_EQ(planner.begin(in), Result::kWorking);
  OutputParameter out;
  EXPECT_EQ(planner.step(in, failing, &out), Result::kBoundsFailed);
  EXPECT_EQ(out.next[0].q, 0);
  in.target[0] = NAN;
  EXPECT_EQ(planner.begin(in), Result::kInvalidInput);
}

}  // namespace
}  // namespace twin::planner
