#include "twin/planner/target_follower.hpp"

#include "constant_jerk.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace twin::planner {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxLanding = 64;

using Axis1 = detail::JerkState;
using detail::advance;

// Braking against + motion at jerk j and deceleration limit a_brake: the
// deceleration is built up at full jerk, held, and ramped out so that the
// velocity reaches 0 with it; with too little velocity left for that (already
// decelerating hard), it is ramped out at once and the axis turns while still
// decelerating. Up to three pieces of constant jerk; none when it does not move up.
struct Braking {
  double jerk[3] = {0, 0, 0}, time[3] = {0, 0, 0};
  int pieces = 0;
  double duration() const { return time[0] + time[1] + time[2]; }
};
Braking braking_up(double v, double a, double j, double a_brake) {
  Braking b;
  const double peak = v + a * a / (2 * j);  // the velocity once a positive a is ramped out
  if ((v <= 0 && a <= 0) || (a > 0 && peak <= 0)) return b;
  if (a < 0 && v < a * a / (2 * j)) {
    b.jerk[0] = j, b.time[0] = (-a - std::sqrt(a * a - 2 * j * v)) / j;  // where j t^2/2 + a t + v first reaches 0
    b.pieces = 1;
    return b;
  }
  // v + a^2/2j is what the manoeuvre must remove: a_p^2/j ramping in and out, a_p t2 held.
  const double limit = std::max(a_brake, -a);  // an a past the limit is not made worse
  double a_p = std::sqrt(peak * j), hold = 0;
  if (peak >= limit * limit / j) a_p = limit, hold = (peak - limit * limit / j) / limit;
  b.jerk[0] = -j, b.time[0] = (a + a_p) / j;
  b.jerk[1] = 0, b.time[1] = hold;
  b.jerk[2] = j, b.time[2] = a_p / j;
  b.pieces = 3;
  return b;
}

double stop_up(double q, double v, double a, double j, double a_brake, double* duration) {
  const Braking b = braking_up(v, a, j, a_brake);
  if (duration) *duration = b.duration();
  Axis1 x{q, v, a};
  for (int k = 0; k < b.pieces; ++k) x = advance(x, b.jerk[k], b.time[k]);
  return std::max(q, x.q);
}

// The velocity's range over one cycle of constant jerk from x, and after it while
// a positive (negative) acceleration is ramped out at full jerk.
void velocity_range(const Axis1& x, double jerk, double dt, double j_limit, double* lowest, double* highest) {
  const Axis1 end = advance(x, jerk, dt);
  double lo = std::min(x.v, end.v), hi = std::max(x.v, end.v);
  if (jerk != 0 && x.a * end.a < 0) {
    const double turn = x.v - x.a * x.a / (2 * jerk);
    lo = std::min(lo, turn), hi = std::max(hi, turn);
  }
  if (end.a > 0) hi = std::max(hi, end.v + end.a * end.a / (2 * j_limit));
  if (end.a < 0) lo = std::min(lo, end.v - end.a * end.a / (2 * j_limit));
  *lowest = lo, *highest = hi;
}

