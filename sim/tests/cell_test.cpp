// Cell files: the nominal defaults, parsing, the canonical writing and its round
// trip, seeded random cells, and one-line errors that name the key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "twin/core/checked_input.hpp"
#include "twin/sim/cell.hpp"

namespace twin::sim {
namespace {

constexpr const char* kLabel = "cell.json";

// The message parse_cell refuses the text with, or "" if it accepts it.
std::string refusal(const std::string& text) {
  try {
    parse_cell(text, kLabel);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// Field by field and exact: a round trip must not move a single bit of a double.
void expect_same_cell(const Cell& expected, const Cell& actual) {
  EXPECT_EQ(expected.link_mass_scale, actual.link_mass_scale);
  EXPECT_EQ(expected.link_inertia_scale, actual.link_inertia_scale);
  EXPECT_EQ(expected.link_com_shift_m, actual.link_com_shift_m);
  EXPECT_EQ(expected.armature_scale, actual.armature_scale);
  EXPECT_EQ(expected.effort_share, actual.effort_share);
  EXPECT_EQ(expected.gravity_credit, actual.gravity_credit);
  EXPECT_EQ(expected.counterbalance_scale, actual.counterbalance_scale);
  EXPECT_EQ(expected.torque_speed_derating, actual.torque_speed_derating);
  for (int axis = 0; axis < models::kAxes; ++axis) {
    EXPECT_EQ(expected.friction[axis].viscous, actual.friction[axis].viscous) << axis;
    EXPECT_EQ(expected.friction[axis].coulomb, actual.friction[axis].coulomb) << axis;
  }
  EXPECT_EQ(expected.payload_mass_error_kg, actual.payload_mass_error_kg);
  EXPECT_EQ(expected.payload_com_error_m, actual.payload_com_error_m);
  EXPECT_EQ(expected.monitor_jitter, actual.monitor_jitter);
  EXPECT_EQ(expected.latency_cycles, actual.latency_cycles);
}

// Writing lists every link, so a link a cell leaves out comes back nominal.
Cell with_every_link(Cell cell) {
  for (const std::string& link : cell_link_names()) {
    cell.link_mass_scale.emplace(link, 1.0);
    cell.link_inertia_scale.emplace(link, 1.0);
    cell.link_com_shift_m.emplace(link, Eigen::Vector3d::Zero());
  }
  return cell;
}

TEST(Cell, EmptyObjectIsTheNominalCell) {
  const Cell cell = parse_cell("{}", kLabel);
  expect_same_cell(Cell{}, cell);
  EXPECT_TRUE(cell.link_mass_scale.empty());
  EXPECT_TRUE(cell.link_com_shift_m.empty());
  EXPECT_EQ(cell.armature_scale, (models::JointVector{1, 1, 1, 1, 1, 1, 1}));
  EXPECT_EQ(cell.effort_share, 0.9);
  EXPECT_EQ(cell.gravity_credit, 0.5);
  EXPECT_EQ(cell.counterbalance_scale, 1);
  EXPECT_EQ(cell.torque_speed_derating, models::JointVector{});
  EXPECT_EQ(cell.payload_mass_error_kg, 0);
  EXPECT_EQ(cell.payload_com_error_m, Eigen::Vector3d::Zero());
  EXPECT_EQ(cell.monitor_jitter, 0.005);
  EXPECT_EQ(cell.latency_cycles, 7);
  std::string why = "untouched";
  EXPECT_TRUE(cell.IsValid(&why));
  EXPECT_EQ(why, "untouched");
  EXPECT_TRUE(cell.IsValid(nullptr));
}

TEST(Cell, LinkNamesAreTheUrdfLinks) {
  EXPECT_EQ(cell_link_names(), (std::vector<std::string>{"carriage", "base_link", "link_1", "link_2",
                                                          "link_3", "link_4", "link_5", "link_6"}));
}

TEST(Cell, ParsesEveryKey) {
  const Cell cell = parse_cell(R"({
    "link_mass_scale": {"link_2": 1.1, "carriage": 0.8},
    "link_inertia_scale": {"link_6": 2},
    "link_com_shift_m": {"link_3": [0.01, -0.02, 0.03]},
    "armature_scale": {"A1": 1.2, "E1": 0.5},
    "effort_share": 1,
    "gravity_credit": 0,
    "counterbalance_scale": 1.25,
    "torque_speed_derating": {"A2": 0.1},
    "friction": {"A1": {"viscous": 12.5, "coulomb": 3}, "E1": {"coulomb": 40}},
    "payload_mass_error_kg": -4.5,
    "payload_com_error_m": [0, 0.05, -0.1],
    "monitor_jitter": 0.01,
    "latency_cycles": 9
  })", kLabel);
  EXPECT_EQ(cell.link_mass_scale, (std::map<std::string, double>{{"link_2", 1.1}, {"carriage", 0.8}}));
  EXPECT_EQ(cell.link_inertia_scale, (std::map<std::string, double>{{"link_6", 2}}));
  ASSERT_EQ(cell.link_com_shift_m.size(), 1u);
  EXPECT_EQ(cell.link_com_shift_m.at("link_3"), Eigen::Vector3d(0.01, -0.02, 0.03));
  EXPECT_EQ(cell.armature_scale, (models::JointVector{1.2, 1, 1, 1, 1, 1, 0.5}));
  EXPECT_EQ(cell.effort_share, 1);
  EXPECT_EQ(cell.gravity_credit, 0);
  EXPECT_EQ(cell.counterbalance_scale, 1.25);
  EXPECT_EQ(cell.torque_speed_derating, (models::JointVector{0, 0.1, 0, 0, 0, 0, 0}));
  EXPECT_EQ(cell.friction[0].viscous, 12.5);
  EXPECT_EQ(cell.friction[0].coulomb, 3);
  EXPECT_EQ(cell.friction[models::kE1].viscous, 0);  // an omitted member is nominal
  EXPECT_EQ(cell.friction[models::kE1].coulomb, 40);
  EXPECT_EQ(cell.friction[1].viscous, 0);
  EXPECT_EQ(cell.payload_mass_error_kg, -4.5);
  EXPECT_EQ(cell.payload_com_error_m, Eigen::Vector3d(0, 0.05, -0.1));
  EXPECT_EQ(cell.monitor_jitter, 0.01);
  EXPECT_EQ(cell.latency_cycles, 9);
  EXPECT_TRUE(cell.IsValid(nullptr));
}

TEST(Cell, WriteListsEveryKeySortedOnePerLine) {
  const std::string text = write_cell(Cell{});
  const std::vector<std::string> keys = {
      "\"armature_scale\"",     "\"counterbalance_scale\"",  "\"effort_share\"",
      "\"friction\"",           "\"gravity_credit\"",        "\"latency_cycles\"",
      "\"link_com_shift_m\"",   "\"link_inertia_scale\"",    "\"link_mass_scale\"",
      "\"monitor_jitter\"",     "\"payload_com_error_m\"",   "\"payload_mass_error_kg\"",
      "\"torque_speed_derating\""};
  std::size_t previous = 0;
  for (const std::string& key : keys) {
    const std::size_t at = text.find("\n  " + key + ": ");
    ASSERT_NE(at, std::string::npos) << key << " in\n" << text;
    EXPECT_GT(at, previous) << key << " is out of order";
    previous = at;
  }
  for (const std::string& link : cell_link_names())
    EXPECT_NE(text.find("\n    \"" + link + "\": [0.0, 0.0, 0.0]"), std::string::npos) << link;
  for (int axis = 0; axis < models::kAxes; ++axis) {
    const std::string name = models::axis_name(axis);
    EXPECT_NE(text.find("\n    \"" + name + "\": {\"coulomb\": 0.0, \"viscous\": 0.0}"),
              std::string::npos)
        << name;
  }
  EXPECT_NE(text.find("\n  \"latency_cycles\": 7,\n"), std::string::npos);
  EXPECT_EQ(text.back(), '\n');
}

TEST(Cell, WriteThenParseIsExact) {
  Cell awkward;
  awkward.link_mass_scale["link_4"] = 0.1 + 0.2 + 1;  // not the double nearest 1.3
  awkward.link_com_shift_m["link_5"] = Eigen::Vector3d(1.0 / 3, -std::numeric_limits<double>::denorm_min(),
                                                       std::nextafter(1.0, 0.0));
  awkward.effort_share = std::nextafter(0.5, 1.0);
  awkward.payload_mass_error_kg = -209.99999999999997;
  awkward.monitor_jitter = 0;
  awkward.latency_cycles = 0;
  std::vector<Cell> cells = {awkward};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) cells.push_back(random_cell(seed, 0.5));

  for (const Cell& cell : cells) {
    ASSERT_TRUE(cell.IsValid(nullptr));
    const std::string text = write_cell(cell);
    const Cell back = parse_cell(text, kLabel);
    EXPECT_EQ(write_cell(back), text);
    EXPECT_EQ(cell_hash(back), cell_hash(cell));
    expect_same_cell(with_every_link(cell), back);
  }
}

TEST(Cell, NegativeZeroWritesAsZero) {
  Cell positive, negative;
  positive.gravity_credit = 0.0;
  negative.gravity_credit = -0.0;
  negative.payload_com_error_m.y() = -0.0;
  EXPECT_EQ(write_cell(negative), write_cell(positive));
}

TEST(Cell, SameSeedSameBytesOtherSeedOtherBytes) {
  const std::string first = write_cell(random_cell(42, 0.15));
  EXPECT_EQ(write_cell(random_cell(42, 0.15)), first);
  EXPECT_NE(write_cell(random_cell(43, 0.15)), first);
  EXPECT_NE(write_cell(random_cell(42, 0.2)), first);
  EXPECT_EQ(cell_hash(random_cell(42, 0.15)), models::hash_text(first));
  EXPECT_NE(cell_hash(random_cell(43, 0.15)), cell_hash(random_cell(42, 0.15)));
}

TEST(Cell, RandomCellsStayInTheirRanges) {
  constexpr double kSpread = 0.15;
  const auto expect_within = [](double value, double low, double high, const std::string& what) {
    EXPECT_GE(value, low) << what;
    EXPECT_LE(value, high) << what;
  };
  const Cell nominal;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const Cell cell = random_cell(seed, kSpread);
    std::string why;
    EXPECT_TRUE(cell.IsValid(&why)) << seed << ": " << why;
    for (const std::string& link : cell_link_names()) {
      expect_within(cell.link_mass_scale.at(link), 1 - kSpread, 1 + kSpread, link);
      expect_within(cell.link_inertia_scale.at(link), 1 - kSpread, 1 + kSpread, link);
      for (int i = 0; i < 3; ++i)
        expect_within(cell.link_com_shift_m.at(link)[i], -0.2 * kSpread, 0.2 * kSpread, link);
    }
    EXPECT_EQ(cell.link_mass_scale.size(), cell_link_names().size());
    for (int axis = 0; axis < models::kAxes; ++axis) {
      expect_within(cell.armature_scale[axis], 1 - kSpread, 1 + kSpread, "armature");
      expect_within(cell.torque_speed_derating[axis], 0, kSpread, "derating");
      EXPECT_EQ(cell.friction[axis].viscous, 0);
      EXPECT_EQ(cell.friction[axis].coulomb, 0);
    }
    expect_within(cell.counterbalance_scale, 1 - kSpread, 1 + kSpread, "counterbalance");
    expect_within(cell.effort_share, 0.85, 0.95, "effort_share");
    expect_within(cell.gravity_credit, 0, 1, "gravity_credit");
    expect_within(cell.payload_mass_error_kg, -30 * kSpread, 30 * kSpread, "payload mass");
    for (int i = 0; i < 3; ++i)
      expect_within(cell.payload_com_error_m[i], -0.2 * kSpread, 0.2 * kSpread, "payload CoM");
    EXPECT_EQ(cell.monitor_jitter, nominal.monitor_jitter);
    EXPECT_EQ(cell.latency_cycles, nominal.latency_cycles);
  }
}

TEST(Cell, RandomCellsSpreadAcrossTheirRanges) {
  // Not a statistical test: only that the draws are not stuck or biased to one end.
  double lowest = 2, highest = 0, credit_low = 1, credit_high = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    const Cell cell = random_cell(seed, 0.15);
    lowest = std::min(lowest, cell.link_mass_scale.at("link_2"));
    highest = std::max(highest, cell.link_mass_scale.at("link_2"));
    credit_low = std::min(credit_low, cell.gravity_credit);
    credit_high = std::max(credit_high, cell.gravity_credit);
  }
  EXPECT_LT(lowest, 0.9);
  EXPECT_GT(highest, 1.1);
  EXPECT_LT(credit_low, 0.1);
  EXPECT_GT(credit_high, 0.9);
}

