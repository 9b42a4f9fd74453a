// One axis, or a path parameter, under a jerk held constant for a time: the step
// both streaming planners (safe-brake, follow) take and check.
#pragma once

namespace twin::planner::detail {

struct JerkState {
  double q, v, a;  // position (or path parameter), velocity, acceleration
};

inline JerkState advance(const JerkState& x, double jerk, double t) {
  return {x.q + x.v * t + x.a * t * t / 2 + jerk * t * t * t / 6, x.v + x.a * t + jerk * t * t / 2, x.a + jerk * t};
}

}  // namespace twin::planner::detail
