#include "twin/closed_loop/run_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "twin/closed_loop/model_store.hpp"
#include "twin/closed_loop/thesis_tables.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/models/robot.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::closed_loop {

namespace fs = std::filesystem;

namespace {

// A file the user named is never written over: refused before the run.
void refuse_existing(const std::string& option, const std::string& path) {
  if (!path.empty() && fs::exists(path)) throw std::invalid_argument(option + " " + path + ": exists, not overwritten");
}

nlohmann::json peaks_json(const limiter::ProfilePeaks& p) {
  return {{"axis", models::axis_name(p.axis)}, {"units", models::is_linear(p.axis) ? "mm" : "deg"},
          {"max_abs_v", p.max_abs_v}, {"max_abs_a", p.max_abs_a}, {"max_abs_j", p.max_abs_j}};
}

}  // namespace

// The first moving axis's peaks at the top (as before synchronized motions had
// their own), every moving axis's under "axes".
nlohmann::json record_summary_json(const std::string& file, const sim::RecordedExperiment& r) {
  const limiter::Recording& rec = r.recording;
  nlohmann::json s = peaks_json(r.peaks.front());
  s.update({{"file", file},
            {"samples", rec.time_s.size()},
            {"dt_s", rec.meta.dt_s},
            {"duration_s", rec.time_s.back() - rec.time_s.front()},
            {"payload_kg", rec.meta.payload_kg},
            {"pose", rec.meta.pose},
            {"seed", rec.meta.seed},
            {"axes", nlohmann::json::array()}});
  for (const limiter::ProfilePeaks& p : r.peaks) s["axes"].push_back(peaks_json(p));
  if (const auto& l = rec.meta.tool_load)
    s["tool"] = {{"mass", l->mass}, {"x", l->x}, {"y", l->y}, {"z", l->z}, {"a", l->a}, {"b", l->b}, {"c", l->c},
                 {"jx", l->jx}, {"jy", l->jy}, {"jz", l->jz}};
  return s;
}

nlohmann::json record_program(const models::RobotDescription& robot, const sim::MotionProgram& program,
                              const sim::ExperimentSpec& spec, const std::string& file) {
  if (fs::exists(file)) throw std::invalid_argument("--out " + file + ": exists, not overwritten");
  const sim::ProgramRun run = sim::run_program(robot, program, spec.truth, spec.seed, spec.encoder_noise);
  if (fs::path(file).has_parent_path()) fs::create_directories(fs::path(file).parent_path());
  limiter::write_recording(file, run.recording);
  const limiter::Recording& rec = run.recording;
  nlohmann::json s = {{"file", file},          {"program", program.file},       {"samples", rec.time_s.size()},
                      {"dt_s", rec.meta.dt_s}, {"duration_s", run.duration_s}, {"payload_kg", rec.meta.payload_kg},
                      {"seed", rec.meta.seed}, {"steps", nlohmann::json::array()}, {"axes", nlohmann::json::array()}};
  for (size_t k = 0; k < run.peaks.size(); ++k) {
    nlohmann::json step = {{"step", k + 1}, {"end_s", rec.time_s[run.step_end[k]]},
                           {"speed_percent", program.steps[k].speed_percent}, {"axes", nlohmann::json::array()}};
    for (const limiter::ProfilePeaks& p : run.peaks[k]) step["axes"].push_back(peaks_json(p));
    s["steps"].push_back(step);
  }
  for (int axis : program.moving_axes()) s["axes"].push_back(peaks_json(limiter::profile_peaks(rec, axis)));
  return s;
}

