// The planner's side of the closed loop, apart from the twin: the bounds sources
// and planners a sensor client streams from (twin_sensor_client links no sim).
// Bounds sources, per --bounds (closed_loop.cpp says where each comes from):
// oracle and artificial need what only the twin knows (PlannedMotion); real needs
// the learned models alone.
#include "twin/closed_loop/closed_loop.hpp"

#include "thesis_settings.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <utility>

#include "twin/core/checked_input.hpp"
#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/learned_limiter.hpp"
#include "twin/planner/ceres_follow.hpp"
#include "twin/planner/ceres_horizon.hpp"
#include "twin/planner/safe_brake.hpp"
#include "twin/planner/target_follower.hpp"
#include "twin/planner/thesis_planners.hpp"
#include "twin/planner/watched_bounds.hpp"

namespace twin::app {
namespace {

using Clock = std::chrono::steady_clock;
using models::JointVector;
using models::kAxes;

// The recorded profile's next sample, as it comes (oracle), or `delay` samples
// late (--thesis-options delay=N): forward differences date a sample's v, a, j
// half, one and one and a half cycles after its position.
class OracleBounds final : public planner::BoundsSource {
 public:
  OracleBounds(const std::vector<planner::State>& profile, int delay) : profile_(profile), delay_(delay) {}
  limiter::Status next_bounds(const planner::State&, int steps_ahead, planner::Bounds* out) override {
    const size_t ahead = next_ + steps_ahead, late = static_cast<size_t>(delay_);
    const size_t k = std::min(profile_.size() - 1, ahead > late ? ahead - late : 0);
    if (steps_ahead == 0) ++next_;
    for (int i = 0; i < kAxes; ++i) (*out)[i] = {profile_[k][i].v, profile_[k][i].a, profile_[k][i].j};
    return limiter::Status::kOk;
  }

 private:
  const std::vector<planner::State>& profile_;
  const int delay_;
  size_t next_ = 1;
};

// A learned next-sample model per moving axis, fed with the recorded profile's
// state (artificial) or the planner's own (real).
class PredictedBounds final : public planner::BoundsSource {
 public:
  PredictedBounds(std::array<std::unique_ptr<limiter::BoundsPredictor>, kAxes> models,
                  std::array<limiter::MotionContext, kAxes> contexts,
                  const std::array<limiter::PlausibleLimits, kAxes>& plausible, const std::vector<planner::State>* recorded)
      : models_(std::move(models)), contexts_(contexts), plausible_(plausible), recorded_(recorded) {}

  limiter::Status next_bounds(const planner::State& state, int steps_ahead, planner::Bounds* out) override {
    const size_t k = next_;
    if (steps_ahead == 0) ++next_;
    const planner::State& x =
        recorded_ ? (*recorded_)[std::min(k - 1, recorded_->size() - 1)] : state;
    for (int i = 0; i < kAxes; ++i) {
      (*out)[i] = {};
      if (!models_[i]) continue;
      const double scale = models::kuka_per_si(i);
      // The jerk one cycle earlier: the recorded one, or the planner's last command.
      const double j_previous = recorded_ ? (*recorded_)[k >= 2 ? std::min(k - 2, recorded_->size() - 1) : 0][i].j
                                          : previous_j_[i];
      const limiter::AxisState s{models::to_kuka(i, x[i].q), x[i].v * scale, x[i].a * scale, x[i].j * scale,
                                 j_previous * scale};
      limiter::FeatureVector f;
      limiter::make_features(contexts_[i], models_[i]->info().payload_transform, s, &f);
      limiter::Bounds b;
      if (const limiter::Status st = models_[i]->predict(f, &b); st != limiter::Status::kOk) return st;
      // A model carried far outside its data can answer what no drive reaches:
      // that is not a bound to plan with (the planner stops and says where).
      for (int q = 0; q < limiter::kQuantities; ++q)
        if (!(std::abs(b.value[q]) <= plausible_[i].of(q))) return limiter::Status::kOutsideModel;
      (*out)[i] = {b.value[0] / scale, b.value[1] / scale, b.value[2] / scale};
      if (steps_ahead == 0) previous_j_[i] = x[i].j;
    }
    return limiter::Status::kOk;
  }

