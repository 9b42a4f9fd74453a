// twin tune: the envelope's (alpha, gamma) (eq. 3-3) swept against the twin.
//
// The sweep is a fixed order of runs: pairs (alpha-major), then motions (axis,
// pose, payload), then seeds. `--shard i/n` runs the indices with index % n == i;
// every shard writes the rows it ran, and `--merge` puts shards back together in
// index order, checked complete, into exactly what the unsharded sweep writes:
// the summary is computed from the rows' text alone. Timings stay out of the rows
// (they differ from run to run); everything else is seeded.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>

#include "twin/closed_loop/closed_loop.hpp"
#include "commands.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/plots/plots.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::app {
namespace {
namespace fs = std::filesystem;

// The pairs the thesis picked by hand: chapter 5 and figure 3-6.
constexpr const char* kDefaultAlphas = "0,0.001,0.01,0.1,0.2,0.75,0.8";
constexpr const char* kDefaultGammas = "0.22,0.4,0.9,1.5";
constexpr const char* kRowHeader =
    "index,alpha,gamma,axis,pose,payload_kg,seed,reached,stops,stop_reason,time_ratio,final_error,max_limit_ratio\n";

double parse_number(const std::string& option, const std::string& text) {
  size_t used = 0;
  double value = NAN;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value))
    throw std::invalid_argument(option + ": expected a number, got \"" + text + "\"");
  return value;
}

// "0,0.1,0.2" or "START:STOP:STEP" (STOP included), each >= 0.
std::vector<double> parse_values(const std::string& option, const std::string& text) {
  std::vector<double> out;
  const std::vector<std::string> range = split_text(text, ':');
  if (range.size() == 3) {
    const double start = parse_number(option, range[0]), stop = parse_number(option, range[1]),
                 step = parse_number(option, range[2]);
    if (!(step > 0) || stop < start)
      throw std::invalid_argument(option + ": expected START:STOP:STEP with STEP > 0 and STOP >= START, got \"" + text + "\"");
    const long count = static_cast<long>(std::floor((stop - start) / step + 1e-9)) + 1;
    if (count > 10000) throw std::invalid_argument(option + ": " + std::to_string(count) + " values, expected <= 10000");
    // Rounded to 12 digits so that 0.1 + 2 * 0.1 prints as 0.3.
    for (long k = 0; k < count; ++k) out.push_back(std::round((start + k * step) * 1e12) / 1e12);
  } else if (range.size() == 1) {
    for (const std::string& item : split_text(text, ',')) out.push_back(parse_number(option, item));
  } else {
    throw std::invalid_argument(option + ": expected a list (0,0.1) or START:STOP:STEP, got \"" + text + "\"");
  }
  if (out.empty()) throw std::invalid_argument(option + ": expected at least one value");
  for (double v : out)
    if (v < 0) throw std::invalid_argument(option + ": expected values >= 0, got " + text);
  return out;
}

std::string number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.12g", value);
  return buf;
}

struct Motion {
  int axis = 0;
  std::string pose;
  double payload = 0;
};

// What fixes every row of a sweep.
struct Sweep {
  std::vector<std::pair<double, double>> pairs;
  std::vector<Motion> motions;
  int seeds = 1;
  std::string truth = "reference";
  bool calibrate = true;
  std::string dataset;  // the recordings' hashes, per axis

