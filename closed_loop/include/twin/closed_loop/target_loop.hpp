// `twin plan --target-stream FILE`: the follow planner (planner/target_follower.hpp),
// or ceres-horizon on it (planner/ceres_follow.hpp), after a target that moves, in closed loop against the twin through the same
// RSI path as one motion, and what a tracking task is judged by: how far the
// axes lag the target while it moves, and how soon they settle once it stops,
// beside the fastest any planner could settle on this cell.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/closed_loop/sensor_client.hpp"
#include "twin/planner/target_stream.hpp"

namespace twin::closed_loop {

// Within this of the final target (deg, E1 mm) an axis has settled.
inline constexpr double kSettleTolerance = 1e-3;

struct TargetStreamResult {
  std::string planner;         // follow or ceres-horizon
  app::ClosedLoopResult loop;  // stops, the trace (its target column the stream's), limits, cycle times,
                               // fallbacks, jerk_rms (the largest axis's)
  std::vector<int> axes;       // the stream's, in its order
  double target_stop_s = 0;    // when the target stops (the stream's last row)
  struct Axis {
    // While the target moves (to target_stop_s), deg or mm: the command and the
    // measured position against the target of the same cycle (the measured one
    // lags by the RSI latency too).
    double command_rms = 0, command_max = 0, measured_rms = 0, measured_max = 0;
    // After target_stop_s, s, until within kSettleTolerance of the final target
    // for good; -1 if never.
    double settle_command_s = -1, settle_measured_s = -1;
    // The time-optimal motion of the axis alone from the command's state at
    // target_stop_s to rest on the final target, under the cell's true limits
    // (the larger of those at that pose and at the target, at rest): no planner
    // settles sooner on this cell.
    double bound_s = 0;
    double jerk_rms = 0;  // the commands' (third differences), deg or mm per s^3, over the whole run
  };
  std::vector<Axis> per_axis;
  bool settled = false;        // every axis, and no stop
};

// The stream file, its targets checked against `robot`'s software limits.
// Throws std::invalid_argument naming the file and line.
planner::TargetStream read_target_stream(const models::RobotDescription& robot, const std::string& path);
// The motion a stream makes of spec: its axes and first target into spec.motion
// (the start from --pose or --start-pose), spec.moving_target set; the planner
// must be follow or ceres-horizon (else throws naming --planner); the plan's target
// the stream's farthest, asked both ways (PlannedMotion::both_ways), and for
// --bounds oracle the truth's Limiter. Throws naming the option.
app::PlannedMotion stream_motion(const models::RobotDescription& robot, app::ClosedLoopSpec* spec,
                                 const planner::TargetStream& stream);
// The stream as a sensor's target over RSI (SensorClient::Options::target_source):
// its target at each cycle, final once its last row is past.
app::TargetSource stream_target_source(std::shared_ptr<const planner::TargetStream> stream);
// spec.motion gives the start pose (--pose or --start-pose), the tool, the truth
// and the seed; its axes and target are the stream's. The planner is spec's
// (follow or ceres-horizon).
TargetStreamResult run_target_stream(const models::RobotDescription& robot, app::ClosedLoopSpec spec,
                                     const planner::TargetStream& stream);
nlohmann::json target_stream_json(const TargetStreamResult& r);
std::string describe_target_stream(const nlohmann::json& summary);
// `twin plan --target-stream FILE`: reads it, refuses missing or stale models,
// runs it, writes the trace if `trace` names a file, returns target_stream_json.
nlohmann::json plan_target_stream(const models::RobotDescription& robot, const std::string& file,
                                  const app::ClosedLoopSpec& spec, const std::string& trace);

}  // namespace twin::closed_loop
