// The thesis's barbell tool (section 2-1-4: equations 2-1, 2-2 and table 2-4).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "twin/models/robot.hpp"

namespace twin::models {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Table 2-4 (flange frame: z = flange normal, y = bar axis, origin = flange centre).
constexpr double kPlateMass = 3.0;      // m_p
constexpr double kBarMass = 1.5;        // m_b
constexpr double kCylinderMass = 1.5;   // m_c
constexpr double kBarHeight = 0.11;     // h: flange to the bar axis
constexpr double kBarRadius = 0.01;     // a_b
constexpr double kBarLength = 0.7;      // L_b
constexpr double kCylRadius = 0.025;    // a_c
constexpr double kCylLength = 0.12;     // L_c
constexpr double kPlateEdge = 0.15;     // l_p
constexpr double kPlateHeight = 0.015;  // c_p
constexpr double kBarbellMass = kPlateMass + kBarMass + kCylinderMass;  // 6 kg
// The weight discs: steel cylinders of radius 0.14 m around the bar. With this
// radius, 2 * (R^2/4) = 0.0098 and 2 * (R^2/2 + h^2) = 0.0438 (eq 2-1's constants).
constexpr double kDiscRadius = 0.14;
constexpr double kSteelDensity = 7850;  // kg/m^3
constexpr double kDiscGap = 0.08;       // bar centre to the first disc

// One uniform solid: mass, centre, principal moments about its centre (axes = frame).
struct Solid {
  double m;
  Eigen::Vector3d c;
  Eigen::Vector3d I;
};

// Cylinder of radius r and length L along axis k (0 = x, 1 = y, 2 = z).
Solid cylinder(double m, double r, double L, int k, const Eigen::Vector3d& c) {
  const double axial = m * r * r / 2, trans = m * (3 * r * r + L * L) / 12;
  Eigen::Vector3d I = Eigen::Vector3d::Constant(trans);
  I[k] = axial;
  return {m, c, I};
}

Solid box(double m, double a, double b, double c3, const Eigen::Vector3d& c) {
  return {m, c, Eigen::Vector3d(m * (b * b + c3 * c3) / 12, m * (a * a + c3 * c3) / 12,
                                m * (a * a + b * b) / 12)};
}

[[noreturn]] void bad(const char* fmt, double v) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, v);
  throw std::invalid_argument(buf);
}

}  // namespace

Payload barbell_payload(double payload_kg, double disc_offset_m) {
  if (!(payload_kg >= 0 && payload_kg <= 210)) bad("payload: expected 0..210 kg, got %g", payload_kg);
  if (payload_kg > 0 && payload_kg < kBarbellMass)
    bad("payload: expected 0 or 6..210 kg (the barbell alone weighs 6 kg), got %g", payload_kg);
  if (!(disc_offset_m >= 0)) bad("payload: disc offset d_o must be >= 0 m, got %g", disc_offset_m);
  Payload p;
  if (payload_kg == 0) return p;  // no tool

  const double h = kBarHeight;
  const double m_w = (payload_kg - kBarbellMass) / 2;  // discs on each side
  const double t_w = m_w / (kSteelDensity * kPi * kDiscRadius * kDiscRadius);
  const double r = kDiscGap + disc_offset_m + t_w / 2;
  if (m_w > 0 && r + t_w / 2 > kBarLength / 2 + 1e-12)
    bad("payload: the discs would reach past the bar's end (%g m from its centre, bar half "
        "length 0.35 m)", r + t_w / 2);

  std::vector<Solid> parts = {
      box(kPlateMass, kPlateEdge, kPlateEdge, kPlateHeight, {0, 0, kPlateHeight / 2}),
      cylinder(kCylinderMass, kCylRadius, kCylLength, 2, {0, 0, kCylLength / 2}),
      cylinder(kBarMass, kBarRadius, kBarLength, 1, {0, 0, h}),
  };
  if (m_w > 0) {
    parts.push_back(cylinder(m_w, kDiscRadius, t_w, 1, {0, r, h}));
    parts.push_back(cylinder(m_w, kDiscRadius, t_w, 1, {0, -r, h}));
  }

  p.barbell = true;
  if (m_w > 0) {
    p.disc_width = t_w;
    p.disc_distance = r;
  }
  for (const Solid& s : parts) {
    p.mass += s.m;
    p.com += s.m * s.c;
  }
  p.com /= p.mass;
  for (const Solid& s : parts) {
    const Eigen::Vector3d d = s.c - p.com;
    p.inertia_com += Eigen::Matrix3d(s.I.asDiagonal()) +
                     s.m * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }

  // Equations 2-2 (with 1/12 for the bar term: see models/README.md) and 2-1.
  const double m_b = kBarMass, m_c = kCylinderMass, m_p = kPlateMass;
  const double a_b = kBarRadius, L_b = kBarLength, a_c = kCylRadius, L_c = kCylLength;
  const double l_p = kPlateEdge, c_p = kPlateHeight;
  const double I_xbb = m_b * (3 * a_b * a_b + L_b * L_b) / 12 + m_b * h * h +
                       m_c * L_c * L_c / 3 + m_p * (c_p * c_p + l_p * l_p) / 12;
  const double I_ybb = m_b * a_b * a_b / 2 + m_b * h * h + m_c * L_c * L_c / 3 +
                       m_p * (c_p * c_p + l_p * l_p) / 12;
  const double I_zbb = m_b * (3 * a_b * a_b + L_b * L_b) / 12 + m_c * a_c * a_c / 2 +
                       m_p * (2 * l_p * l_p) / 12;
  p.thesis_inertia = {I_xbb + m_w * (0.034 + t_w * t_w / 6 + 2 * r * r),
                      I_ybb + 0.0438 * m_w,
                      I_zbb + m_w * (0.0098 + t_w * t_w / 6 + 2 * r * r)};
  return p;
}

}  // namespace twin::models
