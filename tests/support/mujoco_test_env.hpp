// Every test binary links this: MuJoCo's handlers are installed before any test,
// and each MuJoCo warning raised during a test fails that test.
#pragma once
#include <gtest/gtest.h>

namespace twin::testing {

// A fixture for tests that touch MuJoCo: fails the test if MuJoCo warned.
class MujocoTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;

 private:
  int warnings_at_start_ = 0;
};

}  // namespace twin::testing
