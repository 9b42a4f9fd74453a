#include "twin/closed_loop/tune.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "twin/closed_loop/campaign.hpp"
#include "twin/closed_loop/model_store.hpp"
#include "twin/core/checked_input.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/plots/plots.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::closed_loop {
namespace {
namespace fs = std::filesystem;
using app::ClosedLoopResult;
using app::ClosedLoopSpec;

constexpr const char* kRowHeader =
    "index,alpha,gamma,axis,pose,payload_kg,seed,reached,stops,stop_reason,time_ratio,final_error,max_limit_ratio\n";

std::string number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", value);
  return buf;
}

// "0,0.1,0.2" or "START:STOP:STEP" (STOP included), each >= 0.
std::vector<double> parse_values(const std::string& option, const std::string& text) {
  std::vector<double> out;
  const std::vector<std::string> range = sim::split_text(text, ':');
  if (range.size() == 3) {
    const double start = sim::parse_number(option, range[0]), stop = sim::parse_number(option, range[1]),
                 step = sim::parse_number(option, range[2]);
    if (!(step > 0) || stop < start)
      throw std::invalid_argument(option + ": expected START:STOP:STEP with STEP > 0 and STOP >= START, got \"" + text + "\"");
    const long count = static_cast<long>(std::floor((stop - start) / step + 1e-9)) + 1;
    if (count > 10000) throw std::invalid_argument(option + ": " + std::to_string(count) + " values, expected <= 10000");
    // Rounded to 12 digits so that 0.1 + 2 * 0.1 prints as 0.3.
    for (long k = 0; k < count; ++k) out.push_back(std::round((start + k * step) * 1e12) / 1e12);
  } else if (range.size() == 1) {
    for (const std::string& item : sim::split_text(text, ',')) out.push_back(sim::parse_number(option, item));
  } else {
    throw std::invalid_argument(option + ": expected a list (0,0.1) or START:STOP:STEP, got \"" + text + "\"");
  }
  if (out.empty()) throw std::invalid_argument(option + ": expected at least one value");
  for (double v : out)
    if (v < 0) throw std::invalid_argument(option + ": expected values >= 0, got " + text);
  return out;
}

struct Motion {
  int axis = 0;
  std::string pose;
  double payload = 0;
};

// What fixes every row of a sweep: tune.json holds it, its hash is the sweep's key.
struct Sweep {
  std::vector<std::pair<double, double>> pairs;
  std::vector<Motion> motions;
  int seeds = 1;
  std::string truth = "reference";
  bool calibrate = true;
  std::string dataset;  // the recordings' hashes, per axis

  size_t runs() const { return pairs.size() * motions.size() * seeds; }
  size_t runs_per_pair() const { return motions.size() * seeds; }
  size_t pair_of(size_t index) const { return index / runs_per_pair(); }
  size_t motion_of(size_t index) const { return index / seeds % motions.size(); }
  int seed_of(size_t index) const { return static_cast<int>(index % seeds) + 1; }

  nlohmann::json json() const {
    nlohmann::json p = nlohmann::json::array(), m = nlohmann::json::array();
    for (const auto& [a, g] : pairs) p.push_back({a, g});
    for (const Motion& x : motions) m.push_back({models::axis_name(x.axis), x.pose, x.payload});
    return {{"format", "twin-tune 1"}, {"pairs", p}, {"motions", m}, {"seeds", seeds},
            {"truth", truth}, {"calibrated", calibrate}, {"dataset", dataset}};
  }
  std::string key() const { return models::hash_text(json().dump()); }
};

// tune.json: the sweep, its key, and which shard of it a folder holds.
void write_manifest(const std::string& out, const Sweep& sweep, int shard, int shards) {
  nlohmann::json manifest = sweep.json();
  manifest["key"] = sweep.key();
  manifest["shard"] = {shard, shards};
  limiter::write_file_atomically(out + "/tune.json", manifest.dump(1) + "\n");
}

