// Plans A1 from 0 to 1 rad with safe-brake under constant limits of its own and
// checks that it lands on the target at rest. Exit 0 when it does.
#include <cmath>
#include <cstdio>

#include "twin/planner/safe_brake.hpp"

namespace {

using twin::core::Status;

class ConstantLimits final : public twin::planner::BoundsSource {
 public:
  Status next_bounds(const twin::planner::State&, int, twin::planner::Bounds*) override {
    return Status::kOutsideModel;
  }
  Status limits(const twin::core::JointVector&, const twin::core::JointVector&, twin::core::Limits* out) override {
    for (auto& axis : out->axis) axis = {2.0, 5.0, 5.0, 40.0};  // rad/s, rad/s^2, rad/s^3
    return Status::kOk;
  }
};

}  // namespace

int main() {
  using namespace twin::planner;
  InputParameter input;
  input.active[0] = true;
  input.target[0] = 1.0;
  input.max_velocity.fill(2.0);
  ConstantLimits limits;
  SafeBrakePlanner planner;
  Result result = planner.begin(input, limits);
  OutputParameter out;
  int cycles = 0;
  while (result == Result::kWorking && cycles < 10000) {
    result = planner.step(input, limits, &out);
    input.current = out.next;
    ++cycles;
  }
  const double error = std::abs(out.next[0].q - input.target[0]);
  std::printf("%s after %d cycles (%s), A1 %.9f rad, %.3g from the target, at %.3g rad/s\n", to_string(result),
              cycles, twin::core::axis_name(0), out.next[0].q, error, out.next[0].v);
  return result == Result::kFinished && error < 1e-9 && std::abs(out.next[0].v) < 1e-9 ? 0 : 1;
}
