#include "twin/closed_loop/thesis_tables.hpp"

#include <array>

namespace twin::closed_loop {
namespace {

constexpr std::array<double, 11> kPayloads = {0, 6, 16, 36, 56, 76, 106, 126, 146, 166, 176};
constexpr int kMissing = -1, kNone = 0;

struct Row {
  const char* pose;
  std::array<ThesisCell, kPayloads.size()> cells;
};

// Typed in from the thesis text: table 4-1 (p. 57), joint A1. Columns are the
// payloads above; "x" (every run infeasible) is 0, "-" (not recorded) is -1.
const std::array<Row, 4> kTable41 = {{
    {"transp", {{{3, 11.73}, {4, 11.84}, {3, 11.38}, {4, 8.42}, {3, 10.53}, {3, 10.20}, {kNone, 0}, {3, 11.47},
                 {3, 9.90}, {3, 11.70}, {3, 10.03}}}},
    {"shorter", {{{4, 3.83}, {4, 3.80}, {kMissing, 0}, {4, 3.55}, {kMissing, 0}, {4, 3.66}, {kMissing, 0}, {3, 3.88},
                  {kMissing, 0}, {kMissing, 0}, {3, 4.05}}}},
    {"conf1", {{{3, 10.57}, {3, 7.11}, {kNone, 0}, {kNone, 0}, {kNone, 0}, {kNone, 0}, {kNone, 0}, {3, 4.50},
                {3, 5.23}, {3, 5.23}, {3, 6.95}}}},
    {"conf2", {{{kNone, 0}, {kNone, 0}, {kMissing, 0}, {kNone, 0}, {kMissing, 0}, {kNone, 0}, {kMissing, 0},
                {kNone, 0}, {kMissing, 0}, {kMissing, 0}, {kNone, 0}}}},
}};

// Table 4-2 (p. 58), joint A2, the same layout.
const std::array<Row, 4> kTable42 = {{
    {"transp", {{{3, 0.48}, {3, 0.67}, {3, 0.98}, {kNone, 0}, {kNone, 0}, {kNone, 0}, {kNone, 0}, {kNone, 0},
                 {kNone, 0}, {kNone, 0}, {kNone, 0}}}},
    {"shorter", {{{kNone, 0}, {kNone, 0}, {kMissing, 0}, {kNone, 0}, {kMissing, 0}, {kNone, 0}, {kMissing, 0},
                  {kNone, 0}, {kMissing, 0}, {kMissing, 0}, {kNone, 0}}}},
    {"conf1", {{{3, 0.53}, {3, 0.49}, {4, 0.32}, {1, 0.46}, {kNone, 0}, {2, 1.61}, {4, 1.72}, {3, 2.74}, {4, 1.91},
                {4, 1.62}, {4, 1.93}}}},
    {"conf2", {{{4, 2.21}, {4, 2.07}, {kMissing, 0}, {3, 0.81}, {kMissing, 0}, {3, 0.25}, {kMissing, 0}, {4, 1.29},
                {kMissing, 0}, {kMissing, 0}, {5, 2.53}}}},
}};

}  // namespace

ThesisCell thesis_table_cell(int axis, const std::string& pose, double payload_kg) {
  if (axis != 0 && axis != 1) return {};
  for (const Row& row : axis == 0 ? kTable41 : kTable42) {
    if (pose != row.pose) continue;
    for (size_t k = 0; k < kPayloads.size(); ++k)
      if (kPayloads[k] == payload_kg) return row.cells[k];
  }
  return {};
}

CellAgreement agree(const ThesisCell& thesis, int successes, double mean_offset_deg) {
  CellAgreement a;
  if (thesis.successes < 0) return a;
  a.successes = successes >= thesis.successes - 1 && successes <= thesis.successes + 1;
  if (thesis.successes == 0 || successes == 0) {
    a.offset = thesis.successes == successes;  // no offset on either side to compare
  } else {
    a.offset = mean_offset_deg <= 2 * thesis.mean_offset_deg && thesis.mean_offset_deg <= 2 * mean_offset_deg;
  }
  return a;
}

}  // namespace twin::closed_loop
