// The fake robot: the twin's emulated KR C4 behind the RSI protocol, as `twin
// serve` and the demo run it. FakeRobot holds the controller's side of the RSI
// rules (what a <Rob> reports, which <Sen> answers a cycle, AXISCORR's clamp,
// AXISCORRMON, HOLDON and the RSI timeout); run_serve adds the socket and the clock.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/closed_loop/sensor_client.hpp"
#include "twin/models/inverse_kinematics.hpp"
#include "twin/rsi/config.hpp"
#include "twin/rsi/message.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/rsi_mode.hpp"

namespace twin::app {

class FakeRobot {
 public:
  struct Options {
    bool relative = false;            // RSI_ON #RELATIVE: corrections add up
    int timeout = 100;                // late packets in a row before the RSI timeout (ETHERNET object)
    double corr_limit_deg = 400;      // AXISCORR: the correction clamped to +-this (E1: x1000 mm)
    double max_correction_deg = 400;  // AXISCORRMON: beyond this RSI stops
    // User channels of SEND (digital inputs, GPIO, Tech.C) and the value the
    // robot reports in each, as a test sets its I/O: {"DiL", 5}, {"GPIO.01", 1}.
    std::vector<std::pair<std::string, double>> inputs;
    // How near a singularity a Cartesian correction may take the arm. The IK's own
    // defaults keep the joint step per mm at about 0.1 rad; the controller stops
    // well before, where 10 mm/s needs under about 0.2 rad/s of any axis (elbow and
    // wrist 5 deg from stretched or aligned, the wrist centre 5 cm from A1's axis).
    // KUKA does not publish its own margins.
    models::IkTolerances singularity{0.05, 5 * M_PI / 180, 5 * M_PI / 180};
    bool IsValid(std::string* why) const;
  };
  enum class Ended { kNo = 0, kClientStop, kAxisCorrMon, kTimeout, kControlledStop };
  // Cartesian corrections (RKorr X Y Z in mm, A B C in deg, as POSCORR takes them):
  // the flange's pose at RSI start moved by X Y Z in the world frame (the frame of
  // RIst) and turned by A B C (KUKA's Z, Y', X'' angles) about the flange's origin
  // in that frame; then the inverse kinematics on the branch the robot is in,
  // seeded with the last solution. A pose that is singular, out of reach or past a
  // software limit is an error stop of the controller, braked under control.

  // `controller` must outlive this and be started at `start` (SI).
  FakeRobot(const rsi::RsiConfig& config, sim::RsiController* controller, const models::JointVector& start,
            const Options& options);

  // This cycle's <Rob>: the measured pose, the setpoint, the flange, Delay (late
  // packets so far) and the IPOC. Returns the length, 0 if `capacity` is too small.
  size_t write_robot(char* out, size_t capacity);
  // A datagram from the sensor's address during this cycle. True once it is this
  // cycle's answer (it parses and echoes this cycle's IPOC); anything else is
  // as good as nothing: the cycle is late unless a valid answer follows.
  bool offer(const char* data, size_t length);
  // Closes the cycle: the answer's correction goes to the controller. A value
  // the answer lacks, or every value when none came, is its last one where the
  // config says HOLDON="1" and 0 where it says 0 (a correction then falls back to
  // the start pose). With ONLYSEND no answer is waited for, none is late. Returns why RSI ended, kNo while it runs on. A
  // controlled stop runs the braking to rest (up to `max_cycles` in all).
  Ended end_cycle(int max_cycles);

  int cycles() const { return cycles_; }
  int late_packets() const { return late_; }
  int late_in_a_row() const { return late_in_a_row_; }
  const std::vector<std::string>& stop_reasons() const { return stops_; }
  // What the sensor sent that the config does not declare (ignored), and
  // answers refused outright (malformed, more values than declared).
  int undeclared_values() const { return undeclared_; }
  int refused_answers() const { return refused_; }
  // Declared RECEIVE values no answer carried; declared SEND values the twin has
  // no data for (sent as 0).
  std::vector<std::string> never_received() const;
  std::vector<std::string> unfilled_send() const;
  const sim::RsiController& controller() const { return *controller_; }

