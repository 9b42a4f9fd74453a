// The two RSI endpoints as functions: `twin serve` (the fake robot: the twin
// behind the protocol) and `twin drive` (the sensor client: the planner answering
// each <Rob>). `twin demo` runs both in one process, on loopback.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/closed_loop.hpp"
#include "commands.hpp"
#include "twin/planner/following_monitor.hpp"
#include "twin/rsi/udp.hpp"

namespace twin::app {

struct ServeOptions {
  std::string config, sensor, bind = "127.0.0.1:0", log;  // config empty: the built-in example
  MotionOptions motion;             // finished (finish_motion_options) before run_serve
  bool lockstep = false;
  bool relative = false;            // RSI_ON #RELATIVE: corrections add up
  int timeout = 100;                // late packets in a row before the RSI timeout (ETHERNET object)
  double corr_limit_deg = 400;      // AXISCORR: the correction clamped to +-this (E1: x1000 mm)
  double max_correction_deg = 400;  // AXISCORRMON: beyond this RSI stops
  int max_cycles = 100000;
  double jitter = 0.005;
  int rt_priority = 0;
  bool json = false;
};
// Runs the robot until the client's Stop, a stop or max_cycles; returns the
// summary (cycles, late packets, stops with reasons, final position). Throws for
// bad options, with the option named.
nlohmann::json run_serve(const ServeOptions& options);

struct DriveOptions {
  std::string config, listen, log;  // config empty: the built-in example
  // The robot's address, "ADDR" or "ADDR:PORT"; empty: the first sender whose
  // <Rob> stands in the motion's pose becomes the robot (see rsi::RobotLock).
  std::string robot;
  MotionOptions motion;
  ClosedLoopSpec spec;
  bool relative = false;
  int settle_cycles = 50;
  double silence_s = 5;     // once locked: no <Rob> of the robot's for this long is a stop
  double connect_s = 60;    // before: no robot in the motion's pose for this long ends the run
  planner::FollowingMonitor::Options following;
  int quit_after = 0;  // > 0: stop answering after this many cycles, without Stop (a crash)
  int rt_priority = 0;
  bool json = false;
};
// Answers the robot until the motion is done, it goes silent or it stops
// following; returns the keys of `twin plan --json` plus the RSI statistics and
// the datagrams ignored (other senders, stale IPOCs). Only the robot's own
// <Rob>s step the plan, reset the silence timer and give the final state. `listening` is called with
// the bound address once the socket is open (port 0 picks a free one).
nlohmann::json run_drive(DriveOptions* options, const std::function<void(const rsi::Endpoint&)>& listening = {});

}  // namespace twin::app
