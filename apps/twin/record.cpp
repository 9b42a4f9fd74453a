// twin record, twin record-grid.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "twin/limiter/learned_limiter.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/program.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {

void add_motion_options(CLI::App* cmd, MotionOptions* o, unsigned with) {
  cmd->add_option("--joint", o->joints, "moving axes: A1..A6, E1, or a list like A1,A2 (synchronized)")
      ->capture_default_str();
  cmd->add_option("--pose", o->spec.pose, "thesis pose: transp, shorter, conf1, conf2")->capture_default_str();
  cmd->add_option("--payload", o->spec.payload_kg, "barbell payload, kg (0 or 6..210)")->capture_default_str()
      ->each([o](const std::string&) { o->payload_given = true; });
  add_mode_option(cmd, "--tool", &o->spec.tool, models::read_load_data,
                  "the tool's load data, JSON: mass, x, y, z, a, b, c, jx, jy, jz (KUKA's units); not with --payload");
  cmd->add_option("--disc-offset", o->spec.disc_offset_m, "barbell disc offset d_o, m (figure 2-17)")
      ->capture_default_str();
  cmd->add_option("--start", o->spec.start_kuka, "start of each moving axis, deg (E1 mm); default: pose table")
      ->delimiter(',');
  cmd->add_option("--target", o->spec.target_kuka, "target of each moving axis, deg (E1 mm); default: pose table")
      ->delimiter(',');
  cmd->add_option("--start-pose", o->spec.start_pose_kuka, "A1,..,A6,E1 (deg, mm): any start pose instead of --pose's")
      ->delimiter(',');
  if (with & kWithSpeed) cmd->add_option("--speed", o->spec.speed_percent, "speed level, percent (1..100)")->capture_default_str();
  if (with & kWithSeed)
    cmd->add_option("--seed", o->spec.seed, "seed of the measurement noise")->capture_default_str();
  if (with & kWithLimiter)
    add_mode_option(cmd, "--limiter", &o->limiter, [](const std::string& t) { return sim::parse_truth(t, "--limiter"); },
                    "the controller's Limiter: reference (physics) or learned:DIR (a model folder of twin train)")
        ->default_str("reference");
  if (with & kWithLimiter) cmd->add_option("--robot,--robot-urdf", o->robot_urdf, closed_loop::kReplayRobotHelp);
  if (with & kWithTruth)
    add_mode_option(cmd, "--truth", &o->truth, [](const std::string& t) { return sim::parse_truth(t); },
                    "the cell the twin plays: reference, cell:FILE (twin cell) or learned:DIR; as --limiter");
}

void finish_motion_options(MotionOptions* o) {
  o->spec.joints = parse_joints(o->joints);
  if (o->spec.tool && (o->payload_given || o->spec.disc_offset_m != 0))
    throw std::invalid_argument("--tool and --payload (or --disc-offset) both name the tool: give one");
  if (o->spec.tool) o->spec.payload_kg = o->spec.tool->mass;
  if (o->truth && o->limiter)
    throw std::invalid_argument("--truth and --limiter both name the controller's Limiter: give one");
  if (o->truth) o->spec.truth = *o->truth;
  if (o->limiter) o->spec.truth = *o->limiter;
  sim::set_replay_robot(&o->spec.truth, o->robot_urdf, "--robot");
}

void register_record(CLI::App& app) {
  auto* cmd = app.add_subcommand("record", "run one PTP start -> target -> start and write its recording (CSV)");
  auto* o = new MotionOptions;  // lives as long as the app
  auto* out = new std::string;
  auto* json = new bool(false);
  auto* program = new std::string;
  add_motion_options(cmd, o, kWithSpeed | kWithSeed | kWithLimiter | kWithTruth);
  cmd->add_option("--program", *program, "a motion program (JSON: start, tool, steps; README) instead of one PTP");
  cmd->add_option("--out", *out, "recording file (CSV)")->required();
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([cmd, o, out, json, program] {
    guarded("record", [&] {
      finish_motion_options(o);
      if (!program->empty()) refuse_beside_program(cmd, {"--speed"});
      const models::RobotDescription robot = models::load_default_robot();
      const auto summary = program->empty()
                               ? closed_loop::record_summary_json(*out, sim::record_experiment(robot, o->spec, *out))
                               : closed_loop::record_program(robot, sim::read_program(*program, robot), o->spec, *out);
      if (*json) std::cout << summary.dump() << std::endl;
      else std::printf("%s", closed_loop::describe_record_summary(summary).c_str());
    });
  });
}

void register_record_grid(CLI::App& app) {
  auto* cmd = app.add_subcommand("record-grid", "record the thesis's dataset (table 2-7) for every axis");
  struct Options {
    std::string out;
    std::string joints = "A1,A2,A3,A4,A5,A6,E1";
    std::uint64_t seed = 1;
    int jobs = closed_loop::default_jobs();
    bool extended = false;
    sim::TruthSpec truth;
    std::optional<models::LoadData> tool;
    bool json = false;
  };
  auto* o = new Options;
  cmd->add_option("--out", o->out, "output folder (one sub-folder per axis)")->required();
  add_mode_option(cmd, "--truth", &o->truth, [](const std::string& t) { return sim::parse_truth(t); },
                  "the cell the twin plays: reference, cell:FILE (twin cell) or learned:DIR")
      ->default_str(o->truth.name);
  cmd->add_option("--joint", o->joints, "axes to record")->capture_default_str();
  add_mode_option(cmd, "--tool", &o->tool, models::read_load_data, "one's own tool (JSON load data) for the payloads");
  cmd->add_option("--seed", o->seed, "base seed (each file gets its own, from its place in the grid)")
      ->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "parallel workers")->capture_default_str();
  cmd->add_flag("--extended", o->extended,
                "record the extended set instead: 50 % speed, and mid-range starts (states planners visit)");
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("record-grid", [&] {
      const GridSummary g = record_grid(o->out, parse_joints(o->joints), o->seed, o->jobs,
                                        o->extended ? GridKind::kExtended : GridKind::kThesis, o->truth, o->tool);
      const nlohmann::json summary = {{"dir", o->out}, {"experiments", g.experiments}, {"recorded", g.recorded},
                                      {"skipped_existing", g.experiments - g.recorded}, {"wall_s", g.wall_s},
                                      {"jobs", o->jobs}, {"truth", o->truth.key}};
      if (o->json) std::cout << summary.dump() << std::endl;
      else
        std::printf("record-grid: %zu experiments in %s (%zu recorded, %zu already there), %.1f s\n", g.experiments,
                    o->out.c_str(), g.recorded, g.experiments - g.recorded, g.wall_s);
    });
  });
}

}  // namespace twin::app
