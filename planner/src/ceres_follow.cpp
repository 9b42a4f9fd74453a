#include "twin/planner/ceres_follow.hpp"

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

constexpr int kPerStep = 6;  // tracking (position, velocity, acceleration), jerk, acceleration, levelling out
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Velocity and acceleration errors are weighed as the position error they make
// in a quarter of the horizon (a horizon that tracks positions alone arrives fast
// and overshoots); the last step's four times, to stand for what lies beyond.
constexpr double kTau = 0.25, kTerminal = 4;
double hinge(double x) { return x > 0 ? x : 0; }

// One axis's horizon: its residuals, their Jacobian over its `n` jerks, and the
// jerks (the parameter block) with their warm start.
struct AxisCost final : public ceres::CostFunction {
  AxisCost(const CeresFollowOptions& o, double cycle) : options(o), horizon(o.horizon, o.hold), u(o.horizon, 0.0) {
    horizon.set_cycle(cycle);
    set_num_residuals(kPerStep * horizon.steps + 1);
    mutable_parameter_block_sizes()->push_back(horizon.n);
  }

  // Braking from the horizon's end past where the target will be once it is
  // over, in the direction the axis moves, in cycles of travel at the limit.
  double terminal(double q, double v, double a) const {
    double duration = 0;
    const double stop = stop_ahead({q, v, a, 0}, l, &duration);
    const double then = aim.q + aim.v * ((horizon.steps - 1) * horizon.dt + duration);
    return (v + a * std::abs(a) / (2 * l.j) >= 0 ? stop - then : then - stop) / travel();
  }
  double travel() const { return l.v * horizon.dt; }

  bool Evaluate(double const* const* parameters, double* r, double** jacobians) const override {
    const double* jerks = parameters[0];
    const int n = horizon.n, steps = horizon.steps;
    horizon.roll_out({x0.q, x0.v, x0.a}, jerks);
    const std::vector<double>&q = horizon.q, &v = horizon.v, &a = horizon.a;
    const double m = 1 - options.constraint_margin, w = options.penalty_weight, wj = std::sqrt(options.jerk_weight);
    const double e = travel(), dt = horizon.dt;
    double* jac = jacobians ? jacobians[0] : nullptr;
    if (jac) std::fill(jac, jac + num_residuals() * n, 0.0);
    for (int k = 0; k < steps; ++k) {
      double* rk = r + kPerStep * k;
      const int row = kPerStep * k;
      // The target of the next command is the first step's; it moves on at its speed.
      const double at = k + 1 == steps ? kTerminal : 1, tau = kTau * steps * dt;
      rk[0] = at * (q[k] - (aim.q + aim.v * k * dt)) / e;
      horizon.chain(jac, row, k, at / e, 0, 0);
      rk[4] = at * tau * (v[k] - aim.v) / e;
      horizon.chain(jac, row + 4, k, 0, at * tau / e, 0);
      rk[5] = at * tau * tau * a[k] / e;
      horizon.chain(jac, row + 5, k, 0, 0, at * tau * tau / e);
      rk[1] = wj * jerks[k / horizon.hold] / l.j;
      if (jac) jac[(row + 1) * n + k / horizon.hold] = wj / l.j;
      const double over = a[k] - m * l.a_pos, under = -a[k] - m * l.a_neg;
      rk[2] = w * (hinge(over) / l.a_pos + hinge(under) / l.a_neg);
      horizon.chain(jac, row + 2, k, 0, 0, w * ((over > 0 ? 1 / l.a_pos : 0) - (under > 0 ? 1 / l.a_neg : 0)));
      // The velocity once the acceleration is ramped out at full jerk, either way.
      const double ramp = a[k] * a[k] / (2 * l.j);
      const double up = v[k] + (a[k] > 0 ? ramp : 0) - m * l.v, down = -v[k] + (a[k] < 0 ? ramp : 0) - m * l.v;
      rk[3] = w * (hinge(up) + hinge(down)) / l.v;
      const double slope_a = (up > 0 && a[k] > 0 ? a[k] / l.j : 0) + (down > 0 && a[k] < 0 ? a[k] / l.j : 0);
      if (up > 0 || down > 0) horizon.chain(jac, row + 3, k, 0, w * ((up > 0) - (down > 0)) / l.v, w * slope_a / l.v);
    }
    const int last = steps - 1, row = kPerStep * steps;
    const double g = terminal(q[last], v[last], a[last]);
    r[row] = w * hinge(g);
    if (jac && g > 0) {
      // The stop moves with q one for one; its slopes in v and a by differences.
      const double hv = 1e-6 * l.v + 1e-9, ha = 1e-6 * l.a_pos + 1e-9;
      const double gq = (terminal(q[last] + 1e-6 * e, v[last], a[last]) - g) / (1e-6 * e);
      const double gv = (terminal(q[last], v[last] + hv, a[last]) - g) / hv;
      const double ga = (terminal(q[last], v[last], a[last] + ha) - g) / ha;
      horizon.chain(jac, row, last, w * gq, w * gv, w * ga);
    }
    return true;
  }

