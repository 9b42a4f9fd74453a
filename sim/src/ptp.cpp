#include "twin/sim/ptp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace twin::sim {
namespace {

constexpr int kMaxLandingCycles = 12;
constexpr int kBisections = 16;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct PathState {
  double s, v, a;
};

// Exact propagation over one cycle of constant jerk u.
PathState propagate(const PathState& x, double u, double dt) {
  return {x.s + x.v * dt + x.a * dt * dt / 2 + u * dt * dt * dt / 6, x.v + x.a * dt + u * dt * dt / 2,
          x.a + u * dt};
}

}  // namespace

const char* to_string(PtpStatus status) {
  switch (status) {
    case PtpStatus::kOk: return "ok";
    case PtpStatus::kFinished: return "finished";
    case PtpStatus::kInvalidRequest: return "invalid request";
    case PtpStatus::kLimiterFailed: return "limiter failed";
  }
  return "unknown";
}

AxisSetpoint CycleSetpoint::at(int i, double t) const {
  AxisSetpoint p = axis[i];
  for (int k = 0; k < pieces && t > 0; ++k) {
    const double h = std::min(t, piece_duration);
    const double j = jerk[k][i];
    p = {p.q + p.v * h + p.a * h * h / 2 + j * h * h * h / 6, p.v + p.a * h + j * h * h / 2, p.a + j * h, j};
    t -= h;
  }
  return p;
}

CycleSetpoint CycleSetpoint::rest(const JointVector& q, double cycle) {
  CycleSetpoint c;
  for (int i = 0; i < kAxes; ++i) c.axis[i] = {q[i], 0, 0, 0};
  c.pieces = 1;
  c.piece_duration = cycle;
  return c;
}

bool PtpOptions::IsValid(std::string* why) const {
  if (!(cycle > 0 && cycle <= 0.1)) {
    if (why) *why = "cycle: expected 0 < cycle <= 0.1 s";
    return false;
  }
  if (!(speed > 0 && speed <= 1)) {
    if (why) *why = "speed: expected 0 < speed <= 100 %, got " + std::to_string(speed * 100) + " %";
    return false;
  }
  if (pieces < 1 || pieces > kMaxPieces) {
    if (why) *why = "pieces: expected 1.." + std::to_string(kMaxPieces);
    return false;
  }
  if (path_samples < 2) {
    if (why) *why = "path_samples: expected >= 2";
    return false;
  }
  return true;
}

