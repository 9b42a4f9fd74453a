#include "twin/planner/target_stream.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

namespace twin::planner {
namespace {

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields(1);
  for (char c : line) {
    if (c == ',') fields.emplace_back();
    else if (c != ' ' && c != '\t') fields.back() += c;
  }
  return fields;
}

bool parse_number(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(*value);
}

std::string format(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

}  // namespace

void TargetStream::at(double t, JointVector* out) const {
  if (time.empty()) return;
  // The last row at or before t, and the one after it.
  const size_t next = static_cast<size_t>(std::upper_bound(time.begin(), time.end(), t) - time.begin());
  const size_t row = next == 0 ? 0 : next - 1;
  const bool between = next < time.size() && next > 0 && time[next] > time[row];
  const double share = between ? (t - time[row]) / (time[next] - time[row]) : 0;
  for (int axis : axes)
    (*out)[axis] = between ? target[row][axis] + share * (target[next][axis] - target[row][axis]) : target[row][axis];
}

JointVector TargetStream::farthest_from(const JointVector& start) const {
  JointVector far = start;
  for (int axis : axes)
    for (const JointVector& q : target)
      if (std::abs(q[axis] - start[axis]) > std::abs(far[axis] - start[axis])) far[axis] = q[axis];
  return far;
}

TargetStream parse_target_stream(const std::string& text, const std::string& source, const JointVector& lower,
                                 const JointVector& upper) {
  TargetStream s;
  s.source = source;
  size_t begin = 0;
  int line_number = 0;
  bool header = false;
  while (begin < text.size()) {
    size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(begin, end - begin);
    begin = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string where = source + " line " + std::to_string(line_number);
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const std::vector<std::string> fields = split_fields(line);
    if (!header) {
      if (fields[0] != "t")
        throw std::invalid_argument(where + ": expected the header t,<axis>,... (e.g. t,A1,A3), got \"" + line + "\"");
      if (fields.size() < 2) throw std::invalid_argument(where + ": the header names no axis after t");
      for (size_t f = 1; f < fields.size(); ++f) {
        const int axis = core::axis_index(fields[f]);
        if (axis < 0)
          throw std::invalid_argument(where + ": unknown axis \"" + fields[f] + "\" (expected A1..A6 or E1)");
        if (std::find(s.axes.begin(), s.axes.end(), axis) != s.axes.end())
          throw std::invalid_argument(where + ": axis " + fields[f] + " twice");
        s.axes.push_back(axis);
      }
      header = true;
      continue;
    }
    if (fields.size() != s.axes.size() + 1)
      throw std::invalid_argument(where + ": expected " + std::to_string(s.axes.size() + 1) + " fields, got " +
                                  std::to_string(fields.size()));
    double t = 0;
    if (!parse_number(fields[0], &t)) throw std::invalid_argument(where + ", t: expected a number, got \"" + fields[0] + "\"");
    if (s.time.empty() && t != 0) throw std::invalid_argument(where + ", t: the first row must be at t = 0, got " + fields[0]);
    if (!s.time.empty() && t < s.time.back())
      throw std::invalid_argument(where + ", t: " + fields[0] + " s is before the row above (" + format(s.time.back()) + " s)");
    JointVector q{};
    for (size_t c = 0; c < s.axes.size(); ++c) {
      const int axis = s.axes[c];
      const std::string name = core::axis_name(axis);
      double kuka = 0;
      if (!parse_number(fields[c + 1], &kuka))
        throw std::invalid_argument(where + ", " + name + ": expected a finite number, got \"" + fields[c + 1] + "\"");
      q[axis] = core::from_kuka(axis, kuka);
      const char* unit = core::is_linear(axis) ? " mm" : " deg";
      if (q[axis] < lower[axis] || q[axis] > upper[axis])
        throw std::invalid_argument(where + ", " + name + ": " + fields[c + 1] + unit + " is outside the software limits " +
                                    format(core::to_kuka(axis, lower[axis])) + " .. " +
                                    format(core::to_kuka(axis, upper[axis])) + unit);
    }
    s.time.push_back(t);
    s.target.push_back(q);
  }
  if (!header) throw std::invalid_argument(source + ": no header t,<axis>,... (the file is empty)");
  if (s.time.empty()) throw std::invalid_argument(source + ": the header is not followed by any row");
  return s;
}

}  // namespace twin::planner
