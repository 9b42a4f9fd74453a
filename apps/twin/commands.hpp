// The subcommands of `twin`, one register_* per command family.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "twin/closed_loop/campaign.hpp"
#include "twin/closed_loop/learning.hpp"
#include "twin/closed_loop/model_store.hpp"
#include "twin/closed_loop/run_report.hpp"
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
// The command line as given (the demo's report says it), set once by main.
void set_command_line(int argc, char** argv);
const std::string& command_line();
// The commit the program was built from, "unknown" outside a git checkout.
const char* build_commit();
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
using sim::split_text;  // "a,b," -> {"a", "b", ""}

// The options `twin record` and later motion commands share.
struct MotionOptions {
  std::string joints = "A1";
  // --truth (the cell the twin plays) or --limiter (the controller's Limiter):
  // both name spec.truth; finish_motion_options takes the one given.
  std::optional<sim::TruthSpec> truth, limiter;
  bool payload_given = false;  // --payload was on the command line (refused beside --tool)
  std::string robot_urdf;      // --robot: a learned --limiter's model (set_replay_robot)
  sim::ExperimentSpec spec;
};
// Which of the motion's options a command takes besides the motion itself
// (--joint, --pose, --payload, --disc-offset, --start, --target): only those it
// acts on, so that no option is silently ignored (a closed loop streams at the
// limits, so --speed has nothing to act on there; its truth is --truth of the
// closed-loop options).
enum MotionOptionSet : unsigned { kMotionOnly = 0, kWithSpeed = 1, kWithSeed = 2, kWithLimiter = 4, kWithTruth = 8 };
void add_motion_options(CLI::App* cmd, MotionOptions* options, unsigned with);
// Fills options->spec.joints from options->joints, and spec.truth from --truth or
// --limiter (refused together: both name the controller's Limiter).
void finish_motion_options(MotionOptions* options);

// The motion of a closed loop from its motion options; the closed loop's own
// --truth (add_closed_loop_options) stays.
inline void take_motion(const MotionOptions& options, ClosedLoopSpec* spec) {
  const sim::TruthSpec truth = spec->motion.truth;
  spec->motion = options.spec;
  spec->motion.truth = truth;
}

// The motion options a program (--program) replaces, and `also`, are refused beside it.
inline void refuse_beside_program(const CLI::App* cmd, std::initializer_list<const char*> also) {
  for (const char* motion : {"--joint", "--pose", "--payload", "--tool", "--start", "--target", "--start-pose"})
    if (cmd->count(motion) > 0) throw std::invalid_argument(std::string(motion) + ": the program names its motions, start and tool");
  for (const char* option : also)
    if (cmd->count(option) > 0) throw std::invalid_argument(std::string(option) + ": not with --program");
}

// The options `twin train`, `twin evaluate` and the commands that host a learned
// Limiter share (closed_loop/model_store.hpp); learn.cpp registers them.
using closed_loop::LearningOptions;
void add_learning_options(CLI::App* cmd, LearningOptions* options);
// plan's, drive's and plan-grid's closed-loop options; `with_q2` false: plan-grid takes a list of Q2 instead.
void add_closed_loop_options(CLI::App* cmd, ClosedLoopSpec* spec, bool with_q2 = true);
using closed_loop::write_trace;
using closed_loop::write_run_recording;
using closed_loop::closed_loop_json;
// A mode option (--planner, --bounds, --method) parsed once, as it is given,
// into its enum by the library's parse(text), whose one-line error (naming the
// option, listing the values) becomes the parse error.
template <typename Kind, typename Parse>
CLI::Option* add_mode_option(CLI::App* cmd, const std::string& name, Kind* value, Parse parse, const std::string& help) {
  return cmd->add_option_function<std::string>(
      name,
      [value, parse](const std::string& text) {
        try {
          *value = parse(text);
        } catch (const std::invalid_argument& e) {
          throw CLI::ValidationError(e.what());
        }
      },
      help);
}

}  // namespace twin::app
