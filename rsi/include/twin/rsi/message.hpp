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
// The parser takes what controllers send: Type or TYPE, any element order,
// elements it does not know, whitespace and newlines, a <?xml?> prolog, an empty
// first packet. The writers are compact, six decimals, no whitespace. Units are
// KUKA's: mm and deg.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "twin/rsi/config.hpp"

namespace twin::rsi {

constexpr size_t kMaxDatagram = 4096;  // a longer datagram is refused
constexpr int kValues = 6;

// One six-value element (RIst/RSol: X Y Z A B C; AIPos/ASPos: A1..A6; EIPos/ESPos: E1..E6).
struct Values {
  std::array<double, kValues> v{};
  bool present = false;
};

struct RobotMessage {
  Values rist, rsol, aipos, aspos, eipos, espos;
  long delay = 0;
  bool has_delay = false;
  std::uint64_t ipoc = 0;
};

struct SensorMessage {
  Values ak, ek;   // axis corrections (deg), external axes (mm)
  bool stop = false;
  std::uint64_t ipoc = 0;
};

enum class ParseStatus {
  kOk = 0,
  kEmpty,      // nothing but whitespace (older RSI's first packet)
  kTooLong,    // over kMaxDatagram
  kMalformed,  // not the XML the protocol uses (truncated, unbalanced, bad number)
  kWrongRoot,  // not <Rob> (or not <Sen>), or a Sen of another SENTYPE
  kNoIpoc,     // no <IPOC>
};
const char* to_string(ParseStatus status);

ParseStatus parse_robot_message(std::string_view datagram, RobotMessage* out);
// `sentype` empty accepts any.
ParseStatus parse_sensor_message(std::string_view datagram, std::string_view sentype, SensorMessage* out);

// The field layout of a config, prepared once (load time) so that writing a
// message compares no strings.
class Layout {
 public:
  // Throws std::runtime_error naming the config file for a field it cannot write.
  explicit Layout(const RsiConfig& config);

  // Returns the length written, or 0 if `capacity` is too small (nothing usable
  // is then in the buffer). No allocation.
  size_t write_robot(const RobotMessage& m, char* buffer, size_t capacity) const;
  size_t write_sensor(const SensorMessage& m, char* buffer, size_t capacity) const;

 private:
  enum class Field : std::uint8_t { kRIst, kRSol, kAIPos, kASPos, kEIPos, kESPos, kDelay, kAK, kEK, kStop, kOther };
  static constexpr int kMaxFields = 32;
  struct Item {
    Field field;
    std::array<char, 24> name{};  // the element, for kOther (written with a 0)
    std::uint8_t mask = 0;        // which of the six values (AK/EK: from the config's tags)
  };
  std::array<Item, kMaxFields> send_{}, receive_{};
  int n_send_ = 0, n_receive_ = 0;
  std::array<char, 64> sentype_{};
};

}  // namespace twin::rsi
