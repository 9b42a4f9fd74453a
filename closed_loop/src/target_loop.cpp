#include "twin/closed_loop/target_loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "loop_internals.hpp"
#include "twin/core/checked_input.hpp"
#include "twin/closed_loop/model_store.hpp"
#include "twin/closed_loop/run_report.hpp"
#include "twin/planner/target_follower.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::closed_loop {
namespace {

using models::JointVector;
using models::kAxes;

const double kCycle = app::kRsiCycleS;
// After the target stops: long enough for the slowest axis to brake from its
// rated velocity and come back, then the latency and the servo.
constexpr double kLongestSettle = 30;

// The stream's axes and start on spec.motion: its axes move, its first row is
// the target sim::validate checks (the start comes from --pose or --start-pose).
JointVector stream_start(const models::RobotDescription& robot, app::ClosedLoopSpec* spec,
                         const planner::TargetStream& stream) {
  sim::ExperimentSpec& m = spec->motion;
  m.joints = stream.axes;
  m.target_kuka.clear();
  for (int axis : stream.axes) m.target_kuka.push_back(models::to_kuka(axis, stream.target.front()[axis]));
  JointVector start, first;
  sim::validate(robot, m, &start, &first);
  return start;
}

// Error of `q` against `target` on `axis`, in KUKA units.
double kuka_error(int axis, double q, double target) { return std::abs(q - target) * models::kuka_per_si(axis); }

// s after `from` until the series stays within the tolerance of `final` (-1: it never does).
double settle_time(const std::vector<double>& t, const std::vector<JointVector>& q, int axis, double final, double from) {
  for (size_t k = q.size(); k-- > 0;)
    if (kuka_error(axis, q[k][axis], final) > kSettleTolerance)
      return k + 1 < q.size() ? std::max(0.0, t[k + 1] - from) : -1;
  return 0;
}

// A moving target's planner: follow, or ceres-horizon on it; its options checked.
void take_moving_target(app::ClosedLoopSpec* spec) {
  if (spec->planner != app::PlannerKind::kFollow && spec->planner != app::PlannerKind::kCeresHorizon)
    throw std::invalid_argument(std::string("--planner ") + app::to_string(spec->planner) +
                                ": not with --target-stream (a moving target is followed by follow or ceres-horizon)");
  spec->moving_target = true;
  app::validate(*spec);
}

}  // namespace

planner::TargetStream read_target_stream(const models::RobotDescription& robot, const std::string& path) {
  JointVector lower, upper;
  for (int i = 0; i < kAxes; ++i) lower[i] = robot.axes[i].lower, upper[i] = robot.axes[i].upper;
  return planner::parse_target_stream(core::read_file(path, core::kMaxConfigBytes, "target stream"), path, lower, upper);
}

app::PlannedMotion stream_motion(const models::RobotDescription& robot, app::ClosedLoopSpec* spec,
                                 const planner::TargetStream& stream) {
  take_moving_target(spec);
  app::PlannedMotion motion;
  motion.start = stream_start(robot, spec, stream);
  motion.target = stream.farthest_from(motion.start);
  motion.both_ways = true;
  app::attach_oracle(robot, *spec, &motion);
  return motion;
}

app::TargetSource stream_target_source(std::shared_ptr<const planner::TargetStream> stream) {
  return [stream](double t, JointVector* target) {
    stream->at(t, target);
    return t >= stream->end_time();
  };
}

