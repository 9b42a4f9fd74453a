#include "twin/closed_loop/cell_import.hpp"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "twin/limiter/recording.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/program.hpp"

namespace twin::closed_loop {
namespace fs = std::filesystem;

namespace {

limiter::Recording read_source(const CellImport& job) {
  const int sources = !job.traffic.log.empty() + !job.traffic.pcap.empty() + !job.recording.empty();
  if (sources != 1) throw std::invalid_argument("--log, --pcap or --recording: expected exactly one");
  if (job.tool && job.payload_given) throw std::invalid_argument("--payload: not with --tool (the tool's mass is its payload)");
  if (!job.recording.empty()) {
    if (job.payload_given) throw std::invalid_argument("--payload: not with --recording (its header says it; --tool replaces it)");
    return limiter::read_recording(job.recording);
  }
  rsi::ImportOptions traffic = job.traffic;
  if (job.tool) traffic.payload_kg = job.tool->mass;
  else if (!job.payload_given) throw std::invalid_argument("--payload or --tool: the tool the motions were recorded with");
  return rsi::import_traffic(traffic);
}

void refuse_existing(const std::string& file) {
  if (fs::exists(file)) throw std::invalid_argument(file + ": exists; not overwritten");
}

}  // namespace

nlohmann::json import_cell_data(const models::RobotDescription& robot, const CellImport& job) {
  if (job.out.empty()) throw std::invalid_argument("--out: required");
  std::optional<sim::MotionProgram> program;
  if (!job.program.empty()) program = sim::read_program(job.program, robot);
  if (!program) refuse_existing(job.out);
  limiter::Recording whole = read_source(job);
  if (job.tool) sim::describe_tool(job.tool, 0, 0, &whole.meta);
  nlohmann::json summary = {{"source", job.recording.empty() ? rsi::import_source(job.traffic) : job.recording},
                            {"samples", whole.time_s.size()},
                            {"dt_s", whole.meta.dt_s}};
  if (job.tool) summary["tool_kg"] = job.tool->mass;
  if (!program) {
    limiter::write_recording(job.out, whole);
    summary["files"] = {job.out};
    summary["joints"] = whole.meta.joints;
    return summary;
  }
  // Every part is cut and checked, and no file exists, before the first is written.
  const std::vector<limiter::Recording> parts = sim::split_training_program(whole, *program);
  std::vector<std::string> files;
  const std::string stem = fs::path(job.program).stem().string();
  for (size_t k = 0; k < parts.size(); ++k) {
    char name[64];
    std::snprintf(name, sizeof name, "%s_%02zu.csv", stem.c_str(), k + 1);
    files.push_back((fs::path(job.out) / parts[k].meta.joints / name).string());
    refuse_existing(files.back());
  }
  for (size_t k = 0; k < parts.size(); ++k) {
    fs::create_directories(fs::path(files[k]).parent_path());
    limiter::write_recording(files[k], parts[k]);
  }
  summary["program"] = job.program;
  summary["files"] = files;
  return summary;
}

std::string describe_import(const nlohmann::json& s) {
  const std::vector<std::string> files = s["files"];
  char line[512];
  std::snprintf(line, sizeof line, "import: %zu samples every %.0f ms of %s -> %zu recording%s", s["samples"].get<size_t>(),
                s["dt_s"].get<double>() * 1000, s["source"].get<std::string>().c_str(), files.size(),
                files.size() == 1 ? "" : "s");
  std::string text = line;
  for (const std::string& f : files) text += "\n  " + f;
  return text + "\n";
}

}  // namespace twin::closed_loop
