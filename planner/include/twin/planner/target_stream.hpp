// A target stream: where a sensor wants the axes, over time. A CSV file:
//
//   # a target that moves A1 and A3 (comments and blank lines are skipped)
//   t,A1,A3
//   0,10,90
//   0.5,12,90
//   0.5,30,80     (a second row at the same time: the target jumps there)
//
// t in s, from 0, never decreasing; then one column per axis that the stream
// moves (KUKA units: deg, E1 mm). Between rows the target moves linearly; after
// the last row it stays. Axes without a column stay at the start pose.
#pragma once

#include <string>
#include <vector>

#include "twin/planner/planner.hpp"

namespace twin::planner {

struct TargetStream {
  std::vector<int> axes;            // the columns after t, in the file's order
  std::vector<double> time;         // s
  std::vector<JointVector> target;  // SI; only `axes` are filled
  std::string source;               // the file, for messages

  double end_time() const { return time.empty() ? 0 : time.back(); }
  // The stream's target at t on its axes (the others of *out are left as they
  // are). Allocation-free.
  void at(double t, JointVector* out) const;
  // Per axis, the stream's target farthest from `start`: the extent of the motion
  // a learned envelope is asked for. Axes without a column keep start's value.
  JointVector farthest_from(const JointVector& start) const;
};

// Throws std::invalid_argument("<source> line N: <what>"), e.g. "s.csv line 7, A1:
// 200 deg is outside the software limits -185 .. 185 deg", for a missing or bad
// header, an unknown or repeated axis, a row with too few or too many fields, a
// value that is no finite number, a time that goes back or does not start at 0,
// a target past the software limits (SI `lower`, `upper`), or no rows at all.
TargetStream parse_target_stream(const std::string& text, const std::string& source, const JointVector& lower,
                                 const JointVector& upper);

}  // namespace twin::planner
