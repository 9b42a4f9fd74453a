// A bounds source that says why it failed.
//
// A planner's Result says only that its bounds source failed (kBoundsFailed): a
// learned model that cannot answer at some pose then looks like a robot that
// never moved, for no reason. WatchedBounds forwards every call to the source it
// watches and keeps the last one that failed (the one the planner gave up on),
// with the state it was asked at, so that the caller can name it once the
// planner is out of the way. An answer the planner cannot use is a failure too,
// though its status is kOk: a limit that is not finite and > 0 (a model's jerk
// of 0), or a bound that is not finite. No allocation, no exception: it sits on the 4 ms path.
#pragma once

#include <array>
#include <cmath>

#include "twin/planner/planner.hpp"

namespace twin::planner {

struct BoundsFailure {
  bool failed = false;
  limiter::Status status = limiter::Status::kOk;  // kOk: the call answered, with `value` unusable
  const char* call = "";  // "begin_motion", "limits" or "next_bounds"
  JointVector q{}, v{};   // SI: the pose and velocity asked at (begin_motion: start, and zero)
  int axis = -1;          // with status kOk: the axis, quantity and value (SI) that cannot be used
  const char* quantity = "";
  int order = 0;          // its time derivative: 1 velocity, 2 acceleration, 3 jerk
  double value = 0;
};

class WatchedBounds final : public BoundsSource {
 public:
  // Only the axes in `moving` are checked for unusable values: a held axis's
  // limits are no planner's concern.
  explicit WatchedBounds(BoundsSource& source, const std::array<bool, kAxes>& moving = all_axes())
      : source_(source), moving_(moving) {}

  limiter::Status next_bounds(const State& state, int steps_ahead, Bounds* out) override {
    const limiter::Status st = source_.next_bounds(state, steps_ahead, out);
    const int bad = st == limiter::Status::kOk ? first_bad_bound(*out) : -1;
    if (st != limiter::Status::kOk || bad >= 0) {
      JointVector q, v;
      for (int i = 0; i < kAxes; ++i) q[i] = state[i].q, v[i] = state[i].v;
      keep(st, "next_bounds", q, v);
      if (bad >= 0) unusable(bad / 3, kBoundNames[bad % 3], 1 + bad % 3, bound_value((*out)[bad / 3], bad % 3));
    }
    return st;
  }
  limiter::Status begin_motion(const JointVector& start, const JointVector& target) override {
    const limiter::Status st = source_.begin_motion(start, target);
    if (st != limiter::Status::kOk) keep(st, "begin_motion", start, JointVector{});
    return st;
  }
  limiter::Status limits(const JointVector& q, const JointVector& v, limiter::Limits* out) override {
    const limiter::Status st = source_.limits(q, v, out);
    const int bad = st == limiter::Status::kOk ? first_bad_limit(*out) : -1;
    if (st != limiter::Status::kOk || bad >= 0) keep(st, "limits", q, v);
    if (bad >= 0) unusable(bad / 4, kLimitNames[bad % 4], kLimitOrders[bad % 4], limit_value(out->axis[bad / 4], bad % 4));
    return st;
  }

  // The last call that failed (failed = false: none has).
  const BoundsFailure& last_failure() const { return failure_; }

 private:
  static constexpr const char* kLimitNames[4] = {"velocity", "acceleration (+)", "acceleration (-)", "jerk"};
  static constexpr int kLimitOrders[4] = {1, 2, 2, 3};
  static constexpr const char* kBoundNames[3] = {"velocity", "acceleration", "jerk"};
  static double limit_value(const limiter::AxisLimits& l, int k) {
    return k == 0 ? l.velocity : k == 1 ? l.accel_pos : k == 2 ? l.accel_neg : l.jerk;
  }
  static double bound_value(const StepBounds& b, int k) { return k == 0 ? b.v : k == 1 ? b.a : b.j; }
  // axis * 4 + quantity of the first limit that is not finite and > 0; -1: none.
  int first_bad_limit(const limiter::Limits& l) const {
    for (int i = 0; i < kAxes; ++i)
      for (int k = 0; k < 4 && moving_[i]; ++k)
        if (!(limit_value(l.axis[i], k) > 0 && limit_value(l.axis[i], k) < HUGE_VAL)) return i * 4 + k;
    return -1;
  }
  // axis * 3 + quantity of the first bound that is not finite; -1: none.
  int first_bad_bound(const Bounds& b) const {
    for (int i = 0; i < kAxes; ++i)
      for (int k = 0; k < 3 && moving_[i]; ++k)
        if (!std::isfinite(bound_value(b[i], k))) return i * 3 + k;
    return -1;
  }
  static std::array<bool, kAxes> all_axes() {
    std::array<bool, kAxes> all;
    all.fill(true);
    return all;
  }
  void keep(limiter::Status status, const char* call, const JointVector& q, const JointVector& v) {
    failure_ = {true, status, call, q, v, -1, "", 0, 0};
  }
  void unusable(int axis, const char* quantity, int order, double value) {
    failure_.axis = axis;
    failure_.quantity = quantity;
    failure_.order = order;
    failure_.value = value;
  }

  BoundsSource& source_;
  std::array<bool, kAxes> moving_;
  BoundsFailure failure_;
};

}  // namespace twin::planner
