// The reference Limiter's physics, pose by pose.
#include <gtest/gtest.h>

#include <cmath>

#include "mujoco_test_env.hpp"
#include "twin/limiter/reference_limiter.hpp"

namespace twin::limiter {
namespace {

class ReferenceLimiterTest : public twin::testing::MujocoTest {
 protected:
  Limits at(double payload_kg, const JointVector& q_deg) {
    const models::RobotDescription robot = models::load_default_robot();
    model_ = models::compile_mjcf(models::make_mjcf(robot, models::barbell_payload(payload_kg), {0.001, false}));
    ReferenceLimiter limiter(model_.get(), robot);
    LimiterInput in;
    for (int i = 0; i < kAxes; ++i) in.q[i] = models::from_kuka(i, q_deg[i]);
    Limits out;
    EXPECT_EQ(limiter.limits(in, &out), Status::kOk);
    physics_ = limiter.last_physics();
    return out;
  }
  models::ModelPtr model_;
  ReferenceLimiter::Physics physics_;
};

const JointVector kTransp{0, -139, 125, -180, -120, 30, -4000};

TEST_F(ReferenceLimiterTest, VelocityIsTheRatedOne) {
  const Limits l = at(76, kTransp);
  const double rated[] = {123, 115, 112, 179, 172, 219};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(l.axis[i].velocity * 180 / M_PI, rated[i], 1e-3);
  EXPECT_NEAR(l.axis[6].velocity, 1.96, 1e-12);
}

TEST_F(ReferenceLimiterTest, GravityMakesA2DirectionAware) {
  // Arm forward (A2 = -30): gravity pulls it down (+), so accelerating + is easier.
  const Limits l = at(176, {0, -30, 60, -180, -60, 30, -4000});
  std::printf("[ measured ] A2 a+ %.2f a- %.2f rad/s^2, holding torque %.0f N m\n", l.axis[1].accel_pos,
              l.axis[1].accel_neg, physics_.gravity[1]);
  EXPECT_LT(physics_.gravity[1], 0);
  EXPECT_GT(l.axis[1].accel_pos, l.axis[1].accel_neg * 1.05);
}

TEST_F(ReferenceLimiterTest, InertiaIncludesTheArmature) {
  at(0, kTransp);
  const models::RobotDescription robot = models::load_default_robot();
  for (int i = 0; i < kAxes; ++i) EXPECT_GT(physics_.inertia[i], robot.axes[i].armature);
}

TEST_F(ReferenceLimiterTest, RejectsBadOptionsAndInput) {
  const models::RobotDescription robot = models::load_default_robot();
  model_ = models::compile_mjcf(models::make_mjcf(robot, models::barbell_payload(0), {0.001, false}));
  ReferenceLimiter::Options o;
  o.effort_share = 1.5;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("effort_share"), std::string::npos);
  EXPECT_THROW(ReferenceLimiter(model_.get(), robot, o), std::invalid_argument);
  ReferenceLimiter limiter(model_.get(), robot);
  LimiterInput in;
  in.q[0] = std::nan("");
  Limits out;
  EXPECT_EQ(limiter.limits(in, &out), Status::kInvalidInput);
}

}  // namespace
}  // namespace twin::limiter
