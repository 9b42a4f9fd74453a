#include "twin/planner/ceres_horizon.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "jerk_horizon.hpp"

namespace twin::planner {
namespace {

constexpr int kPerStep = 6;  // progress, jerk, acceleration, levelling out, v >= 0, braking

double hinge(double x) { return x > 0 ? x : 0; }

}  // namespace

const char* HorizonOptions::problem() const {
  // No iteration at all would propose the warm start again and again: at rest,
  // a jerk of 0 is viable for ever.
  return horizon < 1 || horizon > 200                                 ? "horizon: expected 1..200"
         : !(jerk_weight >= 0 && std::isfinite(jerk_weight))          ? "jerk_weight: expected >= 0"
         : max_iterations < 1                                         ? "max_iterations: expected >= 1"
         : !(constraint_margin >= 0 && constraint_margin < 0.5)       ? "constraint_margin: expected 0..0.5"
         : !(penalty_weight >= 0 && std::isfinite(penalty_weight))    ? "penalty_weight: expected >= 0"
                                                                      : nullptr;
}

bool CeresHorizonOptions::IsValid(std::string* why) const {
  std::string sb;
  const char* problem = HorizonOptions::problem();
  if (!problem) {
    problem = !(braking_margin >= 0 && braking_margin <= 10) ? "braking_margin: expected 0..10"
              : !safe_brake.IsValid(&sb)                      ? "safe_brake: "
                                                              : nullptr;
  }
  if (problem && why) *why = std::string(problem) + sb;
  return problem == nullptr;
}

// The horizon's state and the one cost function over all its jerks (jerk_horizon.hpp).
struct CeresHorizonPlanner::Problem final : public ceres::CostFunction {
  Problem(const CeresHorizonOptions& o, const SafeBrakePlanner& sb)
      : n(o.horizon), options(o), safe_brake(sb), u(n, 0.0), horizon(n), v_lim(n), a_pos(n), a_neg(n), j_lim(n),
        j_level(n), s(horizon.q), v(horizon.v), a(horizon.a), problem(ProblemOptions()) {
    set_num_residuals(kPerStep * n);
    mutable_parameter_block_sizes()->push_back(n);
    problem.AddResidualBlock(this, nullptr, u.data());
    // Ceres allocates a block's bounds on first use: here, not on the 4 ms path.
    for (int k = 0; k < n; ++k) {
      problem.SetParameterLowerBound(u.data(), k, -1);
      problem.SetParameterUpperBound(u.data(), k, 1);
    }
    solver = detail::horizon_solver(o.max_iterations);
  }
  static ceres::Problem::Options ProblemOptions() {
    ceres::Problem::Options p;
    p.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // it is this object
    return p;
  }

  void set_cycle(double t) { horizon.set_cycle(t), dt = t; }

  // From the path state, under jerks u: the states after each cycle.
  void roll_out(const double* jerks) const { horizon.roll_out({x0.s, x0.v, x0.a}, jerks); }

  // Braking's overshoot past "a cycle's travel before the target" (1 +
  // braking_margin cycles, at the speed it has: a margin that vanishes at rest
  // cannot hold the motion short of the target), in cycles of travel at the limit.
  double terminal(int k, double s_n, double v_n, double a_n) const {
    const double cycle_travel = v_lim[k] * dt;
    return (safe_brake.stop_position(s_n, v_n, a_n) - (1.0 - (1 + options.braking_margin) * v_n * dt)) / cycle_travel;
  }

  bool Evaluate(double const* const* parameters, double* r, double** jacobians) const override {
    const double* jerks = parameters[0];
    roll_out(jerks);
    const double m = 1 - options.constraint_margin, w = options.penalty_weight, wj = std::sqrt(options.jerk_weight);
    double* jac = jacobians ? jacobians[0] : nullptr;
    if (jac) std::fill(jac, jac + num_residuals() * n, 0.0);
    // Row `row` gets d/du_i of (cs s_k + cv v_k + ca a_k) for i <= k.
    const auto chain = [&](int row, int k, double cs, double cv, double ca) { horizon.chain(jac, row, k, cs, cv, ca); };
    for (int k = 0; k < n; ++k) {
      double* rk = r + kPerStep * k;
      const int row = kPerStep * k;
      // Towards the limit the penalty starts at: the two never pull against each other.
      rk[0] = (v[k] - m * v_lim[k]) / v_lim[k];
      chain(row, k, 0, 1 / v_lim[k], 0);
      rk[1] = wj * jerks[k] / j_lim[k];
      if (jac) jac[(row + 1) * n + k] = wj / j_lim[k];
      const double over = a[k] - m * a_pos[k], under = -a[k] - m * a_neg[k];
      rk[2] = w * (hinge(over) / a_pos[k] + hinge(under) / a_neg[k]);
      chain(row + 2, k, 0, 0, w * ((over > 0 ? 1 / a_pos[k] : 0) - (under > 0 ? 1 / a_neg[k] : 0)));
      const double rise = a[k] > 0 ? a[k] * a[k] / (2 * j_level[k]) : 0;
      const double level = v[k] + rise - m * v_lim[k];
      rk[3] = w * hinge(level) / v_lim[k];
      if (level > 0) chain(row + 3, k, 0, w / v_lim[k], w * (a[k] > 0 ? a[k] / j_level[k] : 0) / v_lim[k]);
      rk[4] = w * hinge(-v[k]) / v_lim[k];
      if (v[k] < 0) chain(row + 4, k, 0, -w / v_lim[k], 0);
      // Braking stays available after every step, not only at the end: a
      // penalty met at the end alone may still be broken on the way, by as much
      // as it lets the horizon cheat the limits.
      const double g = terminal(k, s[k], v[k], a[k]);
      rk[5] = w * hinge(g);
      if (jac && g > 0) {
        // The stop moves with s one for one (the limits' steps between samples
        // aside); its slopes in v and a by differences.
        const double hv = 1e-6 * v_lim[k] + 1e-9, ha = 1e-6 * a_pos[k] + 1e-9;
        const double gv = (terminal(k, s[k], v[k] + hv, a[k]) - g) / hv;
        const double ga = (terminal(k, s[k], v[k], a[k] + ha) - g) / ha;
        chain(row + 5, k, w / (v_lim[k] * dt), w * gv, w * ga);
      }
    }
    return true;
  }

