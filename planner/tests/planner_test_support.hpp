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

}  // namespace twin::planner
