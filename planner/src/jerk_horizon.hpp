// What both receding horizons on Ceres (ceres-horizon on safe-brake's path, and
// on a moving target) share: `n` cycles of constant jerk from a state, every
// state after them linear in the jerks, so that their Jacobians are written out
// (no autodiff, nothing allocated in Evaluate).
#pragma once

#include <ceres/solver.h>

#include <algorithm>
#include <array>
#include <vector>

#include "constant_jerk.hpp"

namespace twin::planner::detail {

struct JerkHorizon {
  // `jerks` jerks, each held for `hold` cycles: a horizon of jerks * hold cycles
  // at the cost of `jerks` unknowns (move blocking).
  explicit JerkHorizon(int jerks, int hold = 1)
      : n(jerks), hold(hold), steps(jerks * hold), slope(steps * jerks), q(steps), v(steps), a(steps) {}

  void set_cycle(double t) {
    dt = t;
    // effect[m]: the state m cycles after a unit jerk held for one cycle.
    std::vector<std::array<double, 3>> effect(steps);
    JerkState x = advance({0, 0, 0}, 1, dt);
    for (int m = 0; m < steps; ++m) {
      effect[m] = {x.q, x.v, x.a};
      x = advance(x, 0, dt);
    }
    // slope[k n + i]: d(state after cycle k) / d(jerk i), the cycles it is held up to k.
    for (int k = 0; k < steps; ++k)
      for (int i = 0; i < n; ++i) {
        std::array<double, 3>& d = slope[k * n + i];
        d = {0, 0, 0};
        for (int c = i * hold; c < (i + 1) * hold && c <= k; ++c)
          for (int r = 0; r < 3; ++r) d[r] += effect[k - c][r];
      }
  }

  // The states after each cycle (into q, v, a) from x0 under `jerks`.
  void roll_out(const JerkState& x0, const double* jerks) const {
    JerkState x = x0;
    for (int k = 0; k < steps; ++k) {
      x = advance(x, jerks[k / hold], dt);
      q[k] = x.q, v[k] = x.v, a[k] = x.a;
    }
  }

  // Row `row` of a Jacobian over the n jerks (row-major, `jac` may be null) gets
  // d/du_i of (cq q_k + cv v_k + ca a_k) for the jerks i up to cycle k.
  void chain(double* jac, int row, int k, double cq, double cv, double ca) const {
    if (!jac) return;
    for (int i = 0; i <= k / hold; ++i) {
      const std::array<double, 3>& d = slope[k * n + i];
      jac[row * n + i] = cq * d[0] + cv * d[1] + ca * d[2];
    }
  }

  const int n, hold, steps;
  double dt = 0.004;
  std::vector<std::array<double, 3>> slope;
  mutable std::vector<double> q, v, a;  // the last roll-out, a state per cycle
};

// The warm start for the next cycle: the solution a cycle on, its last jerk held.
inline void shift_warm_start(std::vector<double>* u) {
  std::rotate(u->begin(), u->begin() + 1, u->end());
  u->back() = u->size() > 1 ? (*u)[u->size() - 2] : 0;
}

// Ceres's options for a horizon solved every cycle: one thread, silent, the
// iterations capped (a warm start a cycle old is close already).
inline ceres::Solver::Options horizon_solver(int max_iterations) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  solver.max_num_iterations = max_iterations;
  solver.logging_type = ceres::SILENT;
  solver.minimizer_progress_to_stdout = false;
  solver.num_threads = 1;
  solver.function_tolerance = 1e-8;
  solver.parameter_tolerance = 1e-10;
  return solver;
}

}  // namespace twin::planner::detail