// The sweep of a folder's tune.json, checked against its own key; *key is the key.
Sweep read_manifest(const std::string& dir, std::string* key) {
  const std::string path = dir + "/tune.json";
  if (!std::filesystem::exists(path)) throw std::runtime_error(path + ": cannot open (not a twin tune output folder)");
  const std::string text = core::read_file(path, core::kMaxConfigBytes, "tune.json");
  Sweep sweep;
  try {
    const nlohmann::json m = nlohmann::json::parse(text);
    *key = m.value("key", std::string());
    for (const auto& p : m.at("pairs")) sweep.pairs.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
    for (const auto& x : m.at("motions"))
      sweep.motions.push_back({models::axis_index(x.at(0).get<std::string>()), x.at(1).get<std::string>(), x.at(2).get<double>()});
    sweep.seeds = m.at("seeds").get<int>();
    sweep.truth = m.at("truth").get<std::string>();
    sweep.calibrate = m.at("calibrated").get<bool>();
    sweep.dataset = m.at("dataset").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(path + ": malformed: " + e.what());
  }
  return sweep;
}

// The rows in index order under an optional first line (a shard's pair cache
// names its sweep there).
void write_rows(const std::string& path, const std::string& first_line, std::vector<TuneRow> rows) {
  std::sort(rows.begin(), rows.end(), [](const TuneRow& a, const TuneRow& b) { return a.index < b.index; });
  std::string text = first_line + kRowHeader;
  for (const TuneRow& r : rows) text += tune_row_text(r);
  limiter::write_file_atomically(path, text);
}

// A field of a row, or a one-line error naming the file, line and column.
class RowFields {
 public:
  RowFields(const std::string& line, const std::string& where) : where_(where) {
    // The stop reason is quoted and may hold commas: the fields around it are split apart.
    const size_t open = line.find('"'), close = line.rfind('"');
    if (open == std::string::npos || close == open || close + 1 >= line.size() || line[close + 1] != ',')
      fail("expected the quoted stop_reason");
    head_ = sim::split_text(line.substr(0, open), ',');
    tail_ = sim::split_text(line.substr(close + 2), ',');
    reason_ = line.substr(open + 1, close - open - 1);
    if (head_.size() != 10 || !head_.back().empty() || tail_.size() != 3) fail("expected 13 fields");
  }
  const std::string& text(int k) const { return k < 9 ? head_[k] : tail_[k - 10]; }
  const std::string& reason() const { return reason_; }
  double real(int k, const char* name) const {
    char* end = nullptr;
    const double x = std::strtod(text(k).c_str(), &end);
    if (text(k).empty() || *end != '\0' || !std::isfinite(x)) fail(std::string(name) + ": expected a number");
    return x;
  }
  unsigned long long whole(int k, const char* name) const {
    char* end = nullptr;
    const unsigned long long x = std::strtoull(text(k).c_str(), &end, 10);
    if (text(k).empty() || *end != '\0' || text(k)[0] == '-') fail(std::string(name) + ": expected a whole number");
    return x;
  }
  [[noreturn]] void fail(const std::string& what) const { throw std::runtime_error(where_ + ": " + what); }

 private:
  std::string where_, reason_;
  std::vector<std::string> head_, tail_;
};

TuneRow parse_row(const std::string& line, const std::string& where) {
  const RowFields f(line, where);
  TuneRow r;
  r.index = static_cast<size_t>(f.whole(0, "index"));
  r.alpha = f.real(1, "alpha");
  r.gamma = f.real(2, "gamma");
  r.axis = models::axis_index(f.text(3));
  if (r.axis < 0) f.fail("axis: expected A1..A6 or E1");
  r.pose = f.text(4);
  r.payload_kg = f.real(5, "payload_kg");
  r.seed = static_cast<int>(f.whole(6, "seed"));
  r.reached = f.whole(7, "reached") != 0;
  r.stops = static_cast<size_t>(f.whole(8, "stops"));
  r.stop_reason = f.reason();
  r.time_ratio = f.real(10, "time_ratio");
  r.final_error = f.real(11, "final_error");
  r.max_limit_ratio = f.real(12, "max_limit_ratio");
  return r;
}