  size_t runs() const { return pairs.size() * motions.size() * seeds; }
  size_t pair_of(size_t index) const { return index / (motions.size() * seeds); }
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

// The folder of a pair's envelopes under the models root.
std::string pair_models(const std::string& root, double alpha, double gamma, bool calibrate) {
  return root + "/alpha" + number(alpha) + "_gamma" + number(gamma) + (calibrate ? "" : "_uncalibrated");
}

// The envelopes of a pair for `axes`, trained where missing or made from other
// recordings or options.
void ensure_envelopes(const std::string& dir, const std::vector<int>& axes, const limiter::EnvelopeOptions& options,
                      const std::map<int, limiter::Dataset>& datasets) {
  for (int axis : axes) {
    const std::string path = limiter::envelope_path(dir, axis);
    const limiter::Dataset& d = datasets.at(axis);
    try {
      const limiter::EnvelopeModel m = limiter::EnvelopeModel::load(path, axis);
      if (m.dataset_hash() == d.hash && m.alpha() == options.alpha && m.gamma() == options.gamma &&
          m.calibrated() == options.calibrate)
        continue;
    } catch (const std::runtime_error&) {
      // missing or of an older format: trained below
    }
    fs::create_directories(fs::path(path).parent_path());
    limiter::EnvelopeModel::train(d, options).save(path);
  }
}

struct Row {
  size_t index = 0;
  std::string text;  // one CSV line, newline included
};

std::string format_row(size_t index, double alpha, double gamma, const Motion& m, int seed, const ClosedLoopResult& r) {
  std::string reason = r.stops.empty() ? "" : r.stops[0].describe();
  if (reason.empty() && !r.reached) reason = "not reached: " + r.planner_result;
  char buf[512];
  std::snprintf(buf, sizeof buf, "%zu,%s,%s,%s,%s,%g,%d,%d,%zu,\"%s\",%.6f,%.6g,%.6f\n", index, number(alpha).c_str(),
                number(gamma).c_str(), models::axis_name(m.axis), m.pose.c_str(), m.payload, seed, r.reached ? 1 : 0,
                r.stops.size(), reason.c_str(), r.time_ratio, r.final_error, r.max_limit_ratio);
  return buf;
}

// Rows of a CSV written by format_row, after its header; throws naming the file and line.
std::vector<Row> read_rows(const std::string& path, bool comment_first) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<Row> rows;
  std::string line;
  int number_of_line = 0;
  if (comment_first) std::getline(in, line), ++number_of_line;
  if (!std::getline(in, line) || line + "\n" != kRowHeader)
    throw std::runtime_error(path + ":" + std::to_string(number_of_line + 1) + ": expected the header " +
                             std::string(kRowHeader, std::strlen(kRowHeader) - 1));
  ++number_of_line;
  while (std::getline(in, line)) {
    ++number_of_line;
    const size_t comma = line.find(',');
    size_t used = 0;
    unsigned long long index = 0;
    try {
      index = std::stoull(line.substr(0, comma), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (comma == std::string::npos || used != comma)
      throw std::runtime_error(path + ":" + std::to_string(number_of_line) + ": expected a run index first");
    rows.push_back({static_cast<size_t>(index), line + "\n"});
  }
  return rows;
}

struct PairSummary {
  double alpha = 0, gamma = 0;
  int runs = 0, reached = 0, stopped = 0;
  double time_ratio_sum = 0, time_ratio_max = 0, final_error_max = 0, limit_ratio_max = 0;
  bool pareto = false;
  double stop_rate() const { return runs ? static_cast<double>(stopped) / runs : 0; }
  double time_ratio() const { return reached ? time_ratio_sum / reached : INFINITY; }
};

nlohmann::json pair_json(const PairSummary& p) {
  return {{"alpha", p.alpha}, {"gamma", p.gamma}, {"stop_rate", p.stop_rate()},
          {"time_ratio", std::isfinite(p.time_ratio()) ? nlohmann::json(p.time_ratio()) : nlohmann::json(nullptr)},
          {"runs", p.runs}, {"reached", p.reached}, {"stopped", p.stopped}};
}

// Everything after the runs: per pair, the Pareto front, the recommended pair
// and the plot; from the rows' text and the sweep alone.
nlohmann::json finish(const Sweep& sweep, const std::vector<Row>& rows, const std::string& out, bool plot) {
  std::vector<PairSummary> pairs(sweep.pairs.size());
  for (size_t k = 0; k < pairs.size(); ++k) pairs[k].alpha = sweep.pairs[k].first, pairs[k].gamma = sweep.pairs[k].second;
  for (const Row& row : rows) {
    // index,alpha,gamma,axis,pose,payload,seed,reached,stops,"reason",time_ratio,final_error,max_limit_ratio
    const size_t quote_end = row.text.rfind('"');
    const std::vector<std::string> head = split_text(row.text.substr(0, row.text.find('"')), ',');
    const std::vector<std::string> tail = split_text(row.text.substr(quote_end + 2), ',');
    PairSummary& p = pairs[sweep.pair_of(row.index)];
    ++p.runs;
    const bool reached = head.at(7) == "1";
    const double ratio = std::stod(tail.at(0));
    p.stopped += head.at(8) != "0";
    if (reached) ++p.reached, p.time_ratio_sum += ratio, p.time_ratio_max = std::max(p.time_ratio_max, ratio);
    p.final_error_max = std::max(p.final_error_max, std::stod(tail.at(1)));
    p.limit_ratio_max = std::max(p.limit_ratio_max, std::stod(tail.at(2)));
  }
  // The front: no other pair stops less often and is as fast, or as rarely and faster.
  for (PairSummary& p : pairs) {
    p.pareto = p.reached > 0;
    for (const PairSummary& q : pairs)
      if (&q != &p && q.reached > 0 && q.stop_rate() <= p.stop_rate() && q.time_ratio() <= p.time_ratio() &&
          (q.stop_rate() < p.stop_rate() || q.time_ratio() < p.time_ratio()))
        p.pareto = false;
  }
  const PairSummary* best = nullptr;
  for (const PairSummary& p : pairs)
    if (p.stopped == 0 && p.reached == p.runs && p.runs > 0 && (!best || p.time_ratio() < best->time_ratio())) best = &p;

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
  nlohmann::json summary = {{"runs", rows.size()},
                            {"pairs", pairs.size()},
                            {"recommended", best ? pair_json(*best) : nlohmann::json(nullptr)},
                            {"front", front_json}};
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
    draw_plot(request);
  }
  return summary;
}

void write_rows(const std::string& path, const std::string& first_line, std::vector<Row> rows) {
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.index < b.index; });
  std::string text = first_line + kRowHeader;
  for (const Row& r : rows) text += r.text;
  limiter::write_file_atomically(path, text);
}

