// twin plan: one motion in closed loop, a planner streaming into the emulated KR C4;
// twin plan-grid: campaigns of them (closed_loop/campaign.hpp, run_report.hpp).
#include <cstdio>
#include <iostream>
#include <thread>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/closed_loop/target_loop.hpp"
#include "commands.hpp"

namespace twin::app {

void add_closed_loop_options(CLI::App* cmd, ClosedLoopSpec* spec, bool with_q2) {
  add_mode_option(cmd, "--planner", &spec->planner, [](const std::string& t) { return parse_planner(t); },
                  "safe-brake (ours), ceres-horizon, follow (a target that moves: the default there), thesis-one-step or "
                  "thesis-horizon")
      ->default_str(to_string(spec->planner));
  add_mode_option(cmd, "--bounds", &spec->bounds, [](const std::string& t) { return parse_bounds(t); },
                  "oracle (the recorded 100 % profile / the reference Limiter), artificial (predicted from the "
                  "recorded state) or real (predicted from the planner's own state)")
      ->default_str(to_string(spec->bounds));
  cmd->add_option("--model", spec->model_dir,
                  "learned models (`twin train` makes them; planning refuses a missing or stale one)")
      ->capture_default_str();
  cmd->add_option("--data", spec->data, "the recordings the models come from (default: the thesis grid in data/)");
  cmd->add_option("--margin", spec->margin, kMarginHelp)->capture_default_str();
  cmd->add_option("--jerk-weight", spec->jerk_weight, "ceres-horizon: the weight of its jerk penalty (default 0.01)");
  cmd->add_option("--jitter", spec->rsi.monitor_jitter, "relative jitter of the controller's limit monitor")
      ->capture_default_str();
  add_mode_option(cmd, "--truth", &spec->motion.truth, [](const std::string& t) { return sim::parse_truth(t); },
                  "the cell the twin plays (its physics, Limiter, monitor and yardstick PTP): reference, cell:FILE (twin "
                  "cell) or learned:DIR (a replayed cell's envelope)")
      ->default_str(spec->motion.truth.key);
  cmd->add_option("--latency", spec->rsi.latency_cycles, "RSI latency, cycles")->capture_default_str();
  cmd->add_flag("!--no-monitor", spec->rsi.monitor,
                "no controlled stops: the planner alone decides (the thesis's chapter 4 simulations)");
  if (with_q2) cmd->add_option("--q2", spec->q2, "thesis planners: the velocity weight Q2 (default theirs)");
  cmd->add_option("--thesis-options", spec->thesis_options, "thesis planners: e.g. n_steps=5,s=100 (n_steps, s, s_u, q1; cutoff, order, causal: the profile's filter; delay, profile_vmax)");
  cmd->add_option(cmd->get_option_no_throw("--robot") ? "--robot-urdf" : "--robot,--robot-urdf", spec->robot_urdf,
                  closed_loop::kRobotUrdfHelp);
}

namespace {

void plan_stream(const CLI::App* cmd, ClosedLoopSpec spec, const std::string& file, const std::string& trace, bool json) {
  for (const char* option : {"--joint", "--target", "--program", "--recording", "--q2"})
    if (cmd->count(option) > 0)
      throw std::invalid_argument(std::string(option) + ": not with --target-stream (the stream names its axes and "
                                  "targets)");
  if (cmd->count("--planner") == 0) spec.planner = PlannerKind::kFollow;
  const nlohmann::json summary = closed_loop::plan_target_stream(models::load_default_robot(), file, spec, trace);
  std::printf("%s", json ? (summary.dump() + "\n").c_str() : closed_loop::describe_target_stream(summary).c_str());
}

void plan_program(const CLI::App* cmd, const ClosedLoopSpec& spec, const std::string& file, bool json,
                  const closed_loop::ProgramOutputs& files) {
  refuse_beside_program(cmd, {});
  const nlohmann::json summary = closed_loop::plan_program(models::load_default_robot(), file, spec, files);
  if (json) std::cout << summary.dump() << std::endl;
  else std::printf("%s", closed_loop::describe_program_loop(summary).c_str());
}

}  // namespace

void register_plan(CLI::App& app) {
  auto* cmd = app.add_subcommand("plan", "run a motion in closed loop: a planner streaming into the twin over RSI mode");
  auto* motion = new MotionOptions;
  auto* spec = new ClosedLoopSpec;
  auto* json = new bool(false);
  auto* trace = new std::string;
  auto* recording = new std::string;
  auto* program = new std::string;
  add_motion_options(cmd, motion, kWithSeed);
  cmd->add_option("--program", *program, "a motion program (JSON; README), step by step in closed loop");
  auto* stream = new std::string;
  cmd->add_option("--target-stream", *stream, "follow a target that moves (CSV t,<axes>; README) from --pose or --start-pose");
  add_closed_loop_options(cmd, spec);
  cmd->add_option("--trace", *trace,
                  "write every cycle (command, its derivatives, the true limits; every moving axis) to this CSV");
  cmd->add_option("--recording", *recording, "write the run's measured positions as a recording (twin render draws it)");
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([cmd, motion, spec, json, trace, recording, program, stream] {
    guarded("plan", [&] {
      finish_motion_options(motion);
      take_motion(*motion, spec);
      if (!stream->empty()) return plan_stream(cmd, *spec, *stream, *trace, *json);
      if (!program->empty()) return plan_program(cmd, *spec, *program, *json, {*trace, *recording});
      validate(*spec, models::load_default_robot());
      closed_loop::require_models(*spec);
      const ClosedLoopResult r = run_closed_loop(models::load_default_robot(), *spec);
      require_bounds_held(r.bounds_error);
      if (!trace->empty()) write_trace(*trace, r, spec->motion);
      if (!recording->empty()) write_run_recording(*recording, r, spec->motion);
      if (*json) std::cout << closed_loop_json(r).dump() << std::endl;
      else std::printf("%s", closed_loop::describe_plan(*spec, r).c_str());
    });
  });
}

namespace {

struct PlanGridOptions {
  std::string planners = "safe-brake,thesis-one-step";
  std::string q2 = "1,10,100,1000,10000";
  std::string split = "test";
  std::string joints = "A1,A2,A3,A4,A5,A6,E1";
  int seeds = 1;
  int offgrid = 3;
  std::uint64_t offgrid_seed = 7;
  std::string out = "out/plan-grid";
  int jobs = closed_loop::default_jobs();
  ClosedLoopSpec spec;
  bool json = false;
};

void add_plan_grid_options(CLI::App* cmd, PlanGridOptions* o) {
  cmd->add_option("--planners", o->planners, "planners to run")->capture_default_str();
  cmd->add_option("--q2", o->q2, "Q2 values for the thesis planners (table 4-1/4-2)")->capture_default_str();
  cmd->add_option("--split", o->split,
                  "test (payloads 6 and 76 kg, table 3-1), all (table 2-7), offgrid (the test payloads, random "
                  "mid-range starts and targets), or sync (the test payloads, random synchronized motions of 2 to "
                  "all --joint axes from each pose)")
      ->capture_default_str();
  cmd->add_option("--offgrid", o->offgrid, "offgrid: motions per axis, pose and payload; sync: per pose and payload")
      ->capture_default_str();
  cmd->add_option("--offgrid-seed", o->offgrid_seed, "offgrid, sync: the seed of the motions drawn")->capture_default_str();
  cmd->add_option("--joint", o->joints, "axes")->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "seeds per motion (the monitor's jitter)")->capture_default_str();
  cmd->add_option("--out", o->out, "folder for runs.csv and tables.md")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "parallel workers")->capture_default_str();
  add_mode_option(cmd, "--tool", &o->spec.motion.tool, models::read_load_data,
                  "every motion with this tool's load data (JSON) instead of the split's barbell payloads");
  add_closed_loop_options(cmd, &o->spec, false);
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
}

