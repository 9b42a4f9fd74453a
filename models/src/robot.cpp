// URDF loading and validation, the shipped models folder, text hashing.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>
#include <Eigen/Eigenvalues>

#include "twin/models/robot.hpp"
#include "twin/core/checked_input.hpp"
#include "models_location.hpp"
#include "urdf_util.hpp"

namespace twin::models {

// ================================================================================
// DRIVE DATA: the one table of drive parameters that are not part of a URDF.
// All values are ESTIMATES (calibrated as models/README.md says); see
// models/README.md, "Drive data". Order: A1, A2, A3, A4, A5, A6, E1 (SI units).
// --------------------------------------------------------------------------------
namespace drive_table {
// Reflected motor + gear inertia (kg m^2; E1: kg), written to the MJCF armature.
constexpr JointVector kArmature = {520, 600, 250, 30, 25, 10, 200};
// Time for a drive to ramp its torque (force) from 0 to the full effort (s).
constexpr JointVector kTorqueRampTime = {0.15, 0.15, 0.15, 0.1, 0.1, 0.1, 0.2};
// Acceleration caps (rad/s^2; E1 m/s^2). A1..A3 are set so high they never bind.
constexpr JointVector kAccelCap = {100, 100, 100, 16, 30, 48, 3.0};
// Jerk caps (rad/s^3; E1 m/s^3).
constexpr JointVector kJerkCap = {1000, 1000, 1000, 80, 300, 470, 12};
// A2 counterbalance: torque = kCounterbalanceTorque * cos(A2) (N m).
constexpr double kCounterbalanceTorque = 3000;
}  // namespace drive_table
// ================================================================================

namespace {

std::string joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "of unknown type";
  }
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Collects urdfdom's error messages (it reports them through console_bridge and
// returns a null model) so that they can go into our exception.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    if (!text_.empty()) text_ += "; ";
    text_ += text;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

std::mutex& console_mutex() {
  static std::mutex m;
  return m;
}

// The shipped URDF's heaviest link is 363 kg, its largest moment 53 kg m^2: a
// link beyond these bounds is a typo or a unit slip (g for kg), which would
// otherwise compile into a model whose dynamics are garbage rather than fail.
constexpr double kMaxLinkMass = 1e4;      // kg
constexpr double kMaxLinkInertia = 1e4;   // kg m^2
constexpr double kMaxComOffset = 10;      // m from the link frame

// The attribute `attribute` of the first <element> inside <link name="link"> as
// written in the file, "" if not found. urdfdom reads nan or inf as 0, so a
// message quoting its value would name the wrong one; the file's own text is shown.
std::string written_value(const std::string& urdf, const std::string& link, const std::string& element,
                          const std::string& attribute) {
  const std::size_t start = urdf.find("<link name=\"" + link + "\"");
  if (start == std::string::npos) return "";
  const std::size_t end = std::min(urdf.find("</link>", start), urdf.size());
  const std::size_t tag = urdf.find("<" + element + " ", start);  // not <inertial> for <inertia>
  if (tag == std::string::npos || tag > end) return "";
  const std::size_t close = urdf.find('>', tag);
  const std::size_t at = urdf.find(" " + attribute + "=\"", tag);
  if (at == std::string::npos || at > close) return "";
  const std::size_t from = at + attribute.size() + 3;
  const std::size_t to = urdf.find('"', from);
  return to == std::string::npos || to > close ? "" : urdf.substr(from, to - from);
}

template <typename Fail>
void check_inertial(const urdf::Inertial& in, const std::string& name, const std::string& urdf, const Fail& fail) {
  const std::string link = "link " + name;
  auto got = [&](const char* element, const char* attribute, double parsed) {
    const std::string written = written_value(urdf, name, element, attribute);
    return written.empty() ? fmt(parsed) : written;
  };
  if (!(in.mass > 0 && in.mass <= kMaxLinkMass))
    throw fail(link + ": inertial mass must be in (0, " + fmt(kMaxLinkMass) + "] kg, got " +
               got("mass", "value", in.mass));
  const urdf::Vector3& c = in.origin.position;
  if (!(std::sqrt(c.x * c.x + c.y * c.y + c.z * c.z) <= kMaxComOffset))
    throw fail(link + ": inertial origin xyz must be within " + fmt(kMaxComOffset) + " m of the link frame, got " +
               fmt(c.x) + " " + fmt(c.y) + " " + fmt(c.z));
  const struct { const char* name; double value; } diagonal[] = {{"ixx", in.ixx}, {"iyy", in.iyy}, {"izz", in.izz}};
  for (const auto& d : diagonal)
    if (!(d.value > 0 && d.value <= kMaxLinkInertia))
      throw fail(link + ": inertia " + d.name + " must be in (0, " + fmt(kMaxLinkInertia) + "] kg m^2, got " +
                 got("inertia", d.name, d.value));
  const struct { const char* name; double value; } off[] = {{"ixy", in.ixy}, {"ixz", in.ixz}, {"iyz", in.iyz}};
  for (const auto& d : off)
    if (!(std::abs(d.value) <= kMaxLinkInertia))
      throw fail(link + ": inertia " + d.name + " must be within +-" + fmt(kMaxLinkInertia) + " kg m^2, got " +
                 got("inertia", d.name, d.value));
  // A rigid body's principal moments obey the triangle inequality; MuJoCo's
  // compiler would refuse it later, far from the file.
  Eigen::Matrix3d inertia;
  inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::Vector3d p = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(inertia).eigenvalues();
  const double slack = 1e-9 * p.maxCoeff();
  if (!(p.minCoeff() > 0) || p[0] + p[1] < p[2] - slack)
    throw fail(link + ": inertia is not a rigid body's (principal moments " + fmt(p[0]) + " " + fmt(p[1]) + " " +
               fmt(p[2]) + " must be positive and each at most the sum of the other two)");
}

}  // namespace

