// What each axis's drive works against at a pose, at rest: the inertia it moves
// (the diagonal of the joint-space mass matrix, armature included) and the torque
// that holds the arm against gravity (A2's counterbalance subtracted).
//
// The Limiter caps torque, so an axis's acceleration limit is what is left of it
// after gravity, per unit of inertia, and its jerk limit scales with the inverse
// inertia: the reference Limiter is built on these, and the learned envelope uses
// them to carry what it saw at recorded poses to poses it never saw.
#pragma once

#include "twin/models/robot.hpp"

namespace twin::models {

class AxisDynamics {
 public:
  // Compiles its own physics-only model of the robot with this payload (throws as
  // compile_mjcf does).
  AxisDynamics(const RobotDescription& robot, const Payload& payload);
  // On `model` (the robot with its payload, models::make_mjcf), which must outlive
  // this. Throws if the model lacks our axes.
  AxisDynamics(const mjModel* model, const RobotDescription& robot);

  // At q (SI joint values): M_ii (kg m^2, kg for E1) and the holding torque g_i
  // (N m, N; g > 0 resists a + acceleration). Allocates nothing; false (and
  // nothing written) for a non-finite position.
  bool at(const JointVector& q, JointVector* inertia, JointVector* gravity);

 private:
  AxisDynamics(ModelPtr owned, const RobotDescription& robot);
  void attach(const mjModel* model);

  ModelPtr owned_;
  const mjModel* model_ = nullptr;
  DataPtr data_;
  AxisMap map_;
  DriveData drives_;
};

}  // namespace twin::models
