#include "twin/sim/cell.hpp"

#include "twin/core/checked_input.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <stdexcept>

namespace twin::sim {
namespace {

using nlohmann::json;

// Echoed values are cut so that a misplaced array or object keeps the message short.
constexpr std::size_t kMaxEchoChars = 40;

struct Range {
  double low, high;
  bool low_open = false;

  // Written so that NaN is outside.
  bool contains(double value) const {
    return (low_open ? value > low : value >= low) && value <= high;
  }
  std::string expectation(const char* kind = "a number") const {
    return std::string("expected ") + kind + " in " + (low_open ? "(" : "[") + echo(low) + ", " +
           echo(high) + "]";
  }
  // Whole numbers without ".0", so that bounds read "[0, 50]", not "[0.0, 50.0]".
  static std::string echo(double value) {
    if (std::isnan(value)) return "nan";
    if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
    if (value == std::round(value) && std::abs(value) < 1e15)
      return std::to_string(static_cast<long long>(value));
    return json(value).dump();
  }
};

// The header's documented ranges: the one place they are stated.
constexpr Range kScale{0.2, 5};
constexpr Range kShift{-1, 1};
constexpr Range kEffortShare{0.5, 1, true};
constexpr Range kGravityCredit{0, 1};
constexpr Range kCounterbalanceScale{0, 3};
constexpr Range kDerating{0, 0.9};
constexpr Range kFriction{0, 1e5};
constexpr Range kPayloadMassError{-210, 210};
constexpr Range kMonitorJitter{0, 0.2};
constexpr Range kLatencyCycles{0, 50};
constexpr Range kSpread{0, 0.5};

constexpr const char* kLinkChoices = "expected carriage, base_link, link_1..link_6";
constexpr const char* kAxisChoices = "expected A1..A6, E1";
constexpr const char* kFrictionMembers = "expected viscous, coulomb";

// A key in a message as JSON escapes it: a key may hold a newline ("a\nb" in the
// file), and every message is one line.
std::string one_line(const std::string& key) {
  const std::string quoted = json(key).dump(-1, ' ', false, json::error_handler_t::replace);
  return quoted.substr(1, quoted.size() - 2);
}

std::string join(const std::string& parent, const std::string& child) {
  return parent.empty() ? child : parent + "." + child;
}

std::string component(const std::string& key, int index) {
  return key + "[" + std::to_string(index) + "]";
}

bool is_link(const std::string& name) {
  const auto& links = cell_link_names();
  return std::find(links.begin(), links.end(), name) != links.end();
}

// Collects the first range problem of a Cell, as "<key>: <why>". Parsing builds a
// Cell and runs the same checks, so the ranges and their messages exist once.
class RangeCheck {
 public:
  void number(const std::string& key, double value, const Range& range,
              const char* kind = "a number") {
    if (problem_.empty() && !range.contains(value))
      problem_ = one_line(key) + ": " + range.expectation(kind) + ", got " + Range::echo(value);
  }
  void integer(const std::string& key, int value, const Range& range) {
    number(key, value, range, "an integer");
  }
  void vector(const std::string& key, const Eigen::Vector3d& value, const Range& range) {
    for (int i = 0; i < 3; ++i) number(component(key, i), value[i], range);
  }
  void link(const std::string& family, const std::string& link) {
    if (problem_.empty() && !is_link(link))
      problem_ = one_line(join(family, link)) + ": unknown link (" + kLinkChoices + ")";
  }
  const std::string& problem() const { return problem_; }

