#include "twin/sim/experiment.hpp"
#include "twin/sim/truth.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "twin/core/checked_input.hpp"
#include "twin/limiter/learned_limiter.hpp"
#include "twin/sim/noise.hpp"
#include "twin/limiter/reference_limiter.hpp"

namespace twin::sim {
namespace {

// Pose tables 2-5, 2-6 and A-1..A-5 (deg; E1 mm). The A1 "conf2" row prints A2 = 75,
// outside A2's range -140..-5; we read it as -75 (see models/README.md).
const std::vector<PoseDefinition> kPoses = {
    {0, "transp", {-184, -139, 125, -180, -120, 30, -4000}, 184},
    {0, "shorter", {-90, -139, 125, -180, -120, 30, -4000}, 90},
    {0, "conf1", {-180, -70, 110, -180, -50, 30, -4000}, 180},
    {0, "conf2", {-90, -75, 40, -180, -25, 30, -4000}, 90},
    {1, "transp", {0, -135, 130, -180, -120, 30, -4000}, -20},
    {1, "shorter", {0, -80, 130, -180, -120, 30, -4000}, -20},
    {1, "conf1", {0, -135, 48, -180, -35, 30, -4000}, -20},
    {1, "conf2", {20, -90, 30, -180, -110, 30, -4000}, -10},
    {2, "transp", {0, -130, -110, -180, -120, 30, -4000}, 145},
    {2, "shorter", {0, -90, -50, -180, -65, 30, -4000}, 60},
    {2, "conf1", {0, -32, 120, -180, -60, 30, -4000}, -115},
    {2, "conf2", {20, -10, 115, -180, 110, 30, -4000}, -60},
    {3, "transp", {0, -90, 90, -340, -90, 30, -4000}, 340},
    {3, "shorter", {0, -90, 90, -100, -90, 30, -4000}, 100},
    {3, "conf1", {0, -25, 65, -345, -65, 30, -4000}, 345},
    {3, "conf2", {20, -50, 110, -180, -55, 30, -4000}, 180},
    {4, "transp", {0, -90, 110, 0, -120, 30, -4000}, 120},
    {4, "shorter", {0, -90, 110, 0, -60, 30, -4000}, 60},
    {4, "conf1", {0, -15, 25, -180, 110, 30, -4000}, -120},
    {4, "conf2", {20, -50, 60, -5, -90, 30, -4000}, 90},
    {5, "transp", {0, -90, 90, -180, -90, -340, -4000}, 340},
    {5, "shorter", {0, -90, 90, -180, -90, -100, -4000}, 100},
    {5, "conf1", {0, -25, 63, -180, -66, -340, -4000}, 340},
    {5, "conf2", {20, -20, 40, -180, 70, -180, -4000}, 180},
    {6, "transp", {0, -139, 125, -180, -120, 30, -4000}, 0},
    {6, "shorter", {0, -139, 125, -180, -120, 30, -4000}, -3200},
    {6, "conf1", {0, -45, 38, -180, -42, 30, -4000}, 0},
    {6, "conf2", {45, -50, 100, -180, 60, 30, -4000}, -2000},
};

std::string kuka_value(int axis, double kuka) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g %s", kuka, models::is_linear(axis) ? "mm" : "deg");
  return buf;
}

}  // namespace

const std::vector<PoseDefinition>& thesis_poses() { return kPoses; }

const std::vector<std::string>& pose_names() {
  static const std::vector<std::string> names = {"transp", "shorter", "conf1", "conf2"};
  return names;
}

const PoseDefinition* find_pose(int joint, const std::string& name) {
  for (const PoseDefinition& p : kPoses)
    if (p.joint == joint && name == p.name) return &p;
  return nullptr;
}

const std::vector<double>& grid_payloads(const std::string& pose) {
  static const std::vector<double> full = {0, 6, 16, 36, 56, 76, 106, 126, 146, 166, 176};
  static const std::vector<double> sparse = {0, 6, 36, 76, 126, 176};
  static const std::vector<double> none;
  if (pose == "transp" || pose == "conf1") return full;
  if (pose == "shorter" || pose == "conf2") return sparse;
  return none;
}

