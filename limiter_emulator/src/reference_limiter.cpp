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
  return true;
}

ReferenceLimiter::ReferenceLimiter(const mjModel* model, const models::RobotDescription& robot,
                                   Options options)
    : model_(model), robot_(robot), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("reference limiter: " + why);
  if (model_ == nullptr) throw std::invalid_argument("reference limiter: no model");
  map_ = models::AxisMap::of(model_);
  data_.reset(mj_makeData(model_));
}

Status ReferenceLimiter::limits(const LimiterInput& state, Limits* out) {
  if (out == nullptr) return Status::kInvalidInput;
  mjData* d = data_.get();
  for (int i = 0; i < kAxes; ++i) {
    if (!std::isfinite(state.q[i])) return Status::kInvalidInput;
    d->qpos[map_.qpos[i]] = state.q[i];
  }
  // Gravity torque is the bias force at rest: zero velocity, then RNE without
  // acceleration. mj_crb adds the armature to the inertia's diagonal.
  mju_zero(d->qvel, model_->nv);
  mj_kinematics(model_, d);
  mj_comPos(model_, d);
  mj_crb(model_, d);
  mj_comVel(model_, d);
  mj_rne(model_, d, 0, d->qfrc_bias);

  Status status = Status::kOk;
  for (int i = 0; i < kAxes; ++i) {
    const int dof = map_.dof[i];
    const double inertia = d->qM[model_->dof_Madr[dof]];
    double gravity = d->qfrc_bias[dof];
    if (i == 1) gravity -= models::counterbalance_torque(robot_.drives, state.q[i]);
    physics_.inertia[i] = inertia;
    physics_.gravity[i] = gravity;

    const models::AxisData& axis = robot_.axes[i];
    const double budget = options_.effort_share * axis.effort;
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