// A run's row as the file will hold it (six digits): a sweep and the merge of its
// shards then summarize the very same numbers.
TuneRow row_of_run(size_t index, double alpha, double gamma, const Motion& m, int seed, const ClosedLoopResult& r) {
  std::string reason = r.stops.empty() ? "" : r.stops[0].describe();
  if (reason.empty() && !r.reached) reason = "not reached: " + r.planner_result;
  const TuneRow row{index, alpha, gamma, m.axis, m.pose, m.payload, seed, r.reached,
                    r.stops.size(), reason, r.time_ratio, r.final_error, r.max_limit_ratio};
  std::string line = tune_row_text(row);
  line.pop_back();
  return parse_row(line, "run " + std::to_string(index));
}

}  // namespace

std::string test_payloads_text() {
  std::string text;
  for (double kg : limiter::DatasetOptions().test_payloads) text += (text.empty() ? "" : ",") + number(kg);
  return text;
}


std::string tune_row_text(const TuneRow& r) {
  char buf[512];
  std::snprintf(buf, sizeof buf, "%zu,%s,%s,%s,%s,%g,%d,%d,%zu,\"%s\",%.6f,%.6g,%.6f\n", r.index, number(r.alpha).c_str(),
                number(r.gamma).c_str(), models::axis_name(r.axis), r.pose.c_str(), r.payload_kg, r.seed,
                r.reached ? 1 : 0, r.stops, r.stop_reason.c_str(), r.time_ratio, r.final_error, r.max_limit_ratio);
  return buf;
}

std::vector<TuneRow> read_tune_rows(const std::string& path, bool comment_first) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<TuneRow> rows;
  std::string line;
  long number_of_line = 0;
  if (comment_first) core::read_line(in, line, path, ++number_of_line);
  if (!core::read_line(in, line, path, ++number_of_line) || line + "\n" != kRowHeader)
    throw std::runtime_error(path + ":" + std::to_string(number_of_line) + ": expected the header " +
                             std::string(kRowHeader, std::strlen(kRowHeader) - 1));
  while (core::read_line(in, line, path, ++number_of_line))
    rows.push_back(parse_row(line, path + ":" + std::to_string(number_of_line)));
  return rows;
}

