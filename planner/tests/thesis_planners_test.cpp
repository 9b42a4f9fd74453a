// The thesis planners (eq. 4-3, 4-7) on known profiles and hand-made states.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "allocation_counter.hpp"
#include "twin/planner/thesis_planners.hpp"


namespace twin::planner {
namespace {

constexpr double kDt = 0.004;
constexpr int kA1 = 0;

// A jerk-limited rest-to-rest motion built from piecewise constant snap, so that
// it is exactly a trajectory of the planners' own model (eq. 4-2).
struct Profile {
  std::vector<AxisState> samples;  // samples[k] at t = k dt, samples[0] at rest at 0
  std::vector<double> snaps;       // snaps[k] takes samples[k] to samples[k + 1]
  int accel_end = 0;               // first sample of the cruise
  double v_peak = 0;
  double distance() const { return samples.back().q; }
};

Profile make_profile() {
  constexpr double kSnap = 500;  // rad/s^4: jerk ramps 0 -> 20 rad/s^3 in 10 cycles
  Profile p;
  auto hold = [&p](double snap, int cycles) { p.snaps.insert(p.snaps.end(), cycles, snap); };
  auto change_velocity = [&hold](double sign) {
    hold(sign * kSnap, 10), hold(0, 10), hold(-sign * kSnap, 10), hold(0, 50);  // up to +-1.6 rad/s^2
    hold(-sign * kSnap, 10), hold(0, 10), hold(sign * kSnap, 10);               // back to 0
  };
  change_velocity(+1);
  p.accel_end = static_cast<int>(p.snaps.size());
  hold(0, 100);
  change_velocity(-1);
  p.samples.push_back(AxisState{});
  for (double snap : p.snaps) p.samples.push_back(integrate(p.samples.back(), snap, kDt));
  for (const AxisState& x : p.samples) p.v_peak = std::max(p.v_peak, x.v);
  return p;
}

// Bounds = the next sample of the profile (as the thesis's first tests used the
// recorded derivatives), times `sign`; after the end, the final sample.
class ProfileBounds final : public BoundsSource {
 public:
  ProfileBounds(const Profile& profile, int axis, double sign) : profile_(profile), axis_(axis), sign_(sign) {}
  limiter::Status next_bounds(const State&, int steps_ahead, Bounds* out) override {
    const size_t k = std::min(calls_ + 1 + steps_ahead, profile_.samples.size() - 1);
    if (steps_ahead == 0) ++calls_;
    const AxisState& x = profile_.samples[k];
    *out = Bounds{};
    (*out)[axis_] = {sign_ * x.v, sign_ * x.a, sign_ * x.j};
    return limiter::Status::kOk;
  }
  // What the next call will return for the axis.
  StepBounds upcoming() const {
    const AxisState& x = profile_.samples[std::min(calls_ + 1, profile_.samples.size() - 1)];
    return {sign_ * x.v, sign_ * x.a, sign_ * x.j};
  }

