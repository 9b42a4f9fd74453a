#include "twin/planner/function_bounds.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

namespace twin::planner {

FunctionBounds::FunctionBounds(Function function) : function_(std::move(function)) {
  if (!function_) throw std::invalid_argument("bounds: expected a function, got none");
}

limiter::Status FunctionBounds::limits(const JointVector& q, const JointVector& v, limiter::Limits* out) {
  if (failed_) return limiter::Status::kInvalidInput;
  JointVector q_kuka, v_kuka;
  for (int i = 0; i < kAxes; ++i) {
    q_kuka[i] = models::to_kuka(i, q[i]);
    v_kuka[i] = v[i] * models::kuka_per_si(i);
  }
  limiter::Limits kuka{};
  ++calls_;
  try {
    function_(q_kuka, v_kuka, &kuka);
    for (int i = 0; i < kAxes; ++i) {
      const limiter::AxisLimits& l = kuka.axis[i];
      const std::pair<const char*, double> named[] = {
          {"velocity", l.velocity}, {"accel_pos", l.accel_pos}, {"accel_neg", l.accel_neg}, {"jerk", l.jerk}};
      for (const auto& [name, value] : named)
        if (!(std::isfinite(value) && value >= 0)) {
          char text[160];
          std::snprintf(text, sizeof text, "bounds: %s %s: expected a finite limit >= 0, got %g",
                        models::axis_name(i), name, value);
          throw std::invalid_argument(text);
        }
    }
  } catch (...) {
    error_ = std::current_exception();
    failed_ = true;
    return limiter::Status::kInvalidInput;
  }
  for (int i = 0; i < kAxes; ++i) {
    const double u = models::kuka_per_si(i);
    const limiter::AxisLimits& l = kuka.axis[i];
    out->axis[i] = {l.velocity / u, l.accel_pos / u, l.accel_neg / u, l.jerk / u};
  }
  return limiter::Status::kOk;
}

}  // namespace twin::planner
