#include "twin/sim/program.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "twin/core/checked_input.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/kr_c4.hpp"

namespace twin::sim {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& label, const std::string& field, const std::string& what) {
  throw std::invalid_argument(label + ": " + field + ": " + what);
}

double number(const json& v, const std::string& label, const std::string& field) {
  if (!v.is_number() || !std::isfinite(v.get<double>())) fail(label, field, "expected a number, got " + v.dump());
  return v.get<double>();
}

void only_keys(const json& object, std::initializer_list<const char*> keys, const std::string& label,
               const std::string& field) {
  if (!object.is_object()) fail(label, field, "expected an object, got " + object.dump());
  for (const auto& [key, value] : object.items()) {
    bool known = false;
    for (const char* k : keys) known = known || key == k;
    if (!known) {
      std::string list;
      for (const char* k : keys) list += std::string(list.empty() ? "" : ", ") + k;
      fail(label, (field.empty() ? "" : field + ".") + key, "unknown key (expected " + list + ")");
    }
  }
}

// Axis values {"A1": .., "E1": ..} into `out` (KUKA units), checked against the
// software limits; `named` says which were given.
void read_axes(const json& axes, const std::string& label, const std::string& field, const models::RobotDescription& robot,
               models::JointVector* out, std::array<bool, models::kAxes>* named) {
  if (!axes.is_object() || axes.empty()) fail(label, field, "expected an object of axes, e.g. {\"A1\": 30}");
  for (const auto& [key, value] : axes.items()) {
    const int axis = models::axis_index(key);
    if (axis < 0) fail(label, field + "." + key, "unknown axis (expected A1..A6 or E1)");
    const double kuka = number(value, label, field + "." + key);
    const double si = models::from_kuka(axis, kuka);
    const models::AxisData& a = robot.axes[axis];
    if (si < a.lower - 1e-9 || si > a.upper + 1e-9) {
      char why[160];
      std::snprintf(why, sizeof why, "%g %s is outside the software limits %g .. %g", kuka,
                    models::is_linear(axis) ? "mm" : "deg", models::to_kuka(axis, a.lower), models::to_kuka(axis, a.upper));
      fail(label, field + "." + key, why);
    }
    (*out)[axis] = kuka;
    (*named)[axis] = true;
  }
}

}  // namespace

std::vector<int> MotionProgram::moving_axes() const {
  std::vector<int> axes;
  for (int i = 0; i < models::kAxes; ++i) {
    double at = start_kuka[i];
    bool moves = false;
    for (const ProgramStep& s : steps) moves = moves || std::abs(s.target_kuka[i] - at) > 1e-9, at = s.target_kuka[i];
    if (moves) axes.push_back(i);
  }
  return axes;
}

