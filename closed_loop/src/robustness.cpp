#include "twin/closed_loop/robustness.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "twin/core/checked_input.hpp"
#include "twin/limiter/dataset.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/sim/cell.hpp"
#include "twin/sim/truth.hpp"
#include "twin/plots/plots.hpp"

namespace twin::closed_loop {
namespace fs = std::filesystem;

bool RobustnessOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (cells < 1 || cells > 100000) return fail("--cells: expected 1..100000, got " + std::to_string(cells));
  if (!(spread >= 0 && spread <= 0.5)) return fail("--spread: expected 0..0.5, got " + std::to_string(spread));
  if (splits.empty()) return fail("--splits: expected at least one of test, offgrid, sync, all");
  if (jobs < 1) return fail("--jobs: expected >= 1");
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count)
    return fail("--shard: expected i/n with 0 <= i < n");
  if (out.empty()) return fail("--out: required");
  if (spec.bounds == app::BoundsKind::kOracle) return fail("--bounds: oracle knows the truth; the sweep judges learned bounds");
  return true;
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string cell_dir(const std::string& out, int index) {
  char name[32];
  std::snprintf(name, sizeof name, "cell_%03d", index);
  return (fs::path(out) / name).string();
}

std::string read_text(const std::string& path) { return core::read_file(path, core::kMaxModelBytes, "campaign result file"); }

nlohmann::json stats_json(const CampaignStats& s) {
  return {{"runs", s.runs},
          {"reached", s.reached},
          {"stops", s.stops},
          {"time_ratio_mean", s.time_ratio_mean},
          {"time_ratio_max", s.time_ratio_max},
          {"worst_limit_ratio", s.worst_limit_ratio},
          {"final_error_max", s.final_error_max}};
}

CampaignStats stats_of(const nlohmann::json& j) {
  CampaignStats s;
  s.runs = j.at("runs");
  s.reached = j.at("reached");
  s.stops = j.at("stops");
  s.time_ratio_mean = j.at("time_ratio_mean");
  s.time_ratio_max = j.at("time_ratio_max");
  s.worst_limit_ratio = j.at("worst_limit_ratio");
  s.final_error_max = j.at("final_error_max");
  return s;
}

nlohmann::json result_json(const CellResult& c, double spread) {
  return {{"index", c.index}, {"seed", c.seed},         {"key", c.key},         {"spread", spread},
          {"stats", stats_json(c.stats)}, {"record_s", c.record_s}, {"train_s", c.train_s}, {"plan_s", c.plan_s}};
}

CellResult result_of(const nlohmann::json& j) {
  CellResult c;
  c.index = j.at("index");
  c.seed = j.at("seed");
  c.key = j.at("key");
  c.stats = stats_of(j.at("stats"));
  c.record_s = j.at("record_s");
  c.train_s = j.at("train_s");
  c.plan_s = j.at("plan_s");
  return c;
}