urdf::ModelInterfaceSharedPtr parse_urdf_text(const std::string& text, std::string* errors) {
  std::lock_guard<std::mutex> lock(console_mutex());
  CaptureHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    if (errors) *errors = e.what();
    return nullptr;
  }
  console_bridge::restorePreviousOutputHandler();
  if (errors) *errors = handler.text().empty() ? "urdfdom could not parse it" : handler.text();
  return model;
}

RobotDescription load_robot(const std::string& urdf_path) {
  namespace fs = std::filesystem;
  const std::string& p = urdf_path;
  auto fail = [&p](const std::string& what) -> std::runtime_error {
    return std::runtime_error(p + ": " + what);
  };

  RobotDescription robot;
  robot.urdf_text = core::read_file(p, core::kMaxConfigBytes, "URDF file");
  robot.urdf_path = p;
  if (robot.urdf_text.empty()) throw fail("file is empty");

  std::string errors;
  const urdf::ModelInterfaceSharedPtr model = parse_urdf_text(robot.urdf_text, &errors);
  if (!model) throw fail("malformed URDF: " + errors);

  // The flange and the chain leading to it.
  const urdf::LinkConstSharedPtr flange = model->getLink("flange");
  if (!flange) throw fail("link flange missing");
  std::set<std::string> chain;  // joints from the root to the flange
  for (urdf::LinkConstSharedPtr l = flange; l && l->parent_joint; l = l->getParent())
    chain.insert(l->parent_joint->name);

  for (int i = 0; i < kAxes; ++i) {
    const std::string name = axis_name(i);
    const urdf::JointConstSharedPtr j = model->getJoint(name);
    if (!j) throw fail("joint " + name + " missing");
    const int want = i == kE1 ? urdf::Joint::PRISMATIC : urdf::Joint::REVOLUTE;
    if (j->type != want)
      throw fail("joint " + name + " is " + joint_type_name(j->type) + ", expected " +
                 joint_type_name(want));
    if (!chain.count(name)) throw fail("joint " + name + " is not on the chain to link flange");
    if (!j->limits) throw fail("joint " + name + " has no <limit>");
    const urdf::JointLimits& lim = *j->limits;
    if (!(lim.lower < lim.upper))
      throw fail("joint " + name + ": limit lower " + fmt(lim.lower) + " is not below upper " +
                 fmt(lim.upper));
    if (!(lim.velocity > 0))
      throw fail("joint " + name + ": limit velocity must be > 0, got " + fmt(lim.velocity));
    if (!(lim.effort > 0))
      throw fail("joint " + name + ": limit effort must be > 0, got " + fmt(lim.effort));
    const double damping = j->dynamics ? j->dynamics->damping : 0.0;
    if (!(damping >= 0))
      throw fail("joint " + name + ": dynamics damping must be >= 0, got " + fmt(damping));
    const double n = std::sqrt(j->axis.x * j->axis.x + j->axis.y * j->axis.y +
                               j->axis.z * j->axis.z);
    if (!(n > 0.5)) throw fail("joint " + name + ": axis has zero length");

    AxisData& a = robot.axes[i];
    a.lower = lim.lower;
    a.upper = lim.upper;
    a.rated_velocity = lim.velocity;
    a.effort = lim.effort;
    a.damping = damping;
    a.armature = drive_table::kArmature[i];
  }

  // Exactly our 7 movable joints, nothing else that moves.
  int movable = 0;
  std::vector<urdf::LinkSharedPtr> links;
  model->getLinks(links);
  for (const auto& l : links) {
    if (l->parent_joint && l->parent_joint->type != urdf::Joint::FIXED) ++movable;
  }
  if (movable != kAxes)
    throw fail("expected " + std::to_string(kAxes) + " axes, got " + std::to_string(movable));

  // Links: physically valid inertials, and every mesh present.
  const fs::path dir = fs::absolute(fs::path(p)).parent_path();
  robot.assets_dir = (dir / "assets").lexically_normal().string();
  for (const auto& l : links) {
    if (l->inertial) {
      check_inertial(*l->inertial, l->name, robot.urdf_text, fail);
    } else if (l->parent_joint && l->parent_joint->type != urdf::Joint::FIXED) {
      throw fail("link " + l->name + " moves but has no <inertial>");
    }
    for (const auto& v : l->visual_array) {
      if (!v || !v->geometry || v->geometry->type != urdf::Geometry::MESH) continue;
      const auto& mesh = static_cast<const urdf::Mesh&>(*v->geometry);
      const fs::path file = fs::path(robot.assets_dir) / mesh_basename(mesh.filename);
      if (!fs::is_regular_file(file))
        throw fail("link " + l->name + ": mesh " + mesh.filename + " not found in " +
                   robot.assets_dir);
    }
  }

  robot.drives.torque_ramp_time = drive_table::kTorqueRampTime;
  robot.drives.accel_cap = drive_table::kAccelCap;
  robot.drives.jerk_cap = drive_table::kJerkCap;
  robot.drives.counterbalance_torque = drive_table::kCounterbalanceTorque;
  return robot;
}

std::string models_dir() {
  const char* chosen = std::getenv("KR210_TWIN_MODELS");
  if (chosen && *chosen) return chosen;
  return detail::builtin_models_dir();
}

std::string default_urdf_path() { return models_dir() + "/kr210_r2700_extra.urdf"; }

RobotDescription load_default_robot() { return load_robot(default_urdf_path()); }

RobotDescription load_learner_robot(const std::string& urdf_path) {
  if (urdf_path.empty()) return load_default_robot();
  try {
    return load_robot(urdf_path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("robot model ") + e.what());
  }
}

std::string RobotModelId::describe() const { return file + " (hash " + hash + ")"; }

RobotModelId robot_model_id(const RobotDescription& robot) {
  return {std::filesystem::path(robot.urdf_path).filename().string(), hash_text(robot.urdf_text)};
}

std::string mesh_basename(const std::string& filename) {
  const std::size_t slash = filename.find_last_of("/\\");
  return slash == std::string::npos ? filename : filename.substr(slash + 1);
}

std::string hash_text(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;  // FNV 64 prime
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, h);
  return buf;
}

double counterbalance_torque(const DriveData& drives, double a2) {
  return -drives.counterbalance_torque * std::cos(a2);
}

}  // namespace twin::models