MotionProgram parse_program(const std::string& text, const std::string& label, const models::RobotDescription& robot) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(label + ": not JSON (" + e.what() + ")");
  }
  only_keys(j, {"start", "tool", "payload", "steps"}, label, "");
  MotionProgram p;
  p.file = label;
  if (!j.contains("start")) fail(label, "start", "missing (all seven axes, deg and E1 mm)");
  std::array<bool, models::kAxes> named{};
  read_axes(j["start"], label, "start", robot, &p.start_kuka, &named);
  for (int i = 0; i < models::kAxes; ++i)
    if (!named[i]) fail(label, std::string("start.") + models::axis_name(i), "missing (the start names every axis)");
  if (j.contains("tool") && j.contains("payload")) fail(label, "tool", "beside payload: give one");
  if (j.contains("tool")) {
    p.tool = models::parse_load_data(j["tool"].dump(), label + ": tool");
  } else if (j.contains("payload")) {
    p.payload_kg = number(j["payload"], label, "payload");
    try {
      models::barbell_payload(p.payload_kg);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(label + ": " + e.what());  // it names the payload
    }
  }
  if (!j.contains("steps") || !j["steps"].is_array() || j["steps"].empty())
    fail(label, "steps", "expected a list of at least one step");
  models::JointVector at = p.start_kuka;
  for (size_t k = 0; k < j["steps"].size(); ++k) {
    const std::string field = "steps[" + std::to_string(k) + "]";
    const json& s = j["steps"][k];
    only_keys(s, {"target", "speed", "wait"}, label, field);
    ProgramStep step;
    step.target_kuka = at;
    if (!s.contains("target")) fail(label, field + ".target", "missing");
    read_axes(s["target"], label, field + ".target", robot, &step.target_kuka, &step.named);
    if (s.contains("speed")) step.speed_percent = number(s["speed"], label, field + ".speed");
    if (const std::string why = core::out_of_range(step.speed_percent, 1, 100, "%"); !why.empty())
      fail(label, field + ".speed", why);
    if (s.contains("wait")) step.wait_s = number(s["wait"], label, field + ".wait");
    if (const std::string why = core::out_of_range(step.wait_s, 0, 3600, "s"); !why.empty())
      fail(label, field + ".wait", why);
    at = step.target_kuka;
    p.steps.push_back(step);
  }
  if (p.moving_axes().empty()) fail(label, "steps", "no step moves any axis");
  return p;
}

MotionProgram read_program(const std::string& path, const models::RobotDescription& robot) {
  return parse_program(core::read_file(path, core::kMaxConfigBytes, "program file"), path, robot);
}

ProgramRun run_program(const models::RobotDescription& robot, const MotionProgram& p, const TruthSpec& truth_spec,
                       std::uint64_t seed, double encoder_noise) {
  const models::Payload payload = p.tool ? models::payload_of(*p.tool) : models::barbell_payload(p.payload_kg);
  Truth truth(truth_spec, robot, payload);
  Twin& twin = truth.twin();
  KrC4 controller(twin, truth.limiter());
  const double cycle = twin.options().cycle;
  JointVector start;
  std::vector<ProgramMotion> motions;
  for (int i = 0; i < models::kAxes; ++i) start[i] = models::from_kuka(i, p.start_kuka[i]);
  for (const ProgramStep& s : p.steps) {
    ProgramMotion m;
    for (int i = 0; i < models::kAxes; ++i) m.target[i] = models::from_kuka(i, s.target_kuka[i]);
    m.speed = s.speed_percent / 100;
    m.rest_cycles = static_cast<int>(std::lround(s.wait_s / cycle));
    motions.push_back(m);
  }
  ProgramRun out;
  const ProgramResult run = controller.run(start, motions, ProgramOptions().rest_cycles, &out.step_end);
  if (!run.ok()) throw std::runtime_error(p.file + ": controller: " + run.error);
  limiter::RecordingMeta& m = out.recording.meta;
  for (int axis : p.moving_axes()) m.joints += (m.joints.empty() ? "" : ",") + std::string(models::axis_name(axis));
  m.pose = "program";
  describe_tool(p.tool, p.payload_kg, 0, &m);
  m.start_kuka = p.start_kuka;
  m.target_kuka = p.steps.back().target_kuka;
  m.program_steps = static_cast<int>(p.steps.size());
  m.seed = seed;
  m.limiter = truth.spec().key;
  m.model_hash = models::hash_text(robot.urdf_text);
  m.dt_s = cycle;
  measure_samples(run, start, seed, encoder_noise, &out.recording);
  out.duration_s = out.recording.time_s.back();
  for (size_t end : out.step_end) m.program_step_end_s.push_back(out.recording.time_s[end] - out.recording.time_s.front());
  // Each step's peaks, from its own samples (the one before it included, so
  // that its first derivative has a neighbour).
  size_t begin = 0;
  for (size_t k = 0; k < p.steps.size(); ++k) {
    limiter::Recording part;
    part.meta = m;
    const size_t end = out.step_end[k] + 1;  // +1: the sample at rest before the first cycle
    part.time_s.assign(out.recording.time_s.begin() + begin, out.recording.time_s.begin() + end);
    part.position_kuka.assign(out.recording.position_kuka.begin() + begin, out.recording.position_kuka.begin() + end);
    std::vector<limiter::ProfilePeaks> peaks;
    for (int axis : p.moving_axes()) peaks.push_back(limiter::profile_peaks(part, axis));
    out.peaks.push_back(peaks);
    begin = end - 1;
  }
  return out;
}