TEST(Cell, ZeroSpreadIsNominalButForTheControllerUnknowns) {
  const Cell cell = random_cell(7, 0);
  Cell expected;
  for (const std::string& link : cell_link_names()) {
    expected.link_mass_scale[link] = 1;
    expected.link_inertia_scale[link] = 1;
    expected.link_com_shift_m[link] = Eigen::Vector3d::Zero();
  }
  // Drawn whatever the spread: nobody knows these for any cell.
  expected.effort_share = cell.effort_share;
  expected.gravity_credit = cell.gravity_credit;
  expect_same_cell(expected, cell);
}

TEST(Cell, RandomCellRefusesASpreadOutsideItsRange) {
  for (double spread : {-0.01, 0.51, std::nan("")}) {
    try {
      random_cell(1, spread);
      ADD_FAILURE() << spread << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("--spread: ", 0), 0u) << e.what();
    }
  }
  EXPECT_NO_THROW(random_cell(1, 0.5));
}

TEST(Cell, RefusalsAreOneLineAndNameTheKey) {
  struct Bad {
    const char* text;
    const char* key;  // what the message must name
  };
  const std::vector<Bad> cases = {
      // Not JSON, or not a cell's shape.
      {"effort_share = 0.9", "not JSON"},
      {"{\"effort_share\": 0.9,\n", "not JSON"},
      {"{\"effort_share\": NaN}", "not JSON"},
      {"[0.9]", "top level"},
      {"\"{}\"", "top level"},
      {"{\"frobnicate\": 1}", "frobnicate: unknown key"},
      {"{\"effort_share\": 0.9, \"effort_share\": 0.95}", "effort_share: duplicate key"},
      {"{\"friction\": {\"A1\": {\"viscous\": 1, \"viscous\": 2}}}", "friction.A1.viscous: duplicate key"},
      // Unknown names.
      {"{\"link_mass_scale\": {\"link_9\": 1}}", "link_mass_scale.link_9: unknown link"},
      {"{\"link_com_shift_m\": {\"tool0\": [0, 0, 0]}}", "link_com_shift_m.tool0: unknown link"},
      {"{\"armature_scale\": {\"A7\": 1}}", "armature_scale.A7: unknown axis"},
      {"{\"friction\": {\"a1\": {}}}", "friction.a1: unknown axis"},
      {"{\"friction\": {\"A1\": {\"stiction\": 1}}}", "friction.A1.stiction: unknown key"},
      // Wrong types.
      {"{\"effort_share\": \"0.9\"}", "effort_share: expected a number"},
      {"{\"effort_share\": true}", "effort_share: expected a number"},
      {"{\"effort_share\": null}", "effort_share: expected a number"},
      {"{\"link_mass_scale\": 1.1}", "link_mass_scale: expected an object"},
      {"{\"link_inertia_scale\": {\"link_2\": [1]}}", "link_inertia_scale.link_2: expected a number"},
      {"{\"link_com_shift_m\": {\"link_3\": [0, 0]}}", "link_com_shift_m.link_3: expected [x, y, z]"},
      {"{\"link_com_shift_m\": {\"link_3\": [0, \"0\", 0]}}", "link_com_shift_m.link_3[1]: expected a number"},
      {"{\"payload_com_error_m\": 0}", "payload_com_error_m: expected [x, y, z]"},
      {"{\"torque_speed_derating\": [0.1]}", "torque_speed_derating: expected an object"},
      {"{\"friction\": {\"A1\": 3}}", "friction.A1: expected an object"},
      {"{\"friction\": {\"A1\": {\"coulomb\": \"3\"}}}", "friction.A1.coulomb: expected a number"},
      {"{\"latency_cycles\": 7.5}", "latency_cycles: expected an integer in [0, 50]"},
      // A whole number written as a float is still not an integer.
      {"{\"latency_cycles\": 7.0}", "latency_cycles: expected an integer in [0, 50]"},
      {"{\"latency_cycles\": \"7\"}", "latency_cycles: expected an integer"},
      // nlohmann refuses an overflowing literal as it parses (out_of_range 406),
      // before any value exists: the key comes from tracking the parse.
      {"{\"effort_share\": 1e400}", "effort_share: expected a finite number"},
      {"{\"friction\": {\"E1\": {\"coulomb\": -1e400}}}", "friction.E1.coulomb: expected a finite number"},
      {"{\"payload_com_error_m\": [0, 1e999, 0]}", "payload_com_error_m: expected a finite number"},
      // Out of range, every key, at or just past its bounds.
      {"{\"link_mass_scale\": {\"link_1\": 0.19}}", "link_mass_scale.link_1: expected a number in [0.2, 5]"},
      {"{\"link_inertia_scale\": {\"base_link\": 5.01}}", "link_inertia_scale.base_link: expected a number in [0.2, 5]"},
      {"{\"link_com_shift_m\": {\"link_6\": [0, 0, -1.01]}}", "link_com_shift_m.link_6[2]: expected a number in [-1, 1]"},
      {"{\"armature_scale\": {\"E1\": 0.1}}", "armature_scale.E1: expected a number in [0.2, 5]"},
      {"{\"effort_share\": 0.5}", "effort_share: expected a number in (0.5, 1]"},
      {"{\"effort_share\": 1.3}", "effort_share: expected a number in (0.5, 1], got 1.3"},
      {"{\"gravity_credit\": -0.1}", "gravity_credit: expected a number in [0, 1]"},
      {"{\"counterbalance_scale\": 3.5}", "counterbalance_scale: expected a number in [0, 3]"},
      {"{\"torque_speed_derating\": {\"A2\": 0.95}}", "torque_speed_derating.A2: expected a number in [0, 0.9]"},
      {"{\"friction\": {\"A1\": {\"viscous\": -1}}}", "friction.A1.viscous: expected a number in [0, 100000]"},
      {"{\"friction\": {\"E1\": {\"coulomb\": 2e5}}}", "friction.E1.coulomb: expected a number in [0, 100000]"},
      {"{\"payload_mass_error_kg\": 211}", "payload_mass_error_kg: expected a number in [-210, 210]"},
      {"{\"payload_com_error_m\": [-1.5, 0, 0]}", "payload_com_error_m[0]: expected a number in [-1, 1]"},
      {"{\"monitor_jitter\": 0.3}", "monitor_jitter: expected a number in [0, 0.2]"},
      {"{\"latency_cycles\": 51}", "latency_cycles: expected an integer in [0, 50]"},
      {"{\"latency_cycles\": -1}", "latency_cycles: expected an integer in [0, 50]"},
      {"{\"latency_cycles\": 99999999999999999999}", "latency_cycles: expected an integer in [0, 50]"},
      // A key may hold a newline; the message still may not.
      {"{\"bad\\nkey\": 1}", "bad\\nkey: unknown key"},
  };
  for (const Bad& bad : cases) {
    const std::string message = refusal(bad.text);
    ASSERT_FALSE(message.empty()) << bad.text << " accepted";
    EXPECT_EQ(message.rfind(std::string(kLabel) + ": ", 0), 0u) << message;
    EXPECT_NE(message.find(bad.key), std::string::npos) << bad.text << " gave: " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST(Cell, RefusalsReadAsDocumented) {
  EXPECT_EQ(refusal("{\"link_mass_scale\": {\"link_9\": 1}}"),
            "cell.json: link_mass_scale.link_9: unknown link (expected carriage, base_link, link_1..link_6)");
  EXPECT_EQ(refusal("{\"effort_share\": 1.3}"),
            "cell.json: effort_share: expected a number in (0.5, 1], got 1.3");
  EXPECT_EQ(refusal("{\"frobnicate\": 1}"), "cell.json: frobnicate: unknown key");
  const std::string not_json = refusal("{\n  \"effort_share\": 0.9x\n}");
  EXPECT_EQ(not_json.rfind("cell.json: not JSON (", 0), 0u) << not_json;
  EXPECT_NE(not_json.find("line 2"), std::string::npos) << not_json;  // the parser's position
  EXPECT_EQ(not_json.find("json.exception"), std::string::npos) << not_json;
}

TEST(Cell, IsValidChecksACellBuiltInCode) {
  const auto why_invalid = [](const Cell& cell) {
    std::string why;
    EXPECT_FALSE(cell.IsValid(&why));
    EXPECT_FALSE(cell.IsValid(nullptr));
    EXPECT_EQ(why.find('\n'), std::string::npos) << why;
    return why;
  };
  Cell cell;
  cell.effort_share = 1.3;
  // The same words as parse_cell's, which checks through IsValid.
  EXPECT_EQ(std::string(kLabel) + ": " + why_invalid(cell), refusal("{\"effort_share\": 1.3}"));

  cell = Cell{};
  cell.link_mass_scale["link_9"] = 1;
  EXPECT_EQ(why_invalid(cell).rfind("link_mass_scale.link_9: unknown link", 0), 0u);

  cell = Cell{};
  cell.link_com_shift_m["link_3"] = Eigen::Vector3d(0, std::nan(""), 0);
  EXPECT_EQ(why_invalid(cell), "link_com_shift_m.link_3[1]: expected a number in [-1, 1], got nan");

  cell = Cell{};
  cell.friction[models::kE1].coulomb = std::numeric_limits<double>::infinity();
  EXPECT_EQ(why_invalid(cell), "friction.E1.coulomb: expected a number in [0, 100000], got inf");

  cell = Cell{};
  cell.armature_scale[3] = 0;
  EXPECT_NE(why_invalid(cell).find("armature_scale.A4"), std::string::npos);

  cell = Cell{};
  cell.latency_cycles = 51;
  EXPECT_EQ(why_invalid(cell), "latency_cycles: expected an integer in [0, 50], got 51");

  cell = Cell{};
  cell.monitor_jitter = -0.001;
  EXPECT_NE(why_invalid(cell).find("monitor_jitter"), std::string::npos);
}

// A file in the test's temporary folder, named after the test, removed at the end.
class TempFile {
 public:
  TempFile()
      : path_(::testing::TempDir() + "cell_test_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".json") {}
  ~TempFile() { std::remove(path_.c_str()); }
  const std::string& write(const std::string& text) {
    std::ofstream(path_, std::ios::binary) << text;
    return path_;
  }

 private:
  std::string path_;
};

TEST(Cell, ReadsAWrittenCell) {
  TempFile file;
  const Cell cell = random_cell(5, 0.3);
  EXPECT_EQ(write_cell(read_cell(file.write(write_cell(cell)))), write_cell(cell));
}

TEST(Cell, BadContentInAFileNamesThePath) {
  TempFile file;
  const std::string& path = file.write("{\"effort_share\": 2}");
  try {
    read_cell(path);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": effort_share: ", 0), 0u) << e.what();
  }
}

TEST(Cell, RefusesAFileOverTheConfigCap) {
  TempFile file;
  // Valid JSON all the same: the size alone refuses it.
  const std::string& path = file.write("{}" + std::string(core::kMaxConfigBytes, ' '));
  try {
    read_cell(path);
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("4 MiB"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(read_cell(file.write("{}" + std::string(core::kMaxConfigBytes - 2, ' '))));
}

TEST(Cell, RefusesAFileItCannotRead) {
  for (const std::string& path : {::testing::TempDir() + "no_such_cell.json", ::testing::TempDir()}) {
    try {
      read_cell(path);
      ADD_FAILURE() << path << " accepted";
    } catch (const std::invalid_argument& e) {
      ADD_FAILURE() << "a read failure taken for bad content: " << e.what();
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
    }
  }
}

}  // namespace
}  // namespace twin::sim
