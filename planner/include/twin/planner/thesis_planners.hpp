// The thesis's two trajectory planners (section 4-2, eq. 4-3, and section 4-3,
// eq. 4-7), built on Ceres Solver 2.1 as faithfully as a least-squares solver
// allows. They are baselines: the thesis reports that both fail on many motions
// (infeasibility, position offsets), and these reproduce that; they are not fixed.
//
// Each active axis is planned on its own (the thesis planned single joints). A
// motion towards - is mirrored into the direction of motion first: with
// s = sign(target - start) (0 counts as +), the state, the bounds, start and
// target are multiplied by s, the problem below is solved, and the snap is
// multiplied by s again. So "0 <= v <= v_adm_max" (4-3f) means "never move
// against the direction of motion" for either direction, as the thesis meant.
//
// Per axis and cycle, in the mirrored frame, with x = [theta v a j], u = snap:
//   state bounds (4-5): lower = [theta_start, 0, 0.8 a_bar, 0.9 j_bar],
//                       upper = [theta_ref, v_bar, a_bar, j_bar].
//     Bounds are signed predicted samples: where a_bar (j_bar, v_bar) is
//     negative, 0.8 a_bar is above a_bar, so each interval is [min, max] of its
//     two ends (e.g. braking: a in [a_bar, 0.8 a_bar]).
//   input bounds (4-6): |u| <= |j_bar(k+1) - j_bar(k)| / dt. j_bar(k) is the jerk
//     bound received the cycle before (the current jerk at the first cycle). The
//     absolute value keeps the interval non-empty when the jerk bound falls; when
//     it does not change the interval collapses to u = 0. That is the thesis
//     (figure 4-7's infeasibility comes from it) and is kept.
//   references: theta_ref = target; v_ref = max_velocity until k_change, 0 after.
//   k_change (4-4): the first cycle at which, over the last 5 received bounds,
//     v_bar fell by more than k_change_velocity AND a_bar by more than
//     k_change_acceleration (then latched for the rest of the motion).
//
// How each piece of eq. 4-3 / 4-7 maps to Ceres (cost = 1/2 sum r^2):
//   (4-3b/4-7b) dynamics: eliminated; x(k+1..k+N) is computed from the state and
//     the inputs with integrate() (eq. 4-2), and its exact Jacobian d x / d u
//     from A^n B, inside one analytic ceres::CostFunction per axis.
//   (4-3d/4-7e) input bounds: parameter bounds on u
//     (Problem::SetParameterLowerBound/UpperBound). Ceres rejects a variable
//     block with lower == upper, so a collapsed interval makes u a constant
//     block (SetParameterBlockConstant) at its only admissible value.
//   (4-3e/4-7d) eps >= 0: a parameter lower bound of 0 on each eps.
//   (4-3f/4-3g) one-step hard velocity constraints: v(k+1) and the input-free
//     extrapolations A_2^(i-1) x(k+1), i = 2..n_steps, are affine in the single
//     u with positive slope, so each is an interval on u; their intersection
//     (widened by velocity_tolerance against rounding) is intersected with the
//     input bounds and set as the bounds on u. An empty intersection returns
//     Result::kInfeasible: that is how the thesis's one-step runs failed.
//   (4-7f) horizon hard velocity constraints (not boxes: v(k+i) depends on
//     u(1..i)): a stiff penalty sqrt(2 hard_penalty) * (distance of v outside
//     [0, v_adm_max]) per horizon step, and after the solve a check on the whole
//     predicted horizon: a violation beyond velocity_tolerance returns
//     Result::kInfeasible.
//   Q1, Q2 terms: residuals sqrt(2 Q1)(theta - theta_ref), sqrt(2 Q2)(v - v_ref),
//     so the Ceres cost equals the thesis's objective (no factor 1/2).
//   (4-3c/4-7c) soft state constraints with one eps per step (the thesis uses a
//     single eps for theta, v, a and j alike): per component one residual
//     sqrt(2 soft_penalty) * max(0, x - (x_upper + eps), (x_lower - eps) - x).
//     This quadratic penalty on the part of a violation that eps does not cover
//     is not exact, but its error is bounded: at a solution, stationarity of
//     S eps + soft_penalty sum_c (uncovered_c)^2 in eps (eps >= 0) gives
//     sum_c uncovered_c <= S / (2 soft_penalty) (5e-7 with the defaults).
//   S eps (linear): the residual sqrt(2 S eps) on eps >= 0, so 1/2 r^2 = S eps
//     exactly. It is 0 at eps = 0, so the Gauss-Newton model never asks for a
//     negative eps (a residual that is not 0 there, e.g. sqrt(2 S (eps + d)),
//     does, and Ceres, which rates a step by the model before projecting it on
//     the bounds, then rejects every step). Its Jacobian S / r is infinite at
//     eps = 0 and is reported as 0 there; one iteration later it is exact.
//   S_u [u_k - u_{k-1}]: DEVIATION. Linear, this term rewards the smallest
//     admissible snap whatever the motion (it is unbounded below but for the
//     input box); we use the squared rate sqrt(2 S_u)(u_k - u_{k-1}), the
//     smoothing the term is evidently meant for. Over the horizon it is the
//     successive difference u(i) - u(i-1), u(0) being the snap applied last.
//
// The horizon problem (4-7) holds the bounds of the next cycle (and the input
// bounds, and v_ref) constant over all `horizon` steps, as the thesis did, and
// applies only the first input (receding horizon). Its (4-3g)-style
// extrapolation is not used, as in the thesis.
//
// Ceres's minimiser is Levenberg-Marquardt with DENSE_QR, warm-started from the
// previous solution (shifted by one cycle), with inner iterations (eps, then u):
// Ceres computes the LM step without the bounds and projects it, so with u on
// its bound and the step leaning out of it the projected step vanishes and eps
// is never raised; a coordinate-descent pass on eps alone fixes that. A solve
// that ends at max_iterations without converging is accepted (its point
// satisfies every box; diagnostics().axis[i].converged says so), a solver
// failure returns kInfeasible. On the test profile the one-step problem
// converges in all but ~1 of 300 cycles; the horizon problem stops at
// max_iterations in about a third of them, where the S / (2 soft_penalty)
// bound above does not hold (observed up to 1.4e-4).
//
// Real time: begin() builds one ceres::Problem per axis (parameter blocks, one
// cost function the Problem does not own); step() only updates data and bounds.
// ceres::Solve itself allocates on every call (it builds a reduced program, an
// evaluator and a linear solver each time): step() is allocation-free except
// for what ceres::Solve allocates internally. Nothing here throws from step(); if
// Ceres throws (std::bad_alloc) step() returns kInfeasible.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "twin/planner/planner.hpp"