closed_loop::CampaignOptions campaign_options(const PlanGridOptions& o) {
  closed_loop::CampaignOptions campaign;
  campaign.planners.clear();
  for (const std::string& planner : split_text(o.planners, ',')) campaign.planners.push_back(parse_planner(planner, "--planners"));
  campaign.q2s.clear();
  for (const std::string& q : split_text(o.q2, ',')) campaign.q2s.push_back(sim::parse_number("--q2", q));
  campaign.split = closed_loop::parse_split(o.split);
  campaign.axes = parse_joints(o.joints);
  campaign.seeds = o.seeds;
  campaign.offgrid = o.offgrid;
  campaign.offgrid_seed = o.offgrid_seed;
  campaign.jobs = o.jobs;
  campaign.spec = o.spec;
  return campaign;
}

}  // namespace

void register_plan_grid(CLI::App& app) {
  auto* cmd = app.add_subcommand("plan-grid", "closed-loop runs over the grid (or its test split): thesis tables 4-1 and 4-2, "
                                              "and time ratios for ours");
  auto* o = new PlanGridOptions;
  add_plan_grid_options(cmd, o);
  cmd->callback([o] {
    guarded("plan-grid", [&] {
      const nlohmann::json summary = closed_loop::run_plan_grid(campaign_options(*o), o->out, o->split);
      if (o->json) std::cout << summary.dump() << std::endl;
      else std::printf("%s", closed_loop::describe_plan_grid(summary, o->out).c_str());
    });
  });
}

}  // namespace twin::app
