// The thesis planners (eq. 4-3 and 4-7) on Ceres. The mapping of every
// constraint to Ceres is documented in the header; this file follows it.
#include "twin/planner/thesis_planners.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include <ceres/ceres.h>

namespace twin::planner {
namespace {

constexpr int kStateSize = 4;  // theta, v, a, j
// Below this a slack counts as 0 in the Jacobian of sqrt(2 S eps) (S / r grows
// without bound; its square must stay finite for the QR).
constexpr double kZeroSlack = 1e-100;
// k_change (4-4) compares the newest bounds with those 5 samples older.
constexpr int kKChangeWindow = 5;
constexpr double kInf = std::numeric_limits<double>::infinity();

double component(const AxisState& x, int c) {
  switch (c) {
    case 0: return x.q;
    case 1: return x.v;
    case 2: return x.a;
    default: return x.j;
  }
}

AxisState scaled(const AxisState& x, double s) { return {s * x.q, s * x.v, s * x.a, s * x.j}; }

bool finite(const AxisState& x) {
  return std::isfinite(x.q) && std::isfinite(x.v) && std::isfinite(x.a) && std::isfinite(x.j);
}

struct Interval {
  double lower = 0, upper = 0;
  bool empty() const { return !(lower <= upper); }  // NaN counts as empty
};

Interval ordered(double a, double b) { return {std::min(a, b), std::max(a, b)}; }

Interval intersect(const Interval& x, const Interval& y) {
  return {std::max(x.lower, y.lower), std::min(x.upper, y.upper)};
}

// Into the axis's frame from the mirrored one; an empty interval stays empty.
Interval unmirrored(const Interval& x, double s) { return s > 0 ? x : Interval{-x.upper, -x.lower}; }

// What one axis's problem sees in a cycle, mirrored into the direction of motion.
struct AxisData {
  AxisState x0;       // x(k)
  double u_prev = 0;  // u(k-1), the snap applied last
  double q_ref = 0, v_ref = 0, v_max = 0;
  std::array<Interval, kStateSize> soft{};  // (4-5): [x_lower, x_upper]
};

// Residual rows of one step of the horizon.
enum Row { kPositionRow = 0, kVelocityRow, kRateRow, kSlackRow, kSoftRow0, kHardRow = kSoftRow0 + kStateSize };

// Every term of eq. 4-3a / 4-7a and the penalties, for all steps of the horizon,
// as one analytic cost function of the blocks u (steps) and eps (steps).
class AxisCost final : public ceres::CostFunction {
 public:
  AxisCost(const ThesisOptions& options, const AxisData& data, int steps, bool hard_velocity, double dt)
      : data_(data),
        steps_(steps),
        rows_per_step_(hard_velocity ? kHardRow + 1 : kHardRow),
        hard_velocity_(hard_velocity),
        dt_(dt),
        s_(options.s),
        gain_q1_(std::sqrt(2 * options.q1)),
        gain_q2_(std::sqrt(2 * options.q2)),
        gain_rate_(std::sqrt(2 * options.s_u)),
        gain_soft_(std::sqrt(2 * options.soft_penalty)),
        gain_hard_(std::sqrt(2 * options.hard_penalty)),
        impulse_(steps) {
    // impulse_[n] = A^n B: how x(k+1+n) depends on u(k).
    impulse_[0] = integrate(AxisState{}, 1.0, dt);
    for (int n = 1; n < steps; ++n) impulse_[n] = integrate(impulse_[n - 1], 0.0, dt);
    set_num_residuals(steps * rows_per_step_);
    mutable_parameter_block_sizes()->push_back(steps);  // u
    mutable_parameter_block_sizes()->push_back(steps);  // eps
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const double* u = parameters[0];
    const double* eps = parameters[1];
    double* du = jacobians ? jacobians[0] : nullptr;
    double* de = jacobians ? jacobians[1] : nullptr;
    const int size = num_residuals() * steps_;
    if (du) std::fill(du, du + size, 0.0);
    if (de) std::fill(de, de + size, 0.0);

    AxisState x = data_.x0;
    for (int k = 0; k < steps_; ++k) {
      if (!(eps[k] >= 0)) return false;  // outside the slack term's domain
      x = integrate(x, u[k], dt_);
      const int base = k * rows_per_step_;

      state_row(base + kPositionRow, k, x.q - data_.q_ref, 0, gain_q1_, residuals, du);
      state_row(base + kVelocityRow, k, x.v - data_.v_ref, 1, gain_q2_, residuals, du);

      const int rate = base + kRateRow;
      residuals[rate] = gain_rate_ * (u[k] - (k > 0 ? u[k - 1] : data_.u_prev));
      if (du) {
        du[rate * steps_ + k] = gain_rate_;
        if (k > 0) du[rate * steps_ + k - 1] = -gain_rate_;
      }

      // S eps = 1/2 (sqrt(2 S eps))^2. At eps = 0 the residual is 0, so the
      // Gauss-Newton model has its minimum there and never steps eps below its
      // bound (a residual non-zero at eps = 0 would, and Ceres, judging the
      // step by that unprojected model, would then reject every step). The
      // Jacobian S / r is infinite at 0: reported as 0 there, which makes the
      // model treat the first slack as free; the next iteration corrects it.
      const int slack = base + kSlackRow;
      residuals[slack] = std::sqrt(2 * s_ * eps[k]);
      if (de) de[slack * steps_ + k] = eps[k] > kZeroSlack ? s_ / residuals[slack] : 0.0;

      for (int c = 0; c < kStateSize; ++c) {
        const int row = base + kSoftRow0 + c;
        const Interval& band = data_.soft[c];
        const bool outside = excess_row(row, k, component(x, c), {band.lower - eps[k], band.upper + eps[k]}, c,
                                         gain_soft_, residuals, du);
        if (outside && de) de[row * steps_ + k] = -gain_soft_;
      }
      if (hard_velocity_) excess_row(base + kHardRow, k, x.v, {0.0, data_.v_max}, 1, gain_hard_, residuals, du);
    }
    return true;
  }

