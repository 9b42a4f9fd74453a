#include "twin/closed_loop/endpoints.hpp"

#include "twin/closed_loop/model_store.hpp"
#include "twin/closed_loop/target_loop.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/program.hpp"

namespace twin::closed_loop {

void drive_on_twin(app::DriveOptions* o, const std::string& program_file, const std::string& stream_file) {
  const models::RobotDescription robot = models::load_default_robot();
  if (!stream_file.empty()) {
    if (!program_file.empty()) throw std::invalid_argument("--program: not with --target-stream");
    auto stream = std::make_shared<const planner::TargetStream>(read_target_stream(robot, stream_file));
    stream_motion(robot, &o->spec, *stream);  // the spec's axes, start and planner; checked
    o->plan_motion = [robot, stream](const app::ClosedLoopSpec& spec) {
      app::ClosedLoopSpec s = spec;
      return stream_motion(robot, &s, *stream);
    };
    o->client.target_source = stream_target_source(stream);
    o->check();
    require_models(o->spec);
    return;
  }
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
