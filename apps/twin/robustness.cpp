// twin robustness: the planner on learned bounds against random cells the
// learner was not built from (closed_loop/robustness.hpp does the work).
#include <cstdio>
#include <algorithm>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "twin/closed_loop/robustness.hpp"
#include "twin/plots/plots.hpp"

namespace twin::app {
namespace {

void print_robustness(const closed_loop::RobustnessSummary& s, const std::string& out) {
  const closed_loop::CampaignStats& st = s.stats;
  std::printf("robustness: %zu cells at spread %g: %zu of %zu runs reached, %zu controlled stops; time ratio mean "
              "%.4f max %.4f; worst executed limit ratio %.4f\n",
              s.cells.size(), s.spread, st.reached, st.runs, st.stops, st.time_ratio_mean, st.time_ratio_max,
              st.worst_limit_ratio);
  std::printf("  wall time: recording %.1f s, training %.1f s, planning %.1f s; %s/cells.csv and runs.csv\n",
              s.record_s, s.train_s, s.plan_s, out.c_str());
}

}  // namespace

void register_robustness(CLI::App& app) {
  auto* cmd = app.add_subcommand("robustness", "random cells unlike our model: record, train with the nominal model, "
                                               "plan with learned bounds; stops and time ratios per cell");
  struct Options {
    closed_loop::RobustnessOptions sweep;
    std::string splits = "test,offgrid,sync";
    std::string shard = "0/1";
    std::vector<std::string> merge;
    bool no_plot = false, json = false;
  };
  auto* o = new Options;
  o->sweep.jobs = closed_loop::default_jobs();
  cmd->add_option("--cells", o->sweep.cells, "random cells")->capture_default_str();
  cmd->add_option("--spread", o->sweep.spread, "how far each cell is from nominal (twin cell)")->capture_default_str();
  cmd->add_option("--seed", o->sweep.seed, "cell k is twin cell --random SEED+k")->capture_default_str();
  cmd->add_option("--splits", o->splits, "motions per cell: test, offgrid, sync, all (a list)")->capture_default_str();
  cmd->add_option("--jobs", o->sweep.jobs, "parallel workers")->capture_default_str();
  cmd->add_option("--shard", o->shard, "run the cells k with k % n == i (i/n)")->capture_default_str();
  cmd->add_option("--margin", o->sweep.spec.margin, kMarginHelp)->capture_default_str();
  cmd->add_option("--merge", o->merge, "shards' folders, merged into --out")->expected(1, -1);
  cmd->add_option("--out", o->sweep.out, "output folder (cells.csv, runs.csv, cell_NNN/)")->required();
  cmd->add_flag("--no-plot", o->no_plot, "no robustness.png (stops and time ratio per cell against spread)");
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("robustness", [&] {
      closed_loop::RobustnessSummary s;
      if (!o->merge.empty()) {
        s = closed_loop::merge_robustness(o->merge, o->sweep.out);
      } else {
        o->sweep.splits.clear();
        for (const std::string& split : split_text(o->splits, ','))
          o->sweep.splits.push_back(closed_loop::parse_split(split, "--splits"));
        closed_loop::parse_shard(o->shard, &o->sweep.shard_index, &o->sweep.shard_count);
        s = closed_loop::run_robustness(o->sweep);
      }
      if (!o->no_plot) closed_loop::plot_robustness(o->sweep.out);
      if (o->json) return void(std::cout << to_json(s, o->sweep.out).dump() << std::endl);
      print_robustness(s, o->sweep.out);
    });
  });
}

}  // namespace twin::app