// The greedy jerk: the most progress towards `target` that keeps a braking
// manoeuvre onto it (and inside [lo, hi], a cycle's travel clear) and the
// velocity within its limit. Progress grows with the jerk, so the boundary is
// found by bisection.
double greedy_jerk(const Axis1& x, double target, const AxisPlanLimits& l, double dt, double lo, double hi, int steps) {
  const double j_low = std::clamp((-l.a_neg - x.a) / dt, -l.j, l.j);
  const double j_high = std::clamp((l.a_pos - x.a) / dt, -l.j, l.j);
  const double up_stop = highest_stop(x.q, x.v, x.a, l), down_stop = lowest_stop(x.q, x.v, x.a, l);
  const bool up = target >= up_stop ? true : target <= down_stop ? false : x.v + x.a * std::abs(x.a) / (2 * l.j) > 0;
  auto admissible = [&](double jerk) {
    const Axis1 next = advance(x, jerk, dt);
    double v_low, v_high;
    velocity_range(x, jerk, dt, l.j, &v_low, &v_high);
    const double travel = std::abs(next.v) * dt;
    if (up) return v_high <= l.v && highest_stop(next.q, next.v, next.a, l) <= std::min(target, hi - travel);
    return v_low >= -l.v && lowest_stop(next.q, next.v, next.a, l) >= std::max(target, lo + travel);
  };
  // Up: the largest admissible jerk (admissible ones are the low ones); down: the smallest.
  const double keep = up ? j_low : j_high, push = up ? j_high : j_low;
  if (admissible(push)) return push;
  if (!admissible(keep)) return keep;  // nothing keeps it: brake as hard as it may
  double good = keep, bad = push;
  for (int s = 0; s < steps; ++s) {
    const double mid = (good + bad) / 2;
    (admissible(mid) ? good : bad) = mid;
  }
  return good;
}

}  // namespace

double highest_stop(double q, double v, double a, const AxisPlanLimits& l, double* duration) {
  return stop_up(q, v, a, l.j, l.a_neg, duration);
}
double lowest_stop(double q, double v, double a, const AxisPlanLimits& l, double* duration) {
  return -stop_up(-q, -v, -a, l.j, l.a_pos, duration);
}

double stop_ahead(const AxisState& x, const AxisPlanLimits& l, double* duration) {
  return x.v + x.a * std::abs(x.a) / (2 * l.j) >= 0 ? highest_stop(x.q, x.v, x.a, l, duration)
                                                     : lowest_stop(x.q, x.v, x.a, l, duration);
}

double time_optimal_to_rest(const AxisState& x, double target, const AxisPlanLimits& l, double tolerance) {
  constexpr double kStep = 1e-5, kLongest = 60;
  Axis1 s{x.q, x.v, x.a};
  double outside = 0;  // the last time it was farther than `tolerance`
  for (double t = 0; t < kLongest; t += kStep) {
    if (std::abs(s.q - target) > tolerance) outside = t;
    // On the switching curve (braking now stops exactly on the target) what is
    // left is the braking manoeuvre, in closed form: walked through for the
    // tolerance band, which it enters once and for all.
    const bool up = s.v + s.a * std::abs(s.a) / (2 * l.j) >= 0;
    const double stop = up ? highest_stop(s.q, s.v, s.a, l) : lowest_stop(s.q, s.v, s.a, l);
    if (std::abs(stop - target) < 1e-9) {
      const double sign = up ? 1 : -1;
      const Braking b = braking_up(sign * s.v, sign * s.a, l.j, up ? l.a_neg : l.a_pos);
      Axis1 m{sign * s.q, sign * s.v, sign * s.a};
      double u = t;
      for (int k = 0; k < b.pieces; ++k)
        for (double done = 0; done < b.time[k]; done += kStep) {
          const double step = std::min(kStep, b.time[k] - done);
          m = advance(m, b.jerk[k], step);
          u += step;
          if (std::abs(sign * m.q - target) > tolerance) outside = u;
        }
      return tolerance > 0 ? outside : t + b.duration();
    }
    s = advance(s, greedy_jerk(s, target, l, kStep, -kInf, kInf, 50), kStep);
  }
  return kLongest;
}

bool FollowerOptions::IsValid(std::string* why) const {
  const char* problem = !(margin > 0 && margin <= 1)             ? "margin: expected 0 < margin <= 1"
                        : !(jerk_margin > 0 && jerk_margin <= 1) ? "jerk_margin: expected 0 < margin <= 1"
                        : search_steps < 1                       ? "search_steps: expected >= 1"
                        : max_landing_cycles < 3 || max_landing_cycles > kMaxLanding
                            ? "max_landing_cycles: expected 3..64"
                        : landing_window < 0  ? "landing_window: expected >= 0"
                        : !(clearance >= 0)   ? "clearance: expected >= 0"
                                              : nullptr;
  for (int i = 0; i < kAxes && !problem; ++i)
    if (!(lower[i] + 2 * clearance < upper[i])) problem = "lower, upper: expected lower < upper on every axis";
  if (problem && why) *why = problem;
  return problem == nullptr;
}

