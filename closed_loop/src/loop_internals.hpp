// What the closed loops (one motion, a target stream) share inside the library:
// the trace of the executed commands and of the controller's own braking.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {

// The twin's side of a closed loop: the cell it plays (spec.motion.truth, with the
// declared tool), a judge of the same truth for the trace, and the controller in
// RSI mode at `start`, with the motion from start to `extent` programmed into
// both Limiters (a learned truth needs it). Throws naming --truth.
struct TwinCell {
  TwinCell(const models::RobotDescription& robot, const ClosedLoopSpec& spec, const models::JointVector& start,
           const models::JointVector& extent);
  sim::Truth truth;
  std::unique_ptr<limiter::Limiter> judge;
  sim::RsiModeOptions rsi;  // the spec's, with its seed and the cell's jitter and latency
  std::unique_ptr<sim::RsiController> controller;
};

// For --bounds oracle, the truth's Limiter as the plan's bounds (kept alive by
// motion->owner); nothing for the other bounds.
void attach_oracle(const models::RobotDescription& robot, const ClosedLoopSpec& spec, PlannedMotion* motion);

// The commands' jerk (third differences, as a monitor takes them) on `axis` over
// the first `cycles` commands after the three the stream starts with, RMS, deg
// or mm per s^3.
double axis_jerk_rms(const std::vector<models::JointVector>& commands, int axis, int cycles);

// The controller's setpoint at the end of each cycle while it brakes after a stop.
using BrakingRows = std::vector<std::array<sim::AxisSetpoint, models::kAxes>>;

// The executed command stream against the true limits, as the monitor sees it
// without its jitter: a row per command from the fourth on, its v, a, j the
// command's differences; the largest ratio to a limit is the run's. The trace's
// target column is `target`.
void trace_commands(const std::vector<models::JointVector>& commands, const models::JointVector& target,
                    const std::vector<int>& axes, limiter::Limiter* judge, ClosedLoopResult* out);
// After a stop the controller ignores commands and brakes on its own: cycles it
// to rest and a little more (its positions appended to out->positions).
BrakingRows brake_to_rest(sim::RsiController& controller, const models::JointVector& correction, ClosedLoopResult* out);
// Those cycles as trace rows marked braking, from out->positions[first_position].
void trace_braking(const BrakingRows& braking, const models::JointVector& target, const std::vector<int>& axes,
                   size_t first_position, limiter::Limiter* judge, ClosedLoopResult* out);

}  // namespace twin::app
