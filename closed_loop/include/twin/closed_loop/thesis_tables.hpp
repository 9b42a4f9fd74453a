// The thesis's tables 4-1 (A1) and 4-2 (A2): its one-step planner (eq. 4-3) on
// oracle bounds, five runs per motion (Q2 = 1, 10, 1e2, 1e3, 1e4). `twin
// plan-grid` prints its own cells beside these and says which agree.
#pragma once

#include <string>

namespace twin::closed_loop {

struct ThesisCell {
  // -1: no such experiment in the thesis's grid ("-"); 0: all five infeasible ("x").
  int successes = -1;
  double mean_offset_deg = 0;  // over the successful runs only
};

// The thesis's cell for axis (0 = A1, 1 = A2), pose and payload; successes -1
// when the thesis has no table for the axis or no such cell.
ThesisCell thesis_table_cell(int axis, const std::string& pose, double payload_kg);

// Agreement as issue 16 asks: successes within +-1 of the thesis's, and the mean
// end offset within a factor 2 of its (when both have successes).
struct CellAgreement {
  bool successes = false, offset = false;
};
CellAgreement agree(const ThesisCell& thesis, int successes, double mean_offset_deg);

}  // namespace twin::closed_loop
