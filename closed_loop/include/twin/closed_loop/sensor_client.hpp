// The sensor side of one RSI cycle, shared by `twin drive` and `twin bench --rsi`:
// read a <Rob>, step the planner, write the <Sen> that answers it. Nothing here
// allocates or throws once constructed: it runs inside the robot's 4 ms cycle.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/planner/following_monitor.hpp"
#include "twin/rsi/config.hpp"
#include "twin/rsi/message.hpp"
#include "twin/rsi/robot_lock.hpp"
#include "twin/rsi/udp.hpp"

namespace twin::app {

// deg or mm: a motion is reached when every axis it moves stands this near its
// target at rest (the twin's final-error target).
inline constexpr double kReachedError = 1e-3;

// The axes a <Rob> reports (AIPos, EIPos), SI; axes it leaves out keep `fallback`'s.
models::JointVector reported_pose(const rsi::RobotMessage& rob, const models::JointVector& fallback);

// A target that moves, given by the sensor each cycle (RSI exists for this):
// called before every planner step with the s since RSI start, it writes the
// target (SI, absolute) of the axes the motion moves into *target (which holds
// the last one) and returns whether that target is final (it will not move
// again: the motion may end once there). It runs on the 4 ms path: it must not
// allocate, block or throw. The plan must follow (PlannerKind::kFollow).
using TargetSource = std::function<bool(double t, models::JointVector* target)>;

class SensorClient {
 public:
  struct Options {
    bool relative = false;  // RSI_ON #RELATIVE: each correction adds to the previous
    // Cycles the target is held after the planner finished, before Stop: as long
    // as `twin plan` holds it (its settle plus the controller's 7-cycle latency).
    int settle_cycles = 58;
    // Whether the robot's reported pose follows the commands (see FollowingMonitor).
    planner::FollowingMonitor::Options following;
    // A moving target (one motion only); empty: the plan's own target.
    TargetSource target_source;
  };
  // Why the robot's own report says the motion is not going as commanded.
  struct Halt {
    bool halted = false;
    int axis = -1;          // the first axis off the commands' range
    double reported = 0;    // its reported position (deg or mm)
    double low = 0, high = 0;  // the range the recent commands swept, widened by the tolerance
  };
  // One motion of a program: its plan (from where the step before it ended) and
  // the cycles its target is held once planned, before the next step begins (or
  // Stop goes out, after the last).
  struct Step {
    StreamingPlanner* plan = nullptr;
    int hold_cycles = 0;
  };
  // How a step ended, by the robot's own report on its last cycle: reached when
  // the plan finished, the robot followed and every axis the step moves stands
  // within 1e-3 deg (mm) of its target. A step not reached sends Stop: the
  // steps after it never run.
  struct StepEnd {
    bool ended = false, reached = false;
    int cycle = 0;                         // the client's cycle count at its end
    double final_error = 0;                // deg or mm, the largest over the step's axes
    models::JointVector reported_kuka{};   // the robot's pose then
  };
  // `plan` must outlive the client; its start is the pose at RSI start, the base
  // of absolute corrections. Throws std::runtime_error for a config it cannot
  // write or steer with: ONLYSEND, or no axis correction for a moving axis.
  SensorClient(const rsi::RsiConfig& config, StreamingPlanner* plan, const Options& options);
  // A program's steps over one RSI session, one after another: each step's plan
  // starts where the one before it ends, corrections stay relative to the first
  // step's start (the pose at RSI start), and the robot must follow every axis
  // any step moves. Throws as above for any step's axes.
  SensorClient(const rsi::RsiConfig& config, std::vector<Step> steps, const Options& options);

  // Writes the answer to `rob` (its IPOC echoed) into `out`: the planner's next
  // command as a correction, and Stop once the motion is done and settled.
  // A robot whose reported pose has left the recent commands' range (it stopped
  // while the plan ran on) gets a Stop at once and halt() says where it stood.
  // Returns the length, 0 if `capacity` is too small.
  size_t answer(const rsi::RobotMessage& rob, char* out, size_t capacity);
  // A <Rob> as the config declares it; what it carries is noted for never_received().
  rsi::ParseStatus read(std::string_view datagram, rsi::RobotMessage* rob);
  // What the robot sent that the config does not declare (ignored).
  int undeclared_values() const { return undeclared_; }
  // Declared SEND values no <Rob> carried; declared RECEIVE values this client
  // has nothing for (sent as 0: user data, Cartesian corrections, strings).
  std::vector<std::string> never_received() const;
  std::vector<std::string> unfilled_receive() const;
  bool stop_sent() const { return stop_sent_; }
  const Halt& halt() const { return halt_; }
  planner::Result last_result() const { return result_; }
  // The step running (the last one run once Stop went out), and each step's end.
  size_t step() const { return step_; }
  const std::vector<StepEnd>& step_ends() const { return ends_; }

 private:
  // Closes the running step on the robot's pose `reported_kuka`: true when the
  // session goes on with the next step.
  bool end_step(const models::JointVector& reported_kuka);

