// Bounds sources, per --bounds:
// - oracle: the derivatives of the controller's own 100 % profile of this motion,
//   recorded on the twin (thesis chapter 4); for safe-brake, the reference
//   Limiter's limits (the truth: the Limiter the recordings came from).
// - artificial: the learned next-sample model applied to the recorded 100 %
//   profile's state (figure 5-1); real: applied to the planner's own state (figure
//   5-7). safe-brake asks limits along its own path either way, from the learned
//   envelope (envelope.hpp), so for it artificial and real are the same.
#include "twin/closed_loop/closed_loop.hpp"

#include <algorithm>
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
struct Profile {
  std::vector<planner::State> states;
};

Profile record_profile(const models::RobotDescription& robot, const sim::ExperimentSpec& motion,
                       const std::string& truth_spec, const sim::JointVector& start, const sim::JointVector& target) {
  const models::Payload payload = models::barbell_payload(motion.payload_kg, motion.disc_offset_m);
  sim::Truth truth(sim::parse_truth(truth_spec), robot, payload);
  sim::Twin& twin = truth.twin();
  sim::KrC4 controller(twin, truth.limiter());
  sim::ProgramOptions program;
  program.rest_cycles = 0;
  const sim::ProgramResult run = controller.run(start, {target}, program);
  if (!run.ok()) throw std::runtime_error("controller PTP failed: " + run.error);
  Profile p;
  std::vector<double> q(run.measured.size() + 1);
  p.states.resize(q.size());
  for (int i = 0; i < kAxes; ++i) {
    q[0] = start[i];
    for (size_t k = 0; k < run.measured.size(); ++k) q[k + 1] = run.measured[k][i];
    const limiter::Derivatives d = limiter::derive(q, twin.options().cycle);
    for (size_t k = 0; k < q.size(); ++k) p.states[k][i] = {q[k], d.v[k], d.a[k], d.j[k]};
  }
  return p;
}

// The recorded profile's next sample, as it comes (oracle).
class OracleBounds final : public planner::BoundsSource {
 public:
  explicit OracleBounds(const Profile& p) : profile_(p) {}
  limiter::Status next_bounds(const planner::State&, int steps_ahead, planner::Bounds* out) override {
    const size_t k = std::min(profile_.states.size() - 1, next_ + steps_ahead);
    if (steps_ahead == 0) ++next_;
    for (int i = 0; i < kAxes; ++i) (*out)[i] = {profile_.states[k][i].v, profile_.states[k][i].a, profile_.states[k][i].j};
    return limiter::Status::kOk;
  }

 private:
  const Profile& profile_;
  size_t next_ = 1;
};

// A learned next-sample model per moving axis, fed with the recorded profile's
// state (artificial) or the planner's own (real).
class PredictedBounds final : public planner::BoundsSource {
 public:
  PredictedBounds(std::array<std::unique_ptr<limiter::BoundsPredictor>, kAxes> models,
                  std::array<limiter::MotionContext, kAxes> contexts, const Profile* recorded)
      : models_(std::move(models)), contexts_(contexts), recorded_(recorded) {}

  limiter::Status next_bounds(const planner::State& state, int steps_ahead, planner::Bounds* out) override {
    const size_t k = next_;
    if (steps_ahead == 0) ++next_;
    const planner::State& x =
        recorded_ ? recorded_->states[std::min(k - 1, recorded_->states.size() - 1)] : state;
    for (int i = 0; i < kAxes; ++i) {
      (*out)[i] = {};
      if (!models_[i]) continue;
      const double scale = models::kuka_per_si(i);
      // The jerk one cycle earlier: the recorded one, or the planner's last command.
      const double j_previous = recorded_ ? recorded_->states[k >= 2 ? std::min(k - 2, recorded_->states.size() - 1) : 0][i].j
                                          : previous_j_[i];
      const limiter::AxisState s{models::to_kuka(i, x[i].q), x[i].v * scale, x[i].a * scale, x[i].j * scale,
                                 j_previous * scale};
      limiter::FeatureVector f;
      limiter::make_features(contexts_[i], models_[i]->info().payload_transform, s, &f);
      limiter::Bounds b;
      if (const limiter::Status st = models_[i]->predict(f, &b); st != limiter::Status::kOk) return st;
      (*out)[i] = {b.value[0] / scale, b.value[1] / scale, b.value[2] / scale};
      if (steps_ahead == 0) previous_j_[i] = x[i].j;
    }
    return limiter::Status::kOk;
  }