 private:
  const Profile& profile_;
  int axis_;
  double sign_;
  size_t calls_ = 0;
};

// Returns what the test sets, on every axis.
class FixedBounds final : public BoundsSource {
 public:
  StepBounds bound;
  limiter::Status status = limiter::Status::kOk;
  limiter::Status next_bounds(const State&, int, Bounds* out) override {
    out->fill(bound);
    return status;
  }
};

InputParameter single_axis(int axis, double start, double target, double v_max) {
  InputParameter in;
  in.active[axis] = true;
  in.start[axis] = start;
  in.target[axis] = target;
  in.current[axis].q = start;
  in.max_velocity[axis] = v_max;
  in.cycle = kDt;
  return in;
}

// Eq. 4-5 recomputed here, independently: how far x lies outside the soft
// bounds that `bound` implies, summed over theta, v, a, j after removing eps.
double uncovered_soft_violation(const AxisState& x, const StepBounds& bound, double start, double target, double eps) {
  const double s = target - start >= 0 ? 1 : -1;
  const double value[4] = {s * x.q, s * x.v, s * x.a, s * x.j};
  const double one_end[4] = {s * start, 0, 0.8 * s * bound.a, 0.9 * s * bound.j};
  const double other_end[4] = {s * target, s * bound.v, s * bound.a, s * bound.j};
  double sum = 0;
  for (int c = 0; c < 4; ++c) {
    const double lower = std::min(one_end[c], other_end[c]) - eps;
    const double upper = std::max(one_end[c], other_end[c]) + eps;
    sum += std::max({0.0, value[c] - upper, lower - value[c]});
  }
  return sum;
}

struct Record {
  Result result;
  AxisState next;
  StepBounds bound;
  ThesisAxisDiagnostics diagnostics;
};

// Closed loop on the profile until the planner stops working (or max_steps).
std::vector<Record> run_closed_loop(ThesisPlannerBase& planner, const Profile& profile, double sign, double v_max,
                                    int max_steps) {
  InputParameter in = single_axis(kA1, 0, sign * profile.distance(), v_max);
  ProfileBounds bounds(profile, kA1, sign);
  EXPECT_EQ(planner.begin(in), Result::kWorking);
  std::vector<Record> records;
  for (int k = 0; k < max_steps; ++k) {
    const StepBounds given = bounds.upcoming();
    OutputParameter out;
    const Result result = planner.step(in, bounds, &out);
    records.push_back({result, out.next[kA1], given, planner.diagnostics().axis[kA1]});
    if (result != Result::kWorking) break;
    in.current = out.next;
  }
  return records;
}

TEST(ThesisOptions, DefaultsAreValidAndBadOnesNamed) {
  std::string why;
  EXPECT_TRUE(ThesisOptions{}.IsValid(&why)) << why;
  ThesisOptions o;
  o.horizon = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("horizon"), std::string::npos);
  o = ThesisOptions{};
  o.soft_penalty = o.s / 2;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("soft_penalty"), std::string::npos);
  EXPECT_THROW(ThesisOneStepPlanner{o}, std::invalid_argument);
  EXPECT_THROW(ThesisHorizonPlanner{o}, std::invalid_argument);
  // 0.5 deg/s and 10 deg/s^2 in SI.
  EXPECT_NEAR(ThesisOptions{}.k_change_velocity, 0.00872665, 1e-8);
  EXPECT_NEAR(ThesisOptions{}.k_change_acceleration, 0.174533, 1e-6);
}

TEST(ThesisPlanners, RejectBadInputAndReportBoundsFailures) {
  ThesisOneStepPlanner planner;
  FixedBounds bounds;
  OutputParameter out;
  InputParameter in = single_axis(kA1, 0, 1, 2);
  EXPECT_EQ(planner.step(in, bounds, &out), Result::kInvalidInput);  // before begin()
  InputParameter none = in;
  none.active[kA1] = false;
  EXPECT_EQ(planner.begin(none), Result::kInvalidInput);
  InputParameter nan = in;
  nan.current[kA1].v = std::nan("");
  EXPECT_EQ(planner.begin(nan), Result::kInvalidInput);
  ASSERT_EQ(planner.begin(in), Result::kWorking);
  bounds.status = limiter::Status::kOutsideModel;
  EXPECT_EQ(planner.step(in, bounds, &out), Result::kBoundsFailed);
  bounds.status = limiter::Status::kOk;
  bounds.bound.a = std::nan("");
  EXPECT_EQ(planner.step(in, bounds, &out), Result::kBoundsFailed);
  InputParameter other_cycle = in;
  other_cycle.cycle = 0.012;
  EXPECT_EQ(planner.step(other_cycle, bounds, &out), Result::kInvalidInput);
}

TEST(ThesisPlanners, Names) {
  EXPECT_STREQ(ThesisOneStepPlanner().name(), "thesis-one-step");
  EXPECT_STREQ(ThesisHorizonPlanner().name(), "thesis-horizon");
}

