#include "twin/planner/safe_brake.hpp"

#include "constant_jerk.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace twin::planner {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kMaxLanding = 64;

// The path parameter s (in .q), its speed and acceleration over a cycle of constant path jerk.
using PathState = detail::JerkState;
using detail::advance;

// Within this share of the velocity limit the motion cruises (see step()).
constexpr double kCruiseBand = 1e-3;

// The largest velocity within a cycle: at its end, or where a crosses 0 inside it.
double peak_velocity(const PathState& x, double jerk, double t) {
  const PathState end = advance(x, jerk, t);
  double peak = std::max(x.v, end.v);
  if (x.a > 0 && end.a < 0) peak = std::max(peak, x.v + x.a * x.a / (2 * std::abs(jerk)));
  return peak;
}

}  // namespace

bool SafeBrakeOptions::IsValid(std::string* why) const {
  const char* problem = !(margin > 0 && margin <= 1)          ? "margin: expected 0 < margin <= 1"
                        : !(jerk_margin > 0 && jerk_margin <= 1) ? "jerk_margin: expected 0 < margin <= 1"
                        : path_samples < 2                     ? "path_samples: expected >= 2"
                        : search_steps < 1                     ? "search_steps: expected >= 1"
                        : max_landing_cycles < 3 || max_landing_cycles > kMaxLanding
                            ? "max_landing_cycles: expected 3..64"
                            : nullptr;
  if (problem && why) *why = problem;
  return problem == nullptr;
}

SafeBrakePlanner::SafeBrakePlanner(const SafeBrakeOptions& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument("safe-brake planner: " + why);
  for (auto* t : {&table_, &tail_, &fast_table_, &fast_tail_}) t->reserve(options_.path_samples);
}

Result SafeBrakePlanner::begin(const InputParameter& input) {
  if (!(input.cycle > 0)) return Result::kInvalidInput;
  cycle_ = input.cycle;
  bool any = false;
  for (int i = 0; i < kAxes; ++i) {
    if (!std::isfinite(input.start[i]) || !std::isfinite(input.target[i])) return Result::kInvalidInput;
    start_[i] = input.start[i];
    delta_[i] = input.target[i] - input.start[i];
    moving_[i] = input.active[i] && std::abs(delta_[i]) > 1e-12;
    any = any || moving_[i];
  }
  s_ = v_ = a_ = 0;
  landing_cycles_ = landing_next_ = 0;
  limits_read_ = false;
  finished_ = !any;
  for (auto* t : {&table_, &tail_, &fast_table_, &fast_tail_}) t->assign(options_.path_samples, PathLimits{});
  return Result::kWorking;
}

Result SafeBrakePlanner::begin(const InputParameter& input, BoundsSource& bounds) {
  const Result r = begin(input);
  if (r != Result::kWorking || finished_) return r;
  return read_limits(bounds);
}

Result SafeBrakePlanner::read_limits(BoundsSource& bounds) {
  JointVector target;
  for (int i = 0; i < kAxes; ++i) target[i] = start_[i] + delta_[i];
  if (bounds.begin_motion(start_, target) != limiter::Status::kOk) return Result::kBoundsFailed;
  const int n = options_.path_samples;
  const double m = options_.margin;
  // At path speed `speed` into `table` (the velocity limits come from the first).
  const auto read = [&](double speed, std::vector<PathLimits>* table) {
    JointVector v;
    for (int i = 0; i < kAxes; ++i) v[i] = moving_[i] ? speed * delta_[i] : 0;
    for (int k = 0; k < n; ++k) {
      const double s = static_cast<double>(k) / (n - 1);
      JointVector q;
      for (int i = 0; i < kAxes; ++i) q[i] = start_[i] + s * delta_[i];
      limiter::Limits limits;
      if (bounds.limits(q, v, &limits) != limiter::Status::kOk) return false;
      PathLimits p{kInf, kInf, kInf, kInf};
      for (int i = 0; i < kAxes; ++i) {
        if (!moving_[i]) continue;
        const limiter::AxisLimits& l = limits.axis[i];
        const double d = std::abs(delta_[i]);
        // A path acceleration > 0 accelerates axis i towards sign(delta_i).
        p.v = std::min(p.v, m * l.velocity / d);
        p.a_pos = std::min(p.a_pos, m * l.accel_towards(delta_[i]) / d);
        p.a_neg = std::min(p.a_neg, m * l.accel_towards(-delta_[i]) / d);
        p.j = std::min(p.j, options_.jerk_margin * l.jerk / d);
      }
      if (!(p.v > 0 && p.a_pos > 0 && p.a_neg > 0 && p.j > 0)) return false;
      (*table)[k] = p;
    }
    return true;
  };
  if (!read(0, &table_)) return Result::kBoundsFailed;
  // The path never goes faster than its velocity limit allows anywhere.
  fast_ = 0;
  for (const PathLimits& p : table_) fast_ = std::max(fast_, p.v);
  if (!read(fast_, &fast_table_)) return Result::kBoundsFailed;
  for (int k = 0; k < n; ++k) fast_table_[k].v = table_[k].v;
  // The weakest limits from each sample to the end (the minimum at both ends of
  // the speed range is below every sample's chord between them).
  const auto weakest = [n](const std::vector<PathLimits>& table, std::vector<PathLimits>* tail) {
    (*tail)[n - 1] = table[n - 1];
    for (int k = n - 2; k >= 0; --k) {
      const PathLimits &p = table[k], &q = (*tail)[k + 1];
      (*tail)[k] = {std::min(p.v, q.v), std::min(p.a_pos, q.a_pos), std::min(p.a_neg, q.a_neg), std::min(p.j, q.j)};
    }
  };
  weakest(table_, &tail_);
  weakest(fast_table_, &fast_tail_);
  limits_read_ = true;
  return Result::kWorking;
}