std::string describe_plan(const app::ClosedLoopSpec& spec, const app::ClosedLoopResult& r) {
  char line[512];
  std::snprintf(line, sizeof line, "plan: %s with %s bounds: %s (planner: %s)\n", to_string(spec.planner),
                to_string(spec.bounds), r.reached ? "reached" : "NOT reached", r.planner_result.c_str());
  std::string text = line;
  for (const auto& s : r.stops) text += "  controlled stop: " + s.describe() + "\n";
  std::snprintf(line, sizeof line, "  time to target %.3f s = %.4fx the controller's PTP (%.3f s)\n", r.time_to_target,
                r.time_ratio, r.ptp_time);
  text += line;
  std::snprintf(line, sizeof line,
                "  final error %.2e (command %.2e) deg or mm; largest |v|,|a|,|j| over the true limit %.4f (%s)\n",
                r.final_error, r.final_command_error, r.max_limit_ratio, r.max_limit.c_str());
  text += line;
  std::snprintf(line, sizeof line, "  command jerk rms %.1f deg or mm/s^3; fallbacks %d\n", r.jerk_rms, r.fallbacks);
  text += line;
  const app::ClosedLoopResult::ThesisTrail& t = r.thesis;
  if (!app::plans_from_limits(spec.planner) && spec.bounds != app::BoundsKind::kReal && r.stops.empty()) {
    std::snprintf(line, sizeof line,
                  "  behind the recorded profile: %.2f deg or mm at its cruise, %.2f at its braking, %.2f /s slower there\n",
                  t.lag_at_cruise, t.lag_at_braking, t.slower_at_braking);
    text += line;
    if (!t.failed_in.empty()) {
      std::snprintf(line, sizeof line,
                    "  failed while the profile was %s: the look-ahead needs a snap in [%.0f, %.0f], (4-6) allows |u| <= "
                    "%.0f (KUKA units/s^4)\n",
                    t.failed_in.c_str(), t.needed_lower, t.needed_upper, t.allowed);
      text += line;
    }
  }
  std::snprintf(line, sizeof line, "  planner step incl. bounds: p50 %.1f us  p99 %.1f us  max %.1f us (%d cycles)\n",
                r.cycle_us_p50, r.cycle_us_p99, r.cycle_us_max, r.cycles);
  return text + line;
}

nlohmann::json program_loop_json(const app::ProgramLoopResult& r) {
  nlohmann::json s = {{"reached", r.reached},
                      {"stops", r.stops},
                      {"planned_s", r.planned_s},
                      {"ptp_s", r.ptp_s},
                      {"time_ratio", r.ptp_s > 0 ? r.planned_s / r.ptp_s : 0},
                      {"controller_program_s", r.controller_program_s},
                      {"program_time_ratio", r.controller_program_s > 0 ? r.planned_s / r.controller_program_s : 0},
                      {"steps", nlohmann::json::array()}};
  for (size_t k = 0; k < r.steps.size(); ++k) {
    nlohmann::json step = closed_loop_json(r.steps[k]);
    step["step"] = r.step_index[k] + 1;
    s["steps"].push_back(step);
  }
  return s;
}

nlohmann::json plan_program(const models::RobotDescription& robot, const std::string& file, const app::ClosedLoopSpec& spec,
                            const ProgramOutputs& files) {
  refuse_existing("--trace", files.trace);
  refuse_existing("--recording", files.recording);
  const sim::MotionProgram program = sim::read_program(file, robot);
  app::ClosedLoopSpec axes = spec;
  axes.motion.joints = program.moving_axes();
  require_models(axes);
  const app::ProgramLoopResult r = app::run_program_closed_loop(robot, program, spec);
  for (const app::ClosedLoopResult& step : r.steps) app::require_bounds_held(step.bounds_error);
  write_program_outputs(r, program, spec.motion, files);
  return program_loop_json(r);
}

std::string describe_plan_grid(const nlohmann::json& summary, const std::string& out) {
  std::string text;
  char line[512];
  for (const auto& [name, s] : summary["planners"].items()) {
    std::snprintf(line, sizeof line,
                  "%s: %d of %d reached, %d stops, time ratio mean %.4f max %.4f, final error max %.2e, cycle p99 max %.1f us\n",
                  name.c_str(), s["reached"].get<int>(), s["runs"].get<int>(), s["stops"].get<int>(),
                  s["time_ratio_mean"].get<double>(), s["time_ratio_max"].get<double>(), s["final_error_max"].get<double>(),
                  s["cycle_us_p99_max"].get<double>());
    text += line;
  }
  return text + "plan-grid: " + out + "/runs.csv and " + out + "/tables.md\n";
}

