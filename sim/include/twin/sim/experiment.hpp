// The thesis's experiments: named poses (tables 2-5, 2-6, A-1..A-5), the dataset
// grid (table 2-7), and one recorded experiment: PTP start -> target -> start on
// the twin, recorded as RSI would deliver it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "twin/limiter/derivation.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/sim/kr_c4.hpp"
#include "twin/sim/truth.hpp"

namespace twin::sim {

// One row of the pose tables, KUKA units (deg, E1 mm -4000..0). The moving
// joint's entry is its range: from start to target.
struct PoseDefinition {
  int joint;
  const char* name;
  models::JointVector position;  // the moving joint's entry is its start
  double target;                 // the moving joint's target
};
const std::vector<PoseDefinition>& thesis_poses();
// nullptr if the joint has no pose of that name.
const PoseDefinition* find_pose(int joint, const std::string& name);
const std::vector<std::string>& pose_names();

// Table 2-7: the payloads recorded for a pose (34 experiments per joint).
const std::vector<double>& grid_payloads(const std::string& pose);

struct ExperimentSpec {
  std::vector<int> joints;             // moving axes, first = the pose's joint
  std::string pose = "transp";
  double payload_kg = 76;
  double disc_offset_m = 0;
  // --tool FILE: the tool's load data; without it the barbell of payload_kg.
  std::optional<models::LoadData> tool;
  std::vector<double> start_kuka;      // per moving joint; empty = pose table
  std::vector<double> target_kuka;     // per moving joint; empty = pose table
  // --start-pose: all seven axes (deg, E1 mm) instead of the pose table's; then
  // target_kuka is required and the recordings' pose is "custom".
  std::vector<double> start_pose_kuka;
  double speed_percent = 100;
  std::uint64_t seed = 1;
  double encoder_noise = 1e-5;         // std. dev. of the measured position, deg (E1: mm)
  TruthSpec truth;                     // the cell the twin plays and its controller's Limiter (truth.hpp)
};

struct ExperimentResult {
  limiter::Recording recording;
  ProgramResult program;
  JointVector start{}, target{};       // SI
  // Per PTP (out, then back): cycles recorded when its rest ended, as
  // ProgramRun::step_end; the next PTP's begin_motion comes right after.
  std::vector<size_t> step_end;
};

// The tool the user declared: their load data, or the thesis's barbell. Inline:
// the sensor client, which links no twin, declares its tool too.
inline models::Payload declared_payload(const ExperimentSpec& spec) {
  return spec.tool ? models::payload_of(*spec.tool) : models::barbell_payload(spec.payload_kg, spec.disc_offset_m);
}

// The declared tool in a recording's metadata: its load data, or the barbell's.
void describe_tool(const std::optional<models::LoadData>& tool, double payload_kg, double disc_offset_m,
                   limiter::RecordingMeta* meta);
// A controller run as a recording measures it: the start at rest, then the
// measured pose of every cycle, with seeded encoder noise (deg, E1 mm).
void measure_samples(const ProgramResult& run, const JointVector& start, std::uint64_t seed, double encoder_noise,
                     limiter::Recording* recording);

// Throws std::invalid_argument with a one-line message naming the bad field.
void validate(const models::RobotDescription& robot, const ExperimentSpec& spec,
              JointVector* start = nullptr, JointVector* target = nullptr);
ExperimentResult run_experiment(const models::RobotDescription& robot, const ExperimentSpec& spec);

// `twin record`: runs the experiment and writes its recording to `file`
// (atomically, creating its folder), with the peaks of every moving axis. A file
// already there is refused (std::invalid_argument naming it), never overwritten.
struct RecordedExperiment {
  limiter::Recording recording;
  std::vector<limiter::ProfilePeaks> peaks;  // one per moving axis, in spec.joints order
};
RecordedExperiment record_experiment(const models::RobotDescription& robot, const ExperimentSpec& spec,
                                     const std::string& file);

// "A1,A2" -> {0, 1}; throws std::invalid_argument naming `option` and the bad entry.
std::vector<int> parse_joints(const std::string& text, const std::string& option = "--joint");
// A finite number, the whole of `text`; throws std::invalid_argument naming `option`.
double parse_number(const std::string& option, const std::string& text);
// "a,b," -> {"a", "b", ""}: the fields of a line or list (an empty last one kept).
std::vector<std::string> split_text(const std::string& text, char separator);

}  // namespace twin::sim
