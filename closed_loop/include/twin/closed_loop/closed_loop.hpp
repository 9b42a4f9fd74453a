// The closed loop, wired once: a planner streams a motion into the emulated KR C4
// in RSI correction mode, one 4 ms command at a time, against the twin's truth
// (the reference Limiter) and its controlled stops. `twin plan` runs it in
// process; the RSI endpoints reuse it.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/planner/planner.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/rsi_mode.hpp"
#include "twin/sim/program.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {

// s, the IPO cycle RSI runs at: one <Rob> and one correction per cycle.
inline constexpr double kRsiCycleS = 0.004;

// Axis positions (SI) as {"A1": deg, ..., "E1": mm}, for JSON summaries.
nlohmann::json kuka_pose(const models::JointVector& q);
// Axes by name, "A1,A3,E1" (as --joint takes them).
std::string axes_list(const std::vector<int>& axes);

// --planner: ours (safe-brake; follow, for a target that moves; ceres-horizon,
// a receding horizon on safe-brake's path), or the thesis's one-step and horizon problems.
enum class PlannerKind { kSafeBrake, kThesisOneStep, kThesisHorizon, kFollow, kCeresHorizon };
// Ours ask the Limiter's limits (the learned envelope, or the truth's for
// --bounds oracle); the thesis's ask the next-sample model, and take a Q2.
inline bool plans_from_limits(PlannerKind planner) {
  return planner == PlannerKind::kSafeBrake || planner == PlannerKind::kFollow ||
         planner == PlannerKind::kCeresHorizon;
}
// --bounds: where the planner's bounds come from (see closed_loop.cpp).
enum class BoundsKind { kOracle, kArtificial, kReal };
// The option's text, once, at option time: throws std::invalid_argument naming
// `option` and listing the valid values.
PlannerKind parse_planner(const std::string& text, const std::string& option = "--planner");
BoundsKind parse_bounds(const std::string& text, const std::string& option = "--bounds");
const char* to_string(PlannerKind planner);  // as the option spells it
const char* to_string(BoundsKind bounds);

struct ClosedLoopSpec {
  sim::ExperimentSpec motion;            // joints, pose, payload, start, target, seed, and the truth:
                                         // the cell the twin plays (its Limiter, monitor, yardstick PTP)
  PlannerKind planner = PlannerKind::kSafeBrake;
  BoundsKind bounds = BoundsKind::kReal;
  std::string model_dir = "data/models"; // learned models: envelope/ (safe-brake), xgb_conservative/ (thesis)
  std::string data;                      // the recordings they come from ("" = the thesis grid in data/)
  std::string robot_urdf;                // the learner's rigid-body model (--robot; "" = the shipped one):
                                         // the planner's and its models', never the truth's
  double q2 = 0;                         // thesis planners' Q2 (0 = their default)
  // Thesis planners: "n_steps=5,s=100" sets ThesisOptions the thesis gives no
  // number for (n_steps, s, s_u, q1); "" keeps the defaults.
  std::string thesis_options;
  double margin = 0.975;                 // safe-brake: share of the limits planned for
  double jerk_weight = -1;               // ceres-horizon's (< 0: its default)
  // The target moves (a target stream, a sensor's): follow and ceres-horizon
  // follow it (ceres-horizon then on follow, not on safe-brake's path).
  bool moving_target = false;
  sim::RsiModeOptions rsi;               // latency, monitor jitter; seed from motion.seed
  int settle_cycles = 50;                // after the last command, before the final error
  // The axes the trace covers, motion.joints among them (empty: motion.joints): a
  // program's step traces every axis the program moves, so that its steps make one trace.
  std::vector<int> trace_axes;
};

// A program's step `step` as one motion: from `from_kuka` (the pose the last step
// ended in; every axis) to its target, on the axes it moves, with the program's
// tool. False for a step that moves no axis (a wait only). Plain data, no twin:
// the sensor client plans a program's steps with it too.
bool program_step_motion(const sim::MotionProgram& program, size_t step, const models::JointVector& from_kuka,
                         sim::ExperimentSpec* motion);

// One cycle of a closed-loop run, for plots (thesis figures 4-2, 5-2, 2-5): per
// moving axis the command with its derivatives, what the twin measured, and the
// true limits at the command. KUKA units (deg or mm, per s, s^2, s^3).
struct TraceAxis {
  double q = 0, v = 0, a = 0, j = 0, q_measured = 0;
  double v_bound = 0, a_upper = 0, a_lower = 0, j_bound = 0, target = 0;
};
struct TraceRow {
  double t = 0;
  bool stop = false;             // the monitor stopped the motion on this cycle
  // After a stop: the controller brakes on its own, and q, v, a, j are its
  // setpoint (not a command); such rows never count in max_limit_ratio.
  bool braking = false;
  std::vector<TraceAxis> axes;   // in the order of motion.joints
};

