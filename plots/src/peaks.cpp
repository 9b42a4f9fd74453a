// twin peaks: peak |v|, |a|, |j| of every recording of one axis (thesis figures
// 2-20, 2-21), derived as `twin derive` does (FFD + Butterworth).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "twin/limiter/derivation.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/models/robot.hpp"
#include "twin/plots/plots.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::plots {
namespace fs = std::filesystem;
namespace {

struct PeakRow {
  std::string pose;
  double payload, v, a, j;
};

// The order the thesis lists the poses in; poses it does not know come after.
int pose_rank(const std::string& pose) {
  const std::vector<std::string>& names = sim::pose_names();
  const auto it = std::find(names.begin(), names.end(), pose);
  return static_cast<int>(it - names.begin());
}

std::vector<std::string> recordings_of(const fs::path& folder) {
  if (!fs::is_directory(folder))
    throw std::invalid_argument("--data: " + folder.string() + " is not a folder (record one with twin record-grid)");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && e.path().extension() == ".csv") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw std::invalid_argument("--data: no recordings in " + folder.string());
  return files;
}

PeakRow peak_row(const std::string& file, int axis) {
  const limiter::Recording r = limiter::read_recording(file);
  const std::vector<int> moving = sim::parse_joints(r.meta.joints);
  if (std::find(moving.begin(), moving.end(), axis) == moving.end())
    throw std::runtime_error(file + ": a recording of " + r.meta.joints + ", not " + models::axis_name(axis));
  // The extended grid's motions (other speeds, mid-range) would mix with the
  // thesis's in one line: each variant is a line of its own.
  std::string pose = r.meta.pose;
  if (r.meta.speed_percent != 100) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "_s%03.0f", r.meta.speed_percent);
    pose += buf;
  }
  if (const sim::PoseDefinition* d = sim::find_pose(axis, r.meta.pose))
    if (std::abs(r.meta.start_kuka[axis] - d->position[axis]) > 1e-6 || std::abs(r.meta.target_kuka[axis] - d->target) > 1e-6)
      pose += "_range";
  const limiter::ProfilePeaks s = limiter::profile_peaks(r, axis);
  return {pose, r.meta.payload_kg, s.max_abs_v, s.max_abs_a, s.max_abs_j};
}

std::string peaks_text(const std::string& data, int axis, const std::vector<PeakRow>& rows) {
  const std::string unit = models::is_linear(axis) ? "mm" : "deg";
  std::string label = data;
  while (label.size() > 1 && label.back() == '/') label.pop_back();
  std::string text = "# twin-peaks 1\n# axis: " + std::string(models::axis_name(axis)) + "\n# data: " +
                     fs::path(label).filename().string() + "\n# derivation: ffd, Butterworth m = 2, f0 = 20 Hz\n" +
                     "# units: " + unit + "/s, " + unit + "/s^2, " + unit + "/s^3\npose,payload_kg,max_v,max_a,max_j\n";
  char buf[256];
  for (const PeakRow& r : rows) {
    std::snprintf(buf, sizeof buf, "%s,%g,%.4f,%.4f,%.3f\n", r.pose.c_str(), r.payload, r.v, r.a, r.j);
    text += buf;
  }
  return text;
}

}  // namespace

nlohmann::json write_peaks(const PeaksRequest& o) {
  const std::vector<int> axes = sim::parse_joints(o.joint);
  if (axes.size() != 1) throw std::invalid_argument("--joint: expected one axis, got \"" + o.joint + "\"");
  const int axis = axes[0];
  std::vector<PeakRow> rows;
  for (const std::string& file : recordings_of(fs::path(o.data) / models::axis_name(axis)))
    rows.push_back(peak_row(file, axis));
  std::sort(rows.begin(), rows.end(), [](const PeakRow& x, const PeakRow& y) {
    const int rx = pose_rank(x.pose), ry = pose_rank(y.pose);
    if (rx != ry) return rx < ry;
    if (x.pose != y.pose) return x.pose < y.pose;
    return x.payload < y.payload;
  });
  if (!fs::path(o.out).parent_path().empty()) fs::create_directories(fs::path(o.out).parent_path());
  limiter::write_file_atomically(o.out, peaks_text(o.data, axis, rows));
  return {{"file", o.out}, {"axis", models::axis_name(axis)}, {"recordings", rows.size()}};
}

}  // namespace twin::plots