 private:
  std::array<std::unique_ptr<limiter::BoundsPredictor>, kAxes> models_;
  std::array<limiter::MotionContext, kAxes> contexts_;
  const Profile* recorded_;
  size_t next_ = 1;
  std::array<double, kAxes> previous_j_{};
};


std::unique_ptr<planner::Planner> make_planner(const ClosedLoopSpec& spec) {
  if (spec.planner == PlannerKind::kSafeBrake) {
    planner::SafeBrakeOptions o;
    o.margin = spec.margin;
    std::string why;
    if (!o.IsValid(&why)) throw std::invalid_argument("--margin: " + why);
    return std::make_unique<planner::SafeBrakePlanner>(o);
  }
  planner::ThesisOptions thesis;
  if (spec.q2 > 0) thesis.q2 = spec.q2;
  std::string why;
  if (!thesis.IsValid(&why)) throw std::invalid_argument("--q2: " + why);
  if (spec.planner == PlannerKind::kThesisOneStep) return std::make_unique<planner::ThesisOneStepPlanner>(thesis);
  return std::make_unique<planner::ThesisHorizonPlanner>(thesis);
}

constexpr std::pair<PlannerKind, const char*> kPlanners[] = {{PlannerKind::kSafeBrake, "safe-brake"},
                                                             {PlannerKind::kThesisOneStep, "thesis-one-step"},
                                                             {PlannerKind::kThesisHorizon, "thesis-horizon"}};
constexpr std::pair<BoundsKind, const char*> kBounds[] = {
    {BoundsKind::kOracle, "oracle"}, {BoundsKind::kArtificial, "artificial"}, {BoundsKind::kReal, "real"}};

// One table per option: its text, the error that lists every value, the name back.
template <typename Kind, size_t N>
Kind parse_kind(const std::pair<Kind, const char*> (&table)[N], const std::string& text, const std::string& option) {
  std::string valid;
  for (size_t k = 0; k < N; ++k) {
    if (text == table[k].second) return table[k].first;
    valid += std::string(k == 0 ? "" : k + 1 == N ? " or " : ", ") + table[k].second;
  }
  throw std::invalid_argument(option + ": expected " + valid + ", got \"" + text + "\"");
}
template <typename Kind, size_t N>
const char* kind_name(const std::pair<Kind, const char*> (&table)[N], Kind kind) {
  for (const auto& [k, name] : table)
    if (k == kind) return name;
  return "?";
}

}  // namespace

nlohmann::json kuka_pose(const JointVector& q) {
  nlohmann::json j;
  for (int i = 0; i < kAxes; ++i) j[models::axis_name(i)] = models::to_kuka(i, q[i]);
  return j;
}

PlannerKind parse_planner(const std::string& text, const std::string& option) {
  return parse_kind(kPlanners, text, option);
}
BoundsKind parse_bounds(const std::string& text, const std::string& option) { return parse_kind(kBounds, text, option); }
const char* to_string(PlannerKind planner) { return kind_name(kPlanners, planner); }
const char* to_string(BoundsKind bounds) { return kind_name(kBounds, bounds); }

Percentiles percentiles(std::vector<double> x) {
  if (x.empty()) return {};
  std::sort(x.begin(), x.end());
  auto at = [&](double q) { return x[std::min(x.size() - 1, static_cast<size_t>(q * (x.size() - 1) + 0.5))]; };
  return {at(0.5), at(0.99), x.back()};
}

double wire_value(double kuka) {
  char text[64];
  std::snprintf(text, sizeof text, "%.6f", kuka);
  return std::strtod(text, nullptr);
}

JointVector wire_correction(const JointVector& start, const JointVector& command) {
  JointVector correction;
  for (int i = 0; i < kAxes; ++i) {
    const double value = wire_value(models::to_kuka(i, command[i]) - models::to_kuka(i, start[i]));
    correction[i] = models::from_kuka(i, models::to_kuka(i, start[i]) + value) - start[i];
  }
  return correction;
}

void validate(const ClosedLoopSpec& spec) {
  const sim::TruthSpec truth = sim::parse_truth(spec.truth);
  if (truth.kind == sim::TruthSpec::Kind::kLearned) try {
      limiter::load_envelope_set(truth.path);
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("--truth: ") + e.what());
    }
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

