// Load data as KUKA takes it: the barbell as one generator of it, tools that are
// not barbells, and what the controller would refuse, each naming its field.
#include <gtest/gtest.h>

#include "twin/models/load_data.hpp"

namespace twin::models {
namespace {

LoadData tool(double mass, double z_mm, double jx, double jy, double jz) {
  LoadData l;
  l.mass = mass;
  l.z = z_mm;
  l.jx = jx, l.jy = jy, l.jz = jz;
  return l;
}

std::string refusal(const std::string& json) {
  try {
    parse_load_data(json, "tool.json");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(LoadData, TheBarbellIsOneGeneratorOfLoadData) {
  for (double kg : {6.0, 76.0, 176.0}) {
    const Payload barbell = barbell_payload(kg, 0.05);
    const LoadData load = load_data_of(barbell);
    EXPECT_EQ(check_load_data(load), "") << kg;
    const Payload back = payload_of(load);
    EXPECT_NEAR(back.mass, barbell.mass, 1e-12);
    EXPECT_LT((back.com - barbell.com).norm(), 1e-12);
    EXPECT_LT((back.inertia_com - barbell.inertia_com).norm(), 1e-12) << kg;
    // Eq. 2-1's load data (about the flange) follows from the rigid body, to the
    // thesis's own rounding of the discs (its constants 0.0098 and 0.0438).
    EXPECT_LT((back.thesis_inertia - barbell.thesis_inertia).norm(), 1e-3) << back.thesis_inertia.transpose();
  }
}

TEST(LoadData, ATurnedToolKeepsItsRigidBody) {
  LoadData spindle = tool(40, 400, 0.9, 0.9, 0.05);
  spindle.x = 30, spindle.a = 30, spindle.b = -20, spindle.c = 10;
  const Payload p = payload_of(spindle);
  const Payload again = payload_of(load_data_of(p));
  EXPECT_LT((again.inertia_com - p.inertia_com).norm(), 1e-12);
  EXPECT_LT((again.com - p.com).norm(), 1e-12);
  EXPECT_NEAR(p.inertia_com.trace(), 1.85, 1e-12);  // a turn keeps the trace
}

TEST(LoadData, WhatAControllerRefusesNamesTheField) {
  EXPECT_EQ(check_load_data(tool(60, 150, 1.2, 1.2, 0.8)), "");    // a compact gripper
  EXPECT_EQ(check_load_data(tool(40, 400, 0.9, 0.9, 0.05)), "");   // a long spindle
  const double edge_mm = max_wrist_distance(150) * 1000 - 215;    // 150 kg at the load diagram's edge
  EXPECT_EQ(check_load_data(tool(150, edge_mm - 1, 6, 6, 4)), "");
  EXPECT_NE(check_load_data(tool(150, edge_mm + 1, 6, 6, 4)).find("load diagram"), std::string::npos);
  EXPECT_EQ(check_load_data(tool(211, 0, 1, 1, 1)).rfind("mass", 0), 0u);
  EXPECT_EQ(check_load_data(tool(10, 0, 1, 1, 3)).rfind("jz", 0), 0u);  // 3 > 1 + 1
  EXPECT_EQ(check_load_data(tool(10, 0, -1, 1, 1)).rfind("jx", 0), 0u);
  LoadData aside = tool(100, 0, 1, 1, 1);
  aside.y = 500;
  EXPECT_NE(check_load_data(aside).find("flange's axis"), std::string::npos) << check_load_data(aside);
  std::printf("[ measured ] the load diagram: 150 kg up to %.0f mm out on the flange axis, 210 kg up to %.0f mm\n",
              edge_mm, max_wrist_distance(210) * 1000 - 215);
}

// The load diagram allows any distance to a massless tool, so the ranges hold it.
TEST(LoadData, ValuesOutsideTheirRangesNameTheFieldAndTheValue) {
  LoadData far = tool(0, 0, 0, 0, 0);
  far.x = 1e308;
  EXPECT_EQ(check_load_data(far), "x: 1e+308 is outside [-2000, 2000] mm");
  LoadData turned = tool(60, 150, 1.2, 1.2, 0.8);
  turned.b = 400;
  EXPECT_EQ(check_load_data(turned), "b: 400 is outside [-360, 360] deg");
  EXPECT_EQ(check_load_data(tool(60, 150, 2000, 2000, 1)), "jx: 2000 is outside [0, 1000] kg m^2");
  LoadData edge = tool(0, 2000, 1000, 1000, 1000);
  edge.a = -360;
  EXPECT_EQ(check_load_data(edge), "");
}

TEST(LoadData, ToolFilesAreReadWithExactlyKukasKeys) {
  const std::string good = R"({"mass": 60, "x": 0, "y": 0, "z": 120, "a": 0, "b": 0, "c": 0, "jx": 1.2, "jy": 1.2, "jz": 0.8})";
  EXPECT_EQ(refusal(good), "");
  EXPECT_NE(refusal(R"({"mass": 60, "x": 0, "y": 0, "z": 120, "a": 0, "b": 0, "c": 0, "jx": 1.2, "jy": 1.2})").find("jz: missing"),
            std::string::npos);
  EXPECT_NE(refusal(R"({"mass_kg": 60})").find("mass_kg: unknown key"), std::string::npos);
  EXPECT_NE(refusal(R"({"mass": "60", "x": 0, "y": 0, "z": 0, "a": 0, "b": 0, "c": 0, "jx": 1, "jy": 1, "jz": 1})")
                .find("mass: expected a finite number"),
            std::string::npos);
  EXPECT_EQ(refusal("{mass: 1").rfind("tool.json: not JSON", 0), 0u);
  EXPECT_NE(refusal(R"({"mass": 300, "x": 0, "y": 0, "z": 0, "a": 0, "b": 0, "c": 0, "jx": 1, "jy": 1, "jz": 1})")
                .find("tool.json: mass"),
            std::string::npos);
}

}  // namespace
}  // namespace twin::models
