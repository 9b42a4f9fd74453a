#include "twin/limiter/reference_limiter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twin::limiter {

bool ReferenceLimiter::Options::IsValid(std::string* why) const {
  if (!(effort_share > 0 && effort_share <= 1)) {
    if (why) *why = "effort_share: expected 0 < x <= 1, got " + std::to_string(effort_share);
    return false;
  }
  if (!(gravity_credit >= 0 && gravity_credit <= 1)) {
    if (why) *why = "gravity_credit: expected 0 <= x <= 1, got " + std::to_string(gravity_credit);
    return false;
  }
  for (int i = 0; i < kAxes; ++i)
    if (!(torque_speed_derating[i] >= 0 && torque_speed_derating[i] <= 0.9)) {
      if (why)
        *why = std::string("torque_speed_derating.") + models::axis_name(i) + ": expected 0..0.9, got " +
               std::to_string(torque_speed_derating[i]);
      return false;
    }
  return true;
}

ReferenceLimiter::ReferenceLimiter(const mjModel* model, const models::RobotDescription& robot,
                                   Options options)
    : dynamics_(model != nullptr ? model : throw std::invalid_argument("reference limiter: no model"), robot),
      robot_(robot),
      options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("reference limiter: " + why);
}

Status ReferenceLimiter::limits(const LimiterInput& state, Limits* out) {
  if (out == nullptr) return Status::kInvalidInput;
  if (!dynamics_.at(state.q, &physics_.inertia, &physics_.gravity)) return Status::kInvalidInput;
  Status status = Status::kOk;
  for (int i = 0; i < kAxes; ++i) {
    const double inertia = physics_.inertia[i];
    const double gravity = physics_.gravity[i];

    const models::AxisData& axis = robot_.axes[i];
    if (!std::isfinite(state.v[i])) return Status::kInvalidInput;
    const double speed_share = std::min(1.0, std::abs(state.v[i]) / axis.rated_velocity);
    const double budget = options_.effort_share * axis.effort * (1 - options_.torque_speed_derating[i] * speed_share);
    // Holding torque g > 0 means gravity resists + accelerations.
    const double resist_pos = gravity > 0 ? gravity : -options_.gravity_credit * -gravity;
    const double resist_neg = gravity < 0 ? -gravity : -options_.gravity_credit * gravity;
    if (resist_pos >= budget || resist_neg >= budget) status = Status::kOutsideModel;
    // A drive that cannot hold the pose still gets a small positive limit, so that
    // callers can brake; the status tells them the pose is outside the model.
    const double floor = 1e-3 * budget / inertia;
    AxisLimits& lim = out->axis[i];
    lim.velocity = axis.rated_velocity;
    lim.accel_pos = std::min(robot_.drives.accel_cap[i], std::max(floor, (budget - resist_pos) / inertia));
    lim.accel_neg = std::min(robot_.drives.accel_cap[i], std::max(floor, (budget - resist_neg) / inertia));
    lim.jerk = std::min(robot_.drives.jerk_cap[i],
                        budget / (robot_.drives.torque_ramp_time[i] * inertia));
  }
  return status;
}

}  // namespace twin::limiter