void print_summary(const nlohmann::json& summary, bool json) {
  if (json) {
    std::cout << summary.dump() << std::endl;
    return;
  }
  const nlohmann::json& r = summary["recommended"];
  if (r.is_null()) {
    std::printf("tune: no pair ran without a controlled stop (%zu runs); see %s/pairs.csv\n",
                summary["runs"].get<size_t>(), summary["out"].get<std::string>().c_str());
    return;
  }
  std::printf("tune: recommended alpha %g, gamma %g: 0 stops over %d runs, time ratio mean %.4f; front of %zu pairs; "
              "%s/pairs.csv, front.png\n",
              r["alpha"].get<double>(), r["gamma"].get<double>(), r["runs"].get<int>(), r["time_ratio"].get<double>(),
              summary["front"].size(), summary["out"].get<std::string>().c_str());
}

struct Options {
  std::string alphas = kDefaultAlphas, gammas = kDefaultGammas;
  std::string joints = "A1,A2,A3,A4,A5,A6,E1";
  std::string poses;  // empty: every pose of table 3-1
  std::string payloads = "6,76";
  int seeds = 3;
  std::string out = "out/tune";
  std::string models = "data/models/tune";
  std::string shard = "0/1";
  std::vector<std::string> merge;
  bool uncalibrated = false, no_plot = false, json = false;
  int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  ClosedLoopSpec spec;
};

using closed_loop::parse_shard;

Sweep make_sweep(const Options& o, std::map<int, limiter::Dataset>* datasets) {
  Sweep s;
  for (double a : parse_values("--alpha", o.alphas))
    for (double g : parse_values("--gamma", o.gammas)) s.pairs.push_back({a, g});
  if (o.seeds < 1) throw std::invalid_argument("--seeds: expected >= 1, got " + std::to_string(o.seeds));
  s.seeds = o.seeds;
  const std::vector<std::string> poses = o.poses.empty() ? sim::pose_names() : split_text(o.poses, ',');
  const std::vector<double> payloads = parse_values("--payload", o.payloads);
  const std::vector<int> axes = parse_joints(o.joints);
  for (int axis : axes)
    for (const std::string& pose : poses) {
      if (!sim::find_pose(axis, pose)) throw std::invalid_argument("--pose: no pose \"" + pose + "\" of " + models::axis_name(axis));
      for (double payload : payloads) s.motions.push_back({axis, pose, payload});
    }
  s.truth = o.spec.truth;
  s.calibrate = !o.uncalibrated;
  LearningOptions learning;
  for (int axis : axes) {
    const limiter::Dataset d = limiter::build_dataset(learning.data_dirs(), axis, learning.dataset_options());
    s.dataset += std::string(models::axis_name(axis)) + ":" + d.hash + " ";
    datasets->emplace(axis, d);
  }
  return s;
}

