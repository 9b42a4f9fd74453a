#include "twin/models/dynamics.hpp"

#include <cmath>
#include <stdexcept>

namespace twin::models {

AxisDynamics::AxisDynamics(const RobotDescription& robot, const Payload& payload)
    : AxisDynamics(compile_mjcf(make_mjcf(robot, payload, {0.001, false}), "dynamics.xml"), robot) {}

AxisDynamics::AxisDynamics(const mjModel* model, const RobotDescription& robot) : AxisDynamics(ModelPtr(), robot) {
  attach(model);
}

AxisDynamics::AxisDynamics(ModelPtr owned, const RobotDescription& robot)
    : owned_(std::move(owned)), drives_(robot.drives) {
  if (owned_) attach(owned_.get());
}

void AxisDynamics::attach(const mjModel* model) {
  if (model == nullptr) throw std::invalid_argument("axis dynamics: no model");
  model_ = model;
  map_ = AxisMap::of(model_);
  data_.reset(mj_makeData(model_));
}

bool AxisDynamics::at(const JointVector& q, JointVector* inertia, JointVector* gravity) {
  for (double value : q)
    if (!std::isfinite(value)) return false;
  mjData* d = data_.get();
  for (int i = 0; i < kAxes; ++i) d->qpos[map_.qpos[i]] = q[i];
  // Gravity torque is the bias force at rest: zero velocity, then RNE without
  // acceleration. mj_crb adds the armature to the inertia's diagonal.
  mju_zero(d->qvel, model_->nv);
  mj_kinematics(model_, d);
  mj_comPos(model_, d);
  mj_crb(model_, d);
  mj_comVel(model_, d);
  mj_rne(model_, d, 0, d->qfrc_bias);
  for (int i = 0; i < kAxes; ++i) {
    const int dof = map_.dof[i];
    (*inertia)[i] = d->qM[model_->dof_Madr[dof]];
    (*gravity)[i] = d->qfrc_bias[dof] - (i == 1 ? counterbalance_torque(drives_, q[i]) : 0.0);
  }
  return true;
}

}  // namespace twin::models
