#include "twin/closed_loop/endpoints.hpp"

#include "twin/closed_loop/model_store.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/program.hpp"

namespace twin::closed_loop {

void drive_on_twin(app::DriveOptions* o, const std::string& program_file) {
  const models::RobotDescription robot = models::load_default_robot();
  app::ClosedLoopSpec models_for = o->spec;
  if (program_file.empty()) {
    app::validate(o->spec, robot);
  } else {
    app::validate(o->spec);
    o->program = sim::read_program(program_file, robot);
    models_for.motion.joints = o->program->moving_axes();
  }
  o->plan_motion = [robot](const app::ClosedLoopSpec& spec) { return app::twin_motion(robot, spec); };
  o->check();
  require_models(models_for);
  if (o->program)
    o->program_yardstick_s = app::controller_program_time(robot, *o->program, o->spec.motion.truth, o->spec.motion.seed);
}

}  // namespace twin::closed_loop
