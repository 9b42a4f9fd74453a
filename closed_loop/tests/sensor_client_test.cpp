// The sensor client without the twin: this program links twin_sensor_client and
// nothing of the sim, so that it builds at all shows a client on a real cell
// needs no twin; what the twin alone knows is refused in one line.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "twin/closed_loop/sensor_client.hpp"
#include "twin/limiter/bounds_predictor.hpp"
#include "twin/models/robot.hpp"
#include "twin/planner/function_bounds.hpp"

namespace twin::app {
namespace {

using models::JointVector;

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

// A predictor under trial stands in for --bounds: no model is asked for, and
// what it throws stops the planner and is kept, not thrown through it.
TEST(SensorClientWithoutTheTwin, ACallersBoundsSourceReplacesTheModels) {
  planner::FunctionBounds bounds([](const JointVector&, const JointVector&, limiter::Limits* out) {
    for (int i = 0; i < models::kAxes; ++i) out->axis[i] = {60, 150, 150, 1500};  // deg/s^n
  });
  StreamingPlanner plan(models::load_default_robot(), a1_spec(BoundsKind::kReal), a1_motion(), &bounds);
  JointVector command{};
  for (int k = 0; k < 5000 && plan.step(&command) == planner::Result::kWorking; ++k) {
  }
  EXPECT_EQ(plan.result(), planner::Result::kFinished);
  EXPECT_NEAR(command[0], a1_motion().target[0], 1e-9);
  EXPECT_GT(bounds.calls(), 0);

  planner::FunctionBounds broken([](const JointVector&, const JointVector&, limiter::Limits*) {
    throw std::runtime_error("predictor failed");
  });
  StreamingPlanner failed(models::load_default_robot(), a1_spec(BoundsKind::kReal), a1_motion(), &broken);
  EXPECT_EQ(failed.step(&command), planner::Result::kBoundsFailed);
  EXPECT_EQ(command, a1_motion().start);
  EXPECT_THROW(broken.rethrow_error(), std::runtime_error);
  EXPECT_NE(failed.bounds_failure().find("the caller's bounds failed"), std::string::npos) << failed.bounds_failure();
  EXPECT_EQ(plan.bounds_failure(), "");
}

// A source that fails mid-motion (follow asks it every cycle; safe-brake reads
// its limits once): the planner stops, and what it says names the cycle, the
// call and the pose it failed at, in one line.
TEST(SensorClientWithoutTheTwin, ABoundsFailureNamesWhereItHappened) {
  int calls = 0, fail_after = 1 << 30;
  planner::FunctionBounds fails_later([&](const JointVector&, const JointVector&, limiter::Limits* out) {
    if (++calls > fail_after) throw std::runtime_error("predictor failed");
    for (int i = 0; i < models::kAxes; ++i) out->axis[i] = {60, 150, 150, 1500};
  });
  StreamingPlanner plan(models::load_default_robot(), a1_spec(BoundsKind::kReal, PlannerKind::kFollow), a1_motion(),
                        &fails_later);
  fail_after = calls + 100;  // what the planner's begin asked, and some cycles
  JointVector command{};
  int cycles = 0;
  while (cycles < 5000 && plan.step(&command) == planner::Result::kWorking) ++cycles;
  ASSERT_EQ(plan.result(), planner::Result::kBoundsFailed);
  ASSERT_GT(cycles, 0) << "the source failed before the motion began";
  const std::string why = plan.bounds_failure();
  EXPECT_EQ(why.find('\n'), std::string::npos) << why;
  EXPECT_NE(why.find("the caller's bounds failed at cycle " + std::to_string(cycles + 1)), std::string::npos) << why;
  EXPECT_NE(why.find("limits gave \"invalid input\" at A1 "), std::string::npos) << why;
  std::printf("[ message  ] %s\n", why.c_str());
  EXPECT_THROW(require_bounds_held(why), std::runtime_error);
  EXPECT_NO_THROW(require_bounds_held(""));
}

// A model that answers, with a jerk of 0: the planner cannot use it, and the
// failure names the axis and the value (the robot never moved, silently, before).
TEST(SensorClientWithoutTheTwin, AnUnusableLimitIsNamed) {
  planner::FunctionBounds no_jerk([](const JointVector&, const JointVector&, limiter::Limits* out) {
    for (int i = 0; i < models::kAxes; ++i) out->axis[i] = {60, 150, 150, i == 0 ? 0.0 : 1500.0};
  });
  StreamingPlanner plan(models::load_default_robot(), a1_spec(BoundsKind::kReal), a1_motion(), &no_jerk);
  JointVector command{};
  EXPECT_EQ(plan.step(&command), planner::Result::kBoundsFailed);
  EXPECT_NE(plan.bounds_failure().find("before the first cycle: limits gave A1's jerk 0 deg/s^3 (not finite and > 0) at A1 0.000"),
            std::string::npos)
      << plan.bounds_failure();
}

// A next-sample model whose answer no drive reaches (a base far off, the trees
// none): the planner gets no bound from it, stops, and says where. The file
// itself is plausible (its target scales are under A1's rated values).
TEST(SensorClientWithoutTheTwin, ANextSampleAnswerPastTheRobotsLimitsStopsThePlanner) {
  limiter::ModelInfo info;
  info.kind = limiter::ModelKind::kXgbConservative;
  info.axis = 0;
  info.features = limiter::feature_names(0);
  info.target_scale = {100, 1000, 10000};
  limiter::LinearParameters base;
  base.scale.fill(1);
  base.intercept = {1e6, 0, 0};  // deg/s
  ClosedLoopSpec spec = a1_spec(BoundsKind::kReal, PlannerKind::kThesisOneStep);
  std::filesystem::create_directories(spec.model_dir + "/xgb_conservative");
  limiter::save_predictor(limiter::model_path(spec.model_dir, limiter::ModelKind::kXgbConservative, 0),
                          *limiter::make_forest_predictor(info, base, {}));
  StreamingPlanner plan(models::load_default_robot(), spec, a1_motion());
  JointVector command{};
  EXPECT_EQ(plan.step(&command), planner::Result::kBoundsFailed);
  EXPECT_NE(plan.bounds_failure().find("the conservative next-sample models in " + spec.model_dir +
                                       " failed at cycle 1 (t = 0.004 s): next_bounds gave \"state outside the model's range\""),
            std::string::npos)
      << plan.bounds_failure();
  std::filesystem::remove_all(spec.model_dir);
}

TEST(SensorClientWithoutTheTwin, DriveRefusesToStartWithoutAMotion) {
  DriveOptions o;
  o.listen = "127.0.0.1:0";
  EXPECT_THROW(run_drive(o), std::invalid_argument);
}

}  // namespace
}  // namespace twin::app
