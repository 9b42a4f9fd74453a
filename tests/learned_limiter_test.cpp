// The learned Limiter on the twin's own recordings: a small but real version of
// `twin evaluate` (A1 and A2 grids, the thesis's split) against the issue's
// targets, and the twin hosting the learned envelope as its Limiter: PTP motions
// held out of training last within 5 % of the reference Limiter's.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/core/checked_input.hpp"
#include "twin/closed_loop/model_store.hpp"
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
        spec.truth = sim::parse_truth(truth);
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

// The thesis's motion of `axis` in `pose`, its start and target.
void thesis_motion(const models::RobotDescription& robot, int axis, const std::string& pose, double payload,
                   sim::JointVector* start, sim::JointVector* target) {
  sim::ExperimentSpec spec;
  spec.joints = {axis};
  spec.pose = pose;
  spec.payload_kg = payload;
  sim::validate(robot, spec, start, target);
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
        sim::JointVector start, target;
        thesis_motion(robot(), axis, pose, payload, &start, &target);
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
          spec.bounds = app::BoundsKind::kReal;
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
      spec.bounds = app::BoundsKind::kReal;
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
      spec.bounds = app::BoundsKind::kReal;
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

// The cell written to `file`, as a --truth.
std::string write_cell_file(const sim::Cell& cell, const fs::path& file) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  const std::string text = sim::write_cell(cell);
  std::fwrite(text.data(), 1, text.size(), f);
  std::fclose(f);
  return "cell:" + file.string();
}

// On the cell the learner's model is, there is no inertia to add: A1's smallest
// nominal inertia is 12.4 N m per deg/s^2, the offset must stay under 1 % of it.
TEST_F(LearnedLimiter, OnTheNominalCellNoInertiaOffsetIsLearned) {
  for (int axis : {0, 1}) {
    const limiter::EnvelopeModel model = limiter::EnvelopeModel::load(limiter::envelope_path(models_dir(), axis));
    std::printf("[ measured ] nominal cell, %s inertia offset %.4f\n", models::axis_name(axis), model.inertia_offset());
    EXPECT_LT(std::abs(model.inertia_offset()), 0.12) << models::axis_name(axis);
  }
}

// The user's URDF as the learner's model: the shipped one with link_2 (the arm
// A1 swings) 1.7 times as heavy, written by the test with the meshes beside it.
std::string write_heavier_arm_urdf(const fs::path& dir) {
  fs::create_directories(dir);
  fs::copy(fs::path(models::models_dir()) / "assets", dir / "assets", fs::copy_options::recursive | fs::copy_options::skip_existing);
  std::string text = core::read_file(models::default_urdf_path(), core::kMaxConfigBytes, "URDF file");
  const std::string from = "<mass value=\"232\"/>";
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos);
  text.replace(at, from.size(), "<mass value=\"400\"/>");
  const std::string path = (dir / "heavy_arm.urdf").string();
  limiter::write_file_atomically(path, text);
  return path;
}

