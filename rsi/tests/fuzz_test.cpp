// Seeded fuzzing of the RSI message layer. Messages of random valid configs
// round-trip; mutated datagrams (bytes edited, numbers swapped for extreme ones:
// huge, tiny, negative, NaN, inf, past a type's range) are refused with a status
// or, when accepted, written again into a datagram that parses back to the values
// as written. Built into rsi_test, and once more on its own under ASan and UBSan
// with float-cast-overflow (rsi_fuzz_sanitized, rsi/CMakeLists.txt), where any
// finding aborts the run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "config_text.hpp"
#include "twin/rsi/config.hpp"
#include "twin/rsi/message.hpp"

namespace twin::rsi {
namespace {

int fuzz_count() {
  const char* env = std::getenv("TWIN_FUZZ_COUNT");
  return env ? std::max(1, std::atoi(env)) : 200000;
}

// Numbers at the edges of what a double holds or a type accepts, and text that
// strtod reads as no finite number.
const char* const kExtremeNumbers[] = {
    "1e30",     "-1e30",    "1e57",     "-1.5e300", "1.7976931348623157e308", "-1.7976931348623157e308", "1.8e308",
    "1e309",    "4.9e-324", "-2.5e-320", "1e-7",    "-0",                     "-0.0000004",              "nan",
    "-NaN",     "inf",      "-inf",     "Infinity", "9.2e18",                 "9.3e18",                  "-9.2e18",
    "9223372036854775807",  "18446744073709551615", "18446744073709551616",   "90000000000000000000",    "2147483647",
    "2147483648", "-2147483648.4", "0x1p1023", "1e+",  ".",                   "-",                       "1e-400"};

// A number for the fuzz: an extreme one, or any 64-bit pattern read as a double
// (NaN, inf and subnormals included), printed at full precision.
std::string random_number(std::mt19937_64& rng) {
  if (rng() % 2) return kExtremeNumbers[rng() % (sizeof kExtremeNumbers / sizeof *kExtremeNumbers)];
  const std::uint64_t bits = rng();
  double v;
  std::memcpy(&v, &bits, sizeof v);
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// The first number at or after a random place (wrapping round) replaced.
std::string with_number_replaced(std::string x, std::mt19937_64& rng) {
  if (x.empty()) return x;
  const auto numeric = [](char c) { return (c >= '0' && c <= '9') || c == '.' || c == '-' || c == '+'; };
  const size_t from = rng() % x.size();
  size_t at = from;
  while (at < x.size() && !numeric(x[at])) ++at;
  if (at == x.size()) at = static_cast<size_t>(std::find_if(x.begin(), x.end(), numeric) - x.begin());
  if (at == x.size()) return x;
  size_t end = at;
  while (end < x.size() && (numeric(x[end]) || x[end] == 'e' || x[end] == 'E')) ++end;
  return x.replace(at, end - at, random_number(rng));
}

// What a value read as `type` is once written and read back: a DOUBLE to six
// decimals below 1e15 (plus the parse's own rounding) and exact above, a LONG
// rounded, a BOOL 0 or 1, a STRING 0.
::testing::AssertionResult reads_back_as_written(double read, double back, ValueType type) {
  double want = read, tolerance = 0;
  switch (type) {
    case ValueType::kString: want = 0; break;
    case ValueType::kBool: want = read != 0 ? 1 : 0; break;
    case ValueType::kLong: want = std::round(read); break;
    case ValueType::kDouble:
      if (std::abs(read) < 1e15) tolerance = 5e-7 + std::abs(read) * 1e-15;
      break;
  }
  if (std::abs(back - want) <= tolerance) return ::testing::AssertionSuccess();
  char what[160];
  std::snprintf(what, sizeof what, "read %.17g as %s, back %.17g (want %.17g)", read, to_string(type), back, want);
  return ::testing::AssertionFailure() << what;
}

// Delay is a count whatever its config type says.
ValueType written_type(const Layout& layout, Side side, int k) {
  const ValueType type = layout.type(side, k);
  return layout.binding(side, k) == Binding::kDelay && type == ValueType::kDouble ? ValueType::kLong : type;
}

// Two values wired to one correction (AK.A1 and AKorr.A1) share one slot: the
// message holds the last one read and writes it for both.
bool shares_its_wiring(const Layout& layout, Side side, int k) {
  const Binding b = layout.binding(side, k);
  if (b == Binding::kNone) return false;
  for (int j = 0; j < layout.values(side); ++j)
    if (j != k && layout.binding(side, j) == b && std::strcmp(layout.value_name(side, j), layout.value_name(side, k)) == 0)
      return true;
  return false;
}

// A message the layout accepted, written again: it parses, to the values as
// written, and writing what was read back gives the same text.
template <typename Message>
void expect_rewrite_reads_back(const Layout& layout, Side side, const Message& m, const std::string& from) {
  const auto write = [&](const Message& x, char* buf) {
    if constexpr (std::is_same_v<Message, RobotMessage>) return layout.write_robot(x, buf, kMaxDatagram);
    else return layout.write_sensor(x, buf, kMaxDatagram);
  };
  const auto parse = [&](const std::string& text, Message* x) {
    if constexpr (std::is_same_v<Message, RobotMessage>) return layout.parse_robot(text, x);
    else return layout.parse_sensor(text, x);
  };
  char buf[kMaxDatagram];
  const std::string text(buf, write(m, buf));
  Message back;
  ASSERT_EQ(parse(text, &back), ParseStatus::kOk) << from << "\nwritten as " << text;
  EXPECT_EQ(back.ipoc, m.ipoc);
  EXPECT_EQ(back.undeclared, 0) << text;
  bool shared = false;
  for (int k = 0; k < layout.values(side); ++k)
    if (shares_its_wiring(layout, side, k)) {
      shared = true;
    } else {
      EXPECT_TRUE(reads_back_as_written(m.data.value[k], back.data.value[k], written_type(layout, side, k)))
          << layout.value_tag(side, k) << " in " << from << "\nwritten as " << text;
    }
  if (!shared) {
    EXPECT_EQ(std::string(buf, write(back, buf)), text) << from;
  }
}

// Random valid configs: element names, members, types, internal values and
// channels drawn from a seeded generator. Every message a layout writes parses
// back to the values written, extreme ones included; mutations of it are a status
// or a message that itself round-trips.
TEST(RsiFuzz, MessagesOfRandomValidConfigsRoundTrip) {
  std::mt19937_64 rng(7);
  const auto pick = [&](int n) { return static_cast<int>(rng() % static_cast<std::uint64_t>(n)); };
  const char* names[] = {"AK", "AKorr", "EK", "RKorr", "DiO", "DiL", "GPIO", "Out", "Tech_x", "Sig-1", "_u"};
  const char* members[] = {"A1", "A2", "A3", "A4", "A5", "A6", "E1", "X", "Y", "Z", "01", "02", "b"};
  const char* types[] = {"DOUBLE", "LONG", "BOOL", "STRING"};
  const char* send_internal[] = {"DEF_RIst", "DEF_AIPos", "DEF_ASPos", "DEF_EIPos", "DEF_Delay", "DEF_MACur", "DEF_Tech.C1"};
  const char* receive_internal[] = {"DEF_EStr", "DEF_Tech.T2"};
  const int configs = std::max(20, fuzz_count() / 1000);
  int round_trips = 0, mutated_accepted = 0;
  for (int c = 0; c < configs; ++c) {
    std::string side_text[2];
    for (int side = 0; side < 2; ++side) {
      std::vector<std::string> used;
      int channel = 1;
      for (int e = 0, n = 1 + pick(12); e < n; ++e) {
        std::string tag;
        std::string type = types[pick(4)];
        bool internal = pick(4) == 0;
        if (internal) {
          tag = side == 0 ? send_internal[pick(7)] : receive_internal[pick(2)];
          type = tag == "DEF_EStr" ? "STRING" : tag == "DEF_Delay" ? "LONG" : "DOUBLE";
        } else if (pick(3) == 0) {
          tag = names[pick(11)];  // a text element
        } else {
          tag = std::string(names[pick(11)]) + "." + members[pick(13)];
        }
        // One element is either text or members, and each value once.
        const std::string element = tag.substr(0, tag.find('.'));
        const bool text = tag.find('.') == std::string::npos;
        bool clash = false;
        for (const std::string& u : used)
          clash = clash || u == tag || (u.substr(0, u.find('.')) == element && (text || u.find('.') == std::string::npos));
        if (clash) continue;
        used.push_back(tag);
        side_text[side] += "<ELEMENT TAG=\"" + tag + "\" TYPE=\"" + type + "\" INDX=\"" +
                           (internal ? std::string("INTERNAL") : std::to_string(channel++)) + "\" HOLDON=\"" +
                           std::to_string(pick(2)) + "\"/>";
      }
    }
    RsiConfig config;
    try {
      config = parse_config(config_with(side_text[0], side_text[1]), "random.xml");
    } catch (const std::runtime_error& e) {
      ADD_FAILURE() << "a valid config refused: " << e.what();
      continue;
    }
    const Layout layout(config);
    for (int m = 0; m < 20; ++m) {
      RobotMessage rob;
      SensorMessage sen;
      // Everyday values mostly; now and then huge, tiny or at a LONG's end.
      const auto value = [&](Side side, int k) {
        const int kind = pick(8);
        switch (layout.type(side, k)) {
          case ValueType::kBool: return static_cast<double>(pick(2));
          case ValueType::kLong:
            return kind == 0 ? (pick(2) ? kMaxLong : -kMaxLong) : static_cast<double>(pick(200001) - 100000);
          case ValueType::kString: return 0.0;
          case ValueType::kDouble: break;
        }
        const double sign = pick(2) ? 1 : -1;
        if (kind == 0) return sign * std::ldexp(1 + static_cast<double>(rng() % 1000) / 1000, 50 + pick(973));
        if (kind == 1) return sign * std::ldexp(1 + static_cast<double>(rng() % 1000) / 1000, -20 - pick(1050));
        return std::round((static_cast<double>(rng() % 2000001) - 1000000) * 1e-3 * 1e6) / 1e6;
      };
      for (int k = 0; k < layout.values(Side::kSend); ++k)
        if (layout.binding(Side::kSend, k) != Binding::kDelay) rob.data.value[k] = value(Side::kSend, k);
      for (int k = 0; k < layout.values(Side::kReceive); ++k) sen.data.value[k] = value(Side::kReceive, k);
      rob.ipoc = sen.ipoc = rng() % 1000000000;
      char buf[kMaxDatagram];
      const std::string rob_text(buf, layout.write_robot(rob, buf, sizeof buf));
      const std::string sen_text(buf, layout.write_sensor(sen, buf, sizeof buf));
      RobotMessage rob_back;
      SensorMessage sen_back;
      ASSERT_EQ(layout.parse_robot(rob_text, &rob_back), ParseStatus::kOk) << rob_text;
      ASSERT_EQ(layout.parse_sensor(sen_text, &sen_back), ParseStatus::kOk) << sen_text;
      EXPECT_EQ(rob_back.ipoc, rob.ipoc);
      EXPECT_EQ(rob_back.undeclared + sen_back.undeclared, 0);
      for (int k = 0; k < layout.values(Side::kSend); ++k)
        if (layout.binding(Side::kSend, k) == Binding::kNone) {
          EXPECT_TRUE(reads_back_as_written(rob.data.value[k], rob_back.data.value[k], layout.type(Side::kSend, k)))
              << rob_text;
        }
      for (int k = 0; k < layout.values(Side::kReceive); ++k) {
        const Binding b = layout.binding(Side::kReceive, k);
        if (b == Binding::kNone) {
          EXPECT_TRUE(reads_back_as_written(sen.data.value[k], sen_back.data.value[k], layout.type(Side::kReceive, k)))
              << sen_text;
        }
        EXPECT_TRUE(sen_back.data.present[k]) << sen_text;
      }
      ++round_trips;
      // Mutations: a status, or a message whose rewrite reads back.
      for (int f = 0; f < 20; ++f) {
        std::string x = f % 2 ? rob_text : sen_text;
        if (f % 4 < 2) {
          x = with_number_replaced(x, rng);
        } else {
          x.insert(rng() % x.size(), x.substr(rng() % x.size(), rng() % 40));
          if (rng() % 2) x.erase(rng() % x.size(), 1 + rng() % 6);
        }
        RobotMessage r;
        SensorMessage t;
        if (layout.parse_robot(x, &r) == ParseStatus::kOk) {
          ++mutated_accepted;
          expect_rewrite_reads_back(layout, Side::kSend, r, x);
        }
        if (layout.parse_sensor(x, &t) == ParseStatus::kOk) {
          ++mutated_accepted;
          expect_rewrite_reads_back(layout, Side::kReceive, t, x);
        }
      }
    }
  }
  std::printf("[ measured ] %d random configs, %d message pairs round-tripped, %d accepted mutations rewritten\n", configs,
              round_trips, mutated_accepted);
  EXPECT_GT(round_trips, configs * 10);
  EXPECT_GT(mutated_accepted, round_trips);
}

// Seeded mutations of valid messages and configs: flipped, inserted, deleted and
// duplicated bytes, and numbers swapped for extreme ones. No crash, no hang;
// every result is a status or an exception, and every accepted datagram, written
// again, reads back.
TEST(RsiFuzz, MutatedDatagramsAndConfigsNeverCrash) {
  const Layout layout(read_config(example_config()));
  char buf[kMaxDatagram];
  RobotMessage r;
  r.aipos.v = {1, -2, 3, -4, 5, -6};
  r.delay = 3;
  r.ipoc = 123456;
  const std::string rob(buf, layout.write_robot(r, buf, sizeof buf));
  SensorMessage s;
  s.ak.v = {0.5, -0.25, 0, 0, 0, 1};
  s.ipoc = 123456;
  const std::string sen(buf, layout.write_sensor(s, buf, sizeof buf));
  const std::string cfg = [] {
    std::FILE* f = std::fopen(example_config().c_str(), "rb");
    std::string t;
    for (int c; (c = std::fgetc(f)) != EOF;) t += static_cast<char>(c);
    std::fclose(f);
    return t;
  }();
  std::mt19937_64 rng(2024);
  const char alphabet[] = "<>/=\" \n\t.-0123456789eEAIPOCRobSenTypeKUKAX";
  auto mutate = [&](std::string x) {
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int e = 0; e < edits && !x.empty(); ++e) {
      const size_t at = rng() % x.size();
      switch (rng() % 5) {
        case 0: x[at] = alphabet[rng() % (sizeof alphabet - 1)]; break;
        case 1: x.insert(at, 1, alphabet[rng() % (sizeof alphabet - 1)]); break;
        case 2: x.erase(at, 1 + rng() % 8); break;
        case 3: x.insert(at, x.substr(at, rng() % 64)); break;
        case 4: x = with_number_replaced(x, rng); break;
      }
    }
    return x;
  };
  int ok = 0, refused = 0, rewritten = 0;
  const int n = fuzz_count();
  for (int k = 0; k < n; ++k) {
    RobotMessage m;
    SensorMessage t;
    (parse_robot_message(mutate(rob), &m) == ParseStatus::kOk ? ok : refused)++;
    (parse_sensor_message(mutate(sen), "TwinKR210", &t) == ParseStatus::kOk ? ok : refused)++;
    const std::string x = mutate(k % 2 ? rob : sen);
    if (layout.parse_robot(x, &m) == ParseStatus::kOk) {
      ++rewritten;
      expect_rewrite_reads_back(layout, Side::kSend, m, x);
    }
    if (layout.parse_sensor(x, &t) == ParseStatus::kOk) {
      ++rewritten;
      expect_rewrite_reads_back(layout, Side::kReceive, t, x);
    }
    if (::testing::Test::HasFailure()) break;  // one finding is enough to read
    if (k % 20 == 0) {
      try {
        parse_config(mutate(cfg), "fuzz.xml");
      } catch (const std::runtime_error&) {
      }
    }
  }
  std::printf("[ measured ] %d mutated datagrams: %d parsed, %d refused with a status; of %d more, %d accepted and "
              "rewritten\n", 2 * n, ok, refused, n, rewritten);
  EXPECT_GT(refused, 0);
  EXPECT_GT(ok, 0);
  EXPECT_GT(rewritten, n / 20);
}

// The numbers a parser must refuse rather than convert: out of a count's or a
// LONG's range, not finite, or too long to be read; and an IPOC past 64 bits,
// whose check must not be fooled by a wrapped product.
TEST(RsiFuzz, OutOfRangeNumbersAreRefusedNotConverted) {
  RobotMessage m;
  for (const char* d : {"1e30", "-1e30", "2147483648", "1e309", "nan", "inf"}) {
    const std::string rob = std::string("<Rob><Delay D=\"") + d + "\"/><IPOC>4</IPOC></Rob>";
    EXPECT_EQ(parse_robot_message(rob, &m), ParseStatus::kMalformed) << d;
  }
  ASSERT_EQ(parse_robot_message("<Rob><Delay D=\"2147483647\"/><IPOC>4</IPOC></Rob>", &m), ParseStatus::kOk);
  EXPECT_EQ(m.delay, 2147483647L);
  for (const char* ipoc : {"18446744073709551616", "90000000000000000000", "99999999999999999999"})
    EXPECT_EQ(parse_robot_message(std::string("<Rob><IPOC>") + ipoc + "</IPOC></Rob>", &m), ParseStatus::kMalformed)
        << ipoc;
  ASSERT_EQ(parse_robot_message("<Rob><IPOC>18446744073709551615</IPOC></Rob>", &m), ParseStatus::kOk);
  EXPECT_EQ(m.ipoc, UINT64_MAX);
  const Layout layout(parse_config(config_with("", element("DiO", "LONG", "1")), "long.xml"));
  SensorMessage s;
  EXPECT_EQ(layout.parse_sensor("<Sen Type=\"Cell\"><DiO>9.3e18</DiO><IPOC>1</IPOC></Sen>", &s), ParseStatus::kMalformed);
  EXPECT_EQ(layout.parse_sensor("<Sen Type=\"Cell\"><DiO>-9.2e18</DiO><IPOC>1</IPOC></Sen>", &s), ParseStatus::kOk);
  // The largest double is written exactly, so it reads back instead of as inf.
  s.data.value[0] = 1.7976931348623157e308;
  const Layout doubles(parse_config(config_with("", element("X", "DOUBLE", "1")), "double.xml"));
  char buf[kMaxDatagram];
  const std::string text(buf, doubles.write_sensor(s, buf, sizeof buf));
  SensorMessage back;
  ASSERT_EQ(doubles.parse_sensor(text, &back), ParseStatus::kOk) << text;
  EXPECT_EQ(back.data.value[0], 1.7976931348623157e308) << text;
}

}  // namespace
}  // namespace twin::rsi
