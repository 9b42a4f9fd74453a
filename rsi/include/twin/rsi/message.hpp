// The RSI messages, both ways, on the 4 ms path: parse and write without
// allocating, return a status, never throw.
//
// Robot -> sensor, the <SEND> list in the config's order, IPOC last:
//   <Rob Type="KUKA"><RIst X=".." Y=".." Z=".." A=".." B=".." C=".."/>
//     <AIPos A1=".." ... A6=".."/><EIPos E1=".." .../><Delay D="0"/><IPOC>5490274</IPOC></Rob>
// Sensor -> robot, the <RECEIVE> list (tags "AK.A1" become <AK A1=".."/>, tags
// without a dot an element of their own), the IPOC echoed:
//   <Sen Type="ImFree"><Stop>0</Stop><AK A1="0.000000" .../><EK E1="0.000000"/><IPOC>5490274</IPOC></Sen>
//
// What a value means comes from the config (a Layout): the twin's RSI diagram
// wires a RECEIVE value by its member name, whatever its element is called:
// A1..A6 to AXISCORR, E1..E6 to AXISCORREXT, X Y Z A B C to POSCORR, and an
// element Stop (text) to the STOP object; a SEND element GearTorque (members
// A1..A6, E1..E6) from GEARTORQUE, MotorCurrent from MOTORCURRENT. Channel
// numbers (INDX) are checked but wire nothing. Everything else is the user's
// data, carried as a number.
//
// The parser takes what controllers send: Type or TYPE, any element order,
// whitespace and newlines, a <?xml?> prolog, comments, an empty first packet;
// BOOL as 0/1/TRUE/FALSE or empty (false). Elements or attributes the config
// does not declare are ignored and counted, never used; more attributes on one
// element than it declares refuse the message. The writers are compact, six
// decimals, no whitespace. Units are KUKA's: mm and deg.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "twin/rsi/config.hpp"

namespace twin::rsi {

constexpr size_t kMaxDatagram = 4096;  // a longer datagram is refused
constexpr int kValues = 6;
// Values one side of a config may carry (DEF_ values expand to several).
constexpr int kMaxWireValues = 128;
// Attributes of one element a parser looks at; more refuse the message.
constexpr int kMaxAttributes = 64;
// Number ranges the parser accepts, so that every value it takes is written back
// as read: a LONG as a 64-bit integer (larger is malformed), Delay as KRL's 32-bit
// INT. DOUBLEs: any finite number of at most 63 characters.
constexpr double kMaxLong = 9.2e18;
constexpr double kMaxDelay = 2147483647.0;

// One six-value element (RIst/RSol: X Y Z A B C; AIPos/ASPos: A1..A6; EIPos/ESPos: E1..E6).
struct Values {
  std::array<double, kValues> v{};
  bool present = false;
};

// Every declared value of one side, in the layout's order (Layout::value_tag),
// and which of them the message carried. STRING values read as 0.
struct WireData {
  std::array<double, kMaxWireValues> value{};
  std::array<bool, kMaxWireValues> present{};
};

struct RobotMessage {
  Values rist, rsol, aipos, aspos, eipos, espos;
  Values macur, mecur;  // motor currents, % of the maximum (A1..A6, E1..E6)
  Values torque, torque_ext;  // gear torques, N m (A1..A6), N (E1..E6)
  long delay = 0;
  bool has_delay = false;
  std::uint64_t ipoc = 0;
  WireData data;        // writing: the values of user channels (digital I/O, GPIO, Tech)
  int undeclared = 0;   // parsing: elements and attributes the config does not declare
};

struct SensorMessage {
  Values ak, ek, rk;  // axis corrections (deg), external axes (mm), Cartesian (mm, deg)
  bool stop = false;
  std::uint64_t ipoc = 0;
  WireData data;
  int undeclared = 0;
};

enum class ParseStatus {
  kOk = 0,
  kEmpty,      // nothing but whitespace (older RSI's first packet)
  kTooLong,    // over kMaxDatagram
  kMalformed,  // not the XML the protocol uses (truncated, unbalanced, bad number)
  kWrongRoot,  // not <Rob> (or not <Sen>), or a Sen of another SENTYPE
  kNoIpoc,     // no <IPOC>
  kTooManyValues,  // an element with more attributes than declared (or than kMaxAttributes)
};
const char* to_string(ParseStatus status);

// Lenient readers, with no config: every internal value of a <Rob>; AK, EK,
// RKorr and Stop of a <Sen>. For logs and tests; the endpoints use a Layout
// (the first call builds the readers' own, and allocates).
ParseStatus parse_robot_message(std::string_view datagram, RobotMessage* out);
// `sentype` empty accepts any.
ParseStatus parse_sensor_message(std::string_view datagram, std::string_view sentype, SensorMessage* out);

// What a value of a config means to the twin.
enum class Binding : std::uint8_t {
  kNone,  // the user's data
  kRIst, kRSol, kAIPos, kASPos, kEIPos, kESPos, kMACur, kMECur, kDelay,  // SEND: the controller's
  kGearTorque, kGearTorqueExt,  // SEND channels GearTorque.A1..A6, .E1..E6 (MotorCurrent.*: kMACur, kMECur)
  kAxisCorrection, kExternalCorrection, kCartesianCorrection, kStop,      // RECEIVE
};

// The messages of one config, prepared once (load time) so that parsing and
// writing compare no strings they need not and allocate nothing.
class Layout {
 public:
  // Throws std::runtime_error naming the config file for a value it cannot
  // carry (too many, a name too long).
  explicit Layout(const RsiConfig& config);