std::string describe_program_loop(const nlohmann::json& s) {
  char line[512];
  std::string text;
  for (const nlohmann::json& step : s["steps"]) {
    std::snprintf(line, sizeof line, "  step %d: %s, %d stops, %.3f s = %.4fx the controller's PTP; final error %.1e\n",
                  step["step"].get<int>(), step["reached"].get<bool>() ? "reached" : "NOT reached",
                  step["stops"].get<int>(), step["time_to_target"].get<double>(), step["time_ratio"].get<double>(),
                  step["final_error"].get<double>());
    text += line;
  }
  std::snprintf(line, sizeof line,
                "program: %s, %d stops; %.3f s planned = %.4fx the controller's PTPs at 100 %%, %.4fx its own run of the "
                "program (%.3f s)\n",
                s["reached"].get<bool>() ? "reached" : "NOT reached", s["stops"].get<int>(), s["planned_s"].get<double>(),
                s["time_ratio"].get<double>(), s["program_time_ratio"].get<double>(), s["controller_program_s"].get<double>());
  return text + line;
}

std::string describe_record_summary(const nlohmann::json& s) {
  char line[512];
  std::snprintf(line, sizeof line, "recorded %s: %zu samples every %.0f ms, %.3f s\n", s["file"].get<std::string>().c_str(),
                s["samples"].get<size_t>(), s["dt_s"].get<double>() * 1000, s["duration_s"].get<double>());
  std::string text = line;
  for (const nlohmann::json& p : s["axes"]) {
    const std::string u = p["units"];
    std::snprintf(line, sizeof line, "  %s max |v| %.2f %s/s, max |a| %.1f %s/s^2, max |j| %.0f %s/s^3 (FFD + Butterworth)\n",
                  p["axis"].get<std::string>().c_str(), p["max_abs_v"].get<double>(), u.c_str(),
                  p["max_abs_a"].get<double>(), u.c_str(), p["max_abs_j"].get<double>(), u.c_str());
    text += line;
  }
  if (s.contains("steps"))
    for (const nlohmann::json& step : s["steps"]) {
      std::snprintf(line, sizeof line, "  step %d (%g %%), done at %.3f s:", step["step"].get<int>(),
                    step["speed_percent"].get<double>(), step["end_s"].get<double>());
      text += line;
      for (const nlohmann::json& p : step["axes"]) {
        std::snprintf(line, sizeof line, " %s |v| %.1f |a| %.0f |j| %.0f;", p["axis"].get<std::string>().c_str(),
                      p["max_abs_v"].get<double>(), p["max_abs_a"].get<double>(), p["max_abs_j"].get<double>());
        text += line;
      }
      text += "\n";
    }
  return text;
}

using app::ClosedLoopResult;
using nlohmann::json;

json closed_loop_json(const ClosedLoopResult& r) {
  json reasons = json::array();
  for (const sim::ControlledStop& s : r.stops) reasons.push_back(s.describe());
  return {{"reached", r.reached},
          {"solved_through", r.solved_through},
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
          {"jerk_rms", r.jerk_rms},
          {"fallbacks", r.fallbacks},
          {"thesis_trail", {{"lag_at_cruise", r.thesis.lag_at_cruise},
                            {"lag_at_braking", r.thesis.lag_at_braking},
                            {"slower_at_braking", r.thesis.slower_at_braking},
                            {"failed_in", r.thesis.failed_in},
                            {"snap_needed_lower", r.thesis.needed_lower},
                            {"snap_needed_upper", r.thesis.needed_upper},
                            {"snap_allowed", r.thesis.allowed}}},
          {"cycles", r.cycles},
          {"cycle_us_p50", r.cycle_us_p50},
          {"cycle_us_p99", r.cycle_us_p99},
          {"cycle_us_max", r.cycle_us_max},
          {"final_position", kuka_pose(r.final_position)}};
}

using app::axes_list;

