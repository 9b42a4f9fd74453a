// Tests of models/: kinematics (DH vs URDF/MuJoCo), the URDF's data-sheet values,
// meshes, the barbell payload, MJCF generation and compilation, URDF validation.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>

#include "mujoco_test_env.hpp"
#include "twin/models/robot.hpp"

namespace fs = std::filesystem;
using namespace twin::models;
using twin::testing::MujocoTest;

namespace {

const double kPi = 3.14159265358979323846;
double deg(double d) { return d * kPi / 180; }

const std::string kModelsDir = TWIN_MODELS_DIR;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A fresh folder under the test temp dir.
std::string temp_dir(const std::string& name) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("twin_models_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

// q in KUKA units (deg, E1 mm) -> SI.
JointVector from_kuka_units(const JointVector& kuka) {
  JointVector q{};
  for (int i = 0; i < kAxes; ++i) q[i] = from_kuka(i, kuka[i]);
  return q;
}

const double kLinkMass = 300 + 226 + 363 + 232 + 190 + 42 + 17 + 6.6;  // carriage..link_6

// World pose of the base frame at E1 = e1 (m).
Eigen::Isometry3d world_T_base(double e1) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translate(Eigen::Vector3d(e1, 0, 0.52));
  t.rotate(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  return t;
}

struct Sim {
  ModelPtr model;
  DataPtr data;
  AxisMap map;
};

Sim make_sim(double payload_kg, bool visual = false) {
  MjcfOptions opt;
  opt.visual_meshes = visual;
  Sim s;
  s.model = compile_mjcf(make_mjcf(load_default_robot(), barbell_payload(payload_kg), opt));
  s.data.reset(mj_makeData(s.model.get()));
  s.map = AxisMap::of(s.model.get());
  return s;
}

void set_q(Sim& s, const JointVector& q) {
  for (int i = 0; i < kAxes; ++i) s.data->qpos[s.map.qpos[i]] = q[i];
}

}  // namespace

// ---------------------------------------------------------------- units, names

TEST(Units, AxisNamesAndIndices) {
  const char* names[] = {"A1", "A2", "A3", "A4", "A5", "A6", "E1"};
  for (int i = 0; i < kAxes; ++i) {
    EXPECT_STREQ(axis_name(i), names[i]);
    EXPECT_EQ(axis_index(names[i]), i);
    EXPECT_EQ(is_linear(i), i == kE1);
  }
  EXPECT_EQ(axis_index("A7"), -1);
  EXPECT_EQ(axis_index("a1"), -1);
  EXPECT_THROW(axis_name(7), std::out_of_range);
}

TEST(Units, KukaRoundTrip) {
  EXPECT_NEAR(from_kuka(0, 90), kPi / 2, 1e-15);
  EXPECT_NEAR(to_kuka(2, -kPi), -180, 1e-12);
  EXPECT_NEAR(from_kuka(kE1, -4000), 0.0, 1e-15);
  EXPECT_NEAR(from_kuka(kE1, 0), 4.0, 1e-15);
  EXPECT_NEAR(from_kuka(kE1, -1500), 2.5, 1e-15);
  EXPECT_NEAR(to_kuka(kE1, 0), -4000, 1e-12);
  EXPECT_NEAR(to_kuka(kE1, 4), 0, 1e-12);
  for (int i = 0; i < kAxes; ++i) EXPECT_NEAR(to_kuka(i, from_kuka(i, -123.25)), -123.25, 1e-9);
}

TEST(Units, HashTextIsFnv1a64) {
  EXPECT_EQ(hash_text(""), "cbf29ce484222325");
  EXPECT_EQ(hash_text("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(hash_text("foobar"), "85944171f73967e8");
}

// ---------------------------------------------------------------- DH kinematics

TEST(Kinematics, DhSanityValues) {
  const double e1 = 1.234;  // ignored by working in the base frame
  {
    JointVector q{};
    q[kE1] = e1;
    const Eigen::Isometry3d f = world_T_base(e1).inverse() * flange_pose_dh(q);
    const Eigen::Vector3d wrist = f.translation() - 0.215 * f.linear().col(2);
    EXPECT_LT((wrist - Eigen::Vector3d(2.700, 0, 0.634)).norm(), 1e-9) << wrist.transpose();
    EXPECT_LT((f.translation() - Eigen::Vector3d(2.915, 0, 0.634)).norm(), 1e-9);
    // The stretched arm points along base +x, and so does the flange normal.
    EXPECT_LT((f.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  }
  {
    JointVector q = from_kuka_units({0, -90, 90, 0, 0, 0, -4000});
    const Eigen::Isometry3d f = world_T_base(q[kE1]).inverse() * flange_pose_dh(q);
    EXPECT_LT((f.translation() - Eigen::Vector3d(1.765, 0, 1.784)).norm(), 1e-9)
        << f.translation().transpose();
  }
  {  // World frame: the robot faces world +y and rides E1 along world x.
    JointVector q{};
    q[kE1] = 2.0;
    const Eigen::Vector3d p = flange_pose_dh(q).translation();
    EXPECT_LT((p - Eigen::Vector3d(2.0, 2.915, 0.52 + 0.634)).norm(), 1e-9) << p.transpose();
  }
  {  // Positive A1 turns clockwise seen from above.
    JointVector q{};
    q[0] = deg(10);
    const Eigen::Vector3d p = (world_T_base(0).inverse() * flange_pose_dh(q)).translation();
    EXPECT_LT(p.y(), -0.1);
  }
}

class MujocoKinematics : public MujocoTest {};

TEST_F(MujocoKinematics, FlangeSiteMatchesDh) {
  Sim s = make_sim(0);
  const std::vector<JointVector> poses_kuka = {
      {0, -90, 90, 0, 0, 0, -4000},          // home, E1 at the track's start
      {35, -60, 110, 40, -50, 120, -2500},   // all 7 axes nonzero
      {-150, -130, -100, -300, 115, -330, -200},
  };
  for (const JointVector& k : poses_kuka) {
    const JointVector q = from_kuka_units(k);
    set_q(s, q);
    mj_kinematics(s.model.get(), s.data.get());
    const int id = s.map.flange_site;
    const Eigen::Vector3d p_mj(s.data->site_xpos + 3 * id);
    Eigen::Matrix3d R_mj;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_mj(r, c) = s.data->site_xmat[9 * id + 3 * r + c];
    const Eigen::Isometry3d dh = flange_pose_dh(q);
    const double angle = Eigen::AngleAxisd(R_mj.transpose() * dh.linear()).angle();
    std::printf("pose (%g %g %g %g %g %g | E1 %g mm): MuJoCo flange %.6f %.6f %.6f, DH %.6f %.6f %.6f\n",
                k[0], k[1], k[2], k[3], k[4], k[5], k[6], p_mj.x(), p_mj.y(), p_mj.z(),
                dh.translation().x(), dh.translation().y(), dh.translation().z());
    EXPECT_LT((p_mj - dh.translation()).norm(), 1e-3);
    EXPECT_LT((p_mj - dh.translation()).norm(), 1e-8);  // in fact exact up to round-off
    EXPECT_LT(angle, 1e-6);
  }
}

// ---------------------------------------------------------------- the URDF

TEST(Urdf, DataSheetLimitsVelocitiesEfforts) {
  const auto model = urdf::parseURDFFile(default_urdf_path());
  ASSERT_TRUE(model);
  const double lo[] = {-185, -140, -120, -350, -125, -350};
  const double hi[] = {185, -5, 155, 350, 125, 350};
  const double vel[] = {123, 115, 112, 179, 172, 219};
  const double eff[] = {7290, 8910, 6989, 2274, 1398, 782};
  const double damping[] = {400, 400, 250, 20, 15, 5, 800};
  for (int i = 0; i < 6; ++i) {
    const auto j = model->getJoint(axis_name(i));
    ASSERT_TRUE(j) << axis_name(i);
    EXPECT_EQ(j->type, urdf::Joint::REVOLUTE);
    ASSERT_TRUE(j->limits);
    EXPECT_NEAR(j->limits->lower, deg(lo[i]), 1e-8) << axis_name(i);
    EXPECT_NEAR(j->limits->upper, deg(hi[i]), 1e-8) << axis_name(i);
    EXPECT_NEAR(j->limits->velocity, deg(vel[i]), 1e-8) << axis_name(i);
    EXPECT_DOUBLE_EQ(j->limits->effort, eff[i]);
    ASSERT_TRUE(j->dynamics);
    EXPECT_DOUBLE_EQ(j->dynamics->damping, damping[i]);
  }
  const auto e1 = model->getJoint("E1");
  ASSERT_TRUE(e1);
  EXPECT_EQ(e1->type, urdf::Joint::PRISMATIC);
  EXPECT_DOUBLE_EQ(e1->limits->lower, 0);
  EXPECT_DOUBLE_EQ(e1->limits->upper, 4);
  EXPECT_DOUBLE_EQ(e1->limits->velocity, 1.96);
  EXPECT_DOUBLE_EQ(e1->limits->effort, 12000);
  EXPECT_DOUBLE_EQ(e1->dynamics->damping, 800);

  // Inertials: the documented masses, physically valid moments.
  const std::vector<std::pair<std::string, double>> masses = {
      {"carriage", 300}, {"base_link", 226}, {"link_1", 363}, {"link_2", 232},
      {"link_3", 190},   {"link_4", 42},     {"link_5", 17},  {"link_6", 6.6}};
  for (const auto& [name, mass] : masses) {
    const auto l = model->getLink(name);
    ASSERT_TRUE(l && l->inertial) << name;
    EXPECT_DOUBLE_EQ(l->inertial->mass, mass) << name;
    const double a = l->inertial->ixx, b = l->inertial->iyy, c = l->inertial->izz;
    EXPECT_TRUE(a + b >= c && b + c >= a && a + c >= b) << name;
  }
  ASSERT_TRUE(model->getLink("flange"));
}

TEST(Urdf, LoadDefaultRobot) {
  const RobotDescription r = load_default_robot();
  EXPECT_EQ(r.urdf_text, read_file(default_urdf_path()));
  EXPECT_TRUE(fs::path(r.assets_dir).is_absolute());
  EXPECT_TRUE(fs::is_regular_file(fs::path(r.assets_dir) / "link_2.stl"));
  EXPECT_NEAR(r.axes[1].lower, deg(-140), 1e-8);
  EXPECT_NEAR(r.axes[1].upper, deg(-5), 1e-8);
  EXPECT_NEAR(r.axes[5].rated_velocity, deg(219), 1e-8);
  EXPECT_DOUBLE_EQ(r.axes[kE1].rated_velocity, 1.96);
  // Drive data is physical: positive everywhere (its values are calibrated against
  // the thesis in tests/chapter2_findings_test.cpp, not pinned here).
  for (int i = 0; i < kAxes; ++i) {
    EXPECT_GT(r.axes[i].armature, 0) << axis_name(i);
    EXPECT_GT(r.drives.accel_cap[i], 0) << axis_name(i);
    EXPECT_GT(r.drives.jerk_cap[i], 0) << axis_name(i);
    EXPECT_GT(r.drives.torque_ramp_time[i], 0) << axis_name(i);
  }
  EXPECT_GT(r.drives.counterbalance_torque, 0);
  EXPECT_EQ(hash_text(r.urdf_text).size(), 16u);
}

// Writes a variant of the shipped URDF into a temp folder and expects load_robot to
// reject it with the file name and `what` in the message.
void expect_rejected(const std::string& case_name, const std::string& text, const std::string& what) {
  const std::string dir = temp_dir(case_name);
  fs::copy(fs::path(kModelsDir) / "assets", fs::path(dir) / "assets");
  const std::string path = dir + "/broken_" + case_name + ".urdf";
  write_file(path, text);
  try {
    load_robot(path);
    ADD_FAILURE() << case_name << ": load_robot accepted it";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << case_name << ": " << msg;
  }
}

std::string replace_once(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(Urdf, LoadRobotRejectsBadFiles) {
  const std::string good = read_file(default_urdf_path());
  expect_rejected("missing_joint", replace_once(good, "<joint name=\"A3\"", "<joint name=\"A3x\""),
                  "joint A3 missing");
  expect_rejected("bad_xml", good.substr(0, good.size() / 2), "malformed URDF");
  expect_rejected("not_xml", "this is not xml", "malformed URDF");
  expect_rejected("fixed_axis",
                  replace_once(good, "<joint name=\"A5\" type=\"revolute\"",
                               "<joint name=\"A5\" type=\"fixed\""),
                  "joint A5 is fixed, expected revolute");
  expect_rejected("extra_axis",
                  replace_once(good, "<link name=\"flange\"/>",
                               "<link name=\"flange\"/><joint name=\"tool\" type=\"continuous\">"
                               "<parent link=\"flange\"/><child link=\"tool\"/><axis xyz=\"0 0 1\"/>"
                               "</joint><link name=\"tool\"><inertial><mass value=\"1\"/>"
                               "<inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>"
                               "</inertial></link>"),
                  "expected 7 axes, got 8");
  expect_rejected("no_flange",
                  replace_once(replace_once(good, "<link name=\"flange\"/>", "<link name=\"tcp\"/>"),
                               "<child link=\"flange\"/>", "<child link=\"tcp\"/>"),
                  "link flange missing");
  expect_rejected("missing_mesh", replace_once(good, "assets/link_4.stl", "assets/nothing.stl"),
                  "mesh assets/nothing.stl not found");
  // Values a parser takes but no arm has: a unit slip, an overflow, a NaN.
  expect_rejected("huge_mass", replace_once(good, "<mass value=\"232\"/>", "<mass value=\"1e308\"/>"),
                  "link link_2: inertial mass must be in (0, 10000] kg, got 1e308");
  // urdfdom reads nan as 0: the message quotes the file, not the parser.
  expect_rejected("nan_mass", replace_once(good, "<mass value=\"232\"/>", "<mass value=\"nan\"/>"),
                  "link link_2: inertial mass must be in (0, 10000] kg, got nan");
  expect_rejected("inf_inertia", replace_once(good, "ixx=\"6.836\"", "ixx=\"inf\""),
                  "link link_2: inertia ixx must be in (0, 10000] kg m^2, got inf");
  expect_rejected("huge_inertia", replace_once(good, "ixx=\"6.836\"", "ixx=\"1e308\""),
                  "link link_2: inertia ixx must be in (0, 10000] kg m^2");
  expect_rejected("not_a_rigid_body", replace_once(good, "ixx=\"6.836\"", "ixx=\"0.5\""),
                  "link link_2: inertia is not a rigid body's");
  expect_rejected("far_com", replace_once(good, "<origin xyz=\"0.575 0 0\"", "<origin xyz=\"575 0 0\""),
                  "link link_2: inertial origin xyz must be within 10 m");
  expect_rejected("infinite_limit", replace_once(good, "upper=\"2.705260341\"", "upper=\"inf\""),
                  "upper value (inf) is not a valid float");

  const std::string missing = temp_dir("missing") + "/no_such_file.urdf";
  try {
    load_robot(missing);
    ADD_FAILURE() << "load_robot accepted a missing file";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(missing + ": cannot open file", 0), 0u) << e.what();
  }
}

// ---------------------------------------------------------------- meshes

TEST(Meshes, AssimpLoadsEveryMesh) {
  const fs::path assets = fs::path(kModelsDir) / "assets";
  int count = 0;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(assets))
    if (e.path().extension() == ".stl") files.push_back(e.path());
  ASSERT_GE(files.size(), 9u);
  for (const fs::path& f : files) {
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(f.string(), aiProcess_Triangulate);
    ASSERT_TRUE(scene) << f << ": " << importer.GetErrorString();
    unsigned faces = 0;
    for (unsigned i = 0; i < scene->mNumMeshes; ++i) faces += scene->mMeshes[i]->mNumFaces;
    EXPECT_GT(faces, 0u) << f;
    EXPECT_LT(fs::file_size(f), 30u * 1024) << f;
    ++count;
  }
  EXPECT_EQ(count, 9);
}

#ifdef TWIN_MAKE_MESHES
TEST(Meshes, ShippedMeshesAreUpToDate) {
  const std::string dir = temp_dir("meshes");
  const std::string cmd = std::string("\"") + TWIN_MAKE_MESHES + "\" \"" + dir + "\" > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (const auto& e : fs::directory_iterator(dir)) {
    const fs::path shipped = fs::path(kModelsDir) / "assets" / e.path().filename();
    EXPECT_EQ(read_file(e.path().string()), read_file(shipped.string()))
        << shipped << " is stale: rerun make_meshes into models/assets";
  }
}
#endif

// ---------------------------------------------------------------- barbell

TEST(Payload, ThesisBarbellConstants) {
  const Payload bare = barbell_payload(6);  // m_w = 0: I = (I_xbb, I_ybb, I_zbb)
  EXPECT_NEAR(bare.thesis_inertia.x(), 0.092, 0.0005) << bare.thesis_inertia.x();
  EXPECT_NEAR(bare.thesis_inertia.y(), 0.03, 0.005) << bare.thesis_inertia.y();
  EXPECT_NEAR(bare.thesis_inertia.z(), 0.073, 0.0005) << bare.thesis_inertia.z();
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f %.2f %.3f", bare.thesis_inertia.x(), bare.thesis_inertia.y(),
                bare.thesis_inertia.z());
  EXPECT_STREQ(buf, "0.092 0.03 0.073");
  EXPECT_DOUBLE_EQ(bare.mass, 6);
  EXPECT_TRUE(bare.barbell);
  EXPECT_EQ(bare.disc_width, 0);
}

TEST(Payload, MassAndZero) {
  const Payload none = barbell_payload(0);
  EXPECT_EQ(none.mass, 0);
  EXPECT_EQ(none.com, Eigen::Vector3d::Zero());
  EXPECT_EQ(none.inertia_com, Eigen::Matrix3d::Zero());
  EXPECT_EQ(none.thesis_inertia, Eigen::Vector3d::Zero());
  EXPECT_FALSE(none.barbell);
  for (double kg : {6.0, 20.0, 76.0, 176.0, 210.0}) {
    const Payload p = barbell_payload(kg);
    const double m_w = (kg - 6) / 2;
    EXPECT_NEAR(p.mass, 6 + 2 * m_w, 1e-12);
    EXPECT_NEAR(p.com.x(), 0, 1e-15);
    EXPECT_NEAR(p.com.y(), 0, 1e-15);
    EXPECT_GT(p.com.z(), 0.04);
    EXPECT_LT(p.com.z(), 0.11);
    const double t_w = m_w / (7850 * kPi * 0.14 * 0.14);
    EXPECT_NEAR(p.disc_width, t_w, 1e-12);
    if (m_w > 0) {
      EXPECT_NEAR(p.disc_distance, 0.08 + t_w / 2, 1e-12);
    }
  }
  const Payload p176 = barbell_payload(176);
  EXPECT_NEAR(p176.com.z(), (1.5 * 0.11 + 1.5 * 0.06 + 3 * 0.0075 + 170 * 0.11) / 176, 1e-12);
  // The disc offset d_o moves the discs outward (figure 2-17).
  EXPECT_NEAR(barbell_payload(20, 0.2).disc_distance, 0.28 + barbell_payload(20).disc_width / 2, 1e-12);
}

// The physical inertia (component solids, parallel-axis theorem) carried to the
// flange origin must agree with the thesis's equation 2-1.
TEST(Payload, PhysicalInertiaMatchesThesis) {
  for (double kg : {6.0, 20.0, 76.0, 126.0, 176.0, 210.0}) {
    for (double d_o : {0.0, 0.1}) {
      if (kg > 150 && d_o > 0) continue;  // the discs would not fit on the bar
      const Payload p = barbell_payload(kg, d_o);
      const Eigen::Vector3d c = p.com;
      const Eigen::Matrix3d I0 =
          p.inertia_com + p.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(I0(k, k), p.thesis_inertia[k], 0.03 * p.thesis_inertia[k])
            << kg << " kg, d_o " << d_o << ", axis " << k;
      }
      EXPECT_NEAR(I0(0, 1), 0, 1e-12);
      EXPECT_NEAR(I0(1, 2), 0, 1e-12);
      // Valid principal moments about the CoM.
      const Eigen::Vector3d d = p.inertia_com.diagonal();
      EXPECT_GE(d.x() + d.y(), d.z());
      EXPECT_GE(d.y() + d.z(), d.x());
      EXPECT_GE(d.x() + d.z(), d.y());
    }
  }
  const Payload p = barbell_payload(176);
  std::printf("barbell 176 kg: thesis I = %.4f %.4f %.4f kg m^2 (flange), com z = %.4f m\n",
              p.thesis_inertia.x(), p.thesis_inertia.y(), p.thesis_inertia.z(), p.com.z());
}

void expect_invalid(double kg, const std::string& text, double d_o = 0) {
  try {
    barbell_payload(kg, d_o);
    ADD_FAILURE() << kg << " kg accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(Payload, BadPayloadsThrow) {
  expect_invalid(-1, "payload: expected 0..210 kg, got -1");
  expect_invalid(211, "payload: expected 0..210 kg, got 211");
  expect_invalid(std::nan(""), "payload: expected 0..210 kg");
  expect_invalid(3, "the barbell alone weighs 6 kg");
  expect_invalid(5.9, "got 5.9");
  expect_invalid(20, "d_o", -0.1);
  expect_invalid(176, "past the bar's end", 0.2);
  EXPECT_NO_THROW(barbell_payload(6));
  EXPECT_NO_THROW(barbell_payload(210));
}

// ---------------------------------------------------------------- MJCF

class Mjcf : public MujocoTest {};

TEST_F(Mjcf, TotalMassIsLinksPlusPayload) {
  for (double kg : {0.0, 6.0, 176.0}) {
    Sim s = make_sim(kg, /*visual=*/kg == 176.0);
    EXPECT_NEAR(mj_getTotalmass(s.model.get()), kLinkMass + kg, 1e-9) << kg << " kg";
  }
}

TEST_F(Mjcf, JointsActuatorsAndOptions) {
  const RobotDescription r = load_default_robot();
  ModelPtr m = compile_mjcf(make_mjcf(r, barbell_payload(76)));
  const AxisMap map = AxisMap::of(m.get());
  EXPECT_EQ(m->nq, 7);
  EXPECT_EQ(m->nu, 7);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.001);
  EXPECT_EQ(m->opt.integrator, mjINT_EULER);
  EXPECT_DOUBLE_EQ(m->opt.gravity[2], -9.81);
  for (int i = 0; i < kAxes; ++i) {
    const int j = mj_name2id(m.get(), mjOBJ_JOINT, axis_name(i));
    EXPECT_EQ(m->jnt_type[j], i == kE1 ? mjJNT_SLIDE : mjJNT_HINGE);
    EXPECT_TRUE(m->jnt_limited[j]);
    EXPECT_NEAR(m->jnt_range[2 * j], r.axes[i].lower, 1e-8);
    EXPECT_NEAR(m->jnt_range[2 * j + 1], r.axes[i].upper, 1e-8);
    EXPECT_DOUBLE_EQ(m->dof_armature[map.dof[i]], r.axes[i].armature);
    EXPECT_DOUBLE_EQ(m->dof_damping[map.dof[i]], r.axes[i].damping);
    const int a = map.actuator[i];
    EXPECT_EQ(m->actuator_trnid[2 * a], j);
    EXPECT_DOUBLE_EQ(m->actuator_gear[6 * a], 1);
    EXPECT_TRUE(m->actuator_ctrllimited[a]);
    EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * a + 1], r.axes[i].effort);
  }
  for (int g = 0; g < m->ngeom; ++g) {
    EXPECT_EQ(m->geom_contype[g], 0);
    EXPECT_EQ(m->geom_conaffinity[g], 0);
  }
  EXPECT_GE(mj_name2id(m.get(), mjOBJ_BODY, "payload"), 0);
  ModelPtr bare = compile_mjcf(make_mjcf(r, barbell_payload(0)));
  EXPECT_LT(mj_name2id(bare.get(), mjOBJ_BODY, "payload"), 0);
}