  const int n;
  const CeresHorizonOptions& options;
  const SafeBrakePlanner& safe_brake;
  double dt = 0.004;
  SafeBrakePlanner::PathPoint x0{0, 0, 0};
  std::vector<double> u;  // the parameter block: the horizon's jerks
  detail::JerkHorizon horizon;
  std::vector<double> v_lim, a_pos, a_neg, j_lim, j_level;  // along the predicted horizon
  std::vector<double>&s, &v, &a;  // the horizon's last roll-out
  ceres::Problem problem;
  ceres::Solver::Options solver;
  ceres::Solver::Summary summary;
};

CeresHorizonPlanner::CeresHorizonPlanner(const CeresHorizonOptions& options)
    : options_(options), safe_brake_(options.safe_brake) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ceres-horizon planner: " + why);
  problem_ = std::make_unique<Problem>(options_, safe_brake_);
}

CeresHorizonPlanner::~CeresHorizonPlanner() = default;

Result CeresHorizonPlanner::begin(const InputParameter& input) {
  const Result r = safe_brake_.begin(input);
  problem_->set_cycle(input.cycle);
  std::fill(problem_->u.begin(), problem_->u.end(), 0.0);
  solves_ = fallbacks_ = iterations_ = 0;
  return r;
}

Result CeresHorizonPlanner::begin(const InputParameter& input, BoundsSource& bounds) {
  const Result r = begin(input);
  if (r != Result::kWorking) return r;
  return safe_brake_.begin(input, bounds);
}

void CeresHorizonPlanner::predict() {
  Problem& p = *problem_;
  p.x0 = safe_brake_.path_state();
  p.roll_out(p.u.data());
  const double m = 1 - options_.constraint_margin;
  double s = p.x0.s, v = p.x0.v;
  for (int k = 0; k < p.n; ++k) {
    // Jerk at the larger speed of the cycle, the rest at its end.
    const SafeBrakePlanner::PathLimits at_end = safe_brake_.at(p.s[k], std::max(0.0, p.v[k]));
    const double peak = std::max({0.0, v, p.v[k]}) + 0.5 * std::abs(p.a[k]) * p.dt;
    // The first step's as safe-brake bounds it (its test is the one that counts).
    const double j = k == 0 ? safe_brake_.jerk_bound()
                            : std::min(safe_brake_.at(s, peak).j, safe_brake_.at(p.s[k], peak).j);
    p.v_lim[k] = at_end.v, p.a_pos[k] = at_end.a_pos, p.a_neg[k] = at_end.a_neg, p.j_lim[k] = j;
    p.j_level[k] = safe_brake_.levelling_jerk(p.s[k], at_end.v);
    p.problem.SetParameterLowerBound(p.u.data(), k, -m * j);
    p.problem.SetParameterUpperBound(p.u.data(), k, m * j);
    p.u[k] = std::clamp(p.u[k], -m * j, m * j);
    s = p.s[k], v = p.v[k];
  }
}

Result CeresHorizonPlanner::step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) {
  if (!safe_brake_.limits_read() || safe_brake_.landing()) {
    const Result r = safe_brake_.step(input, bounds, out);
    out->iterations = 0;
    out->fell_back = false;
    return r;
  }
  Problem& p = *problem_;
  predict();
  ceres::Solve(p.solver, &p.problem, &p.summary);
  ++solves_;
  const int iterations = p.summary.num_successful_steps + p.summary.num_unsuccessful_steps;
  iterations_ += iterations;
  const bool solved = p.summary.termination_type != ceres::FAILURE && p.summary.IsSolutionUsable();
  const double proposal = solved ? p.u[0] : std::numeric_limits<double>::quiet_NaN();
  bool taken = false;
  const Result r = safe_brake_.step(input, bounds, proposal, out, &taken);
  if (!taken) ++fallbacks_;
  // The warm start: the solution a cycle on.
  detail::shift_warm_start(&p.u);
  out->iterations = iterations;
  out->fell_back = !taken;
  out->cost = solved ? p.summary.final_cost : 0;
  return r;
}

}  // namespace twin::planner