SafeBrakePlanner::PathLimits SafeBrakePlanner::between(const PathLimits& rest, const PathLimits& fast,
                                                        double v) const {
  const double w = fast_ > 0 ? std::clamp(v / fast_, 0.0, 1.0) : 0.0;
  return {rest.v, rest.a_pos + w * (fast.a_pos - rest.a_pos), rest.a_neg + w * (fast.a_neg - rest.a_neg),
          rest.j + w * (fast.j - rest.j)};
}

size_t SafeBrakePlanner::sample(double s) const {
  return std::min(static_cast<size_t>(std::clamp(s, 0.0, 1.0) * (tail_.size() - 1)), tail_.size() - 1);
}

SafeBrakePlanner::PathLimits SafeBrakePlanner::tail(size_t k, double v) const {
  return between(tail_[k], fast_tail_[k], v);
}

SafeBrakePlanner::PathLimits SafeBrakePlanner::at(double s, double v) const {
  const double x = std::clamp(s, 0.0, 1.0) * (table_.size() - 1);
  const size_t k = std::min(static_cast<size_t>(x), table_.size() - 2);
  const PathLimits p = between(table_[k], fast_table_[k], v), q = between(table_[k + 1], fast_table_[k + 1], v);
  // The smaller of the two neighbours: limits between samples are not known better.
  return {std::min(p.v, q.v), std::min(p.a_pos, q.a_pos), std::min(p.a_neg, q.a_neg), std::min(p.j, q.j)};
}

double SafeBrakePlanner::braking_jerk(double s, double v, double a) const {
  const PathLimits lim = at(s, v);
  const double decel = -a;  // > 0 while braking
  if (decel > 0 && decel * decel / (2 * lim.j) >= v) return lim.j;  // ramp the deceleration out
  return -std::min(lim.j, (lim.a_neg - decel) / cycle_);             // build it up to its limit
}

double SafeBrakePlanner::stop_position(double s, double v, double a, int* cycles) const {
  // The time-optimal stop in continuous time under the weakest deceleration and
  // jerk limits on the rest of the path (so the real stop is no longer): jerk -J
  // from a to the peak deceleration ap, hold, jerk +J back to 0. With no hold,
  // v + (a^2 - ap^2) / (2J) - ap^2 / (2J) = 0 gives ap^2 = J v + a^2 / 2.
  // The speed only falls while braking, once a still positive acceleration is
  // ramped out (at the rest jerk, the fastest that ramp can be: the highest speed).
  const size_t k = sample(s);
  const double top = v + (a > 0 ? a * a / (2 * tail_[k].j) : 0);
  const PathLimits weakest = tail(k, top);
  const double big_a = weakest.a_neg, big_j = weakest.j;
  if (cycles) *cycles = 0;
  if (v <= 0 && a <= 0) return s;
  if (a < 0 && a * a / (2 * big_j) > v) {
    // Already braking harder than a stop needs: ramping out at full jerk, v
    // crosses 0 before a does; that is where it comes to rest at the latest.
    const double tau = (-a - std::sqrt(std::max(0.0, a * a - 2 * big_j * v))) / big_j;
    if (cycles) *cycles = static_cast<int>(std::ceil(tau / cycle_));
    return advance({s, v, a}, big_j, tau).q;
  }
  double peak = std::sqrt(big_j * v + a * a / 2), hold = 0;
  if (peak > big_a) {
    peak = big_a;
    hold = (v + (a * a - 2 * big_a * big_a) / (2 * big_j)) / big_a;
  }
  const double t1 = (a + peak) / big_j, t3 = peak / big_j;
  PathState x = advance({s, v, a}, -big_j, t1);
  x = advance(x, 0, hold);
  x = advance(x, big_j, t3);
  if (cycles) *cycles = static_cast<int>(std::ceil((t1 + hold + t3) / cycle_));
  return x.q;
}

