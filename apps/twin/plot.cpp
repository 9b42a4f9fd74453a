// twin plot, twin peaks: thesis-style figures drawn by gnuplot from the CSV files
// the other commands write (plots/README.md lists them); the plots library draws.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "twin/plots/plots.hpp"

namespace twin::app {
namespace {

void register_plot_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("plot", "draw a thesis-style figure (PNG) from a CSV with gnuplot (plots/README.md)");
  auto* o = new plots::PlotRequest;
  cmd->add_option("KIND", o->kind, "prediction, compare, peaks, trace, stops, front or robustness")->required();
  cmd->add_option("--in", o->in, "input CSV (a folder of trace CSVs for stops; [LABEL=]CSV,[LABEL=]CSV,... for compare)")->required();
  cmd->add_option("--out", o->out, "PNG file")->required();
  cmd->add_option("--title", o->title, "title (default: from the input's comments)");
  cmd->add_option("--size", o->size, "WIDTHxHEIGHT in pixels (default per kind)");
  cmd->add_option("--unit", o->unit, "deg or mm (default: from the input's axis)");
  cmd->add_flag("--squared", o->squared, "prediction, compare: error as y_p^2 - y_r^2 (thesis figure 3-7)");
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("plot", [&] {
      const nlohmann::json r = plots::draw_plot(*o);
      if (o->json) std::cout << r.dump() << std::endl;
      else
        std::printf("plot: %s (%s, %dx%d)\n", o->out.c_str(), r["kind"].get<std::string>().c_str(),
                    r["width"].get<int>(), r["height"].get<int>());
    });
  });
}

void register_peaks_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("peaks", "peak v, a, j of every recording of an axis (thesis figures 2-20, 2-21)");
  auto* o = new plots::PeaksRequest;
  cmd->add_option("--data", o->data, "recordings folder of twin record-grid, DIR/<AXIS>/*.csv")->required();
  cmd->add_option("--joint", o->joint, "axis")->capture_default_str();
  cmd->add_option("--out", o->out, "CSV: pose,payload_kg,max_v,max_a,max_j (KUKA units)")->required();
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("peaks", [&] {
      const nlohmann::json r = plots::write_peaks(*o);
      if (o->json) std::cout << r.dump() << std::endl;
      else
        std::printf("peaks: %s (%s, %d recordings)\n", o->out.c_str(), r["axis"].get<std::string>().c_str(),
                    r["recordings"].get<int>());
    });
  });
}

}  // namespace

void register_plot(CLI::App& app) {
  register_plot_command(app);
  register_peaks_command(app);
}

}  // namespace twin::app