namespace twin::planner {

struct ThesisOptions {
  // Weights of eq. 4-3a / 4-7a. The thesis gives no numbers but sweeps Q2 over
  // 1..1e4. Q1 = 1 and Q2 = 100 (the middle of that sweep) make velocity
  // tracking the driver of the snap: over one 4 ms step position moves by
  // u dt^4/24 (1e-11 u) but velocity by u dt^3/6 (1e-8 u), so Q1 matters only
  // over a horizon.
  double q1 = 1.0;
  double q2 = 100.0;
  // S = 1e6: a slack of 1e-6 (rad, rad/s, ...) costs as much as a 0.1 rad/s
  // velocity error at Q2 = 100, so bounds are kept unless the problem cannot.
  double s = 1e6;
  // S_u (squared, see above). Q2's pull on u is 2 Q2 (v - v_ref) dt^3/6, about
  // 2e-6 per rad/s of velocity error, against S_u's 2 S_u (u - u_prev):
  // S_u = 1e-10 gives way by ~1e4 rad/s^4 per rad/s of error, more than the
  // input bounds ever allow, so the bounds and Q2 decide and S_u only
  // regularises the problem where it is flat in u (v near v_ref). At 1e-8 it
  // already held the snap 10 % below a feasible profile's edge.
  double s_u = 1e-10;
  // N_steps of (4-3g): the input-free velocity is checked 20 cycles (80 ms) ahead.
  int n_steps = 20;
  // N of eq. 4-7: 20 cycles = 80 ms, the same look-ahead as n_steps.
  int horizon = 20;
  // Ceres's max_num_iterations per axis and cycle.
  int max_iterations = 50;
  // k_change thresholds (4-4) over the last 5 samples. The thesis writes 0.5 m/s
  // and 10 m/s^2, but its joint units are deg: 0.5 deg/s and 10 deg/s^2, here
  // in rad. For the linear axis E1 the same numbers in mm: 0.5 mm/s, 10 mm/s^2.
  double k_change_velocity = 0.5 * 3.14159265358979323846 / 180.0;       // rad/s
  double k_change_acceleration = 10.0 * 3.14159265358979323846 / 180.0;  // rad/s^2
  double k_change_velocity_linear = 0.5e-3;                             // m/s
  double k_change_acceleration_linear = 10e-3;                          // m/s^2
  // Not in the thesis; what the least-squares form of it needs (see above).
  double soft_penalty = 1e12;  // uncovered soft violation <= s / (2 soft_penalty)
  double hard_penalty = 1e18;  // horizon (4-7f); stiff enough that a feasible
                               // solve ends well inside velocity_tolerance
  double velocity_tolerance = 1e-6;  // rad/s or m/s, hard velocity constraints