 private:
  // Row = gain * value, value depending on u(0..k) through state component c of
  // x(k+1) with unit slope.
  void state_row(int row, int k, double value, int c, double gain, double* residuals, double* du) const {
    residuals[row] = gain * value;
    if (!du) return;
    double* jacobian_row = du + row * steps_;
    for (int m = 0; m <= k; ++m) jacobian_row[m] = gain * component(impulse_[k - m], c);
  }

  // Row = gain * how far value lies outside band (0 inside); true if outside.
  bool excess_row(int row, int k, double value, const Interval& band, int c, double gain, double* residuals,
                  double* du) const {
    if (value > band.upper) {
      state_row(row, k, value - band.upper, c, gain, residuals, du);
      return true;
    }
    if (value < band.lower) {
      state_row(row, k, value - band.lower, c, -gain, residuals, du);
      return true;
    }
    residuals[row] = 0;
    return false;
  }

  const AxisData& data_;
  const int steps_;
  const int rows_per_step_;
  const bool hard_velocity_;
  const double dt_;
  const double s_;
  const double gain_q1_, gain_q2_, gain_rate_, gain_soft_, gain_hard_;  // sqrt(2 weight)
  std::vector<AxisState> impulse_;
};

// One axis's ceres::Problem, built once per motion and re-solved every cycle.
class AxisProblem {
 public:
  AxisProblem(const ThesisOptions& options, const ceres::Solver::Options& solver_options, int steps,
              bool hard_velocity, double dt)
      : steps_(steps), dt_(dt), parameters_(2 * steps, 0.0), u_(parameters_.data()), eps_(u_ + steps) {
    cost_ = std::make_unique<AxisCost>(options, data_, steps, hard_velocity, dt);
    ceres::Problem::Options problem_options;
    problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // cost_ owns it
    problem_ = std::make_unique<ceres::Problem>(problem_options);
    problem_->AddResidualBlock(cost_.get(), nullptr, u_, eps_);
    for (int k = 0; k < steps; ++k) problem_->SetParameterLowerBound(eps_, k, 0.0);  // (4-3e/4-7d)
    // The first finite bound allocates the block's bound storage (an infinite
    // one does not): set finite placeholders now so step() does not allocate.
    for (int k = 0; k < steps; ++k) {
      problem_->SetParameterLowerBound(u_, k, -1.0);
      problem_->SetParameterUpperBound(u_, k, 1.0);
    }
    // Ceres's LM step ignores the bounds and is projected on them afterwards:
    // with u on its bound and the step wanting to leave it, the projected step
    // vanishes and eps is never raised to cover the violation. Inner
    // iterations (block coordinate descent after each step) solve eps for the
    // new u, then u for that eps. The orderings are explicit: Ceres's automatic
    // ones depend on the blocks' addresses, which made runs differ.
    // With u constant only eps is left: Ceres would disable inner iterations
    // itself, logging a warning to stderr on the 4 ms path; eps_only_ is asked.
    eps_only_ = solver_options;
    eps_only_.linear_solver_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    eps_only_.linear_solver_ordering->AddElementToGroup(u_, 0);
    eps_only_.linear_solver_ordering->AddElementToGroup(eps_, 0);
    both_ = eps_only_;
    both_.use_inner_iterations = true;
    both_.inner_iteration_ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    both_.inner_iteration_ordering->AddElementToGroup(eps_, 0);
    both_.inner_iteration_ordering->AddElementToGroup(u_, 1);
  }

