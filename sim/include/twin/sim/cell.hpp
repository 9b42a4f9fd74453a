// A cell: the real robot the twin plays, as it differs from our nominal model.
//
// Nobody knows a real KR C4 cell's dynamics: the arm's masses differ from the
// URDF's estimates, the controller's effort share and gravity credit are not
// documented, the drives lose torque at speed, joints have friction, and the
// tool the arm carries is not the tool data the user declared. A cell file
// states such a truth; the truth side of the twin (physics, reference Limiter,
// the controller's PTP and its monitor) is built from it, and nothing of it
// reaches the learner or the planner (see truth.hpp).
//
// The file is JSON; every key is optional and an omitted key is nominal:
//   link_mass_scale, link_inertia_scale   {"link_2": 1.1, ...}   factors, by URDF link
//   link_com_shift_m                      {"link_3": [x, y, z]}  m, in the link frame
//   armature_scale                        {"A1": 1.2, ...}       factors, by axis
//   effort_share 0.9, gravity_credit 0.5, counterbalance_scale 1
//   torque_speed_derating                 {"A2": 0.1, ...}  share of the torque budget
//                                         lost at rated velocity, linear in |v|
//   friction      {"A1": {"viscous": N m s/rad (N s/m), "coulomb": N m (N)}}  physics only
//   payload_mass_error_kg, payload_com_error_m [x, y, z]: the real tool minus the declared
//                                         (a declared tool only; its mass at least 0)
//   monitor_jitter 0.005, latency_cycles 7
// Link names: carriage, base_link, link_1..link_6. Axis names: A1..A6, E1.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "twin/models/robot.hpp"

namespace twin::sim {

struct JointFriction {
  double viscous = 0;  // N m s/rad, N s/m on E1
  double coulomb = 0;  // N m, N on E1
};

struct Cell {
  std::map<std::string, double> link_mass_scale;
  std::map<std::string, double> link_inertia_scale;
  std::map<std::string, Eigen::Vector3d> link_com_shift_m;
  models::JointVector armature_scale{1, 1, 1, 1, 1, 1, 1};
  double effort_share = 0.9;
  double gravity_credit = 0.5;
  double counterbalance_scale = 1;
  models::JointVector torque_speed_derating{};
  std::array<JointFriction, models::kAxes> friction{};
  double payload_mass_error_kg = 0;
  Eigen::Vector3d payload_com_error_m = Eigen::Vector3d::Zero();
  double monitor_jitter = 0.005;
  int latency_cycles = 7;

  // The documented ranges (see parse_cell); false with the key and value in *why.
  bool IsValid(std::string* why) const;
};

// The link names a cell may scale or shift.
const std::vector<std::string>& cell_link_names();

// Parses a cell file's text. Throws std::invalid_argument "<label>: <key>: <why>"
// (one line) for text that is not JSON, an unknown key, a wrong type, a non-finite
// number or a value out of range:
//   link scales and armature_scale in [0.2, 5]; CoM shifts and payload_com_error_m
//   within +-1 m per component; effort_share in (0.5, 1]; gravity_credit in [0, 1];
//   counterbalance_scale in [0, 3]; torque_speed_derating in [0, 0.9]; friction
//   viscous and coulomb in [0, 1e5]; payload_mass_error_kg in [-210, 210];
//   monitor_jitter in [0, 0.2]; latency_cycles an integer in [0, 50].
Cell parse_cell(const std::string& json_text, const std::string& label);
// Reads and parses a file (the path is the label). Throws std::runtime_error when
// it cannot be read, std::invalid_argument as parse_cell.
Cell read_cell(const std::string& path);

// The cell as canonical JSON: every key, sorted, fixed number format, one line
// per key, so that equal cells give equal bytes (and hashes).
std::string write_cell(const Cell& cell);
// models::hash_text of write_cell: what recordings and models are keyed on.
std::string cell_hash(const Cell& cell);

// A random cell (seeded: the same seed and spread give the same bytes): every
// scale (link mass and inertia, armature, counterbalance) within 1 +- spread,
// CoM shifts within +-0.2*spread m per component, payload errors within
// +-30*spread kg and +-0.2*spread m, effort_share within 0.85..0.95,
// gravity_credit within 0..1, derating within 0..spread; friction, jitter and
// latency nominal. Throws std::invalid_argument for spread outside [0, 0.5].
Cell random_cell(std::uint64_t seed, double spread);

}  // namespace twin::sim
