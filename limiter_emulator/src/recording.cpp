#include "twin/limiter/recording.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "twin/core/checked_input.hpp"

namespace twin::limiter {
namespace {

constexpr const char* kMagic = "# twin-recording 1";
constexpr const char* kColumns = "time_s,A1,A2,A3,A4,A5,A6,E1";
constexpr const char* kTorqueColumns = ",tau_A1,tau_A2,tau_A3,tau_A4,tau_A5,tau_A6,tau_E1";

std::string join(const double* values, int n, const char* fmt) {
  std::string out;
  char buf[64];
  for (int i = 0; i < n; ++i) {
    std::snprintf(buf, sizeof buf, fmt, values[i]);
    if (i) out += ' ';
    out += buf;
  }
  return out;
}

[[noreturn]] void fail(const std::string& path, int line, const std::string& what) {
  throw std::runtime_error(path + ":" + std::to_string(line) + ": " + what);
}

// The ranges a recording's values must lie in: physical bounds of the KR 210 R2700
// extra on its 4 m track (no rotary axis turns beyond +-350 deg, E1 runs -4000..0
// mm) with a margin for a cell's own calibration, and of what its tools can be.
// Beyond them a value is a corrupt line, not a motion: derived, it would be NaN.
constexpr double kMaxRotaryDeg = 400;
constexpr double kE1LowMm = -4100, kE1HighMm = 100;
constexpr double kMaxTimeS = 1e6;
constexpr double kMaxTorque = 1e5;  // N m or N: 8x the largest rated effort (E1's 12,000 N)

void check_range(const std::string& path, int line, const std::string& field, double v, double lo, double hi,
                 const char* unit) {
  if (const std::string why = core::out_of_range(v, lo, hi, unit); !why.empty()) fail(path, line, field + ": " + why);
}

void check_position(const std::string& path, int line, const std::string& field, int axis, double kuka) {
  if (const std::string why = position_out_of_range(axis, kuka); !why.empty()) fail(path, line, field + ": " + why);
}

void parse_numbers(const std::string& path, int line, const std::string& key, const std::string& text,
                   double* out, int n) {
  std::istringstream in(text);
  for (int i = 0; i < n; ++i)
    if (!(in >> out[i])) fail(path, line, key + ": expected " + std::to_string(n) + " numbers, got \"" + text + "\"");
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(out[i])) fail(path, line, key + ": " + core::format_value(out[i]) + " is not a finite number");
}

void check_meta(const std::string& path, int line, const RecordingMeta& m) {
  check_range(path, line, "payload_kg", m.payload_kg, 0, 210, "kg");
  check_range(path, line, "disc_offset_m", m.disc_offset_m, -1, 1, "m");
  check_range(path, line, "tool_mass_kg", m.tool_mass_kg, 0, 1000, "kg");
  for (int i = 0; i < 3; ++i) {
    check_range(path, line, "tool_com_m", m.tool_com_m[i], -10, 10, "m");
    check_range(path, line, "tool_inertia_kgm2", m.tool_inertia[i], 0, 1e4, "kg m^2");
  }
  check_range(path, line, "speed_percent", m.speed_percent, 1e-3, 100, "%");
  check_range(path, line, "dt_s", m.dt_s, 1e-4, 1, "s");
  for (double t : m.program_step_end_s) check_range(path, line, "program_step_end_s", t, 0, kMaxTimeS, "s");
  for (int i = 0; i < models::kAxes; ++i) {
    check_position(path, line, std::string("start ") + models::axis_name(i), i, m.start_kuka[i]);
    check_position(path, line, std::string("target ") + models::axis_name(i), i, m.target_kuka[i]);
  }
}

}  // namespace

void non_finite_output(const std::string& path, const std::string& field, double value) {
  throw std::runtime_error(path + ": " + field + ": " + core::format_value(value) +
                           " is not a finite number; nothing written");
}

void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
    out << text;
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw std::runtime_error(path + ": write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot rename into place (" + why + ")");
  }
}

