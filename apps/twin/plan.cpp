// twin plan: one motion in closed loop, a planner streaming into the emulated KR C4.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "closed_loop.hpp"
#include "commands.hpp"

namespace twin::app {
namespace fs = std::filesystem;

nlohmann::json closed_loop_json(const ClosedLoopResult& r) {
  nlohmann::json reasons = nlohmann::json::array();
  for (const sim::ControlledStop& s : r.stops) reasons.push_back(s.describe());
  return {{"reached", r.reached},
          {"stops", r.stops.size()},
          {"stop_reasons", reasons},
          {"planner_result", r.planner_result},
          {"time_to_target", r.time_to_target},
          {"ptp_time", r.ptp_time},
          {"time_ratio", r.time_ratio},
          {"final_error", r.final_error},
          {"final_command_error", r.final_command_error},
          {"max_limit_ratio", r.max_limit_ratio},
          {"max_limit", r.max_limit},
          {"cycles", r.cycles},
          {"cycle_us_p50", r.cycle_us_p50},
          {"cycle_us_p99", r.cycle_us_p99},
          {"cycle_us_max", r.cycle_us_max}};
}

void add_closed_loop_options(CLI::App* cmd, ClosedLoopSpec* spec) {
  cmd->add_option("--planner", spec->planner, "safe-brake (ours), thesis-one-step or thesis-horizon")
      ->capture_default_str();
  cmd->add_option("--bounds", spec->bounds,
                  "oracle (the recorded 100 % profile / the reference Limiter), artificial (predicted from the "
                  "recorded state) or real (predicted from the planner's own state)")
      ->capture_default_str();
  cmd->add_option("--model", spec->model_dir, "learned models (trained from the default dataset on first use)")
      ->capture_default_str();
  cmd->add_option("--margin", spec->margin, "safe-brake: share of the limits planned for")->capture_default_str();
  cmd->add_option("--jitter", spec->rsi.monitor_jitter, "relative jitter of the controller's limit monitor")
      ->capture_default_str();
  cmd->add_option("--latency", spec->rsi.latency_cycles, "RSI latency, cycles")->capture_default_str();
  cmd->add_option("--q2", spec->q2, "thesis planners: the velocity weight Q2 (default theirs)");
}

// The learned models a closed loop needs, trained on the default dataset where
// the folder has none (and cached there).
void ensure_models(const ClosedLoopSpec& spec) {
  if (spec.bounds == "oracle") return;
  const bool envelope = spec.planner == "safe-brake";
  LearningOptions learning;
  learning.model = spec.model_dir;
  for (int axis : spec.motion.joints) {
    const bool have = envelope ? fs::exists(limiter::envelope_path(spec.model_dir, axis))
                               : fs::exists(limiter::model_path(spec.model_dir, limiter::ModelKind::kXgbConservative, axis));
    if (have) continue;
    learning.joints = models::axis_name(axis);
    const limiter::Dataset d = limiter::build_dataset(learning.data_dirs(), axis, learning.dataset_options());
    if (envelope) learning.save_envelope(d);
    else learning.train_and_save(limiter::ModelKind::kXgbConservative, d, nullptr);
  }
}

void register_plan(CLI::App& app) {
  auto* cmd = app.add_subcommand("plan", "run a motion in closed loop: a planner streaming into the twin over RSI mode");
  auto* motion = new MotionOptions;
  auto* spec = new ClosedLoopSpec;
  auto* json = new bool(false);
  add_motion_options(cmd, motion);
  add_closed_loop_options(cmd, spec);
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([motion, spec, json] {
    guarded("plan", [&] {
      finish_motion_options(motion);
      spec->motion = motion->spec;
      ensure_models(*spec);
      const ClosedLoopResult r = run_closed_loop(models::load_default_robot(), *spec);
      const nlohmann::json j = closed_loop_json(r);
      if (*json) {
        std::cout << j.dump() << std::endl;
        return;
      }
      std::printf("plan: %s with %s bounds: %s (planner: %s)\n", spec->planner.c_str(), spec->bounds.c_str(),
                  r.reached ? "reached" : "NOT reached", r.planner_result.c_str());
      for (const auto& s : r.stops) std::printf("  controlled stop: %s\n", s.describe().c_str());
      std::printf("  time to target %.3f s = %.4fx the controller's PTP (%.3f s)\n", r.time_to_target, r.time_ratio,
                  r.ptp_time);
      std::printf("  final error %.2e (command %.2e) deg or mm; largest |v|,|a|,|j| over the true limit %.4f (%s)\n",
                  r.final_error, r.final_command_error, r.max_limit_ratio, r.max_limit.c_str());
      std::printf("  planner step incl. bounds: p50 %.1f us  p99 %.1f us  max %.1f us (%d cycles)\n", r.cycle_us_p50,
                  r.cycle_us_p99, r.cycle_us_max, r.cycles);
    });
  });
}

}  // namespace twin::app
