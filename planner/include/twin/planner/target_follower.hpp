// "Follow": a streaming planner for a target that moves while the robot does (a
// sensor's target over RSI, a target stream). Safe-brake plans one straight path
// to one target; a target that changes every cycle has no such path. Here each
// axis is planned on its own, from its current state, every cycle:
//
// - The axis keeps, at every cycle, a braking manoeuvre (jerk-limited, to rest,
//   in closed form) that stays inside the software limits. A target is clamped
//   inside them too. So whatever the target does, there is always a way to stop:
//   the planner cannot become infeasible and never overshoots a software limit.
// - It applies the jerk that makes the most progress towards the target for
//   which the state one cycle later can still stop at (not beyond) the target,
//   within the velocity limit (searched by bisection: the stop position grows
//   with the jerk). A target that reverses behind the stopping point makes that
//   the hardest braking jerk: it brakes, turns, and comes back.
// - Near the target it lands exactly: the least-norm jerks of the next n cycles
//   (n around the braking manoeuvre's length) that end on the target at rest,
//   within every limit, solved again each cycle. A target that moves is landed on
//   where it will be, at its speed (the difference of the last two targets; a
//   change faster than the velocity limit is a jump, not a speed), so a
//   target that keeps moving is tracked without the lag of stopping on it; too
//   far to land, the greedy jerk heads for where the target will be once the
//   axis could stop.
// - The limits come from the bounds source (the learned envelope) at the current
//   pose and at the pose the axis would stop at, the smaller of the two, read at
//   the velocity limit (a drive's budget falls with speed: the reading at full
//   speed is the one that holds everywhere), at `margin` of them.
//
// Axes are not synchronized: a tracking task wants each axis on its target as
// soon as it can be, not a straight line in joint space.
//
// step() allocates nothing and never throws.
#pragma once

#include <string>

#include "twin/planner/planner.hpp"

namespace twin::planner {

struct FollowerOptions {
  double margin = 0.975;      // share of the velocity and acceleration limits planned for
  double jerk_margin = 0.9;   // share of the jerk limit (see SafeBrakeOptions)
  int search_steps = 30;      // bisection steps for the jerk
  int max_landing_cycles = 64;
  int landing_window = 8;     // landings tried beyond the braking manoeuvre's length
  // Software limits (SI), lower < upper on every moving axis; targets are clamped
  // `clearance` inside them.
  JointVector lower{}, upper{};
  double clearance = 1e-4;
  bool IsValid(std::string* why) const;
};

// The limits one axis is planned under (SI magnitudes, margins applied).
struct AxisPlanLimits {
  double v = 0, a_pos = 0, a_neg = 0, j = 0;
};

// The highest position an axis reaches from (q, v, a) when it brakes against +
// motion as hard as it may (jerk j, deceleration a_neg), and how long that
// manoeuvre takes (s; 0 when it already moves down). The lowest position is the
// mirror image.
double highest_stop(double q, double v, double a, const AxisPlanLimits& l, double* duration = nullptr);
double lowest_stop(double q, double v, double a, const AxisPlanLimits& l, double* duration = nullptr);
// Where braking now brings the axis to rest, in the direction it moves (once a
// positive or negative acceleration is ramped out), and how long that takes.
double stop_ahead(const AxisState& x, const AxisPlanLimits& l, double* duration = nullptr);

// The time-optimal motion of one axis from `x` to rest at `target` under `l`
// (no software limits): the follower's own policy in continuous time (10 us
// steps, the landing replaced by the switching curve), which is the bang-bang
// policy a single jerk-limited axis has as its time-optimal control. A yardstick
// for settling times; seconds until it is within `tolerance` of the target for
// good (0: on it, at rest).
double time_optimal_to_rest(const AxisState& x, double target, const AxisPlanLimits& l, double tolerance = 0);

class TargetFollower final : public Planner {
 public:
  // Throws std::invalid_argument on bad options.
  explicit TargetFollower(const FollowerOptions& options);
  const char* name() const override { return "follow"; }
  Result begin(const InputParameter& input) override;
  // Reads the velocity limits at the start (bounds.limits at rest).
  Result begin(const InputParameter& input, BoundsSource& bounds) override;
  // input.target may change between cycles. kFinished while every moving axis is
  // at rest on its target; stepping on after it is allowed (the target may move
  // again).
  Result step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) override;

  // Landing cycles taken and bisection cycles taken since begin, for reports.
  long landing_cycles() const { return landing_cycles_; }
  long search_cycles() const { return search_cycles_; }

  // What a planner built on follow (ceres-horizon after a moving target) asks, so
  // that the two keep one braking model and one viability test. step() is
  // prepare() and then apply() with no proposal.
  struct Aim {
    double q = 0, v = 0;  // an axis's target (clamped inside the software limits) and its speed (SI; 0: a jump)
  };
  // The first half of a cycle: checks the input, reads the limits, takes the targets.
  Result prepare(const InputParameter& input, BoundsSource& bounds);
  // The second half: on each moving axis `proposed[axis]` (a jerk, SI) where it is
  // finite and viable, else follow's own jerk. An exact landing on a target at
  // rest overrides a proposal and counts as taken; *refused counts the others not
  // taken. Allocates nothing, never throws.
  Result apply(const InputParameter& input, const JointVector* proposed, OutputParameter* out, int* refused);
  // Whether a cycle of `jerk` from x keeps v, a and j within the limits, and the
  // state after it a braking manoeuvre (jerk-limited, to rest) inside the
  // software limits with a cycle's travel to spare: what keeps follow safe,
  // whatever the target does. Valid after prepare().
  bool viable(int axis, const AxisState& x, double jerk) const;
  const Aim& aim(int axis) const { return aim_[axis]; }
  const AxisPlanLimits& limits(int axis) const { return limits_[axis]; }
  bool moving(int axis) const { return moving_[axis]; }
  double cycle() const { return cycle_; }

 private:
  Result read_limits(const State& state, BoundsSource& bounds);
  // target_velocity: how fast the target moves (SI), 0 for a target that jumps.
  double choose_jerk(int axis, const AxisState& x, double target, double target_velocity, bool* landed) const;
  double search_jerk(int axis, const AxisState& x, double target) const;
  bool landing_jerk(int axis, const AxisState& x, double target, double target_velocity, double* jerk) const;

  FollowerOptions options_;
  double cycle_ = 0.004;
  std::array<bool, kAxes> moving_{};
  JointVector fast_{};                        // the velocity limits read at the start (SI)
  std::array<AxisPlanLimits, kAxes> limits_{};
  JointVector last_target_{};                 // the last cycle's (clamped) target
  bool have_last_target_ = false;
  std::array<Aim, kAxes> aim_{};              // this cycle's, from prepare()
  std::array<bool, kAxes> landed_at_rest_{};
  bool begun_ = false, limits_known_ = false;
  long landing_cycles_ = 0, search_cycles_ = 0;
};

}  // namespace twin::planner
