// "ceres-horizon": a receding-horizon problem on Ceres, on safe-brake's path.
//
// The path is safe-brake's (the moving axes on a straight joint-space line,
// q = start + s (target - start)), and so are the limits along it (read once at
// begin(), from the learned envelope or whichever BoundsSource). Each cycle it
// solves, over the next `horizon` cycles of path jerk:
//   min  sum_k ((v_k - m v_lim(s_k)) / v_lim(s_k))^2      progress: as fast as allowed
//      + jerk_weight * sum_k (u_k / J(s_k))^2               smoothness
//      + penalties on a, on a velocity that can no longer level out under its
//        limit, and on a state from which safe-brake's closed-form braking does
//        not stop a cycle's travel before the target (the terminal constraint,
//        held after every step of the horizon, not only its last: a penalty met
//        at the end alone was broken on the way, in 2-8 % of a test motion's cycles)
//   s.t. |u_k| <= m J(s_k)                                 (Ceres's bounds)
// with m = 1 - constraint_margin.
// The limits at each step are those at the state the last solution predicts
// (shifted one cycle): the horizon's own prediction of its bounds.
//
// The first jerk is applied only if it passes safe-brake's viability test (the
// same test, from the SafeBrakePlanner inside, not a copy); otherwise, and on any
// solver failure, safe-brake's own jerk is applied and a fallback is counted. So
// it is as safe as safe-brake: the state it keeps always has a braking manoeuvre.
// Near the end safe-brake's exact landing takes over (no solve there).
//
// The problem (Ceres Problem, one cost function with its Jacobian written out,
// one parameter block of `horizon` jerks, its bounds) is built in the
// constructor; begin() and step() allocate nothing of ours (a step without a
// solve, the landing, allocates nothing at all). Ceres itself does allocate, in
// every Solve(): it builds its reduced program, evaluator, linear solver and
// summary anew each time. Measured with the allocation counter
// (ceres_horizon_test, StepsAllocateNothingOfOursOnceBegun), default options, a
// two-axis motion: 89 to 1153 allocations a solve, 383 on average (more with
// more iterations). That is what stands between this planner and a hard
// real-time cycle.
#pragma once

#include <memory>
#include <string>

#include "twin/planner/safe_brake.hpp"

namespace twin::planner {

// What both receding horizons on Ceres take: this one, and the one after a
// moving target (ceres_follow.hpp).
struct HorizonOptions {
  int horizon = 16;            // cycles of jerk solved for (64 ms)
  double jerk_weight = 0.01;   // on (u / J)^2 against the progress (tracking) term
  int max_iterations = 10;     // Ceres's cap per cycle
  // Share of the limits kept back in the problem, so that a penalty's
  // equilibrium lands inside the viability test rather than on its edge.
  double constraint_margin = 1e-3;
  double penalty_weight = 1e3;  // of the limit and terminal penalties
  // What is wrong with them ("horizon: expected 1..200"), or nullptr.
  const char* problem() const;
};

struct CeresHorizonOptions : HorizonOptions {
  // The same as constraint_margin for braking, in cycles of travel at the speed it has: a state on
  // braking's very edge may have no viable jerk a cycle later (on a motion that
  // never reaches its velocity limit, the acceleration still ramping out).
  double braking_margin = 0.3;
  SafeBrakeOptions safe_brake;  // the fallback, and the path's limits
  bool IsValid(std::string* why) const;
};

class CeresHorizonPlanner final : public Planner {
 public:
  // Throws std::invalid_argument on bad options.
  explicit CeresHorizonPlanner(const CeresHorizonOptions& options = {});
  ~CeresHorizonPlanner() override;
  const char* name() const override { return "ceres-horizon"; }
  Result begin(const InputParameter& input) override;
  Result begin(const InputParameter& input, BoundsSource& bounds) override;
  // out->iterations: Ceres's iterations this cycle (0 while landing).
  Result step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) override;

  long solves() const { return solves_; }        // since begin()
  long fallbacks() const { return fallbacks_; }  // cycles that took safe-brake's jerk instead
  long iterations() const { return iterations_; }

 private:
  struct Problem;
  void predict();  // the warm start shifted, rolled out, its limits read

  CeresHorizonOptions options_;
  SafeBrakePlanner safe_brake_;
  std::unique_ptr<Problem> problem_;
  long solves_ = 0, fallbacks_ = 0, iterations_ = 0;
};

}  // namespace twin::planner