TEST_F(Mjcf, DeterministicAndPhysicsOnly) {
  const RobotDescription r = load_default_robot();
  EXPECT_EQ(make_mjcf(r, barbell_payload(76)), make_mjcf(load_default_robot(), barbell_payload(76)));
  MjcfOptions opt;
  opt.visual_meshes = false;
  opt.timestep = 0.002;
  const std::string text = make_mjcf(r, barbell_payload(76), opt);
  EXPECT_EQ(text.find("<mesh"), std::string::npos);
  ModelPtr m = compile_mjcf(text);
  EXPECT_EQ(m->nmesh, 0);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.002);
  ModelPtr v = compile_mjcf(make_mjcf(r, barbell_payload(76)));
  EXPECT_EQ(v->nmesh, 9);
}

TEST_F(Mjcf, PayloadInertiaInModel) {
  const Payload p = barbell_payload(176, 0.05);
  ModelPtr m = compile_mjcf(make_mjcf(load_default_robot(), p));
  const int b = mj_name2id(m.get(), mjOBJ_BODY, "payload");
  ASSERT_GE(b, 0);
  EXPECT_NEAR(m->body_mass[b], p.mass, 1e-9);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m->body_ipos[3 * b + k], p.com[k], 1e-9);
  // Principal moments (sorted) agree.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(p.inertia_com);
  std::vector<double> want = {es.eigenvalues()[0], es.eigenvalues()[1], es.eigenvalues()[2]};
  std::vector<double> got = {m->body_inertia[3 * b], m->body_inertia[3 * b + 1], m->body_inertia[3 * b + 2]};
  std::sort(got.begin(), got.end());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], want[k], 1e-6 * want[2]);
}