  // Returns the length written, or 0 if `capacity` is too small (nothing usable
  // is then in the buffer). No allocation.
  size_t write_robot(const RobotMessage& m, char* buffer, size_t capacity) const;
  size_t write_sensor(const SensorMessage& m, char* buffer, size_t capacity) const;
  ParseStatus parse_robot(std::string_view datagram, RobotMessage* out) const;
  // The config's SENTYPE must match.
  ParseStatus parse_sensor(std::string_view datagram, SensorMessage* out) const;
  // After HOLDON changed `m->data`: the corrections and Stop again from it.
  void bind_sensor(SensorMessage* m) const;

  int values(Side side) const { return side == Side::kSend ? n_send_ : n_receive_; }
  const char* value_tag(Side side, int k) const;   // "AK.A1", "DEF_RIst"...
  const char* value_name(Side side, int k) const;  // "AK A1", "RIst X", "Stop"
  Binding binding(Side side, int k) const { return (side == Side::kSend ? send_ : receive_)[k].binding; }
  int member(Side side, int k) const { return (side == Side::kSend ? send_ : receive_)[k].member_index; }
  bool holdon(int receive_value) const { return receive_[receive_value].holdon; }
  ValueType type(Side side, int k) const { return (side == Side::kSend ? send_ : receive_)[k].type; }
  // Whether RECEIVE corrects this axis (A1..A6 = 0..5, E1..E6 = 6..11).
  bool corrects_axis(int axis) const;
  bool corrects_cartesian() const;

 private:
  friend ParseStatus parse_sensor_message(std::string_view, std::string_view, SensorMessage*);
  ParseStatus parse_sensor_as(std::string_view datagram, std::string_view sentype, SensorMessage* out) const;

  using Name = std::array<char, 32>;
  struct Value {
    Name element{}, member{}, tag{};  // member empty: the element's text
    ValueType type = ValueType::kDouble;
    bool holdon = false;
    Binding binding = Binding::kNone;
    std::uint8_t member_index = 0;  // its place in the Values (A3 = 2, Y = 1)
  };
  struct Element {  // one XML element of a message: values [first, first + count)
    Name name{};
    int first = 0, count = 0;
    bool text = false;
  };
  void add(Side side, const WireValue& v, const std::string& file);
  const Element* find(const std::array<Element, kMaxWireValues>& elements, int n, std::string_view name) const;
  template <typename Message>
  ParseStatus read(std::string_view datagram, const char* root, std::string_view sentype, Side side,
                   Message* out) const;
  template <typename Fill>
  size_t write(const char* open, const char* root, std::uint64_t ipoc, Side side, Fill fill, char* buffer,
               size_t capacity) const;

  std::array<Value, kMaxWireValues> send_{}, receive_{};
  std::array<Element, kMaxWireValues> send_elements_{}, receive_elements_{};
  int n_send_ = 0, n_receive_ = 0, n_send_elements_ = 0, n_receive_elements_ = 0;
  std::array<char, 64> sentype_{};
};

// Each config tag once, in order, of the values of `side` that `pick(k)`
// selects: for reports, off the cycle path (it allocates).
template <typename Pick>
std::vector<std::string> tags_where(const Layout& layout, Side side, Pick pick) {
  std::vector<std::string> tags;
  for (int k = 0; k < layout.values(side); ++k)
    if (pick(k) && (tags.empty() || tags.back() != layout.value_tag(side, k))) tags.push_back(layout.value_tag(side, k));
  return tags;
}

// "a, b, c", for reports.
inline std::string join(const std::vector<std::string>& tags) {
  std::string s;
  for (const std::string& t : tags) s += (s.empty() ? "" : ", ") + t;
  return s;
}

}  // namespace twin::rsi
