// twin serve (the fake robot: the twin behind the RSI protocol) and twin drive
// (the sensor client a user deploys: the planner answering each <Rob>); both live
// in closed_loop (fake_robot.hpp, sensor_client.hpp).
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "twin/closed_loop/endpoints.hpp"
#include "twin/closed_loop/fake_robot.hpp"
#include "twin/closed_loop/rsi_check.hpp"

namespace twin::app {

namespace {

// An endpoint's options, its motion's as the command line gives them, and --json.
template <typename Options>
struct EndpointCommand {
  Options run;
  MotionOptions motion;
  std::string program, stream;  // --program FILE, --target-stream FILE (drive)
  bool json = false;
};
using ServeCommand = EndpointCommand<ServeOptions>;
using DriveCommand = EndpointCommand<DriveOptions>;

void register_rsi_check(CLI::App& app) {
  auto* cmd = app.add_subcommand("rsi-check", "what an RSI Ethernet config makes each side send and expect, and its problems");
  auto* config = new std::string;
  auto* json = new bool(false);
  cmd->add_option("--config", *config, "the RSI Ethernet config XML")->required();
  cmd->add_flag("--json", *json, "print one JSON line: send, receive ({tag, type, indx, holdon, use}), problems");
  cmd->callback([config, json] {
    guarded("rsi-check", [&] {
      const RsiCheck check = check_rsi_config(rsi::read_config(*config));
      if (*json) std::cout << to_json(check).dump() << std::endl;
      else std::printf("%s", describe(check).c_str());
    });
  });
}

void register_serve(CLI::App& app) {
  auto* cmd = app.add_subcommand("serve", "the fake robot: the twin behind the RSI protocol (sends <Rob> every 4 ms)");
  auto* o = new ServeCommand;
  FakeRobot::Options& robot = o->run.robot;
  cmd->add_option("--config", o->run.config, "RSI Ethernet config XML (default: the shipped example, built in)");
  cmd->add_option("--sensor", o->run.sensor, "the sensor's ADDR:PORT (where <Rob> goes)")->required();
  cmd->add_option("--bind", o->run.bind, "this robot's own ADDR:PORT")->capture_default_str();
  add_motion_options(cmd, &o->motion, kWithSeed | kWithLimiter | kWithTruth);
  cmd->add_option("--program", o->run.program, "a motion program (JSON; README): start there with its tool, serve every step");
  cmd->add_flag("--lockstep", o->run.lockstep, "wait for each reply instead of the 4 ms wall clock (same results, faster)");
  cmd->add_flag("--relative", robot.relative, "corrections relative to the previous cycle (RSI_ON #RELATIVE)");
  cmd->add_option("--timeout", robot.timeout, "late packets in a row before the RSI timeout")->capture_default_str();
  cmd->add_option("--corr-limit", robot.corr_limit_deg, "AXISCORR: corrections clamped to +-this, deg (E1: x1000 mm)")
      ->capture_default_str();
  cmd->add_option("--max-correction", robot.max_correction_deg, "AXISCORRMON: RSI stops beyond this, deg (E1: x1000 mm)")
      ->capture_default_str();
  cmd->add_option("--max-cycles", o->run.max_cycles, "end after this many cycles")->capture_default_str();
  cmd->add_option("--jitter", o->run.jitter, "relative jitter of the limit monitor")->capture_default_str();
  cmd->add_option("--rt-priority", o->run.rt_priority, "run the cycle at this SCHED_FIFO priority, memory locked (0 = off)")
      ->capture_default_str();
  cmd->add_option("--log", o->run.log, "log every exchanged message to this file");
  cmd->add_option("--input", o->run.inputs, "TAG=VALUE: a user channel of SEND the robot reports (digital I/O, GPIO)");
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([cmd, o] {
    guarded("serve", [&] {
      finish_motion_options(&o->motion);
      if (!o->run.program.empty()) refuse_beside_program(cmd, {});
      o->run.motion = o->motion.spec;
      const ServeSummary summary = run_serve(o->run);
      if (o->json) std::cout << to_json(summary).dump() << std::endl;
      else std::printf("%s\n", describe(summary).c_str());
    });
  });
}

void register_drive(CLI::App& app) {
  auto* cmd = app.add_subcommand("drive", "the sensor client: answers each <Rob> with the planner's next correction");
  auto* o = new DriveCommand;
  DriveOptions& run = o->run;
  cmd->add_option("--config", run.config, "the cell's RSI Ethernet config XML (default: the shipped example, built in)");
  cmd->add_option("--listen", run.listen, "ADDR:PORT to bind (the config's IP_NUMBER:PORT on a cell)")->required();
  add_motion_options(cmd, &o->motion, kMotionOnly);
  cmd->add_option("--program", o->program, "a motion program (JSON; README): its steps one after another, one RSI session");
  cmd->add_option("--target-stream", o->stream, "follow a target that moves (CSV t,<axes>; README) from --start-pose");
  cmd->add_option("--robot", run.robot,
                  "the robot's ADDR or ADDR:PORT; only it is answered (default: the first sender in the motion's pose)");
  add_closed_loop_options(cmd, &run.spec, true);
  cmd->add_flag("--relative", run.client.relative, "corrections relative to the previous (RSI_ON #RELATIVE)");
  cmd->add_option("--settle", run.settle_cycles, "cycles to hold the target before sending Stop")->capture_default_str();
  cmd->add_option("--silence", run.silence_s, "s without a <Rob> from the robot before it counts as stopped")
      ->capture_default_str();
  cmd->add_option("--connect-timeout", run.connect_s, "s to wait for the robot's first <Rob> in the motion's pose")
      ->capture_default_str();
  cmd->add_option("--follow-tolerance", run.client.following.tolerance,
                  "deg (E1: mm) the robot may lag outside the range of the recent commands before it counts as stopped")
      ->capture_default_str();
  cmd->add_option("--follow-window", run.client.following.window_cycles, "cycles of commands the pose is checked against")
      ->capture_default_str();
  cmd->add_option("--rt-priority", run.rt_priority, "answer at this SCHED_FIFO priority, memory locked (0 = off)")
      ->capture_default_str();
  cmd->add_option("--pose-tolerance", run.pose_tolerance, "deg (E1: mm) a still axis may stand off the pose at RSI start")
      ->capture_default_str();
  cmd->add_option("--quit-after", run.quit_after, "stop answering after this many cycles, sending no Stop (a crash)");
  cmd->add_option("--log", run.log, "log every exchanged message to this file");
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([cmd, o] {
    guarded("drive", [&] {
      finish_motion_options(&o->motion);
      if (!o->program.empty()) refuse_beside_program(cmd, {});
      if (!o->stream.empty() && (cmd->count("--joint") || cmd->count("--target")))
        throw std::invalid_argument("--joint, --target: not with --target-stream (the stream names its axes and targets)");
      take_motion(o->motion, &o->run.spec);
      if (!o->stream.empty() && cmd->count("--planner") == 0) o->run.spec.planner = PlannerKind::kFollow;
      closed_loop::drive_on_twin(&o->run, o->program, o->stream);
      const DriveSummary summary = run_drive(o->run);
      if (o->json) std::cout << to_json(summary).dump() << std::endl;
      else std::printf("%s\n", describe(summary).c_str());
      require_bounds_held(summary.bounds_error);  // after the summary: a robot moved
    });
  });
}

}  // namespace

void register_rsi_endpoints(CLI::App& app) {
  register_serve(app);
  register_drive(app);
  register_rsi_check(app);
}

}  // namespace twin::app
