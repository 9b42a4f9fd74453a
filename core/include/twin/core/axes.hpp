// The seven axes and their units, for code that must not depend on MuJoCo.
//
// Axis order everywhere in this project is KUKA's: A1..A6, then E1 (index 6).
// Inside the code every quantity is SI (rad, m, s). KUKA units (deg, and E1 in mm
// with the thesis's sign convention, -4000..0 mm) appear only at the edges: CSV
// recordings, pose tables, command-line options. See to_kuka()/from_kuka().
#pragma once

#include <array>
#include <stdexcept>
#include <string>

namespace twin::core {

constexpr int kAxes = 7;
constexpr int kE1 = 6;
using JointVector = std::array<double, kAxes>;

namespace detail {
constexpr const char* kAxisNames[kAxes] = {"A1", "A2", "A3", "A4", "A5", "A6", "E1"};
constexpr double kPi = 3.14159265358979323846;

inline void check_axis(int axis) {
  if (axis < 0 || axis >= kAxes)
    throw std::out_of_range("axis index " + std::to_string(axis) + " outside 0..6");
}
}  // namespace detail

// "A1".."A6", "E1"; axis_index() returns -1 for an unknown name. The functions
// taking an axis index throw std::out_of_range outside 0..6.
inline const char* axis_name(int axis) {
  detail::check_axis(axis);
  return detail::kAxisNames[axis];
}

inline int axis_index(const std::string& name) {
  for (int i = 0; i < kAxes; ++i)
    if (name == detail::kAxisNames[i]) return i;
  return -1;
}

inline bool is_linear(int axis) {  // only E1
  detail::check_axis(axis);
  return axis == kE1;
}

// KUKA units <-> SI. Rotary axes: deg <-> rad. E1: the thesis's -4000..0 mm is
// the carriage at 0..4 m along the track (model = kuka/1000 + 4).
inline double to_kuka(int axis, double si) {
  detail::check_axis(axis);
  if (axis == kE1) return (si - 4.0) * 1000.0;  // 0..4 m -> -4000..0 mm
  return si * 180.0 / detail::kPi;
}

inline double from_kuka(int axis, double kuka) {
  detail::check_axis(axis);
  if (axis == kE1) return kuka / 1000.0 + 4.0;  // -4000..0 mm -> 0..4 m
  return kuka * detail::kPi / 180.0;
}

// KUKA units per SI unit of a distance or its rates: 180/pi (deg per rad) or 1000 (mm per m).
inline double kuka_per_si(int axis) { return to_kuka(axis, 1.0) - to_kuka(axis, 0.0); }

}  // namespace twin::core
