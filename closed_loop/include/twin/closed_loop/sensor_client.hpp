// The sensor side of one RSI cycle, shared by `twin drive` and `twin bench --rsi`:
// read a <Rob>, step the planner, write the <Sen> that answers it. Nothing here
// allocates or throws once constructed: it runs inside the robot's 4 ms cycle.
#pragma once

#include <string_view>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/planner/following_monitor.hpp"
#include "twin/rsi/config.hpp"
#include "twin/rsi/message.hpp"

namespace twin::app {

// The axes a <Rob> reports (AIPos, EIPos), SI; axes it leaves out keep `fallback`'s.
models::JointVector reported_pose(const rsi::RobotMessage& rob, const models::JointVector& fallback);

class SensorClient {
 public:
  struct Options {
    bool relative = false;  // RSI_ON #RELATIVE: each correction adds to the previous
    // Cycles the target is held after the planner finished, before Stop: as long
    // as `twin plan` holds it (its settle plus the controller's 7-cycle latency).
    int settle_cycles = 58;
    // Whether the robot's reported pose follows the commands (see FollowingMonitor).
    planner::FollowingMonitor::Options following;
  };
  // Why the robot's own report says the motion is not going as commanded.
  struct Halt {
    bool halted = false;
    int axis = -1;          // the first axis off the commands' range
    double reported = 0;    // its reported position (deg or mm)
    double low = 0, high = 0;  // the range the recent commands swept, widened by the tolerance
  };
  // `plan` must outlive the client; its start is the pose at RSI start, the base
  // of absolute corrections. Throws std::runtime_error for a config it cannot write.
  SensorClient(const rsi::RsiConfig& config, StreamingPlanner* plan, const Options& options);

  // Writes the answer to `rob` (its IPOC echoed) into `out`: the planner's next
  // command as a correction, and Stop once the motion is done and settled.
  // A robot whose reported pose has left the recent commands' range (it stopped
  // while the plan ran on) gets a Stop at once and halt() says where it stood.
  // Returns the length, 0 if `capacity` is too small.
  size_t answer(const rsi::RobotMessage& rob, char* out, size_t capacity);
  bool stop_sent() const { return stop_sent_; }
  const Halt& halt() const { return halt_; }
  planner::Result last_result() const { return result_; }

 private:
  rsi::Layout layout_;
  StreamingPlanner* plan_;
  Options options_;
  // Relative mode: what the robot has added up so far, KUKA units, as written
  // (six decimals), so that rounding never accumulates into drift.
  models::JointVector sent_{};
  int settled_ = 0;
  bool stop_sent_ = false;
  planner::Result result_ = planner::Result::kWorking;
  planner::FollowingMonitor following_;
  models::JointVector last_command_kuka_{};
  Halt halt_;
};

}  // namespace twin::app
