#include "twin/models/load_data.hpp"

#include <nlohmann/json.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "twin/core/checked_input.hpp"

namespace twin::models {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity = 9.81;
constexpr double kRatedMass = 210;
// The flange is d_6 = 0.215 m from the wrist's centre (the DH table).
constexpr double kWristToFlange = 0.215;
// The load diagram: the load's static moment may take this share of the wrist
// drives' torques (A5 for the distance from the wrist centre, A6 about the flange
// axis), the rest is left for accelerating it (models/README.md).
constexpr double kStaticShare = 0.6;
constexpr double kA5Torque = 1398, kA6Torque = 782;  // N m, the URDF's efforts

const char* const kKeys[] = {"mass", "x", "y", "z", "a", "b", "c", "jx", "jy", "jz"};

// The ranges of load data (load_data.hpp): the rated payload; a centre of mass
// within 2 m of the flange (the load diagram binds far closer for any real mass,
// but not for a massless tool); an angle within a turn either way; a moment
// within what 210 kg can have 2 m from its centre (840 kg m^2).
struct FieldRange {
  double lo, hi;
  const char* unit;
};
constexpr FieldRange kRanges[] = {{0, kRatedMass, "kg (the rated payload)"},
                                  {-2000, 2000, "mm"}, {-2000, 2000, "mm"}, {-2000, 2000, "mm"},
                                  {-360, 360, "deg"}, {-360, 360, "deg"}, {-360, 360, "deg"},
                                  {0, 1000, "kg m^2"}, {0, 1000, "kg m^2"}, {0, 1000, "kg m^2"}};

std::string format(const char* fmt, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

Eigen::Matrix3d rotation(const LoadData& l) {
  const double d = kPi / 180;
  return (Eigen::AngleAxisd(l.a * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(l.b * d, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(l.c * d, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

double max_wrist_distance(double mass_kg) {
  return mass_kg > 0 ? kStaticShare * kA5Torque / (mass_kg * kGravity) : INFINITY;
}
double max_flange_axis_distance(double mass_kg) {
  return mass_kg > 0 ? kStaticShare * kA6Torque / (mass_kg * kGravity) : INFINITY;
}

std::string check_load_data(const LoadData& l) {
  const double values[] = {l.mass, l.x, l.y, l.z, l.a, l.b, l.c, l.jx, l.jy, l.jz};
  for (int k = 0; k < 10; ++k)
    if (const std::string why = core::out_of_range(values[k], kRanges[k].lo, kRanges[k].hi, kRanges[k].unit); !why.empty())
      return std::string(kKeys[k]) + ": " + why;
  const double j[3] = {l.jx, l.jy, l.jz};
  const char* names[3] = {"jx", "jy", "jz"};
  for (int k = 0; k < 3; ++k)
    if (j[k] > j[(k + 1) % 3] + j[(k + 2) % 3] + 1e-9)
      return std::string(names[k]) + format(": %g kg m^2 exceeds the other two moments' sum (%g): no rigid body has it",
                                            j[k], j[(k + 1) % 3] + j[(k + 2) % 3]);
  const double wrist = std::hypot(l.x, l.y, l.z + kWristToFlange * 1000) / 1000;
  if (wrist > max_wrist_distance(l.mass))
    return format("x, y, z: the centre of mass is %.0f mm from the wrist's centre; the load diagram allows %.0f mm for "
                  "%g kg",
                  wrist * 1000, max_wrist_distance(l.mass) * 1000, l.mass);
  const double axis = std::hypot(l.x, l.y) / 1000;
  if (axis > max_flange_axis_distance(l.mass))
    return format("x, y: the centre of mass is %.0f mm off the flange's axis; the load diagram allows %.0f mm for %g kg",
                  axis * 1000, max_flange_axis_distance(l.mass) * 1000, l.mass);
  return "";
}

LoadData parse_load_data(const std::string& text, const std::string& label) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(label + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw std::invalid_argument(label + ": expected an object of load data (mass, x, y, z, ...)");
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const char* k : kKeys) known = known || key == k;
    if (!known)
      throw std::invalid_argument(label + ": " + key +
                                  ": unknown key (load data has mass, x, y, z, a, b, c, jx, jy, jz: KUKA's units)");
  }
  LoadData l;
  double* fields[] = {&l.mass, &l.x, &l.y, &l.z, &l.a, &l.b, &l.c, &l.jx, &l.jy, &l.jz};
  for (int k = 0; k < 10; ++k) {
    if (!j.contains(kKeys[k])) throw std::invalid_argument(label + ": " + kKeys[k] + ": missing");
    const nlohmann::json& v = j.at(kKeys[k]);
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw std::invalid_argument(label + ": " + kKeys[k] + ": expected a finite number, got " + v.dump());
    *fields[k] = v.get<double>();
  }
  if (const std::string why = check_load_data(l); !why.empty()) throw std::invalid_argument(label + ": " + why);
  return l;
}

LoadData read_load_data(const std::string& path) {
  return parse_load_data(core::read_file(path, core::kMaxConfigBytes, "tool file"), path);
}

Payload payload_of(const LoadData& l) {
  Payload p;
  p.mass = l.mass;
  p.com = Eigen::Vector3d(l.x, l.y, l.z) / 1000;
  const Eigen::Matrix3d r = rotation(l);
  p.inertia_com = r * Eigen::Vector3d(l.jx, l.jy, l.jz).asDiagonal() * r.transpose();
  // The thesis's load data (eq. 2-1: about the flange origin, on the flange axes).
  const Eigen::Matrix3d at_flange = p.inertia_com + p.mass * (p.com.squaredNorm() * Eigen::Matrix3d::Identity() -
                                                               p.com * p.com.transpose());
  p.thesis_inertia = at_flange.diagonal();
  return p;
}

LoadData load_data_of(const Payload& p) {
  LoadData l;
  l.mass = p.mass;
  l.x = p.com.x() * 1000, l.y = p.com.y() * 1000, l.z = p.com.z() * 1000;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(p.inertia_com);
  Eigen::Matrix3d r = eig.eigenvectors();
  if (r.determinant() < 0) r.col(2) = -r.col(2);
  // A diagonal inertia (the barbell's) keeps the flange's axes: no turn.
  if ((p.inertia_com - Eigen::Matrix3d(p.inertia_com.diagonal().asDiagonal())).norm() < 1e-12) r.setIdentity();
  const Eigen::Matrix3d principal = r.transpose() * p.inertia_com * r;
  l.jx = principal(0, 0), l.jy = principal(1, 1), l.jz = principal(2, 2);
  const Eigen::Vector3d zyx = r.eulerAngles(2, 1, 0) * 180 / kPi;
  l.a = zyx[0], l.b = zyx[1], l.c = zyx[2];
  return l;
}

}  // namespace twin::models
