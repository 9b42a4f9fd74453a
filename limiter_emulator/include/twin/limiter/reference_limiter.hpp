// The reference Limiter: limits derived from MuJoCo's joint-space inertia and
// gravity torques at the current pose with the payload attached.
//
// Per axis i, with M_ii the diagonal of the joint-space inertia (armature included),
// g_i the torque that holds the arm against gravity (counterbalance subtracted) and
// tau_i the drive's effort limit:
//   budget     = effort_share * tau_i * (1 - derating_i * min(1, |v_i| / rated_i))
//   accel_pos  = min(cap, (budget - against_pos) / M_ii)
//   accel_neg  = min(cap, (budget - against_neg) / M_ii)
//   jerk       = min(jerk cap, budget / (torque_ramp_time_i * M_ii))
//   velocity   = rated velocity
// where against_pos is g_i when gravity resists a + acceleration and
// -gravity_credit * |g_i| when it helps: the controller only partly trusts gravity's
// help, since payload data entered on the pendant may be wrong. derating_i is
// the share of the torque a motor loses at rated speed (its torque-speed curve,
// 0 on the nominal cell), so the limits depend on the velocity as well as the pose.
#pragma once

#include <string>

#include "twin/limiter/limiter.hpp"
#include "twin/models/dynamics.hpp"

namespace twin::limiter {

class ReferenceLimiter final : public Limiter {
 public:
  struct Options {
    double effort_share = 0.9;    // torque reserved for inertia + gravity
    double gravity_credit = 0.5;  // share of gravity's help the controller uses
    JointVector torque_speed_derating{};  // share of the budget lost at rated velocity, 0..0.9
    bool IsValid(std::string* why) const;
  };

  // `model` is the robot with its payload (models::make_mjcf); it must outlive this.
  // Throws std::invalid_argument on bad options or a model without our axes.
  ReferenceLimiter(const mjModel* model, const models::RobotDescription& robot,
                   Options options);
  ReferenceLimiter(const mjModel* model, const models::RobotDescription& robot)
      : ReferenceLimiter(model, robot, Options{}) {}

  Status limits(const LimiterInput& state, Limits* out) override;
  const char* name() const override { return "reference"; }

  // The physics behind the last limits() call, for tests and reports.
  struct Physics {
    JointVector inertia{};  // M_ii
    JointVector gravity{};  // g_i after the counterbalance
  };
  const Physics& last_physics() const { return physics_; }

 private:
  models::AxisDynamics dynamics_;
  models::RobotDescription robot_;
  Options options_;
  Physics physics_;
};

}  // namespace twin::limiter
