// Bounds sources, per --bounds:
// - oracle: the derivatives of the controller's own 100 % profile of this motion,
//   recorded on the twin (thesis chapter 4); for safe-brake, the reference
//   Limiter's limits (the truth: the Limiter the recordings came from).
// - artificial: the learned next-sample model applied to the recorded 100 %
//   profile's state (figure 5-1); real: applied to the planner's own state (figure
//   5-7). safe-brake asks limits along its own path either way, from the learned
//   envelope (envelope.hpp), so for it artificial and real are the same.
#include "twin/closed_loop/closed_loop.hpp"

#include "thesis_settings.hpp"

#include "loop_internals.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/learned_limiter.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/planner/safe_brake.hpp"
#include "twin/planner/thesis_planners.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {
namespace {

using Clock = std::chrono::steady_clock;
using models::JointVector;
using models::kAxes;

// The controller's cycle, as the twin runs it: one command per cycle.
const double kCycle = sim::TwinOptions().cycle;

// The recorded 100 % profile of the motion, per cycle, SI: position and FFD
// derivatives (thesis section 2-2) of what the twin measured under the
// controller's own PTP.
std::vector<planner::State> record_profile(const models::RobotDescription& robot, const sim::ExperimentSpec& motion,
                                           const sim::JointVector& start, const sim::JointVector& target,
                                           const limiter::DerivationOptions& derivation) {
  const models::Payload payload = sim::declared_payload(motion);
  sim::Truth truth(motion.truth, robot, payload);
  sim::Twin& twin = truth.twin();
  sim::KrC4 controller(twin, truth.limiter());
  sim::ProgramOptions program;
  program.rest_cycles = 0;
  const sim::ProgramResult run = controller.run(start, {target}, program);
  if (!run.ok()) throw std::runtime_error("controller PTP failed: " + run.error);
  // Measured as a recording is, encoder noise included: the thesis derived its
  // bounds from measured positions, and a noise-free profile's jerk is flat to
  // 1e-6 rad/s^3 at cruise, which pins the input bounds (4-6) to u = 0 there.
  limiter::Recording measured;
  sim::measure_samples(run, start, motion.seed, motion.encoder_noise, &measured);
  std::vector<planner::State> p(measured.position_kuka.size());
  std::vector<double> q(p.size());
  for (int i = 0; i < kAxes; ++i) {
    for (size_t k = 0; k < q.size(); ++k) q[k] = models::from_kuka(i, measured.position_kuka[k][i]);
    const limiter::Derivatives d = limiter::derive(q, twin.options().cycle, derivation);
    for (size_t k = 0; k < q.size(); ++k) p[k][i] = {q[k], d.v[k], d.a[k], d.j[k]};
  }
  return p;
}


// Stopping from the rated velocity at the smallest deceleration takes about 1 s;
// then the brakes hold, and the servo settles, for 100 ms more.
constexpr int kMaxBrakingCycles = 2000, kHeldCycles = 25;

// The largest axis's: the smoothness planners compete on.
double command_jerk_rms(const std::vector<JointVector>& commands, const std::vector<int>& axes, int cycles) {
  double worst = 0;
  for (int axis : axes) worst = std::max(worst, axis_jerk_rms(commands, axis, cycles));
  return worst;
}

TraceAxis trace_axis(int axis, const sim::AxisSetpoint& state, double q_measured, const limiter::Limits& lim,
                     double target) {
  const double u = models::kuka_per_si(axis);
  const limiter::AxisLimits& l = lim.axis[axis];
  return {models::to_kuka(axis, state.q), state.v * u, state.a * u, state.j * u, models::to_kuka(axis, q_measured),
          l.velocity * u, l.accel_pos * u, -l.accel_neg * u, l.jerk * u, models::to_kuka(axis, target)};
}

}  // namespace

