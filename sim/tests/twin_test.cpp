// The physics and servo: following error of the size the thesis measured.
#include <gtest/gtest.h>

#include <cmath>

#include "mujoco_test_env.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::sim {
namespace {

class TwinTest : public twin::testing::MujocoTest {};

TEST_F(TwinTest, FollowingErrorAtSpeedIsLikeTable2_3) {
  const models::RobotDescription robot = models::load_default_robot();
  ExperimentSpec spec;
  spec.joints = {0};
  spec.pose = "transp";
  spec.payload_kg = 76;
  const ExperimentResult r = run_experiment(robot, spec);
  double worst = 0, at_speed = 0;
  int n_speed = 0;
  for (size_t k = 0; k < r.program.time.size(); ++k) {
    const CycleSetpoint& c = r.program.commanded[k];
    const double cmd = c.at(0, c.pieces * c.piece_duration).q;
    const double err = std::abs(cmd - r.program.measured[k][0]) * 180 / M_PI;
    worst = std::max(worst, err);
    if (std::abs(c.axis[0].v) > 0.95 * robot.axes[0].rated_velocity && std::abs(c.axis[0].a) < 1e-2) {
      at_speed += err;
      ++n_speed;
    }
  }
  ASSERT_GT(n_speed, 10);
  at_speed /= n_speed;
  std::printf("[ measured ] A1 following error at rated speed %.4f deg (mean of %d cycles), worst %.4f deg\n",
              at_speed, n_speed, worst);
  EXPECT_GT(at_speed, 0.005);
  EXPECT_LT(at_speed, 0.03);
  EXPECT_LT(worst, 0.1);
}

// The Python module's Limiter.along() begins each PTP where the controller did.
TEST_F(TwinTest, AnExperimentSaysWhereEachOfItsTwoPtpsEnded) {
  const models::RobotDescription robot = models::load_default_robot();
  ExperimentSpec spec;
  spec.joints = {5};
  const ExperimentResult r = run_experiment(robot, spec);
  ASSERT_EQ(r.step_end.size(), 2u);
  EXPECT_EQ(r.step_end.back(), r.program.time.size());
  ASSERT_LT(r.step_end[0], r.step_end[1]);
  // The last cycle of the out PTP's rest holds the target; the next one leaves it.
  const CycleSetpoint& held = r.program.commanded[r.step_end[0] - 1];
  const CycleSetpoint& left = r.program.commanded[r.step_end[0] + 1];
  EXPECT_DOUBLE_EQ(held.axis[5].q, r.target[5]);
  EXPECT_EQ(held.axis[5].v, 0.0);
  EXPECT_NE(left.axis[5].v, 0.0);
}

}  // namespace
}  // namespace twin::sim