TargetFollower::TargetFollower(const FollowerOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("follow planner: " + why);
}

Result TargetFollower::begin(const InputParameter& input) {
  if (!(input.cycle > 0)) return Result::kInvalidInput;
  cycle_ = input.cycle;
  bool any = false;
  for (int i = 0; i < kAxes; ++i) {
    if (!std::isfinite(input.start[i]) || !std::isfinite(input.target[i])) return Result::kInvalidInput;
    moving_[i] = input.active[i];
    any = any || moving_[i];
  }
  if (!any) return Result::kInvalidInput;
  begun_ = true;
  limits_known_ = false;
  have_last_target_ = false;
  landed_at_rest_ = {};
  fast_ = {};
  landing_cycles_ = search_cycles_ = 0;
  return Result::kWorking;
}

Result TargetFollower::begin(const InputParameter& input, BoundsSource& bounds) {
  if (const Result r = begin(input); r != Result::kWorking) return r;
  // A learned envelope is per motion: the caller names the motion's extent as
  // its target (a stream's farthest targets), and limits are asked within it.
  if (bounds.begin_motion(input.start, input.target) != limiter::Status::kOk) return Result::kBoundsFailed;
  return read_limits(input.current, bounds);
}

Result TargetFollower::read_limits(const State& state, BoundsSource& bounds) {
  JointVector here{}, there{}, velocity{};
  if (fast_ == JointVector{}) {
    limiter::Limits at_rest;
    for (int i = 0; i < kAxes; ++i) here[i] = state[i].q;
    if (bounds.limits(here, velocity, &at_rest) != limiter::Status::kOk) return Result::kBoundsFailed;
    for (int i = 0; i < kAxes; ++i) fast_[i] = at_rest.axis[i].velocity;
  }
  for (int i = 0; i < kAxes; ++i) {
    const AxisState& x = state[i];
    here[i] = there[i] = x.q;
    velocity[i] = !moving_[i] ? 0 : x.v >= 0 ? fast_[i] : -fast_[i];
    if (moving_[i] && limits_known_) {
      there[i] = std::clamp(stop_ahead(x, limits_[i]), options_.lower[i], options_.upper[i]);
    }
  }
  limiter::Limits a, b;
  if (bounds.limits(here, velocity, &a) != limiter::Status::kOk ||
      bounds.limits(there, velocity, &b) != limiter::Status::kOk)
    return Result::kBoundsFailed;
  for (int i = 0; i < kAxes; ++i) {
    if (!moving_[i]) continue;
    const limiter::AxisLimits &p = a.axis[i], &r = b.axis[i];
    AxisPlanLimits& l = limits_[i];
    l.v = options_.margin * std::min(p.velocity, r.velocity);
    l.a_pos = options_.margin * std::min(p.accel_pos, r.accel_pos);
    l.a_neg = options_.margin * std::min(p.accel_neg, r.accel_neg);
    l.j = options_.jerk_margin * std::min(p.jerk, r.jerk);
    if (!(l.v > 0 && l.a_pos > 0 && l.a_neg > 0 && l.j > 0) || !std::isfinite(l.v + l.a_pos + l.a_neg + l.j))
      return Result::kBoundsFailed;
  }
  limits_known_ = true;
  return Result::kWorking;
}

