// "Safe brake": our streaming planner. It never becomes infeasible and lands
// exactly on the target, at rest, in close to minimum time, under asymmetric
// v/a/j limits that change along the motion.
//
// Where the thesis's planners failed (chapter 4-5): a horizon of one step (or 80
// ms) against a braking time of 0.5-0.7 s, bounds held constant over the horizon,
// no way out when the solver found nothing. Here:
// - The limits are asked along the whole motion at its start (the moving axes go
//   on a straight joint-space line, q = start + s (target - start), so the pose,
//   and with it the Limiter's limits, is known at every s): that is the horizon,
//   and the limits change along it.
// - Every cycle it applies the largest path jerk for which the state one cycle
//   later still has a braking manoeuvre (time-optimal, in closed form, under the
//   weakest limits left on the path) that stops a cycle's travel before the
//   target, within the acceleration limits and with a velocity that can still be
//   levelled under its limit. Such a manoeuvre always exists from the state it
//   keeps, so there is nothing to become infeasible.
// - Near the end it solves for the last n cycles' jerks that land exactly on the
//   target at rest (the least-norm solution of three linear equations, jerks
//   beyond the limit clamped to it and the rest solved again), with the smallest n
//   around the braking manoeuvre's length whose solution keeps within the limits.
// - The limits fall with speed (a drive's torque budget does): they are read
//   along the path at rest and at the fastest the path allows, and each check
//   takes them at the largest speed it can have there, interpolated between the
//   two. Both readings are the smallest over the axes of limits that fall
//   linearly or stay capped, concave in the speed, so the chord is below them.
// - It plans at `margin` of the limits (`jerk_margin` of the jerk limit): the
//   controller's monitor has jitter, and learned limits have errors.
//
// No optimisation is solved on the 4 ms path: one jerk is searched by bisection on
// a viability test, and the landing is closed-form. (The thesis's problems stay in
// Ceres, thesis_planners.hpp; this is the same question shaped until it fits the
// cycle.) step() allocates nothing and never throws.
//
// The emulated controller's PTP (sim/ptp.hpp) rests on the same idea, yet the two
// share no code, on purpose: the PTP plays the controller and is the yardstick of
// every time ratio, so a bug they shared would hide itself. They are checked
// against each other instead (tests/ptp_vs_safe_brake_test).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "twin/planner/planner.hpp"

namespace twin::planner {

struct SafeBrakeOptions {
  double margin = 0.975;        // share of the velocity and acceleration limits planned for
  // Share of the jerk limit: learned jerk limits come from a filtered derivative
  // that overshoots its steps by a few percent, and jerk phases are short, so a
  // wider margin here costs little time.
  double jerk_margin = 0.9;
  int path_samples = 257;       // limits asked along the path at the start
  int search_steps = 30;        // bisection steps for the jerk
  int max_landing_cycles = 64;  // the longest exact landing tried (256 ms)
  bool IsValid(std::string* why) const;
};

class SafeBrakePlanner final : public Planner {
 public:
  // Throws std::invalid_argument on bad options.
  explicit SafeBrakePlanner(const SafeBrakeOptions& options = {});
  const char* name() const override { return "safe-brake"; }
  Result begin(const InputParameter& input) override;
  // Also reads the limits along the path from `bounds` (begin_motion, then limits
  // at path_samples poses). Without it the first step does.
  Result begin(const InputParameter& input, BoundsSource& bounds) override;
  Result step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) override;

  // What a planner built on top of safe-brake (ceres-horizon) asks, so that the two
  // keep one braking model and one viability test.
  // One cycle that applies `proposed` (a path jerk) if it is viable, else safe-brake's
  // own jerk; *taken says which. The exact landing, once it begins, overrides
  // both and counts as taken.
  Result step(const InputParameter& input, BoundsSource& bounds, double proposed, OutputParameter* out, bool* taken);
  struct PathLimits {
    double v, a_pos, a_neg, j;  // of the path parameter s, per s^n
  };
  struct PathPoint {
    double s, v, a;
  };
  PathPoint path_state() const { return {s_, v_, a_}; }
  // Landing or finished: its own jerks alone from here on.
  bool landing() const { return landing_cycles_ > 0 || finished_; }
  bool limits_read() const { return limits_read_; }
  // At path position s and path speed v (between the two readings).
  PathLimits at(double s, double v) const;
  // Where braking from (s, v, a) comes to rest, and after how many cycles.
  double stop_position(double s, double v, double a, int* cycles = nullptr) const;
  // Whether the state one cycle of `jerk` after (s, v, a) keeps the braking manoeuvre.
  bool viable(double s, double v, double a, double jerk) const;
  // The largest |path jerk| for the next cycle (at the largest speed it can reach).
  double jerk_bound() const;
  // The jerk that levels out an acceleration under the velocity limit v_limit, from s on.
  double levelling_jerk(double s, double v_limit) const { return tail(sample(s), v_limit).j; }

 private:
  Result step(const InputParameter& input, BoundsSource& bounds, const double* proposed, OutputParameter* out,
              bool* taken);
  // The weakest limits from sample k to the end, at path speed v.
  PathLimits tail(size_t k, double v) const;
  PathLimits between(const PathLimits& rest, const PathLimits& fast, double v) const;
  // The sample of s in the tables.
  size_t sample(double s) const;
  Result read_limits(BoundsSource& bounds);
  // The braking manoeuvre: the deceleration built up to its limit at full jerk,
  // then ramped out so that the velocity reaches 0 with it.
  double braking_jerk(double s, double v, double a) const;
  // Fills landing_ for the smallest feasible n in [first, last]; false if none fits.
  bool plan_landing(int first, int last);
  void emit(double jerk, OutputParameter* out);
  Result land(OutputParameter* out);  // the next landing cycle

  SafeBrakeOptions options_;
  double cycle_ = 0.004;
  JointVector start_{}, delta_{};
  std::array<bool, kAxes> moving_{};
  std::vector<PathLimits> table_;  // at rest
  std::vector<PathLimits> tail_;  // the weakest limits from each sample to the end
  std::vector<PathLimits> fast_table_, fast_tail_;  // the same at path speed fast_
  double fast_ = 0;
  bool limits_read_ = false;
  double s_ = 0, v_ = 0, a_ = 0;
  std::array<double, 64> landing_{};
  int landing_cycles_ = 0, landing_next_ = 0;
  bool finished_ = false;
};

}  // namespace twin::planner