  bool IsValid(std::string* why) const;
};

// What the last step() decided per axis, in the axis's own (unmirrored) frame.
struct ThesisAxisDiagnostics {
  double snap = 0;                         // u applied
  double epsilon = 0;                      // slack of the first step
  double input_lower = 0, input_upper = 0;  // (4-6)
  // One-step: the interval on u that (4-3f/g) allow (may be empty: lower > upper).
  double velocity_lower = 0, velocity_upper = 0;
  double v_ref = 0;                 // signed reference velocity (4-3a)
  bool decelerating = false;        // k_change has passed
  double hard_violation = 0;        // horizon: largest velocity violation predicted
  int iterations = 0;
  bool converged = false;           // Ceres reported CONVERGENCE (not max_iterations)
  double cost = 0;                  // thesis objective (+ penalties) at the solution
};
struct ThesisDiagnostics {
  std::array<ThesisAxisDiagnostics, kAxes> axis{};
};

namespace detail {
class ThesisCore;
}

// Shared machinery of both planners; not meant to be used directly.
class ThesisPlannerBase : public Planner {
 public:
  ~ThesisPlannerBase() override;
  using Planner::begin;
  Result begin(const InputParameter& input) override;
  Result step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) override;
  const ThesisDiagnostics& diagnostics() const;
  const ThesisOptions& options() const;

 protected:
  // false: eq. 4-3 (one snap per axis); true: eq. 4-7 (`horizon` snaps per axis).
  ThesisPlannerBase(const ThesisOptions& options, bool receding_horizon);

 private:
  std::unique_ptr<detail::ThesisCore> core_;
};

// Eq. 4-3: one step, hard velocity constraints (4-3f/g) as an interval on u.
// Throws std::invalid_argument if the options are not valid.
class ThesisOneStepPlanner final : public ThesisPlannerBase {
 public:
  explicit ThesisOneStepPlanner(const ThesisOptions& options = {});
  const char* name() const override { return "thesis-one-step"; }
};

// Eq. 4-7: `horizon` steps, constant bounds, first input applied.
// Throws std::invalid_argument if the options are not valid.
class ThesisHorizonPlanner final : public ThesisPlannerBase {
 public:
  explicit ThesisHorizonPlanner(const ThesisOptions& options = {});
  const char* name() const override { return "thesis-horizon"; }
};

}  // namespace twin::planner
