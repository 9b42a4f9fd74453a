// The Limiter: what the KR C4 allows each axis at the current state.
//
// Two implementations stand behind this interface: the physics-derived reference
// (twin/limiter/reference_limiter.hpp, the twin's hidden truth) and models learned
// from recordings (twin/limiter/learned_limiter.hpp). The emulated controller and
// the planners only ever see this.
#pragma once

#include <array>

#include "twin/core/axes.hpp"

namespace twin::core {

// Limits of one axis, all magnitudes >= 0, SI (rad or m per s^n).
struct AxisLimits {
  double velocity = 0;
  double accel_pos = 0;  // largest acceleration in the axis's + direction
  double accel_neg = 0;  // largest acceleration magnitude in the - direction
  double jerk = 0;

  // The acceleration limit in the direction of sign(direction); 0 counts as +.
  double accel_towards(double direction) const { return direction >= 0 ? accel_pos : accel_neg; }
};

struct Limits {
  std::array<AxisLimits, kAxes> axis;
};

// The state a Limiter sees each cycle (SI, our axis order).
struct LimiterInput {
  JointVector q{};
  JointVector v{};
  JointVector a{};
};

enum class Status { kOk = 0, kInvalidInput, kOutsideModel };

inline const char* to_string(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kInvalidInput: return "invalid input";
    case Status::kOutsideModel: return "state outside the model's range";
  }
  return "unknown";
}

class Limiter {
 public:
  virtual ~Limiter() = default;
  // The programmed motion about to run (SI), before limits() is asked along it.
  // A learned Limiter needs it (its features include the start and the distance);
  // the reference ignores it. Called at planning time: may allocate, never throws.
  virtual Status begin_motion(const JointVector& /*start*/, const JointVector& /*target*/) { return Status::kOk; }
  // Called on the 4 ms path: must not allocate or throw.
  virtual Status limits(const LimiterInput& state, Limits* out) = 0;
  virtual const char* name() const = 0;
};

}  // namespace twin::core