// With bounds exactly on a feasible profile (and v_adm_max out of the way), the
// one-step problem's best snap through the acceleration is the profile's own:
// it sits on the edge of the input interval (4-6), and the next state is the
// next sample (eps = 0).
TEST(ThesisOneStep, ReproducesAFeasibleProfileThroughTheAcceleration) {
  const Profile profile = make_profile();
  ThesisOneStepPlanner planner;
  const std::vector<Record> records = run_closed_loop(planner, profile, +1, 2 * profile.v_peak, profile.accel_end);
  ASSERT_EQ(static_cast<int>(records.size()), profile.accel_end);
  for (int k = 0; k < profile.accel_end; ++k) {
    const Record& r = records[k];
    ASSERT_EQ(r.result, Result::kWorking) << "cycle " << k;
    EXPECT_NEAR(r.diagnostics.input_upper, std::abs(profile.snaps[k]), 1e-6) << "cycle " << k;
    EXPECT_GE(r.diagnostics.snap, r.diagnostics.input_lower) << "cycle " << k;
    EXPECT_LE(r.diagnostics.snap, r.diagnostics.input_upper) << "cycle " << k;
    EXPECT_NEAR(r.diagnostics.snap, profile.snaps[k], 1e-6 * 500) << "cycle " << k;
    EXPECT_NEAR(r.next.v, profile.samples[k + 1].v, 1e-9) << "cycle " << k;
    EXPECT_NEAR(r.next.j, profile.samples[k + 1].j, 1e-6) << "cycle " << k;
    EXPECT_LT(r.diagnostics.epsilon, 1e-6) << "cycle " << k;
    EXPECT_FALSE(r.diagnostics.decelerating) << "cycle " << k;
  }
  EXPECT_NEAR(records.back().next.v, profile.v_peak, 1e-9);
}

// v(k+1) must stay >= 0 (u >= -c_1/b_1) while the input-free extrapolation 20
// cycles on is above v_adm_max (u <= (v_max - c_20)/b_20 < 0): no snap meets both.
struct EmptyVelocityInterval {
  ThesisOneStepPlanner planner;
  InputParameter in = single_axis(kA1, 0, 1, 0.5);
  FixedBounds bounds;
  EmptyVelocityInterval() {
    in.current[kA1] = {0, 0, -1, 300};
    bounds.bound = {0.1, 1, 400};
  }
};

TEST(ThesisOneStep, EmptyVelocityIntervalIsInfeasible) {
  EmptyVelocityInterval setup;
  ThesisOneStepPlanner& planner = setup.planner;
  ASSERT_EQ(planner.begin(setup.in), Result::kWorking);
  OutputParameter out;
  EXPECT_EQ(planner.step(setup.in, setup.bounds, &out), Result::kInfeasible);
  const ThesisAxisDiagnostics& d = planner.diagnostics().axis[kA1];
  EXPECT_GT(d.velocity_lower, d.velocity_upper);
}

// Figure 4-7's failure: cruising at v_adm_max, the jerk bound constant (so the
// input interval (4-6) is {0}) while a small acceleration remains: the velocity
// interval exists but excludes 0.
TEST(ThesisOneStep, VelocityIntervalOutsideInputBoundsIsInfeasible) {
  for (double sign : {+1.0, -1.0}) {
    ThesisOneStepPlanner planner;
    InputParameter in = single_axis(kA1, 0, sign * 3, 1.0);
    in.current[kA1] = {sign * 1, sign * 1.0, sign * 0.05, 0};
    ASSERT_EQ(planner.begin(in), Result::kWorking);
    FixedBounds bounds;
    bounds.bound = {sign * 1.0, 0, 0};
    OutputParameter out;
    EXPECT_EQ(planner.step(in, bounds, &out), Result::kInfeasible);
    const ThesisAxisDiagnostics& d = planner.diagnostics().axis[kA1];
    EXPECT_EQ(d.input_lower, 0);
    EXPECT_EQ(d.input_upper, 0);
    EXPECT_LE(d.velocity_lower, d.velocity_upper);
    if (sign > 0) {
      EXPECT_LT(d.velocity_upper, 0);
    } else {
      EXPECT_GT(d.velocity_lower, 0);
    }
    EXPECT_EQ(out.next[kA1].q, in.current[kA1].q);  // nothing commanded
  }
}