bool TargetFollower::landing_jerk(int axis, const AxisState& x0, double target, double target_velocity,
                                  double* jerk) const {
  const AxisPlanLimits& l = limits_[axis];
  const double dt = cycle_, lo = options_.lower[axis], hi = options_.upper[axis];
  double duration = 0;
  stop_ahead(x0, l, &duration);
  // Around the braking manoeuvre's length; on a moving target as long as it may
  // be: catching up takes longer than stopping.
  const int braking = static_cast<int>(std::ceil(duration / dt - 1e-9));
  if (braking > options_.max_landing_cycles) return false;
  const int first = std::max(1, braking - 1);
  const int last = target_velocity != 0 ? options_.max_landing_cycles
                                        : std::min(options_.max_landing_cycles, braking + options_.landing_window);
  std::array<double, kMaxLanding> jerks{};
  std::array<bool, kMaxLanding> clamped{};
  for (int n = first; n <= last; ++n) {
    // The end state is linear in the jerks: residual = sum_k c_k j_k, with time
    // in cycles so that the 3x3 normal equations stay well scaled.
    const double T = n * dt;
    // input.target is the target of the next command, the first of the n: the
    // last one is due n - 1 cycles after it.
    const double target_then = target + target_velocity * (T - dt);
    const Eigen::Vector3d residual((target_then - (x0.q + x0.v * T + x0.a * T * T / 2)) / (dt * dt * dt),
                                   (target_velocity - (x0.v + x0.a * T)) / (dt * dt), -x0.a / dt);
    auto column = [n](int k) {
      const double m = n - 1 - k;
      return Eigen::Vector3d(1.0 / 6 + m / 2 + m * m / 2, 0.5 + m, 1.0);
    };
    clamped.fill(false);
    bool solved = false;
    for (int pass = 0; pass < 6 && !solved; ++pass) {
      Eigen::Matrix3d gram = Eigen::Matrix3d::Zero();
      Eigen::Vector3d rhs = residual;
      int free = 0;
      for (int k = 0; k < n; ++k) {
        const Eigen::Vector3d c = column(k);
        if (clamped[k]) rhs -= c * jerks[k];
        else gram += c * c.transpose(), ++free;
      }
      if (free < 3) break;
      const Eigen::Vector3d y = gram.ldlt().solve(rhs);
      solved = true;
      for (int k = 0; k < n; ++k) {
        if (clamped[k]) continue;
        jerks[k] = column(k).dot(y);
        if (std::abs(jerks[k]) > l.j) jerks[k] = std::copysign(l.j, jerks[k]), clamped[k] = true, solved = false;
      }
    }
    if (!solved) continue;
    Axis1 x{x0.q, x0.v, x0.a};
    bool within = true;
    for (int k = 0; k < n && within; ++k) {
      double v_low, v_high;
      velocity_range(x, jerks[k], dt, kInf, &v_low, &v_high);
      x = advance(x, jerks[k], dt);
      within = v_low >= -l.v && v_high <= l.v && x.a <= l.a_pos * (1 + 1e-9) && x.a >= -l.a_neg * (1 + 1e-9) &&
               x.q >= lo && x.q <= hi;
    }
    // Moving on at the target's speed, the axis must still be able to stop inside
    // the software limits.
    within = within && highest_stop(x.q, x.v, x.a, l) <= hi && lowest_stop(x.q, x.v, x.a, l) >= lo;
    if (!within || !std::isfinite(jerks[0])) continue;
    *jerk = jerks[0];
    return true;
  }
  return false;
}

double TargetFollower::search_jerk(int axis, const AxisState& x, double target) const {
  const double clear = options_.clearance / 2;
  return greedy_jerk({x.q, x.v, x.a}, target, limits_[axis], cycle_, options_.lower[axis] + clear,
                     options_.upper[axis] - clear, options_.search_steps);
}

double TargetFollower::choose_jerk(int axis, const AxisState& x, double target, double target_velocity,
                                   bool* landed) const {
  double jerk = 0;
  *landed = landing_jerk(axis, x, target, target_velocity, &jerk);
  if (*landed) return jerk;
  // Too far to land: head for where the target will be once the axis could
  // stop, not where it is (else it trails a moving target by a braking distance).
  double braking = 0;
  stop_ahead(x, limits_[axis], &braking);
  const double ahead = std::clamp(target + target_velocity * braking, options_.lower[axis] + options_.clearance,
                                  options_.upper[axis] - options_.clearance);
  return search_jerk(axis, x, ahead);
}