void validate(const models::RobotDescription& robot, const ExperimentSpec& spec, JointVector* start_out,
              JointVector* target_out) {
  if (spec.joints.empty()) throw std::invalid_argument("--joint: expected at least one of A1..A6, E1");
  for (size_t k = 0; k < spec.joints.size(); ++k) {
    if (spec.joints[k] < 0 || spec.joints[k] >= kAxes)
      throw std::invalid_argument("--joint: expected A1..A6 or E1");
    for (size_t l = 0; l < k; ++l)
      if (spec.joints[l] == spec.joints[k])
        throw std::invalid_argument(std::string("--joint: ") + models::axis_name(spec.joints[k]) + " given twice");
  }
  const PoseDefinition* pose = find_pose(spec.joints[0], spec.pose);
  if (pose == nullptr && spec.start_pose_kuka.empty())
    throw std::invalid_argument("--pose: unknown pose \"" + spec.pose + "\" (expected transp, shorter, conf1 or conf2)");
  if (spec.tool) {
    if (const std::string why = models::check_load_data(*spec.tool); !why.empty())
      throw std::invalid_argument("--tool: " + why);
  } else if (!(spec.payload_kg >= 0 && spec.payload_kg <= 210)) {
    throw std::invalid_argument("--payload: expected 0..210 kg, got " + std::to_string(spec.payload_kg));
  } else if (spec.payload_kg > 0 && spec.payload_kg < 6) {
    throw std::invalid_argument("--payload: expected 0 or 6..210 kg (the barbell alone weighs 6 kg), got " +
                                std::to_string(spec.payload_kg));
  }
  // KUKA's PTP speed levels, as a program step takes them (program.hpp).
  if (const std::string why = core::out_of_range(spec.speed_percent, 1, 100, "%"); !why.empty())
    throw std::invalid_argument("--speed: " + why);
  if (!(spec.disc_offset_m >= 0 && spec.disc_offset_m <= 0.3))
    throw std::invalid_argument("--disc-offset: expected 0..0.3 m (the bar's length), got " +
                                std::to_string(spec.disc_offset_m));
  const size_t n = spec.joints.size();
  if (!spec.start_kuka.empty() && spec.start_kuka.size() != n)
    throw std::invalid_argument("--start: expected " + std::to_string(n) + " values, got " +
                                std::to_string(spec.start_kuka.size()));
  if (!spec.target_kuka.empty() && spec.target_kuka.size() != n)
    throw std::invalid_argument("--target: expected " + std::to_string(n) + " values, got " +
                                std::to_string(spec.target_kuka.size()));
  if (spec.target_kuka.empty() && n > 1)
    throw std::invalid_argument("--target: expected " + std::to_string(n) + " values for a synchronized motion");
  if (!spec.start_pose_kuka.empty() && spec.start_pose_kuka.size() != static_cast<size_t>(kAxes))
    throw std::invalid_argument("--start-pose: expected 7 values (A1..A6 deg, E1 mm), got " +
                                std::to_string(spec.start_pose_kuka.size()));
  if (!spec.start_pose_kuka.empty() && spec.target_kuka.empty())
    throw std::invalid_argument("--target: expected " + std::to_string(n) + " values with --start-pose (no pose table gives them)");

  models::JointVector start_kuka{}, target_kuka{};
  if (!spec.start_pose_kuka.empty()) {
    std::copy(spec.start_pose_kuka.begin(), spec.start_pose_kuka.end(), start_kuka.begin());
    target_kuka = start_kuka;
  } else {
    start_kuka = target_kuka = pose->position;
    target_kuka[pose->joint] = pose->target;
  }
  for (size_t k = 0; k < n; ++k) {
    const int axis = spec.joints[k];
    if (!spec.start_kuka.empty()) start_kuka[axis] = spec.start_kuka[k];
    if (!spec.target_kuka.empty()) target_kuka[axis] = spec.target_kuka[k];
  }
  JointVector start, target;
  for (int axis = 0; axis < kAxes; ++axis) {
    start[axis] = models::from_kuka(axis, start_kuka[axis]);
    target[axis] = models::from_kuka(axis, target_kuka[axis]);
    const models::AxisData& a = robot.axes[axis];
    const double tol = 1e-9;
    for (const auto& [label, value, kuka] : {std::tuple{"start", start[axis], start_kuka[axis]},
                                             std::tuple{"target", target[axis], target_kuka[axis]}}) {
      if (!std::isfinite(value) || value < a.lower - tol || value > a.upper + tol)
        throw std::invalid_argument(std::string("--") + (spec.start_pose_kuka.empty() || std::string(label) == "target" ? label : "start-pose") + ": " + models::axis_name(axis) + " = " +
                                    kuka_value(axis, kuka) + " is outside the software limits " +
                                    kuka_value(axis, models::to_kuka(axis, a.lower)) + " .. " +
                                    kuka_value(axis, models::to_kuka(axis, a.upper)));
    }
  }
  if (start_out) *start_out = start;
  if (target_out) *target_out = target;
}