bool SafeBrakePlanner::viable(double s, double v, double a, double jerk) const {
  const PathState next = advance({s, v, a}, jerk, cycle_);
  const double peak = peak_velocity({s, v, a}, jerk, cycle_);
  const PathLimits lim = at(next.q, peak);
  if (next.a > lim.a_pos * (1 + 1e-9) || next.a < -lim.a_neg * (1 + 1e-9)) return false;
  if (next.v < -1e-12) return false;
  // The velocity must still level out under its limit: ramping a > 0 out costs
  // a^2 / (2 J), J as it is at that limit; and it must not peak above it inside
  // this cycle (a crossing 0).
  const double rise = next.a > 0 ? next.a * next.a / (2 * levelling_jerk(next.q, lim.v)) : 0;
  if (next.v + rise > lim.v * (1 + 1e-9)) return false;
  if (peak > lim.v * (1 + 1e-9)) return false;
  // A cycle of travel to spare: braking then fits in whole cycles, and the exact
  // landing has room (a stop right at the boundary has only the one solution).
  return stop_position(next.q, next.v, next.a) <= 1.0 - next.v * cycle_;
}

bool SafeBrakePlanner::plan_landing(int first, int last) {
  const double t = cycle_;
  // The state after n cycles is Phi^n x0 + sum_k Phi^(n-1-k) Gamma u_k.
  Eigen::Matrix3d phi;
  phi << 1, t, t * t / 2, 0, 1, t, 0, 0, 1;
  const Eigen::Vector3d gamma(t * t * t / 6, t * t / 2, t);
  const Eigen::Vector3d goal(1, 0, 0);
  Eigen::Matrix<double, 3, kMaxLanding> m;
  Eigen::Matrix<double, kMaxLanding, 1> u;
  Eigen::Vector3d free = Eigen::Vector3d(s_, v_, a_);
  const double big_j = at(s_, v_).j;
  for (int n = 1; n <= last; ++n) {
    free = phi * free;  // Phi^n x0
    // Column k is Phi^(n-1-k) Gamma: the old columns take one more Phi.
    for (int k = 0; k < n - 1; ++k) m.col(k) = phi * m.col(k);
    m.col(n - 1) = gamma;
    if (n < std::max(3, first)) continue;
    // The least-norm jerks that land exactly, with those beyond the jerk limit
    // clamped to it and the rest solved again (a small active set).
    std::array<bool, kMaxLanding> clamped{};
    int n_free = n;
    bool solved = false;
    for (int pass = 0; pass < n && n_free >= 3; ++pass) {
      Eigen::Vector3d r = goal - free;
      Eigen::Matrix3d gram = Eigen::Matrix3d::Zero();
      for (int k = 0; k < n; ++k) {
        if (clamped[k]) r -= m.col(k) * u(k);
        else gram += m.col(k) * m.col(k).transpose();
      }
      const Eigen::Vector3d y = gram.ldlt().solve(r);
      bool within = true;
      for (int k = 0; k < n; ++k) {
        if (clamped[k]) continue;
        u(k) = m.col(k).dot(y);
        if (std::abs(u(k)) > big_j) {
          u(k) = std::copysign(big_j, u(k));
          clamped[k] = true;
          --n_free;
          within = false;
        }
      }
      if (within) {
        solved = true;
        break;
      }
    }
    if (!solved) continue;
    // Within the limits along the way?
    PathState x{s_, v_, a_};
    bool ok = true;
    for (int k = 0; k < n && ok; ++k) {
      const double peak = peak_velocity(x, u(k), t);
      ok = std::abs(u(k)) <= at(x.q, peak).j * (1 + 1e-6);
      x = advance(x, u(k), t);
      const PathLimits end = at(x.q, peak);
      ok = ok && x.v >= -1e-9 && peak <= end.v * (1 + 1e-6) && x.a <= end.a_pos * (1 + 1e-6) &&
           x.a >= -end.a_neg * (1 + 1e-6) && x.q <= 1 + 1e-9;
    }
    if (!ok) continue;
    for (int k = 0; k < n; ++k) landing_[k] = u(k);
    landing_cycles_ = n;
    landing_next_ = 0;
    return true;
  }
  return false;
}