namespace {

nlohmann::json pair_json(const PairSummary& p) {
  return {{"alpha", p.alpha}, {"gamma", p.gamma}, {"stop_rate", p.stop_rate()},
          {"time_ratio", std::isfinite(p.time_ratio()) ? nlohmann::json(p.time_ratio()) : nlohmann::json(nullptr)},
          {"runs", p.runs}, {"reached", p.reached}, {"stopped", p.stopped}};
}

// Per pair over its rows, and the front: no other pair stops less often and is
// as fast, or as rarely and faster.
std::vector<PairSummary> summarize_pairs(const Sweep& sweep, const std::vector<TuneRow>& rows) {
  std::vector<PairSummary> pairs(sweep.pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) pairs[k].alpha = sweep.pairs[k].first, pairs[k].gamma = sweep.pairs[k].second;
  for (const TuneRow& row : rows) {
    PairSummary& p = pairs[sweep.pair_of(row.index)];
    ++p.runs;
    p.stopped += row.stops != 0;
    if (row.reached)
      ++p.reached, p.time_ratio_sum += row.time_ratio, p.time_ratio_max = std::max(p.time_ratio_max, row.time_ratio);
    p.final_error_max = std::max(p.final_error_max, row.final_error);
    p.limit_ratio_max = std::max(p.limit_ratio_max, row.max_limit_ratio);
  }
  for (PairSummary& p : pairs) {
    p.pareto = p.reached > 0;
    for (const PairSummary& q : pairs)
      if (&q != &p && q.reached > 0 && q.stop_rate() <= p.stop_rate() && q.time_ratio() <= p.time_ratio() &&
          (q.stop_rate() < p.stop_rate() || q.time_ratio() < p.time_ratio()))
        p.pareto = false;
  }
  return pairs;
}

// The fastest pair that reached every target without a controlled stop, or null.
const PairSummary* recommended(const std::vector<PairSummary>& pairs) {
  const PairSummary* best = nullptr;
  for (const PairSummary& p : pairs)
    if (p.stopped == 0 && p.reached == p.runs && p.runs > 0 && (!best || p.time_ratio() < best->time_ratio())) best = &p;
  return best;
}

// pairs.csv (every pair) and front.csv (the pairs that reached, for the plot); the
// front's pairs as JSON.
nlohmann::json write_pair_tables(const std::string& out, const std::vector<PairSummary>& pairs) {
  std::string table = "alpha,gamma,runs,reached,stopped,stop_rate,time_ratio_mean,time_ratio_max,final_error_max,"
                      "max_limit_ratio,pareto\n";
  std::string front = "# twin tune: every pair; pareto = 1 on the front of stop rate against time ratio\n"
                      "alpha,gamma,stop_rate,time_ratio,pareto\n";
  char buf[256];
  nlohmann::json front_json = nlohmann::json::array();
  for (const PairSummary& p : pairs) {
    std::snprintf(buf, sizeof buf, "%s,%s,%d,%d,%d,%.6f,%.6f,%.6f,%.6g,%.6f,%d\n", number(p.alpha).c_str(),
                  number(p.gamma).c_str(), p.runs, p.reached, p.stopped, p.stop_rate(),
                  p.reached ? p.time_ratio() : 0.0, p.time_ratio_max, p.final_error_max, p.limit_ratio_max,
                  p.pareto ? 1 : 0);
    table += buf;
    if (!p.reached) continue;  // no time ratio to place it at
    std::snprintf(buf, sizeof buf, "%s,%s,%.6f,%.6f,%d\n", number(p.alpha).c_str(), number(p.gamma).c_str(),
                  p.stop_rate(), p.time_ratio(), p.pareto ? 1 : 0);
    front += buf;
    if (p.pareto) front_json.push_back(pair_json(p));
  }
  limiter::write_file_atomically(out + "/pairs.csv", table);
  limiter::write_file_atomically(out + "/front.csv", front);
  return front_json;
}

// Everything after the runs: per pair, the Pareto front, the recommended pair
// and the plot; from the rows and the sweep alone.
nlohmann::json finish(const Sweep& sweep, const std::vector<TuneRow>& rows, const std::string& out, bool plot) {
  const std::vector<PairSummary> pairs = summarize_pairs(sweep, rows);
  const PairSummary* best = recommended(pairs);
  nlohmann::json summary = {{"runs", rows.size()},
                            {"pairs", pairs.size()},
                            {"recommended", best ? pair_json(*best) : nlohmann::json(nullptr)},
                            {"front", write_pair_tables(out, pairs)}};
  // The file names no folder: a merge writes exactly what the unsharded sweep does.
  limiter::write_file_atomically(out + "/summary.json", summary.dump(1) + "\n");
  summary["out"] = out;
  // A sweep where no run reached has no time ratio to place a pair at: no plot.
  const bool any_reached = std::any_of(pairs.begin(), pairs.end(), [](const PairSummary& p) { return p.reached > 0; });
  if (plot && any_reached) {
    plots::PlotRequest request;
    request.kind = "front";
    request.in = out + "/front.csv";
    request.out = out + "/front.png";
    request.title = "twin tune: controlled stops against time, per (alpha, gamma)";
    plots::draw_plot(request);
  }
  return summary;
}

Sweep make_sweep(const TuneOptions& o, std::map<int, limiter::Dataset>* datasets) {
  Sweep s;
  for (double a : parse_values("--alpha", o.alphas))
    for (double g : parse_values("--gamma", o.gammas)) s.pairs.push_back({a, g});
  if (o.seeds < 1) throw std::invalid_argument("--seeds: expected >= 1, got " + std::to_string(o.seeds));
  s.seeds = o.seeds;
  const std::vector<std::string> poses = o.poses.empty() ? sim::pose_names() : sim::split_text(o.poses, ',');
  const std::vector<double> payloads = parse_values("--payload", o.payloads);
  const std::vector<int> axes = sim::parse_joints(o.joints);
  for (int axis : axes)
    for (const std::string& pose : poses) {
      if (!sim::find_pose(axis, pose)) throw std::invalid_argument("--pose: no pose \"" + pose + "\" of " + models::axis_name(axis));
      for (double payload : payloads) s.motions.push_back({axis, pose, payload});
    }
  s.truth = o.spec.motion.truth.key;
  s.calibrate = !o.uncalibrated;
  const LearningOptions learning;  // the default dataset, recorded where missing
  for (int axis : axes) {
    const limiter::Dataset d = limiter::build_dataset(learning.data_dirs(), axis, learning.dataset_options());
    s.dataset += std::string(models::axis_name(axis)) + ":" + d.hash + " ";
    datasets->emplace(axis, d);
  }
  return s;
}

// One shard's share of a sweep, as it runs.
struct ShardRun {
  explicit ShardRun(const TuneOptions& o) : options(o), base(o.spec) {}
  const TuneOptions& options;
  ClosedLoopSpec base;  // safe-brake; the motion each run's
  Sweep sweep;
  std::map<int, limiter::Dataset> datasets;
  std::vector<int> axes;
  int shard = 0, shards = 1;
  std::string first_line;  // of each pair's cache: the sweep and the shard
  models::RobotDescription robot;  // loaded once the options are known good
  RunProgress progress;
};

// The pair's runs of this shard, from its cache when complete for this very sweep.
std::vector<TuneRow> cached_pair(const ShardRun& s, const std::string& cache, size_t count) {
  std::ifstream cached(cache);
  std::string line;
  if (!cached || !core::read_line(cached, line, cache, 1) || line + "\n" != s.first_line) return {};
  std::vector<TuneRow> back = read_tune_rows(cache, true);
  return back.size() == count ? back : std::vector<TuneRow>();
}

// The runs of pair p this shard owns, run in parallel against its envelopes.
std::vector<TuneRow> run_pair(ShardRun& s, size_t p, const std::vector<size_t>& indices) {
  const auto [alpha, gamma] = s.sweep.pairs[p];
  limiter::EnvelopeOptions envelope;
  envelope.alpha = alpha;
  envelope.gamma = gamma;
  envelope.calibrate = s.sweep.calibrate;
  const std::string models_dir =
      s.options.models + "/alpha" + number(alpha) + "_gamma" + number(gamma) + (s.sweep.calibrate ? "" : "_uncalibrated");
  prepare_envelopes(models_dir, s.datasets, envelope);
  std::vector<TuneRow> rows(indices.size());
  std::vector<std::string> errors(indices.size());
  run_parallel(indices.size(), s.options.jobs, [&](size_t k) {
      const size_t index = indices[k];
      const Motion& m = s.sweep.motions[s.sweep.motion_of(index)];
      ClosedLoopSpec spec = s.base;
      spec.model_dir = models_dir;
      spec.motion.joints = {m.axis};
      spec.motion.pose = m.pose;
      spec.motion.payload_kg = m.payload;
      spec.motion.seed = s.sweep.seed_of(index);
      try {
        rows[k] = row_of_run(index, alpha, gamma, m, s.sweep.seed_of(index), run_closed_loop(s.robot, spec));
      } catch (const std::exception& e) {
        errors[k] = std::string(models::axis_name(m.axis)) + " " + m.pose + " " + number(m.payload) + " kg: " + e.what();
      }
    }, &s.progress);
  for (const std::string& e : errors)
    if (!e.empty()) throw std::runtime_error("alpha " + number(alpha) + " gamma " + number(gamma) + ": " + e);
  return rows;
}

// Every pair this shard owns: read back where done, else run and cached.
std::vector<TuneRow> run_shard(ShardRun& s) {
  std::vector<TuneRow> rows;
  s.progress.label = "tune: ";
  for (size_t i = s.shard; i < s.sweep.runs(); i += s.shards) ++s.progress.total;
  bool ran = false;  // any run here (else no progress line to end)
  for (size_t p = 0; p < s.sweep.pairs.size(); ++p) {
    const auto [alpha, gamma] = s.sweep.pairs[p];
    const std::string cache = s.options.out + "/pairs/alpha" + number(alpha) + "_gamma" + number(gamma) + ".csv";
    std::vector<size_t> indices;
    for (size_t i = p * s.sweep.runs_per_pair(); i < (p + 1) * s.sweep.runs_per_pair(); ++i)
      if (static_cast<int>(i % s.shards) == s.shard) indices.push_back(i);
    std::vector<TuneRow> pair_rows = cached_pair(s, cache, indices.size());
    if (!pair_rows.empty()) {
      s.progress.done += pair_rows.size();
    } else {
      if (indices.empty()) continue;
      ran = true;
      pair_rows = run_pair(s, p, indices);
      write_rows(cache, s.first_line, pair_rows);
    }
    rows.insert(rows.end(), pair_rows.begin(), pair_rows.end());
  }
  if (ran) std::fprintf(stderr, "\n");
  return rows;
}

}  // namespace