namespace {

// Runs one after another (a program's steps) as one recording: their measured
// positions, a sample a cycle, and the motion's tool.
limiter::Recording run_recording(const std::vector<const ClosedLoopResult*>& runs, const sim::ExperimentSpec& motion,
                                 const std::vector<int>& axes) {
  limiter::Recording rec;
  rec.meta.joints = axes_list(axes);
  rec.meta.pose = motion.pose;
  sim::describe_tool(motion.tool, motion.payload_kg, motion.disc_offset_m, &rec.meta);
  rec.meta.seed = motion.seed;
  rec.meta.limiter = "closed loop (safe-brake)";
  for (const ClosedLoopResult* r : runs)
    for (const models::JointVector& position : r->positions) {
      models::JointVector q;
      for (int i = 0; i < models::kAxes; ++i) q[i] = models::to_kuka(i, position[i]);
      rec.time_s.push_back(rec.time_s.size() * rec.meta.dt_s);
      rec.position_kuka.push_back(q);
    }
  rec.meta.start_kuka = rec.position_kuka.front();
  rec.meta.target_kuka = rec.position_kuka.back();
  return rec;
}

// The trace's comment lines and column line; a program's (`program`) has a step
// column after t.
std::string trace_head(const std::vector<int>& axes, const sim::ExperimentSpec& motion, bool reached, bool program) {
  // The first moving axis keeps the plain column names trace.gp plots.
  std::string header = program ? "t,step,q,v,a,j,q_measured,v_bound,a_upper,a_lower,j_bound,target,stop,braking"
                               : "t,q,v,a,j,q_measured,v_bound,a_upper,a_lower,j_bound,target,stop,braking";
  for (size_t i = 1; i < axes.size(); ++i)
    for (const char* column : {"q", "v", "a", "j", "q_measured", "v_bound", "a_upper", "a_lower", "j_bound", "target"})
      header += std::string(",") + models::axis_name(axes[i]) + "_" + column;
  return "# twin-trace 1\n# axis: " + std::string(models::axis_name(axes[0])) +
         (axes.size() > 1 ? "\n# axes: " + axes_list(axes) : "") + "\n# pose: " + motion.pose +
         "\n# payload_kg: " + std::to_string(motion.payload_kg) + "\n# seed: " + std::to_string(motion.seed) +
         "\n# reached: " + (reached ? "1" : "0") +
         "\n# units: KUKA (deg or mm, per s, s^2, s^3); bounds: the true limits at the command\n"
         "# braking 1: after a stop, q, v, a, j are the controller's own braking setpoint\n" + header + "\n";
}

// A run's rows, its time shifted by t0; step > 0: a program's step, in its column.
void trace_rows(const ClosedLoopResult& r, double t0, int step, std::string* text) {
  char cell[320];
  for (const app::TraceRow& row : r.trace) {
    for (size_t i = 0; i < row.axes.size(); ++i) {
      const app::TraceAxis& x = row.axes[i];
      std::snprintf(cell, sizeof cell, "%.6f,%.5f,%.4f,%.3f,%.6f,%.5f,%.4f,%.4f,%.3f,%.6f", x.q, x.v, x.a, x.j,
                    x.q_measured, x.v_bound, x.a_upper, x.a_lower, x.j_bound, x.target);
      if (i == 0) {
        char t[48];
        if (step > 0) std::snprintf(t, sizeof t, "%.3f,%d,", t0 + row.t, step);
        else std::snprintf(t, sizeof t, "%.3f,", t0 + row.t);
        *text += t + std::string(cell) + (row.stop ? ",1" : ",0") + (row.braking ? ",1" : ",0");
      } else {
        *text += std::string(",") + cell;
      }
    }
    *text += '\n';
  }
}

}  // namespace

void write_run_recording(const std::string& path, const ClosedLoopResult& r, const sim::ExperimentSpec& motion) {
  limiter::write_recording(path, run_recording({&r}, motion, motion.joints));
}

void write_trace(const std::string& path, const ClosedLoopResult& r, const sim::ExperimentSpec& motion) {
  std::string text = trace_head(motion.joints, motion, r.reached, false);
  trace_rows(r, 0, 0, &text);
  limiter::write_file_atomically(path, text);
}

void write_program_outputs(const app::ProgramLoopResult& r, const sim::MotionProgram& program,
                           const sim::ExperimentSpec& motion, const ProgramOutputs& files) {
  if (r.steps.empty()) return;
  std::vector<const ClosedLoopResult*> runs;
  for (const ClosedLoopResult& step : r.steps) runs.push_back(&step);
  sim::ExperimentSpec m = motion;
  app::program_step_motion(program, r.step_index.front(), program.start_kuka, &m);
  if (!files.trace.empty()) {
    std::string text = trace_head(r.axes, m, r.reached, true);
    double t0 = 0;
    for (size_t k = 0; k < r.steps.size(); ++k) {
      trace_rows(r.steps[k], t0, r.step_index[k] + 1, &text);
      t0 += r.steps[k].positions.size() * app::kRsiCycleS;
    }
    limiter::write_file_atomically(files.trace, text);
  }
  if (!files.recording.empty()) {
    limiter::Recording rec = run_recording(runs, m, r.axes);
    // Each step's end, the time of its last sample; a wait-only step ends where the step before it did.
    rec.meta.program_steps = r.step_index.back() + 1;
    double end = 0;
    for (int k = 0, run = 0; k < rec.meta.program_steps; ++k) {
      if (run < static_cast<int>(r.steps.size()) && r.step_index[run] == k)
        end += r.steps[run++].positions.size() * rec.meta.dt_s;
      rec.meta.program_step_end_s.push_back(std::max(0.0, end - rec.meta.dt_s));
    }
    limiter::write_recording(files.recording, rec);
  }
}

