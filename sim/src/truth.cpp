#include "twin/sim/truth.hpp"

#include <algorithm>
#include <stdexcept>

#include "twin/limiter/learned_limiter.hpp"
#include "twin/limiter/reference_limiter.hpp"

namespace twin::sim {

TruthSpec parse_truth(const std::string& text, const std::string& option) {
  TruthSpec spec;
  spec.option = option;
  spec.name = text;
  const auto after = [&](const std::string& prefix) {
    return text.rfind(prefix, 0) == 0 && text.size() > prefix.size() ? text.substr(prefix.size()) : std::string();
  };
  if (text == "reference") {
    spec.key = "reference";
  } else if (const std::string file = after("cell:"); !file.empty()) {
    spec.kind = TruthSpec::Kind::kCell;
    spec.path = file;
    try {
      spec.cell = read_cell(file);
    } catch (const std::exception& e) {
      throw std::invalid_argument(option + " " + text + ": " + e.what());
    }
    spec.key = "cell:" + cell_hash(spec.cell);
  } else if (const std::string dir = after("learned:"); !dir.empty()) {
    spec.kind = TruthSpec::Kind::kLearned;
    spec.path = dir;
    spec.key = text;
    try {
      limiter::load_envelope_set(dir);
    } catch (const std::exception& e) {
      throw std::invalid_argument(option + " " + text + ": " + e.what());
    }
  } else {
    throw std::invalid_argument(option + ": expected reference, cell:FILE or learned:DIR, got \"" + text + "\"");
  }
  return spec;
}

void set_replay_robot(TruthSpec* spec, const std::string& urdf, const std::string& option) {
  if (!urdf.empty() && spec->kind != TruthSpec::Kind::kLearned)
    throw std::invalid_argument(option + ": the model a learned:DIR Limiter's envelopes were trained with, but the "
                                "Limiter here is " + spec->name + " (the twin's physics keep their own model)");
  spec->learner_urdf = urdf;
}

models::RobotDescription cell_robot(const models::RobotDescription& nominal, const Cell& cell) {
  models::RobotDescription robot = nominal;
  for (const std::string& link : cell_link_names()) {
    models::LinkInertialEdit edit;
    if (auto it = cell.link_mass_scale.find(link); it != cell.link_mass_scale.end()) edit.mass_scale = it->second;
    if (auto it = cell.link_inertia_scale.find(link); it != cell.link_inertia_scale.end()) edit.inertia_scale = it->second;
    if (auto it = cell.link_com_shift_m.find(link); it != cell.link_com_shift_m.end()) edit.com_shift = it->second;
    if (edit.mass_scale != 1 || edit.inertia_scale != 1 || !edit.com_shift.isZero()) robot.link_edits[link] = edit;
  }
  for (int i = 0; i < models::kAxes; ++i) {
    robot.axes[i].armature *= cell.armature_scale[i];
    robot.axes[i].damping += cell.friction[i].viscous;
    robot.axes[i].frictionloss += cell.friction[i].coulomb;
  }
  robot.drives.counterbalance_torque *= cell.counterbalance_scale;
  return robot;
}

models::Payload cell_payload(const models::Payload& declared, const Cell& cell) {
  // Errors are in the tool data: a flange declared bare carries nothing.
  if (!(declared.mass > 0) || (cell.payload_mass_error_kg == 0 && cell.payload_com_error_m.isZero())) return declared;
  models::Payload real = declared;
  // A light tool declared much too heavy weighs nothing, not less.
  real.mass = std::max(0.0, declared.mass + cell.payload_mass_error_kg);
  real.com = declared.com + cell.payload_com_error_m;
  // The same shape, heavier or lighter: the inertia about the CoM scales with the mass.
  real.inertia_com = declared.inertia_com * (real.mass / declared.mass);
  return real;
}

namespace {

limiter::ReferenceLimiter::Options limiter_options(const Cell& cell) {
  limiter::ReferenceLimiter::Options options;
  options.effort_share = cell.effort_share;
  options.gravity_credit = cell.gravity_credit;
  options.torque_speed_derating = cell.torque_speed_derating;
  return options;
}

}  // namespace

Truth::Truth(const TruthSpec& spec, const models::RobotDescription& nominal, const models::Payload& declared,
             const TwinOptions& twin_options)
    : spec_(spec), nominal_(nominal), declared_(declared) {
  if (spec.kind == TruthSpec::Kind::kCell)
    twin_ = std::make_unique<Twin>(cell_robot(nominal, spec.cell), cell_payload(declared, spec.cell), twin_options);
  else
    twin_ = std::make_unique<Twin>(nominal, declared, twin_options);
  limiter_ = make_limiter();
}

Truth::~Truth() = default;

std::unique_ptr<limiter::Limiter> Truth::make_limiter() const {
  if (spec_.kind == TruthSpec::Kind::kLearned) {
    try {
      // A replayed cell's envelope, keyed as the learner keys it: the model it
      // was trained with and the declared tool.
      const models::RobotDescription learner =
          spec_.learner_urdf.empty() ? nominal_ : models::load_learner_robot(spec_.learner_urdf);
      return std::make_unique<limiter::LearnedLimiter>(learner, declared_, limiter::load_envelope_set(spec_.path));
    } catch (const std::exception& e) {
      throw std::invalid_argument(spec_.option + " " + spec_.key + ": " + e.what());
    }
  }
  // The controller's Limiter works on the real arm with the real tool: its
  // torque limits are the motors', whatever the pendant's load data says.
  return std::make_unique<limiter::ReferenceLimiter>(twin_->model(), twin_->robot(), limiter_options(spec_.cell));
}

void Truth::apply(RsiModeOptions* options) const {
  if (spec_.kind != TruthSpec::Kind::kCell) return;
  options->monitor_jitter = spec_.cell.monitor_jitter;
  options->latency_cycles = spec_.cell.latency_cycles;
}

}  // namespace twin::sim
