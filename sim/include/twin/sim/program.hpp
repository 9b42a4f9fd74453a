// A motion program: PTP steps from one start pose, with one tool, as a KRL
// program of PTP motions would run them.
//
//   {"start": {"A1": -184, "A2": -139, "A3": 125, "A4": -180, "A5": -120, "A6": 30, "E1": -4000},
//    "tool": {"mass": 60, "x": 0, ...},          (KUKA load data; or "payload": KG, the barbell)
//    "steps": [{"target": {"A1": 30, "A3": 100}, "speed": 50, "wait": 0.5},
//              {"target": {"A1": -90}}]}
//
// KUKA units (deg, E1 mm). A step's target names some or all axes; the others
// stay where the previous step left them. "speed" is the speed level in %
// (1..100, a PTP's velocity as KRL takes it; default 100), "wait" a rest after
// the step in s (0..3600; default 0.1, the twin's exact-stop rest). Every target
// is checked against the software limits, "payload" as --payload (0 or 6..210
// kg), "tool" as a tool file (load_data.hpp).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "twin/limiter/derivation.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/models/load_data.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/truth.hpp"

namespace twin::sim {

struct ProgramStep {
  models::JointVector target_kuka{};  // every axis (the ones not named: the previous step's)
  std::array<bool, models::kAxes> named{};
  double speed_percent = 100;
  double wait_s = 0.1;
};

struct MotionProgram {
  models::JointVector start_kuka{};
  std::optional<models::LoadData> tool;  // else the barbell of payload_kg
  double payload_kg = 0;
  std::vector<ProgramStep> steps;
  std::string file;
  // The axes any step moves, in axis order.
  std::vector<int> moving_axes() const;
};

// Throws std::invalid_argument("<file>: <field>: <what>") for bad JSON, an
// unknown key or axis, a missing start axis, a value out of range or past the
// software limits (e.g. "prog.json: steps[2].target.A2: -150 deg is outside the
// software limits -140 .. -5", "prog.json: steps[0].speed: 0.5 is outside [1,
// 100] %").
MotionProgram read_program(const std::string& path, const models::RobotDescription& robot);
MotionProgram parse_program(const std::string& json_text, const std::string& label, const models::RobotDescription& robot);

struct ProgramRun {
  limiter::Recording recording;             // the whole program, every cycle
  std::vector<size_t> step_end;             // per step: samples recorded when its rest ended
  std::vector<std::vector<limiter::ProfilePeaks>> peaks;  // per step, per moving axis
  double duration_s = 0;
};
// Runs the program on the emulated controller of `truth`'s cell, the recording's
// measurement noise seeded by `seed`.
ProgramRun run_program(const models::RobotDescription& robot, const MotionProgram& program, const TruthSpec& truth,
                       std::uint64_t seed, double encoder_noise = 1e-5);

// A training program recorded whole, cut into the recordings the learner takes.
// The learner learns from single-axis PTP motions start -> target -> start, so a
// cell that cannot record motion by motion runs them as one program: pairs of
// steps, each pair moving one axis out to a target and back (the other axes
// standing), and records it whole (RSI traffic through `twin import`, or `twin
// record --program`). Each pair becomes one recording: from where the robot
// arrived at the pair's start (the program's start for the first) to where it
// arrived back, and the rest after it up to the next departure. Its axis, start,
// target and speed level are the pair's; the rest of the metadata is `whole`'s,
// its program marks cleared. Arrival is every axis within 0.05 deg (mm) of the
// step's target (the real cell's positioning; the twin's is 1e-3 or better).
// Throws std::invalid_argument naming the program's step that is no such pair, or
// that the recording never reaches.
std::vector<limiter::Recording> split_training_program(const limiter::Recording& whole, const MotionProgram& program);

}  // namespace twin::sim