  AxisData& data() { return data_; }

  void reset() {
    std::fill(parameters_.begin(), parameters_.end(), 0.0);
    data_ = AxisData{};
  }

  // Warm start from the last solution one cycle on, and the input box on every
  // step. A single-point box makes u constant: Ceres rejects lower == upper.
  void prepare(const Interval& box) {
    std::copy(u_ + 1, u_ + steps_, u_);
    std::copy(eps_ + 1, eps_ + steps_, eps_);
    const bool single_point = !(box.upper > box.lower);
    for (int k = 0; k < steps_; ++k) {
      problem_->SetParameterLowerBound(u_, k, box.lower);
      problem_->SetParameterUpperBound(u_, k, box.upper);
      u_[k] = single_point ? box.lower : std::clamp(u_[k], box.lower, box.upper);
      eps_[k] = std::max(eps_[k], 0.0);
    }
    if (single_point) {
      problem_->SetParameterBlockConstant(u_);
    } else {
      problem_->SetParameterBlockVariable(u_);
    }
  }

  // False when Ceres has no usable solution (or threw).
  bool solve() {
    try {
      ceres::Solve(problem_->IsParameterBlockConstant(u_) ? eps_only_ : both_, problem_.get(), &summary_);
    } catch (...) {
      return false;
    }
    return summary_.IsSolutionUsable();
  }

  double first_snap() const { return u_[0]; }
  double first_slack() const { return eps_[0]; }
  int iterations() const { return summary_.num_successful_steps + summary_.num_unsuccessful_steps; }
  bool converged() const { return summary_.termination_type == ceres::CONVERGENCE; }
  double cost() const { return summary_.final_cost; }

  // The largest distance of the predicted velocity outside [0, v_max].
  double hard_violation() const {
    double worst = 0;
    AxisState x = data_.x0;
    for (int k = 0; k < steps_; ++k) {
      x = integrate(x, u_[k], dt_);
      worst = std::max({worst, x.v - data_.v_max, -x.v});
    }
    return worst;
  }

