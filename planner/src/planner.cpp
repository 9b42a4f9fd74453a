#include "twin/planner/planner.hpp"

namespace twin::planner {

const char* to_string(Result result) {
  switch (result) {
    case Result::kWorking: return "working";
    case Result::kFinished: return "finished";
    case Result::kInfeasible: return "infeasible";
    case Result::kInvalidInput: return "invalid input";
    case Result::kBoundsFailed: return "bounds source failed";
  }
  return "unknown";
}

AxisState integrate(const AxisState& x, double snap, double dt) {
  const double dt2 = dt * dt, dt3 = dt2 * dt, dt4 = dt3 * dt;
  return {x.q + x.v * dt + x.a * dt2 / 2 + x.j * dt3 / 6 + snap * dt4 / 24,
          x.v + x.a * dt + x.j * dt2 / 2 + snap * dt3 / 6, x.a + x.j * dt + snap * dt2 / 2, x.j + snap * dt};
}

}  // namespace twin::planner