ExperimentResult run_experiment(const models::RobotDescription& robot, const ExperimentSpec& spec) {
  ExperimentResult out;
  validate(robot, spec, &out.start, &out.target);
  const models::Payload payload = declared_payload(spec);
  Truth truth(spec.truth, robot, payload);
  Twin& twin = truth.twin();
  KrC4 controller(twin, truth.limiter());
  ProgramOptions program;
  program.speed = spec.speed_percent / 100.0;
  std::vector<ProgramMotion> motions;
  for (const JointVector& to : {out.target, out.start}) motions.push_back({to, program.speed, program.rest_cycles});
  out.program = controller.run(out.start, motions, program.rest_cycles, &out.step_end);
  if (!out.program.ok()) throw std::runtime_error("controller: " + out.program.error);

  limiter::Recording& rec = out.recording;
  limiter::RecordingMeta& m = rec.meta;
  for (size_t k = 0; k < spec.joints.size(); ++k) m.joints += (k ? "," : "") + std::string(models::axis_name(spec.joints[k]));
  m.pose = spec.start_pose_kuka.empty() ? spec.pose : "custom";
  describe_tool(spec.tool, spec.payload_kg, spec.disc_offset_m, &m);
  m.speed_percent = spec.speed_percent;
  for (int i = 0; i < kAxes; ++i) {
    m.start_kuka[i] = models::to_kuka(i, out.start[i]);
    m.target_kuka[i] = models::to_kuka(i, out.target[i]);
  }
  m.seed = spec.seed;
  m.limiter = truth.spec().key;  // the truth it came from: caches are keyed on it
  m.model_hash = models::hash_text(robot.urdf_text);
  m.dt_s = twin.options().cycle;
  measure_samples(out.program, out.start, spec.seed, spec.encoder_noise, &rec);
  return out;
}

void describe_tool(const std::optional<models::LoadData>& tool, double payload_kg, double disc_offset_m,
                   limiter::RecordingMeta* m) {
  const models::Payload payload = tool ? models::payload_of(*tool) : models::barbell_payload(payload_kg, disc_offset_m);
  m->payload_kg = tool ? tool->mass : payload_kg;
  m->disc_offset_m = tool ? 0 : disc_offset_m;
  m->tool_load = tool;
  m->tool_mass_kg = payload.mass;
  m->tool_com_m = payload.com;
  m->tool_inertia = payload.thesis_inertia;
}

void measure_samples(const ProgramResult& run, const JointVector& start, std::uint64_t seed, double encoder_noise,
                     limiter::Recording* rec) {
  NoiseSource noise(seed);
  const size_t n = run.time.size();
  rec->time_s.reserve(n + 1);
  rec->position_kuka.reserve(n + 1);
  // The first sample is the pose at rest before the first cycle.
  auto push = [&](double t, const JointVector& q) {
    models::JointVector kuka;
    for (int i = 0; i < kAxes; ++i) kuka[i] = models::to_kuka(i, q[i]) + encoder_noise * noise.normal();
    rec->time_s.push_back(t);
    rec->position_kuka.push_back(kuka);
  };
  push(0.0, start);
  for (size_t k = 0; k < n; ++k) push(run.time[k], run.measured[k]);
}

RecordedExperiment record_experiment(const models::RobotDescription& robot, const ExperimentSpec& spec,
                                     const std::string& file) {
  // Refused before the run: a file the user named is never overwritten.
  if (std::filesystem::exists(file)) throw std::invalid_argument("--out " + file + ": exists, not overwritten");
  RecordedExperiment out;
  out.recording = run_experiment(robot, spec).recording;
  const std::filesystem::path parent = std::filesystem::path(file).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  limiter::write_recording(file, out.recording);
  for (int axis : spec.joints) out.peaks.push_back(limiter::profile_peaks(out.recording, axis));
  return out;
}

double parse_number(const std::string& option, const std::string& text) {
  size_t used = 0;
  double value = NAN;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value))
    throw std::invalid_argument(option + ": expected a number, got \"" + text + "\"");
  return value;
}

std::vector<std::string> split_text(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, separator)) out.push_back(item);
  if (!text.empty() && text.back() == separator) out.emplace_back();
  return out;
}

std::vector<int> parse_joints(const std::string& text, const std::string& option) {
  std::vector<int> joints;
  for (const std::string& item : split_text(text, ',')) {
    const int axis = models::axis_index(item);
    if (axis < 0) throw std::invalid_argument(option + ": unknown joint \"" + item + "\" (expected A1..A6 or E1)");
    joints.push_back(axis);
  }
  if (joints.empty()) throw std::invalid_argument(option + ": expected at least one of A1..A6, E1");
  return joints;
}

}  // namespace twin::sim
