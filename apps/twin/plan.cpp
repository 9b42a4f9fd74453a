// twin plan: one motion in closed loop, a planner streaming into the emulated KR C4.
#include <cstdio>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <random>
#include <thread>

#include "twin/closed_loop/closed_loop.hpp"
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

// `with_q2`: plan-grid takes a list of Q2 values instead.
void add_closed_loop_options(CLI::App* cmd, ClosedLoopSpec* spec, bool with_q2 = true) {
  cmd->add_option("--planner", spec->planner, "safe-brake (ours), thesis-one-step or thesis-horizon")
      ->capture_default_str();
  cmd->add_option("--bounds", spec->bounds,
                  "oracle (the recorded 100 % profile / the reference Limiter), artificial (predicted from the "
                  "recorded state) or real (predicted from the planner's own state)")
      ->capture_default_str();
  cmd->add_option("--model", spec->model_dir,
                  "learned models (the default folder is trained from --data on first use and when stale; a folder "
                  "you name must match --data)")
      ->capture_default_str();
  cmd->add_option("--data", spec->data, "the recordings the models come from (default: the thesis grid in data/)");
  cmd->add_option("--margin", spec->margin, kMarginHelp)->capture_default_str();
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

// The learned models a closed loop needs, kept only while they match the
// dataset they are to come from (spec.data, default the thesis grid in data/):
// its hash and the training options. A stale model in the default folder is
// trained again, said on stderr; one in a folder the user named is refused
// (never overwritten behind their back).
void ensure_models(const ClosedLoopSpec& spec) { ensure_models(spec, spec.model_dir == ClosedLoopSpec().model_dir); }

void ensure_models(const ClosedLoopSpec& spec, bool retrain_stale) {
  if (spec.bounds == "oracle") return;
  const bool envelope = spec.planner == "safe-brake";
  LearningOptions learning;
  learning.model = spec.model_dir;
  learning.data = spec.data;
  for (int axis = 0; axis < models::kAxes; ++axis) {
    const bool moving = std::find(spec.motion.joints.begin(), spec.motion.joints.end(), axis) != spec.motion.joints.end();
    const std::string path = envelope ? limiter::envelope_path(spec.model_dir, axis)
                                      : limiter::model_path(spec.model_dir, limiter::ModelKind::kXgbConservative, axis);
    if (!fs::exists(path) && !moving) continue;
    learning.joints = models::axis_name(axis);
    const limiter::Dataset d = limiter::build_dataset(learning.data_dirs(), axis, learning.dataset_options());
    std::string stale;
    if (fs::exists(path)) {
      if (envelope) {
        // The envelope set is read whole: a file of an older format, or of another
        // dataset, of any axis, is stale.
        try {
          const limiter::EnvelopeModel loaded = limiter::EnvelopeModel::load(path, axis);
          if (loaded.dataset_hash() == d.hash && loaded.alpha() == learning.envelope.alpha &&
              loaded.gamma() == learning.envelope.gamma)
            continue;
          stale = path + ": trained from another dataset or options than " + learning.data_label();
        } catch (const std::runtime_error& e) {
          stale = e.what();
        }
      } else {
        if (learning.fresh_model(limiter::ModelKind::kXgbConservative, d)) continue;
        stale = path + ": trained from another dataset or options than " + learning.data_label();
      }
      if (!retrain_stale)
        throw std::invalid_argument("--model: " + stale + "; train it again (twin train --data " +
                                    learning.data_label() + " --model " + spec.model_dir + ")");
      std::fprintf(stderr, "twin: %s; training it again\n", stale.c_str());
    }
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
  add_motion_options(cmd, motion, kWithSeed);
  add_closed_loop_options(cmd, spec);
  cmd->add_option("--trace", *trace, "write every cycle (command, its derivatives, the true limits) to this CSV");
  cmd->add_option("--recording", *recording, "write the run's measured positions as a recording (twin render draws it)");
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([motion, spec, json, trace, recording] {
    guarded("plan", [&] {
      finish_motion_options(motion);
      spec->motion = motion->spec;
      validate(*spec, models::load_default_robot());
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

using GridRun = closed_loop::CampaignRun;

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
      closed_loop::CampaignOptions campaign;
      campaign.planners = split_text(o->planners, ',');
      campaign.q2s.clear();
      for (const std::string& q : split_text(o->q2, ',')) campaign.q2s.push_back(std::stod(q));
      campaign.split = closed_loop::parse_split(o->split);
      campaign.axes = parse_joints(o->joints);
      campaign.seeds = o->seeds;
      campaign.offgrid = o->offgrid;
      campaign.offgrid_seed = o->offgrid_seed;
      campaign.jobs = o->jobs;
      campaign.spec = o->spec;
      const std::vector<int>& axes = campaign.axes;
      const models::RobotDescription robot = models::load_default_robot();
      std::vector<GridRun> runs = closed_loop::campaign_runs(robot, campaign);
      // Options, then the models (once, not in every worker).
      for (const std::string& planner : campaign.planners) {
        ClosedLoopSpec spec = o->spec;
        spec.planner = planner;
        validate(spec);
      }
      for (const std::string& planner : campaign.planners) {
        ClosedLoopSpec spec = o->spec;
        spec.planner = planner;
        spec.motion.joints = axes;
        ensure_models(spec);
      }
      RunProgress progress;
      closed_loop::run_campaign(robot, campaign, &runs, &progress);
      std::fprintf(stderr, "\n");
      for (const GridRun& r : runs)
        if (!r.error.empty()) throw std::runtime_error(r.planner + " " + r.axes_label() + " " + r.pose + ": " + r.error);

      fs::create_directories(o->out);
      std::string csv = closed_loop::runs_csv_header() + "\n";
      char buf[512];
      for (const GridRun& r : runs) csv += closed_loop::runs_csv_row(r) + "\n";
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
        const closed_loop::CampaignStats st = closed_loop::campaign_stats(group);
        const size_t reached = st.reached, stops = st.stops;
        summary["planners"][name] = {{"runs", group.size()}, {"reached", reached}, {"stops", stops},
                                     {"time_ratio_mean", st.time_ratio_mean},
                                     {"time_ratio_max", st.time_ratio_max}, {"final_error_max", st.final_error_max},
                                     {"cycle_us_p99_max", st.cycle_us_p99_max}, {"cycle_us_max", st.cycle_us_max}};
        md += "\n## " + name + ": " + std::to_string(reached) + " of " + std::to_string(group.size()) +
              " reached, " + std::to_string(stops) + " controlled stops\n";
        // Synchronized motions make one table, under their first axis's slot.
        const std::vector<int> table_axes = campaign.split == closed_loop::Split::kSync ? std::vector<int>{-1} : axes;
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