void run_sweep(const Options& o) {
  int shard = 0, shards = 1;
  parse_shard(o.shard, &shard, &shards);
  if (o.jobs < 1) throw std::invalid_argument("--jobs: expected >= 1");
  ClosedLoopSpec base = o.spec;
  base.planner = "safe-brake";
  validate(base);
  std::map<int, limiter::Dataset> datasets;
  const Sweep sweep = make_sweep(o, &datasets);
  std::vector<int> axes;
  for (const auto& [axis, d] : datasets) axes.push_back(axis);
  const std::string key = sweep.key();
  const std::string first_line = "# twin-tune " + key + " shard " + std::to_string(shard) + "/" + std::to_string(shards) + "\n";
  fs::create_directories(o.out + "/pairs");

  const models::RobotDescription robot = models::load_default_robot();
  std::vector<Row> rows;
  RunProgress progress;
  progress.label = "tune: ";
  for (size_t i = shard; i < sweep.runs(); i += shards) ++progress.total;
  bool ran = false;  // any run here (else no progress line to end)
  for (size_t p = 0; p < sweep.pairs.size(); ++p) {
    const auto [alpha, gamma] = sweep.pairs[p];
    const std::string cache = o.out + "/pairs/alpha" + number(alpha) + "_gamma" + number(gamma) + ".csv";
    std::vector<size_t> indices;
    for (size_t i = p * sweep.motions.size() * sweep.seeds; i < (p + 1) * sweep.motions.size() * sweep.seeds; ++i)
      if (static_cast<int>(i % shards) == shard) indices.push_back(i);
    // Resumable: a pair this shard finished for this very sweep is read back.
    std::ifstream cached(cache);
    std::string line;
    if (cached && std::getline(cached, line) && line + "\n" == first_line) {
      std::vector<Row> back = read_rows(cache, true);
      if (back.size() == indices.size()) {
        progress.done += back.size();
        rows.insert(rows.end(), back.begin(), back.end());
        continue;
      }
    }
    if (indices.empty()) continue;
    limiter::EnvelopeOptions envelope;
    envelope.alpha = alpha;
    envelope.gamma = gamma;
    envelope.calibrate = sweep.calibrate;
    const std::string models_dir = pair_models(o.models, alpha, gamma, sweep.calibrate);
    ensure_envelopes(models_dir, axes, envelope, datasets);
    std::vector<Row> pair_rows(indices.size());
    std::vector<std::string> errors(indices.size());
    ran = true;
    run_parallel(indices.size(), o.jobs, [&](size_t k) {
        const size_t index = indices[k];
        const Motion& m = sweep.motions[sweep.motion_of(index)];
        ClosedLoopSpec spec = base;
        spec.model_dir = models_dir;
        spec.motion.joints = {m.axis};
        spec.motion.pose = m.pose;
        spec.motion.payload_kg = m.payload;
        spec.motion.seed = sweep.seed_of(index);
        try {
          pair_rows[k] = {index, format_row(index, alpha, gamma, m, sweep.seed_of(index), run_closed_loop(robot, spec))};
        } catch (const std::exception& e) {
          errors[k] = std::string(models::axis_name(m.axis)) + " " + m.pose + " " + number(m.payload) + " kg: " + e.what();
        }
      }, &progress);
    for (const std::string& e : errors)
      if (!e.empty()) throw std::runtime_error("alpha " + number(alpha) + " gamma " + number(gamma) + ": " + e);
    write_rows(cache, first_line, pair_rows);
    rows.insert(rows.end(), pair_rows.begin(), pair_rows.end());
  }
  if (ran) std::fprintf(stderr, "\n");
  write_rows(o.out + "/runs.csv", "", rows);
  nlohmann::json manifest = sweep.json();
  manifest["key"] = key;
  manifest["shard"] = {shard, shards};
  limiter::write_file_atomically(o.out + "/tune.json", manifest.dump(1) + "\n");
  if (shards > 1) {
    if (o.json) std::cout << nlohmann::json{{"shard", {shard, shards}}, {"runs", rows.size()}, {"out", o.out}}.dump() << std::endl;
    else std::printf("tune: shard %d/%d, %zu runs in %s (merge with twin tune --merge)\n", shard, shards, rows.size(), o.out.c_str());
    return;
  }
  print_summary(finish(sweep, rows, o.out, !o.no_plot), o.json);
}