// --robot URDF: the dataset's dynamics, the envelope's fits and the planner's
// Limiter take the user's model; the truth keeps its own; models of one are never
// planned with the other.
TEST_F(LearnedLimiter, TheLearnersRobotModelIsTheUsersAndNeverMixedWithAnother) {
  const std::string urdf = write_heavier_arm_urdf(*dir_ / "user_robot");
  const auto user = std::make_shared<const models::RobotDescription>(models::load_learner_robot(urdf));
  limiter::DatasetOptions options;
  options.robot = user;
  const limiter::Dataset ours = limiter::build_dataset(data(), kA1);
  const limiter::Dataset theirs = limiter::build_dataset(data(), kA1, options);
  EXPECT_EQ(ours.hash, theirs.hash) << "the same recordings";
  EXPECT_EQ(theirs.robot.file, "heavy_arm.urdf");
  EXPECT_NE(ours.robot, theirs.robot);
  ASSERT_EQ(ours.motions.size(), theirs.motions.size());
  EXPECT_GT(theirs.motions[0].context.inertia, 1.05 * ours.motions[0].context.inertia) << "A1 swings a heavier arm";

  // The envelope differs: its torques are fitted through the other inertias, and
  // the inertia offset it identifies from the same recordings is another.
  const limiter::EnvelopeModel model = limiter::EnvelopeModel::train(theirs);
  const limiter::EnvelopeModel nominal = limiter::EnvelopeModel::load(limiter::envelope_path(models_dir(), kA1));
  std::printf("[ measured ] A1 inertia offset: %.3f with the heavier arm's URDF, %.3f with ours\n",
              model.inertia_offset(), nominal.inertia_offset());
  EXPECT_GT(std::abs(model.inertia_offset() - nominal.inertia_offset()), 0.5);
  double largest_change = 0;
  for (const limiter::DatasetMotion& m : theirs.motions) {
    if (!m.test) continue;
    limiter::Envelope a, b;
    ASSERT_EQ(model.predict(m.context, &a), limiter::Status::kOk);
    const limiter::DatasetMotion& same = ours.motions[&m - theirs.motions.data()];
    ASSERT_EQ(nominal.predict(same.context, &b), limiter::Status::kOk);
    for (int t = 0; t < limiter::kEnvelopeTargets; ++t)
      largest_change = std::max(largest_change, std::abs(a.peak[t] / b.peak[t] - 1));
  }
  std::printf("[ measured ] A1 test split: the envelopes' peaks differ by up to %.2f %%\n", 100 * largest_change);
  EXPECT_GT(largest_change, 1e-4);

  // Saved, it remembers its model; the store calls it stale for ours, naming both.
  const std::string folder = (*dir_ / "user_models").string();
  fs::create_directories(fs::path(limiter::envelope_path(folder, kA1)).parent_path());
  model.save(limiter::envelope_path(folder, kA1));
  EXPECT_EQ(limiter::EnvelopeModel::load(limiter::envelope_path(folder, kA1)).robot(), theirs.robot);
  const closed_loop::ModelState state = closed_loop::envelope_state(folder, ours, {});
  EXPECT_EQ(state.staleness, closed_loop::Staleness::kRobot);
  EXPECT_NE(state.describe().find("heavy_arm.urdf"), std::string::npos) << state.describe();
  EXPECT_NE(state.describe().find("kr210_r2700_extra.urdf"), std::string::npos) << state.describe();
  EXPECT_TRUE(closed_loop::envelope_state(folder, theirs, {}).fresh());

  // A Limiter (the planner's) on another model refuses, naming both.
  const models::Payload p = models::barbell_payload(76);
  try {
    limiter::LearnedLimiter mixed(robot(), p, limiter::load_envelope_set(folder));
    ADD_FAILURE() << "a Limiter mixed the user's envelope with our model";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("heavy_arm.urdf"), std::string::npos) << what;
    EXPECT_NE(what.find("kr210_r2700_extra.urdf"), std::string::npos) << what;
  }
  app::ClosedLoopSpec spec;
  spec.motion.joints = {kA1};
  spec.motion.pose = "transp";
  spec.motion.payload_kg = 76;
  spec.model_dir = models_dir();
  spec.robot_urdf = urdf;
  EXPECT_THROW(app::run_closed_loop(robot(), spec), std::invalid_argument) << "our models, the user's URDF";

  // Planned with the model it was trained with, against the truth (ours): held-out motions reached.
  spec.model_dir = folder;
  for (const std::string& pose : sim::pose_names()) {
    spec.motion.pose = pose;
    const app::ClosedLoopResult r = app::run_closed_loop(robot(), spec);
    std::printf("[ measured ] A1 %s 76 kg planned with the heavier arm's envelope: reached %d, stops %zu, ratio %.4f\n",
                pose.c_str(), r.reached, r.stops.size(), r.time_ratio);
    EXPECT_TRUE(r.reached) << pose << ": " << r.planner_result;
    EXPECT_TRUE(r.stops.empty()) << pose << ": " << (r.stops.empty() ? "" : r.stops[0].describe());
  }
}

// A1's grid recorded under a cell (Spec::cell()) and the envelope trained on it
// with the nominal model: the learner sees only its recordings. The truth is used
// here to record and to judge, never by the learner.
template <typename Spec>
class CellFixture : public twin::testing::MujocoTest {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("twin-" + std::string(Spec::kName) + "-test-" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    truth_ = new std::string(write_cell_file(Spec::cell(), *dir_ / "cell.json"));
    record_and_train(*dir_, {kA1}, Spec::kSeed, *truth_);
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
  inline static fs::path* dir_ = nullptr;
  inline static std::string* truth_ = nullptr;
};

// Drives that lose torque at speed, and an arm heavier than our model.
struct DeratedSpec {
  static constexpr const char* kName = "derated";
  static constexpr std::uint64_t kSeed = 300;
  static sim::Cell cell() {
    sim::Cell cell;
    cell.torque_speed_derating[kA1] = 0.15;
    cell.link_mass_scale["link_2"] = cell.link_inertia_scale["link_2"] = 1.1;
    cell.link_mass_scale["link_3"] = cell.link_inertia_scale["link_3"] = 1.1;
    return cell;
  }
};
using DeratedCell = CellFixture<DeratedSpec>;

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
      sim::JointVector start, target;
      thesis_motion(robot(), kA1, pose, payload, &start, &target);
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
      spec.bounds = app::BoundsKind::kReal;
      spec.model_dir = models_dir();
      spec.motion.truth = sim::parse_truth(*truth_);
      const app::ClosedLoopResult r = app::run_closed_loop(robot(), spec);
      SCOPED_TRACE(pose + " " + std::to_string(payload) + " kg");
      EXPECT_TRUE(r.reached) << r.planner_result;
      EXPECT_TRUE(r.stops.empty()) << (r.stops.empty() ? "" : r.stops[0].describe());
      EXPECT_LE(r.time_ratio, 1.05);
      std::printf("[ measured ] derated cell, A1 %s %3.0f kg: time ratio %.4f, largest share of a limit %.4f\n",
                  pose.c_str(), payload, r.time_ratio, r.max_limit_ratio);
    }
}

