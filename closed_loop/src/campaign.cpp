#include "twin/closed_loop/campaign.hpp"

#include <algorithm>
#include <array>
#include <optional>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "twin/limiter/dataset.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/truth.hpp"

namespace twin::closed_loop {
namespace fs = std::filesystem;

void run_parallel(size_t count, int jobs, const std::function<void(size_t)>& body, RunProgress* progress) {
  std::atomic<size_t> next{0};
  std::mutex report;
  auto worker = [&] {
    for (size_t k; (k = next++) < count;) {
      body(k);
      std::lock_guard<std::mutex> lock(report);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - progress->start).count();
      std::fprintf(stderr, "\r%s%zu/%zu runs  %.0f s", progress->label.c_str(), ++progress->done, progress->total, s);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
}

int default_jobs() { return static_cast<int>(std::max(1u, std::thread::hardware_concurrency())); }

void parse_shard(const std::string& text, int* index, int* count) {
  const size_t slash = text.find('/');
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) try {
      size_t a = 0, b = 0;
      const std::string i = text.substr(0, slash), n = text.substr(slash + 1);
      *index = std::stoi(i, &a);
      *count = std::stoi(n, &b);
      ok = a == i.size() && b == n.size() && *count >= 1 && *index >= 0 && *index < *count;
    } catch (const std::exception&) {
      ok = false;
    }
  if (!ok) throw std::invalid_argument("--shard: expected i/n with 0 <= i < n, got \"" + text + "\"");
}

namespace {

struct GridJob {
  sim::ExperimentSpec spec;
  std::string file;
};

// The thesis's grid (table 2-7), or the extended set that covers states a planner
// visits and the 100 % profiles of the grid never do: 50 % speed over the pose's
// range, and 100 % motions started and ended mid-range (the middle half of it).
std::vector<GridJob> grid_jobs(const std::string& dir, const std::vector<int>& joints, std::uint64_t seed,
                               GridKind kind, const std::optional<models::LoadData>& tool) {
  std::vector<GridJob> jobs;
  std::uint64_t index = 0;
  static const std::vector<double> extended_payloads = {0, 6, 36, 76, 126, 176};
  for (int joint = 0; joint < models::kAxes; ++joint)
    for (const std::string& pose : sim::pose_names()) {
      const sim::PoseDefinition* definition = sim::find_pose(joint, pose);
      const double from = definition->position[joint], to = definition->target;
      struct Variant {
        const char* suffix;
        double speed;
        std::vector<double> start, target;
      };
      std::vector<Variant> variants;
      if (kind == GridKind::kThesis) variants.push_back({"", 100, {}, {}});
      else {
        variants.push_back({"_s050", 50, {}, {}});
        variants.push_back({"_mid", 100, {from + 0.25 * (to - from)}, {from + 0.75 * (to - from)}});
      }
      // One's own tool stands for the barbell's payloads: one recording per variant.
      const std::vector<double> payloads = tool ? std::vector<double>{tool->mass}
                                                : kind == GridKind::kThesis ? sim::grid_payloads(pose) : extended_payloads;
      for (const Variant& variant : variants)
        for (double payload : payloads) {
          ++index;  // seeds follow the whole grid's order, whichever subset runs
          if (std::find(joints.begin(), joints.end(), joint) == joints.end()) continue;
          char name[64];
          std::snprintf(name, sizeof name, "%s_%03.0fkg%s.csv", pose.c_str(), payload, variant.suffix);
          GridJob job;
          job.spec.joints = {joint};
          job.spec.pose = pose;
          job.spec.payload_kg = payload;
          job.spec.tool = tool;
          job.spec.speed_percent = variant.speed;
          job.spec.start_kuka = variant.start;
          job.spec.target_kuka = variant.target;
          job.spec.seed = seed + index + (kind == GridKind::kThesis ? 0 : 1000000);
          job.file = (fs::path(dir) / models::axis_name(joint) / name).string();
          jobs.push_back(job);
        }
    }
  return jobs;
}

// "<what> [####    ] 21/34 recordings  3 s", rewritten in place on stderr.
void progress_bar(const std::string& what, size_t done, size_t total, double seconds) {
  const int width = 30;
  const int filled = total ? static_cast<int>(width * done / total) : width;
  std::fprintf(stderr, "\r%s [%.*s%*s] %zu/%zu recordings  %.0f s", what.c_str(), filled,
               "##############################", width - filled, "", done, total, seconds);
  std::fflush(stderr);
}

}  // namespace

GridSummary record_grid(const std::string& dir, const std::vector<int>& joints, std::uint64_t seed, int jobs_wanted,
                        GridKind kind, const sim::TruthSpec& truth_spec, const std::optional<models::LoadData>& tool) {
  if (jobs_wanted < 1) throw std::invalid_argument("--jobs: expected >= 1, got " + std::to_string(jobs_wanted));
  const models::RobotDescription robot = models::load_default_robot();
  std::vector<GridJob> jobs = grid_jobs(dir, joints, seed, kind, tool);
  for (GridJob& job : jobs) job.spec.truth = truth_spec;
  // A file is the cache of its experiment only when it was recorded under this
  // truth: a grid of another cell is recorded again, and said so.
  size_t stale = 0;
  const auto current = [&](const GridJob& job) {
    if (!fs::exists(job.file)) return false;
    try {
      const limiter::RecordingMeta meta = limiter::read_recording_meta(job.file);
      const auto fields = [](const models::LoadData& l) {
        return std::array<double, 10>{l.mass, l.x, l.y, l.z, l.a, l.b, l.c, l.jx, l.jy, l.jz};
      };
      const bool same_tool = meta.tool_load.has_value() == tool.has_value() &&
                             (!tool || fields(*meta.tool_load) == fields(*tool));
      if (meta.limiter == truth_spec.key && same_tool) return true;
    } catch (const std::runtime_error&) {
      // Unreadable: recorded again.
    }
    ++stale;
    return false;
  };
  std::vector<char> done_already(jobs.size());
  for (size_t k = 0; k < jobs.size(); ++k) done_already[k] = current(jobs[k]);
  if (stale > 0)
    std::fprintf(stderr, "record-grid: %zu recordings in %s came from another truth than %s or another tool: recording them again\n",
                 stale, dir.c_str(), truth_spec.key.c_str());
  // All there (the cache of an earlier run): nothing to do, nothing to show.
  if (std::all_of(done_already.begin(), done_already.end(), [](char d) { return d != 0; })) return {jobs.size(), 0, 0.0};
  std::string what = std::string("recording ") + (kind == GridKind::kThesis ? "the thesis grid" : "the extended set") +
                     " of";
  for (int axis : joints) what += std::string(" ") + models::axis_name(axis);
  what += " under " + truth_spec.key + " into " + dir;
  std::atomic<size_t> next{0}, done{0}, recorded{0};
  std::mutex report;
  std::string first_error;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  auto worker = [&] {
    for (size_t k; (k = next++) < jobs.size();) {
      const GridJob& job = jobs[k];
      if (!done_already[k]) {
        try {
          const sim::ExperimentResult result = sim::run_experiment(robot, job.spec);
          fs::create_directories(fs::path(job.file).parent_path());
          limiter::write_recording(job.file, result.recording);
          ++recorded;
        } catch (const std::exception& e) {
          std::lock_guard<std::mutex> lock(report);
          if (first_error.empty()) first_error = job.file + ": " + e.what();
        }
      }
      std::lock_guard<std::mutex> lock(report);
      progress_bar(what, ++done, jobs.size(), elapsed());
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs_wanted; ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  std::fprintf(stderr, "\n");
  if (!first_error.empty()) throw std::runtime_error(first_error);
  return {jobs.size(), recorded.load(), elapsed()};
}

Split parse_split(const std::string& text, const std::string& option) {
  for (Split s : {Split::kTest, Split::kAll, Split::kOffgrid, Split::kSync})
    if (text == to_string(s)) return s;
  throw std::invalid_argument(option + ": expected test, all, offgrid or sync, got \"" + text + "\"");
}

const char* to_string(Split split) {
  switch (split) {
    case Split::kTest: return "test";
    case Split::kAll: return "all";
    case Split::kOffgrid: return "offgrid";
    case Split::kSync: return "sync";
  }
  return "?";
}

bool CampaignOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& text) {
    if (why) *why = text;
    return false;
  };
  if (planners.empty()) return fail("--planners: expected at least one");
  if (offgrid < 1) return fail("--offgrid: expected >= 1 motions");
  if (seeds < 1) return fail("--seeds: expected >= 1");
  if (jobs < 1) return fail("--jobs: expected >= 1");
  if (axes.empty()) return fail("--joint: expected at least one axis");
  if (split == Split::kSync && axes.size() < 2) return fail("--joint: sync needs at least 2 axes");
  return true;
}

std::string CampaignRun::axes_label() const {
  if (joints.empty()) return models::axis_name(axis);
  std::string label;
  for (int j : joints) label += (label.empty() ? "" : "+") + std::string(models::axis_name(j));
  return label;
}

app::ClosedLoopSpec CampaignRun::spec(const app::ClosedLoopSpec& base) const {
  app::ClosedLoopSpec s = base;
  s.planner = planner;
  s.q2 = q2;
  s.motion.joints = {axis};
  s.motion.pose = pose;
  s.motion.payload_kg = payload;
  s.motion.seed = seed;
  if (!std::isnan(start)) s.motion.start_kuka = {start}, s.motion.target_kuka = {target};
  if (!joints.empty()) s.motion.joints = joints, s.motion.target_kuka = targets;
  return s;
}

namespace {

// 53 random bits to [lo, hi): the same numbers from every standard library.
double uniform_between(double lo, double hi, std::mt19937_64* rng) {
  return lo + (hi - lo) * static_cast<double>((*rng)() >> 11) * 0x1.0p-53;
}

// Synchronized motions as a user's program moves the arm: `count` motions of 2 to
// all of `axes` (drawn, seeded), each axis to a target drawn inside the middle
// 80 % of its software range (rounded to 1e-3 deg or mm).
std::vector<std::pair<std::vector<int>, std::vector<double>>> synchronized_motions(
    const models::RobotDescription& robot, const std::vector<int>& axes, int count, std::mt19937_64* rng) {
  std::vector<std::pair<std::vector<int>, std::vector<double>>> out;
  while (static_cast<int>(out.size()) < count) {
    std::vector<int> pool = axes, joints;
    const int n = 2 + static_cast<int>((*rng)() % (axes.size() - 1));
    for (int k = 0; k < n; ++k) {
      const size_t pick = (*rng)() % pool.size();
      joints.push_back(pool[pick]);
      pool.erase(pool.begin() + pick);
    }
    std::sort(joints.begin(), joints.end());
    std::vector<double> targets;
    for (int j : joints) {
      const double lo = models::to_kuka(j, robot.axes[j].lower), hi = models::to_kuka(j, robot.axes[j].upper);
      const double middle = 0.5 * (lo + hi), half = 0.4 * std::abs(hi - lo);
      targets.push_back(std::round(uniform_between(middle - half, middle + half, rng) * 1e3) / 1e3);
    }
    out.push_back({joints, targets});
  }
  return out;
}

// Motions off the grid, as a restarted client or a user's program starts them:
// per axis, pose and test payload, `count` single-axis motions with start and
// target drawn (seeded) inside the pose's range, at least 15 % of it apart.
std::vector<std::pair<double, double>> offgrid_motions(const sim::PoseDefinition& pose, int count, std::mt19937_64* rng) {
  const double a = pose.position[pose.joint], b = pose.target;
  const double lo = std::min(a, b), hi = std::max(a, b);
  const auto uniform = [&] { return uniform_between(lo, hi, rng); };
  std::vector<std::pair<double, double>> out;
  while (static_cast<int>(out.size()) < count) {
    const double start = uniform(), target = uniform();
    if (std::abs(target - start) >= 0.15 * (hi - lo)) out.push_back({std::round(start * 1e4) / 1e4, std::round(target * 1e4) / 1e4});
  }
  return out;
}

}  // namespace

std::vector<CampaignRun> campaign_runs(const models::RobotDescription& robot, const CampaignOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  std::vector<CampaignRun> runs;
  // Table 3-1's test payloads, or the one tool every motion carries.
  const std::optional<models::LoadData>& tool = o.spec.motion.tool;
  const std::vector<double> test_payloads = tool ? std::vector<double>{tool->mass} : limiter::DatasetOptions().test_payloads;
  for (app::PlannerKind planner : o.planners) {
    const std::vector<double> q2s = app::plans_from_limits(planner) ? std::vector<double>{0} : o.q2s;
    for (double q2 : q2s) {
      std::mt19937_64 rng(o.offgrid_seed);  // the same motions for every planner and Q2
      if (o.split == Split::kSync) {
        for (const std::string& pose : sim::pose_names())
          for (double payload : test_payloads)
            for (const auto& [joints, targets] : synchronized_motions(robot, o.axes, o.offgrid, &rng))
              for (int s = 1; s <= o.seeds; ++s)
                runs.push_back({planner, q2, joints[0], pose, payload, static_cast<std::uint64_t>(s), NAN, NAN, joints,
                                targets, {}, {}});
        continue;
      }
      for (int axis : o.axes)
        for (const std::string& pose : sim::pose_names())
          for (double payload : tool ? test_payloads : sim::grid_payloads(pose)) {
            if (!tool && o.split != Split::kAll &&
                std::find(test_payloads.begin(), test_payloads.end(), payload) == test_payloads.end())
              continue;
            std::vector<std::pair<double, double>> ranges = {{NAN, NAN}};
            if (o.split == Split::kOffgrid) ranges = offgrid_motions(*sim::find_pose(axis, pose), o.offgrid, &rng);
            for (const auto& [start, target] : ranges)
              for (int s = 1; s <= o.seeds; ++s)
                runs.push_back({planner, q2, axis, pose, payload, static_cast<std::uint64_t>(s), start, target, {}, {}, {}, {}});
          }
    }
  }
  return runs;
}

void run_campaign(const models::RobotDescription& robot, const CampaignOptions& options,
                  std::vector<CampaignRun>* runs, RunProgress* progress) {
  progress->total += runs->size();
  run_parallel(runs->size(), options.jobs, [&](size_t k) {
      CampaignRun& run = (*runs)[k];
      try {
        run.result = app::run_closed_loop(robot, run.spec(options.spec));
      } catch (const std::exception& e) {
        run.error = e.what();
      }
    }, progress);
}

std::string runs_csv_header(bool with_timings) {
  return std::string("planner,q2,axis,pose,payload_kg,seed,reached,stops,stop_reason,planner_result,time_ratio,"
                     "final_error,final_command_error,max_limit_ratio,") +
         (with_timings ? "cycle_us_p99,cycle_us_max," : "") + "start,target,cycles,fallbacks,jerk_rms,"
         "lag_at_cruise,lag_at_braking,slower_at_braking,failed_in,snap_needed_lower,snap_needed_upper,snap_allowed";
}

std::string runs_csv_row(const CampaignRun& r, bool with_timings) {
  const app::ClosedLoopResult& x = r.result;
  const sim::PoseDefinition& pose = *sim::find_pose(r.axis, r.pose);
  // A synchronized motion's starts and targets, per axis, joined by '+'.
  std::string from, to;
  char number[32];
  const std::vector<int> joints = r.joints.empty() ? std::vector<int>{r.axis} : r.joints;
  for (size_t k = 0; k < joints.size(); ++k) {
    const double start = std::isnan(r.start) ? pose.position[joints[k]] : r.start;
    const double target = !r.targets.empty() ? r.targets[k] : std::isnan(r.target) ? pose.target : r.target;
    std::snprintf(number, sizeof number, "%s%g", k ? "+" : "", start);
    from += number;
    std::snprintf(number, sizeof number, "%s%g", k ? "+" : "", target);
    to += number;
  }
  char timings[64] = "";
  if (with_timings) std::snprintf(timings, sizeof timings, "%.1f,%.1f,", x.cycle_us_p99, x.cycle_us_max);
  char buf[768];
  std::snprintf(buf, sizeof buf, "%s,%g,%s,%s,%g,%llu,%d,%zu,\"%s\",%s,%.5f,%.6g,%.6g,%.5f,%s%s,%s,%d,%d,%.1f,%.4f,%.4f,%.4f,%s,%.6g,%.6g,%.6g",
                app::to_string(r.planner), r.q2, r.axes_label().c_str(), r.pose.c_str(), r.payload,
                static_cast<unsigned long long>(r.seed), x.reached ? 1 : 0, x.stops.size(),
                x.stops.empty() ? "" : x.stops[0].describe().c_str(), x.planner_result.c_str(), x.time_ratio,
                x.final_error, x.final_command_error, x.max_limit_ratio, timings, from.c_str(), to.c_str(), x.cycles,
                x.fallbacks, x.jerk_rms, x.thesis.lag_at_cruise, x.thesis.lag_at_braking, x.thesis.slower_at_braking, x.thesis.failed_in.c_str(),
                x.thesis.needed_lower, x.thesis.needed_upper, x.thesis.allowed);
  return buf;
}

CampaignStats campaign_stats(const std::vector<const CampaignRun*>& runs) {
  CampaignStats s;
  double sum_ratio = 0;
  for (const CampaignRun* r : runs) {
    ++s.runs;
    s.reached += r->result.reached;
    s.stops += r->result.stops.size();
    if (r->result.reached) {
      s.time_ratio_max = std::max(s.time_ratio_max, r->result.time_ratio);
      sum_ratio += r->result.time_ratio;
      s.final_error_max = std::max(s.final_error_max, r->result.final_error);
    }
    s.cycle_us_p99_max = std::max(s.cycle_us_p99_max, r->result.cycle_us_p99);
    s.cycle_us_max = std::max(s.cycle_us_max, r->result.cycle_us_max);
    s.worst_limit_ratio = std::max(s.worst_limit_ratio, r->result.max_limit_ratio);
  }
  s.time_ratio_mean = s.reached ? sum_ratio / s.reached : 0;
  return s;
}

}  // namespace twin::closed_loop
