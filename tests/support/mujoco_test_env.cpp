#include "mujoco_test_env.hpp"

#include <string>

#include "twin/models/robot.hpp"

namespace twin::testing {
namespace {

void fail_on_warning(const char* message) {
  ADD_FAILURE() << "MuJoCo warning: " << message;
}

// Installed once per test binary, before main's RUN_ALL_TESTS.
class MujocoEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    models::install_mujoco_handlers();
    models::set_mujoco_warning_sink(&fail_on_warning);
  }
};

const auto* const registered =
    ::testing::AddGlobalTestEnvironment(new MujocoEnvironment);

}  // namespace

void MujocoTest::SetUp() {
  (void)registered;
  warnings_at_start_ = models::mujoco_warning_count();
}

void MujocoTest::TearDown() {
  EXPECT_EQ(models::mujoco_warning_count(), warnings_at_start_)
      << "MuJoCo raised warnings during this test";
}

}  // namespace twin::testing