struct StreamingPlanner::Parts {
  Profile recorded;
  // The truth's own Limiter: safe-brake's oracle (--bounds oracle), a yardstick
  // that knows what no real cell tells.
  std::unique_ptr<sim::Truth> oracle;
  std::unique_ptr<limiter::LearnedLimiter> envelope;
  std::unique_ptr<planner::BoundsSource> source;
  std::unique_ptr<planner::Planner> plan;
  planner::InputParameter in;
  planner::OutputParameter step;
};

StreamingPlanner::StreamingPlanner(const models::RobotDescription& robot, const ClosedLoopSpec& spec)
    : parts_(std::make_unique<Parts>()) {
  validate(spec);
  validate_motion(robot, spec.motion, &start_, &target_);
  Parts& p = *parts_;
  p.plan = make_planner(spec);
  const bool ours = spec.planner == PlannerKind::kSafeBrake;
  const models::Payload payload = models::barbell_payload(spec.motion.payload_kg, spec.motion.disc_offset_m);
  // The controller's own PTP of the motion: the yardstick, and the oracle's profile.
  p.recorded = record_profile(robot, spec.motion, spec.truth, start_, target_);
  ptp_time_ = (p.recorded.states.size() - 1) * kCycle;
  const std::vector<int>& axes = spec.motion.joints;
  if (ours) {
    if (spec.bounds == BoundsKind::kOracle) {
      p.oracle = std::make_unique<sim::Truth>(sim::parse_truth(spec.truth), robot, payload);
      p.source = std::make_unique<planner::LimiterBounds>(p.oracle->limiter());
    } else {
      p.envelope = std::make_unique<limiter::LearnedLimiter>(robot, payload, limiter::load_envelope_set(spec.model_dir));
      p.source = std::make_unique<planner::LimiterBounds>(*p.envelope);
    }
  } else if (spec.bounds == BoundsKind::kOracle) {
    p.source = std::make_unique<OracleBounds>(p.recorded);
  } else {
    std::array<std::unique_ptr<limiter::BoundsPredictor>, kAxes> models;
    std::array<limiter::MotionContext, kAxes> contexts;
    for (int axis : axes) {
      models[axis] = limiter::load_predictor(
          limiter::model_path(spec.model_dir, limiter::ModelKind::kXgbConservative, axis), axis);
      limiter::MotionContext& c = contexts[axis];
      c.axis = axis;
      c.payload_kg = payload.mass;
      for (int i = 0; i < kAxes; ++i) c.pose_kuka[i] = models::to_kuka(i, start_[i]);
      c.start = c.pose_kuka[axis];
      c.distance = models::to_kuka(axis, target_[axis]) - c.start;
      c.tool_inertia = payload.thesis_inertia;
      c.tool_com = payload.com;
      c.speed = 1;
    }
    p.source = std::make_unique<PredictedBounds>(std::move(models), contexts,
                                                 spec.bounds == BoundsKind::kArtificial ? &p.recorded : nullptr);
  }
  p.in.start = start_;
  p.in.target = target_;
  for (int axis : axes) p.in.active[axis] = true;
  for (int i = 0; i < kAxes; ++i) {
    p.in.current[i].q = start_[i];
    p.in.max_velocity[i] = robot.axes[i].rated_velocity;
  }
  command_ = start_;
  result_ = p.plan->begin(p.in, *p.source);
  cycle_us_.reserve(static_cast<size_t>(10 * ptp_time_ / kCycle) + 500);
}

StreamingPlanner::~StreamingPlanner() = default;

planner::Result StreamingPlanner::step(JointVector* command) {
  Parts& p = *parts_;
  if (result_ == planner::Result::kWorking) {
    const auto t0 = Clock::now();
    result_ = p.plan->step(p.in, *p.source, &p.step);
    cycle_us_.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    ++cycles_;
    if (result_ == planner::Result::kWorking || result_ == planner::Result::kFinished) {
      p.in.current = p.step.next;
      for (int i = 0; i < kAxes; ++i) command_[i] = p.step.next[i].q;
    }
    if (result_ == planner::Result::kFinished) finished_at_ = cycles_;
  }
  *command = command_;
  return result_;
}

