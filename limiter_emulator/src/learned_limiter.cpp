#include "twin/limiter/learned_limiter.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

namespace twin::limiter {
namespace fs = std::filesystem;

namespace {
// Poses along a motion at which the envelope is asked (start and target included).
constexpr int kPathSamples = 9;
}  // namespace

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
    : payload_(payload), envelopes_(std::move(envelopes)) {
  for (int axis = 0; axis < kAxes; ++axis) rated_velocity_[axis] = robot.axes[axis].rated_velocity;
}

Status LearnedLimiter::begin_motion(const JointVector& start, const JointVector& target) {
  planned_ = false;
  for (int i = 0; i < kAxes; ++i)
    if (!std::isfinite(start[i]) || !std::isfinite(target[i])) return Status::kInvalidInput;
  MotionContext c;
  c.payload_kg = payload_.mass;
  c.tool_inertia = payload_.thesis_inertia;
  c.tool_com = payload_.com;
  for (int axis = 0; axis < kAxes; ++axis) {
    AxisLimits& lim = limits_.axis[axis];
    lim = {rated_velocity_[axis], 0, 0, 0};
    if (std::abs(target[axis] - start[axis]) < 1e-12) continue;
    if (!envelopes_[axis]) return Status::kOutsideModel;
    c.axis = axis;
    c.start = models::to_kuka(axis, start[axis]);
    c.distance = models::to_kuka(axis, target[axis]) - c.start;
    // In a synchronized motion the other axes move too, and this axis's limits
    // with them (A1's inertia grows as A2 stretches the arm: the start pose's
    // envelope let A1 run 14 % over its true jerk limit at the end). The envelope
    // holds for the whole motion where it holds at every pose along it: the
    // smallest of each peak over poses sampled along the path.
    bool others_move = false;
    for (int other = 0; other < kAxes; ++other)
      others_move = others_move || (other != axis && std::abs(target[other] - start[other]) >= 1e-12);
    const int samples = others_move ? kPathSamples : 1;  // a single-axis motion has one pose
    Envelope e;
    for (int k = 0; k < samples; ++k) {
      const double f = samples > 1 ? static_cast<double>(k) / (samples - 1) : 0.0;
      for (int other = 0; other < kAxes; ++other)
        c.pose_kuka[other] = models::to_kuka(other, start[other] + f * (target[other] - start[other]));
      Envelope at;
      if (const Status st = envelopes_[axis]->predict(c, &at); st != Status::kOk) return st;
      for (int t = 0; t < kEnvelopeTargets; ++t) e.peak[t] = k == 0 ? at.peak[t] : std::min(e.peak[t], at.peak[t]);
    }
    const double scale = models::kuka_per_si(axis);
    const bool positive = c.distance > 0;
    lim.velocity = e.peak[kPeakVelocity] / scale;
    lim.accel_pos = e.peak[positive ? kPeakAcceleration : kPeakBraking] / scale;
    lim.accel_neg = e.peak[positive ? kPeakBraking : kPeakAcceleration] / scale;
    lim.jerk = e.peak[kPeakJerk] / scale;
  }
  planned_ = true;
  return Status::kOk;
}

Status LearnedLimiter::limits(const LimiterInput& state, Limits* out) {
  if (!planned_) return Status::kOutsideModel;
  for (double q : state.q)
    if (!std::isfinite(q)) return Status::kInvalidInput;
  *out = limits_;
  return Status::kOk;
}

}  // namespace twin::limiter
