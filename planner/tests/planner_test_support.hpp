// What the planner tests share: a Limiter with known limits, the tunable count
// of random property cases, and the monitor's view of a command stream.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "twin/planner/planner.hpp"

namespace twin::planner {

inline int property_count() {
  const char* env = std::getenv("TWIN_PROPERTY_COUNT");
  return env ? std::max(1, std::atoi(env)) : 60;
}

// Limits that change with the pose of the moving axes, and differ by direction;
// with a speed loss, the acceleration and jerk fall linearly with |v| as a
// drive's torque budget does (by that share at the velocity limit).
class PoseLimiter final : public limiter::Limiter {
 public:
  PoseLimiter(double v, double a, double j, double asymmetry, double pose_gain, double speed_loss = 0)
      : v_(v), a_(a), j_(j), asym_(asymmetry), gain_(pose_gain), loss_(speed_loss) {}
  limiter::Status limits(const limiter::LimiterInput& in, limiter::Limits* out) override {
    for (int i = 0; i < kAxes; ++i) {
      const double f = (1 + gain_ * std::sin(in.q[i])) * (1 - loss_ * std::min(1.0, std::abs(in.v[i]) / v_));
      out->axis[i] = {v_, a_ * f, a_ * f * asym_, j_ * f};
    }
    return limiter::Status::kOk;
  }
  const char* name() const override { return "pose"; }

 private:
  double v_, a_, j_, asym_, gain_, loss_;
};

// The largest ratios to the true limits of the finite differences a
// controller's monitor takes of the commands, updated with the newest command.
struct WorstRatios {
  double v = 0, a = 0, j = 0;
  void judge(const std::vector<JointVector>& q, double dt, limiter::Limiter& truth) {
    const size_t n = q.size();
    if (n < 4) return;
    limiter::LimiterInput li;
    li.q = q[n - 1];
    for (int i = 0; i < kAxes; ++i) li.v[i] = (q[n - 1][i] - q[n - 2][i]) / dt;
    limiter::Limits lim, mid;
    truth.limits(li, &lim);
    // The jerk's stencil spans three cycles: judged at the speed in its middle
    // (where limits fall with speed, the last cycle's is up to 10 % off).
    for (int i = 0; i < kAxes; ++i) li.v[i] = (q[n - 2][i] - q[n - 3][i]) / dt;
    truth.limits(li, &mid);
    for (int i = 0; i < kAxes; ++i) {
      const double dv = (q[n - 1][i] - q[n - 2][i]) / dt;
      const double da = (q[n - 1][i] - 2 * q[n - 2][i] + q[n - 3][i]) / (dt * dt);
      const double dj = (q[n - 1][i] - 3 * q[n - 2][i] + 3 * q[n - 3][i] - q[n - 4][i]) / (dt * dt * dt);
      v = std::max(v, std::abs(dv) / lim.axis[i].velocity);
      a = std::max(a, std::abs(da) / lim.axis[i].accel_towards(da));
      j = std::max(j, std::abs(dj) / mid.axis[i].jerk);
    }
  }
};

// The two-axis motion the allocation tests step through.
inline InputParameter two_axis_motion() {
  InputParameter in;
  in.active = {true, true, false, false, false, false, false};
  in.target[0] = 1.2;
  in.target[1] = -0.7;
  return in;
}

// A motion driven by `planner` against `truth` to its end (or 20000 cycles): the
// monitor's worst ratios, the error at the end, and the commanded jerk's RMS
// (over the moving axes, as the planner states it).
struct Outcome {
  Result result = Result::kWorking;
  int cycles = 0;
  double final_error = 0, worst_v = 0, worst_a = 0, worst_j = 0;  // worst ratio to the true limit
  double jerk_rms = 0;
};

inline Outcome drive(Planner& planner, const JointVector& start, const JointVector& target, limiter::Limiter& truth) {
  InputParameter in;
  in.start = start;
  in.target = target;
  for (int i = 0; i < kAxes; ++i) {
    in.active[i] = start[i] != target[i];
    in.current[i].q = start[i];
    in.max_velocity[i] = 3;
  }
  LimiterBounds bounds(truth);
  Outcome o;
  if (planner.begin(in) != Result::kWorking) return o;
  OutputParameter out;
  std::vector<JointVector> q = {start, start, start};
  double jerk_sum = 0;
  while (o.cycles < 20000) {
    o.result = planner.step(in, bounds, &out);
    ++o.cycles;
    JointVector now;
    for (int i = 0; i < kAxes; ++i) now[i] = out.next[i].q, jerk_sum += out.next[i].j * out.next[i].j;
    q.push_back(now);
    in.current = out.next;
    WorstRatios worst;
    worst.judge(q, in.cycle, truth);
    o.worst_v = std::max(o.worst_v, worst.v), o.worst_a = std::max(o.worst_a, worst.a), o.worst_j = std::max(o.worst_j, worst.j);
    if (o.result != Result::kWorking) break;
  }
  for (int i = 0; i < kAxes; ++i) o.final_error = std::max(o.final_error, std::abs(out.next[i].q - target[i]));
  o.jerk_rms = std::sqrt(jerk_sum / std::max(1, o.cycles));
  return o;
}

}  // namespace twin::planner