void SafeBrakePlanner::emit(double jerk, OutputParameter* out) {
  const PathState next = advance({s_, v_, a_}, jerk, cycle_);
  s_ = next.q;
  v_ = next.v;
  a_ = next.a;
  for (int i = 0; i < kAxes; ++i) {
    out->next[i] = {start_[i] + s_ * delta_[i], v_ * delta_[i], a_ * delta_[i], jerk * delta_[i]};
  }
}

Result SafeBrakePlanner::land(OutputParameter* out) {
  emit(landing_[landing_next_++], out);
  if (landing_next_ < landing_cycles_) return Result::kWorking;
  // Exactly there by construction; remove the rounding.
  s_ = 1;
  v_ = a_ = 0;
  for (int i = 0; i < kAxes; ++i) out->next[i] = {start_[i] + delta_[i], 0, 0, out->next[i].j};
  finished_ = true;
  return Result::kFinished;
}

double SafeBrakePlanner::jerk_bound() const {
  // The jerk at the largest speed this cycle can reach.
  const double rest_j = at(s_, 0).j;
  return at(s_, v_ + std::max(0.0, a_) * cycle_ + rest_j * cycle_ * cycle_ / 2).j;
}

Result SafeBrakePlanner::step(const InputParameter& input, BoundsSource& bounds, OutputParameter* out) {
  return step(input, bounds, nullptr, out, nullptr);
}

Result SafeBrakePlanner::step(const InputParameter& input, BoundsSource& bounds, double proposed, OutputParameter* out,
                              bool* taken) {
  return step(input, bounds, &proposed, out, taken);
}

Result SafeBrakePlanner::step(const InputParameter& input, BoundsSource& bounds, const double* proposed,
                              OutputParameter* out, bool* taken) {
  if (taken) *taken = true;
  out->iterations = 0;
  out->cost = 0;
  if (finished_) {
    for (int i = 0; i < kAxes; ++i) out->next[i] = {start_[i] + s_ * delta_[i], 0, 0, 0};
    return Result::kFinished;
  }
  if (!limits_read_) {
    const Result r = read_limits(bounds);
    if (r != Result::kWorking) {
      out->next = input.current;  // hold: nothing has moved yet
      return r;
    }
  }
  if (landing_cycles_ > 0) return land(out);
  const double big_j = jerk_bound();
  double lo = -big_j, hi = big_j;
  int iterations = 1;
  double jerk;
  const bool free_run = viable(s_, v_, a_, hi);
  if (free_run) {
    jerk = hi;
  } else if (!viable(s_, v_, a_, lo)) {
    // Nothing passes the test (a cycle's discretization, or limits that fell):
    // follow the braking manoeuvre itself, which the landing then corrects.
    jerk = braking_jerk(s_, v_, a_);
  } else {
    for (int k = 0; k < options_.search_steps; ++k, ++iterations) {
      const double mid = 0.5 * (lo + hi);
      (viable(s_, v_, a_, mid) ? lo : hi) = mid;
    }
    jerk = lo;
    // At the velocity limit the largest viable jerk alternates in sign from cycle
    // to cycle (a chatter of +-half the jerk limit for nothing): there, level the
    // acceleration out instead and cruise. Braking, when it binds, asks for less.
    const PathState next = advance({s_, v_, a_}, jerk, cycle_);
    if (next.v >= (1 - kCruiseBand) * at(next.q, next.v).v) jerk = std::clamp(-a_ / cycle_, -big_j, jerk);
  }
  out->iterations = iterations;
  // Held back by the limits ahead (the full jerk was not viable): once braking
  // would end within the longest landing, try to land, around braking's length.
  // A proposer may brake before the limits hold it back (ceres-horizon's
  // smoother approach): it is offered the landing as soon as one fits.
  if (!free_run || proposed) {
    int cycles = 0;
    stop_position(s_, v_, a_, &cycles);
    if (cycles <= options_.max_landing_cycles &&
        plan_landing(cycles - 1, std::min(options_.max_landing_cycles, cycles + 8)))
      return land(out);
  }
  if (proposed) {
    const bool ok = std::abs(*proposed) <= big_j && viable(s_, v_, a_, *proposed);  // false for NaN
    if (ok) jerk = *proposed;
    if (taken) *taken = ok;
  }
  emit(jerk, out);
  return Result::kWorking;
}

}  // namespace twin::planner
