// The robustness sweep (`twin robustness`): does what passes on the twin pass on
// a cell the learner was not built from? For each random cell (sim/cell.hpp):
// record the grid under that truth, train the envelope with the nominal model
// (the learner sees only the recordings and the declared tool), then run the
// planner with learned bounds over the splits, against that cell's controller.
//
// Layout of `out`: cell_NNN/ per cell (cell.json, data/, models/, runs.csv,
// result.json: a cell is done once result.json is there, so an interrupted
// sweep resumes), and cells.csv and runs.csv over all cells, in cell order.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/campaign.hpp"

namespace twin::closed_loop {

struct RobustnessOptions {
  int cells = 20;
  double spread = 0.15;
  std::uint64_t seed = 1;  // cell k is random_cell(seed + k, spread)
  std::vector<Split> splits = {Split::kTest, Split::kOffgrid, Split::kSync};
  int jobs = 1;
  int shard_index = 0, shard_count = 1;  // this shard runs the cells k with k % count == index
  std::string out;
  app::ClosedLoopSpec spec;  // planner, bounds, margin; truth and models are each cell's
  bool IsValid(std::string* why) const;
};

struct CellResult {
  int index = 0;
  std::uint64_t seed = 0;
  std::string key;            // the cell's truth key
  CampaignStats stats;        // over all its splits
  double record_s = 0, train_s = 0, plan_s = 0;
};

struct RobustnessSummary {
  double spread = 0;
  std::vector<CellResult> cells;  // in cell order
  CampaignStats stats;            // over all cells and splits
  double record_s = 0, train_s = 0, plan_s = 0;
};

// Runs (or resumes) the sweep; writes cells.csv and runs.csv of the cells this
// shard ran. Throws std::invalid_argument for bad options.
RobustnessSummary run_robustness(const RobustnessOptions& options);
// Shards' folders back into one: the cells of every folder (each once, of the
// same spread), cells.csv and runs.csv over them in cell order, exactly as one
// unsharded sweep writes them. Throws naming a folder or cell in conflict.
RobustnessSummary merge_robustness(const std::vector<std::string>& dirs, const std::string& out);

// The summary line of `twin robustness --json`.
nlohmann::json to_json(const RobustnessSummary& summary, const std::string& out);
// out/robustness.png from out/cells.csv: stops and time ratio per cell against spread.
void plot_robustness(const std::string& out);

}  // namespace twin::closed_loop