ClosedLoopResult run_closed_loop(const models::RobotDescription& robot, const ClosedLoopSpec& spec) {
  StreamingPlanner plan(robot, spec);
  const sim::JointVector start = plan.start(), target = plan.target();
  const std::vector<int>& axes = spec.motion.joints;
  const models::Payload payload = models::barbell_payload(spec.motion.payload_kg, spec.motion.disc_offset_m);
  ClosedLoopResult out;
  out.ptp_time = plan.ptp_time();
  // The twin in RSI mode, its truth the reference Limiter or a learned one (a
  // replayed cell's, programmed with this motion).
  sim::Truth truth_side(sim::parse_truth(spec.truth), robot, payload);
  sim::Twin& twin = truth_side.twin();
  limiter::Limiter* truth = &truth_side.limiter();
  // The executed motion against the truth.
  const std::unique_ptr<limiter::Limiter> judge = truth_side.make_limiter();
  for (limiter::Limiter* l : {truth, judge.get()})
    if (const limiter::Status st = l->begin_motion(start, target); st != limiter::Status::kOk)
      throw std::runtime_error("--truth " + spec.truth + ": " + limiter::to_string(st) + " for this motion");
  sim::RsiModeOptions rsi = spec.rsi;
  rsi.seed = spec.motion.seed;
  truth_side.apply(&rsi);
  sim::RsiController controller(twin, *truth, rsi);
  controller.start(start);

  const int max_cycles = static_cast<int>(10 * out.ptp_time / kCycle) + 500;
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
  if (controller.stopped()) out.stops.push_back(controller.stop());
  const sim::JointVector measured = controller.measured_position();
  out.final_position = measured;
  for (int axis : axes) {
    out.final_error = std::max(out.final_error, std::abs(measured[axis] - target[axis]) * models::kuka_per_si(axis));
    out.final_command_error = std::max(out.final_command_error, std::abs(hold[axis] - target[axis]) * models::kuka_per_si(axis));
  }
  out.reached = finished_at > 0 && out.stops.empty() && out.final_error < 1e-3;
  out.time_to_target = finished_at > 0 ? finished_at * kCycle : 0;
  out.time_ratio = out.ptp_time > 0 && finished_at > 0 ? out.time_to_target / out.ptp_time : 0;
  // The executed command stream against the true limits, as the monitor sees it
  // without its jitter.
  const double dt = kCycle;
  const int stop_row = out.stops.empty() ? -1 : static_cast<int>(std::lround(out.stops[0].time / dt)) + 2;
  out.trace.reserve(commands.size());
  for (size_t k = 3; k < commands.size(); ++k) {
    limiter::LimiterInput li;
    li.q = commands[k];
    for (int i = 0; i < kAxes; ++i) li.v[i] = (commands[k][i] - commands[k - 1][i]) / dt;
    limiter::Limits lim;
    if (judge->limits(li, &lim) != limiter::Status::kOk) continue;
    TraceRow& row = out.trace.emplace_back();
    row.t = (k - 2) * dt;
    row.stop = static_cast<int>(k) == stop_row;
    for (int axis : axes) {
      const double v = (commands[k][axis] - commands[k - 1][axis]) / dt;
      const double a = (commands[k][axis] - 2 * commands[k - 1][axis] + commands[k - 2][axis]) / (dt * dt);
      const double j = (commands[k][axis] - 3 * commands[k - 1][axis] + 3 * commands[k - 2][axis] -
                        commands[k - 3][axis]) / (dt * dt * dt);
      const double u = models::kuka_per_si(axis);
      const limiter::AxisLimits& l = lim.axis[axis];
      row.axes.push_back({models::to_kuka(axis, commands[k][axis]), v * u, a * u, j * u,
                          models::to_kuka(axis, out.positions[k - 3][axis]), l.velocity * u, l.accel_pos * u,
                          -l.accel_neg * u, l.jerk * u, models::to_kuka(axis, target[axis])});
      const double ratios[] = {std::abs(v) / lim.axis[axis].velocity, std::abs(a) / lim.axis[axis].accel_towards(a),
                               std::abs(j) / lim.axis[axis].jerk};
      for (int q = 0; q < 3; ++q)
        if (ratios[q] > out.max_limit_ratio) {
          out.max_limit_ratio = ratios[q];
          out.max_limit = std::string(models::axis_name(axis)) + " " + sim::to_string(static_cast<sim::Limit>(q));
        }
    }
  }
  const Percentiles p = percentiles(cycle_us);
  out.cycle_us_p50 = p.p50;
  out.cycle_us_p99 = p.p99;
  out.cycle_us_max = p.max;
  out.cycle_us = cycle_us;
  return out;
}

}  // namespace twin::app
