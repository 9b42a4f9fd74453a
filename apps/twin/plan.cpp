// twin plan: one motion in closed loop, a planner streaming into the emulated KR C4.
#include <cstdio>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <random>
#include <thread>

#include "closed_loop.hpp"
#include "commands.hpp"

namespace twin::app {
namespace fs = std::filesystem;

nlohmann::json closed_loop_json(const ClosedLoopResult& r) {
  nlohmann::json reasons = nlohmann::json::array();
  for (const sim::ControlledStop& s : r.stops) reasons.push_back(s.describe());
  return {{"reached", r.reached},
          {"stops", r.stops.size()},
          {"stop_reasons", reasons},
          {"planner_result", r.planner_result},
          {"time_to_target", r.time_to_target},
          {"ptp_time", r.ptp_time},
          {"time_ratio", r.time_ratio},
          {"final_error", r.final_error},
          {"final_command_error", r.final_command_error},
          {"max_limit_ratio", r.max_limit_ratio},
          {"max_limit", r.max_limit},
          {"cycles", r.cycles},
          {"cycle_us_p50", r.cycle_us_p50},
          {"cycle_us_p99", r.cycle_us_p99},
          {"cycle_us_max", r.cycle_us_max},
          {"final_position", kuka_pose(r.final_position)}};
}

nlohmann::json kuka_pose(const models::JointVector& q) {
  nlohmann::json j;
  for (int i = 0; i < models::kAxes; ++i) j[models::axis_name(i)] = models::to_kuka(i, q[i]);
  return j;
}

// `with_q2`: plan-grid takes a list of Q2 values instead.
void add_closed_loop_options(CLI::App* cmd, ClosedLoopSpec* spec, bool with_q2 = true) {
  cmd->add_option("--planner", spec->planner, "safe-brake (ours), thesis-one-step or thesis-horizon")
      ->capture_default_str();
  cmd->add_option("--bounds", spec->bounds,
                  "oracle (the recorded 100 % profile / the reference Limiter), artificial (predicted from the "
                  "recorded state) or real (predicted from the planner's own state)")
      ->capture_default_str();
  cmd->add_option("--model", spec->model_dir, "learned models (trained from the default dataset on first use)")
      ->capture_default_str();
  cmd->add_option("--margin", spec->margin, "safe-brake: share of the limits planned for")->capture_default_str();
  cmd->add_option("--jitter", spec->rsi.monitor_jitter, "relative jitter of the controller's limit monitor")
      ->capture_default_str();
  cmd->add_option("--truth", spec->truth,
                  "the cell the twin plays (its physics, Limiter, monitor and yardstick PTP): reference, cell:FILE (twin "
                  "cell) or learned:DIR (a replayed cell's envelope)")
      ->capture_default_str();
  cmd->add_option("--latency", spec->rsi.latency_cycles, "RSI latency, cycles")->capture_default_str();
  cmd->add_flag("!--no-monitor", spec->rsi.monitor,
                "no controlled stops: the planner alone decides (the thesis's chapter 4 simulations)");
  if (with_q2) cmd->add_option("--q2", spec->q2, "thesis planners: the velocity weight Q2 (default theirs)");
}

// The learned models a closed loop needs, trained on the default dataset where
// the folder has none (and cached there).
void ensure_models(const ClosedLoopSpec& spec) {
  if (spec.bounds == "oracle") return;
  const bool envelope = spec.planner == "safe-brake";
  LearningOptions learning;
  learning.model = spec.model_dir;
  for (int axis = 0; axis < models::kAxes; ++axis) {
    const bool moving = std::find(spec.motion.joints.begin(), spec.motion.joints.end(), axis) != spec.motion.joints.end();
    const std::string path = envelope ? limiter::envelope_path(spec.model_dir, axis)
                                      : limiter::model_path(spec.model_dir, limiter::ModelKind::kXgbConservative, axis);
    if (!fs::exists(path)) {
      if (!moving) continue;
    } else if (!envelope) {
      continue;
    } else {
      // The envelope set is read whole: a file of an older format, of any axis, is
      // trained again.
      try {
        limiter::EnvelopeModel::load(path, axis);
        continue;
      } catch (const std::runtime_error& e) {
        std::fprintf(stderr, "twin: %s; training it again\n", e.what());
      }
    }
    learning.joints = models::axis_name(axis);
    const limiter::Dataset d = limiter::build_dataset(learning.data_dirs(), axis, learning.dataset_options());
    if (envelope) learning.save_envelope(d);
    else learning.train_and_save(limiter::ModelKind::kXgbConservative, d, nullptr);
  }
}

// The run's measured positions as a recording, as `twin record` writes one.
void write_run_recording(const std::string& path, const ClosedLoopResult& r, const sim::ExperimentSpec& motion) {
  limiter::Recording rec;
  rec.meta.joints = models::axis_name(motion.joints[0]);
  rec.meta.pose = motion.pose;
  rec.meta.payload_kg = motion.payload_kg;
  rec.meta.seed = motion.seed;
  rec.meta.limiter = "closed loop (safe-brake)";
  for (size_t k = 0; k < r.positions.size(); ++k) {
    models::JointVector q;
    for (int i = 0; i < models::kAxes; ++i) q[i] = models::to_kuka(i, r.positions[k][i]);
    rec.time_s.push_back(k * rec.meta.dt_s);
    rec.position_kuka.push_back(q);
  }
  rec.meta.start_kuka = rec.position_kuka.front();
  rec.meta.target_kuka = rec.position_kuka.back();
  limiter::write_recording(path, rec);
}

void write_trace(const std::string& path, const ClosedLoopResult& r, const sim::ExperimentSpec& motion) {
  std::string text = "# twin-trace 1\n# axis: " + std::string(models::axis_name(motion.joints[0])) +
                     "\n# pose: " + motion.pose + "\n# payload_kg: " + std::to_string(motion.payload_kg) +
                     "\n# seed: " + std::to_string(motion.seed) + "\n# reached: " + (r.reached ? "1" : "0") +
                     "\n# units: KUKA (deg or mm, per s, s^2, s^3); bounds: the true limits at the command\n"
                     "t,q,v,a,j,q_measured,v_bound,a_upper,a_lower,j_bound,target,stop\n";
  char row[320];
  for (const TraceRow& x : r.trace) {
    std::snprintf(row, sizeof row, "%.3f,%.6f,%.5f,%.4f,%.3f,%.6f,%.5f,%.4f,%.4f,%.3f,%.6f,%d\n", x.t, x.q, x.v, x.a,
                  x.j, x.q_measured, x.v_bound, x.a_upper, x.a_lower, x.j_bound, x.target, x.stop ? 1 : 0);
    text += row;
  }
  limiter::write_file_atomically(path, text);
}

void register_plan(CLI::App& app) {
  auto* cmd = app.add_subcommand("plan", "run a motion in closed loop: a planner streaming into the twin over RSI mode");
  auto* motion = new MotionOptions;
  auto* spec = new ClosedLoopSpec;
  auto* json = new bool(false);
  auto* trace = new std::string;
  auto* recording = new std::string;
  add_motion_options(cmd, motion, false);
  add_closed_loop_options(cmd, spec);
  cmd->add_option("--trace", *trace, "write every cycle (command, its derivatives, the true limits) to this CSV");
  cmd->add_option("--recording", *recording, "write the run's measured positions as a recording (twin render draws it)");
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([motion, spec, json, trace, recording] {
    guarded("plan", [&] {
      finish_motion_options(motion);
      spec->motion = motion->spec;
      validate(*spec);
      sim::validate(models::load_default_robot(), spec->motion);
      ensure_models(*spec);
      const ClosedLoopResult r = run_closed_loop(models::load_default_robot(), *spec);
      if (!trace->empty()) write_trace(*trace, r, spec->motion);
      if (!recording->empty()) write_run_recording(*recording, r, spec->motion);
      const nlohmann::json j = closed_loop_json(r);
      if (*json) {
        std::cout << j.dump() << std::endl;
        return;
      }
      std::printf("plan: %s with %s bounds: %s (planner: %s)\n", spec->planner.c_str(), spec->bounds.c_str(),
                  r.reached ? "reached" : "NOT reached", r.planner_result.c_str());
      for (const auto& s : r.stops) std::printf("  controlled stop: %s\n", s.describe().c_str());
      std::printf("  time to target %.3f s = %.4fx the controller's PTP (%.3f s)\n", r.time_to_target, r.time_ratio,
                  r.ptp_time);
      std::printf("  final error %.2e (command %.2e) deg or mm; largest |v|,|a|,|j| over the true limit %.4f (%s)\n",
                  r.final_error, r.final_command_error, r.max_limit_ratio, r.max_limit.c_str());
      std::printf("  planner step incl. bounds: p50 %.1f us  p99 %.1f us  max %.1f us (%d cycles)\n", r.cycle_us_p50,
                  r.cycle_us_p99, r.cycle_us_max, r.cycles);
    });
  });
}

}  // namespace twin::app