 private:
  std::array<std::unique_ptr<limiter::BoundsPredictor>, kAxes> models_;
  std::array<limiter::MotionContext, kAxes> contexts_;
  std::array<limiter::PlausibleLimits, kAxes> plausible_;
  const std::vector<planner::State>* recorded_;
  size_t next_ = 1;
  std::array<double, kAxes> previous_j_{};
};


// The learned envelope of a motion that may run either way from its start: an
// envelope is per motion, and which way an axis moves decides which of its
// accelerations is the one towards the target and which the braking one (with
// gravity, they differ). Both motions are programmed, the smaller limits hold.
class BothWaysLimiter final : public limiter::Limiter {
 public:
  BothWaysLimiter(std::unique_ptr<limiter::Limiter> one, std::unique_ptr<limiter::Limiter> other,
                  const models::RobotDescription& robot)
      : one_(std::move(one)), other_(std::move(other)) {
    for (int i = 0; i < kAxes; ++i) lower_[i] = robot.axes[i].lower, upper_[i] = robot.axes[i].upper;
  }
  limiter::Status begin_motion(const JointVector& start, const JointVector& target) override {
    JointVector mirror;
    for (int i = 0; i < kAxes; ++i) mirror[i] = std::clamp(2 * start[i] - target[i], lower_[i], upper_[i]);
    const limiter::Status st = one_->begin_motion(start, target);
    return st != limiter::Status::kOk ? st : other_->begin_motion(start, mirror);
  }
  limiter::Status limits(const limiter::LimiterInput& state, limiter::Limits* out) override {
    limiter::Limits second;
    if (const limiter::Status st = one_->limits(state, out); st != limiter::Status::kOk) return st;
    if (const limiter::Status st = other_->limits(state, &second); st != limiter::Status::kOk) return st;
    for (int i = 0; i < kAxes; ++i) {
      limiter::AxisLimits& l = out->axis[i];
      const limiter::AxisLimits& m = second.axis[i];
      l = {std::min(l.velocity, m.velocity), std::min(l.accel_pos, m.accel_pos), std::min(l.accel_neg, m.accel_neg),
           std::min(l.jerk, m.jerk)};
    }
    return limiter::Status::kOk;
  }
  const char* name() const override { return "learned, both ways"; }

 private:
  std::unique_ptr<limiter::Limiter> one_, other_;
  JointVector lower_{}, upper_{};
};

}  // namespace

// "key=value,..." onto the thesis's options and the derivation of the recorded
// profile they plan on; a key it does not know is refused.
ThesisSettings parse_thesis_options(const std::string& text) {
  ThesisSettings out;
  planner::ThesisOptions* o = &out.planner;
  size_t at = 0;
  while (at < text.size()) {
    const size_t end = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, end - at);
    at = end + 1;
    const size_t eq = item.find('=');
    char* rest = nullptr;
    const double value = eq == std::string::npos ? NAN : std::strtod(item.c_str() + eq + 1, &rest);
    if (eq == std::string::npos || rest == item.c_str() + eq + 1 || *rest != '\0')
      throw std::invalid_argument("--thesis-options: expected key=number, got \"" + item + "\"");
    const std::string key = item.substr(0, eq);
    if (key == "n_steps") o->n_steps = static_cast<int>(value);
    else if (key == "s") o->s = value, o->soft_penalty = std::max(o->soft_penalty, value);
    else if (key == "s_u") o->s_u = value;
    else if (key == "q1") o->q1 = value;
    else if (key == "cutoff") out.derivation.cutoff_hz = value;
    else if (key == "order") out.derivation.order = static_cast<int>(value);
    else if (key == "causal") out.derivation.zero_phase = value == 0;
    else if (key == "delay") out.delay = static_cast<int>(value);
    else if (key == "profile_vmax") out.profile_vmax = value != 0;
    else throw std::invalid_argument("--thesis-options: " + key +
                                     ": expected n_steps, s, s_u, q1, cutoff, order, causal, delay or profile_vmax");
  }
  std::string why;
  if (!out.derivation.IsValid(kRsiCycleS, &why)) throw std::invalid_argument("--thesis-options: " + why);
  if (out.delay < 0 || out.delay > 10)
    throw std::invalid_argument("--thesis-options: delay: expected 0..10 cycles, got " + std::to_string(out.delay));
  return out;
}

