// twin import: RSI traffic (a message log or a pcap capture) into a recording CSV
// (rsi/import.hpp).
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "twin/closed_loop/cell_import.hpp"

namespace twin::app {

void register_import(CLI::App& app) {
  auto* cmd = app.add_subcommand("import", "RSI traffic (a message log or a pcap capture) into a recording CSV");
  auto* o = new closed_loop::CellImport;
  auto* json = new bool(false);
  rsi::ImportOptions& t = o->traffic;
  cmd->add_option("--log", t.log, "a message log of twin serve or twin drive (--log)");
  cmd->add_option("--pcap", t.pcap, "a pcap capture of the RSI traffic");
  cmd->add_option("--recording", o->recording, "a recording CSV, whole (e.g. twin record --program's)");
  cmd->add_option("--port", t.port, "pcap: the RSI port (the config's PORT; 0 = any)")->capture_default_str();
  cmd->add_option("--out", o->out, "the recording (CSV); with --program a folder: OUT/<AXIS>/<program>_NN.csv")->required();
  cmd->add_option("--payload", t.payload_kg, "barbell payload of the recorded motion, kg (the recording's metadata)");
  add_mode_option(cmd, "--tool", &o->tool, models::read_load_data, "the cell's tool, load data JSON (instead of --payload)");
  cmd->add_option("--program", o->program, "the training program the traffic ran whole: one recording per out-and-back pair");
  cmd->add_option("--joint", t.joints, "the moving axes (default: those that moved more than 0.5 deg or mm)");
  cmd->add_option("--pose", t.pose, "the pose's name for the metadata")->capture_default_str();
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([cmd, o, json] {
    guarded("import", [&] {
      o->payload_given = cmd->count("--payload") > 0;
      const nlohmann::json summary = closed_loop::import_cell_data(models::load_default_robot(), *o);
      if (*json) std::cout << summary.dump() << std::endl;
      else std::printf("%s", closed_loop::describe_import(summary).c_str());
    });
  });
}

}  // namespace twin::app