struct ClosedLoopResult {
  bool reached = false;
  // Thesis planners on a recorded profile (oracle, artificial): the run lasts the
  // recorded duration, as the thesis simulated, and is "successful" (tables
  // 4-1, 4-2) when every cycle of it solved and nothing stopped it; what is left
  // to the target then is its end offset (final_command_error).
  bool solved_through = false;
  std::string planner_result;            // the planner's last Result
  std::string bounds_error;              // StreamingPlanner::bounds_failure(): "" unless the bounds failed
  std::vector<sim::ControlledStop> stops;
  double time_to_target = 0;             // s, commands until the planner finished
  double ptp_time = 0;                   // s, the controller's own 100 % PTP
  double time_ratio = 0;
  double final_error = 0;                // deg or mm, largest over the moving axes, measured at rest
  double final_command_error = 0;        // deg or mm, the last command against the target
  double max_limit_ratio = 0;            // executed |v|, |a|, |j| (command differences) over the true limits
  std::string max_limit;                 // which axis and limit that was
  double jerk_rms = 0;                   // deg or mm per s^3, the commands' (differences) until the target, largest axis
  int fallbacks = 0;                     // cycles a planner with a fallback took it (ceres-horizon)
  // Thesis planners on a recorded profile (first moving axis): where the run
  // went, to explain tables 4-1 and 4-2. How far the command was behind the
  // profile (deg or mm, along the motion) when the profile reached its cruise and
  // when it began to brake (the end offset is the third figure); for a run that
  // failed, the profile's phase then and the snap interval (KUKA units/s^4,
  // along the motion) the velocity look-ahead (4-3f/g) needed against the
  // input bounds (4-6), |u| <= allowed. All 0 for a run the monitor stopped, and a
  // lag is 0 where the run ended before it.
  struct ThesisTrail {
    double lag_at_cruise = 0, lag_at_braking = 0;
    double slower_at_braking = 0;  // deg or mm/s: the profile's speed less the command's, there
    std::string failed_in;  // "accelerating", "cruising", "braking"; empty if it did not fail
    double needed_lower = 0, needed_upper = 0, allowed = 0;
  } thesis;
  double cycle_us_p50 = 0, cycle_us_p99 = 0, cycle_us_max = 0;  // planner step incl. bounds
  std::vector<double> cycle_us;          // every cycle's, for pooled percentiles
  int cycles = 0;
  // Per cycle, for plots: time, command and measured position of the first moving axis (SI).
  std::vector<double> time, command, measured;
  models::JointVector final_position{};  // measured at the end (SI)
  std::vector<TraceRow> trace;           // every cycle from the fourth command on, then any braking
  std::vector<models::JointVector> positions;  // measured, every cycle (SI), a stop's braking included
};