nlohmann::json run_tune(const TuneOptions& o) {
  ShardRun s(o);
  parse_shard(o.shard, &s.shard, &s.shards);
  if (o.jobs < 1) throw std::invalid_argument("--jobs: expected >= 1");
  s.base.planner = ClosedLoopSpec().planner;  // safe-brake: the planner the envelope is for
  validate(s.base);
  s.sweep = make_sweep(o, &s.datasets);
  for (const auto& [axis, d] : s.datasets) s.axes.push_back(axis);
  s.first_line = "# twin-tune " + s.sweep.key() + " shard " + std::to_string(s.shard) + "/" + std::to_string(s.shards) + "\n";
  fs::create_directories(o.out + "/pairs");
  s.robot = models::load_default_robot();
  const std::vector<TuneRow> rows = run_shard(s);
  write_rows(o.out + "/runs.csv", "", rows);
  write_manifest(o.out, s.sweep, s.shard, s.shards);
  if (s.shards > 1) return {{"shard", {s.shard, s.shards}}, {"runs", rows.size()}, {"out", o.out}};
  return finish(s.sweep, rows, o.out, !o.no_plot);
}

nlohmann::json merge_tune(const TuneOptions& o) {
  Sweep sweep;
  std::string key;
  std::vector<TuneRow> rows;
  for (size_t k = 0; k < o.merge.size(); ++k) {
    const std::string& dir = o.merge[k];
    std::string other;
    const Sweep read = read_manifest(dir, &other);
    if (k == 0) sweep = read, key = other;
    else if (other != key)
      throw std::runtime_error(dir + "/tune.json: key: another sweep than " + o.merge[0] +
                               "'s (pairs, motions, seeds, truth or recordings differ)");
    const std::vector<TuneRow> more = read_tune_rows(dir + "/runs.csv", false);
    rows.insert(rows.end(), more.begin(), more.end());
  }
  if (sweep.key() != key) throw std::runtime_error(o.merge[0] + "/tune.json: key: does not match its own sweep");
  std::sort(rows.begin(), rows.end(), [](const TuneRow& a, const TuneRow& b) { return a.index < b.index; });
  for (size_t k = 0; k < rows.size(); ++k)
    if (rows[k].index != k)
      throw std::runtime_error("merge: run " + std::to_string(std::min(k, rows[k].index)) +
                               (rows[k].index < k ? " is in two shards" : " is in no shard given"));
  if (rows.size() != sweep.runs())
    throw std::runtime_error("merge: " + std::to_string(rows.size()) + " of " + std::to_string(sweep.runs()) +
                             " runs; a shard is missing");
  fs::create_directories(o.out);
  write_rows(o.out + "/runs.csv", "", rows);
  write_manifest(o.out, sweep, 0, 1);
  return finish(sweep, rows, o.out, !o.no_plot);
}

}  // namespace twin::closed_loop
