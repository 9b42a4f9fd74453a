// Modified-DH (Craig) forward kinematics of the KR 210 R2700 extra on its track,
// written from the DH table alone (deliberately independent of the URDF, so that
// the tests can check one against the other).
#include <cmath>

#include "twin/models/robot.hpp"

namespace twin::models {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kHalfPi = kPi / 2;

// T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i).
Eigen::Isometry3d dh(double alpha, double a, double theta, double d) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  t.translate(Eigen::Vector3d(a, 0, 0));
  t.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0, 0, d));
  return t;
}

// Carriage top above the floor (m).
constexpr double kBaseHeight = 0.52;

}  // namespace

Eigen::Isometry3d flange_pose_dh(const JointVector& q) {
  // world_T_base: the carriage at E1 along world x, the robot facing world +y.
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translate(Eigen::Vector3d(q[kE1], 0, kBaseHeight));
  t.rotate(Eigen::AngleAxisd(kHalfPi, Eigen::Vector3d::UnitZ()));
  //      alpha_{i-1}  a_{i-1}  theta_i           d_i
  t = t * dh(0,        0,       -q[0],            0.675)
        * dh(-kHalfPi, 0.350,   q[1],             0)
        * dh(0,        1.150,   q[2] - kHalfPi,   0)
        * dh(-kHalfPi, -0.041,  -q[3],            1.200)
        * dh(kHalfPi,  0,       q[4],             0)
        * dh(-kHalfPi, 0,       -q[5],            0.215);
  return t;
}

}  // namespace twin::models