TEST_F(Mjcf, CompileErrorsCarryTheLabel) {
  try {
    compile_mjcf("<mujoco><worldbody><bogus/></worldbody></mujoco>", "broken.xml");
    ADD_FAILURE() << "compiled";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("broken.xml: ", 0), 0u) << e.what();
  }
  EXPECT_THROW(AxisMap::of(compile_mjcf("<mujoco/>").get()), std::runtime_error);
}

TEST_F(Mjcf, ShippedMjcfIsUpToDate) {
  const std::string shipped = read_file(kModelsDir + "/kr210_r2700_extra.xml");
  EXPECT_EQ(shipped, make_mjcf(load_default_robot(), barbell_payload(0)))
      << "models/kr210_r2700_extra.xml is stale: rerun export_mjcf";
}

TEST_F(Mjcf, SceneLoadsFromDisk) {
  char error[1000] = "";
  mjModel* m = mj_loadXML((kModelsDir + "/scene.xml").c_str(), nullptr, error, sizeof error);
  ASSERT_TRUE(m) << error;
  EXPECT_EQ(m->nu, 7);
  EXPECT_EQ(m->nmesh, 9);
  EXPECT_GE(mj_name2id(m, mjOBJ_GEOM, "floor"), 0);
  EXPECT_GE(m->ncam, 1);
  EXPECT_GE(m->nlight, 1);
  EXPECT_NEAR(mj_getTotalmass(m), kLinkMass, 1e-9);
  EXPECT_NO_THROW(AxisMap::of(m));
  mj_deleteModel(m);
}