 private:
  const int steps_;
  const double dt_;
  AxisData data_;
  std::vector<double> parameters_;  // both parameter blocks, u first
  double* const u_;
  double* const eps_;
  ceres::Solver::Options both_, eps_only_;
  std::unique_ptr<AxisCost> cost_;
  std::unique_ptr<ceres::Problem> problem_;  // declared after cost_: destroyed first
  ceres::Solver::Summary summary_;
};

// (4-3f/g) for the one-step snap u: v(k+i) = c_i + b_i u with b_i > 0, so each
// of 0 <= v(k+i) <= v_max is an interval on u; their intersection.
Interval velocity_snap_interval(const AxisState& x0, double v_max, int n_steps, double dt, double tolerance) {
  const AxisState free = integrate(x0, 0.0, dt);        // x(k+1) with u = 0
  const AxisState slope = integrate(AxisState{}, 1.0, dt);  // d x(k+1) / d u
  Interval allowed{-kInf, kInf};
  for (int i = 1; i <= n_steps; ++i) {
    // The second row of A^(i-1), A^n being A with dt -> n dt: v + a t + j t^2 / 2.
    const double t = (i - 1) * dt;
    const double c = free.v + free.a * t + free.j * t * t / 2;
    const double b = slope.v + slope.a * t + slope.j * t * t / 2;
    allowed = intersect(allowed, {(-tolerance - c) / b, (v_max + tolerance - c) / b});
  }
  return allowed;
}

// (4-4) on the mirrored bounds as they arrive; latches at k_change.
class KChangeDetector {
 public:
  void reset(double velocity_drop, double acceleration_drop) {
    velocity_drop_ = velocity_drop;
    acceleration_drop_ = acceleration_drop;
    count_ = next_ = 0;
    passed_ = false;
  }

  bool update(double v_bar, double a_bar) {
    history_[next_] = {v_bar, a_bar};
    next_ = (next_ + 1) % kSize;
    if (count_ < kSize) ++count_;
    if (!passed_ && count_ == kSize) {
      const Sample& old = history_[next_];  // kKChangeWindow samples before the newest
      passed_ = old.v - v_bar > velocity_drop_ && old.a - a_bar > acceleration_drop_;
    }
    return passed_;
  }

 private:
  static constexpr int kSize = kKChangeWindow + 1;
  struct Sample {
    double v = 0, a = 0;
  };
  std::array<Sample, kSize> history_{};
  int count_ = 0, next_ = 0;
  double velocity_drop_ = 0, acceleration_drop_ = 0;
  bool passed_ = false;
};

bool valid_input(const InputParameter& input) {
  if (!(input.cycle > 0 && std::isfinite(input.cycle))) return false;
  bool any = false;
  for (int i = 0; i < kAxes; ++i) {
    if (!input.active[i]) continue;
    any = true;
    if (!finite(input.current[i]) || !std::isfinite(input.start[i]) || !std::isfinite(input.target[i]))
      return false;
    if (!(input.max_velocity[i] > 0 && std::isfinite(input.max_velocity[i]))) return false;
  }
  return any;
}

bool at_rest_on_target(const InputParameter& input, const State& state) {
  constexpr double kTolerance = 1e-6;
  for (int i = 0; i < kAxes; ++i)
    if (input.active[i] && !(std::abs(state[i].q - input.target[i]) < kTolerance && std::abs(state[i].v) < kTolerance))
      return false;
  return true;
}

}  // namespace

bool ThesisOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* what) {
    if (why) *why = what;
    return false;
  };
  auto non_negative = [](double x) { return x >= 0 && std::isfinite(x); };
  auto positive = [](double x) { return x > 0 && std::isfinite(x); };
  if (!non_negative(q1)) return fail("q1: expected a finite value >= 0");
  if (!non_negative(q2)) return fail("q2: expected a finite value >= 0");
  if (!positive(s)) return fail("s: expected a finite value > 0");
  if (!non_negative(s_u)) return fail("s_u: expected a finite value >= 0");
  if (n_steps < 1) return fail("n_steps: expected >= 1");
  if (horizon < 1) return fail("horizon: expected >= 1");
  if (max_iterations < 1) return fail("max_iterations: expected >= 1");
  if (!non_negative(k_change_velocity) || !non_negative(k_change_acceleration) ||
      !non_negative(k_change_velocity_linear) || !non_negative(k_change_acceleration_linear))
    return fail("k_change thresholds: expected finite values >= 0");
  if (!positive(soft_penalty) || soft_penalty < s) return fail("soft_penalty: expected a finite value >= s");
  if (!positive(hard_penalty)) return fail("hard_penalty: expected a finite value > 0");
  if (!positive(velocity_tolerance)) return fail("velocity_tolerance: expected a finite value > 0");
  return true;
}

