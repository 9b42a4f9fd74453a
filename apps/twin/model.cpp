// twin model: the MJCF for a payload, the reference Limiter's limits at a pose,
// and what a Limiter (--limiter) allows for the motion against what the reference
// allows along its path.
#include <algorithm>
#include <filesystem>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/cell.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {
namespace fs = std::filesystem;
namespace {

// Poses along the motion at which the reference is asked (start and target included).
constexpr int kPathPoses = 17;

nlohmann::json limits_json(const limiter::AxisLimits& l, int axis) {
  const double k = models::kuka_per_si(axis);
  return {{"v", l.velocity * k}, {"a_pos", l.accel_pos * k}, {"a_neg", l.accel_neg * k}, {"j", l.jerk * k}};
}

void print_limits(const char* label, const limiter::AxisLimits& l, int axis) {
  const double k = models::kuka_per_si(axis);
  std::printf("  %s %-28s v %8.2f  a+ %8.1f  a- %8.1f  j %9.0f\n", models::axis_name(axis), label, l.velocity * k,
              l.accel_pos * k, l.accel_neg * k, l.jerk * k);
}

// The chosen Limiter's limits for the motion start -> target beside the
// reference's smallest along the straight joint path: a learned Limiter above the
// latter lets a planner that trusts it run into the monitor.
nlohmann::json motion_limits(const std::string& spec, const models::RobotDescription& robot,
                             const models::Payload& payload, const sim::JointVector& start,
                             const sim::JointVector& target, limiter::Limiter* reference, bool print) {
  sim::Truth chosen_side(sim::parse_truth(spec, "--limiter"), robot, payload);
  limiter::Limiter* chosen = &chosen_side.limiter();
  if (const limiter::Status st = chosen->begin_motion(start, target); st != limiter::Status::kOk)
    throw std::runtime_error("--limiter " + spec + ": " + limiter::to_string(st) + " for this motion");
  limiter::Limits smallest, allowed;
  limiter::LimiterInput input;
  for (int k = 0; k < kPathPoses; ++k) {
    const double f = static_cast<double>(k) / (kPathPoses - 1);
    for (int i = 0; i < models::kAxes; ++i) input.q[i] = start[i] + f * (target[i] - start[i]);
    limiter::Limits at, ours;
    if (const limiter::Status st = reference->limits(input, &at); st != limiter::Status::kOk)
      throw std::runtime_error(std::string("the truth's Limiter: ") + limiter::to_string(st) + " along the motion");
    if (const limiter::Status st = chosen->limits(input, &ours); st != limiter::Status::kOk)
      throw std::runtime_error("--limiter " + spec + ": " + limiter::to_string(st) + " along the motion");
    for (int i = 0; i < models::kAxes; ++i) {
      limiter::AxisLimits& low = smallest.axis[i];
      limiter::AxisLimits& mine = allowed.axis[i];
      const auto take = [k](double* into, double value) { *into = k == 0 ? value : std::min(*into, value); };
      take(&low.velocity, at.axis[i].velocity), take(&low.accel_pos, at.axis[i].accel_pos);
      take(&low.accel_neg, at.axis[i].accel_neg), take(&low.jerk, at.axis[i].jerk);
      take(&mine.velocity, ours.axis[i].velocity), take(&mine.accel_pos, ours.axis[i].accel_pos);
      take(&mine.accel_neg, ours.axis[i].accel_neg), take(&mine.jerk, ours.axis[i].jerk);
    }
  }
  if (print) std::printf("for the motion, %s against the reference's smallest along the path:\n", spec.c_str());
  nlohmann::json axes = nlohmann::json::object();
  for (int i = 0; i < models::kAxes; ++i) {
    if (std::abs(target[i] - start[i]) < 1e-12) continue;
    axes[models::axis_name(i)] = {{"limiter", limits_json(allowed.axis[i], i)},
                                  {"reference_along_path", limits_json(smallest.axis[i], i)}};
    if (print) {
      print_limits(spec.c_str(), allowed.axis[i], i);
      print_limits("reference, along the path", smallest.axis[i], i);
    }
  }
  return axes;
}

}  // namespace