PtpMotion::PtpMotion(const JointVector& start, const JointVector& target, limiter::Limiter& limits,
                     const PtpOptions& options)
    : options_(options), start_(start), target_(target) {
  landing_.reserve(kMaxLandingCycles);
  if (!options_.IsValid(&error_)) {
    status_ = PtpStatus::kInvalidRequest;
    return;
  }
  bool any_moving = false;
  for (int i = 0; i < kAxes; ++i) {
    delta_[i] = target[i] - start[i];
    moving_[i] = std::abs(delta_[i]) > 1e-12;
    any_moving = any_moving || moving_[i];
  }
  if (!any_moving) {
    s_ = 1;
    finished_ = true;
    return;
  }
  if (const limiter::Status st = limits.begin_motion(start, target); st != limiter::Status::kOk) {
    status_ = PtpStatus::kLimiterFailed;
    error_ = std::string(limits.name()) + " limiter: " + limiter::to_string(st) + " for this motion";
    return;
  }
  const int n = options_.path_samples;
  table_.resize(n);
  path_table_.resize(n);
  path_fast_table_.resize(n);
  // The path limits of one sample's axis limits (speed applied to them).
  const auto along_path = [&](limiter::Limits* limits) {
    PathLimits path{kInf, kInf, kInf, kInf};
    for (int i = 0; i < kAxes; ++i) {
      limiter::AxisLimits& lim = limits->axis[i];
      lim.velocity *= options_.speed;
      lim.accel_pos *= options_.speed;
      lim.accel_neg *= options_.speed;
      lim.jerk *= options_.speed;
      if (!moving_[i]) continue;
      const double d = std::abs(delta_[i]);
      // A path acceleration s'' > 0 accelerates axis i towards sign(delta_i).
      path.v = std::min(path.v, lim.velocity / d);
      path.a_pos = std::min(path.a_pos, lim.accel_towards(delta_[i]) / d);
      path.a_neg = std::min(path.a_neg, lim.accel_towards(-delta_[i]) / d);
      path.j = std::min(path.j, lim.jerk / d);
    }
    return path;
  };
  const auto weaker = [](const PathLimits& a, const PathLimits& b) {
    return PathLimits{std::min(a.v, b.v), std::min(a.a_pos, b.a_pos), std::min(a.a_neg, b.a_neg), std::min(a.j, b.j)};
  };
  for (int k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) / (n - 1);
    limiter::LimiterInput input;
    for (int i = 0; i < kAxes; ++i) input.q[i] = start[i] + s * delta_[i];
    limiter::Status st = limits.limits(input, &table_[k]);
    if (st == limiter::Status::kOk) {
      path_table_[k] = along_path(&table_[k]);
      // The same pose at the path's velocity limit.
      for (int i = 0; i < kAxes; ++i) input.v[i] = path_table_[k].v * delta_[i];
      limiter::Limits fast;
      st = limits.limits(input, &fast);
      path_fast_table_[k] = along_path(&fast);
      path_fast_table_[k].v = path_table_[k].v;
    }
    if (st != limiter::Status::kOk) {
      status_ = PtpStatus::kLimiterFailed;
      error_ = std::string(limits.name()) + " limiter: " + limiter::to_string(st) + " at path point " +
               std::to_string(k);
      return;
    }
    const PathLimits weakest_here = weaker(path_table_[k], path_fast_table_[k]);
    weakest_ = k == 0 ? weakest_here : weaker(weakest_, weakest_here);
  }
}

PtpMotion::PathLimits PtpMotion::path_limits(double s, double v) const {
  const int n = static_cast<int>(path_table_.size());
  const double x = std::clamp(s, 0.0, 1.0) * (n - 1);
  const int k = std::min(static_cast<int>(x), n - 2);
  const double w = x - k;
  const auto at = [&](const std::vector<PathLimits>& table) {
    const PathLimits& p = table[k];
    const PathLimits& q = table[k + 1];
    return PathLimits{p.v + w * (q.v - p.v), p.a_pos + w * (q.a_pos - p.a_pos), p.a_neg + w * (q.a_neg - p.a_neg),
                      p.j + w * (q.j - p.j)};
  };
  const PathLimits rest = at(path_table_), fast = at(path_fast_table_);
  const double share = std::clamp(std::abs(v) / rest.v, 0.0, 1.0);
  return {rest.v, rest.a_pos + share * (fast.a_pos - rest.a_pos), rest.a_neg + share * (fast.a_neg - rest.a_neg),
          rest.j + share * (fast.j - rest.j)};
}

double PtpMotion::braking_stop(double s, double v, double a) const {
  const double dt = options_.cycle / options_.pieces;
  PathState x{s, v, a};
  for (int step = 0; step < 100000; ++step) {
    const PathLimits lim = path_limits(x.s, x.v);
    // Rest, up to rounding (a velocity of 1e-20 would otherwise never end).
    if (x.v <= 1e-12 * lim.v) return x.s;
    const double u = braking_jerk(x.s, x.v, x.a, lim);
    // Less velocity left than one piece of braking jerk removes: it stops within
    // about a piece, a few nanometres on.
    if (u == 0 && x.a >= 0) return x.s + x.v * dt;
    x = propagate(x, u, dt);
  }
  return kInf;
}

