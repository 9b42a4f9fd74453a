// The emulated KR C4's PTP motion: synchronized, jerk-limited, minimum-time under
// limits that change along the motion.
//
// All moving axes travel the straight joint-space line q(s) = start + s (target -
// start), s in [0, 1], so they start and finish together as a KUKA PTP does. The
// Limiter is asked for its limits at points along that line once, at planning; the
// path-parameter limits are the tightest over the moving axes (direction-aware for
// the acceleration). Every 1 ms piece of a 4 ms cycle the generator picks the
// largest jerk for which a braking manoeuvre, simulated under the limits it would
// meet, still stops at or before s = 1; the last few pieces land exactly on the
// target, at rest, by solving for their jerks. Jerk is constant over a piece, so the
// setpoint is piecewise cubic in time and the servo samples it at its own rate.
//
// Speed level p (0 < p <= 1, KUKA's program override) scales the velocity,
// acceleration and jerk limits alike by p. A lower speed is therefore not the 100 %
// motion slowed down in time (that would scale them by p, p^2, p^3): its
// acceleration and jerk phases keep their 100 % durations.
//
// Our planner, safe-brake (planner/safe_brake.hpp), works by the same idea (a
// braking manoeuvre that must stay viable, an exact landing) but shares none of
// this code, on purpose: this PTP plays the controller nobody knows and is the
// yardstick every time ratio is measured against. A bug in shared code would move
// the yardstick with the planner and hide itself. tests/ptp_vs_safe_brake_test
// holds the two against each other on seeded random motions.
#pragma once

#include <string>
#include <vector>

#include "twin/limiter/limiter.hpp"

namespace twin::sim {

using models::JointVector;
using models::kAxes;

// One axis's commanded state: position, velocity, acceleration, jerk (SI).
struct AxisSetpoint {
  double q = 0, v = 0, a = 0, j = 0;
};

// What the controller commands over one cycle: the state at the cycle's start and
// the jerk of each of `pieces` equal sub-intervals (the interpolator's fine steps,
// so a jerk switch need not wait for the next cycle). Sample it with at().
constexpr int kMaxPieces = 8;
struct CycleSetpoint {
  std::array<AxisSetpoint, kAxes> axis;  // at the cycle's start; .j = first piece's jerk
  std::array<std::array<double, kAxes>, kMaxPieces> jerk{};
  int pieces = 1;
  double piece_duration = 0.004;

  // State `t` seconds into the cycle (0 <= t <= pieces * piece_duration).
  AxisSetpoint at(int axis, double t) const;
  // The same cycle held at rest at q.
  static CycleSetpoint rest(const JointVector& q, double cycle);
};

enum class PtpStatus { kOk = 0, kFinished, kInvalidRequest, kLimiterFailed };
const char* to_string(PtpStatus status);

struct PtpOptions {
  double cycle = 0.004;     // s
  int pieces = 4;           // jerk sub-intervals per cycle (1 ms each)
  double speed = 1.0;       // speed level as a fraction (1 = 100 %)
  int path_samples = 257;   // Limiter queries along the path
  bool IsValid(std::string* why) const;
};

class PtpMotion {
 public:
  // Plans a PTP from start to target (SI). Check status() before stepping.
  PtpMotion(const JointVector& start, const JointVector& target, limiter::Limiter& limits,
            const PtpOptions& options);

  PtpStatus status() const { return status_; }
  const std::string& error() const { return error_; }

  // Fills the setpoint of the next cycle; kFinished once the target is reached
  // (then `out` holds the target at rest). Allocation-free.
  PtpStatus step(CycleSetpoint* out);

  bool moving(int axis) const { return moving_[axis]; }

 private:
  struct PathLimits {
    double v, a_pos, a_neg, j;  // in units of s per second^n
  };
  // The limits at path position s moving at path velocity v: the Limiter's
  // limits may fall with speed (a motor's torque-speed curve), so the table holds
  // them at rest and at the path's velocity limit, blended linearly in v. Each
  // axis's limit is linear in its speed, their minimum concave: the blend never
  // exceeds the true limit.
  PathLimits path_limits(double s, double v) const;
  // Stop position of the braking manoeuvre from (s, v, a).
  double braking_stop(double s, double v, double a) const;
  // The braking manoeuvre's jerk for one piece from (s, v, a); lim = limits at s.
  double braking_jerk(double s, double v, double a, const PathLimits& lim) const;
  // True when the braking distance is surely shorter than what is left.
  bool far_from_braking(double s, double v, double a) const;
  bool try_landing();
  double next_jerk();  // one piece

  PtpOptions options_;
  PtpStatus status_ = PtpStatus::kOk;
  std::string error_;
  JointVector start_{}, target_{}, delta_{};
  std::array<bool, kAxes> moving_{};
  std::vector<limiter::Limits> table_;   // per path sample, speed applied
  std::vector<PathLimits> path_table_;       // at rest
  std::vector<PathLimits> path_fast_table_;  // at the velocity limit
  PathLimits weakest_{};                 // the smallest limits along the path, at any speed
  double s_ = 0, v_ = 0, a_ = 0;         // path state
  std::vector<double> landing_;          // committed final jerks (reserved)
  size_t landing_next_ = 0;
  bool landing_active_ = false;
  bool braking_ = false;                 // committed to the braking manoeuvre
  bool finished_ = false;
};

}  // namespace twin::sim