 private:
  std::string problem_;
};

std::string range_problem(const Cell& cell) {
  RangeCheck check;
  const std::pair<const char*, const std::map<std::string, double>*> scale_families[] = {
      {"link_mass_scale", &cell.link_mass_scale}, {"link_inertia_scale", &cell.link_inertia_scale}};
  for (const auto& [family, scales] : scale_families) {
    for (const auto& [link, scale] : *scales) {
      check.link(family, link);
      check.number(join(family, link), scale, kScale);
    }
  }
  for (const auto& [link, shift] : cell.link_com_shift_m) {
    check.link("link_com_shift_m", link);
    check.vector(join("link_com_shift_m", link), shift, kShift);
  }
  for (int axis = 0; axis < models::kAxes; ++axis) {
    const std::string name = models::axis_name(axis);
    check.number(join("armature_scale", name), cell.armature_scale[axis], kScale);
    check.number(join("torque_speed_derating", name), cell.torque_speed_derating[axis], kDerating);
    check.number(join("friction", name + ".viscous"), cell.friction[axis].viscous, kFriction);
    check.number(join("friction", name + ".coulomb"), cell.friction[axis].coulomb, kFriction);
  }
  check.number("effort_share", cell.effort_share, kEffortShare);
  check.number("gravity_credit", cell.gravity_credit, kGravityCredit);
  check.number("counterbalance_scale", cell.counterbalance_scale, kCounterbalanceScale);
  check.number("payload_mass_error_kg", cell.payload_mass_error_kg, kPayloadMassError);
  check.vector("payload_com_error_m", cell.payload_com_error_m, kShift);
  check.number("monitor_jitter", cell.monitor_jitter, kMonitorJitter);
  check.integer("latency_cycles", cell.latency_cycles, kLatencyCycles);
  return check.problem();
}

std::string echo(const json& value) {
  std::string text = value.dump();
  if (text.size() > kMaxEchoChars) text = text.substr(0, kMaxEchoChars) + "...";
  return text;
}

// nlohmann's messages start with "[json.exception.parse_error.101] ": its
// internals, not the user's concern.
std::string without_exception_id(const std::string& what) {
  const auto end = what.find("] ");
  return what.rfind("[json.exception.", 0) == 0 && end != std::string::npos ? what.substr(end + 2)
                                                                            : what;
}

// Parses the text while tracking the key being read, so that an error nlohmann
// raises inside a value (it refuses 1e400 as an overflow) still names the key, and
// so that a key given twice is refused (nlohmann would silently keep the last).
json parse_tracking_keys(const std::string& text, const std::string& label) {
  struct Level {
    bool is_object;
    std::string key;
    std::set<std::string> seen;
  };
  std::vector<Level> levels;
  const auto path = [&levels] {
    std::string joined;
    for (const Level& level : levels)
      if (level.is_object && !level.key.empty()) joined = join(joined, level.key);
    return joined;
  };
  const json::parser_callback_t track = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start: levels.push_back({true, {}, {}}); break;
      case json::parse_event_t::array_start: levels.push_back({false, {}, {}}); break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end: levels.pop_back(); break;
      case json::parse_event_t::key:
        levels.back().key = parsed.get<std::string>();
        if (!levels.back().seen.insert(levels.back().key).second)
          throw std::invalid_argument(label + ": " + one_line(path()) + ": duplicate key");
        break;
      case json::parse_event_t::value: break;
    }
    return true;
  };
  const auto not_json = [&label](const json::exception& e) {
    return std::invalid_argument(label + ": not JSON (" + without_exception_id(e.what()) + ")");
  };
  try {
    return json::parse(text, track);
  } catch (const json::out_of_range& e) {
    // A syntax error is found by its position; an overflowing number is well-formed
    // JSON, and its key says more.
    const std::string where = path();
    if (where.empty()) throw not_json(e);
    throw std::invalid_argument(label + ": " + one_line(where) + ": expected a finite number (" +
                                without_exception_id(e.what()) + ")");
  } catch (const json::exception& e) {
    throw not_json(e);
  }
}

// Maps the JSON onto a Cell, checking names and types; ranges are left to
// range_problem() on the result.
class CellReader {
 public:
  explicit CellReader(std::string label) : label_(std::move(label)) {}

  Cell read(const json& root) const {
    if (!root.is_object()) fail("top level", "expected an object, got " + echo(root));
    Cell cell;
    const std::map<std::string, Reader> readers = {
        {"link_mass_scale", link_numbers(cell.link_mass_scale)},
        {"link_inertia_scale", link_numbers(cell.link_inertia_scale)},
        {"link_com_shift_m",
         [&](const std::string& key, const json& value) {
           for_each_link(key, value, [&](const std::string& link, const std::string& link_key,
                                         const json& shift) {
             cell.link_com_shift_m[link] = vector3(link_key, shift);
           });
         }},
        {"armature_scale", axis_numbers(cell.armature_scale)},
        {"torque_speed_derating", axis_numbers(cell.torque_speed_derating)},
        {"friction",
         [&](const std::string& key, const json& value) {
           for_each_axis(key, value, [&](int axis, const std::string& axis_key, const json& entry) {
             cell.friction[axis] = friction(axis_key, entry);
           });
         }},
        {"effort_share", scalar(cell.effort_share)},
        {"gravity_credit", scalar(cell.gravity_credit)},
        {"counterbalance_scale", scalar(cell.counterbalance_scale)},
        {"payload_mass_error_kg", scalar(cell.payload_mass_error_kg)},
        {"payload_com_error_m",
         [&](const std::string& key, const json& value) {
           cell.payload_com_error_m = vector3(key, value);
         }},
        {"monitor_jitter", scalar(cell.monitor_jitter)},
        {"latency_cycles",
         [&](const std::string& key, const json& value) {
           cell.latency_cycles = integer(key, value, kLatencyCycles);
         }},
    };
    for (const auto& [key, value] : root.items()) {
      const auto reader = readers.find(key);
      if (reader == readers.end()) fail(key, "unknown key");
      reader->second(key, value);
    }
    return cell;
  }

