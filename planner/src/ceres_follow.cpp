#include "twin/planner/ceres_follow.hpp"

#include <ceres/tiny_solver.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "constant_jerk.hpp"

namespace twin::planner {
namespace {

constexpr int kBlocks = CeresFollowOptions::kBlocks;
constexpr int kSteps = kBlocks * CeresFollowOptions::kMaxHold;  // the longest horizon, in cycles
// Per cycle: tracking, acceleration, velocity; per jerk: smoothness, its bound;
// at the end: velocity and acceleration errors, braking.
constexpr int kRows = 3 * kSteps + 2 * kBlocks + 3;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The end's velocity and acceleration errors weigh as the position error they
// make in a quarter of the horizon.
constexpr double kTau = 0.25;

double hinge(double x) { return x > 0 ? x : 0; }

using Steps = Eigen::Matrix<double, kSteps, 1>;
using Slopes = Eigen::Matrix<double, kSteps, kBlocks>;

// d(state after cycle k) / d(jerk b), for a jerk of 1 (SI) held over block b.
// Every state is linear in the jerks; these do not change while the cycle does not.
struct Horizon {
  Slopes q = Slopes::Zero(), v = Slopes::Zero(), a = Slopes::Zero();
  int steps = 0, hold = 0;
  double dt = 0;
  void set(int blocks_held, double cycle) {
    hold = blocks_held, steps = kBlocks * hold, dt = cycle;
    for (int b = 0; b < kBlocks; ++b) {
      detail::JerkState x{0, 0, 0};
      for (int k = 0; k < steps; ++k) {
        x = detail::advance(x, k / hold == b ? 1.0 : 0.0, dt);
        q(k, b) = x.q, v(k, b) = x.v, a(k, b) = x.a;
      }
    }
  }
};

// One axis's problem for TinySolver: the parameters are its jerks over J (the
// bound is then 1 on each), the residuals and their Jacobian written out
// (column-major, as TinySolver takes it).
struct AxisCost {
  using Scalar = double;
  enum { NUM_RESIDUALS = kRows, NUM_PARAMETERS = kBlocks };

  bool operator()(const double* parameters, double* residuals, double* jacobian) const {
    const Eigen::Map<const Eigen::Matrix<double, kBlocks, 1>> p(parameters);
    Eigen::Map<Eigen::Matrix<double, kRows, 1>> r(residuals);
    const int steps = h->steps, last = steps - 1;
    const Steps q = q_free + l.j * (h->q * p), v = v_free + l.j * (h->v * p), a = a_free + l.j * (h->a * p);
    const double e = scale(), m = 1 - o->constraint_margin, w = o->penalty_weight;
    const double smooth = std::sqrt(o->jerk_weight * h->hold);
    r.setZero();
    Eigen::Map<Eigen::Matrix<double, kRows, kBlocks>> jac(jacobian, kRows, kBlocks);
    if (jacobian) jac.setZero();
    for (int k = 0; k < steps; ++k) {
      r(k) = (q(k) - ref(k)) / e;
      const int ra = kSteps + k, rv = 2 * kSteps + k;
      const double over = a(k) - m * l.a_pos, under = -a(k) - m * l.a_neg;
      r(ra) = w * (hinge(over) / l.a_pos + hinge(under) / l.a_neg);
      // The velocity once the acceleration is ramped out at full jerk, either way.
      const double ramp = a(k) * a(k) / (2 * l.j);
      const double up = v(k) + (a(k) > 0 ? ramp : 0) - m * l.v, down = -v(k) + (a(k) < 0 ? ramp : 0) - m * l.v;
      r(rv) = w * (hinge(up) + hinge(down)) / l.v;
      if (!jacobian) continue;
      jac.row(k) = l.j / e * h->q.row(k);
      const double da = (over > 0 ? 1 / l.a_pos : 0) - (under > 0 ? 1 / l.a_neg : 0);
      if (da != 0) jac.row(ra) = w * l.j * da * h->a.row(k);
      const double dv = (up > 0) - (down > 0);
      const bool ramped = (up > 0 && a(k) > 0) || (down > 0 && a(k) < 0);
      if (dv != 0) jac.row(rv) = w * l.j / l.v * (dv * h->v.row(k) + (ramped ? a(k) / l.j : 0) * h->a.row(k));
    }
    for (int b = 0; b < kBlocks; ++b) {
      const int rs = 3 * kSteps + b, rb = rs + kBlocks;
      r(rs) = smooth * p(b);
      r(rb) = w * hinge(std::abs(p(b)) - m);
      if (!jacobian) continue;
      jac(rs, b) = smooth;
      if (r(rb) > 0) jac(rb, b) = w * (p(b) > 0 ? 1 : -1);
    }
    const int end = 3 * kSteps + 2 * kBlocks;
    const double tau = kTau * steps * h->dt;
    r(end) = tau * (v(last) - aim.v) / e;
    r(end + 1) = tau * tau * a(last) / e;
    const double g = terminal(q(last), v(last), a(last));
    r(end + 2) = w * hinge(g);
    if (!jacobian) return true;
    jac.row(end) = tau * l.j / e * h->v.row(last);
    jac.row(end + 1) = tau * tau * l.j / e * h->a.row(last);
    if (g > 0) {
      // The stop moves with q one for one; its slopes in v and a by differences.
      const double hv = 1e-6 * l.v, ha = 1e-6 * l.a_pos;
      const double gv = (terminal(q(last), v(last) + hv, a(last)) - g) / hv;
      const double ga = (terminal(q(last), v(last), a(last) + ha) - g) / ha;
      jac.row(end + 2) = w * l.j * (h->q.row(last) / e + gv * h->v.row(last) + ga * h->a.row(last));
    }
    return true;
  }

