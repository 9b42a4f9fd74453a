// The recording format: round trip, and malformed files named by file and line.
#include <gtest/gtest.h>

#include <filesystem>
#include <algorithm>
#include <fstream>
#include <unistd.h>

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

}  // namespace
}  // namespace twin::limiter