void write_recording(const std::string& path, const Recording& r) {
  const RecordingMeta& m = r.meta;
  std::string text;
  text.reserve(64 + r.time_s.size() * 100);
  char buf[256];
  text += kMagic;
  text += '\n';
  text += "# joints: " + m.joints + "\n";
  text += "# pose: " + m.pose + "\n";
  std::snprintf(buf, sizeof buf, "# payload_kg: %.6g\n# disc_offset_m: %.6g\n# tool_mass_kg: %.6g\n",
                m.payload_kg, m.disc_offset_m, m.tool_mass_kg);
  text += buf;
  text += "# tool_com_m: " + join(m.tool_com_m.data(), 3, "%.6f") + "\n";
  text += "# tool_inertia_kgm2: " + join(m.tool_inertia.data(), 3, "%.6f") + "\n";
  if (const auto& l = m.tool_load) {
    const double v[] = {l->mass, l->x, l->y, l->z, l->a, l->b, l->c, l->jx, l->jy, l->jz};
    text += "# tool_load: " + join(v, 10, "%.9g") + "\n";
  }
  std::snprintf(buf, sizeof buf, "# speed_percent: %.6g\n", m.speed_percent);
  text += buf;
  if (m.program_steps > 0) text += "# program_steps: " + std::to_string(m.program_steps) + "\n";
  if (!m.program_step_end_s.empty())
    text += "# program_step_end_s: " + join(m.program_step_end_s.data(), static_cast<int>(m.program_step_end_s.size()), "%.3f") + "\n";
  text += "# start: " + join(m.start_kuka.data(), models::kAxes, "%.6f") + "\n";
  text += "# target: " + join(m.target_kuka.data(), models::kAxes, "%.6f") + "\n";
  text += "# seed: " + std::to_string(m.seed) + "\n";
  text += "# model_hash: " + m.model_hash + "\n";
  text += "# limiter: " + m.limiter + "\n";
  std::snprintf(buf, sizeof buf, "# dt_s: %.6g\n", m.dt_s);
  text += buf;
  const bool torques = !r.torque_nm.empty();
  if (torques && r.torque_nm.size() != r.time_s.size())
    throw std::runtime_error(path + ": " + std::to_string(r.torque_nm.size()) + " torque rows for " +
                             std::to_string(r.time_s.size()) + " samples");
  for (size_t k = 0; k < r.time_s.size(); ++k) {
    const auto field = [k](const std::string& name) { return "sample " + std::to_string(k + 1) + ": " + name; };
    check_finite_output(path, r.time_s[k], [&] { return field("time_s"); });
    for (int i = 0; i < models::kAxes; ++i) {
      check_finite_output(path, r.position_kuka[k][i], [&] { return field(models::axis_name(i)); });
      if (torques)
        check_finite_output(path, r.torque_nm[k][i], [&] { return field(std::string("tau_") + models::axis_name(i)); });
    }
  }
  text += kColumns;
  if (torques) text += kTorqueColumns;
  text += '\n';
  for (size_t k = 0; k < r.time_s.size(); ++k) {
    const auto& q = r.position_kuka[k];
    std::snprintf(buf, sizeof buf, "%.3f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", r.time_s[k], q[0], q[1], q[2], q[3],
                  q[4], q[5], q[6]);
    text += buf;
    if (torques) {
      const auto& tau = r.torque_nm[k];
      std::snprintf(buf, sizeof buf, ",%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", tau[0], tau[1], tau[2], tau[3], tau[4],
                    tau[5], tau[6]);
      text += buf;
    }
    text += '\n';
  }
  write_file_atomically(path, text);
}