void register_model(CLI::App& app) {
  auto* cmd = app.add_subcommand("model", "write the MJCF for a payload; print the reference limits at a pose");
  struct Options {
    MotionOptions motion;
    std::string mjcf;
    std::string truth = "reference";
    bool json = false;
  };
  auto* o = new Options;
  add_motion_options(cmd, &o->motion, kWithLimiter);
  cmd->add_option("--truth", o->truth,
                  "the cell whose limits are printed: reference or cell:FILE (twin cell); --limiter is compared to it")
      ->capture_default_str();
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
      const sim::TruthSpec truth_spec = sim::parse_truth(o->truth);
      if (truth_spec.kind == sim::TruthSpec::Kind::kLearned)
        throw std::invalid_argument("--truth: expected reference or cell:FILE (a learned Limiter goes in --limiter)");
      sim::Truth truth(truth_spec, robot, payload);
      auto& reference = static_cast<limiter::ReferenceLimiter&>(truth.limiter());
      limiter::LimiterInput input;
      input.q = start;
      limiter::Limits limits;
      const limiter::Status st = reference.limits(input, &limits);
      nlohmann::json axes = nlohmann::json::object();
      if (!o->json)
        std::printf("%s limits at the start pose (%s), payload %g kg:\n", truth_spec.key.c_str(), limiter::to_string(st),
                    o->motion.spec.payload_kg);
      for (int i = 0; i < models::kAxes; ++i) {
        const auto& l = limits.axis[i];
        const double k = models::kuka_per_si(i);
        axes[models::axis_name(i)] = limits_json(l, i);
        axes[models::axis_name(i)]["inertia"] = reference.last_physics().inertia[i];
        axes[models::axis_name(i)]["gravity"] = reference.last_physics().gravity[i];
        if (!o->json)
          std::printf("  %s  v %8.2f  a+ %8.1f  a- %8.1f  j %9.0f   (M_ii %.1f, g %.0f)\n", models::axis_name(i),
                      l.velocity * k, l.accel_pos * k, l.accel_neg * k, l.jerk * k,
                      reference.last_physics().inertia[i], reference.last_physics().gravity[i]);
      }
      const nlohmann::json motion =
          motion_limits(o->motion.spec.limiter, robot, payload, start, target, &reference, !o->json);
      if (o->json)
        std::cout << nlohmann::json{{"status", limiter::to_string(st)}, {"truth", truth_spec.key}, {"limits", axes},
                                    {"motion", motion},
                                    {"mjcf", o->mjcf}}
                         .dump()
                  << std::endl;
    });
  });
}

void register_cell(CLI::App& app) {
  auto* cmd = app.add_subcommand("cell", "draw a random cell (a truth unlike the nominal model) or check a cell file");
  struct Options {
    std::uint64_t seed = 0;
    double spread = 0.1;
    std::string out, check;
    bool json = false;
  };
  auto* o = new Options;
  auto* random = cmd->add_option("--random", o->seed, "draw a cell with this seed (the same seed, the same bytes)");
  cmd->add_option("--spread", o->spread, "how far from nominal: scales within 1 +- S (0..0.5)")->capture_default_str();
  cmd->add_option("--out", o->out, "write the drawn cell here (never over an existing file)");
  auto* check = cmd->add_option("--check", o->check, "read a cell file, print its key (its hash) and canonical form");
  random->excludes(check);
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o, random, check] {
    guarded("cell", [&] {
      sim::Cell cell;
      if (random->count() > 0) {
        if (o->out.empty()) throw std::invalid_argument("--out: required with --random");
        if (fs::exists(o->out)) throw std::invalid_argument("--out: " + o->out + " exists; it is not overwritten");
        cell = sim::random_cell(o->seed, o->spread);
        limiter::write_file_atomically(o->out, sim::write_cell(cell));
      } else if (check->count() > 0) {
        if (!o->out.empty()) throw std::invalid_argument("--out: only with --random");
        cell = sim::read_cell(o->check);
        if (!o->json) std::fputs(sim::write_cell(cell).c_str(), stdout);
      } else {
        throw std::invalid_argument("expected --random SEED --out FILE or --check FILE");
      }
      const std::string key = "cell:" + sim::cell_hash(cell);
      if (o->json)
        std::cout << nlohmann::json{{"key", key}, {"file", random->count() ? o->out : o->check}}.dump() << std::endl;
      else if (random->count())
        std::printf("cell: %s written (%s, spread %g, seed %llu)\n", o->out.c_str(), key.c_str(), o->spread,
                    static_cast<unsigned long long>(o->seed));
    });
  });
}

}  // namespace twin::app