namespace {

constexpr double kArrival = 0.05;  // deg or mm

// The first sample from `from` on where every axis stands within kArrival of `target`.
size_t arrival(const limiter::Recording& r, size_t from, const models::JointVector& target) {
  for (size_t k = from; k < r.position_kuka.size(); ++k) {
    bool there = true;
    for (int i = 0; i < models::kAxes && there; ++i) there = std::abs(r.position_kuka[k][i] - target[i]) <= kArrival;
    if (there) return k;
  }
  return r.position_kuka.size();
}

// The one axis step `k` moves from `from`, or -1.
int single_axis(const ProgramStep& step, const models::JointVector& from) {
  int axis = -1;
  for (int i = 0; i < models::kAxes; ++i)
    if (std::abs(step.target_kuka[i] - from[i]) > 1e-9) {
      if (axis >= 0) return -1;
      axis = i;
    }
  return axis;
}

}  // namespace

std::vector<limiter::Recording> split_training_program(const limiter::Recording& whole, const MotionProgram& program) {
  const std::string& file = program.file;
  auto fail = [&](size_t step, const std::string& what) {
    throw std::invalid_argument(file + ": steps[" + std::to_string(step) + "]: " + what);
  };
  if (program.steps.size() % 2 != 0)
    throw std::invalid_argument(file + ": " + std::to_string(program.steps.size()) +
                                " steps: a training program is pairs of steps, one axis out and back");
  std::vector<limiter::Recording> parts;
  models::JointVector pose = program.start_kuka;
  size_t begin = arrival(whole, 0, pose);
  if (begin == whole.position_kuka.size()) throw std::invalid_argument(file + ": the recording never stands at the program's start");
  for (size_t k = 0; k < program.steps.size(); k += 2) {
    const ProgramStep &out = program.steps[k], &back = program.steps[k + 1];
    const int axis = single_axis(out, pose);
    if (axis < 0) fail(k, "moves no axis or more than one: a training pair moves one axis out");
    if (back.target_kuka != pose) fail(k + 1, "does not return to where steps[" + std::to_string(k) + "] began");
    if (back.speed_percent != out.speed_percent) fail(k + 1, "runs at another speed than steps[" + std::to_string(k) + "]");
    const size_t there = arrival(whole, begin, out.target_kuka);
    if (there == whole.position_kuka.size()) fail(k, "the recording never reaches its target");
    const size_t home = arrival(whole, there, pose);
    if (home == whole.position_kuka.size()) fail(k + 1, "the recording never comes back");
    // The rest after it, up to the next departure (or the recording's end).
    size_t end = home;
    while (end + 1 < whole.position_kuka.size() && arrival(whole, end + 1, pose) == end + 1) ++end;
    limiter::Recording r;
    r.meta = whole.meta;
    r.meta.joints = models::axis_name(axis);
    r.meta.start_kuka = pose;
    r.meta.target_kuka = out.target_kuka;
    r.meta.speed_percent = out.speed_percent;
    r.meta.program_steps = 0;
    r.meta.program_step_end_s.clear();
    for (size_t i = begin; i <= end; ++i) {
      r.time_s.push_back(whole.time_s[i] - whole.time_s[begin]);
      r.position_kuka.push_back(whole.position_kuka[i]);
      if (!whole.torque_nm.empty()) r.torque_nm.push_back(whole.torque_nm[i]);
    }
    parts.push_back(std::move(r));
    begin = home;
  }
  return parts;
}

}  // namespace twin::sim
