// The sensor client without the twin: this program links twin_sensor_client and
// nothing of the sim, so that it builds at all shows a client on a real cell
// needs no twin; what the twin alone knows is refused in one line.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "twin/closed_loop/sensor_client.hpp"
#include "twin/models/robot.hpp"

namespace twin::app {
namespace {

PlannedMotion a1_motion() {
  PlannedMotion m;  // start and target only: what a real cell's user gives
  m.target[0] = 0.5;
  return m;
}

ClosedLoopSpec a1_spec(BoundsKind bounds, PlannerKind planner = PlannerKind::kSafeBrake) {
  ClosedLoopSpec spec;
  spec.motion.joints = {0};
  spec.bounds = bounds;
  spec.planner = planner;
  spec.model_dir = testing::TempDir() + "/no-models-here";
  return spec;
}

std::string refusal(const ClosedLoopSpec& spec) {
  try {
    StreamingPlanner plan(models::load_default_robot(), spec, a1_motion());
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(SensorClientWithoutTheTwin, OracleAndArtificialBoundsNeedTheTwin) {
  EXPECT_NE(refusal(a1_spec(BoundsKind::kOracle)).find("needs the twin"), std::string::npos);
  EXPECT_NE(refusal(a1_spec(BoundsKind::kArtificial, PlannerKind::kThesisOneStep)).find("needs the twin"),
            std::string::npos);
}

TEST(SensorClientWithoutTheTwin, RealBoundsComeFromTheModelsAndNameTheirFolder) {
  EXPECT_NE(refusal(a1_spec(BoundsKind::kReal)).find("no-models-here"), std::string::npos);
}

TEST(SensorClientWithoutTheTwin, DriveRefusesToStartWithoutAMotion) {
  DriveOptions o;
  o.listen = "127.0.0.1:0";
  EXPECT_THROW(run_drive(o), std::invalid_argument);
}

}  // namespace
}  // namespace twin::app
