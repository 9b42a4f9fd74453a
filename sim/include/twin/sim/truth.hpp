// The truth side of a run: the cell the twin plays. Its physics, the reference
// Limiter of its controller (which its PTP rides and its RSI monitor enforces),
// and the monitor's jitter and latency all come from here, and nothing here
// reaches the learner or the planner: they see recordings, RSI data, the
// declared tool and the nominal robot model.
//
// A truth is named as on the command line (--truth, --limiter):
//   reference     the nominal cell: our URDF and the reference Limiter's defaults
//   cell:FILE     a cell file (cell.hpp): the real arm, drives, controller and tool
//   learned:DIR   a replayed cell: a learned envelope as the controller's Limiter,
//                 on the nominal physics
#pragma once

#include <memory>
#include <string>

#include "twin/limiter/limiter.hpp"
#include "twin/sim/cell.hpp"
#include "twin/sim/rsi_mode.hpp"
#include "twin/sim/twin.hpp"

namespace twin::sim {

struct TruthSpec {
  enum class Kind { kReference, kCell, kLearned };
  Kind kind = Kind::kReference;
  std::string path;  // the cell file or the model folder
  Cell cell;         // kCell: as read; otherwise nominal
  // What recordings and models are keyed on: "reference", "cell:<hash of the
  // cell's canonical text>" (not its path: the same cell anywhere is the same
  // truth), "learned:DIR".
  std::string key = "reference";
  std::string name = "reference";  // as it was named (a cell by its file), for messages
  std::string option = "--truth";  // where it was named, for messages
  // learned:DIR: the rigid-body model its envelopes were trained with (--robot;
  // "" = the nominal one). Only the replayed Limiter takes it: the physics stay
  // nominal.
  std::string learner_urdf;
};
// Sets spec->learner_urdf; throws std::invalid_argument naming `option` for a
// non-empty `urdf` beside a truth that is not learned:DIR (its Limiter learns nothing).
void set_replay_robot(TruthSpec* spec, const std::string& urdf, const std::string& option = "--robot");
// Parses a truth's name; reads and checks a cell file, and loads a learned folder's
// envelopes once, so that a missing or broken one is refused where it is named.
// Throws std::invalid_argument naming `option` and the file.
TruthSpec parse_truth(const std::string& text, const std::string& option = "--truth");

// The real arm of a cell: link inertials, armature, friction and counterbalance changed.
models::RobotDescription cell_robot(const models::RobotDescription& nominal, const Cell& cell);
// The tool the arm really carries when the user declared `declared`: the cell's
// payload errors added to a declared tool (its mass at least 0, its inertia about
// the CoM scaled with the mass); a flange declared bare carries nothing.
models::Payload cell_payload(const models::Payload& declared, const Cell& cell);

class Truth {
 public:
  // Builds the physics and the Limiter for `nominal` carrying the tool the user
  // declared. Throws std::invalid_argument / std::runtime_error as Twin and the
  // Limiters do.
  Truth(const TruthSpec& spec, const models::RobotDescription& nominal, const models::Payload& declared,
        const TwinOptions& twin_options = {});
  ~Truth();
  Truth(const Truth&) = delete;
  Truth& operator=(const Truth&) = delete;

  Twin& twin() { return *twin_; }
  limiter::Limiter& limiter() { return *limiter_; }
  // A second Limiter of the same truth (its own workspace): a judge beside the
  // controller's, both asked on the same cycle.
  std::unique_ptr<limiter::Limiter> make_limiter() const;
  // The monitor's jitter and the latency of the cell, into the RSI options.
  void apply(RsiModeOptions* options) const;
  const TruthSpec& spec() const { return spec_; }

 private:
  TruthSpec spec_;
  models::RobotDescription nominal_;
  models::Payload declared_;
  std::unique_ptr<Twin> twin_;
  std::unique_ptr<limiter::Limiter> limiter_;
};

}  // namespace twin::sim