namespace {

planner::FollowerOptions follower_options(const ClosedLoopSpec& spec, const models::RobotDescription* robot) {
  planner::FollowerOptions o;
  o.margin = spec.margin;
  for (int i = 0; i < kAxes; ++i) {
    o.lower[i] = robot ? robot->axes[i].lower : -1e9;
    o.upper[i] = robot ? robot->axes[i].upper : 1e9;
  }
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument("--margin: " + why);
  return o;
}

}  // namespace

std::unique_ptr<planner::Planner> make_planner(const ClosedLoopSpec& spec, const models::RobotDescription* robot) {
  if (spec.moving_target && spec.planner == PlannerKind::kCeresHorizon) {
    planner::CeresFollowOptions o;
    o.follow = follower_options(spec, robot);
    if (spec.jerk_weight >= 0) o.jerk_weight = spec.jerk_weight;
    std::string why;
    if (!o.IsValid(&why)) throw std::invalid_argument("--jerk-weight: " + why);
    return std::make_unique<planner::CeresFollowPlanner>(o);
  }
  if (spec.moving_target && spec.jerk_weight >= 0)
    throw std::invalid_argument("--jerk-weight: only with --planner ceres-horizon");
  if (spec.planner == PlannerKind::kFollow) return std::make_unique<planner::TargetFollower>(follower_options(spec, robot));
  if (spec.planner == PlannerKind::kSafeBrake || spec.planner == PlannerKind::kCeresHorizon) {
    planner::SafeBrakeOptions o;
    o.margin = spec.margin;
    std::string why;
    if (!o.IsValid(&why)) throw std::invalid_argument("--margin: " + why);
    if (spec.planner == PlannerKind::kSafeBrake) return std::make_unique<planner::SafeBrakePlanner>(o);
    planner::CeresHorizonOptions horizon;
    horizon.safe_brake = o;
    if (spec.jerk_weight >= 0) horizon.jerk_weight = spec.jerk_weight;
    if (!horizon.IsValid(&why)) throw std::invalid_argument("--jerk-weight: " + why);
    return std::make_unique<planner::CeresHorizonPlanner>(horizon);
  }
  planner::ThesisOptions thesis = parse_thesis_options(spec.thesis_options).planner;
  if (spec.q2 > 0) thesis.q2 = spec.q2;
  std::string why;
  if (!thesis.IsValid(&why)) throw std::invalid_argument("--q2, --thesis-options: " + why);
  if (spec.planner == PlannerKind::kThesisOneStep) return std::make_unique<planner::ThesisOneStepPlanner>(thesis);
  return std::make_unique<planner::ThesisHorizonPlanner>(thesis);
}

