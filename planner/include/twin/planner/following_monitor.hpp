// Does the robot follow what the client commands? A sensor client sees no
// controlled stop of its own: a robot that halted (its monitor stopped it, an
// AXISCORR clamp held it, an operator released the enabling switch) may go on
// reporting its pose while the plan runs on. The client must notice, report the
// stop with the robot's pose and never call such a motion reached.
//
// The check: each moving axis's reported position lies within the range the
// commands of the last `window_cycles` cycles swept, widened by `tolerance`. The
// window covers the controller's latency (7 cycles on a KR C4) and the servo's
// lag, so a robot that follows is never flagged; one that stands still while the
// commands move on leaves the range within a window. Allocation-free, no throw.
#pragma once

#include <array>

#include "twin/core/folder_names.hpp"

namespace twin::planner {

class FollowingMonitor {
 public:
  static constexpr int kMaxWindow = 250;  // 1 s of 4 ms cycles
  struct Options {
    int window_cycles = 50;  // 200 ms: several times the latency plus the servo's lag
    double tolerance = 1.0;  // deg on A1..A6, mm on E1 (KUKA units, as RSI reports)
  };
  // Throws std::invalid_argument naming the field for a window outside 1..kMaxWindow
  // or a tolerance that is not finite and > 0 (set-up, off the cycle path).
  FollowingMonitor(const Options& options, const std::array<bool, models::kAxes>& moving,
                   const models::JointVector& start_kuka);

  // The command sent this cycle (KUKA units).
  void commanded(const models::JointVector& command_kuka);
  // Whether `reported_kuka` (the robot's pose in its <Rob>) is within the range;
  // when not, `*axis` is the first axis outside it, `*low`/`*high` its range.
  bool follows(const models::JointVector& reported_kuka, int* axis, double* low, double* high) const;

 private:
  Options options_;
  std::array<bool, models::kAxes> moving_{};
  std::array<models::JointVector, kMaxWindow> ring_{};
  int next_ = 0;
};

}  // namespace twin::planner
