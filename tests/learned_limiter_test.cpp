// The learned Limiter on the twin's own recordings: a small but real version of
// `twin evaluate` (A1 and A2 grids, the thesis's split) against the issue's
// targets, and the twin hosting the learned envelope as its Limiter: PTP motions
// held out of training last within 5 % of the reference Limiter's.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "closed_loop.hpp"
#include "mujoco_test_env.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/learned_limiter.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/limiter/training.hpp"
#include "twin/sim/cell.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/truth.hpp"
#include "twin/sim/ptp.hpp"
#include "twin/sim/twin.hpp"

namespace twin {
namespace {

namespace fs = std::filesystem;

// The thesis's grid of `axes` recorded under `truth` into DIR/data/<AXIS>/, and
// their envelopes trained (the nominal model) into DIR/models.
void record_and_train(const fs::path& dir, const std::vector<int>& axes, std::uint64_t seed, const std::string& truth) {
  const models::RobotDescription robot = models::load_default_robot();
  for (int axis : axes)
    for (const std::string& pose : sim::pose_names())
      for (double payload : sim::grid_payloads(pose)) {
        sim::ExperimentSpec spec;
        spec.joints = {axis};
        spec.pose = pose;
        spec.payload_kg = payload;
        spec.seed = ++seed;
        spec.limiter = truth;
        char name[64];
        std::snprintf(name, sizeof name, "%s_%03.0fkg.csv", pose.c_str(), payload);
        const fs::path file = dir / "data" / models::axis_name(axis) / name;
        fs::create_directories(file.parent_path());
        limiter::write_recording(file.string(), sim::run_experiment(robot, spec).recording);
      }
  for (int axis : axes) {
    const std::string path = limiter::envelope_path((dir / "models").string(), axis);
    fs::create_directories(fs::path(path).parent_path());
    limiter::EnvelopeModel::train(limiter::build_dataset((dir / "data").string(), axis)).save(path);
  }
}

class LearnedLimiter : public twin::testing::MujocoTest {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("twin-learned-test-" + std::to_string(::getpid())));
    record_and_train(*dir_, {0, 1}, 100, "reference");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static const models::RobotDescription& robot() {
    static const models::RobotDescription r = models::load_default_robot();
    return r;
  }
  static std::string data() { return (*dir_ / "data").string(); }
  static std::string models_dir() { return (*dir_ / "models").string(); }
  static fs::path* dir_;
};
fs::path* LearnedLimiter::dir_ = nullptr;

TEST_F(LearnedLimiter, XgboostMeetsTheTestSplitTargetsAndNeverLosesToLinear) {
  const double target_pct[] = {0.5, 0.1, 0.25};  // v, a, j test MAE %, the targets
  for (int axis : {0, 1}) {
    const limiter::Dataset d = limiter::build_dataset(data(), axis);
    const limiter::TrainingOptions options;
    const auto xgb = limiter::train_predictor(limiter::ModelKind::kXgb, d, d.rows(false), options);
    const auto linear = limiter::train_predictor(limiter::ModelKind::kLinear, d, d.rows(false), options);
    const limiter::SplitErrors e = limiter::evaluate_predictor(*xgb, d, d.rows(true));
    const limiter::SplitErrors l = limiter::evaluate_predictor(*linear, d, d.rows(true));
    for (int q = 0; q < limiter::kQuantities; ++q) {
      std::printf("[ measured ] %s %s test MAE: xgb %.4f %% (linear %.4f %%), target <= %.2f %%\n",
                  models::axis_name(axis), limiter::quantity_name(q), e.quantity[q].mae_pct, l.quantity[q].mae_pct,
                  target_pct[q]);
      EXPECT_LE(e.quantity[q].mae_pct, target_pct[q]);
      EXPECT_LE(e.quantity[q].mae, l.quantity[q].mae * 1.02) << "xgb no worse than linear";
    }
  }
}

// PTP duration (cycles) from start to target under a Limiter.
int ptp_cycles(const sim::JointVector& start, const sim::JointVector& target, limiter::Limiter& limiter) {
  sim::PtpMotion motion(start, target, limiter, sim::PtpOptions{});
  EXPECT_EQ(motion.status(), sim::PtpStatus::kOk) << motion.error();
  sim::CycleSetpoint setpoint;
  int cycles = 0;
  while (motion.step(&setpoint) == sim::PtpStatus::kOk && cycles < 100000) ++cycles;
  return cycles;
}

TEST_F(LearnedLimiter, TheTwinHostsTheLearnedEnvelopeWithinFivePercentOfTheReference) {
  const limiter::EnvelopeSet envelopes = limiter::load_envelope_set(models_dir());
  // Test payloads only: motions no envelope was trained on.
  for (int axis : {0, 1})
    for (const std::string& pose : sim::pose_names())
      for (double payload : {6.0, 76.0}) {
        sim::ExperimentSpec spec;
        spec.joints = {axis};
        spec.pose = pose;
        spec.payload_kg = payload;
        sim::JointVector start, target;
        sim::validate(robot(), spec, &start, &target);
        const models::Payload p = models::barbell_payload(payload);
        sim::Twin twin(robot(), p);
        limiter::ReferenceLimiter reference(twin.model(), robot());
        limiter::LearnedLimiter learned(robot(), p, envelopes);
        for (const auto& [from, to] : {std::pair{start, target}, std::pair{target, start}}) {
          const int ref = ptp_cycles(from, to, reference);
          const int ours = ptp_cycles(from, to, learned);
          const double ratio = static_cast<double>(ours) / ref;
          std::printf("[ measured ] %s %s %3.0f kg: PTP %d cycles (reference) vs %d (learned), ratio %.4f\n",
                      models::axis_name(axis), pose.c_str(), payload, ref, ours, ratio);
          EXPECT_NEAR(ratio, 1.0, 0.05);
        }
      }
}

// The target, small but real: the test split of A1 and A2, real state
// update with the learned envelope, two seeds each.
TEST_F(LearnedLimiter, SafeBrakeOnTheLearnedEnvelopeReachesEveryHeldOutMotion) {
  int runs = 0;
  double worst = 0;
  for (int axis : {0, 1})
    for (const std::string& pose : sim::pose_names())
      for (double payload : {6.0, 76.0})
        for (std::uint64_t seed = 1; seed <= 2; ++seed) {
          app::ClosedLoopSpec spec;
          spec.motion.joints = {axis};
          spec.motion.pose = pose;
          spec.motion.payload_kg = payload;
          spec.motion.seed = seed;
          spec.bounds = "real";
          spec.model_dir = models_dir();
          const app::ClosedLoopResult r = app::run_closed_loop(robot(), spec);
          SCOPED_TRACE(std::string(models::axis_name(axis)) + " " + pose + " " + std::to_string(payload));
          EXPECT_TRUE(r.reached) << r.planner_result;
          EXPECT_TRUE(r.stops.empty()) << (r.stops.empty() ? "" : r.stops[0].describe());
          EXPECT_LE(r.time_ratio, 1.05);
          EXPECT_LT(r.final_error, 1e-3);
          worst = std::max(worst, r.time_ratio);
          ++runs;
        }
  std::printf("[ measured ] safe-brake on the learned envelope: %d held-out runs, worst time ratio %.4f\n", runs, worst);
}

// Motions off the grid: started mid-range (a client restarted mid-motion plans
// from where the robot stands), where the envelope extrapolates in the geometry.
// The first is the one that used to end in a controlled stop (A2 acceleration
// 1.022x the limit).
TEST_F(LearnedLimiter, SafeBrakeOnTheLearnedEnvelopeStaysUnderTheLimitsOffTheGrid) {
  struct Motion {
    int axis;
    const char* pose;
    double payload, start, target;
  };
  for (const Motion& m : {Motion{1, "conf1", 76, -44.817598, -20}, Motion{1, "conf2", 76, -68.9803, -89.6725},
                          Motion{1, "conf2", 76, -64.5111, -79.9607}, Motion{1, "transp", 6, -100, -60},
                          Motion{0, "conf1", 76, 40, -90}, Motion{0, "transp", 6, -20, 150}})
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      app::ClosedLoopSpec spec;
      spec.motion.joints = {m.axis};
      spec.motion.pose = m.pose;
      spec.motion.payload_kg = m.payload;
      spec.motion.start_kuka = {m.start};
      spec.motion.target_kuka = {m.target};
      spec.motion.seed = seed;
      spec.bounds = "real";
      spec.model_dir = models_dir();
      const app::ClosedLoopResult r = app::run_closed_loop(robot(), spec);
      SCOPED_TRACE(std::string(models::axis_name(m.axis)) + " " + m.pose + " " + std::to_string(m.payload) + " kg " +
                   std::to_string(m.start) + " -> " + std::to_string(m.target) + " seed " + std::to_string(seed));
      EXPECT_TRUE(r.reached) << r.planner_result;
      EXPECT_TRUE(r.stops.empty()) << (r.stops.empty() ? "" : r.stops[0].describe());
      EXPECT_LT(r.max_limit_ratio, 1.0);
      std::printf("[ measured ] off the grid: %s %s %3.0f kg %g -> %g seed %d: time ratio %.4f, largest share of a "
                  "limit %.4f\n",
                  models::axis_name(m.axis), m.pose, m.payload, m.start, m.target, static_cast<int>(seed), r.time_ratio,
                  r.max_limit_ratio);
    }
}

