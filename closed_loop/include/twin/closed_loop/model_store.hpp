// The learned models' store: DIR/<model>/<AXIS>.json (next-sample predictors) and
// DIR/envelope/<AXIS>.json, trained from recordings folders, with one rule for
// when a saved model is stale. A model is fresh only while
//   - its dataset hash is the hash of the recordings it is to come from,
//   - it was trained with the options asked for (training parameters, payload
//     transform; the envelope's alpha, gamma and calibration),
//   - its file is of the current format (it loads).
// Loading never records or trains: the commands that plan from the models (plan,
// drive, serve) call require_models(), which refuses a missing or stale model in
// one line naming the folder, why, and the `twin train` that makes it. Only the
// commands whose purpose includes training (train, demo, tune, robustness,
// plan-grid, bench) call the functions here that train, and even they never
// overwrite a stale model in a folder the user named.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/dataset.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/training.hpp"

namespace twin::closed_loop {

inline constexpr const char* kDefaultData = "data/grid";          // the thesis grid, recorded by `twin train`
inline constexpr const char* kDefaultExtended = "data/extended";  // the extended set (`twin coverage`)
inline constexpr const char* kDefaultModels = "data/models";
// --robot (`drive`: --robot-urdf, its --robot being the robot's address).
inline constexpr const char* kRobotUrdfHelp =
    "the learner's rigid-body model, a URDF of the 7 axes (the dataset's dynamics, the envelope's inertia and gravity "
    "fits, the planner's learned Limiter; models trained with another are refused); the twin's truth keeps its own "
    "(default: the shipped KR 210 R2700 extra); on twin drive only --robot-urdf, its --robot being the robot's "
    "address";
inline constexpr const char* kReplayRobotHelp =
    "with --limiter learned:DIR: the URDF its envelopes were trained with (the physics keep the shipped one)";

// "linear,xgb" -> the kinds; throws std::invalid_argument naming --models.
std::vector<limiter::ModelKind> parse_model_kinds(const std::string& text);

// "A,B" -> the folders A and B; throws std::invalid_argument naming `option` for
// one that is not a folder, or none.
std::vector<std::string> recordings_folders(const std::string& list, const std::string& option);

// The options `twin train`, `twin evaluate` and the commands that host a learned
// Limiter share: where the recordings and the models are, and how to train.
struct LearningOptions {
  std::string data;                   // recordings folders, comma-separated; empty = kDefaultData
  std::string model = kDefaultModels;
  std::string joints = "A1,A2,A3,A4,A5,A6,E1";
  std::string models = "linear,rf,xgb,xgb_conservative";
  limiter::TrainingOptions training;
  limiter::EnvelopeOptions envelope;
  bool no_transform = false;
  // The learner's rigid-body model (--robot URDF; models::load_learner_robot): the
  // datasets' dynamics, so the envelopes'. "" = the shipped one.
  std::string robot_urdf;
  // `twin evaluate` only: recordings folders scored whole, as held out (e.g. with
  // another tool), in place of the test split of `data`.
  std::string test_data;
  // `twin train --cv` only: folds that hold out whole payloads instead of whole
  // motions (limiter::cross_validate).
  bool cv_by_payload = false;

  // The recordings folders; the default grid is recorded for `joints` where
  // files are missing (resumable): for the commands that train.
  std::vector<std::string> data_dirs() const;
  // The same, never recording: throws naming the default folder when it is not there.
  std::vector<std::string> recorded_data_dirs() const;
  std::string data_label() const;
  limiter::DatasetOptions dataset_options() const;
  // The saved model if it is fresh for this dataset and these options, else null
  // (said on stderr when the file is there but does not load).
  std::unique_ptr<limiter::BoundsPredictor> fresh_model(limiter::ModelKind kind, const limiter::Dataset& dataset) const;
  std::unique_ptr<limiter::BoundsPredictor> train_and_save(limiter::ModelKind kind, const limiter::Dataset& dataset,
                                                           double* seconds) const;
  // The envelope (hosting a learned Limiter): trains and saves it, returns its path.
  std::string save_envelope(const limiter::Dataset& dataset) const;
};

// Why a saved model is not used; kFresh when it is.
// kRobot: an envelope trained with another rigid-body model (--robot) than asked for.
enum class Staleness { kFresh, kMissing, kFormat, kDatasetHash, kOptions, kRobot };
// "fresh", "missing", "format", "dataset hash", "options", "robot model"
const char* to_string(Staleness staleness);

struct ModelState {
  Staleness staleness = Staleness::kMissing;
  std::string path;
  std::string detail;  // what differs, or the load error
  bool fresh() const { return staleness == Staleness::kFresh; }
  // "PATH is missing" / "PATH is stale (dataset hash: DETAIL)".
  std::string describe() const;
};

// The rule, for one file. `loaded` (optional) receives the model when it is fresh.
ModelState predictor_state(const std::string& dir, limiter::ModelKind kind, const limiter::Dataset& dataset,
                           const limiter::TrainingOptions& training,
                           std::unique_ptr<limiter::BoundsPredictor>* loaded = nullptr);
ModelState envelope_state(const std::string& dir, const limiter::Dataset& dataset,
                          const limiter::EnvelopeOptions& options);

// The `twin train` that makes the models `kinds` (e.g. "linear": every train
// also fits the envelopes) of `axes` in options.model from options.data.
std::string train_command(const LearningOptions& options, const std::vector<int>& axes, const std::string& kinds);

// For the commands that only read the models (`twin evaluate`): the fresh model,
// or std::invalid_argument in one line naming --model, why, and train_command().
std::unique_ptr<limiter::BoundsPredictor> require_predictor(const LearningOptions& options, limiter::ModelKind kind,
                                                            const limiter::Dataset& dataset);
limiter::EnvelopeModel require_envelope(const LearningOptions& options, const limiter::Dataset& dataset);

// The learned models a closed loop of `spec` loads (the envelopes for safe-brake,
// the conservative next-sample models for the thesis planners; none for oracle
// bounds): every moving axis's, and every other file there (the envelope set is
// read whole). require_models() refuses a missing or stale one in one line (`twin
// plan`, `twin drive`, `twin serve`); it never records or trains.
void require_models(const app::ClosedLoopSpec& spec);
// The same for the commands that train as a step of theirs (plan-grid, bench,
// demo): missing models are trained; a stale one is trained again when
// `retrain_stale` (said on stderr), else refused (a folder the user named is
// never overwritten). Default: retrain_stale for the default folder only.
void prepare_models(const app::ClosedLoopSpec& spec);
void prepare_models(const app::ClosedLoopSpec& spec, bool retrain_stale);
// `twin tune`'s envelopes of one (alpha, gamma) pair in `dir`: trained where
// missing or stale for `datasets` (per axis) and `options` (a folder it manages).
void prepare_envelopes(const std::string& dir, const std::map<int, limiter::Dataset>& datasets,
                       const limiter::EnvelopeOptions& options);

}  // namespace twin::closed_loop
