// What a closed-loop run leaves behind, as `twin plan` and `twin plan-grid` write
// it: the summary line, the per-cycle trace (plots/trace.gp draws it), the run
// as a recording (`twin render` draws it), and a campaign's runs.csv, tables.md
// and summary.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/campaign.hpp"
#include "twin/closed_loop/closed_loop.hpp"
#include "twin/sim/program.hpp"

namespace twin::closed_loop {

using app::kuka_pose;
// The summary `twin plan --json` prints.
nlohmann::json closed_loop_json(const app::ClosedLoopResult& r);
// `twin plan`'s lines for a terminal.
std::string describe_plan(const app::ClosedLoopSpec& spec, const app::ClosedLoopResult& r);
// `twin plan --program`'s summary: each step's closed_loop_json (with its "step"),
// the totals and the time ratios against the controller's PTPs of the same steps
// at 100 % ("time_ratio") and against its own run of the program at the program's
// speed levels ("program_time_ratio"); and the lines a terminal shows.
nlohmann::json program_loop_json(const app::ProgramLoopResult& r);
std::string describe_program_loop(const nlohmann::json& summary);
// What a program's run writes besides its summary (empty: nothing).
struct ProgramOutputs {
  std::string trace;      // --trace: write_trace's columns over every step, a step column after t
  std::string recording;  // --recording: every step's measured positions, its steps' ends in the header
};
// `twin plan --program FILE`: refuses a named output that exists, reads the
// program, refuses missing or stale models of its axes, runs it in closed loop,
// writes `files` and returns program_loop_json.
nlohmann::json plan_program(const models::RobotDescription& robot, const std::string& file, const app::ClosedLoopSpec& spec,
                            const ProgramOutputs& files = {});
// A program's run as one trace (every axis the program moves, in every step's
// rows; t runs on over the steps, "step" the program's step) and one recording
// (# program_steps, # program_step_end_s: what `twin render` labels steps by).
void write_program_outputs(const app::ProgramLoopResult& r, const sim::MotionProgram& program,
                           const sim::ExperimentSpec& motion, const ProgramOutputs& files);
// `twin record`'s summary: the first moving axis's peaks at the top, every moving
// axis's under "axes"; and the lines a terminal shows of it.
nlohmann::json record_summary_json(const std::string& file, const sim::RecordedExperiment& r);
std::string describe_record_summary(const nlohmann::json& summary);
// `twin record --program`: runs the program on the emulated controller of
// spec's truth (its seed for the measurement noise) and writes its recording to
// `file` (never over an existing one). The summary has every step's peaks of
// every moving axis under "steps", and describe_record_summary prints them.
nlohmann::json record_program(const models::RobotDescription& robot, const sim::MotionProgram& program,
                              const sim::ExperimentSpec& spec, const std::string& file);

// Every cycle of a run as CSV, written atomically: t, then the first moving
// axis's q, v, a, j, q_measured, v_bound, a_upper, a_lower, j_bound, target,
// then stop; a synchronized motion adds the same ten columns of every further
// moving axis after them, named <AXIS>_q ... <AXIS>_target.
void write_trace(const std::string& path, const app::ClosedLoopResult& r, const sim::ExperimentSpec& motion);
// The run's measured positions as a recording CSV, as `twin record` writes one.
void write_run_recording(const std::string& path, const app::ClosedLoopResult& r, const sim::ExperimentSpec& motion);

// `twin plan-grid`'s files: out/runs.csv (a row per run) and out/tables.md
// (thesis tables 4-1 and 4-2: per planner, Q2 and axis, poses by payloads).
// Returns the summary {runs, out, planners: {NAME: {runs, reached, stops,
// time_ratio_mean, time_ratio_max, final_error_max, cycle_us_p99_max, cycle_us_max}}}.
nlohmann::json write_campaign_report(const std::string& out, const CampaignOptions& campaign,
                                     const std::vector<CampaignRun>& runs, const std::string& split_label);

// `twin plan-grid`: checks every planner's options, makes the models current
// (training them is a step of the campaign's), runs the campaign with progress on
// stderr and writes its report. Throws naming the first run that failed.
// Its lines for a terminal: per planner the runs reached, stops, time ratios.
std::string describe_plan_grid(const nlohmann::json& summary, const std::string& out);
nlohmann::json run_plan_grid(const CampaignOptions& campaign, const std::string& out, const std::string& split_label);

}  // namespace twin::closed_loop
