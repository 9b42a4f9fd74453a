// The subcommands of `twin`, one register_* per command family.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/dataset.hpp"
#include "twin/limiter/derivation.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/training.hpp"
#include "twin/closed_loop/campaign.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::app {

// --margin of plan, plan-grid, tune and robustness (planner::SafeBrakeOptions).
inline constexpr const char* kMarginHelp =
    "safe-brake: share of the velocity and acceleration limits planned for (the jerk is planned at 0.9 of its "
    "limit whatever the margin)";

void register_record(CLI::App& app);
void register_record_grid(CLI::App& app);
void register_cell(CLI::App& app);
void register_robustness(CLI::App& app);
void register_demo(CLI::App& app);
void register_bench(CLI::App& app);
void register_model(CLI::App& app);
void register_learning(CLI::App& app);  // derive, train, evaluate, coverage
void register_plan(CLI::App& app);
void register_plan_grid(CLI::App& app);
void register_rsi_endpoints(CLI::App& app);  // serve, drive
void register_import(CLI::App& app);
void register_render(CLI::App& app);  // off-screen frames, MP4, pose stills

void register_plot(CLI::App& app);    // plot (gnuplot figures), peaks
void register_tune(CLI::App& app);    // tune: (alpha, gamma) sweeps, shards and their merge

using closed_loop::GridKind;
using closed_loop::GridSummary;
using closed_loop::record_grid;

// Commands run inside CLI11 callbacks; they report their status here.
int exit_code();
void set_exit_code(int code);
// With --json on the command line, an error also prints one JSON line on stdout,
// {"command": ..., "error": ...}, so that a script reading the summary line gets
// the error there too.
void set_json_errors(bool on);
void report_error(const std::string& command, const std::string& message);

// Runs `body`, turning any exception into "twin <command>: message" and exit 2.
template <typename F>
void guarded(const char* command, F&& body) {
  try {
    body();
  } catch (const std::exception& e) {
    report_error(std::string("twin ") + command, e.what());
    set_exit_code(2);
  }
}

using sim::parse_joints;  // "A1,A2" -> {0, 1}
// Runs body(k) for k in [0, count) on `jobs` threads (body must not throw),
// counting each finished one on stderr as "\r<label>done/total runs  N s".
using closed_loop::RunProgress;
using closed_loop::run_parallel;
using sim::split_text;  // "a,b," -> {"a", "b", ""}

// The options `twin record` and later motion commands share.
struct MotionOptions {
  std::string joints = "A1";
  std::string truth;  // --truth: the cell the twin plays; becomes spec.limiter
  sim::ExperimentSpec spec;
};
// Which of the motion's options a command takes besides the motion itself
// (--joint, --pose, --payload, --disc-offset, --start, --target): only those it
// acts on, so that no option is silently ignored (a closed loop streams at the
// limits, so --speed has nothing to act on there; its truth is --truth of the
// closed-loop options).
enum MotionOptionSet : unsigned { kMotionOnly = 0, kWithSpeed = 1, kWithSeed = 2, kWithLimiter = 4, kWithTruth = 8 };
void add_motion_options(CLI::App* cmd, MotionOptions* options, unsigned with);
// Fills options->spec.joints from options->joints, and spec.limiter from --truth
// (refused beside --limiter: both name the controller's Limiter).
void finish_motion_options(MotionOptions* options);

// The options `twin train`, `twin evaluate` and the commands that host a learned
// Limiter share: where the recordings and the models are, and how to train.
struct LearningOptions {
  std::string data;                   // empty = the default grid, recorded on first use
  std::string model = "data/models";
  std::string joints = "A1,A2,A3,A4,A5,A6,E1";
  std::string models = "linear,rf,xgb,xgb_conservative";
  limiter::TrainingOptions training;
  limiter::EnvelopeOptions envelope;
  bool no_transform = false;

  // The recordings folders (recording the default grid where files are missing).
  std::vector<std::string> data_dirs() const;
  std::string data_label() const;
  limiter::DatasetOptions dataset_options() const;
  // The saved model if it was trained on this dataset with these options, else null.
  std::unique_ptr<limiter::BoundsPredictor> fresh_model(limiter::ModelKind kind, const limiter::Dataset& dataset) const;
  std::unique_ptr<limiter::BoundsPredictor> train_and_save(limiter::ModelKind kind, const limiter::Dataset& dataset,
                                                           double* seconds) const;
  // The envelope (hosting a learned Limiter): trains and saves it, returns its path.
  std::string save_envelope(const limiter::Dataset& dataset) const;
};
void add_learning_options(CLI::App* cmd, LearningOptions* options);
// Truth against prediction, one CSV per test motion of `dataset`, into
// DIR/<model>/<AXIS>/ (`twin evaluate --predictions`; thesis figures 3-3..3-7).
void write_predictions(const std::string& dir, const limiter::BoundsPredictor& model, const limiter::Dataset& dataset);

// Axis positions (SI) as {"A1": deg, ..., "E1": mm}, for JSON summaries.
nlohmann::json kuka_pose(const models::JointVector& q);

struct ClosedLoopSpec;
// The learned models a closed loop needs (the envelope for safe-brake, the
// conservative next-sample model for the thesis planners), kept only while they
// match spec.data's dataset and the options, trained where missing.
// `retrain_stale`: a stale model is trained again (true for a folder the program
// manages; false refuses one the user named). Default: true for the default folder.
void ensure_models(const ClosedLoopSpec& spec);
void ensure_models(const ClosedLoopSpec& spec, bool retrain_stale);
struct ClosedLoopResult;
// `twin plan --trace`: every cycle of a run as CSV (plots/ draws it), written atomically.
void write_trace(const std::string& path, const ClosedLoopResult& r, const sim::ExperimentSpec& motion);
// `twin plan --recording`: the run's measured positions as a recording CSV.
void write_run_recording(const std::string& path, const ClosedLoopResult& r, const sim::ExperimentSpec& motion);
// The summary `twin plan --json` prints.
nlohmann::json closed_loop_json(const ClosedLoopResult& r);

}  // namespace twin::app
