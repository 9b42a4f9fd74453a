// A tool's load data as a KUKA controller takes it ($LOAD, LOAD_DATA): the mass,
// its centre of mass in the flange frame, the orientation of its principal axes
// and the principal moments of inertia about the centre of mass.
//
//   {"mass": 60, "x": 0, "y": 0, "z": 120, "a": 0, "b": 0, "c": 0,
//    "jx": 1.2, "jy": 1.2, "jz": 0.8}
//
// Units as KUKA's: kg; mm; deg (A about Z, B about Y', C about X''); kg m^2. A
// tool file (--tool FILE) has exactly these keys. The thesis's barbell is one
// generator of load data (load_data_of(barbell_payload(kg))).
#pragma once

#include <string>

#include "twin/models/robot.hpp"

namespace twin::models {

struct LoadData {
  double mass = 0;             // kg
  double x = 0, y = 0, z = 0;  // mm, the centre of mass in the flange frame
  double a = 0, b = 0, c = 0;  // deg, the principal axes: Rz(a) Ry(b) Rx(c)
  double jx = 0, jy = 0, jz = 0;  // kg m^2, about the principal axes at the centre of mass
};

// What the controller refuses, as one line naming the field ("x: 5000 is outside
// [-2000, 2000] mm"); "" when it takes it: a value outside its range (mass 0..210
// kg, the rated payload; x, y, z -2000..2000 mm; a, b, c -360..360 deg; jx, jy,
// jz 0..1000 kg m^2, what 210 kg has 2 m from its centre), moments no rigid body
// has (the triangle inequality jx <= jy + jz and its turns), or a centre of mass
// outside the rated load diagram (models/README.md, "Load diagram").
std::string check_load_data(const LoadData& load);
// The rated load diagram (models/README.md): how far the centre of mass may be
// from the wrist's centre, and from the flange's axis, for a given mass (m).
double max_wrist_distance(double mass_kg);
double max_flange_axis_distance(double mass_kg);

// Reads a tool file. Throws std::invalid_argument("<file>: <field>: ...") for
// bad JSON, a missing or unknown key, a value that is not a finite number, and
// what check_load_data refuses.
LoadData read_load_data(const std::string& path);
LoadData parse_load_data(const std::string& json_text, const std::string& label);

// The rigid body it describes, and back (principal axes by eigen-decomposition).
Payload payload_of(const LoadData& load);
LoadData load_data_of(const Payload& payload);

}  // namespace twin::models
