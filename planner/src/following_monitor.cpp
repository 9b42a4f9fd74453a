#include "twin/planner/following_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace twin::planner {

FollowingMonitor::FollowingMonitor(const Options& options, const std::array<bool, models::kAxes>& moving,
                                   const models::JointVector& start_kuka)
    : options_(options), moving_(moving) {
  if (options.window_cycles < 1 || options.window_cycles > kMaxWindow)
    throw std::invalid_argument("following window: expected 1.." + std::to_string(kMaxWindow) + " cycles, got " +
                                std::to_string(options.window_cycles));
  if (!std::isfinite(options.tolerance) || options.tolerance <= 0)
    throw std::invalid_argument("following tolerance: expected a finite value > 0 (deg or mm), got " +
                                std::to_string(options.tolerance));
  // Until the first commands arrive, the robot must stand where the motion starts.
  ring_.fill(start_kuka);
}

void FollowingMonitor::commanded(const models::JointVector& command_kuka) {
  ring_[next_] = command_kuka;
  next_ = (next_ + 1) % options_.window_cycles;
}

bool FollowingMonitor::follows(const models::JointVector& reported_kuka, int* axis, double* low, double* high) const {
  for (int i = 0; i < models::kAxes; ++i) {
    if (!moving_[i]) continue;
    double lo = ring_[0][i], hi = lo;
    for (int k = 1; k < options_.window_cycles; ++k) {
      lo = std::min(lo, ring_[k][i]);
      hi = std::max(hi, ring_[k][i]);
    }
    lo -= options_.tolerance;
    hi += options_.tolerance;
    // A NaN report is outside every range.
    if (!(reported_kuka[i] >= lo && reported_kuka[i] <= hi)) {
      *axis = i;
      *low = lo;
      *high = hi;
      return false;
    }
  }
  return true;
}

}  // namespace twin::planner
