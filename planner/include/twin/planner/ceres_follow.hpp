// "ceres-horizon" after a moving target: a receding horizon on Ceres over the
// next `horizon` cycles of jerk of each moving axis, with follow
// (target_follower.hpp) as its viability test and fallback, as ceres-horizon on
// one motion has safe-brake.
//
// Follow lands on each cycle's target at that target's speed in the fewest
// cycles it can: it catches up as hard as the limits allow, every cycle anew,
// and so its jerk jumps whenever the target's speed does (a sine, a ramp that
// starts or stops). Here each axis looks 16 cycles ahead, at the target as it
// will be if it keeps its speed (r_k = target + v_target k dt), and trades
// tracking against jerk:
//   min  sum_k ((q_k - r_k) / (v_lim dt))^2                tracking, in cycles of travel
//      + jerk_weight * sum_k (u_k / J)^2                    smoothness
//      + penalties on a and on a velocity that can no longer level out under
//        its limit, at every step, and a terminal one: braking from the last
//        state stops no farther than the target will be by then (follow's own
//        braking question, asked of the horizon's end, so that a far target is
//        approached so that it can still be stopped on)
//   s.t. |u_k| <= m J                                     (Ceres's bounds)
// with m = 1 - constraint_margin and the limits follow reads this cycle (the
// learned envelope's at the pose and at the stop), the same at every step.
// The axes' problems are independent blocks of one Ceres problem: one Solve a cycle.
//
// Each axis's first jerk is applied only if follow's viability test accepts it
// (limits, and a braking manoeuvre inside the software limits); otherwise, and on
// any solver failure, follow's own jerk is, and the cycle counts as a fallback.
// Once follow lands exactly on a target at rest, its landing ends the motion
// (no solve for that axis there); if the target moves again, the horizon takes
// the axis back.
//
// The problem's parts are built in begin(); step() allocates nothing of ours
// (a cycle with no axis left to solve allocates nothing at all). Ceres itself
// allocates in every Solve() (its reduced program, evaluator, linear solver):
// ceres_follow_test measures and prints how often.
#pragma once

#include <memory>
#include <string>

#include "twin/planner/ceres_horizon.hpp"
#include "twin/planner/target_follower.hpp"

namespace twin::planner {

struct CeresFollowOptions : HorizonOptions {
  // Tracking errors far from the target are large residuals: the penalties must
  // outweigh them, and keep further inside the limits, which here change every
  // cycle with the pose (else 4-5 % of the proposals were refused on a sine).
  CeresFollowOptions() { constraint_margin = 0.02, penalty_weight = 1e5; }
  // Cycles each of the `horizon` jerks is held: 16 jerks of 4 cycles look 256 ms
  // ahead, about as long as braking from speed takes, at the cost of 16 unknowns.
  int hold = 4;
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
  // Ceres's this cycle (0 without a solve); out->fell_back: a proposal was refused.
  Result step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) override;

  long solves() const { return solves_; }        // since begin()
  long fallbacks() const { return fallbacks_; }  // cycles with an axis on follow's jerk instead
  long iterations() const { return iterations_; }

 private:
  struct Problem;
  Result begin_problem(const InputParameter& input);

  CeresFollowOptions options_;
  TargetFollower follow_;
  std::unique_ptr<Problem> problem_;
  long solves_ = 0, fallbacks_ = 0, iterations_ = 0;
};

}  // namespace twin::planner
