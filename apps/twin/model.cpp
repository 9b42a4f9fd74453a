// twin model: the MJCF for a payload, and the reference Limiter's limits at a pose.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/models/robot.hpp"

namespace twin::app {

void register_model(CLI::App& app) {
  auto* cmd = app.add_subcommand("model", "write the MJCF for a payload; print the reference limits at a pose");
  struct Options {
    MotionOptions motion;
    std::string mjcf;
    bool json = false;
  };
  auto* o = new Options;
  add_motion_options(cmd, &o->motion);
  cmd->add_option("--mjcf", o->mjcf, "write the MJCF (robot + payload) to this file");
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("model", [&] {
      finish_motion_options(&o->motion);
      const models::RobotDescription robot = models::load_default_robot();
      sim::JointVector start, target;
      sim::validate(robot, o->motion.spec, &start, &target);
      const models::Payload payload = models::barbell_payload(o->motion.spec.payload_kg, o->motion.spec.disc_offset_m);
      const std::string mjcf = models::make_mjcf(robot, payload);
      if (!o->mjcf.empty()) limiter::write_file_atomically(o->mjcf, mjcf);
      const models::ModelPtr model = models::compile_mjcf(models::make_mjcf(robot, payload, {0.001, false}));
      limiter::ReferenceLimiter reference(model.get(), robot);
      limiter::LimiterInput input;
      input.q = start;
      limiter::Limits limits;
      const limiter::Status st = reference.limits(input, &limits);
      nlohmann::json axes = nlohmann::json::object();
      if (!o->json) std::printf("reference limits at the start pose (%s), payload %g kg:\n", limiter::to_string(st),
                                o->motion.spec.payload_kg);
      for (int i = 0; i < models::kAxes; ++i) {
        const auto& l = limits.axis[i];
        const double k = models::kuka_per_si(i);
        axes[models::axis_name(i)] = {{"v", l.velocity * k}, {"a_pos", l.accel_pos * k}, {"a_neg", l.accel_neg * k},
                                      {"j", l.jerk * k}, {"inertia", reference.last_physics().inertia[i]},
                                      {"gravity", reference.last_physics().gravity[i]}};
        if (!o->json)
          std::printf("  %s  v %8.2f  a+ %8.1f  a- %8.1f  j %9.0f   (M_ii %.1f, g %.0f)\n", models::axis_name(i),
                      l.velocity * k, l.accel_pos * k, l.accel_neg * k, l.jerk * k,
                      reference.last_physics().inertia[i], reference.last_physics().gravity[i]);
      }
      if (o->json)
        std::cout << nlohmann::json{{"status", limiter::to_string(st)}, {"limits", axes}, {"mjcf", o->mjcf}}.dump()
                  << std::endl;
    });
  });
}

}  // namespace twin::app
