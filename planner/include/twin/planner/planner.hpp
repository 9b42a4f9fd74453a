// Streaming trajectory planners: one 4 ms command at a time, from the current
// state, the bounds a predictor gives for the next step, and the target.
//
// Ruckig-style plain structs in and out, and one Result enum. step() is on the
// 4 ms path: it allocates nothing and never throws; a failing solver is a
// Result, not an exception. Every planner works in SI (rad or m, per s^n).
//
// Bounds, as thesis chapter 3 defines them, are the predicted next sample of the
// 100 % profile: signed values v, a, j at k+1 (negative a while braking towards
// +, and so on). Whoever supplies them (the recorded profile, a learned model, the
// reference Limiter) stands behind BoundsSource.
#pragma once

#include <array>
#include <string>

#include "twin/core/folder_names.hpp"

namespace twin::planner {

using models::JointVector;
using models::kAxes;

struct AxisState {
  double q = 0, v = 0, a = 0, j = 0;
};
using State = std::array<AxisState, kAxes>;

// The predicted next sample of the 100 % profile of one axis (signed, SI).
struct StepBounds {
  double v = 0, a = 0, j = 0;
};
using Bounds = std::array<StepBounds, kAxes>;

// Bounds for the step after `state`: B(k+1) = f(x(k)) (thesis eq. 3-1). `steps_ahead`
// is 0 for the next cycle and i when a planner looks i cycles further along a
// trajectory it predicts itself. On the 4 ms path: no allocation, no exception.
//
// A source may instead (or also) answer with the Limiter's limits at a pose and
// velocity, the envelope (magnitudes, direction-aware acceleration): that is what
// a planner that keeps a braking manoeuvre available needs. The velocity matters:
// a drive's torque budget falls with speed, and with it the acceleration and jerk
// limits. begin_motion() tells it the motion (a learned envelope is per motion);
// both default to "not available".
class BoundsSource {
 public:
  virtual ~BoundsSource() = default;
  virtual limiter::Status next_bounds(const State& state, int steps_ahead, Bounds* out) = 0;
  virtual limiter::Status begin_motion(const JointVector& /*start*/, const JointVector& /*target*/) {
    return limiter::Status::kOk;
  }
  virtual limiter::Status limits(const JointVector& /*q*/, const JointVector& /*v*/, limiter::Limits* /*out*/) {
    return limiter::Status::kOutsideModel;
  }
};

// The limits of a Limiter (the reference, or a learned envelope) as a source;
// it has no next-sample prediction.
class LimiterBounds final : public BoundsSource {
 public:
  explicit LimiterBounds(limiter::Limiter& limiter) : limiter_(limiter) {}
  limiter::Status next_bounds(const State&, int, Bounds*) override { return limiter::Status::kOutsideModel; }
  limiter::Status begin_motion(const JointVector& start, const JointVector& target) override {
    return limiter_.begin_motion(start, target);
  }
  limiter::Status limits(const JointVector& q, const JointVector& v, limiter::Limits* out) override {
    limiter::LimiterInput input;
    input.q = q;
    input.v = v;
    return limiter_.limits(input, out);
  }

 private:
  limiter::Limiter& limiter_;
};

struct InputParameter {
  std::array<bool, kAxes> active{};  // the axes that move; the others are held
  State current{};                   // the state at cycle k
  JointVector start{};               // where the motion began
  JointVector target{};              // where it must end, at rest
  double cycle = 0.004;              // s
  // The largest admissible velocity per axis (v_adm_max of eq. 4-3f), > 0.
  JointVector max_velocity{};
};

struct OutputParameter {
  State next{};          // the commanded state at cycle k + 1
  int iterations = 0;    // solver iterations (or search steps) this cycle
  double cost = 0;       // the objective at the solution, where there is one
  bool fell_back = false;  // a planner with a fallback (ceres-horizon) took it this cycle
};

enum class Result {
  kWorking = 0,     // next holds the command; keep stepping
  kFinished,        // at the target, at rest; next holds it
  kInfeasible,      // the solver found no solution within its limits: the run fails
  kInvalidInput,    // NaN, no active axis, bad cycle, ...
  kBoundsFailed,    // the BoundsSource returned an error
};
const char* to_string(Result result);

class Planner {
 public:
  virtual ~Planner() = default;
  virtual const char* name() const = 0;
  // Called once before a motion's first step (may allocate).
  virtual Result begin(const InputParameter& input) = 0;
  // The same, with the bounds source at hand: a planner that reads its bounds
  // along the whole motion does it here, off the 4 ms path.
  virtual Result begin(const InputParameter& input, BoundsSource& /*bounds*/) { return begin(input); }
  // One cycle. No allocation, no exception.
  virtual Result step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) = 0;
};

// The fourth-order integrator of eq. 4-2 (snap held over one cycle of length dt).
AxisState integrate(const AxisState& x, double snap, double dt);

}  // namespace twin::planner