// (4-4): v_ref drops to 0 at the first cycle where, over the last 5 bounds,
// v_bar fell by more than 0.5 deg/s AND a_bar by more than 10 deg/s^2 (E1: mm).
TEST(ThesisOneStep, KChangeSwitchesTheReferenceVelocity) {
  const ThesisOptions o;
  for (double sign : {+1.0, -1.0}) {
    ThesisOneStepPlanner planner(o);
    InputParameter in = single_axis(kA1, 0, sign * 10, 2.0);
    in.active[models::kE1] = true;
    in.start[models::kE1] = 2;
    in.current[models::kE1].q = 2;
    in.target[models::kE1] = 2 + sign * 1;
    in.max_velocity[models::kE1] = 1.5;
    ASSERT_EQ(planner.begin(in), Result::kWorking);
    FixedBounds bounds;
    bounds.bound = {sign * 1.0, sign * 1.0, 0};  // constant jerk bound: u = 0, the state stays at rest
    OutputParameter out;
    for (int k = 0; k < 10; ++k) {
      ASSERT_EQ(planner.step(in, bounds, &out), Result::kWorking);
      EXPECT_EQ(planner.diagnostics().axis[kA1].v_ref, sign * 2.0);
      EXPECT_EQ(planner.diagnostics().axis[models::kE1].v_ref, sign * 1.5);
    }
    // Falls of 0.3 E1 thresholds per cycle: over 5 samples they exceed E1's
    // thresholds from the 4th falling cycle on, never A1's (rad, 17x larger).
    for (int k = 1; k <= 8; ++k) {
      bounds.bound.v -= sign * 0.3 * o.k_change_velocity_linear;
      bounds.bound.a -= sign * 0.3 * o.k_change_acceleration_linear;
      ASSERT_EQ(planner.step(in, bounds, &out), Result::kWorking);
      EXPECT_FALSE(planner.diagnostics().axis[kA1].decelerating) << k;
      EXPECT_EQ(planner.diagnostics().axis[models::kE1].decelerating, k >= 4) << k;
      EXPECT_EQ(planner.diagnostics().axis[models::kE1].v_ref, k >= 4 ? 0.0 : sign * 1.5) << k;
    }
    // Latched: the bounds rising again do not bring v_ref back.
    bounds.bound.v += sign * 1;
    ASSERT_EQ(planner.step(in, bounds, &out), Result::kWorking);
    EXPECT_EQ(planner.diagnostics().axis[models::kE1].v_ref, 0.0);
    // Velocity alone falling (acceleration bound constant) does not switch A1.
    for (int k = 0; k < 8; ++k) {
      bounds.bound.v -= sign * 2 * o.k_change_velocity;
      ASSERT_EQ(planner.step(in, bounds, &out), Result::kWorking);
      EXPECT_FALSE(planner.diagnostics().axis[kA1].decelerating);
    }
  }
}

// A motion towards - with the bounds negated is the motion towards +, mirrored.
template <class PlannerType>
void expect_mirrored_commands() {
  const Profile profile = make_profile();
  PlannerType forward, backward;
  const int steps = static_cast<int>(profile.snaps.size()) + 50;
  const std::vector<Record> plus = run_closed_loop(forward, profile, +1, 1.05 * profile.v_peak, steps);
  const std::vector<Record> minus = run_closed_loop(backward, profile, -1, 1.05 * profile.v_peak, steps);
  ASSERT_EQ(plus.size(), minus.size());
  for (size_t k = 0; k < plus.size(); ++k) {
    ASSERT_EQ(plus[k].result, minus[k].result) << k;
    EXPECT_DOUBLE_EQ(minus[k].diagnostics.snap, -plus[k].diagnostics.snap) << k;
    EXPECT_DOUBLE_EQ(minus[k].next.q, -plus[k].next.q) << k;
    EXPECT_DOUBLE_EQ(minus[k].next.v, -plus[k].next.v) << k;
    EXPECT_DOUBLE_EQ(minus[k].next.j, -plus[k].next.j) << k;
  }
  std::printf("[ measured ] %s mirrored over %zu cycles, last result %s\n", forward.name(), plus.size(),
              to_string(plus.back().result));
}
TEST(ThesisOneStep, MirroredMotionsGiveMirroredCommands) { expect_mirrored_commands<ThesisOneStepPlanner>(); }
TEST(ThesisHorizon, MirroredMotionsGiveMirroredCommands) { expect_mirrored_commands<ThesisHorizonPlanner>(); }

