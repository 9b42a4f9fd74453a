// "ceres-horizon" after a moving target: a receding horizon per moving axis on
// Ceres's TinySolver, with follow (target_follower.hpp) as its viability test
// and fallback, as ceres-horizon on one motion has safe-brake.
//
// Follow lands on each cycle's target at that target's speed in the fewest
// cycles it can: it catches up as hard as the limits allow, every cycle anew,
// so its jerk jumps whenever the target's speed does (a sine, a ramp that starts,
// a stream whose rows change speed every few cycles). While an axis's target
// moves, this planner looks kBlocks jerks ahead, each held `hold` cycles, at the
// target as it will be if it keeps its speed (r_k = target + v_target k dt,
// inside the software limits), and trades tracking against jerk:
//   min  sum_k ((q_k - r_k) / (v_lim dt))^2                 tracking, in cycles of travel
//      + the velocity and acceleration errors at the end    (else it arrives fast and overshoots)
//      + jerk_weight * sum_k (u_k / J)^2                    smoothness, per cycle
//      + penalties beyond (1 - constraint_margin) of follow's limits on |u|, a,
//        and on a velocity that could no longer level out under its limit, at
//        every cycle; and a terminal one: braking from the horizon's end (follow's
//        closed form) must not stop past where the target will be by then
// with the limits follow reads this cycle (the learned envelope's at the pose
// and at the stop), the same at every step.
//
// A target at rest (held, or one that jumped faster than the axis may move) is
// follow's: its landing is the time-optimal one and a smoother approach would
// only settle later. Such an axis stays latched to follow until its target moves
// on at a speed, farther than `release` from where it came to rest, so that the
// two never take over from each other on the way to a target at rest.
//
// Each axis's first jerk is applied only if follow's viability test accepts it
// (limits, and a braking manoeuvre inside the software limits); otherwise, and on
// a solve that is not finite, follow's own jerk is, and the cycle counts as a
// fallback.
//
// Everything is fixed-size (Eigen matrices in the planner, TinySolver's
// workspace): begin() and step() allocate nothing and never throw.
#pragma once

#include <memory>
#include <string>

#include "twin/planner/ceres_horizon.hpp"
#include "twin/planner/target_follower.hpp"

namespace twin::planner {

struct CeresFollowOptions : HorizonOptions {
  // The number of jerks is fixed at compile time (TinySolver on fixed-size
  // matrices allocates nothing): `horizon` must be kBlocks.
  static constexpr int kBlocks = 12, kMaxHold = 8;
  CeresFollowOptions() {
    horizon = kBlocks;
    jerk_weight = 0.01;
    constraint_margin = 0.03;
    penalty_weight = 300;
    max_iterations = 10;
  }
  // Cycles each jerk is held: 12 jerks of 8 cycles look 384 ms ahead, longer
  // than braking from speed takes (at 4 cycles, 192 ms, the braking terminal
  // governed and the axis chattered around a ramp, 0.03 rad either side).
  int hold = kMaxHold;
  // How far (rad or m) a target at rest must move, at a speed, before the
  // horizon takes its axis back from follow.
  double release = 1e-4;
  FollowerOptions follow;  // the fallback, its limits and software limits
  bool IsValid(std::string* why) const;
};

class CeresFollowPlanner final : public Planner {
 public:
  // Throws std::invalid_argument on bad options.
  explicit CeresFollowPlanner(const CeresFollowOptions& options);
  ~CeresFollowPlanner() override;
  const char* name() const override { return "ceres-horizon"; }
  Result begin(const InputParameter& input) override;
  Result begin(const InputParameter& input, BoundsSource& bounds) override;
  // input.target may change between cycles, as follow's. out->iterations:
  // the solver's this cycle, all axes (0 without a solve); out->fell_back: a
  // proposal was refused.
  Result step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) override;

  long solves() const { return solves_; }        // axis solves since begin()
  long fallbacks() const { return fallbacks_; }  // cycles with an axis on follow's jerk instead
  long iterations() const { return iterations_; }

 private:
  struct Axes;
  Result reset(const InputParameter& input);  // after follow's begin
  CeresFollowOptions options_;
  TargetFollower follow_;
  std::unique_ptr<Axes> axes_;
  long solves_ = 0, fallbacks_ = 0, iterations_ = 0;
};

}  // namespace twin::planner