namespace {

// Where a thesis planner's run went against its recorded profile (ClosedLoopResult::
// ThesisTrail): the profile's cruise is where its speed is within 1 % of its peak.
// Step k's command is planned against profile sample k + 1 (OracleBounds).
ClosedLoopResult::ThesisTrail thesis_trail(const StreamingPlanner& plan, const std::vector<JointVector>& commands,
                                           int axis) {
  ClosedLoopResult::ThesisTrail trail;
  const std::vector<planner::State>& profile = plan.motion().ptp_profile;
  const double s = plan.target()[axis] >= plan.start()[axis] ? 1.0 : -1.0, unit = models::kuka_per_si(axis);
  double peak = 0;
  for (const planner::State& x : profile) peak = std::max(peak, s * x[axis].v);
  size_t cruise = profile.size(), braking = 0;
  for (size_t i = 0; i < profile.size(); ++i)
    if (s * profile[i][axis].v >= 0.99 * peak) cruise = std::min(cruise, i), braking = i;
  // commands[3 + k] is step k's, planned for sample k + 1; a run that ended
  // before sample i has no lag there (0).
  auto lag_at = [&](size_t i) {
    return i + 2 < commands.size() && i < profile.size() ? s * (profile[i][axis].q - commands[i + 2][axis]) * unit : 0.0;
  };
  trail.lag_at_cruise = lag_at(cruise);
  trail.lag_at_braking = lag_at(braking);
  if (braking + 2 < commands.size() && braking >= 1)
    trail.slower_at_braking =
        s * (profile[braking][axis].v - (commands[braking + 2][axis] - commands[braking + 1][axis]) / kCycle) * unit;
  const auto* thesis = dynamic_cast<const planner::ThesisPlannerBase*>(&plan.planner());
  if (thesis && plan.result() == planner::Result::kInfeasible) {
    const size_t failed = static_cast<size_t>(plan.cycle_us().size());  // the sample the failing step planned for
    trail.failed_in = failed < cruise ? "accelerating" : failed <= braking ? "cruising" : "braking";
    const planner::ThesisAxisDiagnostics& d = thesis->diagnostics().axis[axis];
    const double lower = s * d.velocity_lower, upper = s * d.velocity_upper;
    trail.needed_lower = std::min(lower, upper) * unit;
    trail.needed_upper = std::max(lower, upper) * unit;
    trail.allowed = d.input_upper * unit;
  }
  return trail;
}

}  // namespace

double axis_jerk_rms(const std::vector<JointVector>& commands, int axis, int cycles) {
  const size_t end = std::min(commands.size(), static_cast<size_t>(cycles) + 3);
  double sum = 0;
  for (size_t k = 3; k < end; ++k) {
    const double j = (commands[k][axis] - 3 * commands[k - 1][axis] + 3 * commands[k - 2][axis] -
                      commands[k - 3][axis]) / (kCycle * kCycle * kCycle);
    sum += j * j;
  }
  return end > 3 ? std::sqrt(sum / (end - 3)) * models::kuka_per_si(axis) : 0;
}

// The executed command stream against the true limits, as the monitor sees it
// without its jitter: a row per command from the fourth on, its v, a, j the
// command's differences; the largest ratio to a limit is the run's.
void trace_commands(const std::vector<JointVector>& commands, const JointVector& target, const std::vector<int>& axes,
                    limiter::Limiter* judge, ClosedLoopResult* out) {
  const double dt = kCycle;
  const int stop_row = out->stops.empty() ? -1 : static_cast<int>(std::lround(out->stops[0].time / dt)) + 2;
  out->trace.reserve(commands.size());
  for (size_t k = 3; k < commands.size(); ++k) {
    limiter::LimiterInput li;
    li.q = commands[k];
    for (int i = 0; i < kAxes; ++i) li.v[i] = (commands[k][i] - commands[k - 1][i]) / dt;
    limiter::Limits lim;
    if (judge->limits(li, &lim) != limiter::Status::kOk) continue;
    TraceRow& row = out->trace.emplace_back();
    row.t = (k - 2) * dt;
    row.stop = static_cast<int>(k) == stop_row;
    for (int axis : axes) {
      sim::AxisSetpoint c;
      c.q = commands[k][axis];
      c.v = (commands[k][axis] - commands[k - 1][axis]) / dt;
      c.a = (commands[k][axis] - 2 * commands[k - 1][axis] + commands[k - 2][axis]) / (dt * dt);
      c.j = (commands[k][axis] - 3 * commands[k - 1][axis] + 3 * commands[k - 2][axis] - commands[k - 3][axis]) /
            (dt * dt * dt);
      row.axes.push_back(trace_axis(axis, c, out->positions[k - 3][axis], lim, target[axis]));
      const limiter::AxisLimits& l = lim.axis[axis];
      const double ratios[] = {std::abs(c.v) / l.velocity, std::abs(c.a) / l.accel_towards(c.a), std::abs(c.j) / l.jerk};
      for (int q = 0; q < 3; ++q)
        if (ratios[q] > out->max_limit_ratio) {
          out->max_limit_ratio = ratios[q];
          out->max_limit = std::string(models::axis_name(axis)) + " " + sim::to_string(static_cast<sim::Limit>(q));
        }
    }
  }
}

