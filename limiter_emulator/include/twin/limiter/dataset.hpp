// The learning dataset of one actuated axis: thesis table 3-2's features and the
// next sample's v, a, j as targets (thesis eq. 3-1, B(k+1) = f(x(k); p_m)).
//
// A dataset is built from a folder of recordings, DIR/<AXIS>/*.csv, each with one
// axis moving (what `twin record-grid` writes, or a real cell's recordings in the
// same format). Every motion in a recording (a run of samples where the axis
// moves, with the rest sample on either side) gives one row per sample k: the
// features at k and the targets at k + 1. Profiles come from time-derivation
// (derivation.hpp, FFD + zero-phase Butterworth by default).
//
// Units are KUKA's (deg or mm, per s^n), as in the recordings and the thesis's
// tables. v, a and j (state features and targets alike) are multiplied by the
// target factor: the direction of motion (+1 or -1), so that every motion is
// learned as one towards +, and, with the payload transform (eq. 3-2) on, by
// n_pw = 1 - 0.9 * payload / 210. A prediction divides by the factor to give the
// bound. Without the direction, a model at rest cannot tell which way to start.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "twin/limiter/derivation.hpp"
#include "twin/models/dynamics.hpp"
#include "twin/models/robot.hpp"

namespace twin::limiter {

enum Quantity { kVelocity = 0, kAcceleration = 1, kJerk = 2 };
constexpr int kQuantities = 3;
const char* quantity_name(int quantity);  // "v", "a", "j"

// Table 3-2, in this order: payload, start, travelled distance, progress, v, a, j,
// the six other axes' positions, tool inertia x/y/z (eq. 2-1), tool CoM x/y/z;
// then four of ours: the distance still to go (towards +) and the deceleration that
// would stop there, v^2 / (2 |to go|), which tell when braking begins; the jerk
// one sample earlier, whose trend the next jerk continues; and the program's
// speed level (1 = 100 %), constant on the thesis's grid.
constexpr int kFeatures = 23;
constexpr int kProgressFeature = 3;  // (q - start) / distance
constexpr int kStateFeature = 4;  // index of v; a and j follow
using FeatureVector = std::array<double, kFeatures>;
// The names for a dataset of `axis` (e.g. "q_A2" for the other axes).
std::vector<std::string> feature_names(int axis);

// Eq. 3-2, with the rated payload of 210 kg.
double normalized_payload(double payload_kg);
// See above; from a feature vector it reads the payload and the distance.
double target_factor(double payload_kg, double distance, bool payload_transform);

// What stays constant over one motion (p_m of eq. 3-1), KUKA units.
struct MotionContext {
  int axis = 0;
  double payload_kg = 0;
  double start = 0;     // the moving axis's start
  double distance = 0;  // target - start, signed
  models::JointVector pose_kuka{};  // all axes; the moving axis's entry is unused
  Eigen::Vector3d tool_inertia = Eigen::Vector3d::Zero();
  Eigen::Vector3d tool_com = Eigen::Vector3d::Zero();
  double speed = 1;  // the program's speed level, fraction
  // What the moving axis's drive works against (models::AxisDynamics, SI) with
  // the others at pose_kuka and the payload: its inertia, and its holding torque
  // at kGravitySamples positions evenly from start to target
  // (fill_motion_dynamics). The envelope carries its a and j peaks across poses
  // by them.
  static constexpr int kGravitySamples = 9;
  double inertia = 0;
  std::array<double, kGravitySamples> gravity{};
};

// Fills the two above from the rest of `context`; false for non-finite positions.
bool fill_motion_dynamics(models::AxisDynamics* dynamics, MotionContext* context);

// The moving axis's state at sample k (KUKA units), and its jerk at k - 1.
struct AxisState {
  double q = 0, v = 0, a = 0, j = 0;
  double j_previous = 0;
};

// The features at that state. No allocation.
void make_features(const MotionContext& context, bool payload_transform, const AxisState& state, FeatureVector* out);

struct DatasetOptions {
  DerivationOptions derivation;
  bool payload_transform = true;              // eq. 3-2, on as the thesis found it better
  std::vector<double> test_payloads = {6, 76};  // table 3-1
  bool all_test = false;  // every motion in the test split: recordings held out whole (another tool's)
  double dt_s = 0.004;                        // recordings with another sample time are refused
  // A sample is moving when |v| exceeds this share of the recording's largest |v|.
  double moving_share = 0.002;
  // The learner's rigid-body model the motions' inertia and gravity come from
  // (models::load_learner_robot); null: the shipped one.
  std::shared_ptr<const models::RobotDescription> robot;
  bool IsValid(std::string* why) const;
};

struct DatasetMotion {
  std::string file;
  std::string pose;
  double payload_kg = 0;
  double speed_percent = 100;
  bool test = false;
  size_t begin = 0, end = 0;  // its rows
  MotionContext context;
};

struct Dataset {
  int axis = 0;
  DatasetOptions options;
  std::string hash;  // of the recordings' bytes and the options: keys trained models
  // The rigid-body model of the motions' dynamics: keys the envelope (the
  // next-sample predictors' features hold none of it).
  models::RobotModelId robot;
  std::vector<std::string> feature_names;
  std::vector<FeatureVector> x;
  std::vector<std::array<double, kQuantities>> y;  // next v, a, j, times the target factor
  std::vector<double> factor;                       // per row: bound = target / factor
  std::vector<DatasetMotion> motions;

  std::vector<size_t> rows(bool test) const;  // the train or test split
  // Fold `fold` of `folds` for cross-validation: whole motions of the train split
  // (rows of one motion are strongly correlated, so they never straddle folds).
  void fold(int fold, int folds, std::vector<size_t>* train, std::vector<size_t>* validate) const;
};

// Reads DIR/<AXIS>/*.csv (sorted by name). Throws std::runtime_error naming the file
// (and line) for a recording that cannot be used: see read_recording, plus another
// sample time than options.dt_s, a recording of another axis, a second axis that
// moves, or a folder without recordings.
Dataset build_dataset(const std::string& dir, int axis, const DatasetOptions& options = {});
// The same over several folders (e.g. the thesis grid and the extended set).
Dataset build_dataset(const std::vector<std::string>& dirs, int axis, const DatasetOptions& options = {});

}  // namespace twin::limiter