  rsi::Layout layout_;
  std::vector<Step> steps_;
  std::vector<StepEnd> ends_;
  size_t step_ = 0;
  StreamingPlanner* plan_;
  models::JointVector base_{};  // the first step's start: what absolute corrections are relative to
  Options options_;
  // Relative mode: what the robot has added up so far, KUKA units, as written
  // (six decimals), so that rounding never accumulates into drift.
  models::JointVector sent_{};
  int settled_ = 0, cycles_ = 0;
  bool stop_sent_ = false;
  planner::Result result_ = planner::Result::kWorking;
  planner::FollowingMonitor following_;
  models::JointVector last_command_kuka_{};
  Halt halt_;
  std::array<bool, rsi::kMaxWireValues> received_{};
  int undeclared_ = 0;
};

// `twin drive`: the sensor client a user deploys, on its socket.
struct DriveOptions {
  std::string config, listen, log;  // config empty: the built-in example
  // The robot's address, "ADDR" or "ADDR:PORT"; empty: the first sender whose
  // <Rob> stands in the motion's pose becomes the robot (see rsi::RobotLock).
  std::string robot;
  ClosedLoopSpec spec;
  SensorClient::Options client;  // its settle_cycles follows from settle_cycles
  int settle_cycles = 50;        // cycles the target is held before Stop, as `twin plan --settle`
  double silence_s = 5;     // once locked: no <Rob> of the robot's for this long is a stop
  double connect_s = 60;    // before: no robot in the motion's pose for this long ends the run
  // deg or mm: how far an axis the motion does not move may stand from the motion's
  // pose at RSI start. A robot at standstill reports its encoders, which carry the
  // servo's standstill error and encoder noise (we found no published figure for a
  // KR C4); 0.01 is 10x the twin's final-error target. Set it for your cell.
  double pose_tolerance = 0.01;
  int quit_after = 0;       // > 0: stop answering after this many cycles, without Stop (a crash)
  int rt_priority = 0;
  // The motion the plan streams, for spec (its start adopted from the robot's
  // pose at RSI start, if it stands elsewhere): twin_motion on the twin; on a real
  // cell, the start and target alone. Required.
  std::function<PlannedMotion(const ClosedLoopSpec& spec)> plan_motion;
  // A program instead of spec's one motion (`twin drive --program`): its steps
  // over one RSI session, each planned with spec's planner and bounds from where
  // the step before it ended, its target held settle_cycles plus the step's wait.
  std::optional<sim::MotionProgram> program;
  // s, the controller's own run of the program, rests out (controller_program_time):
  // the yardstick of the program's time ratio; 0 off the twin (no ratio).
  double program_yardstick_s = 0;
  // Throws std::invalid_argument naming the first bad option of the client's own
  // (the motion's are plan_motion's to check).
  void check() const;
};

// One step of a program as the client saw it run.
struct DriveStepSummary {
  int step = 0;                          // its place in the program, from 1
  bool run = false, reached = false;     // run: it began (the steps after one not reached never do)
  std::vector<int> axes;                 // the axes it moves
  double time_to_target = 0, ptp_time = 0, time_ratio = 0;  // s, s (the twin's PTP; 0 off the twin)
  double final_error = 0;                // deg or mm, the robot's report at the step's end
  models::JointVector final_position{};  // SI, the robot's report then
  models::JointVector target{};          // SI
  std::string planner_result;
  std::vector<std::string> stop_reasons;
};

struct DriveSummary {
  bool reached = false;
  std::vector<std::string> stop_reasons;
  std::string planner_result, ended_by, restart, robot;
  std::string bounds_error;  // StreamingPlanner::bounds_failure() of the step that ended the session
  double time_ratio = 0, final_error = 0;  // final_error: deg or mm, the robot's own last report
  models::JointVector final_position{}, start{};  // SI
  int cycles = 0, late_packets = 0;  // late packets: the robot's own count (Delay)
  rsi::RobotLock::Counts ignored;
  int receive_buffer_bytes = 0;  // the socket's, as the kernel granted it (UdpSocket)
  int undeclared_values = 0;                               // SensorClient's count
  std::vector<std::string> never_received, unfilled_receive;  // declared, never filled
  Percentiles cycle_us, jitter_us;
  // A program's (DriveOptions::program): its file, every step that moves an axis,
  // the axes any step moves, and the totals: the steps' times to target, the
  // twin's PTPs of them, and the controller's own run of the program.
  std::string program;
  std::vector<DriveStepSummary> steps;
  std::vector<int> program_axes;
  double planned_s = 0, ptp_s = 0, controller_program_s = 0, program_time_ratio = 0;
};
// The keys of `twin plan --json` plus the RSI statistics and the datagrams ignored.
nlohmann::json to_json(const DriveSummary& summary);
std::string describe(const DriveSummary& summary);  // one line for a terminal

// Answers the robot until the motion is done, it goes silent or it stops
// following. Only the robot's own <Rob>s step the plan, reset the silence timer
// and give the final state. The models the spec needs must be in place.
// `listening` is called with the bound address once the socket is open (port 0
// picks a free one). Throws naming the option, or the robot's wrong pose.
DriveSummary run_drive(DriveOptions options, const std::function<void(const rsi::Endpoint&)>& listening = {});

}  // namespace twin::app
