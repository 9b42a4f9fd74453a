// What no drive of a robot reaches: the yardstick for learned files and answers.
//
// A learned model file (an envelope's recorded peaks, a next-sample model's target
// scales) holds what was measured on the robot, so it stays under the robot's
// rated velocity and its drives' acceleration and jerk caps. A value well past
// them is an edited or corrupt file, and a planner trusting it would drive past
// the true limit until the monitor stops it. The margins over the rated values
// leave room for a real cell's spread (a drive's cap on a real KR C4 is not known
// to the user exactly); they are ours, to check against real-cell data.
#pragma once

#include <string>

#include "twin/models/robot.hpp"

namespace twin::limiter {

constexpr double kPlausibleOverRated = 1.1;  // x the axis's rated velocity
constexpr double kPlausibleOverCap = 2.0;    // x the drive's acceleration and jerk caps

// The largest plausible |v|, |a| and |j| of an axis, KUKA units (deg or mm per s^n).
struct PlausibleLimits {
  int axis = 0;
  double velocity = 0, acceleration = 0, jerk = 0;
  // 0, 1, 2: velocity, acceleration, jerk.
  double of(int quantity) const { return quantity == 0 ? velocity : quantity == 1 ? acceleration : jerk; }
  // "12.3 deg/s^2 is over 11459.2, 2x A1's acceleration cap": what an error says of a value.
  std::string over(int quantity, double value) const;
};
PlausibleLimits plausible_limits(const models::RobotDescription& robot, int axis);

}  // namespace twin::limiter