 private:
  bool apply_answer();
  // The joint offsets of this cycle's Cartesian correction; false (and the
  // controller stopping) when the IK has no solution on the robot's branch.
  bool cartesian_offsets(models::JointVector* offsets);
  // The values in force this cycle: the answer's, else HOLDON's (nullptr: none came).
  void hold_on(const rsi::SensorMessage* answer);

  rsi::RsiConfig config_;
  rsi::Layout layout_;
  sim::RsiController* controller_;
  models::JointVector start_;
  Options options_;
  std::uint64_t ipoc_ = 1000;
  models::JointVector correction_{}, total_kuka_{};
  rsi::SensorMessage answer_;
  rsi::WireData last_;                                // the values in force, for HOLDON
  rsi::WireData inputs_;                              // the user channels' values (Options::inputs)
  std::array<bool, rsi::kMaxWireValues> set_{};       // which of them an input sets
  bool cartesian_ = false;                            // the config declares RKorr-like values
  models::JointLimits limits_;
  Eigen::Isometry3d start_flange_ = Eigen::Isometry3d::Identity();
  models::JointVector ik_seed_{};
  std::array<double, 6> rk_total_{};                  // mm, deg: the Cartesian correction so far
  std::string poscorr_stop_;                          // why the IK stopped the robot
  std::array<bool, rsi::kMaxWireValues> received_{};  // ever carried by an answer
  bool answered_ = false;
  int late_ = 0, late_in_a_row_ = 0, cycles_ = 0, undeclared_ = 0, refused_ = 0;
  std::vector<std::string> stops_;
};
const char* to_string(FakeRobot::Ended ended);

struct ServeOptions {
  std::string config, sensor, bind = "127.0.0.1:0", log;  // config empty: the built-in example
  sim::ExperimentSpec motion;       // its limiter is the truth the twin plays
  // A program file (`twin serve --program`): the robot starts at the program's
  // start pose with its tool (motion's own pose and tool then unused) and serves
  // until the client's Stop after its last step.
  std::string program;
  bool lockstep = false;            // wait for each reply instead of the 4 ms wall clock
  // In lock-step, the wait for one reply: a client silent this long counts as
  // late (the 4 ms deadline of the wall clock, stretched for a loaded machine).
  double lockstep_wait_s = 5;
  FakeRobot::Options robot;
  std::vector<std::string> inputs;  // "TAG=VALUE": into robot.inputs (what a test sets on the robot's I/O)
  int max_cycles = 100000;
  double jitter = 0.005;            // relative jitter of the limit monitor
  int rt_priority = 0;
};

struct ServeSummary {
  int cycles = 0, late_packets = 0;
  // The robot's own clock: cycles that began over 1 ms after their tick (this
  // process was not scheduled), which a real controller never has.
  int robot_overruns = 0;
  double robot_worst_overrun_us = 0;
  int ignored_datagrams = 0;  // from addresses other than the sensor's
  int receive_buffer_bytes = 0;  // the socket's, as the kernel granted it (UdpSocket)
  int undeclared_values = 0, refused_answers = 0;          // FakeRobot's counts
  std::vector<std::string> never_received, unfilled_send;  // declared, never filled
  std::vector<std::string> stop_reasons;
  std::string ended_by = "max cycles";
  models::JointVector final_position{};  // SI
  std::string sensor;
  bool lockstep = false;
  std::string program;    // ServeOptions::program
  int program_steps = 0;  // its steps
};
nlohmann::json to_json(const ServeSummary& summary);
std::string describe(const ServeSummary& summary);  // one line for a terminal

// Runs the robot until the client's Stop, a stop or max_cycles. Throws for bad
// options, with the option named, and when the log cannot be written.
ServeSummary run_serve(const ServeOptions& options);

// The robot and the client in one process, on loopback, the client first (it
// binds a free port the robot then sends to). Either side's error is rethrown.
// Without drive.plan_motion the client plans on the twin's motion (twin_motion).
std::pair<ServeSummary, DriveSummary> run_serve_and_drive(ServeOptions serve, DriveOptions drive);

}  // namespace twin::app