  const CeresFollowOptions& options;
  detail::JerkHorizon horizon;
  std::vector<double> u;  // the parameter block: the axis's jerks over the horizon
  detail::JerkState x0{0, 0, 0};
  TargetFollower::Aim aim;
  AxisPlanLimits l{1, 1, 1, 1};
  bool solving = false;  // this cycle
};

}  // namespace

bool CeresFollowOptions::IsValid(std::string* why) const {
  std::string inner;
  const char* problem = HorizonOptions::problem();
  if (!problem && (hold < 1 || hold > 16)) problem = "hold: expected 1..16";
  if (!problem && !follow.IsValid(&inner)) problem = "follow: ";
  if (problem && why) *why = std::string(problem) + inner;
  return problem == nullptr;
}

struct CeresFollowPlanner::Problem {
  std::array<std::unique_ptr<AxisCost>, kAxes> axes;  // the moving ones
  std::unique_ptr<ceres::Problem> problem;
  ceres::Solver::Options solver;
  ceres::Solver::Summary summary;
};

CeresFollowPlanner::CeresFollowPlanner(const CeresFollowOptions& options)
    : options_(options), follow_(options.follow), problem_(std::make_unique<Problem>()) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ceres-horizon planner: " + why);
  problem_->solver = detail::horizon_solver(options_.max_iterations);
}

CeresFollowPlanner::~CeresFollowPlanner() = default;

Result CeresFollowPlanner::begin_problem(const InputParameter& input) {
  Problem& p = *problem_;
  ceres::Problem::Options o;
  o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // p.axes own them
  p.problem = std::make_unique<ceres::Problem>(o);
  for (int i = 0; i < kAxes; ++i) {
    p.axes[i].reset();
    if (!input.active[i]) continue;
    p.axes[i] = std::make_unique<AxisCost>(options_, input.cycle);
    AxisCost& c = *p.axes[i];
    p.problem->AddResidualBlock(&c, nullptr, c.u.data());
    // Ceres allocates a block's bounds on first use: here, not on the 4 ms path.
    for (int k = 0; k < c.horizon.n; ++k) {
      p.problem->SetParameterLowerBound(c.u.data(), k, -1);
      p.problem->SetParameterUpperBound(c.u.data(), k, 1);
    }
  }
  solves_ = fallbacks_ = iterations_ = 0;
  return Result::kWorking;
}

Result CeresFollowPlanner::begin(const InputParameter& input) {
  const Result r = follow_.begin(input);
  return r != Result::kWorking ? r : begin_problem(input);
}

Result CeresFollowPlanner::begin(const InputParameter& input, BoundsSource& bounds) {
  const Result r = follow_.begin(input, bounds);
  return r != Result::kWorking ? r : begin_problem(input);
}

Result CeresFollowPlanner::step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) {
  if (!problem_->problem) return Result::kInvalidInput;
  if (const Result r = follow_.prepare(input, bounds); r != Result::kWorking) return r;
  Problem& p = *problem_;
  const double m = 1 - options_.constraint_margin;
  bool any = false;
  for (int i = 0; i < kAxes; ++i) {
    if (!p.axes[i]) continue;
    AxisCost& c = *p.axes[i];
    c.solving = !follow_.settling(i);
    if (!c.solving) {
      std::fill(c.u.begin(), c.u.end(), 0.0);  // a target that moves again starts from rest
      p.problem->SetParameterBlockConstant(c.u.data());
      continue;
    }
    const AxisState& x = input.current[i];
    c.x0 = {x.q, x.v, x.a};
    c.aim = follow_.aim(i);
    c.l = follow_.limits(i);
    for (int k = 0; k < c.horizon.n; ++k) {
      p.problem->SetParameterLowerBound(c.u.data(), k, -m * c.l.j);
      p.problem->SetParameterUpperBound(c.u.data(), k, m * c.l.j);
      c.u[k] = std::clamp(c.u[k], -m * c.l.j, m * c.l.j);
    }
    p.problem->SetParameterBlockVariable(c.u.data());
    any = true;
  }
  int iterations = 0;
  bool solved = false;
  if (any) {
    ceres::Solve(p.solver, p.problem.get(), &p.summary);
    ++solves_;
    iterations = p.summary.num_successful_steps + p.summary.num_unsuccessful_steps;
    iterations_ += iterations;
    solved = p.summary.termination_type != ceres::FAILURE && p.summary.IsSolutionUsable();
  }
  JointVector proposed;
  proposed.fill(kNaN);
  for (int i = 0; i < kAxes; ++i)
    if (solved && p.axes[i] && p.axes[i]->solving) proposed[i] = p.axes[i]->u[0];
  int refused = 0;
  const Result r = follow_.apply(input, &proposed, out, &refused);
  if (refused > 0) ++fallbacks_;
  // The warm start: the solution a cycle on; with jerks held for several cycles,
  // the last solution as it is (a cycle into its first jerk).
  for (int i = 0; i < kAxes; ++i)
    if (p.axes[i] && p.axes[i]->solving && options_.hold == 1) detail::shift_warm_start(&p.axes[i]->u);
  out->iterations = iterations;
  out->fell_back = refused > 0;
  out->cost = solved ? p.summary.final_cost : 0;
  return r;
}

}  // namespace twin::planner
