#include "twin/closed_loop/model_store.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "twin/closed_loop/campaign.hpp"
#include "twin/models/robot.hpp"

namespace twin::closed_loop {
namespace fs = std::filesystem;

std::vector<limiter::ModelKind> parse_model_kinds(const std::string& text) {
  std::vector<limiter::ModelKind> kinds;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
    try {
      kinds.push_back(limiter::model_kind_from_string(item));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--models: ") + e.what());
    }
  if (kinds.empty()) throw std::invalid_argument("--models: expected at least one model");
  return kinds;
}

std::vector<std::string> recordings_folders(const std::string& list, const std::string& option) {
  std::vector<std::string> dirs;
  std::stringstream in(list);
  std::string dir;
  while (std::getline(in, dir, ',')) {
    if (!fs::is_directory(dir)) throw std::invalid_argument(option + ": " + dir + " is not a folder");
    dirs.push_back(dir);
  }
  if (dirs.empty()) throw std::invalid_argument(option + ": expected a folder");
  return dirs;
}

std::vector<std::string> LearningOptions::recorded_data_dirs() const {
  if (data.empty()) {
    if (!fs::is_directory(kDefaultData))
      throw std::invalid_argument(std::string("--data: ") + kDefaultData +
                                  " is not recorded yet (twin train records it)");
    return {kDefaultData};
  }
  return recordings_folders(data, "--data");
}

std::vector<std::string> LearningOptions::data_dirs() const {
  if (!data.empty()) return recorded_data_dirs();
  // Resumable, so a broken run heals.
  record_grid(kDefaultData, sim::parse_joints(joints), 1, default_jobs());
  return {kDefaultData};
}

std::string LearningOptions::data_label() const { return data.empty() ? kDefaultData : data; }

limiter::DatasetOptions LearningOptions::dataset_options() const {
  limiter::DatasetOptions d;
  d.payload_transform = !no_transform;
  d.robot = std::make_shared<const models::RobotDescription>(models::load_learner_robot(robot_urdf));
  return d;
}

std::unique_ptr<limiter::BoundsPredictor> LearningOptions::fresh_model(limiter::ModelKind kind,
                                                                      const limiter::Dataset& dataset) const {
  std::unique_ptr<limiter::BoundsPredictor> loaded;
  const ModelState state = predictor_state(model, kind, dataset, training, &loaded);
  if (state.staleness == Staleness::kFormat)
    std::fprintf(stderr, "twin: retraining, the cached model is not usable: %s\n", state.detail.c_str());
  return loaded;
}

std::string LearningOptions::save_envelope(const limiter::Dataset& dataset) const {
  const std::string path = limiter::envelope_path(model, dataset.axis);
  fs::create_directories(fs::path(path).parent_path());
  limiter::EnvelopeModel::train(dataset, envelope).save(path);
  return path;
}

std::unique_ptr<limiter::BoundsPredictor> LearningOptions::train_and_save(limiter::ModelKind kind,
                                                                         const limiter::Dataset& dataset,
                                                                         double* seconds) const {
  limiter::TrainingReport report;
  auto trained = limiter::train_predictor(kind, dataset, dataset.rows(false), training, &report);
  const std::string path = limiter::model_path(model, kind, dataset.axis);
  fs::create_directories(fs::path(path).parent_path());
  limiter::save_predictor(path, *trained);
  if (seconds) *seconds = report.seconds;
  return trained;
}

const char* to_string(Staleness staleness) {
  switch (staleness) {
    case Staleness::kFresh: return "fresh";
    case Staleness::kMissing: return "missing";
    case Staleness::kFormat: return "format";
    case Staleness::kDatasetHash: return "dataset hash";
    case Staleness::kOptions: return "options";
    case Staleness::kRobot: return "robot model";
  }
  return "?";
}

std::string ModelState::describe() const {
  if (staleness == Staleness::kFresh) return path + " is fresh";
  if (staleness == Staleness::kMissing) return path + " is missing";
  return path + " is stale (" + to_string(staleness) + ": " + detail + ")";
}

namespace {

std::string hash_detail(const std::string& trained, const limiter::Dataset& dataset) {
  return "trained on recordings of hash " + trained + ", these have " + dataset.hash;
}

std::string envelope_options(double alpha, double gamma, bool calibrated) {
  char text[96];
  std::snprintf(text, sizeof text, "alpha %g gamma %g%s", alpha, gamma, calibrated ? "" : " uncalibrated");
  return text;
}

}  // namespace

ModelState predictor_state(const std::string& dir, limiter::ModelKind kind, const limiter::Dataset& dataset,
                           const limiter::TrainingOptions& training, std::unique_ptr<limiter::BoundsPredictor>* loaded) {
  ModelState state;
  state.path = limiter::model_path(dir, kind, dataset.axis);
  if (!fs::exists(state.path)) return state;
  std::unique_ptr<limiter::BoundsPredictor> model;
  try {
    model = limiter::load_predictor(state.path, dataset.axis);
  } catch (const std::runtime_error& e) {
    state.staleness = Staleness::kFormat;
    state.detail = e.what();
    return state;
  }
  const limiter::ModelInfo& i = model->info();
  const std::string wanted = training.describe(kind);
  if (i.dataset_hash != dataset.hash) {
    state.staleness = Staleness::kDatasetHash;
    state.detail = hash_detail(i.dataset_hash, dataset);
  } else if (i.training != wanted || i.payload_transform != dataset.options.payload_transform) {
    state.staleness = Staleness::kOptions;
    state.detail = "trained with " + i.training + (i.payload_transform ? "" : " without the payload transform") +
                   ", asked for " + wanted + (dataset.options.payload_transform ? "" : " without the payload transform");
  } else {
    state.staleness = Staleness::kFresh;
    if (loaded) *loaded = std::move(model);
  }
  return state;
}

ModelState envelope_state(const std::string& dir, const limiter::Dataset& dataset,
                          const limiter::EnvelopeOptions& options) {
  ModelState state;
  state.path = limiter::envelope_path(dir, dataset.axis);
  if (!fs::exists(state.path)) return state;
  try {
    const limiter::EnvelopeModel m = limiter::EnvelopeModel::load(state.path, dataset.axis);
    if (m.dataset_hash() != dataset.hash) {
      state.staleness = Staleness::kDatasetHash;
      state.detail = hash_detail(m.dataset_hash(), dataset);
    } else if (m.robot() != dataset.robot) {
      state.staleness = Staleness::kRobot;
      state.detail = "trained with " + m.robot().describe() + ", asked for " + dataset.robot.describe();
    } else if (m.alpha() != options.alpha || m.gamma() != options.gamma || m.calibrated() != options.calibrate) {
      state.staleness = Staleness::kOptions;
      state.detail = "trained with " + envelope_options(m.alpha(), m.gamma(), m.calibrated()) + ", asked for " +
                     envelope_options(options.alpha, options.gamma, options.calibrate);
    } else {
      state.staleness = Staleness::kFresh;
    }
  } catch (const std::runtime_error& e) {
    state.staleness = Staleness::kFormat;
    state.detail = e.what();
  }
  return state;
}

std::string train_command(const LearningOptions& options, const std::vector<int>& axes, const std::string& kinds) {
  std::string command = "twin train";
  if (!options.data.empty()) command += " --data " + options.data;
  if (options.model != kDefaultModels) command += " --model " + options.model;
  if (!options.robot_urdf.empty()) command += " --robot " + options.robot_urdf;
  std::string joints;
  for (int axis : axes) joints += (joints.empty() ? "" : ",") + std::string(models::axis_name(axis));
  return command + " --joint " + joints + " --models " + kinds;
}

namespace {

// The one-line refusal: the folder, why, and the command that trains it.
std::invalid_argument refusal(const LearningOptions& options, const ModelState& state, const std::vector<int>& axes,
                              const std::string& kinds, const char* note = "") {
  std::string also = state.staleness == Staleness::kOptions ? " with the options asked for here" : "";
  return std::invalid_argument("--model " + options.model + ": " + state.describe() + note + "; train it" + also +
                               ": " + train_command(options, axes, kinds));
}

}  // namespace

std::unique_ptr<limiter::BoundsPredictor> require_predictor(const LearningOptions& options, limiter::ModelKind kind,
                                                            const limiter::Dataset& dataset) {
  std::unique_ptr<limiter::BoundsPredictor> loaded;
  const ModelState state = predictor_state(options.model, kind, dataset, options.training, &loaded);
  if (!state.fresh()) throw refusal(options, state, {dataset.axis}, limiter::to_string(kind));
  return loaded;
}

limiter::EnvelopeModel require_envelope(const LearningOptions& options, const limiter::Dataset& dataset) {
  const ModelState state = envelope_state(options.model, dataset, options.envelope);
  if (!state.fresh()) throw refusal(options, state, {dataset.axis}, "linear");
  return limiter::EnvelopeModel::load(state.path, dataset.axis);
}

namespace {

// What a closed loop of `spec` loads, per axis: which files, and the command
// that trains them.
struct ClosedLoopModels {
  LearningOptions learning;
  bool envelope = true;  // else the conservative next-sample model
  const char* kinds = "linear";
  std::vector<int> axes;  // moving, or with a file there

