// The RSI sensor client from the installed package: a motion given by its start
// and target alone, as on a real cell. What only the twin knows (oracle bounds)
// is refused in one line; real bounds come from the learned models, whose folder
// a missing model names. Exit 0 when both hold.
#include <cstdio>
#include <stdexcept>
#include <string>

#include "twin/closed_loop/sensor_client.hpp"

namespace {

std::string refusal(twin::app::BoundsKind bounds) {
  twin::app::ClosedLoopSpec spec;
  spec.motion.joints = {0};
  spec.bounds = bounds;
  spec.model_dir = "no-models-here";
  twin::app::PlannedMotion motion;
  motion.target[0] = 0.5;
  try {
    twin::app::StreamingPlanner plan(twin::models::load_default_robot(), spec, motion);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

int main() {
  const std::string oracle = refusal(twin::app::BoundsKind::kOracle), real = refusal(twin::app::BoundsKind::kReal);
  std::printf("oracle: %s\nreal: %s\n", oracle.c_str(), real.c_str());
  return oracle.find("needs the twin") != std::string::npos && real.find("no-models-here") != std::string::npos ? 0 : 1;
}