namespace {

constexpr std::pair<PlannerKind, const char*> kPlanners[] = {{PlannerKind::kSafeBrake, "safe-brake"},
                                                             {PlannerKind::kThesisOneStep, "thesis-one-step"},
                                                             {PlannerKind::kThesisHorizon, "thesis-horizon"},
                                                             {PlannerKind::kFollow, "follow"},
                                                             {PlannerKind::kCeresHorizon, "ceres-horizon"}};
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

std::string axes_list(const std::vector<int>& axes) {
  std::string list;
  for (int axis : axes) list += (list.empty() ? "" : ",") + std::string(models::axis_name(axis));
  return list;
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

bool program_step_motion(const sim::MotionProgram& program, size_t step, const JointVector& from_kuka,
                         sim::ExperimentSpec* motion) {
  const sim::ProgramStep& s = program.steps.at(step);
  motion->joints.clear();
  motion->target_kuka.clear();
  for (int i = 0; i < kAxes; ++i)
    if (std::abs(s.target_kuka[i] - from_kuka[i]) > 1e-9) motion->joints.push_back(i), motion->target_kuka.push_back(s.target_kuka[i]);
  motion->start_pose_kuka.assign(from_kuka.begin(), from_kuka.end());
  motion->start_kuka.clear();
  motion->pose = "program";
  motion->tool = program.tool;
  motion->payload_kg = program.tool ? program.tool->mass : program.payload_kg;
  motion->disc_offset_m = 0;
  return !motion->joints.empty();
}

namespace {

// What the planner's bounds come from, as a failure's message names it.
std::string bounds_name(const ClosedLoopSpec& spec, bool callers) {
  if (callers) return "the caller's bounds";
  const bool ours = plans_from_limits(spec.planner);
  if (spec.bounds == BoundsKind::kOracle) return ours ? "the oracle (the twin's Limiter)" : "the oracle (the PTP's profile)";
  return (ours ? "the learned envelope in " : "the conservative next-sample models in ") + spec.model_dir;
}

}  // namespace

struct StreamingPlanner::Parts {
  std::unique_ptr<limiter::Limiter> envelope;
  std::unique_ptr<planner::BoundsSource> source;
  std::unique_ptr<planner::WatchedBounds> watched;  // source or the caller's, as the planner asks them
  std::string bounds_name;                          // what bounds is, for a failure's message
  std::unique_ptr<planner::Planner> plan;
  planner::InputParameter in;
  planner::OutputParameter step;
  bool follows = false;  // a planner whose target may move: it steps on once there
};

StreamingPlanner::StreamingPlanner(const models::RobotDescription& robot, const ClosedLoopSpec& spec,
                                   PlannedMotion motion, planner::BoundsSource* bounds)
    : parts_(std::make_unique<Parts>()), motion_(std::move(motion)) {
  Parts& p = *parts_;
  p.plan = make_planner(spec, &robot);
  p.follows = spec.planner == PlannerKind::kFollow || spec.moving_target;
  const bool ours = plans_from_limits(spec.planner);
  const ThesisSettings thesis = parse_thesis_options(spec.thesis_options);
  const models::Payload payload = sim::declared_payload(spec.motion);
  const JointVector& start_ = motion_.start;
  const JointVector& target_ = motion_.target;
  // What only the twin knows: a client on a real cell plans from its models alone.
  const bool needs_truth = !bounds && ours && spec.bounds == BoundsKind::kOracle;
  const bool needs_profile = !bounds && !ours && spec.bounds != BoundsKind::kReal;
  if ((needs_truth && !motion_.truth_limiter) || (needs_profile && motion_.ptp_profile.empty()))
    throw std::invalid_argument(std::string("--bounds ") + to_string(spec.bounds) +
                                ": needs the twin (its truth or its recorded PTP); a real cell has real bounds only");
  const std::vector<int>& axes = spec.motion.joints;
  if (bounds) {
    // The caller's source, e.g. a predictor under trial.
  } else if (ours) {
    if (spec.bounds == BoundsKind::kOracle) {
      p.source = std::make_unique<planner::LimiterBounds>(*motion_.truth_limiter);
    } else {
      auto learned = [&] {
        return std::make_unique<limiter::LearnedLimiter>(robot, payload, limiter::load_envelope_set(spec.model_dir));
      };
      if (motion_.both_ways)
        p.envelope = std::make_unique<BothWaysLimiter>(learned(), learned(), robot);
      else
        p.envelope = learned();
      p.source = std::make_unique<planner::LimiterBounds>(*p.envelope);
    }
  } else if (spec.bounds == BoundsKind::kOracle) {
    p.source = std::make_unique<OracleBounds>(motion_.ptp_profile, thesis.delay);
  } else {
    std::array<std::unique_ptr<limiter::BoundsPredictor>, kAxes> models;
    std::array<limiter::MotionContext, kAxes> contexts;
    std::array<limiter::PlausibleLimits, kAxes> plausible;
    for (int axis : axes) {
      const std::string file = limiter::model_path(spec.model_dir, limiter::ModelKind::kXgbConservative, axis);
      models[axis] = limiter::load_predictor(file, axis);
      plausible[axis] = limiter::plausible_limits(robot, axis);
      limiter::check_plausible(*models[axis], plausible[axis], file);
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
    p.source = std::make_unique<PredictedBounds>(std::move(models), contexts, plausible,
                                                 spec.bounds == BoundsKind::kArtificial ? &motion_.ptp_profile : nullptr);
  }
  p.in.start = start_;
  p.in.target = target_;
  for (int axis : axes) p.in.active[axis] = true;
  for (int i = 0; i < kAxes; ++i) {
    p.in.current[i].q = start_[i];
    p.in.max_velocity[i] = robot.axes[i].rated_velocity;
  }
  // The thesis's v_adm_max is the peak its derivation gave (table 2-8), not the rated one.
  if (!ours && spec.bounds != BoundsKind::kReal && thesis.profile_vmax)
    for (int axis : axes) {
      p.in.max_velocity[axis] = 0;
      for (const planner::State& x : motion_.ptp_profile)
        p.in.max_velocity[axis] = std::max(p.in.max_velocity[axis], std::abs(x[axis].v));
    }
  p.watched = std::make_unique<planner::WatchedBounds>(bounds ? *bounds : *p.source, p.in.active);
  p.bounds_name = bounds_name(spec, bounds != nullptr);
  command_ = start_;
  result_ = p.plan->begin(p.in, *p.watched);
  // The step must not allocate: room for ten times the PTP, or an hour without one.
  cycle_us_.reserve(motion_.ptp_time > 0 ? static_cast<size_t>(10 * motion_.ptp_time / kRsiCycleS) + 500 : 1u << 20);
}

StreamingPlanner::~StreamingPlanner() = default;

void require_bounds_held(const std::string& bounds_error) {
  if (!bounds_error.empty()) throw std::runtime_error(bounds_error);
}

std::string StreamingPlanner::bounds_failure() const {
  const planner::BoundsFailure& f = parts_->watched->last_failure();
  if (result_ != planner::Result::kBoundsFailed) return "";
  // A planner that refused an answer the watch found nothing wrong with.
  if (!f.failed) return parts_->bounds_name + " failed: its bounds were refused by the planner (" + parts_->plan->name() + ")";
  std::string pose;
  for (int i = 0; i < kAxes; ++i) {
    char axis[64];
    std::snprintf(axis, sizeof axis, "%s%s %.3f", i ? ", " : "", models::axis_name(i), models::to_kuka(i, f.q[i]));
    pose += axis;
  }
  char when[96];
  std::snprintf(when, sizeof when, " at cycle %d (t = %.3f s)", cycles_, cycles_ * kRsiCycleS);
  std::string gave = std::string("\"") + limiter::to_string(f.status) + "\"";
  if (f.status == limiter::Status::kOk) {
    const bool linear = models::is_linear(f.axis);
    char value[160];
    std::snprintf(value, sizeof value, "%s's %s %s %s/s%s (not finite and > 0)", models::axis_name(f.axis), f.quantity,
                  core::format_value(f.value * models::kuka_per_si(f.axis)).c_str(), linear ? "mm" : "deg",
                  f.order == 1 ? "" : f.order == 2 ? "^2" : "^3");
    gave = value;
  }
  return parts_->bounds_name + " failed" + (cycles_ ? when : " before the first cycle") + ": " + f.call + " gave " +
         gave + " at " + pose + " (deg, E1 mm): the planner stopped";
}

void StreamingPlanner::set_target(const JointVector& target) { parts_->in.target = target; }
const planner::State& StreamingPlanner::state() const { return parts_->in.current; }
const planner::Planner& StreamingPlanner::planner() const { return *parts_->plan; }
const JointVector& StreamingPlanner::current_target() const { return parts_->in.target; }

planner::Result StreamingPlanner::step(JointVector* command) {
  Parts& p = *parts_;
  if (result_ == planner::Result::kWorking || (p.follows && result_ == planner::Result::kFinished)) {
    const auto t0 = Clock::now();
    result_ = p.plan->step(p.in, *p.watched, &p.step);
    cycle_us_.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    ++cycles_;
    fallbacks_ += p.step.fell_back;
    if (result_ == planner::Result::kWorking || result_ == planner::Result::kFinished) {
      p.in.current = p.step.next;
      for (int i = 0; i < kAxes; ++i) command_[i] = p.step.next[i].q;
    }
    if (result_ == planner::Result::kFinished && finished_at_ < 0) finished_at_ = cycles_;
    if (result_ == planner::Result::kWorking) finished_at_ = -1;
  }
  *command = command_;
  return result_;
}

}  // namespace twin::app
