// A bounds source that asks a function for the limits, in KUKA's units (deg or
// mm, per s^n): how a predictor written outside C++ (a Python callable, through
// the kr210_twin module) stands behind the planners that plan from limits.
//
// Such a function may allocate and throw, so this source is for trying a
// predictor against the twin, never for the 4 ms path of a real cell. A
// planner's step() must not throw: whatever the function throws is caught and
// kept, the source answers a failed status (the planner then returns
// kBoundsFailed), and the caller rethrows it once the planner is out of the way.
#pragma once

#include <exception>
#include <functional>
#include <utility>

#include "twin/planner/planner.hpp"

namespace twin::planner {

class FunctionBounds final : public BoundsSource {
 public:
  // Called with q and v of all seven axes (KUKA units); fills every axis's
  // limits (KUKA units, magnitudes). It may throw.
  using Function = std::function<void(const JointVector& q, const JointVector& v, limiter::Limits* out)>;
  explicit FunctionBounds(Function function);

  // No next-sample prediction: the thesis's planners cannot plan from it.
  limiter::Status next_bounds(const State&, int, Bounds*) override { return limiter::Status::kOutsideModel; }
  // The function's answer in SI. After the first failure it is not asked again
  // and every call fails: the first error is the one the user must see.
  limiter::Status limits(const JointVector& q, const JointVector& v, limiter::Limits* out) override;

  // The first failure: what the function threw, or std::invalid_argument naming
  // the axis and limit it answered with a value that is not finite or < 0.
  // Null while there is none, and once rethrown.
  std::exception_ptr error() const { return error_; }
  // Throws error() once, if there is one (a Python exception can be raised only
  // once); the source stays failed.
  void rethrow_error() {
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }
  bool failed() const { return failed_; }
  long calls() const { return calls_; }  // the function's, a failed one included

 private:
  Function function_;
  std::exception_ptr error_;
  bool failed_ = false;
  long calls_ = 0;
};

}  // namespace twin::planner