bool PtpMotion::try_landing() {
  const double dt = options_.cycle / options_.pieces;
  const PathLimits lim = path_limits(s_, v_);
  const double horizon = kMaxLandingCycles * dt;
  if (1 - s_ > v_ * horizon + std::abs(a_) * horizon * horizon / 2 + lim.j * horizon * horizon * horizon / 6)
    return false;
  for (int n = 3; n <= kMaxLandingCycles; ++n) {
    // Final state after n cycles is linear in the jerks: G u = r (rows: a, v, s).
    double g[3][kMaxLandingCycles];
    for (int i = 0; i < n; ++i) {
      const double m = n - 1 - i;  // cycles left after cycle i
      g[0][i] = dt;
      g[1][i] = dt * dt * (m + 0.5);
      g[2][i] = dt * dt * dt * (m * m / 2 + m / 2 + 1.0 / 6);
    }
    const double r[3] = {-a_, -v_ - n * a_ * dt, 1 - s_ - n * v_ * dt - a_ * n * n * dt * dt / 2};
    // Minimum-norm solution u = G^T (G G^T)^-1 r.
    double h[3][3];
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        h[p][q] = 0;
        for (int i = 0; i < n; ++i) h[p][q] += g[p][i] * g[q][i];
      }
    const double det = h[0][0] * (h[1][1] * h[2][2] - h[1][2] * h[2][1]) -
                       h[0][1] * (h[1][0] * h[2][2] - h[1][2] * h[2][0]) +
                       h[0][2] * (h[1][0] * h[2][1] - h[1][1] * h[2][0]);
    if (std::abs(det) < 1e-300) continue;
    double inv[3][3];
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) {
        const int p1 = (q + 1) % 3, p2 = (q + 2) % 3, q1 = (p + 1) % 3, q2 = (p + 2) % 3;
        inv[p][q] = (h[p1][q1] * h[p2][q2] - h[p1][q2] * h[p2][q1]) / det;
      }
    double y[3];
    for (int p = 0; p < 3; ++p) y[p] = inv[p][0] * r[0] + inv[p][1] * r[1] + inv[p][2] * r[2];
    landing_.clear();
    bool feasible = true;
    PathState x{s_, v_, a_};
    for (int i = 0; i < n && feasible; ++i) {
      const double u = g[0][i] * y[0] + g[1][i] * y[1] + g[2][i] * y[2];
      // The limits at the fastest the piece gets.
      const PathLimits here = path_limits(x.s, x.v + std::max(0.0, x.a) * dt);
      feasible = std::abs(u) <= here.j * (1 + 1e-9);
      x = propagate(x, u, dt);
      feasible = feasible && x.a <= here.a_pos * (1 + 1e-9) && -x.a <= here.a_neg * (1 + 1e-9) &&
                 x.v >= -1e-9 * lim.v && x.v <= here.v * (1 + 1e-9);
      landing_.push_back(u);
    }
    if (feasible) {
      landing_next_ = 0;
      landing_active_ = true;
      return true;
    }
  }
  landing_.clear();
  return false;
}

PtpStatus PtpMotion::step(CycleSetpoint* out) {
  if (status_ != PtpStatus::kOk) return status_;
  if (finished_) {
    *out = CycleSetpoint::rest(target_, options_.cycle);
    return PtpStatus::kFinished;
  }
  out->pieces = options_.pieces;
  out->piece_duration = options_.cycle / options_.pieces;
  for (int i = 0; i < kAxes; ++i) out->axis[i] = {start_[i] + s_ * delta_[i], v_ * delta_[i], a_ * delta_[i], 0};
  for (int k = 0; k < options_.pieces; ++k) {
    // After landing, the remaining pieces of the cycle hold the target.
    const double u = finished_ ? 0.0 : next_jerk();
    for (int i = 0; i < kAxes; ++i) out->jerk[k][i] = u * delta_[i];
  }
  for (int i = 0; i < kAxes; ++i) out->axis[i].j = out->jerk[0][i];
  return PtpStatus::kOk;
}

double PtpMotion::braking_jerk(double s, double v, double a, const PathLimits& lim) const {
  const double dt = options_.cycle / options_.pieces;
  // The braking limit where the piece ends, since the acceleration reached must
  // hold there.
  const double a_neg_next = path_limits(s + v * dt, v + std::max(0.0, a) * dt).a_neg;
  // Ramp the acceleration down (to at most the braking limit) ...
  const double u_down = std::max(-lim.j, (-a_neg_next - a) / dt);
  const PathState down = propagate({s, v, a}, u_down, dt);
  // ... unless ramping it back to zero from there would already reverse the motion.
  if (down.a < 0 && down.v - down.a * down.a / (2 * lim.j) < 0) return std::min(lim.j, -a / dt);
  return u_down;
}