  std::string path(int axis) const {
    return envelope ? limiter::envelope_path(learning.model, axis)
                    : limiter::model_path(learning.model, limiter::ModelKind::kXgbConservative, axis);
  }
  ModelState state(const limiter::Dataset& d) const {
    return envelope ? envelope_state(learning.model, d, learning.envelope)
                    : predictor_state(learning.model, limiter::ModelKind::kXgbConservative, d, learning.training);
  }
  limiter::Dataset dataset(int axis, bool record) const {
    LearningOptions one = learning;
    one.joints = models::axis_name(axis);
    return limiter::build_dataset(record ? one.data_dirs() : one.recorded_data_dirs(), axis, one.dataset_options());
  }
  // Says so on stderr first: a fit takes seconds per axis, minutes on a loaded machine.
  void train(const limiter::Dataset& d) const {
    std::fprintf(stderr, "twin: training the %s of %s on %zu recordings into %s ...\n",
                 envelope ? "envelope" : "xgb_conservative model", models::axis_name(d.axis), d.motions.size(),
                 learning.model.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    if (envelope) learning.save_envelope(d);
    else learning.train_and_save(limiter::ModelKind::kXgbConservative, d, nullptr);
    std::fprintf(stderr, "twin: ... %s done in %.1f s\n", models::axis_name(d.axis),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
};

ClosedLoopModels closed_loop_models(const app::ClosedLoopSpec& spec) {
  ClosedLoopModels m;
  m.learning.model = spec.model_dir;
  m.learning.data = spec.data;
  m.learning.robot_urdf = spec.robot_urdf;
  m.envelope = app::plans_from_limits(spec.planner);
  if (!m.envelope) m.kinds = "xgb_conservative";
  if (spec.bounds == app::BoundsKind::kOracle) return m;
  for (int axis = 0; axis < models::kAxes; ++axis) {
    const bool moving = std::find(spec.motion.joints.begin(), spec.motion.joints.end(), axis) != spec.motion.joints.end();
    if (moving || fs::exists(m.path(axis))) m.axes.push_back(axis);
  }
  return m;
}

}  // namespace

void require_models(const app::ClosedLoopSpec& spec) {
  const ClosedLoopModels m = closed_loop_models(spec);
  // Missing files first: they need no dataset (nor its recordings) to tell.
  std::vector<int> missing;
  for (int axis : m.axes)
    if (!fs::exists(m.path(axis))) missing.push_back(axis);
  if (!missing.empty()) {
    ModelState state;
    state.path = m.path(missing.front());
    throw refusal(m.learning, state, missing, m.kinds);
  }
  for (int axis : m.axes) {
    const ModelState state = m.state(m.dataset(axis, false));
    if (!state.fresh()) throw refusal(m.learning, state, {axis}, m.kinds);
  }
}

void prepare_models(const app::ClosedLoopSpec& spec) {
  prepare_models(spec, spec.model_dir == app::ClosedLoopSpec().model_dir);
}

void prepare_models(const app::ClosedLoopSpec& spec, bool retrain_stale) {
  const ClosedLoopModels m = closed_loop_models(spec);
  for (int axis : m.axes) {
    const limiter::Dataset d = m.dataset(axis, true);
    const ModelState state = m.state(d);
    if (state.fresh()) continue;
    if (state.staleness != Staleness::kMissing) {
      if (!retrain_stale) throw refusal(m.learning, state, {axis}, m.kinds, ", and a folder you named is not overwritten");
      std::fprintf(stderr, "twin: %s; training it again\n", state.describe().c_str());
    }
    m.train(d);
  }
}

void prepare_envelopes(const std::string& dir, const std::map<int, limiter::Dataset>& datasets,
                       const limiter::EnvelopeOptions& options) {
  for (const auto& [axis, d] : datasets) {
    if (envelope_state(dir, d, options).fresh()) continue;
    const std::string path = limiter::envelope_path(dir, axis);
    fs::create_directories(fs::path(path).parent_path());
    limiter::EnvelopeModel::train(d, options).save(path);
  }
}

}  // namespace twin::closed_loop