namespace {

// One markdown table: rows poses, columns payloads; cells from `cell`.
template <typename Cell>
std::string table(const std::vector<const CampaignRun*>& runs, const std::vector<double>& payloads, Cell cell) {
  std::string md = "| pose |";
  for (double p : payloads) md += " " + std::to_string(static_cast<int>(p)) + " kg |";
  md += "\n|---|";
  for (size_t k = 0; k < payloads.size(); ++k) md += "---|";
  md += "\n";
  for (const std::string& pose : sim::pose_names()) {
    md += "| " + pose + " |";
    for (double p : payloads) {
      std::vector<const CampaignRun*> here;
      for (const CampaignRun* r : runs)
        if (r->pose == pose && r->payload == p) here.push_back(r);
      md += " " + (here.empty() ? std::string("") : cell(here)) + " |";
    }
    md += "\n";
  }
  return md;
}

// A cell of ours: the mean time ratio over the runs reached; of the thesis
// planners: the mean end offset over the successful runs (solved through the
// recorded duration), as the thesis's tables 4-1 and 4-2 count them.
struct ThesisTally {
  int successes = 0;
  double mean_offset = 0;
};
ThesisTally thesis_tally(const std::vector<const CampaignRun*>& here) {
  ThesisTally t;
  for (const CampaignRun* r : here)
    if (r->result.solved_through) ++t.successes, t.mean_offset += r->result.final_command_error;
  if (t.successes) t.mean_offset /= t.successes;
  return t;
}

std::string grid_cell(bool ours, const std::vector<const CampaignRun*>& here) {
  char cell[64];
  if (!ours) {
    const ThesisTally t = thesis_tally(here);
    std::snprintf(cell, sizeof cell, "%.2f / %d of %zu", t.mean_offset, t.successes, here.size());
    return cell;
  }
  double sum = 0;
  int ok = 0;
  for (const CampaignRun* r : here) {
    ok += r->result.reached;
    sum += r->result.reached ? r->result.time_ratio : 0;
  }
  std::snprintf(cell, sizeof cell, "%.3f / %d of %zu", ok ? sum / ok : 0.0, ok, here.size());
  return cell;
}

// Where the runs of each cell went (ClosedLoopResult::ThesisTrail), means over
// all Q2: how far the command was behind the profile when it reached its cruise
// and when it began to brake, the end offset of the successful runs, and the
// failures by the profile's phase with the snap the look-ahead needed over the
// one (4-6) allowed.
std::string thesis_trail_table(const std::vector<const CampaignRun*>& runs, const std::vector<double>& payloads,
                               int axis) {
  std::string md = std::string("\n### ") + models::axis_name(axis) +
                   ": where it went: lag behind the profile (deg) at its cruise / at its braking / end offset of the "
                   "successful runs, how much slower than the profile it began to brake; failures by phase (needed "
                   "snap / allowed, median)\n\n";
  return md + table(runs, payloads, [](const std::vector<const CampaignRun*>& here) {
    double cruise = 0, braking = 0, slower = 0;
    std::vector<double> need;
    std::map<std::string, int> failed;
    for (const CampaignRun* r : here) {
      const app::ClosedLoopResult::ThesisTrail& t = r->result.thesis;
      cruise += t.lag_at_cruise / here.size();
      braking += t.lag_at_braking / here.size();
      slower += t.slower_at_braking / here.size();
      if (t.failed_in.empty()) continue;
      ++failed[t.failed_in];
      need.push_back(t.allowed > 0 ? t.needed_lower / t.allowed : INFINITY);
    }
    const ThesisTally tally = thesis_tally(here);
    char offset[32] = "-", cell[160];
    if (tally.successes) std::snprintf(offset, sizeof offset, "%.2f", tally.mean_offset);
    std::snprintf(cell, sizeof cell, "%.2f / %.2f / %s, %.1f/s slower", cruise, braking, offset, slower);
    std::string out = cell;
    for (const auto& [phase, n] : failed) out += "; " + std::to_string(n) + " in " + phase;
    if (!need.empty()) {
      std::nth_element(need.begin(), need.begin() + need.size() / 2, need.end());
      std::snprintf(cell, sizeof cell, " (%.1fx)", need[need.size() / 2]);
      out += cell;
    }
    return out;
  });
}

// Tables 4-1 (A1) and 4-2 (A2) beside ours: every Q2 of a motion in one cell,
// "ours (n/5) | thesis (n/5)", then whether the successes agree within +-1 and
// the mean offset within 2x. Counts the cells into `agreement`.
std::string thesis_comparison(const std::string& planner, const std::vector<const CampaignRun*>& runs, int axis,
                              json* agreement) {
  std::vector<double> payloads;
  std::vector<const CampaignRun*> mine;
  for (const CampaignRun* r : runs)
    if (r->axis == axis && r->joints.empty()) {
      mine.push_back(r);
      if (std::find(payloads.begin(), payloads.end(), r->payload) == payloads.end()) payloads.push_back(r->payload);
    }
  if (mine.empty()) return "";
  std::sort(payloads.begin(), payloads.end());
  int cells = 0, successes = 0, offsets = 0, both = 0;
  std::string md = std::string("\n### ") + models::axis_name(axis) + ": " + planner + " beside thesis table " +
                   (axis == 0 ? "4-1" : "4-2") +
                   ": mean end offset (deg) over the successful runs (successes of all Q2) | the thesis's; "
                   "then successes within +-1, offset within 2x (y/n)\n\n";
  md += table(mine, payloads, [&](const std::vector<const CampaignRun*>& here) {
    const ThesisCell thesis = thesis_table_cell(axis, here.front()->pose, here.front()->payload);
    const ThesisTally t = thesis_tally(here);
    char cell[128];
    std::snprintf(cell, sizeof cell, "%.2f (%d/%zu)", t.mean_offset, t.successes, here.size());
    if (thesis.successes < 0) return std::string(cell) + " \\| - (not in the thesis)";
    const CellAgreement a = agree(thesis, t.successes, t.mean_offset);
    ++cells;
    successes += a.successes;
    offsets += a.offset;
    both += a.successes && a.offset;
    char theirs[96];
    if (thesis.successes == 0) std::snprintf(theirs, sizeof theirs, "x");
    else std::snprintf(theirs, sizeof theirs, "%.2f (%d/5)", thesis.mean_offset_deg, thesis.successes);
    return std::string(cell) + " \\| " + theirs + " " + (a.successes ? "y" : "n") + (a.offset ? "y" : "n");
  });
  (*agreement)[models::axis_name(axis)] = {{"cells", cells}, {"successes_within_1", successes},
                                           {"offset_within_2x", offsets}, {"both", both}};
  char line[256];
  std::snprintf(line, sizeof line,
                "\nCells in the thesis's table: %d; successes within +-1: %d; mean offset within 2x: %d; both: %d.\n",
                cells, successes, offsets, both);
  return md + line + thesis_trail_table(mine, payloads, axis);
}

// One planner's (and Q2's) tables, per axis; synchronized motions make one
// table, under their first axis's slot.
std::string group_tables(const std::string& name, const std::vector<const CampaignRun*>& group,
                         const CampaignOptions& campaign) {
  const std::vector<int> table_axes = campaign.split == Split::kSync ? std::vector<int>{-1} : campaign.axes;
  const bool ours = name == app::to_string(app::PlannerKind::kSafeBrake) || name == app::to_string(app::PlannerKind::kFollow);
  std::string md;
  for (int axis : table_axes) {
    std::vector<const CampaignRun*> mine;
    std::vector<double> payloads;
    for (const CampaignRun* r : group)
      if (r->axis == axis || axis < 0) {
        mine.push_back(r);
        if (std::find(payloads.begin(), payloads.end(), r->payload) == payloads.end()) payloads.push_back(r->payload);
      }
    std::sort(payloads.begin(), payloads.end());
    md += std::string("\n### ") + (axis < 0 ? "synchronized motions" : models::axis_name(axis)) +
          (ours ? ": time ratio to the controller's PTP (mean) / runs reached\n\n"
                : ": mean end offset (deg or mm) / successful runs\n\n");
    md += table(mine, payloads, [ours](const std::vector<const CampaignRun*>& here) { return grid_cell(ours, here); });
  }
  return md;
}

}  // namespace