Result TargetFollower::prepare(const InputParameter& input, BoundsSource& bounds) {
  if (!begun_ || !(input.cycle > 0) || std::abs(input.cycle - cycle_) > 1e-12) return Result::kInvalidInput;
  for (int i = 0; i < kAxes; ++i) {
    const AxisState& x = input.current[i];
    if (!std::isfinite(x.q) || !std::isfinite(x.v) || !std::isfinite(x.a) || !std::isfinite(input.target[i]))
      return Result::kInvalidInput;
  }
  if (const Result r = read_limits(input.current, bounds); r != Result::kWorking) return r;
  for (int i = 0; i < kAxes; ++i) {
    if (!moving_[i]) continue;
    const double target =
        std::clamp(input.target[i], options_.lower[i] + options_.clearance, options_.upper[i] - options_.clearance);
    double target_velocity = have_last_target_ ? (target - last_target_[i]) / cycle_ : 0;
    if (std::abs(target_velocity) > limits_[i].v) target_velocity = 0;  // a jump: faster than the axis may go
    last_target_[i] = target;
    aim_[i] = {target, target_velocity};
  }
  have_last_target_ = true;
  return Result::kWorking;
}

bool TargetFollower::viable(int axis, const AxisState& x, double jerk) const {
  const AxisPlanLimits& l = limits_[axis];
  constexpr double kRounding = 1 + 1e-9;
  if (!std::isfinite(jerk) || std::abs(jerk) > l.j * kRounding) return false;
  const Axis1 next = advance({x.q, x.v, x.a}, jerk, cycle_);
  double v_low, v_high;
  velocity_range({x.q, x.v, x.a}, jerk, cycle_, l.j, &v_low, &v_high);
  const double clear = options_.clearance / 2 + std::abs(next.v) * cycle_;
  return next.a <= l.a_pos * kRounding && next.a >= -l.a_neg * kRounding && v_low >= -l.v * kRounding &&
         v_high <= l.v * kRounding && highest_stop(next.q, next.v, next.a, l) <= options_.upper[axis] - clear &&
         lowest_stop(next.q, next.v, next.a, l) >= options_.lower[axis] + clear;
}

Result TargetFollower::apply(const InputParameter& input, const JointVector* proposed, OutputParameter* out,
                             int* refused) {
  bool all_there = true;
  int landed_axes = 0;
  if (refused) *refused = 0;
  for (int i = 0; i < kAxes; ++i) {
    const AxisState& x = input.current[i];
    if (!moving_[i]) {
      out->next[i] = {x.q, 0, 0, 0};
      continue;
    }
    const Aim& aim = aim_[i];
    bool landed = false;
    double jerk = choose_jerk(i, x, aim.q, aim.v, &landed);
    landed_at_rest_[i] = landed && aim.v == 0;
    if (proposed && std::isfinite((*proposed)[i]) && !landed_at_rest_[i]) {
      if (viable(i, x, (*proposed)[i])) jerk = (*proposed)[i], landed = false;
      else if (refused) ++*refused;
    }
    landed_axes += landed;
    const Axis1 next = advance({x.q, x.v, x.a}, jerk, cycle_);
    out->next[i] = {next.q, next.v, next.a, jerk};
    // On the target at rest to rounding: hold it exactly.
    if (std::abs(next.q - aim.q) < 1e-10 && std::abs(next.v) < 1e-9 && std::abs(next.a) < 1e-7)
      out->next[i] = {aim.q, 0, 0, 0};
    else
      all_there = false;
  }
  (landed_axes > 0 ? landing_cycles_ : search_cycles_) += 1;
  out->iterations = options_.search_steps;
  out->cost = 0;
  out->fell_back = refused && *refused > 0;
  return all_there ? Result::kFinished : Result::kWorking;
}

Result TargetFollower::step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) {
  if (const Result r = prepare(input, bounds); r != Result::kWorking) return r;
  return apply(input, nullptr, out, nullptr);
}

}  // namespace twin::planner