TargetStreamResult run_target_stream(const models::RobotDescription& robot, app::ClosedLoopSpec spec,
                                     const planner::TargetStream& stream) {
  app::PlannedMotion motion = stream_motion(robot, &spec, stream);
  const JointVector start = motion.start, extent = motion.target;
  app::StreamingPlanner plan(models::load_learner_robot(spec.robot_urdf), spec, std::move(motion));
  app::TwinCell cell(robot, spec, start, extent);
  sim::RsiController& controller = *cell.controller;

  TargetStreamResult r;
  r.planner = app::to_string(spec.planner);
  r.axes = stream.axes;
  r.target_stop_s = stream.end_time();
  app::ClosedLoopResult& out = r.loop;
  JointVector final_target = start;
  stream.at(r.target_stop_s, &final_target);
  std::vector<JointVector> commands = {start, start, start}, targets;
  std::vector<double> times;
  planner::State at_stop{};
  bool stop_seen = false;
  const int max_cycles = static_cast<int>((r.target_stop_s + kLongestSettle) / kCycle);
  const int after_finish = spec.settle_cycles + cell.rsi.latency_cycles;
  JointVector command = start, target = start;
  for (int k = 0; k < max_cycles; ++k) {
    const double t = (k + 1) * kCycle;  // when this command is due
    stream.at(t, &target);
    plan.set_target(target);
    const planner::Result result = plan.step(&command);
    if (result != planner::Result::kWorking && result != planner::Result::kFinished) break;
    if (!stop_seen && t >= r.target_stop_s) at_stop = plan.state(), stop_seen = true;
    controller.cycle(app::wire_correction(start, command));
    commands.push_back(command);
    targets.push_back(target);
    times.push_back(t);
    out.positions.push_back(controller.measured_position());
    if (controller.stopped()) break;
    if (t >= r.target_stop_s && plan.finished_at() > 0 && plan.cycle_us().size() - plan.finished_at() >= static_cast<size_t>(after_finish))
      break;
  }
  out.planner_result = planner::to_string(plan.result());
  out.bounds_error = plan.bounds_failure();
  if (controller.stopped()) out.stops.push_back(controller.stop());
  const size_t executed = out.positions.size();
  const app::BrakingRows braking = app::brake_to_rest(controller, app::wire_correction(start, command), &out);
  app::trace_commands(commands, final_target, stream.axes, cell.judge.get(), &out);
  app::trace_braking(braking, final_target, stream.axes, executed, cell.judge.get(), &out);
  for (app::TraceRow& row : out.trace) {  // the target column: the stream's at that time
    if (row.braking) continue;
    JointVector at = start;
    stream.at(row.t, &at);
    for (size_t i = 0; i < stream.axes.size(); ++i) row.axes[i].target = models::to_kuka(stream.axes[i], at[stream.axes[i]]);
  }

  // The measurements, per axis of the stream.
  const std::vector<JointVector> executed_commands(commands.begin() + 3, commands.end());
  const std::vector<JointVector> measured(out.positions.begin(), out.positions.begin() + executed);
  limiter::Limits at_pose{}, at_target{};
  limiter::LimiterInput rest;
  for (int i = 0; i < kAxes; ++i) rest.q[i] = at_stop[i].q;
  const bool judged = cell.judge->limits(rest, &at_pose) == limiter::Status::kOk &&
                      (rest.q = final_target, cell.judge->limits(rest, &at_target) == limiter::Status::kOk);
  r.settled = out.stops.empty() && stop_seen;
  for (int axis : stream.axes) {
    TargetStreamResult::Axis a;
    int moving = 0;
    for (size_t k = 0; k < times.size() && times[k] <= r.target_stop_s; ++k, ++moving) {
      const double c = kuka_error(axis, executed_commands[k][axis], targets[k][axis]);
      const double m = kuka_error(axis, measured[k][axis], targets[k][axis]);
      a.command_rms += c * c, a.measured_rms += m * m;
      a.command_max = std::max(a.command_max, c), a.measured_max = std::max(a.measured_max, m);
    }
    if (moving > 0) a.command_rms = std::sqrt(a.command_rms / moving), a.measured_rms = std::sqrt(a.measured_rms / moving);
    if (stop_seen) {
      a.settle_command_s = settle_time(times, executed_commands, axis, final_target[axis], r.target_stop_s);
      a.settle_measured_s = settle_time(times, measured, axis, final_target[axis], r.target_stop_s);
    }
    if (judged && stop_seen) {
      const limiter::AxisLimits &p = at_pose.axis[axis], &q = at_target.axis[axis];
      a.bound_s = planner::time_optimal_to_rest(at_stop[axis], final_target[axis],
                                                {std::max(p.velocity, q.velocity), std::max(p.accel_pos, q.accel_pos),
                                                 std::max(p.accel_neg, q.accel_neg), std::max(p.jerk, q.jerk)},
                                                kSettleTolerance / models::kuka_per_si(axis));
    }
    r.settled = r.settled && a.settle_measured_s >= 0;
    r.per_axis.push_back(a);
  }
  out.reached = r.settled;
  out.final_position = controller.measured_position();
  for (int axis : stream.axes) {
    out.final_error = std::max(out.final_error, kuka_error(axis, out.final_position[axis], final_target[axis]));
    out.final_command_error = std::max(out.final_command_error, kuka_error(axis, command[axis], final_target[axis]));
  }
  out.fallbacks = plan.fallbacks();
  out.jerk_rms = 0;
  // Until the target, as one motion's: the rest held after it would dilute it.
  const int until = plan.finished_at() > 0 ? plan.finished_at() : static_cast<int>(executed_commands.size());
  for (size_t i = 0; i < stream.axes.size(); ++i) {
    r.per_axis[i].jerk_rms = app::axis_jerk_rms(commands, stream.axes[i], until);
    out.jerk_rms = std::max(out.jerk_rms, r.per_axis[i].jerk_rms);
  }
  out.cycles = static_cast<int>(plan.cycle_us().size());
  out.cycle_us = plan.cycle_us();
  const app::Percentiles p = app::percentiles(out.cycle_us);
  out.cycle_us_p50 = p.p50, out.cycle_us_p99 = p.p99, out.cycle_us_max = p.max;
  return r;
}