namespace detail {

class ThesisCore {
 public:
  ThesisCore(const ThesisOptions& options, bool receding_horizon)
      : options_(options), receding_horizon_(receding_horizon) {
    std::string why;
    if (!options.IsValid(&why)) throw std::invalid_argument("thesis planner options: " + why);
    solver_options_.minimizer_type = ceres::TRUST_REGION;
    solver_options_.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    solver_options_.linear_solver_type = ceres::DENSE_QR;  // at most 2 x horizon unknowns
    solver_options_.max_num_iterations = options.max_iterations;
    solver_options_.function_tolerance = 1e-12;
    solver_options_.gradient_tolerance = 1e-12;
    solver_options_.parameter_tolerance = 1e-12;
    solver_options_.num_threads = 1;
    solver_options_.logging_type = ceres::SILENT;
    solver_options_.minimizer_progress_to_stdout = false;
    if (!solver_options_.IsValid(&why)) throw std::logic_error("thesis planner: Ceres options: " + why);
  }

  Result begin(const InputParameter& input) {
    begun_ = false;
    if (!valid_input(input)) return Result::kInvalidInput;
    if (input.cycle != cycle_ || !problems_[0]) {
      const int steps = receding_horizon_ ? options_.horizon : 1;
      for (auto& problem : problems_)
        problem = std::make_unique<AxisProblem>(options_, solver_options_, steps, receding_horizon_, input.cycle);
      cycle_ = input.cycle;
    }
    for (int i = 0; i < kAxes; ++i) {
      AxisMemory& memory = memory_[i];
      memory.sign = input.target[i] - input.start[i] >= 0 ? 1.0 : -1.0;
      memory.jerk_bound = memory.sign * input.current[i].j;  // j_bar(k) of the first cycle
      const bool linear = models::is_linear(i);
      memory.k_change.reset(linear ? options_.k_change_velocity_linear : options_.k_change_velocity,
                            linear ? options_.k_change_acceleration_linear : options_.k_change_acceleration);
      problems_[i]->reset();
    }
    diagnostics_ = ThesisDiagnostics{};
    begun_ = true;
    return Result::kWorking;
  }

  Result step(const InputParameter& input, BoundsSource& source, OutputParameter* out) {
    if (!out || !begun_ || !valid_input(input) || input.cycle != cycle_) return Result::kInvalidInput;
    out->next = input.current;
    out->iterations = 0;
    out->cost = 0;
    if (at_rest_on_target(input, input.current)) return Result::kFinished;

    Bounds bounds;
    if (source.next_bounds(input.current, 0, &bounds) != limiter::Status::kOk) return Result::kBoundsFailed;
    for (int i = 0; i < kAxes; ++i)
      if (input.active[i] && !(std::isfinite(bounds[i].v) && std::isfinite(bounds[i].a) && std::isfinite(bounds[i].j)))
        return Result::kBoundsFailed;

    State next = input.current;
    for (int i = 0; i < kAxes; ++i) {
      if (!input.active[i]) continue;
      const Result result = plan_axis(i, input, bounds[i], &next[i], out);
      if (result != Result::kWorking) return result;
    }
    out->next = next;
    return at_rest_on_target(input, next) ? Result::kFinished : Result::kWorking;
  }

  const ThesisDiagnostics& diagnostics() const { return diagnostics_; }
  const ThesisOptions& options() const { return options_; }

 private:
  struct AxisMemory {
    double sign = 1;        // s = sign(target - start)
    double jerk_bound = 0;  // j_bar(k), mirrored
    KChangeDetector k_change;
  };