// The controller's own braking after a stop, a row per cycle (its setpoint and
// the measured position, the limits at the setpoint), marked as braking.
void trace_braking(const BrakingRows& braking, const JointVector& target,
                   const std::vector<int>& axes, size_t first_position, limiter::Limiter* judge, ClosedLoopResult* out) {
  for (size_t k = 0; k < braking.size(); ++k) {
    limiter::LimiterInput li;
    for (int i = 0; i < kAxes; ++i) li.q[i] = braking[k][i].q, li.v[i] = braking[k][i].v;
    limiter::Limits lim;
    if (judge->limits(li, &lim) != limiter::Status::kOk) continue;
    TraceRow& row = out->trace.emplace_back();
    row.t = (first_position + k + 1) * kCycle;  // the controller's clock: a cycle a position
    row.braking = true;
    for (int axis : axes)
      row.axes.push_back(trace_axis(axis, braking[k][axis], out->positions[first_position + k][axis], lim,
                                    target[axis]));
  }
}
TwinCell::TwinCell(const models::RobotDescription& robot, const ClosedLoopSpec& spec, const JointVector& start,
                   const JointVector& extent)
    : truth(spec.motion.truth, robot, sim::declared_payload(spec.motion)), judge(truth.make_limiter()), rsi(spec.rsi) {
  for (limiter::Limiter* l : {&truth.limiter(), judge.get()})
    if (const limiter::Status st = l->begin_motion(start, extent); st != limiter::Status::kOk)
      throw std::runtime_error("--truth " + spec.motion.truth.key + ": " + limiter::to_string(st) + " for this motion");
  rsi.seed = spec.motion.seed;
  truth.apply(&rsi);
  controller = std::make_unique<sim::RsiController>(truth.twin(), truth.limiter(), rsi);
  controller->start(start);
}

void attach_oracle(const models::RobotDescription& robot, const ClosedLoopSpec& spec, PlannedMotion* motion) {
  if (spec.bounds != BoundsKind::kOracle) return;
  // The truth's own Limiter: a yardstick that knows what no real cell tells.
  auto truth = std::make_shared<sim::Truth>(spec.motion.truth, robot, sim::declared_payload(spec.motion));
  motion->truth_limiter = &truth->limiter();
  motion->owner = truth;
}

BrakingRows brake_to_rest(sim::RsiController& controller, const JointVector& correction, ClosedLoopResult* out) {
  BrakingRows braking;
  for (int k = 0, held = 0; k < kMaxBrakingCycles && controller.stopped() && held < kHeldCycles; ++k) {
    held += controller.state() == sim::RsiState::kStopped;
    controller.cycle(correction);
    const sim::CycleSetpoint& s = controller.last_setpoint();
    std::array<sim::AxisSetpoint, kAxes>& end = braking.emplace_back();
    for (int i = 0; i < kAxes; ++i) end[i] = s.at(i, s.pieces * s.piece_duration);
    out->positions.push_back(controller.measured_position());
  }
  return braking;
}