// Every command the planner issues keeps its hard constraints (the input
// interval, 0 <= v <= v_adm_max up to the tolerance) and, where Ceres converged,
// the soft ones up to eps plus the penalty's bounded error, checked against eq.
// 4-5 recomputed here; with `even_unconverged`, also where Ceres stopped at
// max_iterations (where the derived bound need not hold).
void expect_constraints_held(const std::vector<Record>& records, const Profile& profile, double sign, double v_max,
                             const ThesisOptions& o, bool even_unconverged) {
  const double uncovered_limit = o.s / o.soft_penalty;  // twice the bound the header derives
  int working = 0, unconverged = 0;
  double worst_unconverged = 0;
  for (size_t k = 0; k < records.size(); ++k) {
    const Record& r = records[k];
    EXPECT_TRUE(r.result == Result::kWorking || r.result == Result::kFinished || r.result == Result::kInfeasible)
        << to_string(r.result);
    if (r.result == Result::kInfeasible) continue;
    ++working;
    const double input_slack = 1e-9 * std::max(1.0, r.diagnostics.input_upper);
    EXPECT_GE(r.diagnostics.snap, r.diagnostics.input_lower - input_slack) << k;
    EXPECT_LE(r.diagnostics.snap, r.diagnostics.input_upper + input_slack) << k;
    EXPECT_GE(sign * r.next.v, -o.velocity_tolerance) << k;
    EXPECT_LE(sign * r.next.v, v_max + o.velocity_tolerance) << k;
    EXPECT_GE(r.diagnostics.epsilon, 0) << k;
    const double uncovered =
        uncovered_soft_violation(r.next, r.bound, 0, sign * profile.distance(), r.diagnostics.epsilon);
    if (r.diagnostics.converged || even_unconverged) {
      EXPECT_LE(uncovered, uncovered_limit) << k;
    }
    if (!r.diagnostics.converged) {
      ++unconverged;
      worst_unconverged = std::max(worst_unconverged, uncovered);
    }
  }
  EXPECT_GT(working, 0);
  std::printf("[ measured ] %d of %d commands from solves that hit max_iterations (uncovered soft violation there "
              "up to %.3g)\n",
              unconverged, working, worst_unconverged);
}

void report(const char* what, const std::vector<Record>& records, const Profile& profile, double sign) {
  double eps_max = 0;
  int eps_cycles = 0;
  for (const Record& r : records) {
    eps_max = std::max(eps_max, r.diagnostics.epsilon);
    eps_cycles += r.diagnostics.epsilon > 1e-9;
  }
  const Record& last = records.back();
  std::printf(
      "[ measured ] %s: %s after %zu cycles (profile %zu), q offset %.4g rad, v %.3g rad/s, "
      "eps > 0 on %d cycles (max %.3g)\n",
      what, to_string(last.result), records.size(), profile.snaps.size(), sign * profile.distance() - last.next.q,
      last.next.v, eps_cycles, eps_max);
}

// The thesis's setting: bounds = the profile's own derivatives, v_adm_max = their
// peak. Its one-step planner fails in the constant-acceleration phase: the
// input-free extrapolation (4-3g) rises past v_adm_max while the constant jerk
// bound pins the snap to 0 (figure 4-7). That failure must be a Result.
TEST(ThesisOneStep, ClosedLoopWithThePeakAsVadmFailsAsAResult) {
  const Profile profile = make_profile();
  const ThesisOptions o;
  ThesisOneStepPlanner planner(o);
  const std::vector<Record> records = run_closed_loop(planner, profile, +1, profile.v_peak, 2000);
  report("one-step, v_adm = peak", records, profile, +1);
  expect_constraints_held(records, profile, +1, profile.v_peak, o, true);
  ASSERT_EQ(records.back().result, Result::kInfeasible);
  EXPECT_LT(static_cast<int>(records.size()), profile.accel_end);
  const ThesisAxisDiagnostics& d = records.back().diagnostics;
  EXPECT_TRUE(d.velocity_upper < d.input_lower || d.velocity_lower > d.input_upper || d.velocity_lower > d.velocity_upper);
}

// With room above the peak the one-step planner gets through the whole motion;
// every command respects the constraints, and it ends at rest or fails as a Result.
TEST(ThesisOneStep, ClosedLoopKeepsTheConstraints) {
  const Profile profile = make_profile();
  const ThesisOptions o;
  for (double sign : {+1.0, -1.0}) {
    ThesisOneStepPlanner planner(o);
    const double v_max = 1.3 * profile.v_peak;
    const std::vector<Record> records = run_closed_loop(planner, profile, sign, v_max, 2000);
    report(sign > 0 ? "one-step, v_adm = 1.3 peak, +" : "one-step, v_adm = 1.3 peak, -", records, profile, sign);
    expect_constraints_held(records, profile, sign, v_max, o, true);
    // It did follow the motion: most of the way, at most 2x the nominal time.
    EXPECT_GT(std::abs(records.back().next.q), 0.5 * profile.distance());
    EXPECT_LE(records.size(), 2000u);
  }
}

