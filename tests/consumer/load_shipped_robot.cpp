// Loads the shipped robot from models_dir() and compiles its MJCF with the meshes:
// the installed data files are complete and found at run time.
#include <cstdio>
#include <exception>

#include "twin/sim/twin.hpp"

int main() {
  namespace models = twin::models;
  models::install_mujoco_handlers();
  try {
    const models::RobotDescription robot = models::load_default_robot();
    const models::ModelPtr model = models::compile_mjcf(models::make_mjcf(robot, models::barbell_payload(0)));
    std::printf("%s: %d joints, %d meshes\n", models::models_dir().c_str(), model->njnt, model->nmesh);
    return model->njnt == models::kAxes && model->nmesh > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