 private:
  using Reader = std::function<void(const std::string&, const json&)>;

  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw std::invalid_argument(label_ + ": " + one_line(key) + ": " + why);
  }

  double number(const std::string& key, const json& value) const {
    if (!value.is_number()) fail(key, "expected a number, got " + echo(value));
    const double result = value.get<double>();
    // nlohmann refuses overflowing literals itself; kept so a parser change cannot
    // let an infinity through.
    if (!std::isfinite(result)) fail(key, "expected a finite number, got " + echo(value));
    return result;
  }

  // Range checked here as well as in range_problem(): the value must fit an int
  // before it can be stored.
  int integer(const std::string& key, const json& value, const Range& range) const {
    if (!value.is_number_integer() || !range.contains(value.get<double>()))
      fail(key, range.expectation("an integer") + ", got " + echo(value));
    return value.get<int>();
  }

  Eigen::Vector3d vector3(const std::string& key, const json& value) const {
    if (!value.is_array() || value.size() != 3)
      fail(key, "expected [x, y, z] (3 numbers), got " + echo(value));
    Eigen::Vector3d vector;
    for (int i = 0; i < 3; ++i) vector[i] = number(component(key, i), value[i]);
    return vector;
  }

  JointFriction friction(const std::string& key, const json& value) const {
    require_object(key, value, "{\"viscous\": number, \"coulomb\": number}");
    JointFriction friction;
    for (const auto& [member, number_value] : value.items()) {
      const std::string member_key = join(key, member);
      if (member == "viscous") friction.viscous = number(member_key, number_value);
      else if (member == "coulomb") friction.coulomb = number(member_key, number_value);
      else fail(member_key, std::string("unknown key (") + kFrictionMembers + ")");
    }
    return friction;
  }

  void require_object(const std::string& key, const json& value, const char* shape) const {
    if (!value.is_object()) fail(key, std::string("expected an object ") + shape + ", got " + echo(value));
  }

  template <typename Visit>
  void for_each_link(const std::string& key, const json& value, Visit visit) const {
    require_object(key, value, "keyed by link name");
    for (const auto& [link, entry] : value.items()) {
      const std::string link_key = join(key, link);
      if (!is_link(link)) fail(link_key, std::string("unknown link (") + kLinkChoices + ")");
      visit(link, link_key, entry);
    }
  }

  template <typename Visit>
  void for_each_axis(const std::string& key, const json& value, Visit visit) const {
    require_object(key, value, "keyed by axis name");
    for (const auto& [name, entry] : value.items()) {
      const std::string axis_key = join(key, name);
      const int axis = models::axis_index(name);
      if (axis < 0) fail(axis_key, std::string("unknown axis (") + kAxisChoices + ")");
      visit(axis, axis_key, entry);
    }
  }

  Reader scalar(double& field) const {
    return [this, &field](const std::string& key, const json& value) { field = number(key, value); };
  }
  Reader link_numbers(std::map<std::string, double>& field) const {
    return [this, &field](const std::string& key, const json& value) {
      for_each_link(key, value, [&](const std::string& link, const std::string& link_key,
                                    const json& entry) { field[link] = number(link_key, entry); });
    };
  }
  Reader axis_numbers(models::JointVector& field) const {
    return [this, &field](const std::string& key, const json& value) {
      for_each_axis(key, value, [&](int axis, const std::string& axis_key, const json& entry) {
        field[axis] = number(axis_key, entry);
      });
    };
  }

  std::string label_;
};

// -0 == 0, so both must give the same bytes.
json canonical(double value) { return value == 0 ? 0.0 : value; }

json canonical(const Eigen::Vector3d& vector) {
  return json::array({canonical(vector.x()), canonical(vector.y()), canonical(vector.z())});
}

template <typename Value>
Value value_or(const std::map<std::string, Value>& values, const std::string& key, Value nominal) {
  const auto found = values.find(key);
  return found == values.end() ? nominal : found->second;
}

// Objects at the top two levels get one member per line; anything deeper (a
// friction pair) and every array (a vector) stays on its member's line.
void write_pretty(std::string& out, const json& value, int depth) {
  if (!value.is_structured()) {
    out += value.dump();
    return;
  }
  constexpr int kExpandedDepth = 2;
  const bool is_object = value.is_object();
  const bool expanded = is_object && depth < kExpandedDepth;
  const std::string inner_indent(2 * (depth + 1), ' ');
  out += is_object ? "{" : "[";
  bool first = true;
  for (const auto& [key, member] : value.items()) {
    out += first ? "" : ",";
    out += expanded ? "\n" + inner_indent : (first ? "" : " ");
    if (is_object) out += json(key).dump() + ": ";
    write_pretty(out, member, depth + 1);
    first = false;
  }
  if (expanded) out += "\n" + std::string(2 * depth, ' ');
  out += is_object ? "}" : "]";
}