// Prints the joint-space inertia diagonal at home for the controller owner, and
// checks it is sane (positive, armature included, payload increases A1..A3).
TEST_F(Mjcf, JointSpaceInertiaAtHome) {
  std::vector<std::vector<double>> diag;
  for (double kg : {0.0, 176.0}) {
    Sim s = make_sim(kg);
    set_q(s, from_kuka_units({0, -90, 90, 0, 0, 0, -4000}));
    mj_forward(s.model.get(), s.data.get());
    const int nv = s.model->nv;
    std::vector<mjtNum> M(nv * nv);
    mj_fullM(s.model.get(), M.data(), s.data->qM);
    std::vector<double> d(kAxes);
    std::printf("home, payload %3.0f kg: M_ii (incl. armature) =", kg);
    for (int i = 0; i < kAxes; ++i) {
      d[i] = M[s.map.dof[i] * nv + s.map.dof[i]];
      std::printf(" %s %.2f", axis_name(i), d[i]);
    }
    std::printf("\n   gravity torque qfrc_bias =");
    for (int i = 0; i < kAxes; ++i) std::printf(" %s %.1f", axis_name(i), s.data->qfrc_bias[s.map.dof[i]]);
    std::printf("\n");
    for (int i = 0; i < kAxes; ++i) EXPECT_GT(d[i], load_default_robot().axes[i].armature);
    diag.push_back(d);
  }
  for (int i = 0; i < 3; ++i) EXPECT_GT(diag[1][i], diag[0][i] + 1);
  EXPECT_NEAR(diag[1][kE1] - diag[0][kE1], 176, 1e-6);
}