namespace {

Recording read(const std::string& path, bool header_only) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
  Recording r;
  RecordingMeta& m = r.meta;
  std::string line;
  int n = 0;
  bool header_done = false, torques = false;
  // Metadata a dataset cannot do without; the rest has defaults.
  std::vector<std::string> missing = {"joints", "payload_kg", "start", "target", "dt_s"};
  while (core::read_line(in, line, path, n + 1)) {
    ++n;
    if (n == 1) {
      if (line != kMagic) fail(path, n, std::string("expected \"") + kMagic + "\"");
      continue;
    }
    if (!header_done && line.rfind("# ", 0) == 0) {
      const auto colon = line.find(": ");
      if (colon == std::string::npos) fail(path, n, "expected \"# key: value\"");
      const std::string key = line.substr(2, colon - 2), value = line.substr(colon + 2);
      double v3[3];
      missing.erase(std::remove(missing.begin(), missing.end(), key), missing.end());
      if (key == "joints") m.joints = value;
      else if (key == "pose") m.pose = value;
      else if (key == "payload_kg") parse_numbers(path, n, key, value, &m.payload_kg, 1);
      else if (key == "disc_offset_m") parse_numbers(path, n, key, value, &m.disc_offset_m, 1);
      else if (key == "tool_mass_kg") parse_numbers(path, n, key, value, &m.tool_mass_kg, 1);
      else if (key == "tool_com_m") { parse_numbers(path, n, key, value, v3, 3); m.tool_com_m = {v3[0], v3[1], v3[2]}; }
      else if (key == "tool_inertia_kgm2") { parse_numbers(path, n, key, value, v3, 3); m.tool_inertia = {v3[0], v3[1], v3[2]}; }
      else if (key == "tool_load") {
        double v[10];
        parse_numbers(path, n, key, value, v, 10);
        m.tool_load = models::LoadData{v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9]};
        if (const std::string why = models::check_load_data(*m.tool_load); !why.empty()) fail(path, n, "tool_load: " + why);
      }
      else if (key == "program_steps") {
        double steps = 0;
        parse_numbers(path, n, key, value, &steps, 1);
        if (!(steps >= 1 && steps == std::floor(steps))) fail(path, n, "program_steps: expected a count >= 1");
        m.program_steps = static_cast<int>(steps);
      }
      else if (key == "program_step_end_s") {
        std::istringstream in(value);
        m.program_step_end_s.clear();
        for (double t; in >> t;) m.program_step_end_s.push_back(t);
        if (!in.eof() || m.program_step_end_s.empty() ||
            !std::is_sorted(m.program_step_end_s.begin(), m.program_step_end_s.end()))
          fail(path, n, "program_step_end_s: expected a time per step, s, never going back");
      }
      else if (key == "speed_percent") parse_numbers(path, n, key, value, &m.speed_percent, 1);
      else if (key == "start") parse_numbers(path, n, key, value, m.start_kuka.data(), models::kAxes);
      else if (key == "target") parse_numbers(path, n, key, value, m.target_kuka.data(), models::kAxes);
      else if (key == "seed") {
        char* end = nullptr;
        m.seed = std::strtoull(value.c_str(), &end, 10);
        if (value.empty() || *end != '\0') fail(path, n, "seed: expected an unsigned integer");
      }
      else if (key == "model_hash") m.model_hash = value;
      else if (key == "limiter") m.limiter = value;
      else if (key == "dt_s") parse_numbers(path, n, key, value, &m.dt_s, 1);
      // Unknown keys are kept out of the way: newer writers may add metadata.
      continue;
    }
    if (!header_done) {
      torques = line == std::string(kColumns) + kTorqueColumns;
      if (line != kColumns && !torques)
        fail(path, n, std::string("expected the column line \"") + kColumns + "\" (or with" + kTorqueColumns + ")");
      if (!missing.empty()) fail(path, n, "missing metadata \"# " + missing.front() + ": ...\" before the column line");
      if (!(m.dt_s > 0)) fail(path, n, "dt_s: expected a positive sample time");
      check_meta(path, n, m);
      if (!m.program_step_end_s.empty() && m.program_step_end_s.size() != static_cast<size_t>(m.program_steps))
        fail(path, n, "program_step_end_s: " + std::to_string(m.program_step_end_s.size()) + " times for " +
                          std::to_string(m.program_steps) + " program_steps");
      header_done = true;
      if (header_only) return r;
      continue;
    }
    if (line.empty()) continue;
    double t;
    models::JointVector q;
    models::JointVector tau{};
    int used = 0;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf%n", &t, &q[0], &q[1], &q[2], &q[3], &q[4],
                    &q[5], &q[6], &used) != 8 ||
        (torques && std::sscanf(line.c_str() + used, ",%lf,%lf,%lf,%lf,%lf,%lf,%lf", &tau[0], &tau[1], &tau[2],
                                &tau[3], &tau[4], &tau[5], &tau[6]) != 7))
      fail(path, n, torques ? "expected 15 comma-separated numbers" : "expected 8 comma-separated numbers");
    check_range(path, n, "time_s", t, 0, kMaxTimeS, "s");
    for (int i = 0; i < models::kAxes; ++i) check_position(path, n, models::axis_name(i), i, q[i]);
    for (int i = 0; i < models::kAxes; ++i)
      check_range(path, n, std::string("tau_") + models::axis_name(i), tau[i], -kMaxTorque, kMaxTorque, "N m or N");
    if (!r.time_s.empty()) {
      const double step = t - r.time_s.back();
      // Times are written to the ms: a step off by more than that is a lost sample.
      if (std::abs(step - m.dt_s) > 0.5e-3 + 1e-9)
        fail(path, n, "time step " + std::to_string(step) + " s, expected dt_s " + std::to_string(m.dt_s) +
                          " s (a gap, or the wrong sample time)");
    }
    r.line.push_back(n);
    r.time_s.push_back(t);
    r.position_kuka.push_back(q);
    if (torques) r.torque_nm.push_back(tau);
  }
  if (!header_done) fail(path, n, "no column line: not a recording");
  if (r.time_s.size() < 4) fail(path, n, "expected at least 4 samples, got " + std::to_string(r.time_s.size()));
  return r;
}

}  // namespace

std::string position_out_of_range(int axis, double kuka) {
  return models::is_linear(axis) ? core::out_of_range(kuka, kE1LowMm, kE1HighMm, "mm")
                                 : core::out_of_range(kuka, -kMaxRotaryDeg, kMaxRotaryDeg, "deg");
}

Recording read_recording(const std::string& path) { return read(path, false); }

RecordingMeta read_recording_meta(const std::string& path) { return read(path, true).meta; }

}  // namespace twin::limiter
