// The sweep's rows, written by one writer and read by one reader: a row comes
// back as it went out (a stop reason with commas and quotes included), and a bad
// file is refused naming the file and line.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "twin/closed_loop/tune.hpp"

namespace twin::closed_loop {
namespace {

namespace fs = std::filesystem;

constexpr const char* kHeader =
    "index,alpha,gamma,axis,pose,payload_kg,seed,reached,stops,stop_reason,time_ratio,final_error,max_limit_ratio\n";

std::string write_temp(const std::string& name, const std::string& text) {
  const fs::path path = fs::temp_directory_path() / (name + std::to_string(::getpid()) + ".csv");
  std::ofstream(path) << text;
  return path.string();
}

TEST(TuneRows, ComeBackAsTheyWentOut) {
  TuneRow stopped{3, 0.2, 1.5, 6, "conf1", 76, 2, false, 2, "E1 stop: |a| 1.2, over \"bound\"", 1.0456789, 1.5e-07, 0.98};
  TuneRow reached{4, 0, 0.22, 0, "transp", 6, 1, true, 0, "", 1.02, 2e-07, 0.97};
  const std::string text = std::string(kHeader) + tune_row_text(stopped) + tune_row_text(reached);
  const std::string path = write_temp("tune-rows-", text);
  const std::vector<TuneRow> rows = read_tune_rows(path, false);
  fs::remove(path);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].stop_reason, stopped.stop_reason);
  EXPECT_EQ(rows[0].axis, 6);
  EXPECT_EQ(rows[0].stops, 2u);
  EXPECT_FALSE(rows[0].reached);
  EXPECT_DOUBLE_EQ(rows[0].time_ratio, 1.045679);  // six digits, as the file holds it
  EXPECT_TRUE(rows[1].reached);
  EXPECT_EQ(tune_row_text(rows[0]) + tune_row_text(rows[1]), text.substr(std::string(kHeader).size()));
}

TEST(TuneRows, ABadFieldNamesTheFileAndLine) {
  const std::string path = write_temp("tune-rows-bad-", std::string(kHeader) + "0,0,0.4,A1,transp,6,1,1,0,\"\",x,1,1\n");
  try {
    read_tune_rows(path, false);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2: time_ratio: expected a number");
  }
  fs::remove(path);
}

}  // namespace
}  // namespace twin::closed_loop
