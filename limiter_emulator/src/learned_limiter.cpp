#include "twin/limiter/learned_limiter.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace twin::limiter {
namespace fs = std::filesystem;

EnvelopeSet load_envelope_set(const std::string& dir) {
  EnvelopeSet set;
  const fs::path nested = fs::path(dir) / "envelope";
  const fs::path folder = fs::is_directory(nested) ? nested : fs::path(dir);
  bool any = false;
  for (int axis = 0; axis < kAxes; ++axis) {
    const fs::path file = folder / (std::string(models::axis_name(axis)) + ".json");
    if (!fs::exists(file)) continue;
    set[axis] = EnvelopeModel::load(file.string(), axis);
    any = true;
  }
  if (!any) throw std::runtime_error(folder.string() + ": no envelope files (<AXIS>.json); run twin train");
  return set;
}

LearnedLimiter::LearnedLimiter(const models::RobotDescription& robot, const models::Payload& payload,
                               EnvelopeSet envelopes)
    : payload_(payload), envelopes_(std::move(envelopes)), dynamics_(robot, payload) {
  const models::RobotModelId id = models::robot_model_id(robot);
  for (int axis = 0; axis < kAxes; ++axis) {
    rated_velocity_[axis] = robot.axes[axis].rated_velocity;
    if (envelopes_[axis] && envelopes_[axis]->robot() != id)
      throw std::invalid_argument(std::string("the envelope of ") + models::axis_name(axis) +
                                  " was trained with robot model " + envelopes_[axis]->robot().describe() +
                                  ", not with " + id.describe() + "; train it with the one planned with (--robot)");
    if (envelopes_[axis])
      envelopes_[axis]->check_plausible(plausible_limits(robot, axis));
  }
}

Status LearnedLimiter::begin_motion(const JointVector& start, const JointVector& target) {
  planned_ = false;
  for (int i = 0; i < kAxes; ++i)
    if (!std::isfinite(start[i]) || !std::isfinite(target[i])) return Status::kInvalidInput;
  start_ = start;
  path_length2_ = 0;
  for (int i = 0; i < kAxes; ++i) {
    delta_[i] = target[i] - start[i];
    path_length2_ += delta_[i] * delta_[i];
  }
  // What the drives work against at each pose along the path: one rigid-body
  // pass per pose serves every axis.
  std::array<JointVector, kPathSamples> inertia, gravity;
  for (int k = 0; k < kPathSamples; ++k) {
    JointVector q;
    for (int i = 0; i < kAxes; ++i) q[i] = start[i] + delta_[i] * k / (kPathSamples - 1);
    if (!dynamics_.at(q, &inertia[k], &gravity[k])) return Status::kInvalidInput;
  }
  MotionContext c;
  c.payload_kg = payload_.mass;
  c.tool_inertia = payload_.thesis_inertia;
  c.tool_com = payload_.com;
  for (int axis = 0; axis < kAxes; ++axis) {
    const bool moving = std::abs(delta_[axis]) >= 1e-12;
    if (moving && !envelopes_[axis]) return Status::kOutsideModel;
    c.axis = axis;
    c.start = models::to_kuka(axis, start[axis]);
    c.distance = models::to_kuka(axis, target[axis]) - c.start;
    // The limits at poses along the path: in a synchronized motion the other
    // axes move too, and this axis's inertia with them (A1's grows as A2
    // stretches the arm: the start pose's envelope let A1 run 14 % over its true
    // jerk limit at the end), and gravity changes along every motion of A2, A3, A5.
    // A held axis gets the smallest peaks its recordings showed: a monitor on
    // this Limiter then takes a command that rounding moves by an ulp for what
    // it is, not a motion against a zero limit.
    AxisLimits held = {rated_velocity_[axis], 0, 0, 0};
    if (envelopes_[axis]) {
      const Envelope& low = envelopes_[axis]->smallest_peaks();
      const double scale = models::kuka_per_si(axis);
      held.accel_pos = held.accel_neg = std::min(low.peak[kPeakAcceleration], low.peak[kPeakBraking]) / scale;
      held.jerk = low.peak[kPeakJerk] / scale;
    }
    for (int k = 0; k < kPathSamples; ++k) {
      AxisLimits& lim = table_[k].axis[axis];
      AxisLimits& loss = loss_[k].axis[axis];
      lim = held;
      loss = {};
      if (!moving) continue;
      const double f = static_cast<double>(k) / (kPathSamples - 1);
      for (int other = 0; other < kAxes; ++other)
        c.pose_kuka[other] = models::to_kuka(other, start[other] + f * delta_[other]);
      // Asked at this point of the motion (progress f), the envelope reads the
      // gravity there: the pose's own.
      c.inertia = inertia[k][axis];
      c.gravity.fill(gravity[k][axis]);
      Envelope e;
      if (const Status st = envelopes_[axis]->predict(c, &e, f); st != Status::kOk) return st;
      const double scale = models::kuka_per_si(axis);
      const bool positive = c.distance > 0;
      lim.velocity = e.peak[kPeakVelocity] / scale;
      lim.accel_pos = e.peak[positive ? kPeakAcceleration : kPeakBraking] / scale;
      lim.accel_neg = e.peak[positive ? kPeakBraking : kPeakAcceleration] / scale;
      lim.jerk = e.peak[kPeakJerk] / scale;
      // Per unit of SI speed: the KUKA loss per KUKA speed, in SI acceleration.
      loss.accel_pos = e.loss[positive ? kPeakAcceleration : kPeakBraking];
      loss.accel_neg = e.loss[positive ? kPeakBraking : kPeakAcceleration];
      loss.jerk = e.loss[kPeakJerk];
    }
  }
  planned_ = true;
  return Status::kOk;
}

Status LearnedLimiter::limits(const LimiterInput& state, Limits* out) {
  if (!planned_) return Status::kOutsideModel;
  double along = 0;
  for (int i = 0; i < kAxes; ++i) {
    if (!std::isfinite(state.q[i])) return Status::kInvalidInput;
    along += (state.q[i] - start_[i]) * delta_[i];
  }
  // The state's place along the motion (projected; off it, the nearest end), and
  // the smaller of the two samples either side: between them nothing is known better.
  const double s = path_length2_ > 0 ? std::clamp(along / path_length2_, 0.0, 1.0) : 0.0;
  const int k = std::min(static_cast<int>(s * (kPathSamples - 1)), kPathSamples - 2);
  for (int i = 0; i < kAxes; ++i) {
    if (!std::isfinite(state.v[i])) return Status::kInvalidInput;
    const double speed = std::abs(state.v[i]);
    // At speed, each limit is what the budget left there gives, never below a
    // thousandth of the one at rest: a planner that asks at an impossible speed
    // still gets a limit it can brake with.
    const auto at_speed = [speed](double rest, double loss) { return std::max(1e-3 * rest, rest - loss * speed); };
    const AxisLimits &a = table_[k].axis[i], &b = table_[k + 1].axis[i];
    const AxisLimits &la = loss_[k].axis[i], &lb = loss_[k + 1].axis[i];
    out->axis[i] = {std::min(a.velocity, b.velocity),
                    std::min(at_speed(a.accel_pos, la.accel_pos), at_speed(b.accel_pos, lb.accel_pos)),
                    std::min(at_speed(a.accel_neg, la.accel_neg), at_speed(b.accel_neg, lb.accel_neg)),
                    std::min(at_speed(a.jerk, la.jerk), at_speed(b.jerk, lb.jerk))};
  }
  return Status::kOk;
}

}  // namespace twin::limiter
