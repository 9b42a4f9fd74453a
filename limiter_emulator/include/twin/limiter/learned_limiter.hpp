// A Limiter learned from recordings: how the twin replays a real cell.
//
// When a motion is programmed (begin_motion), each moving axis's learned envelope
// (envelope.hpp) gives its limits at poses along the motion: the peak |v|, the
// peak acceleration towards the target and the peak braking deceleration (mapped
// to the axis's + and - directions), and the peak |j| of the 100 % profile the
// recordings showed for such a motion, carried to each pose by the inertia and
// gravity there. A PTP planned under them runs that profile. An axis the motion
// does not move is held: its rated velocity, and the smallest acceleration and
// jerk peaks its recordings showed (none without an envelope).
//
// The envelope's acceleration and jerk fall with the axis's speed (the drive's
// torque budget does, envelope.hpp): limits() takes them at the state's |v|.
//
// The envelope of each axis was learned from single-axis motions; in a
// synchronized motion each axis gets, at each pose along the path, its envelope
// for moving alone with the other axes standing there.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "twin/limiter/envelope.hpp"
#include "twin/limiter/limiter.hpp"
#include "twin/models/dynamics.hpp"

namespace twin::limiter {

using EnvelopeSet = std::array<std::optional<EnvelopeModel>, kAxes>;

// Loads DIR/envelope/<AXIS>.json (a model folder of `twin train`) or, failing
// that, DIR/<AXIS>.json for every axis present. Throws std::runtime_error naming
// the file, or the folder if it holds no envelope.
EnvelopeSet load_envelope_set(const std::string& dir);

class LearnedLimiter final : public Limiter {
 public:
  // `robot` is the one the envelopes were trained with (EnvelopeModel::robot());
  // another is refused (std::invalid_argument naming both), and so is an envelope
  // with a peak this robot cannot reach (std::runtime_error, EnvelopeModel::check_plausible).
  LearnedLimiter(const models::RobotDescription& robot, const models::Payload& payload, EnvelopeSet envelopes);

  // kOutsideModel when a moving axis has no envelope or its envelope is not
  // positive there; kInvalidInput for non-finite positions.
  Status begin_motion(const JointVector& start, const JointVector& target) override;
  // The limits of the programmed motion where `state` is along it (projected),
  // at its velocity; kOutsideModel before one is programmed. Allocates nothing.
  Status limits(const LimiterInput& state, Limits* out) override;
  const char* name() const override { return "learned"; }

 private:
  JointVector rated_velocity_{};
  models::Payload payload_;
  EnvelopeSet envelopes_;
  models::AxisDynamics dynamics_;
  // The programmed motion, and its limits at kPathSamples poses evenly along it
  // (start and target included).
  static constexpr int kPathSamples = 17;
  JointVector start_{}, delta_{};
  double path_length2_ = 0;
  std::array<Limits, kPathSamples> table_{};  // at rest
  // What each limit loses per unit of |v| (SI) there: the velocity entry unused.
  std::array<Limits, kPathSamples> loss_{};
  bool planned_ = false;
};

}  // namespace twin::limiter