void validate(const ClosedLoopSpec& spec) {
  make_planner(spec);
  std::string why;
  if (!spec.rsi.IsValid(&why)) {
    // Its messages name the fields; the user set them as options.
    for (const auto& [field, option] : {std::pair<const char*, const char*>{"latency_cycles", "--latency"},
                                        {"monitor_jitter", "--jitter"}})
      if (why.rfind(field, 0) == 0) why = option + why.substr(std::string(field).size());
    throw std::invalid_argument(why);
  }
}

namespace {

// sim::validate's start and target, refused when the target is the start.
void validate_motion(const models::RobotDescription& robot, const sim::ExperimentSpec& motion, JointVector* start,
                     JointVector* target) {
  sim::validate(robot, motion, start, target);
  bool moves = false;
  for (int axis : motion.joints) moves = moves || (*start)[axis] != (*target)[axis];
  if (!moves)
    throw std::invalid_argument("--start, --target: a motion of length zero (the target is the start on every moving "
                                "axis): nothing to plan");
}

}  // namespace

void validate(const ClosedLoopSpec& spec, const models::RobotDescription& robot) {
  validate(spec);
  JointVector start, target;
  validate_motion(robot, spec.motion, &start, &target);
}

PlannedMotion twin_motion(const models::RobotDescription& robot, const ClosedLoopSpec& spec) {
  validate(spec);
  PlannedMotion m;
  validate_motion(robot, spec.motion, &m.start, &m.target);
  // The controller's own PTP of the motion: the yardstick, and the oracle's profile.
  m.ptp_profile = record_profile(robot, spec.motion, m.start, m.target, parse_thesis_options(spec.thesis_options).derivation);
  m.ptp_time = (m.ptp_profile.size() - 1) * kCycle;
  if (plans_from_limits(spec.planner)) attach_oracle(robot, spec, &m);
  return m;
}

// The truth's model plays the cell; the planner knows only the user's.
StreamingPlanner::StreamingPlanner(const models::RobotDescription& robot, const ClosedLoopSpec& spec,
                                   planner::BoundsSource* bounds)
    : StreamingPlanner(models::load_learner_robot(spec.robot_urdf), spec, twin_motion(robot, spec), bounds) {}

