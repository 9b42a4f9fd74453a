// The recording format: round trip, and malformed files named by file and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "twin/core/checked_input.hpp"
#include "twin/limiter/recording.hpp"

namespace twin::limiter {
namespace {

namespace fs = std::filesystem;

std::string temp_file(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("twin-recording-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

Recording sample() {
  Recording r;
  r.meta.joints = "A2";
  r.meta.pose = "conf1";
  r.meta.payload_kg = 76;
  r.meta.seed = 42;
  r.meta.model_hash = "0123456789abcdef";
  r.meta.target_kuka = {0, -20, 48, -180, -35, 30, -4000};
  for (int k = 0; k < 5; ++k) {
    r.time_s.push_back(0.004 * k);
    r.position_kuka.push_back({0, -135.0 + k, 48, -180, -35, 30, -4000});
  }
  return r;
}

TEST(Recording, RoundTrip) {
  const std::string path = temp_file("round.csv");
  write_recording(path, sample());
  const Recording back = read_recording(path);
  EXPECT_EQ(back.meta.joints, "A2");
  EXPECT_EQ(back.meta.pose, "conf1");
  EXPECT_EQ(back.meta.seed, 42u);
  EXPECT_EQ(back.meta.target_kuka[1], -20);
  ASSERT_EQ(back.time_s.size(), 5u);
  EXPECT_DOUBLE_EQ(back.position_kuka[4][1], -131.0);
  EXPECT_FALSE(fs::exists(path + ".tmp" + std::to_string(::getpid())));
}

TEST(Recording, MalformedFilesNameFileAndLine) {
  const std::string path = temp_file("bad.csv");
  write_recording(path, sample());
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto line_of_first_row = std::count(text.begin(), text.begin() + text.find("0.000,"), '\n') + 1;
  text.replace(text.find("0.004,"), 6, "0.004;");
  std::ofstream(path) << text;
  try {
    read_recording(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    const std::string expected = path + ":" + std::to_string(line_of_first_row + 1) + ":";
    EXPECT_EQ(std::string(e.what()).rfind(expected, 0), 0u) << e.what();
  }
  std::ofstream(path) << "not a recording\n";
  EXPECT_THROW(read_recording(path), std::runtime_error);
  EXPECT_THROW(read_recording(path + ".missing"), std::runtime_error);
}

std::string text_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The message read_recording throws for `text`, "" if it reads it.
std::string refusal(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
  try {
    read_recording(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(Recording, OutOfRangeValuesNameFileLineFieldAndValue) {
  const std::string path = temp_file("range.csv");
  write_recording(path, sample());
  const std::string good = text_of(path);
  const auto line = [&](const std::string& at) {
    return std::to_string(std::count(good.begin(), good.begin() + good.find(at), '\n') + 1);
  };
  std::string huge = good;
  huge.replace(huge.find("0.008,0.000000"), 14, "0.008,1e308");
  EXPECT_EQ(refusal(path, huge), path + ":" + line("0.008,") + ": A1: 1e+308 is outside [-400, 400] deg");
  std::string track = good;
  track.replace(track.find("-4000.000000\n0.008"), 12, "-9000");
  EXPECT_NE(refusal(path, track).find(":" + line("0.004,") + ": E1: -9000 is outside"), std::string::npos);
  std::string payload = good;
  payload.replace(payload.find("payload_kg: 76"), 14, "payload_kg: inf");
  EXPECT_NE(refusal(path, payload).find(": payload_kg: expected 1 numbers, got \"inf\""), std::string::npos);
  std::string dt = good;
  dt.replace(dt.find("dt_s: 0.004"), 11, "dt_s: 1e300");
  EXPECT_NE(refusal(path, dt).find(": dt_s: 1e+300 is outside"), std::string::npos);
}

TEST(Recording, CrlfIsReadAsLf) {
  const std::string path = temp_file("crlf.csv");
  write_recording(path, sample());
  std::string crlf;
  for (char c : text_of(path)) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  EXPECT_EQ(refusal(path, crlf), "");
  EXPECT_DOUBLE_EQ(read_recording(path).position_kuka[4][1], -131.0);
}

TEST(Recording, ALineOver64KiBIsRefusedWithoutReadingTheRest) {
  const std::string path = temp_file("long.csv");
  // 64 MiB without a newline: read whole, it would take seconds and its size in memory.
  {
    std::ofstream out(path, std::ios::binary);
    out << "# twin-recording 1\n";
    const std::string block(1 << 20, '0');
    for (int i = 0; i < 64; ++i) out << block;
  }
  try {
    read_recording(path);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2: line longer than 64 KiB: not a text file of ours");
  }
  // Refused where the line passed the limit, not at the end of the file.
  std::ifstream in(path, std::ios::binary);
  std::string line;
  ASSERT_TRUE(core::read_line(in, line, path, 1));
  EXPECT_THROW(core::read_line(in, line, path, 2), std::runtime_error);
  EXPECT_EQ(static_cast<long>(in.tellg()), 19 + static_cast<long>(core::kMaxLineBytes) + 1);
  fs::remove(path);
}

// A line of exactly the limit is a line, in an LF and in a CRLF file.
TEST(Recording, ALineOfExactly64KiBIsRead) {
  for (const std::string end : {"\n", "\r\n"}) {
    std::istringstream in(std::string(core::kMaxLineBytes, '1') + end + "next" + end);
    std::string line;
    ASSERT_TRUE(core::read_line(in, line, "exact.csv", 1));
    EXPECT_EQ(line.size(), core::kMaxLineBytes);
    ASSERT_TRUE(core::read_line(in, line, "exact.csv", 2));
    EXPECT_EQ(line, "next");
    EXPECT_FALSE(core::read_line(in, line, "exact.csv", 3));
  }
}

TEST(Recording, NonFiniteValuesAreNeverWritten) {
  const std::string path = temp_file("nan_out.csv");
  fs::remove(path);
  Recording r = sample();
  r.position_kuka[3][1] = std::nan("");
  try {
    write_recording(path, r);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": sample 4: A2: nan is not a finite number; nothing written");
  }
  EXPECT_FALSE(fs::exists(path));
}

}  // namespace
}  // namespace twin::limiter