json write_campaign_report(const std::string& out, const CampaignOptions& campaign, const std::vector<CampaignRun>& runs,
                           const std::string& split_label) {
  fs::create_directories(out);
  std::string csv = runs_csv_header() + "\n";
  for (const CampaignRun& r : runs) csv += runs_csv_row(r) + "\n";
  limiter::write_file_atomically(out + "/runs.csv", csv);

  std::string md = "# Closed-loop runs (`twin plan-grid`)\n\nBounds: " + std::string(app::to_string(campaign.spec.bounds)) +
                   "; split: " + split_label + "; seeds per motion: " + std::to_string(campaign.seeds) +
                   "; the controller's monitor: " + (campaign.spec.rsi.monitor ? "on" : "off") + ".\n";
  json summary = {{"runs", runs.size()}, {"out", out}, {"planners", json::object()}};
  std::map<std::string, std::vector<const CampaignRun*>> groups;
  for (const CampaignRun& r : runs) {
    std::string name = app::to_string(r.planner);
    if (!app::plans_from_limits(r.planner)) name += " Q2=" + std::to_string(static_cast<long>(r.q2));
    groups[name].push_back(&r);
  }
  for (const auto& [name, group] : groups) {
    const CampaignStats st = campaign_stats(group);
    summary["planners"][name] = {{"runs", group.size()}, {"reached", st.reached}, {"stops", st.stops},
                                 {"time_ratio_mean", st.time_ratio_mean}, {"time_ratio_max", st.time_ratio_max},
                                 {"final_error_max", st.final_error_max}, {"cycle_us_p99_max", st.cycle_us_p99_max},
                                 {"cycle_us_max", st.cycle_us_max}};
    md += "\n## " + name + ": " + std::to_string(st.reached) + " of " + std::to_string(group.size()) + " reached, " +
          std::to_string(st.stops) + " controlled stops\n";
    md += group_tables(name, group, campaign);
  }
  for (app::PlannerKind planner : {app::PlannerKind::kThesisOneStep, app::PlannerKind::kThesisHorizon}) {
    std::vector<const CampaignRun*> mine;
    for (const CampaignRun& r : runs)
      if (r.planner == planner) mine.push_back(&r);
    if (mine.empty() || campaign.split == Split::kSync) continue;
    json agreement = json::object();
    std::string md_axes;
    for (int axis : {0, 1}) md_axes += thesis_comparison(app::to_string(planner), mine, axis, &agreement);
    if (md_axes.empty()) continue;
    md += std::string("\n## ") + app::to_string(planner) + " against the thesis (all Q2 of a motion together)\n" + md_axes;
    summary["thesis_agreement"][app::to_string(planner)] = agreement;
  }
  limiter::write_file_atomically(out + "/tables.md", md);
  return summary;
}

json run_plan_grid(const CampaignOptions& campaign, const std::string& out, const std::string& split_label) {
  const models::RobotDescription robot = models::load_default_robot();
  std::vector<CampaignRun> runs = campaign_runs(robot, campaign);
  // Every planner's options first, then the models (once, not in every worker).
  std::vector<app::ClosedLoopSpec> specs;
  for (app::PlannerKind planner : campaign.planners) {
    app::ClosedLoopSpec& spec = specs.emplace_back(campaign.spec);
    spec.planner = planner;
    spec.motion.joints = campaign.axes;
    app::validate(spec);
  }
  for (const app::ClosedLoopSpec& spec : specs) prepare_models(spec);
  RunProgress progress;
  run_campaign(robot, campaign, &runs, &progress);
  std::fprintf(stderr, "\n");
  for (const CampaignRun& r : runs)
    if (!r.error.empty())
      throw std::runtime_error(std::string(app::to_string(r.planner)) + " " + r.axes_label() + " " + r.pose + ": " +
                               r.error);
  return write_campaign_report(out, campaign, runs, split_label);
}

}  // namespace twin::closed_loop