// Uniform in [low, high), from the top 53 bits of the generator: the standard's
// distributions differ between library implementations, and a seed must give the
// same cell everywhere. Written as low + width * u so that a zero-width range
// gives +0, never -0.
class Draw {
 public:
  explicit Draw(std::uint64_t seed) : engine_(seed) {}
  double uniform(double low, double high) {
    const double unit = static_cast<double>(engine_() >> 11) * 0x1.0p-53;
    return low + (high - low) * unit;
  }
  double around(double centre, double half_width) {
    return uniform(centre - half_width, centre + half_width);
  }
  Eigen::Vector3d vector_around_zero(double half_width) {
    Eigen::Vector3d vector;
    for (int i = 0; i < 3; ++i) vector[i] = around(0, half_width);
    return vector;
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace

bool Cell::IsValid(std::string* why) const {
  const std::string problem = range_problem(*this);
  if (!problem.empty() && why != nullptr) *why = problem;
  return problem.empty();
}

const std::vector<std::string>& cell_link_names() {
  static const std::vector<std::string> names = {"carriage", "base_link", "link_1", "link_2",
                                                 "link_3",   "link_4",    "link_5", "link_6"};
  return names;
}

Cell parse_cell(const std::string& json_text, const std::string& label) {
  const Cell cell = CellReader(label).read(parse_tracking_keys(json_text, label));
  std::string why;
  if (!cell.IsValid(&why)) throw std::invalid_argument(label + ": " + why);
  return cell;
}

Cell read_cell(const std::string& path) {
  return parse_cell(core::read_file(path, core::kMaxConfigBytes, "cell file"), path);
}

std::string write_cell(const Cell& cell) {
  json out = json::object();
  for (const std::string& link : cell_link_names()) {
    out["link_mass_scale"][link] = canonical(value_or(cell.link_mass_scale, link, 1.0));
    out["link_inertia_scale"][link] = canonical(value_or(cell.link_inertia_scale, link, 1.0));
    out["link_com_shift_m"][link] = canonical(
        value_or<Eigen::Vector3d>(cell.link_com_shift_m, link, Eigen::Vector3d::Zero()));
  }
  for (int axis = 0; axis < models::kAxes; ++axis) {
    const char* name = models::axis_name(axis);
    out["armature_scale"][name] = canonical(cell.armature_scale[axis]);
    out["torque_speed_derating"][name] = canonical(cell.torque_speed_derating[axis]);
    out["friction"][name] = {{"viscous", canonical(cell.friction[axis].viscous)},
                             {"coulomb", canonical(cell.friction[axis].coulomb)}};
  }
  out["effort_share"] = canonical(cell.effort_share);
  out["gravity_credit"] = canonical(cell.gravity_credit);
  out["counterbalance_scale"] = canonical(cell.counterbalance_scale);
  out["payload_mass_error_kg"] = canonical(cell.payload_mass_error_kg);
  out["payload_com_error_m"] = canonical(cell.payload_com_error_m);
  out["monitor_jitter"] = canonical(cell.monitor_jitter);
  out["latency_cycles"] = cell.latency_cycles;
  // nlohmann's objects are sorted maps and its doubles print as the shortest text
  // that reads back to the same double, independent of the C locale.
  std::string text;
  write_pretty(text, out, 0);
  return text + "\n";
}

std::string cell_hash(const Cell& cell) { return models::hash_text(write_cell(cell)); }

// Draw order (part of the seed's meaning, do not reorder): for each link of
// cell_link_names() in turn its mass scale, inertia scale and CoM shift x, y, z;
// then armature A1..E1, counterbalance_scale, effort_share, gravity_credit,
// derating A1..E1, payload_mass_error_kg, payload_com_error_m x, y, z.
Cell random_cell(std::uint64_t seed, double spread) {
  if (!kSpread.contains(spread))
    throw std::invalid_argument("--spread: " + kSpread.expectation() + ", got " + Range::echo(spread));
  Draw draw(seed);
  Cell cell;
  for (const std::string& link : cell_link_names()) {
    cell.link_mass_scale[link] = draw.around(1, spread);
    cell.link_inertia_scale[link] = draw.around(1, spread);
    cell.link_com_shift_m[link] = draw.vector_around_zero(0.2 * spread);
  }
  for (double& scale : cell.armature_scale) scale = draw.around(1, spread);
  cell.counterbalance_scale = draw.around(1, spread);
  cell.effort_share = draw.uniform(0.85, 0.95);
  cell.gravity_credit = draw.uniform(0, 1);
  for (double& derating : cell.torque_speed_derating) derating = draw.uniform(0, spread);
  cell.payload_mass_error_kg = draw.around(0, 30 * spread);
  cell.payload_com_error_m = draw.vector_around_zero(0.2 * spread);
  return cell;
}

}  // namespace twin::sim