namespace twin::app {
namespace {

struct GridRun {
  std::string planner;
  double q2 = 0;
  int axis = 0;
  std::string pose;
  double payload = 0;
  std::uint64_t seed = 0;
  double start = NAN, target = NAN;  // KUKA units; NaN: the pose table's
  // A synchronized motion (split sync): its axes and their targets (KUKA units),
  // from the pose's start; `axis` is then the first of them.
  std::vector<int> joints;
  std::vector<double> targets;
  ClosedLoopResult result;
  std::string error;

  std::string axes_label() const {
    if (joints.empty()) return models::axis_name(axis);
    std::string label;
    for (int j : joints) label += (label.empty() ? "" : "+") + std::string(models::axis_name(j));
    return label;
  }
};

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

// One markdown table: rows poses, columns payloads; cells from `cell`.
template <typename Cell>
std::string table(const std::vector<const GridRun*>& runs, const std::vector<double>& payloads, Cell cell) {
  std::string md = "| pose |";
  for (double p : payloads) md += " " + std::to_string(static_cast<int>(p)) + " kg |";
  md += "\n|---|";
  for (size_t k = 0; k < payloads.size(); ++k) md += "---|";
  md += "\n";
  for (const std::string& pose : sim::pose_names()) {
    md += "| " + pose + " |";
    for (double p : payloads) {
      std::vector<const GridRun*> here;
      for (const GridRun* r : runs)
        if (r->pose == pose && r->payload == p) here.push_back(r);
      md += " " + (here.empty() ? std::string("") : cell(here)) + " |";
    }
    md += "\n";
  }
  return md;
}

}  // namespace

void register_plan_grid(CLI::App& app) {
  auto* cmd = app.add_subcommand("plan-grid", "closed-loop runs over the grid (or its test split): thesis tables 4-1 and 4-2, "
                                              "and time ratios for ours");
  struct Options {
    std::string planners = "safe-brake,thesis-one-step";
    std::string q2 = "1,10,100,1000,10000";
    std::string split = "test";
    std::string joints = "A1,A2,A3,A4,A5,A6,E1";
    int seeds = 1;
    int offgrid = 3;
    std::uint64_t offgrid_seed = 7;
    std::string out = "out/plan-grid";
    int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    ClosedLoopSpec spec;
    bool json = false;
  };
  auto* o = new Options;
  cmd->add_option("--planners", o->planners, "planners to run")->capture_default_str();
  cmd->add_option("--q2", o->q2, "Q2 values for the thesis planners (table 4-1/4-2)")->capture_default_str();
  cmd->add_option("--split", o->split,
                  "test (payloads 6 and 76 kg, table 3-1), all (table 2-7), offgrid (the test payloads, random "
                  "mid-range starts and targets), or sync (the test payloads, random synchronized motions of 2 to "
                  "all --joint axes from each pose)")
      ->capture_default_str();
  cmd->add_option("--offgrid", o->offgrid, "offgrid: motions per axis, pose and payload; sync: per pose and payload")
      ->capture_default_str();
  cmd->add_option("--offgrid-seed", o->offgrid_seed, "offgrid, sync: the seed of the motions drawn")->capture_default_str();
  cmd->add_option("--joint", o->joints, "axes")->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "seeds per motion (the monitor's jitter)")->capture_default_str();
  cmd->add_option("--out", o->out, "folder for runs.csv and tables.md")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "parallel workers")->capture_default_str();
  add_closed_loop_options(cmd, &o->spec, false);
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("plan-grid", [&] {
      if (o->split != "test" && o->split != "all" && o->split != "offgrid" && o->split != "sync")
        throw std::invalid_argument("--split: expected test, all, offgrid or sync, got \"" + o->split + "\"");
      if (o->offgrid < 1) throw std::invalid_argument("--offgrid: expected >= 1 motions");
      if (o->seeds < 1) throw std::invalid_argument("--seeds: expected >= 1");
      if (o->jobs < 1) throw std::invalid_argument("--jobs: expected >= 1");
      const std::vector<int> axes = parse_joints(o->joints);
      if (o->split == "sync" && axes.size() < 2) throw std::invalid_argument("--joint: sync needs at least 2 axes");
      const models::RobotDescription robot = models::load_default_robot();
      std::vector<GridRun> runs;
      for (const std::string& planner : split_text(o->planners, ',')) {
        std::vector<double> q2s = {0};
        if (planner != "safe-brake") {
          q2s.clear();
          for (const std::string& q : split_text(o->q2, ',')) q2s.push_back(std::stod(q));
        }
        for (double q2 : q2s) {
          std::mt19937_64 rng(o->offgrid_seed);  // the same motions for every planner and Q2
          if (o->split == "sync") {
            for (const std::string& pose : sim::pose_names())
              for (double payload : {6.0, 76.0})
                for (const auto& [joints, targets] : synchronized_motions(robot, axes, o->offgrid, &rng))
                  for (int s = 1; s <= o->seeds; ++s)
                    runs.push_back({planner, q2, joints[0], pose, payload, static_cast<std::uint64_t>(s), NAN, NAN,
                                    joints, targets, {}, {}});
            continue;
          }
          for (int axis : axes)
            for (const std::string& pose : sim::pose_names())
              for (double payload : sim::grid_payloads(pose)) {
                if (o->split != "all" && payload != 6 && payload != 76) continue;
                std::vector<std::pair<double, double>> ranges = {{NAN, NAN}};
                if (o->split == "offgrid") ranges = offgrid_motions(*sim::find_pose(axis, pose), o->offgrid, &rng);
                for (const auto& [start, target] : ranges)
                  for (int s = 1; s <= o->seeds; ++s)
                    runs.push_back({planner, q2, axis, pose, payload, static_cast<std::uint64_t>(s), start, target, {}, {}, {}, {}});
              }
        }
      }
      // Options, then the models (once, not in every worker).
      for (const std::string& planner : split_text(o->planners, ',')) {
        ClosedLoopSpec spec = o->spec;
        spec.planner = planner;
        validate(spec);
      }
      for (const std::string& planner : split_text(o->planners, ',')) {
        ClosedLoopSpec spec = o->spec;
        spec.planner = planner;
        spec.motion.joints = axes;
        ensure_models(spec);
      }
      RunProgress progress;
      progress.total = runs.size();
      run_parallel(runs.size(), o->jobs, [&](size_t k) {
          GridRun& run = runs[k];
          ClosedLoopSpec spec = o->spec;
          spec.planner = run.planner;
          spec.q2 = run.q2;
          spec.motion.joints = {run.axis};
          spec.motion.pose = run.pose;
          spec.motion.payload_kg = run.payload;
          spec.motion.seed = run.seed;
          if (!std::isnan(run.start)) spec.motion.start_kuka = {run.start}, spec.motion.target_kuka = {run.target};
          if (!run.joints.empty()) spec.motion.joints = run.joints, spec.motion.target_kuka = run.targets;
          try {
            run.result = run_closed_loop(robot, spec);
          } catch (const std::exception& e) {
            run.error = e.what();
          }
        }, &progress);
      std::fprintf(stderr, "\n");
      for (const GridRun& r : runs)
        if (!r.error.empty()) throw std::runtime_error(r.planner + " " + r.axes_label() + " " + r.pose + ": " + r.error);

      fs::create_directories(o->out);
      std::string csv = "planner,q2,axis,pose,payload_kg,seed,reached,stops,stop_reason,planner_result,time_ratio,"
                        "final_error,final_command_error,max_limit_ratio,cycle_us_p99,cycle_us_max,start,target\n";
      char buf[512];
      for (const GridRun& r : runs) {
        const ClosedLoopResult& x = r.result;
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
        std::snprintf(buf, sizeof buf, "%s,%g,%s,%s,%g,%llu,%d,%zu,\"%s\",%s,%.5f,%.6g,%.6g,%.5f,%.1f,%.1f,%s,%s\n",
                      r.planner.c_str(), r.q2, r.axes_label().c_str(), r.pose.c_str(), r.payload,
                      static_cast<unsigned long long>(r.seed), x.reached ? 1 : 0, x.stops.size(),
                      x.stops.empty() ? "" : x.stops[0].describe().c_str(), x.planner_result.c_str(), x.time_ratio,
                      x.final_error, x.final_command_error, x.max_limit_ratio, x.cycle_us_p99, x.cycle_us_max,
                      from.c_str(), to.c_str());
        csv += buf;
      }
      limiter::write_file_atomically(o->out + "/runs.csv", csv);

      // Tables per planner (and Q2) and axis.
      std::string md = "# Closed-loop runs (`twin plan-grid`)\n\nBounds: " + o->spec.bounds + "; split: " + o->split +
                       "; seeds per motion: " + std::to_string(o->seeds) + "; the controller's monitor: " +
                       (o->spec.rsi.monitor ? "on" : "off") + ".\n";
      nlohmann::json summary = {{"runs", runs.size()}, {"out", o->out}, {"planners", nlohmann::json::object()}};
      std::map<std::string, std::vector<const GridRun*>> groups;
      for (const GridRun& r : runs) {
        std::snprintf(buf, sizeof buf, "%s%s", r.planner.c_str(),
                      r.planner == "safe-brake" ? "" : (" Q2=" + std::to_string(static_cast<long>(r.q2))).c_str());
        groups[buf].push_back(&r);
      }
      for (const auto& [name, group] : groups) {
        size_t reached = 0, stops = 0;
        double worst_ratio = 0, worst_error = 0, worst_p99 = 0, worst_max = 0, sum_ratio = 0;
        for (const GridRun* r : group) {
          reached += r->result.reached;
          stops += r->result.stops.size();
          if (r->result.reached) {
            worst_ratio = std::max(worst_ratio, r->result.time_ratio);
            sum_ratio += r->result.time_ratio;
            worst_error = std::max(worst_error, r->result.final_error);
          }
          worst_p99 = std::max(worst_p99, r->result.cycle_us_p99);
          worst_max = std::max(worst_max, r->result.cycle_us_max);
        }
        summary["planners"][name] = {{"runs", group.size()}, {"reached", reached}, {"stops", stops},
                                     {"time_ratio_mean", reached ? sum_ratio / reached : 0},
                                     {"time_ratio_max", worst_ratio}, {"final_error_max", worst_error},
                                     {"cycle_us_p99_max", worst_p99}, {"cycle_us_max", worst_max}};
        md += "\n## " + name + ": " + std::to_string(reached) + " of " + std::to_string(group.size()) +
              " reached, " + std::to_string(stops) + " controlled stops\n";
        // Synchronized motions make one table, under their first axis's slot.
        const std::vector<int> table_axes = o->split == "sync" ? std::vector<int>{-1} : axes;
        for (int axis : table_axes) {
          std::vector<const GridRun*> mine;
          std::vector<double> payloads;
          for (const GridRun* r : group)
            if (r->axis == axis || axis < 0) {
              mine.push_back(r);
              if (std::find(payloads.begin(), payloads.end(), r->payload) == payloads.end()) payloads.push_back(r->payload);
            }
          std::sort(payloads.begin(), payloads.end());
          const bool ours = name == "safe-brake";
          md += std::string("\n### ") + (axis < 0 ? "synchronized motions" : models::axis_name(axis)) + (ours ? ": time ratio to the controller's PTP (mean) / runs reached\n\n"
                                                                      : ": mean end offset (deg or mm) / successful runs\n\n");
          md += table(mine, payloads, [ours](const std::vector<const GridRun*>& here) {
            double sum = 0;
            int ok = 0;
            for (const GridRun* r : here) {
              ok += r->result.reached;
              sum += ours ? (r->result.reached ? r->result.time_ratio : 0) : r->result.final_command_error;
            }
            char cell[64];
            if (ours) std::snprintf(cell, sizeof cell, "%.3f / %d of %zu", ok ? sum / ok : 0.0, ok, here.size());
            else std::snprintf(cell, sizeof cell, "%.2f / %d of %zu", sum / here.size(), ok, here.size());
            return std::string(cell);
          });
        }
      }
      limiter::write_file_atomically(o->out + "/tables.md", md);
      if (o->json) std::cout << summary.dump() << std::endl;
      else {
        for (const auto& [name, s] : summary["planners"].items())
          std::printf("%s: %d of %d reached, %d stops, time ratio mean %.4f max %.4f, final error max %.2e, cycle p99 max %.1f us\n",
                      name.c_str(), s["reached"].get<int>(), s["runs"].get<int>(), s["stops"].get<int>(),
                      s["time_ratio_mean"].get<double>(), s["time_ratio_max"].get<double>(),
                      s["final_error_max"].get<double>(), s["cycle_us_p99_max"].get<double>());
        std::printf("plan-grid: %s/runs.csv and %s/tables.md\n", o->out.c_str(), o->out.c_str());
      }
    });
  });
}

}  // namespace twin::app