  Result plan_axis(int axis, const InputParameter& input, const StepBounds& bound, AxisState* next,
                   OutputParameter* out) {
    AxisMemory& memory = memory_[axis];
    AxisProblem& problem = *problems_[axis];
    ThesisAxisDiagnostics& diagnostics = diagnostics_.axis[axis];
    diagnostics = ThesisAxisDiagnostics{};
    const double s = memory.sign;
    const StepBounds mirrored{s * bound.v, s * bound.a, s * bound.j};

    AxisData& data = problem.data();
    data.x0 = scaled(input.current[axis], s);
    data.q_ref = s * input.target[axis];
    data.v_max = input.max_velocity[axis];
    data.soft = {ordered(s * input.start[axis], data.q_ref), ordered(0.0, mirrored.v),
                 ordered(0.8 * mirrored.a, mirrored.a), ordered(0.9 * mirrored.j, mirrored.j)};
    diagnostics.decelerating = memory.k_change.update(mirrored.v, mirrored.a);
    data.v_ref = diagnostics.decelerating ? 0.0 : data.v_max;
    diagnostics.v_ref = s * data.v_ref;

    const double snap_limit = std::abs(mirrored.j - memory.jerk_bound) / cycle_;  // (4-6)
    memory.jerk_bound = mirrored.j;
    Interval box{-snap_limit, snap_limit};
    diagnostics.input_lower = box.lower;
    diagnostics.input_upper = box.upper;
    if (!receding_horizon_) {
      const Interval velocity =
          velocity_snap_interval(data.x0, data.v_max, options_.n_steps, cycle_, options_.velocity_tolerance);
      const Interval shown = unmirrored(velocity, s);
      diagnostics.velocity_lower = shown.lower;
      diagnostics.velocity_upper = shown.upper;
      box = intersect(box, velocity);
      if (box.empty()) return Result::kInfeasible;
    }

    problem.prepare(box);
    const bool usable = problem.solve();
    diagnostics.iterations = problem.iterations();
    diagnostics.converged = problem.converged();
    out->iterations += diagnostics.iterations;
    if (!usable) return Result::kInfeasible;
    diagnostics.cost = problem.cost();
    out->cost += diagnostics.cost;
    diagnostics.epsilon = problem.first_slack();
    if (receding_horizon_) {
      diagnostics.hard_violation = problem.hard_violation();
      if (diagnostics.hard_violation > options_.velocity_tolerance) return Result::kInfeasible;
    }

    const double snap = problem.first_snap();
    data.u_prev = snap;
    diagnostics.snap = s * snap;
    *next = integrate(input.current[axis], s * snap, cycle_);
    return Result::kWorking;
  }

  const ThesisOptions options_;
  const bool receding_horizon_;
  ceres::Solver::Options solver_options_;
  std::array<std::unique_ptr<AxisProblem>, kAxes> problems_;
  std::array<AxisMemory, kAxes> memory_;
  ThesisDiagnostics diagnostics_;
  double cycle_ = 0;
  bool begun_ = false;
};

}  // namespace detail

ThesisPlannerBase::ThesisPlannerBase(const ThesisOptions& options, bool receding_horizon)
    : core_(std::make_unique<detail::ThesisCore>(options, receding_horizon)) {}
ThesisPlannerBase::~ThesisPlannerBase() = default;

Result ThesisPlannerBase::begin(const InputParameter& input) { return core_->begin(input); }
Result ThesisPlannerBase::step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) {
  return core_->step(input, bounds, out);
}
const ThesisDiagnostics& ThesisPlannerBase::diagnostics() const { return core_->diagnostics(); }
const ThesisOptions& ThesisPlannerBase::options() const { return core_->options(); }

ThesisOneStepPlanner::ThesisOneStepPlanner(const ThesisOptions& options) : ThesisPlannerBase(options, false) {}
ThesisHorizonPlanner::ThesisHorizonPlanner(const ThesisOptions& options) : ThesisPlannerBase(options, true) {}

}  // namespace twin::planner