// A1's rotor 20 % heavier than ours (an inertia our model lacks at every pose),
// and a Limiter that leaves the motor 5 % of its torque (less than A1's friction
// takes at speed, so the motor saturates and the recorded jerk spikes where the
// axis catches up).
struct HeavyRotorSpec {
  static constexpr const char* kName = "heavy-rotor";
  static constexpr std::uint64_t kSeed = 500;
  static sim::Cell cell() {
    sim::Cell cell;
    cell.armature_scale[kA1] = 1.2;
    cell.effort_share = 0.95;
    return cell;
  }
};
using HeavyRotorCell = CellFixture<HeavyRotorSpec>;

TEST_F(HeavyRotorCell, TheEnvelopeIdentifiesTheMissingInertia) {
  const limiter::EnvelopeModel model = limiter::EnvelopeModel::load(limiter::envelope_path(models_dir(), kA1));
  // 20 % of the rotor's armature, per KUKA unit of acceleration (deg/s^2).
  const double truth = 0.2 * robot().axes[kA1].armature / models::kuka_per_si(kA1);
  std::printf("[ measured ] heavy rotor: A1 inertia offset learned %.3f, truth %.3f N m per deg/s^2\n",
              model.inertia_offset(), truth);
  EXPECT_GT(model.inertia_offset(), 0.75 * truth);
  EXPECT_LT(model.inertia_offset(), 1.25 * truth);
}

// The limits at poses no recording has (the test split's payloads; the arm folded
// as in transp with the wrist turned out as in conf2, between the recorded
// inertias) stay within the planners' margins of the truth, the jerk included.
TEST_F(HeavyRotorCell, TheLearnedLimitsHoldBetweenTheRecordedPoses) {
  limiter::EnvelopeSet envelopes = limiter::load_envelope_set(models_dir());
  for (double payload : {6.0, 76.0})
    for (double wrist : {-120.0, -60.0, 10.0}) {
      const models::Payload declared = models::barbell_payload(payload);
      sim::Truth truth(sim::parse_truth(*truth_), robot(), declared);
      limiter::LearnedLimiter learned(robot(), declared, envelopes);
      sim::JointVector start, target;
      thesis_motion(robot(), kA1, "transp", payload, &start, &target);
      start[4] = target[4] = models::from_kuka(4, wrist);
      ASSERT_EQ(learned.begin_motion(start, target), limiter::Status::kOk);
      limiter::LimiterInput at;
      at.q = start;
      limiter::Limits ours, real;
      ASSERT_EQ(learned.limits(at, &ours), limiter::Status::kOk);
      truth.limiter().limits(at, &real);
      const limiter::AxisLimits &o = ours.axis[kA1], &t = real.axis[kA1];
      SCOPED_TRACE(std::to_string(payload) + " kg, A5 at " + std::to_string(wrist) + " deg");
      std::printf("[ measured ] heavy rotor, %3.0f kg, A5 %4.0f: learned / true a+ %.4f, j %.4f\n", payload, wrist,
                  o.accel_pos / t.accel_pos, o.jerk / t.jerk);
      EXPECT_LE(o.accel_pos, 1.01 * t.accel_pos);
      EXPECT_LE(o.accel_neg, 1.01 * t.accel_neg);
      EXPECT_LE(o.jerk, 1.05 * t.jerk);
      EXPECT_GE(o.accel_pos, 0.9 * t.accel_pos);
      EXPECT_GE(o.jerk, 0.85 * t.jerk);
    }
}

}  // namespace
}  // namespace twin