// One cell, start to end: its own folder, its own data and models.
CellResult run_cell(const RobustnessOptions& o, int index, RunProgress* progress) {
  CellResult result;
  result.index = index;
  result.seed = o.seed + static_cast<std::uint64_t>(index);
  const std::string dir = cell_dir(o.out, index);
  fs::create_directories(dir);
  const std::string cell_file = (fs::path(dir) / "cell.json").string();
  const sim::Cell cell = sim::random_cell(result.seed, o.spread);
  result.key = "cell:" + sim::cell_hash(cell);
  limiter::write_file_atomically(cell_file, sim::write_cell(cell));
  const sim::TruthSpec truth = sim::parse_truth("cell:" + fs::absolute(cell_file).string());

  auto t0 = std::chrono::steady_clock::now();
  const std::string data = (fs::path(dir) / "data").string();
  record_grid(data, {0, 1, 2, 3, 4, 5, 6}, 1, o.jobs, GridKind::kThesis, truth);
  result.record_s = seconds_since(t0);

  // The learner: the nominal model, the recordings, the declared tool.
  t0 = std::chrono::steady_clock::now();
  const std::string models_dir = (fs::path(dir) / "models").string();
  for (int axis = 0; axis < models::kAxes; ++axis) {
    const limiter::Dataset d = limiter::build_dataset(data, axis);
    const std::string path = limiter::envelope_path(models_dir, axis);
    fs::create_directories(fs::path(path).parent_path());
    limiter::EnvelopeModel::train(d).save(path);
  }
  result.train_s = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  const models::RobotDescription robot = models::load_default_robot();
  std::string csv;
  std::vector<CampaignRun> all;
  for (Split split : o.splits) {
    CampaignOptions campaign;
    campaign.planners = {o.spec.planner};
    campaign.split = split;
    campaign.jobs = o.jobs;
    campaign.spec = o.spec;
    campaign.spec.motion.truth = truth;
    campaign.spec.model_dir = models_dir;
    std::vector<CampaignRun> runs = campaign_runs(robot, campaign);
    char label[64];
    std::snprintf(label, sizeof label, "cell %d, %s: ", index, to_string(split));
    progress->label = label;
    run_campaign(robot, campaign, &runs, progress);
    for (const CampaignRun& r : runs) {
      if (!r.error.empty())
        throw std::runtime_error(dir + ": " + r.axes_label() + " " + r.pose + ": " + r.error);
      csv += std::to_string(index) + "," + to_string(split) + "," + runs_csv_row(r, false) + "\n";
      all.push_back(r);
    }
  }
  result.plan_s = seconds_since(t0);
  std::vector<const CampaignRun*> pointers;
  for (const CampaignRun& r : all) pointers.push_back(&r);
  result.stats = campaign_stats(pointers);
  limiter::write_file_atomically((fs::path(dir) / "runs.csv").string(), csv);
  // Last: its presence says the cell is done.
  limiter::write_file_atomically((fs::path(dir) / "result.json").string(), result_json(result, o.spread).dump(1) + "\n");
  return result;
}

// A finished cell of an earlier run, if it is this sweep's (same cell, same spread).
bool load_cell(const std::string& dir, const std::string& key, double spread, CellResult* out) {
  const fs::path file = fs::path(dir) / "result.json";
  if (!fs::exists(file)) return false;
  const nlohmann::json j = nlohmann::json::parse(read_text(file.string()));
  if (j.at("key") != key || j.at("spread") != spread) return false;
  *out = result_of(j);
  return true;
}

std::string runs_header() { return "cell,split," + runs_csv_header(false) + "\n"; }

// cells.csv and runs.csv over `cells`, from their folders under `dirs_of`.
RobustnessSummary write_summary(const std::map<int, std::pair<CellResult, std::string>>& cells, double spread,
                                const std::string& out) {
  RobustnessSummary summary;
  summary.spread = spread;
  std::string cells_csv =
      "cell,seed,key,spread,runs,reached,stops,time_ratio_mean,time_ratio_max,worst_limit_ratio,record_s,train_s,plan_s\n";
  std::string runs_csv = runs_header();
  double ratio_sum = 0;
  for (const auto& [index, entry] : cells) {
    const CellResult& c = entry.first;
    char line[512];
    std::snprintf(line, sizeof line, "%d,%llu,%s,%g,%zu,%zu,%zu,%.5f,%.5f,%.5f,%.2f,%.2f,%.2f\n", c.index,
                  static_cast<unsigned long long>(c.seed), c.key.c_str(), spread, c.stats.runs, c.stats.reached,
                  c.stats.stops, c.stats.time_ratio_mean, c.stats.time_ratio_max, c.stats.worst_limit_ratio,
                  c.record_s, c.train_s, c.plan_s);
    cells_csv += line;
    runs_csv += read_text((fs::path(entry.second) / "runs.csv").string());
    summary.cells.push_back(c);
    CampaignStats& s = summary.stats;
    s.runs += c.stats.runs;
    s.reached += c.stats.reached;
    s.stops += c.stats.stops;
    ratio_sum += c.stats.time_ratio_mean * c.stats.reached;
    s.time_ratio_max = std::max(s.time_ratio_max, c.stats.time_ratio_max);
    s.worst_limit_ratio = std::max(s.worst_limit_ratio, c.stats.worst_limit_ratio);
    s.final_error_max = std::max(s.final_error_max, c.stats.final_error_max);
    summary.record_s += c.record_s;
    summary.train_s += c.train_s;
    summary.plan_s += c.plan_s;
  }
  summary.stats.time_ratio_mean = summary.stats.reached ? ratio_sum / summary.stats.reached : 0;
  fs::create_directories(out);
  limiter::write_file_atomically((fs::path(out) / "cells.csv").string(), cells_csv);
  limiter::write_file_atomically((fs::path(out) / "runs.csv").string(), runs_csv);
  return summary;
}

}  // namespace