bool PtpMotion::far_from_braking(double s, double v, double a) const {
  // An upper bound on the braking distance: the weakest limits anywhere on the path
  // (lower limits only lengthen a stop), continuous time, plus two cycles of slack
  // for the discrete steps. First a > 0 is ramped down, then v_top is braked.
  const double ap = std::max(a, 0.0);
  const double v_top = v + ap * ap / (2 * weakest_.j);
  const double ramp = v_top * ap / weakest_.j;
  const double A = weakest_.a_neg, J = weakest_.j;
  const double brake = v_top >= A * A / J ? v_top * (v_top / A + A / J) / 2 : v_top * std::sqrt(v_top / J);
  return 1.0 - s > ramp + brake + 2 * options_.cycle * v_top;
}

double PtpMotion::next_jerk() {
  const double dt = options_.cycle / options_.pieces;
  double u;
  if (landing_active_ || try_landing()) {
    u = landing_[landing_next_++];
  } else if (braking_ && v_ > 0) {
    // Committed: the braking manoeuvre that was simulated, piece by piece.
    u = braking_jerk(s_, v_, a_, path_limits(s_, v_));
  } else {
    // A braking manoeuvre that came to rest short of the target (the limits
    // along the rest of the path are higher than the ones it was simulated
    // under, or rounding took the last of the velocity) is over: from here the
    // motion goes on towards the target. Braking on with no velocity left held
    // a = 0 and crept backwards for ever.
    braking_ = false;
    const PathLimits lim = path_limits(s_, v_);
    const PathState x{s_, v_, a_};
    // The acceleration may only be as high as still lets it ramp down to zero
    // exactly at the velocity limit: a <= sqrt(2 J (V - v)). Following that curve
    // needs jerk -J; at the limit it holds a = 0 without chattering.
    const double v_next = v_ + a_ * dt;
    const double a_cruise = std::sqrt(2 * lim.j * std::max(0.0, lim.v - v_next));
    const double u_vmax = 2 * (lim.v - v_next) / (dt * dt);  // next v <= V
    double u_velocity = std::min((a_cruise - a_) / dt, u_vmax);
    // Close to the limit, two pieces land exactly on v = V, a = 0 (one piece cannot
    // meet both, and would chatter around the limit).
    const double u1 = (lim.v - v_ - 1.5 * a_ * dt) / (dt * dt), u2 = -a_ / dt - u1;
    if (std::abs(u1) <= lim.j && std::abs(u2) <= lim.j) u_velocity = u1;
    const PathLimits ahead = path_limits(s_ + v_ * dt, v_ + std::max(0.0, a_) * dt);  // where this piece ends
    double u_hi = std::min({lim.j, (ahead.a_pos - a_) / dt, u_velocity});
    double u_lo = std::max(-lim.j, (-ahead.a_neg - a_) / dt);
    if (u_lo > u_hi) u_lo = u_hi = std::clamp(u_hi, -lim.j, lim.j);  // a limit fell below |a|
    auto stops_in_time = [&](double jerk) {
      const PathState next = propagate(x, jerk, dt);
      return far_from_braking(next.s, next.v, next.a) || braking_stop(next.s, next.v, next.a) <= 1.0;
    };
    if (stops_in_time(u_hi)) {
      u = u_hi;
    } else if (!stops_in_time(u_lo)) {
      u = u_lo;
      braking_ = true;
    } else {
      double lo = u_lo, hi = u_hi;
      for (int it = 0; it < kBisections; ++it) {
        const double mid = 0.5 * (lo + hi);
        (stops_in_time(mid) ? lo : hi) = mid;
      }
      u = lo;
      braking_ = true;
    }
  }
  const PathState next = propagate({s_, v_, a_}, u, dt);
  s_ = next.s;
  v_ = next.v;
  a_ = next.a;
  if (landing_active_ && landing_next_ == landing_.size()) {
    // The landing solved for exactly this state; remove rounding.
    s_ = 1;
    v_ = a_ = 0;
    finished_ = true;
  }
  return u;
}

}  // namespace twin::sim
