// twin bench: the twin's speed (multiple of real time) and, on request, the
// grid's wall time, training and prediction, the planner's and the RSI client's
// cycle, a robustness sweep (benchmarks/).
#include <cstdio>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "twin/benchmarks/benchmarks.hpp"

namespace twin::app {
namespace {

struct BenchOptions {
  int repeat = 20;
  bool grid = false, learning = false, planner = false, rsi = false, robustness = false;
  int robustness_cells = 20;
  double robustness_spread = 0.15;
  int predictions = 20000;
  LearningOptions learn;
  std::string streams = "examples/streams";
  bool json = false;
};

// The closed loop the planner and RSI benchmarks run: safe-brake on the learned
// envelope, its models trained here where missing (a benchmark's set-up).
ClosedLoopSpec bench_spec(std::vector<int> joints) {
  ClosedLoopSpec spec;
  spec.bounds = BoundsKind::kReal;
  spec.motion.joints = std::move(joints);
  closed_loop::prepare_models(spec);
  return spec;
}

nlohmann::json run_bench(const BenchOptions& o, CLI::App* cmd) {
  if (o.predictions < 1) throw std::invalid_argument("--predictions: expected >= 1");
  if (!o.robustness && (cmd->count("--robustness-cells") || cmd->count("--robustness-spread")))
    throw std::invalid_argument("--robustness-cells, --robustness-spread: only with --robustness");
  if (!o.planner && cmd->count("--streams")) throw std::invalid_argument("--streams: only with --planner");
  if (o.robustness) benchmarks::robustness_options(o.robustness_cells, o.robustness_spread);
  std::FILE* report = o.json ? nullptr : stdout;
  const models::RobotDescription robot = models::load_default_robot();
  nlohmann::json summary = benchmarks::twin_speed(robot, o.repeat, report);
  const std::vector<double> test_payloads = o.learn.dataset_options().test_payloads;
  if (o.grid) summary["grid_wall_s"] = benchmarks::grid_wall(closed_loop::default_jobs(), report);
  if (o.learning)
    summary["learning"] = benchmarks::learning(
        {o.learn.data_dirs(), parse_joints(o.learn.joints), o.learn.dataset_options(), o.learn.training, o.predictions},
        report);
  if (o.planner)
    summary["planner"] = benchmarks::planner(robot, bench_spec({0, 1, 2, 3, 4, 5, 6}), test_payloads, o.streams, report);
  if (o.rsi) summary["rsi"] = benchmarks::rsi(robot, bench_spec({0}), test_payloads, report);
  if (o.robustness)
    summary["robustness"] =
        benchmarks::robustness(benchmarks::robustness_options(o.robustness_cells, o.robustness_spread), report);
  return summary;
}

}  // namespace

void register_bench(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "speed of the twin (x real time) and wall time of record-grid");
  auto* o = new BenchOptions;
  cmd->add_option("--repeat", o->repeat, "runs of the 7-axis PTP")->capture_default_str();
  cmd->add_flag("--grid", o->grid, "also time `record-grid` for all 7 axes (about a minute)");
  cmd->add_flag("--learning", o->learning,
                "also time training every model on the whole grid of each axis, and single predictions");
  cmd->add_flag("--planner", o->planner,
                "also time safe-brake's cycle (bounds included) in closed loop: the test split's single-axis motions, "
                "and 7-axis motions; and follow's and ceres-horizon's after the --streams");
  cmd->add_option("--streams", o->streams, "--planner: target streams (*.csv) to follow")->capture_default_str();
  cmd->add_flag("--rsi", o->rsi,
                "also time the RSI client's cycle over loopback UDP: receive, parse, plan, write, send (A1, the 8 test "
                "split motions)");
  cmd->add_flag("--robustness", o->robustness,
                "also time `twin robustness` from an empty folder, with its parts (recording, training, planning)");
  cmd->add_option("--robustness-cells", o->robustness_cells, "cells of --robustness")->capture_default_str();
  cmd->add_option("--robustness-spread", o->robustness_spread, "spread of --robustness")->capture_default_str();
  cmd->add_option("--predictions", o->predictions, "timed single predictions per model (--learning)")
      ->capture_default_str();
  cmd->add_option("--data", o->learn.data, "recordings for --learning (default: the thesis grid, recorded on first use)");
  cmd->add_option("--joint", o->learn.joints, "axes for --learning")->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o, cmd] {
    guarded("bench", [&] {
      const nlohmann::json summary = run_bench(*o, cmd);
      if (o->json) std::cout << summary.dump() << std::endl;
    });
  });
}

}  // namespace twin::app