// A synchronized A1 + A2 motion: A2 stretches the arm, so A1's limits fall along
// the way. The envelope of the start pose alone let A1 run 14 % over its true jerk
// limit at the end; the smallest over poses along the path holds.
TEST_F(LearnedLimiter, SafeBrakeOnTheLearnedEnvelopeHoldsForSynchronizedMotions) {
  for (double payload : {6.0, 76.0, 176.0})
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      app::ClosedLoopSpec spec;
      spec.motion.joints = {0, 1};
      spec.motion.pose = "transp";
      spec.motion.target_kuka = {90, -60};
      spec.motion.payload_kg = payload;
      spec.motion.seed = seed;
      spec.bounds = "real";
      spec.model_dir = models_dir();
      const app::ClosedLoopResult r = app::run_closed_loop(robot(), spec);
      SCOPED_TRACE(std::to_string(payload) + " kg, seed " + std::to_string(seed));
      EXPECT_TRUE(r.reached) << r.planner_result;
      EXPECT_TRUE(r.stops.empty()) << (r.stops.empty() ? "" : r.stops[0].describe());
      EXPECT_LT(r.max_limit_ratio, 1.0) << r.max_limit;
      EXPECT_LE(r.time_ratio, 1.10);
    }
}

// The learned limits follow the pose along a synchronized motion as the
// reference's do: A1's inertia grows as A2 stretches the arm (to a pose no
// recording has), A2's gravity torque changes along its own travel.
TEST_F(LearnedLimiter, TheLearnedLimitsFollowTheReferenceAlongASynchronizedMotion) {
  const models::Payload p = models::barbell_payload(76);
  sim::Twin twin(robot(), p);
  limiter::ReferenceLimiter reference(twin.model(), robot());
  limiter::LearnedLimiter learned(robot(), p, limiter::load_envelope_set(models_dir()));
  sim::ExperimentSpec spec;
  spec.joints = {0, 1};
  spec.pose = "transp";
  spec.target_kuka = {90, -60};
  sim::JointVector start, target;
  sim::validate(robot(), spec, &start, &target);
  ASSERT_EQ(learned.begin_motion(start, target), limiter::Status::kOk);
  limiter::Limits first, last;
  constexpr int kPoints = 33;
  for (int k = 0; k < kPoints; ++k) {
    limiter::LimiterInput at;
    for (int i = 0; i < models::kAxes; ++i) at.q[i] = start[i] + (target[i] - start[i]) * k / (kPoints - 1.0);
    limiter::Limits ours, truth;
    ASSERT_EQ(learned.limits(at, &ours), limiter::Status::kOk);
    reference.limits(at, &truth);
    for (int axis : {0, 1}) {
      const limiter::AxisLimits &o = ours.axis[axis], &t = truth.axis[axis];
      SCOPED_TRACE(std::string(models::axis_name(axis)) + " at point " + std::to_string(k));
      // Under the reference but for the jerk's few %, which the planners' jerk
      // margin (90 %) takes, and not far under it.
      EXPECT_LE(o.accel_pos, 1.01 * t.accel_pos);
      EXPECT_LE(o.accel_neg, 1.01 * t.accel_neg);
      EXPECT_LE(o.jerk, 1.05 * t.jerk);
      EXPECT_GE(o.accel_pos, 0.6 * t.accel_pos);
      EXPECT_GE(o.accel_neg, 0.6 * t.accel_neg);
      EXPECT_GE(o.jerk, 0.85 * t.jerk);
    }
    if (k == 0) first = ours;
    last = ours;
  }
  EXPECT_LT(last.axis[0].jerk, 0.8 * first.axis[0].jerk);
  EXPECT_NE(last.axis[1].accel_pos, first.axis[1].accel_pos);
}