RobustnessSummary run_robustness(const RobustnessOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  app::validate(o.spec);
  std::map<int, std::pair<CellResult, std::string>> cells;
  RunProgress progress;
  for (int index = o.shard_index; index < o.cells; index += o.shard_count) {
    const std::string dir = cell_dir(o.out, index);
    const std::string key = "cell:" + sim::cell_hash(sim::random_cell(o.seed + index, o.spread));
    CellResult result;
    if (!load_cell(dir, key, o.spread, &result)) result = run_cell(o, index, &progress);
    cells[index] = {result, dir};
  }
  std::fprintf(stderr, "\n");
  return write_summary(cells, o.spread, o.out);
}

RobustnessSummary merge_robustness(const std::vector<std::string>& dirs, const std::string& out) {
  std::map<int, std::pair<CellResult, std::string>> cells;
  double spread = NAN;
  for (const std::string& dir : dirs) {
    if (!fs::is_directory(dir)) throw std::invalid_argument("--merge: " + dir + " is not a folder");
    for (const auto& entry : fs::directory_iterator(dir)) {
      const fs::path file = entry.path() / "result.json";
      if (!entry.is_directory() || entry.path().filename().string().rfind("cell_", 0) != 0 || !fs::exists(file))
        continue;
      const nlohmann::json result = nlohmann::json::parse(read_text(file.string()));
      const CellResult c = result_of(result);
      const double s = result.at("spread");
      if (!std::isnan(spread) && s != spread)
        throw std::invalid_argument("--merge: " + file.string() + " has spread " + std::to_string(s) + ", others " +
                                    std::to_string(spread));
      spread = s;
      if (cells.count(c.index))
        throw std::invalid_argument("--merge: cell " + std::to_string(c.index) + " is in " + cells[c.index].second +
                                    " and " + entry.path().string());
      cells[c.index] = {c, entry.path().string()};
    }
  }
  if (cells.empty()) throw std::invalid_argument("--merge: no finished cell in the folders given");
  return write_summary(cells, spread, out);
}

nlohmann::json to_json(const RobustnessSummary& s, const std::string& out) {
  const CampaignStats& st = s.stats;
  return {{"cells", s.cells.size()},
          {"spread", s.spread},
          {"runs", st.runs},
          {"reached", st.reached},
          {"stops", st.stops},
          {"time_ratio_mean", st.time_ratio_mean},
          {"time_ratio_max", st.time_ratio_max},
          {"worst_limit_ratio", st.worst_limit_ratio},
          {"record_s", s.record_s},
          {"train_s", s.train_s},
          {"plan_s", s.plan_s},
          {"out", out}};
}

void plot_robustness(const std::string& out) {
  plots::PlotRequest plot;
  plot.kind = "robustness";
  plot.in = out + "/cells.csv";
  plot.out = out + "/robustness.png";
  plots::draw_plot(plot);
}

}  // namespace twin::closed_loop
