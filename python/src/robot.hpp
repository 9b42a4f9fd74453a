// The Robot a Python user makes once and runs motions on: bind_sim binds it, the
// closed loop (bind_closed_loop) plans on it.
#pragma once

#include <memory>
#include <optional>

#include "twin/models/load_data.hpp"
#include "twin/models/robot.hpp"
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

}  // namespace twin::python