TEST_F(LearnedLimiter, ChosenByName) {
  const models::Payload p = models::barbell_payload(76);
  const auto named = [&](const std::string& name) {
    return sim::Truth(sim::parse_truth(name, "--limiter"), robot(), p).limiter().name();
  };
  EXPECT_STREQ(named("reference"), "reference");
  EXPECT_STREQ(named("learned:" + models_dir()), "learned");
  for (const std::string bad : {"physics", "learned:", "learned:/nonexistent/folder", "cell:/nonexistent.json"}) {
    try {
      named(bad);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--limiter", 0), 0u) << e.what();
    }
  }
  // A learned Limiter asked before any motion, or for an axis it has no model of.
  limiter::LearnedLimiter learned(robot(), p, limiter::load_envelope_set(models_dir()));
  limiter::Limits limits;
  EXPECT_EQ(learned.limits({}, &limits), limiter::Status::kOutsideModel);
  sim::JointVector start{}, target{};
  target[models::kE1] = 1.0;
  EXPECT_EQ(learned.begin_motion(start, target), limiter::Status::kOutsideModel);
}

constexpr int kA1 = 0;

// A cell whose drives lose torque at speed (and whose arm is heavier than our
// model): the learner sees only its recordings and the nominal model. The truth
// is used here to record and to judge, never by the learner.
class DeratedCell : public twin::testing::MujocoTest {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("twin-derated-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    sim::Cell cell;
    cell.torque_speed_derating[kA1] = 0.15;
    cell.link_mass_scale["link_2"] = cell.link_inertia_scale["link_2"] = 1.1;
    cell.link_mass_scale["link_3"] = cell.link_inertia_scale["link_3"] = 1.1;
    const std::string file = (*dir_ / "cell.json").string();
    std::FILE* f = std::fopen(file.c_str(), "w");
    const std::string text = sim::write_cell(cell);
    std::fwrite(text.data(), 1, text.size(), f);
    std::fclose(f);
    truth_ = new std::string("cell:" + file);
    record_and_train(*dir_, {kA1}, 300, *truth_);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete truth_;
  }
  static const models::RobotDescription& robot() {
    static const models::RobotDescription r = models::load_default_robot();
    return r;
  }
  static std::string models_dir() { return (*dir_ / "models").string(); }
  static fs::path* dir_;
  static std::string* truth_;
};
fs::path* DeratedCell::dir_ = nullptr;
std::string* DeratedCell::truth_ = nullptr;

