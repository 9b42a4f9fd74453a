// twin import: RSI traffic (a message log or a pcap capture) into a recording CSV
// (rsi/import.hpp).
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/rsi/import.hpp"

namespace twin::app {

void register_import(CLI::App& app) {
  auto* cmd = app.add_subcommand("import", "RSI traffic (a message log or a pcap capture) into a recording CSV");
  struct Options {
    rsi::ImportOptions traffic;
    std::string out;
    bool json = false;
  };
  auto* o = new Options;
  rsi::ImportOptions& t = o->traffic;
  cmd->add_option("--log", t.log, "a message log of twin serve or twin drive (--log)");
  cmd->add_option("--pcap", t.pcap, "a pcap capture of the RSI traffic");
  cmd->add_option("--port", t.port, "pcap: the RSI port (the config's PORT; 0 = any)")->capture_default_str();
  cmd->add_option("--out", o->out, "the recording (CSV)")->required();
  cmd->add_option("--payload", t.payload_kg, "payload of the recorded motion, kg (the recording's metadata)")->required();
  cmd->add_option("--joint", t.joints, "the moving axes (default: those that moved more than 0.5 deg or mm)");
  cmd->add_option("--pose", t.pose, "the pose's name for the metadata")->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("import", [&] {
      const limiter::Recording r = rsi::import_traffic(o->traffic);
      limiter::write_recording(o->out, r);
      const nlohmann::json summary = {{"file", o->out},        {"samples", r.time_s.size()},
                                      {"dt_s", r.meta.dt_s},   {"joints", r.meta.joints},
                                      {"source", rsi::import_source(o->traffic)}};
      if (o->json) std::cout << summary.dump() << std::endl;
      else std::printf("import: %zu samples every %.0f ms of %s -> %s\n", r.time_s.size(), r.meta.dt_s * 1000,
                       r.meta.joints.c_str(), o->out.c_str());
    });
  });
}

}  // namespace twin::app
