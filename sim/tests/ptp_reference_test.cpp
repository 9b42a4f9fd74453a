// The PTP against the reference Limiter on the real model: limits that change along
// the motion with gravity and, for synchronized motions, with the whole pose.
#include <gtest/gtest.h>

#include "mujoco_test_env.hpp"
#include "ptp_properties.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::sim {
namespace {

class PtpReferenceTest : public twin::testing::MujocoTest {
 protected:
  void check(double payload, const models::JointVector& from_kuka, const models::JointVector& to_kuka,
             double speed = 1.0) {
    const models::RobotDescription robot = models::load_default_robot();
    const models::ModelPtr model =
        models::compile_mjcf(models::make_mjcf(robot, models::barbell_payload(payload), {0.001, false}));
    limiter::ReferenceLimiter lim(model.get(), robot);
    JointVector start, target;
    for (int i = 0; i < kAxes; ++i) {
      start[i] = models::from_kuka(i, from_kuka[i]);
      target[i] = models::from_kuka(i, to_kuka[i]);
    }
    int checked = 0;
    testing::check_properties(start, target, lim, speed, &checked);
    std::printf("[ measured ] %d cycles at >= 98 %% of a limit (payload %g kg, speed %g %%)\n", checked, payload,
                speed * 100);
    EXPECT_GT(checked, 100);
  }
};

TEST_F(PtpReferenceTest, A2UnderGravityInConf1With176kg) {
  const PoseDefinition* pose = find_pose(1, "conf1");
  models::JointVector to = pose->position;
  to[1] = pose->target;
  check(176, pose->position, to);
  check(176, to, pose->position);
}

TEST_F(PtpReferenceTest, SevenAxesSynchronizedWith176kg) {
  check(176, {-90, -120, 110, -90, -60, -90, -4000}, {90, -60, 60, 90, 60, 90, -2000});
  check(76, {-90, -120, 110, -90, -60, -90, -4000}, {90, -60, 60, 90, 60, 90, -2000}, 0.5);
}

// A synchronized motion (A1, A2 and A3 from "conf2", 6 kg, found by plan-grid's
// random synchronized split) whose braking came to rest 1 % short of the target,
// where the limits are higher than those it braked under: it held a = 0 with a
// little velocity backwards and crept away for ever. It goes on to the target.
TEST_F(PtpReferenceTest, ABrakingThatRestsShortOfTheTargetGoesOnToIt) {
  const models::RobotDescription robot = models::load_default_robot();
  const models::ModelPtr model = models::compile_mjcf(models::make_mjcf(robot, models::barbell_payload(6), {0.001, false}));
  limiter::ReferenceLimiter lim(model.get(), robot);
  const models::JointVector from = {-90, -75, 40, -180, -25, 30, -4000}, to = {-105.412, -65.779, 38.351, -180, -25, 30, -4000};
  JointVector start, target;
  for (int i = 0; i < kAxes; ++i) start[i] = models::from_kuka(i, from[i]), target[i] = models::from_kuka(i, to[i]);
  PtpMotion motion(start, target, lim, PtpOptions{});
  CycleSetpoint sp;
  int cycles = 0;
  while (motion.step(&sp) == PtpStatus::kOk && cycles < 5000) ++cycles;
  EXPECT_LT(cycles, 500);  // 1.49 s is 372 cycles
  ASSERT_EQ(motion.step(&sp), PtpStatus::kFinished);
  for (int i = 0; i < kAxes; ++i) EXPECT_NEAR(sp.axis[i].q, target[i], 1e-12) << models::axis_name(i);
}

}  // namespace
}  // namespace twin::sim