void run_merge(const Options& o) {
  nlohmann::json first;
  std::vector<Row> rows;
  for (const std::string& dir : o.merge) {
    const std::string path = dir + "/tune.json";
    std::ifstream in(path);
    if (!in) throw std::runtime_error(path + ": cannot open (not a twin tune output folder)");
    nlohmann::json manifest;
    try {
      manifest = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(path + ": malformed: " + e.what());
    }
    if (first.is_null()) first = manifest;
    else if (manifest.value("key", std::string()) != first.value("key", std::string()))
      throw std::runtime_error(path + ": key: another sweep than " + o.merge[0] + "'s (pairs, motions, seeds, truth or recordings differ)");
    const std::vector<Row> more = read_rows(dir + "/runs.csv", false);
    rows.insert(rows.end(), more.begin(), more.end());
  }
  Sweep sweep;
  try {
    for (const auto& p : first.at("pairs")) sweep.pairs.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
    for (const auto& m : first.at("motions"))
      sweep.motions.push_back({models::axis_index(m.at(0).get<std::string>()), m.at(1).get<std::string>(), m.at(2).get<double>()});
    sweep.seeds = first.at("seeds").get<int>();
    sweep.truth = first.at("truth").get<std::string>();
    sweep.calibrate = first.at("calibrated").get<bool>();
    sweep.dataset = first.at("dataset").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(o.merge[0] + "/tune.json: malformed: " + e.what());
  }
  if (sweep.key() != first.value("key", std::string()))
    throw std::runtime_error(o.merge[0] + "/tune.json: key: does not match its own sweep");
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.index < b.index; });
  for (size_t k = 0; k < rows.size(); ++k)
    if (rows[k].index != k)
      throw std::runtime_error("merge: run " + std::to_string(std::min(k, rows[k].index)) +
                               (rows[k].index < k ? " is in two shards" : " is in no shard given"));
  if (rows.size() != sweep.runs())
    throw std::runtime_error("merge: " + std::to_string(rows.size()) + " of " + std::to_string(sweep.runs()) +
                             " runs; a shard is missing");
  fs::create_directories(o.out);
  write_rows(o.out + "/runs.csv", "", rows);
  nlohmann::json manifest = sweep.json();
  manifest["key"] = sweep.key();
  manifest["shard"] = {0, 1};
  limiter::write_file_atomically(o.out + "/tune.json", manifest.dump(1) + "\n");
  print_summary(finish(sweep, rows, o.out, !o.no_plot), o.json);
}

}  // namespace

void register_tune(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "tune", "sweep the envelope's (alpha, gamma) against the twin: stops against time, the front, a recommended pair");
  auto* o = new Options;
  cmd->add_option("--alpha", o->alphas, "alpha values: a list (0,0.1) or START:STOP:STEP")->capture_default_str();
  cmd->add_option("--gamma", o->gammas, "gamma values: a list or START:STOP:STEP")->capture_default_str();
  cmd->add_option("--joint", o->joints, "axes of the motion set")->capture_default_str();
  cmd->add_option("--pose", o->poses, "poses of the motion set (default: all of table 3-1)");
  cmd->add_option("--payload", o->payloads, "payloads of the motion set, kg (default: the test split)")
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "seeds per motion (the monitor's jitter)")->capture_default_str();
  cmd->add_option("--out", o->out, "output folder (runs.csv, pairs.csv, front.csv, front.png, summary.json)")
      ->capture_default_str();
  cmd->add_option("--models", o->models, "where each pair's envelopes are trained (reused when current)")
      ->capture_default_str();
  cmd->add_option("--shard", o->shard, "run every n-th run from the i-th: i/n")->capture_default_str();
  cmd->add_option("--merge", o->merge, "merge these shard folders into --out instead of running")->expected(1, -1);
  // The last --jobs counts: a job script sets one, the user's after it wins.
  cmd->add_option("--jobs", o->jobs, "parallel runs")
      ->capture_default_str()
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  cmd->add_option("--truth", o->spec.truth, "the twin's Limiter: reference, or learned:DIR (a replayed cell)")
      ->capture_default_str();
  cmd->add_option("--margin", o->spec.margin, kMarginHelp)->capture_default_str();
  cmd->add_flag("--uncalibrated", o->uncalibrated,
                "fit the envelopes without the leave-one-out and leave-one-pose-out factors: alpha and gamma alone "
                "make them conservative");
  cmd->add_flag("--no-plot", o->no_plot, "no front.png");
  cmd->add_flag("--json", o->json, "print the recommended pair and the front as one JSON line");
  cmd->callback([o] {
    guarded("tune", [&] {
      if (!o->merge.empty()) run_merge(*o);
      else run_sweep(*o);
    });
  });
}

}  // namespace twin::app
