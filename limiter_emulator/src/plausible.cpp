#include "twin/limiter/plausible.hpp"

#include "twin/core/checked_input.hpp"

namespace twin::limiter {

PlausibleLimits plausible_limits(const models::RobotDescription& robot, int axis) {
  const double per_si = models::kuka_per_si(axis);
  PlausibleLimits p;
  p.axis = axis;
  p.velocity = kPlausibleOverRated * robot.axes[axis].rated_velocity * per_si;
  p.acceleration = kPlausibleOverCap * robot.drives.accel_cap[axis] * per_si;
  p.jerk = kPlausibleOverCap * robot.drives.jerk_cap[axis] * per_si;
  return p;
}

std::string PlausibleLimits::over(int quantity, double value) const {
  static const char* const kPer[] = {"/s", "/s^2", "/s^3"};
  static const char* const kWhat[] = {"rated velocity", "acceleration cap", "jerk cap"};
  return core::format_value(value) + (models::is_linear(axis) ? " mm" : " deg") + kPer[quantity] + " is over " +
         core::format_value(of(quantity)) + ", " +
         core::format_value(quantity == 0 ? kPlausibleOverRated : kPlausibleOverCap) + "x " + models::axis_name(axis) +
         "'s " + kWhat[quantity];
}

}  // namespace twin::limiter