  // How far braking from the horizon's end stops past where the target will be
  // by then, in the direction the axis moves, in cycles of travel at the limit.
  double terminal(double q, double v, double a) const {
    double duration = 0;
    const double stop = stop_ahead({q, v, a, 0}, l, &duration);
    const double then = ref(h->steps - 1) + aim.v * duration;
    return (v + a * std::abs(a) / (2 * l.j) >= 0 ? stop - then : then - stop) / scale();
  }

  // Lengths in the residuals are over how far the axis goes in a quarter of the
  // horizon at full speed: an error while catching up is then of order 1, and
  // penalties of order penalty_weight dominate it without making the problem stiff.
  double scale() const { return l.v * kTau * h->steps * h->dt; }

  const CeresFollowOptions* o = nullptr;
  const Horizon* h = nullptr;
  Steps q_free = Steps::Zero(), v_free = Steps::Zero(), a_free = Steps::Zero(), ref = Steps::Zero();
  AxisPlanLimits l{1, 1, 1, 1};
  TargetFollower::Aim aim;
};

using Solver = ceres::TinySolver<AxisCost>;

}  // namespace

struct CeresFollowPlanner::Axes {
  Horizon horizon;
  std::array<AxisCost, kAxes> cost;
  std::array<Solver, kAxes> solver;
  std::array<Solver::Parameters, kAxes> jerks;  // over J: the warm start
  std::array<bool, kAxes> latched{};            // to follow, on a target at rest
  JointVector rest{};                           // where its target came to rest
};

bool CeresFollowOptions::IsValid(std::string* why) const {
  std::string inner;
  const char* problem = HorizonOptions::problem();
  if (!problem && horizon != kBlocks) problem = "horizon: expected 12 (fixed-size, so that a solve allocates nothing)";
  if (!problem && (hold < 1 || hold > kMaxHold)) problem = "hold: expected 1..8";
  if (!problem && !(release >= 0 && std::isfinite(release))) problem = "release: expected >= 0";
  if (!problem && !follow.IsValid(&inner)) problem = "follow: ";
  if (problem && why) *why = std::string(problem) + inner;
  return problem == nullptr;
}

CeresFollowPlanner::CeresFollowPlanner(const CeresFollowOptions& options)
    : options_(options), follow_(options.follow), axes_(std::make_unique<Axes>()) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("ceres-horizon planner: " + why);
  for (int i = 0; i < kAxes; ++i) {
    axes_->cost[i].o = &options_;
    axes_->cost[i].h = &axes_->horizon;
    Solver::Options& s = axes_->solver[i].options;
    s.max_num_iterations = options_.max_iterations + 1;  // its count includes the first evaluation
    s.function_tolerance = 1e-12;
    s.parameter_tolerance = 1e-10;
    s.gradient_tolerance = 1e-12;
  }
}

CeresFollowPlanner::~CeresFollowPlanner() = default;

Result CeresFollowPlanner::reset(const InputParameter& input) {
  axes_->horizon.set(options_.hold, input.cycle);
  for (auto& p : axes_->jerks) p.setZero();
  axes_->latched.fill(true);
  axes_->rest = input.target;
  solves_ = fallbacks_ = iterations_ = 0;
  return Result::kWorking;
}

Result CeresFollowPlanner::begin(const InputParameter& input) {
  const Result r = follow_.begin(input);
  return r != Result::kWorking ? r : reset(input);
}

Result CeresFollowPlanner::begin(const InputParameter& input, BoundsSource& bounds) {
  const Result r = follow_.begin(input, bounds);
  return r != Result::kWorking ? r : reset(input);
}

Result CeresFollowPlanner::step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) {
  if (const Result r = follow_.prepare(input, bounds); r != Result::kWorking) return r;
  Axes& s = *axes_;
  const FollowerOptions& f = options_.follow;
  JointVector proposed;
  proposed.fill(kNaN);
  int iterations = 0, failed = 0;
  for (int i = 0; i < kAxes; ++i) {
    if (!follow_.moving(i)) continue;
    const TargetFollower::Aim& aim = follow_.aim(i);
    if (aim.v == 0) s.latched[i] = true, s.rest[i] = aim.q;
    else if (s.latched[i] && std::abs(aim.q - s.rest[i]) > options_.release) s.latched[i] = false;
    if (s.latched[i]) {
      s.jerks[i].setZero();  // a target that moves again starts from rest
      continue;
    }
    AxisCost& c = s.cost[i];
    const AxisState& x = input.current[i];
    c.l = follow_.limits(i);
    c.aim = aim;
    const double dt = s.horizon.dt;
    for (int k = 0; k < s.horizon.steps; ++k) {
      const double t = (k + 1) * dt;
      c.q_free(k) = x.q + x.v * t + x.a * t * t / 2;
      c.v_free(k) = x.v + x.a * t;
      c.a_free(k) = x.a;
      // input.target is the first command's; it moves on at its speed, not past the software limits.
      c.ref(k) = std::clamp(aim.q + aim.v * k * dt, f.lower[i] + f.clearance, f.upper[i] - f.clearance);
    }
    const Solver::Summary& summary = s.solver[i].Solve(c, &s.jerks[i]);
    ++solves_;
    iterations += summary.iterations;
    if (!s.jerks[i].allFinite()) {
      s.jerks[i].setZero();
      ++failed;
      continue;
    }
    proposed[i] = s.jerks[i](0) * c.l.j;
  }
  iterations_ += iterations;
  int refused = 0;
  const Result r = follow_.apply(input, &proposed, out, &refused);
  const bool fell_back = refused + failed > 0;
  fallbacks_ += fell_back;
  out->iterations = iterations;
  out->fell_back = fell_back;
  out->cost = 0;
  return r;
}

}  // namespace twin::planner
