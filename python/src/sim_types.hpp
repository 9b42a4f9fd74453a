// What the sim part's classes hold, shared with the parts that take them as
// arguments (a Limiter is made from a Robot and asked along a Motion).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "twin/limiter/recording.hpp"
#include "twin/models/load_data.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/truth.hpp"

namespace twin::python {

// What a run needs besides its motion: the nominal robot, the tool the user
// declares and the cell the twin plays (which the learner never sees).
struct Robot {
  std::shared_ptr<const models::RobotDescription> description;
  std::optional<models::LoadData> tool;
  double payload_kg = 76;
  double disc_offset_m = 0;
  bool tool_named = false;  // tool= or payload= given: a program, which names its own, refuses it
  sim::TruthSpec truth;
};

// A motion of this Robot as `twin record` and `twin plan` take it: the Robot's tool
// (or barbell) and truth, the joints, pose and KUKA start/target the caller gives.
inline sim::ExperimentSpec motion_spec(const Robot& r, const std::string& joints, const std::string& pose,
                                       std::vector<double> start, std::vector<double> target,
                                       std::vector<double> start_pose) {
  sim::ExperimentSpec spec;
  spec.joints = sim::parse_joints(joints);
  spec.pose = pose;
  spec.payload_kg = r.payload_kg;
  spec.disc_offset_m = r.disc_offset_m;
  spec.tool = r.tool;
  spec.start_kuka = std::move(start);
  spec.target_kuka = std::move(target);
  spec.start_pose_kuka = std::move(start_pose);
  spec.truth = r.truth;
  return spec;
}

// A run as a recording measures it, with the thesis's derivatives of every axis.
struct Motion {
  limiter::Recording recording;
  std::vector<std::string> joints;  // the moving axes
  std::vector<double> v, a, j;      // samples x 7, row by row
  std::vector<size_t> step_end;     // programs: samples recorded when each step's rest ended
  // The PTPs the controller planned, for a Limiter asked along the run: the
  // start, then each PTP's target (SI), and the cycles recorded when each PTP's
  // rest ended (the next one was planned right after).
  std::vector<models::JointVector> waypoints;
  std::vector<size_t> ptp_end;
};

}  // namespace twin::python
