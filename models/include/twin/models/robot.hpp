// The KR 210 R2700 extra on its linear track: description, units, payload, MJCF.
//
// The axes, their order and units are the core's (twin/core/axes.hpp), named here
// as twin::models::kAxes, JointVector, to_kuka(), ... as they always were.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "twin/core/folder_names.hpp"

namespace twin::models {

// Everything the controller and the Limiter need to know per axis (SI).
struct AxisData {
  double lower = 0, upper = 0;   // software limits
  double rated_velocity = 0;     // data sheet, table 2-2
  double effort = 0;             // motor/gear torque (N m) or force (N) limit
  double armature = 0;           // reflected rotor inertia (kg m^2) or mass (kg)
  double damping = 0;            // viscous joint friction, not known to the controller
  double frictionloss = 0;       // Coulomb joint friction (N m, N), not known to the controller
};

// A change to one URDF link's inertial, applied where the MJCF is made: how a
// cell's real arm differs from the URDF's estimates (sim/cell.hpp). The inertia
// about the CoM scales; the CoM moves in the link frame.
struct LinkInertialEdit {
  double mass_scale = 1;
  double inertia_scale = 1;
  Eigen::Vector3d com_shift = Eigen::Vector3d::Zero();  // m
};

// Drive parameters that are not part of a URDF. All estimates: see models/README.md.
struct DriveData {
  // Torque (force) rate limit of each drive, as the time to ramp from 0 to the full
  // effort: the Limiter's jerk limit is effort / (ramp_time * inertia).
  JointVector torque_ramp_time{};
  // Caps the Limiter never exceeds (SI); chosen to bind on A4..A6 and E1 only.
  JointVector accel_cap{};
  JointVector jerk_cap{};
  // A2's counterbalance: torque = counterbalance_torque * cos(A2) (N m), i.e. a
  // spring that carries the arm's own weight about A2 in its horizontal pose.
  double counterbalance_torque = 0;
};

// A2's counterbalance torque (N m) at the A2 angle a2 (rad): shared by the physics
// (applied to the joint) and the Limiter (subtracted from gravity). Gravity pushes
// A2 towards + (arm down) most with the arm horizontal (A2 = 0); the spring pushes
// back in proportion.
double counterbalance_torque(const DriveData& drives, double a2);

struct RobotDescription {
  std::array<AxisData, kAxes> axes;
  DriveData drives;
  std::map<std::string, LinkInertialEdit> link_edits;  // by link name; empty: the URDF as it is
  std::string urdf_text;   // as loaded (hashed into recordings' metadata)
  std::string urdf_path;   // as given to load_robot
  std::string assets_dir;  // absolute folder of the meshes
};

// Parses a URDF with urdfdom and checks it describes our 7 axes. Throws
// std::runtime_error("<file>: <what is wrong>") on any problem.
RobotDescription load_robot(const std::string& urdf_path);
// The folder with the shipped URDF, MJCF and meshes: $KR210_TWIN_MODELS if set,
// else models/ in the build tree, <prefix>/share/kr210_twin once installed.
std::string models_dir();
// The URDF shipped in models_dir().
RobotDescription load_default_robot();
std::string default_urdf_path();

// The learner's rigid-body model (the dataset's dynamics, the envelope's fits,
// the planner's learned Limiter): the user's URDF, or the shipped one for "".
// The twin's truth never takes it: it plays a cell nobody knows. Throws
// std::runtime_error("robot model <file>: <what is wrong>").
RobotDescription load_learner_robot(const std::string& urdf_path);

// Which rigid-body model a learned model was trained with: the URDF's file name
// (for messages) and the hash of its text (what decides: the same text anywhere
// is the same model).
struct RobotModelId {
  std::string file, hash;
  std::string describe() const;  // "heavy.urdf (hash 0123456789abcdef)"
  bool operator==(const RobotModelId& o) const { return hash == o.hash; }
  bool operator!=(const RobotModelId& o) const { return hash != o.hash; }
};
RobotModelId robot_model_id(const RobotDescription& robot);

// A payload rigidly attached to the flange, in the flange frame (z along the flange
// normal, y along the barbell's bar, as in the thesis's equations 2-1/2-2).
struct Payload {
  double mass = 0;                                  // kg
  Eigen::Vector3d com = Eigen::Vector3d::Zero();    // m, flange frame
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  // kg m^2 about the CoM
  // The thesis's load data (equation 2-1, about the flange origin), for metadata.
  Eigen::Vector3d thesis_inertia = Eigen::Vector3d::Zero();
  // For drawing only (make_mjcf's visual geoms): set by barbell_payload(). The
  // discs on each side are disc_width thick, centred disc_distance from the bar's
  // centre (t_w and r of equation 2-1); both 0 without discs.
  bool barbell = false;
  double disc_width = 0;
  double disc_distance = 0;
};

// The thesis's barbell tool (equations 2-1, 2-2, table 2-4). payload_kg is the
// thesis's "payload weight": 0 = no tool, otherwise the 6 kg barbell plus
// (payload_kg - 6) / 2 on each side. disc_offset_m is d_o (figure 2-17).
// Throws std::invalid_argument for payload_kg outside 0..210 or in (0, 6).
Payload barbell_payload(double payload_kg, double disc_offset_m = 0.0);

// Modified-DH forward kinematics (the facts in shared/DESIGN.md), independent of
// the URDF: flange pose in the world frame for KUKA-unit-free SI joint values.
Eigen::Isometry3d flange_pose_dh(const JointVector& q);

struct MjcfOptions {
  double timestep = 0.001;
  bool visual_meshes = true;  // false: physics only, no mesh assets
};

// The MJCF (MuJoCo 2.2) of the robot on its track with the payload attached.
// Body/joint names: joints "A1".."A6","E1", actuators the same, site "flange".
std::string make_mjcf(const RobotDescription& robot, const Payload& payload,
                      const MjcfOptions& options = {});

struct MjModelDeleter { void operator()(mjModel* m) const { mj_deleteModel(m); } };
struct MjDataDeleter { void operator()(mjData* d) const { mj_deleteData(d); } };
using ModelPtr = std::unique_ptr<mjModel, MjModelDeleter>;
using DataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// Compiles an MJCF text (through MuJoCo's virtual file system, nothing written).
// Throws std::runtime_error with MuJoCo's message on failure.
// Mesh files are read from the shipped models/assets folder; the overload takes
// another folder (RobotDescription::assets_dir) for a robot loaded from elsewhere.
ModelPtr compile_mjcf(const std::string& mjcf_text, const std::string& label = "model.xml");
ModelPtr compile_mjcf(const std::string& mjcf_text, const std::string& label,
                      const std::string& assets_dir);

// Index maps between our axis order and MuJoCo's.
struct AxisMap {
  std::array<int, kAxes> qpos{};  // qpos address of each axis
  std::array<int, kAxes> dof{};   // dof address
  std::array<int, kAxes> actuator{};
  int flange_site = -1;
  static AxisMap of(const mjModel* m);  // throws if a name is missing
};

// MuJoCo's default error handler waits for Enter on stdin; every program and test
// calls this first. A MuJoCo error (fatal by MuJoCo's contract: its handler must not
// return) prints one line "mujoco error: ..." and exits with status 3; warnings go
// to the sink (stderr by default) and are counted.
void install_mujoco_handlers();
int mujoco_warning_count();
void set_mujoco_warning_sink(void (*sink)(const char*));

// FNV-1a 64-bit of a text, as 16 hex digits (model and dataset hashes).
std::string hash_text(const std::string& text);

}  // namespace twin::models