TEST_F(DeratedCell, TheEnvelopeLearnsTheLossAtSpeedAndStaysUnderTheTruth) {
  const double rated = robot().axes[kA1].rated_velocity;
  const limiter::EnvelopeModel model = limiter::EnvelopeModel::load(limiter::envelope_path(models_dir(), kA1));
  // 15 % of the budget at rated speed, per deg/s: learned from the plateaus, on
  // the safe side and not far.
  const double truth_loss = 0.15 / models::to_kuka(kA1, rated);
  std::printf("[ measured ] A1 speed loss: learned %.4g per deg/s, truth %.4g\n", model.speed_loss(), truth_loss);
  EXPECT_GE(model.speed_loss(), 0.97 * truth_loss);
  EXPECT_LE(model.speed_loss(), 1.3 * truth_loss);
  for (const std::string& pose : sim::pose_names())
    for (double payload : {6.0, 76.0}) {  // the test split: no recording has them
      sim::ExperimentSpec spec;
      spec.joints = {kA1};
      spec.pose = pose;
      spec.payload_kg = payload;
      sim::JointVector start, target;
      sim::validate(robot(), spec, &start, &target);
      const models::Payload declared = models::barbell_payload(payload);
      sim::Truth truth(sim::parse_truth(*truth_), robot(), declared);
      limiter::LearnedLimiter learned(robot(), declared, limiter::load_envelope_set(models_dir()));
      ASSERT_EQ(learned.begin_motion(start, target), limiter::Status::kOk);
      for (double share : {0.0, 0.5, 1.0}) {
        limiter::LimiterInput at;
        at.q = start;
        at.v[kA1] = share * rated;
        limiter::Limits ours, real;
        ASSERT_EQ(learned.limits(at, &ours), limiter::Status::kOk);
        truth.limiter().limits(at, &real);
        const limiter::AxisLimits &o = ours.axis[kA1], &t = real.axis[kA1];
        SCOPED_TRACE(pose + " " + std::to_string(payload) + " kg at " + std::to_string(share) + " x rated");
        // As along the grid's motions (above): within the planners' margins at
        // every speed. At rated speed the truth is 15 % under its limit at rest,
        // so a learner that kept the plateau's first acceleration fails here.
        EXPECT_LE(o.accel_pos, 1.01 * t.accel_pos);
        EXPECT_LE(o.accel_neg, 1.01 * t.accel_neg);
        EXPECT_LE(o.jerk, 1.05 * t.jerk);
        EXPECT_GE(o.accel_pos, 0.9 * t.accel_pos);
        EXPECT_GE(o.accel_neg, 0.9 * t.accel_neg);
      }
    }
}

// The controller stops a command over its true limit: safe-brake on the learned
// envelope must not ride the acceleration it saw at low speed into high speed.
TEST_F(DeratedCell, SafeBrakeOnTheLearnedEnvelopeCausesNoStop) {
  for (const std::string& pose : sim::pose_names())
    for (double payload : {6.0, 76.0}) {
      app::ClosedLoopSpec spec;
      spec.motion.joints = {kA1};
      spec.motion.pose = pose;
      spec.motion.payload_kg = payload;
      spec.bounds = "real";
      spec.model_dir = models_dir();
      spec.truth = *truth_;
      const app::ClosedLoopResult r = app::run_closed_loop(robot(), spec);
      SCOPED_TRACE(pose + " " + std::to_string(payload) + " kg");
      EXPECT_TRUE(r.reached) << r.planner_result;
      EXPECT_TRUE(r.stops.empty()) << (r.stops.empty() ? "" : r.stops[0].describe());
      EXPECT_LE(r.time_ratio, 1.05);
      std::printf("[ measured ] derated cell, A1 %s %3.0f kg: time ratio %.4f, largest share of a limit %.4f\n",
                  pose.c_str(), payload, r.time_ratio, r.max_limit_ratio);
    }
}

}  // namespace
}  // namespace twin