// p50, p99 and max of a sample (timings, ratios); zeros for none.
struct Percentiles {
  double p50 = 0, p99 = 0, max = 0;
};
Percentiles percentiles(std::vector<double> x);
// Microseconds from a to b: what the endpoints and the benchmarks time with.
inline double micros(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

// A correction as it travels in RSI: KUKA units relative to the start, written
// with six decimals and read back. The in-process loop sends exactly what the RSI
// client would, so the two give the same motion to the last digit.
double wire_value(double kuka);
models::JointVector wire_correction(const models::JointVector& start, const models::JointVector& command);

// Throws std::invalid_argument naming the option that is out of range (cheap:
// before any model is trained or motion recorded).
void validate(const ClosedLoopSpec& spec);
// The planner spec names, its options checked (throws naming --margin or --q2).
// follow keeps `robot`'s software limits (without one: none, for checking options).
std::unique_ptr<planner::Planner> make_planner(const ClosedLoopSpec& spec, const models::RobotDescription* robot = nullptr);
// The same, and the motion: its axes, pose, payload and range (sim::validate),
// and that it moves at all.
void validate(const ClosedLoopSpec& spec, const models::RobotDescription& robot);

// The motion a planner streams: where it starts and ends, and what only the twin
// knows of it. On the twin, twin_motion() fills it all; a sensor client on a real
// cell fills start and target alone (no yardstick: its time ratio is 0; no
// oracle: --bounds oracle and artificial are refused).
struct PlannedMotion {
  models::JointVector start{}, target{};     // SI
  std::vector<planner::State> ptp_profile;   // the controller's own 100 % PTP, per cycle: measured (encoder noise), FFD derivatives
  double ptp_time = 0;                       // s, its duration: the yardstick of time ratios
  limiter::Limiter* truth_limiter = nullptr;  // the truth's Limiter: safe-brake's oracle bounds
  std::shared_ptr<void> owner;               // keeps truth_limiter alive
  // A target that moves may lie on either side of the start: the learned
  // envelope is then asked for start -> target and for its mirror image about the
  // start, and the smaller limits of the two hold (follow).
  bool both_ways = false;
};
// On the twin: sim::validate's start and target (refused when the motion has
// length zero), the PTP recorded under spec.motion.truth (the twin's Limiter, which its monitor
// and the yardstick PTP use), and the truth's Limiter for
// --bounds oracle. Throws std::invalid_argument naming the option.
PlannedMotion twin_motion(const models::RobotDescription& robot, const ClosedLoopSpec& spec);

// The planner's side of the loop on its own: builds the bounds source and the
// planner for spec's motion, then gives one command per cycle (SI, absolute). The
// in-process loop and the RSI sensor client both run it. Its library
// (twin_sensor_client) does not link the twin: a client on a real cell needs none.
class StreamingPlanner {
 public:
  // The planner on `motion` with the models in spec.model_dir, knowing `robot`
  // (the learner's: the models' rigid-body model, refused if they were trained
  // with another). Throws std::invalid_argument naming a bad option, or bounds
  // the motion cannot give.
  // `bounds`, if given, is the planner's bounds source instead of spec.bounds's
  // (a predictor under trial: planner/function_bounds.hpp); it must outlive the
  // planner, and no model is loaded for it.
  StreamingPlanner(const models::RobotDescription& robot, const ClosedLoopSpec& spec, PlannedMotion motion,
                   planner::BoundsSource* bounds = nullptr);
  // On the twin whose truth runs on `robot`: StreamingPlanner(the learner's
  // robot, spec.robot_urdf, spec, twin_motion(robot, spec), bounds).
  StreamingPlanner(const models::RobotDescription& robot, const ClosedLoopSpec& spec,
                   planner::BoundsSource* bounds = nullptr);
  ~StreamingPlanner();
  // The next command; the last one again once the planner has finished or failed.
  // follow steps on after it has finished: its target may move again.
  planner::Result step(models::JointVector* command);
  // The target of the next step (SI), for a planner that follows a moving one
  // (follow); the others plan to motion.target and ignore it. Allocation-free.
  void set_target(const models::JointVector& target);
  // The target it plans to now (SI): set_target's last, else the motion's.
  const models::JointVector& current_target() const;
  // The planner's own state (SI) after its last step: position, v, a, j.
  const planner::State& state() const;
  planner::Result result() const { return result_; }
  // Why the bounds failed, once result() is kBoundsFailed: the source, the cycle,
  // the call and the pose it failed at, in one line; "" otherwise.
  std::string bounds_failure() const;
  int finished_at() const { return finished_at_; }  // cycles, -1 until finished (follow: since it last got there)
  const models::JointVector& start() const { return motion_.start; }
  const models::JointVector& target() const { return motion_.target; }
  double ptp_time() const { return motion_.ptp_time; }  // 0 without the twin
  const std::vector<double>& cycle_us() const { return cycle_us_; }
  int fallbacks() const { return fallbacks_; }  // OutputParameter::fell_back, counted
  const planner::Planner& planner() const;
  const PlannedMotion& motion() const { return motion_; }

 private:
  struct Parts;
  std::unique_ptr<Parts> parts_;
  PlannedMotion motion_;
  models::JointVector command_{};
  planner::Result result_ = planner::Result::kWorking;
  int cycles_ = 0, finished_at_ = -1, fallbacks_ = 0;
  std::vector<double> cycle_us_;
};

// The learned models `spec` needs (the envelope, or the conservative next-sample
// model) must be in spec.model_dir (model_store.hpp checks and trains them).
// `robot` is the truth's (its physics, Limiter and monitor); the planner's is
// spec.robot_urdf's. Throws std::invalid_argument naming the bad option.
// `bounds`: the planner's bounds source instead of spec.bounds's, as
// StreamingPlanner takes it; the truth (the twin's Limiter and monitor) stays the
// truth's.
ClosedLoopResult run_closed_loop(const models::RobotDescription& robot, const ClosedLoopSpec& spec,
                                 planner::BoundsSource* bounds = nullptr);
// A run whose bounds failed (`bounds_error`, ClosedLoopResult's or a drive's) is
// a broken model, not a result: a command that ran it throws std::runtime_error
// with it before it writes anything. Campaigns and tuning record it instead.
void require_bounds_held(const std::string& bounds_error);

// `twin plan --program`: the program's steps in closed loop one after another,
// each from the pose the last one reached, with the program's tool; the planner
// streams at its limits whatever a step's speed level. A step the robot does not
// reach ends the program there.
struct ProgramLoopResult {
  std::vector<ClosedLoopResult> steps;  // per step that moves an axis, in order
  std::vector<int> step_index;          // its place in the program
  std::vector<int> axes;                // every axis the program moves (each step's trace has them all)
  bool reached = false;                 // every step reached, no stop
  int stops = 0;
  double planned_s = 0;                 // the steps' times to target
  double ptp_s = 0;                     // the controller's own PTPs of the same steps at 100 %
  double controller_program_s = 0;      // the controller running the program (its speeds), motion time
};
ProgramLoopResult run_program_closed_loop(const models::RobotDescription& robot, const sim::MotionProgram& program,
                                          const ClosedLoopSpec& base);
// s: the controller running the program on `truth`'s cell at the program's speed
// levels, its rests (the exact-stop rests and the steps' waits) taken out: the
// yardstick of a program's time ratio.
double controller_program_time(const models::RobotDescription& robot, const sim::MotionProgram& program,
                               const sim::TruthSpec& truth, std::uint64_t seed);

}  // namespace twin::app