nlohmann::json target_stream_json(const TargetStreamResult& r) {
  nlohmann::json s = closed_loop_json(r.loop);
  for (const char* unused : {"time_to_target", "ptp_time", "time_ratio"}) s.erase(unused);
  s["planner"] = r.planner;
  s["settled"] = r.settled;
  s["target_stop_s"] = r.target_stop_s;
  s["settle_tolerance"] = kSettleTolerance;
  s["axes"] = nlohmann::json::array();
  for (size_t i = 0; i < r.axes.size(); ++i) {
    const TargetStreamResult::Axis& a = r.per_axis[i];
    s["axes"].push_back({{"axis", models::axis_name(r.axes[i])},
                         {"command_error_rms", a.command_rms},
                         {"command_error_max", a.command_max},
                         {"measured_error_rms", a.measured_rms},
                         {"measured_error_max", a.measured_max},
                         {"settle_command_s", a.settle_command_s},
                         {"settle_measured_s", a.settle_measured_s},
                         {"settle_bound_s", a.bound_s},
                         {"jerk_rms", a.jerk_rms}});
  }
  return s;
}

std::string describe_target_stream(const nlohmann::json& s) {
  char line[512];
  std::snprintf(line, sizeof line, "plan: %s after a moving target: %s, %zu stops; the target stops at %.3f s\n",
                s["planner"].get<std::string>().c_str(), s["settled"].get<bool>() ? "settled" : "NOT settled",
                s["stops"].get<size_t>(), s["target_stop_s"].get<double>());
  std::string text = line;
  for (const nlohmann::json& stop : s["stop_reasons"]) text += "  stop: " + stop.get<std::string>() + "\n";
  for (const nlohmann::json& a : s["axes"]) {
    std::snprintf(line, sizeof line,
                  "  %s: error while it moves rms %.3f max %.3f (measured rms %.3f max %.3f); settled within %g %.3f s "
                  "after it stopped (measured %.3f s; time-optimal bound %.3f s); command jerk rms %.1f\n",
                  a["axis"].get<std::string>().c_str(), a["command_error_rms"].get<double>(),
                  a["command_error_max"].get<double>(), a["measured_error_rms"].get<double>(),
                  a["measured_error_max"].get<double>(), s["settle_tolerance"].get<double>(),
                  a["settle_command_s"].get<double>(), a["settle_measured_s"].get<double>(),
                  a["settle_bound_s"].get<double>(), a["jerk_rms"].get<double>());
    text += line;
  }
  std::snprintf(line, sizeof line,
                "  largest |v|,|a|,|j| over the true limit %.4f (%s); fallbacks %d of %d cycles; planner step p50 "
                "%.1f us p99 %.1f us max %.1f us\n",
                s["max_limit_ratio"].get<double>(), s["max_limit"].get<std::string>().c_str(),
                s["fallbacks"].get<int>(), s["cycles"].get<int>(),
                s["cycle_us_p50"].get<double>(), s["cycle_us_p99"].get<double>(), s["cycle_us_max"].get<double>());
  return text + line;
}

nlohmann::json plan_target_stream(const models::RobotDescription& robot, const std::string& file,
                                  const app::ClosedLoopSpec& spec, const std::string& trace) {
  const planner::TargetStream stream = read_target_stream(robot, file);
  app::ClosedLoopSpec follow = spec;
  take_moving_target(&follow);  // before any model is trained
  follow.motion.joints = stream.axes;
  require_models(follow);
  const TargetStreamResult r = run_target_stream(robot, follow, stream);
  app::require_bounds_held(r.loop.bounds_error);
  if (!trace.empty()) {
    sim::ExperimentSpec motion = follow.motion;
    motion.joints = stream.axes;
    write_trace(trace, r.loop, motion);
  }
  return target_stream_json(r);
}

}  // namespace twin::closed_loop
