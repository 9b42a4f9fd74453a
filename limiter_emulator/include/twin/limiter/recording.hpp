// The recording format: what RSI delivers from a cell, positions only, every 4 ms.
//
//   # twin-recording 1
//   # key: value            (metadata, one per line, see RecordingMeta)
//   time_s,A1,A2,A3,A4,A5,A6,E1
//   0.000,0.000000,-139.000000,...
//
// A recording of RSI traffic that carried gear torques (GearTorque channels) has
// them too, after the positions: ...,E1,tau_A1,...,tau_A6,tau_E1 (N m; E1 N).
//
// Positions in KUKA units: deg, and E1 in mm with the thesis's sign (-4000..0).
// Recordings of a real cell in this format are used exactly like the twin's.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include <optional>

#include "twin/models/load_data.hpp"
#include "twin/models/robot.hpp"

namespace twin::limiter {

struct RecordingMeta {
  std::string joints;        // moving axes, e.g. "A1" or "A1,A2"
  std::string pose;          // thesis pose name, or "custom"
  double payload_kg = 0;
  double disc_offset_m = 0;
  double tool_mass_kg = 0;
  Eigen::Vector3d tool_com_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d tool_inertia = Eigen::Vector3d::Zero();  // thesis eq. 2-1 (kg m^2)
  // The tool's load data when it is not the barbell of payload_kg (--tool):
  // "# tool_load: mass x y z a b c jx jy jz", KUKA's units.
  std::optional<models::LoadData> tool_load;
  double speed_percent = 100;
  // A program's recording (twin record --program): its number of PTP steps; 0
  // for one PTP start -> target -> start, the only kind the learner takes.
  int program_steps = 0;
  // When each step ended, s from the first sample ("# program_step_end_s: ..."),
  // one per step: what labels a program's frames by step. Empty in older files.
  std::vector<double> program_step_end_s;
  models::JointVector start_kuka{};
  models::JointVector target_kuka{};
  unsigned long long seed = 0;
  std::string model_hash;
  std::string limiter = "reference";  // the truth it was recorded under (sim/truth.hpp's key)
  double dt_s = 0.004;
};

struct Recording {
  RecordingMeta meta;
  std::vector<double> time_s;
  std::vector<models::JointVector> position_kuka;  // deg / mm
  std::vector<models::JointVector> torque_nm;      // per sample when the source had them, else empty
  std::vector<int> line;  // file line of each sample (read_recording), for error messages
};

// Writes through a temporary file renamed into place; throws std::runtime_error
// naming the file on failure.
void write_recording(const std::string& path, const Recording& recording);
// Throws std::runtime_error("<file>:<line>: <what>") on malformed input: a missing
// header line (joints, payload_kg, start, target, dt_s), a value that is not a
// finite number or outside the physical ranges recording.cpp documents (positions,
// times, torques, tool and speed metadata), or a time step other than dt_s (a gap
// or the wrong sample time). CRLF line ends are read as LF; a line of over 64 KiB
// is refused without reading the rest of the file.
Recording read_recording(const std::string& path);
// "" for a position (KUKA units) inside the range read_recording takes for `axis`,
// else what is wrong with it ("500 is outside [-400, 400] deg"): the same ranges
// for every file that holds recorded poses.
std::string position_out_of_range(int axis, double kuka);
// The header alone (checked as read_recording checks it): what a cache compares.
RecordingMeta read_recording_meta(const std::string& path);

// The guard of every writer of a number to a file: throws std::runtime_error
// ("<path>: <field>: nan is not a finite number; nothing written") for NaN or inf,
// which would be read back as a value (a recording's "-nan") or as null (JSON).
// Writers call it on every value before the one atomic write, so nothing is half written.
// `field()` names the value and is called only for a bad one, so that a writer of
// many numbers does not build a name for each.
[[noreturn]] void non_finite_output(const std::string& path, const std::string& field, double value);
template <class Field>
void check_finite_output(const std::string& path, double value, Field&& field) {
  if (!std::isfinite(value)) non_finite_output(path, field(), value);
}

// Writes `text` to `path` atomically (temporary file in the same folder, then
// rename). Throws std::runtime_error naming the file.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace twin::limiter
