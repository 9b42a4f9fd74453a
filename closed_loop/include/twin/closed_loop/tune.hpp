// twin tune: the envelope's (alpha, gamma) (eq. 3-3) swept against the twin.
//
// The sweep is a fixed order of runs: pairs (alpha-major), then motions (axis,
// pose, payload), then seeds. `--shard i/n` runs the indices with index % n == i;
// every shard writes the rows it ran, and `--merge` puts shards back together in
// index order, checked complete, into exactly what the unsharded sweep writes:
// the summary is computed from the rows as the files hold them. Timings stay out
// of the rows (they differ from run to run); everything else is seeded.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "twin/closed_loop/campaign.hpp"
#include "twin/closed_loop/closed_loop.hpp"
#include "twin/limiter/dataset.hpp"
#include "twin/limiter/envelope.hpp"

namespace twin::closed_loop {

// The pairs the thesis picked by hand: chapter 5 and figure 3-6.
inline constexpr const char* kTuneAlphas = "0,0.001,0.01,0.1,0.2,0.75,0.8";
inline constexpr const char* kTuneGammas = "0.22,0.4,0.9,1.5";
// The test split's payloads (limiter::DatasetOptions, table 3-1) as a list: "6,76".
std::string test_payloads_text();

struct TuneOptions {
  std::string alphas = kTuneAlphas, gammas = kTuneGammas;  // lists or START:STOP:STEP
  std::string joints = "A1,A2,A3,A4,A5,A6,E1";
  std::string poses;  // empty: every pose of table 3-1
  std::string payloads = test_payloads_text();
  int seeds = 3;
  std::string out = "out/tune";
  std::string models = "data/models/tune";  // each pair's envelopes, under it
  std::string shard = "0/1";
  std::vector<std::string> merge;  // shard folders to merge into out instead of running
  bool uncalibrated = false, no_plot = false;
  int jobs = default_jobs();
  app::ClosedLoopSpec spec;  // truth and margin; the planner is safe-brake, the motion each run's
};

// One run, as runs.csv holds it (one writer, one reader: tune_row_text and read_tune_rows).
struct TuneRow {
  size_t index = 0;
  double alpha = 0, gamma = 0;
  int axis = 0;
  std::string pose;
  double payload_kg = 0;
  int seed = 0;
  bool reached = false;
  size_t stops = 0;
  std::string stop_reason;
  double time_ratio = 0, final_error = 0, max_limit_ratio = 0;
};
std::string tune_row_text(const TuneRow& row);  // one CSV line, newline included
// The rows of a file written by the sweep, after its header (and a first comment
// line when `comment_first`); throws naming the file and line.
std::vector<TuneRow> read_tune_rows(const std::string& path, bool comment_first);

// A pair over its runs, and whether it is on the front of stop rate against time ratio.
struct PairSummary {
  double alpha = 0, gamma = 0;
  int runs = 0, reached = 0, stopped = 0;
  double time_ratio_sum = 0, time_ratio_max = 0, final_error_max = 0, limit_ratio_max = 0;
  bool pareto = false;
  double stop_rate() const { return runs ? static_cast<double>(stopped) / runs : 0; }
  double time_ratio() const { return reached ? time_ratio_sum / reached : INFINITY; }
};

// A sweep, or this shard of one, into options.out (runs.csv, tune.json; unsharded
// also pairs.csv, front.csv, summary.json, front.png). Resumable: a pair this
// shard finished for this very sweep is read back, not run again. Returns the
// summary (recommended pair, front), or for a shard {shard, runs, out}.
nlohmann::json run_tune(const TuneOptions& options);
// The shard folders of options.merge, checked to be one sweep and complete, into
// options.out: the files the unsharded sweep writes. Returns the summary.
nlohmann::json merge_tune(const TuneOptions& options);

}  // namespace twin::closed_loop
