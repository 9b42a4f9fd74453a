// RSI traffic into a recording: a message log of twin serve or drive, or a pcap
// capture of a cell's RSI port (as the thesis took with Wireshark), becomes a
// recording CSV, so that real-cell data enters the learned Limiter's pipeline
// unchanged. A target of its own (twin_rsi_import): only it needs libpcap.
#pragma once

#include <string>

#include "twin/limiter/recording.hpp"

namespace twin::rsi {

struct ImportOptions {
  std::string log, pcap;       // exactly one
  int port = 0;                // pcap: the RSI port (the config's PORT; 0 = any)
  double payload_kg = -1;      // the recorded motion's payload (the recording's metadata)
  std::string pose = "custom";
  std::string joints;          // the moving axes; empty: those that moved over 0.5 deg or mm
  bool IsValid(std::string* why) const;
};

// The <Rob> messages' AIPos/EIPos at their IPOCs, as a recording (KUKA units).
// Throws std::invalid_argument for bad options and std::runtime_error naming the
// file (and line) for traffic that cannot be one motion: under 4 samples, IPOC
// gaps (a lost message), nothing moving.
limiter::Recording import_traffic(const ImportOptions& options);
// The file the traffic came from (--log or --pcap).
inline const std::string& import_source(const ImportOptions& o) { return o.log.empty() ? o.pcap : o.log; }

}  // namespace twin::rsi
