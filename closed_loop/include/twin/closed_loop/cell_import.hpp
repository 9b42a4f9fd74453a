// `twin import`: a cell's recorded motions into recordings the learner takes.
// The source is RSI traffic (a message log or a pcap capture, rsi/import.hpp) or
// a recording already whole (`twin record --program`'s, a cell's own export). With
// the cell's tool (its load data, the learner's features) and, for a training
// program recorded whole, the program: it is cut into one recording per pair of
// steps (sim::split_training_program), laid out as `twin train --data` reads a
// folder, OUT/<AXIS>/<program>_<NN>.csv.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "twin/models/load_data.hpp"
#include "twin/models/robot.hpp"
#include "twin/rsi/import.hpp"

namespace twin::closed_loop {

struct CellImport {
  rsi::ImportOptions traffic;             // --log or --pcap, with --port, --joint, --pose and --payload
  std::string recording;                  // or a recording CSV
  std::optional<models::LoadData> tool;   // instead of the barbell of --payload
  bool payload_given = false;             // --payload was given (refused beside --tool)
  std::string program;                    // a training program the recording ran whole
  std::string out;                        // the recording, or with a program the folder
};

// Refuses in one line (std::invalid_argument naming the option or file) before
// anything is written: no source or two, --payload with --tool or neither with
// traffic, a file that exists (never overwritten), a program that is no training
// program or that the recording does not run. Returns {files, samples, source,
// tool?, program?}.
nlohmann::json import_cell_data(const models::RobotDescription& robot, const CellImport& job);
std::string describe_import(const nlohmann::json& summary);

}  // namespace twin::closed_loop