ClosedLoopResult run_closed_loop(const models::RobotDescription& robot, const ClosedLoopSpec& spec,
                                 planner::BoundsSource* bounds) {
  StreamingPlanner plan(robot, spec, bounds);
  const sim::JointVector start = plan.start(), target = plan.target();
  const std::vector<int>& axes = spec.motion.joints;
  const std::vector<int>& traced = spec.trace_axes.empty() ? axes : spec.trace_axes;
  ClosedLoopResult out;
  out.ptp_time = plan.ptp_time();
  // The twin in RSI mode, its truth the reference Limiter or a learned one (a
  // replayed cell's, programmed with this motion).
  TwinCell cell(robot, spec, start, target);
  sim::RsiController& controller = *cell.controller;
  const sim::RsiModeOptions& rsi = cell.rsi;
  limiter::Limiter* const judge = cell.judge.get();

  // The thesis simulated its planners over the recorded duration only: the bounds
  // of a recorded profile end there (section 4-2-3, figure 5-2's offset).
  const bool recorded_duration = !plans_from_limits(spec.planner) && spec.bounds != BoundsKind::kReal;
  const int max_cycles = recorded_duration ? static_cast<int>(std::lround(out.ptp_time / kCycle))
                                           : static_cast<int>(10 * out.ptp_time / kCycle) + 500;
  std::vector<sim::JointVector> commands = {start, start, start};
  JointVector hold = start;
  for (int k = 0; k < max_cycles && plan.result() == planner::Result::kWorking; ++k) {
    plan.step(&hold);
    const JointVector correction = wire_correction(start, hold);
    controller.cycle(correction);
    commands.push_back(hold);
    out.positions.push_back(controller.measured_position());
    out.time.push_back(controller.time());
    out.command.push_back(hold[axes[0]]);
    out.measured.push_back(controller.measured_position()[axes[0]]);
    if (controller.stopped()) break;
  }
  // Settle: the command stays, latency and servo catch up.
  const JointVector correction = wire_correction(start, hold);
  for (int k = 0; k < spec.settle_cycles + rsi.latency_cycles && !controller.stopped(); ++k) {
    controller.cycle(correction);
    commands.push_back(hold);
    out.positions.push_back(controller.measured_position());
  }
  const std::vector<double>& cycle_us = plan.cycle_us();
  const int finished_at = plan.finished_at();
  out.cycles = static_cast<int>(cycle_us.size());
  out.planner_result = planner::to_string(plan.result());
  out.bounds_error = plan.bounds_failure();
  if (controller.stopped()) out.stops.push_back(controller.stop());
  const size_t executed_cycles = out.positions.size();
  // After a stop the controller ignores commands and brakes on its own: that
  // braking is run to rest and traced (thesis figure 2-5 draws it), apart from the
  // command stream, so it never counts as an executed command.
  const BrakingRows braking = brake_to_rest(controller, correction, &out);
  const sim::JointVector measured = controller.measured_position();
  out.final_position = measured;
  for (int axis : axes) {
    out.final_error = std::max(out.final_error, std::abs(measured[axis] - target[axis]) * models::kuka_per_si(axis));
    out.final_command_error = std::max(out.final_command_error, std::abs(hold[axis] - target[axis]) * models::kuka_per_si(axis));
  }
  out.reached = finished_at > 0 && out.stops.empty() && out.final_error < 1e-3;
  out.solved_through = recorded_duration && out.stops.empty() &&
                       (plan.result() == planner::Result::kFinished ||
                        (plan.result() == planner::Result::kWorking && out.cycles == max_cycles));
  out.time_to_target = finished_at > 0 ? finished_at * kCycle : 0;
  out.time_ratio = out.ptp_time > 0 && finished_at > 0 ? out.time_to_target / out.ptp_time : 0;
  out.jerk_rms = command_jerk_rms(commands, axes, finished_at > 0 ? finished_at : out.cycles);
  out.fallbacks = plan.fallbacks();
  if (recorded_duration && out.stops.empty()) out.thesis = thesis_trail(plan, commands, axes[0]);
  trace_commands(commands, target, traced, judge, &out);
  trace_braking(braking, target, traced, executed_cycles, judge, &out);
  const Percentiles p = percentiles(cycle_us);
  out.cycle_us_p50 = p.p50;
  out.cycle_us_p99 = p.p99;
  out.cycle_us_max = p.max;
  out.cycle_us = cycle_us;
  return out;
}

ProgramLoopResult run_program_closed_loop(const models::RobotDescription& robot, const sim::MotionProgram& program,
                                          const ClosedLoopSpec& base) {
  ProgramLoopResult out;
  out.axes = program.moving_axes();
  models::JointVector from = program.start_kuka;
  for (size_t k = 0; k < program.steps.size(); ++k) {
    ClosedLoopSpec spec = base;
    if (!program_step_motion(program, k, from, &spec.motion)) continue;  // a wait only
    spec.trace_axes = out.axes;
    ClosedLoopResult r = run_closed_loop(robot, spec);
    out.planned_s += r.time_to_target;
    out.ptp_s += r.ptp_time;
    out.stops += static_cast<int>(r.stops.size());
    const bool reached = r.reached;
    out.steps.push_back(std::move(r));
    out.step_index.push_back(static_cast<int>(k));
    if (!reached) return out;
    from = program.steps[k].target_kuka;
  }
  out.reached = out.stops == 0;
  out.controller_program_s = controller_program_time(robot, program, base.motion.truth, base.motion.seed);
  return out;
}

double controller_program_time(const models::RobotDescription& robot, const sim::MotionProgram& program,
                               const sim::TruthSpec& truth, std::uint64_t seed) {
  const sim::ProgramRun own = sim::run_program(robot, program, truth, seed, 0);
  const double dt = own.recording.meta.dt_s;
  double rests = sim::ProgramOptions().rest_cycles * dt;
  for (const sim::ProgramStep& s : program.steps) rests += std::lround(s.wait_s / dt) * dt;
  return own.duration_s - rests;
}

}  // namespace twin::app