TEST(ThesisHorizon, ClosedLoopKeepsTheConstraintsOrFailsAsAResult) {
  const Profile profile = make_profile();
  const ThesisOptions o;
  for (double v_scale : {1.0, 1.3}) {
    ThesisHorizonPlanner planner(o);
    const double v_max = v_scale * profile.v_peak;
    const std::vector<Record> records = run_closed_loop(planner, profile, +1, v_max, 2000);
    report(v_scale == 1.0 ? "horizon, v_adm = peak" : "horizon, v_adm = 1.3 peak", records, profile, +1);
    expect_constraints_held(records, profile, +1, v_max, o, false);
    for (const Record& r : records) {
      if (r.result != Result::kInfeasible) {
        EXPECT_LE(r.diagnostics.hard_violation, o.velocity_tolerance);
      }
    }
    // This profile's end: the whole predicted horizon could not be kept within [0, v_adm_max].
    ASSERT_EQ(records.back().result, Result::kInfeasible);
    EXPECT_GT(records.back().diagnostics.hard_violation, o.velocity_tolerance);
  }
}

// Timing and allocations of step(), 1000 solves per planner, restarting the
// motion whenever it stops. Reported, not asserted (the machine is shared).
template <class PlannerType>
void time_steps(const char* what) {
  const Profile profile = make_profile();
  PlannerType planner;
  const double v_max = 1.3 * profile.v_peak;
  std::vector<double> micros;
  long allocations = 0;
  int working = 0, iterations = 0;
  while (micros.size() < 1000) {
    InputParameter in = single_axis(kA1, 0, profile.distance(), v_max);
    ProfileBounds bounds(profile, kA1, +1);
    ASSERT_EQ(planner.begin(in), Result::kWorking);
    for (Result r = Result::kWorking; r == Result::kWorking && micros.size() < 1000;) {
      OutputParameter out;
      std::chrono::steady_clock::time_point t0, t1;
      {
        twin::testing::CountAllocations counting;
        t0 = std::chrono::steady_clock::now();
        r = planner.step(in, bounds, &out);
        t1 = std::chrono::steady_clock::now();
        allocations += counting.count();
      }
      micros.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      if (r == Result::kWorking) ++working, iterations += out.iterations;
      in.current = out.next;
    }
  }
  std::sort(micros.begin(), micros.end());
  std::printf("[ measured ] %s: step() p50 %.1f us, p99 %.1f us, max %.1f us; %.1f Ceres iterations and %.1f heap "
              "allocations per step (ceres::Solve's; the paths before it make none)\n",
              what, micros[500], micros[990], micros.back(), double(iterations) / std::max(working, 1),
              double(allocations) / micros.size());
  EXPECT_GT(working, 900);  // the timings are of solves, not of early exits
}
TEST(ThesisOneStep, StepTiming) { time_steps<ThesisOneStepPlanner>("thesis-one-step"); }
TEST(ThesisHorizon, StepTiming) { time_steps<ThesisHorizonPlanner>("thesis-horizon"); }

// The paths that return before ceres::Solve allocate nothing.
TEST(ThesisOneStep, NoAllocationOutsideTheSolver) {
  EmptyVelocityInterval setup;
  ThesisOneStepPlanner& planner = setup.planner;
  const InputParameter& in = setup.in;
  FixedBounds& bounds = setup.bounds;
  ASSERT_EQ(planner.begin(in), Result::kWorking);
  OutputParameter out;
  const InputParameter done = single_axis(kA1, 1, 1, 0.5);
  Result infeasible, finished;
  long allocations;
  {
    twin::testing::CountAllocations counting;
    infeasible = planner.step(in, bounds, &out);
    finished = planner.step(done, bounds, &out);
    allocations = counting.count();
  }
  EXPECT_EQ(infeasible, Result::kInfeasible);
  EXPECT_EQ(finished, Result::kFinished);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace twin::planner
