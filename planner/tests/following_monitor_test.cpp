// The client's check that the robot follows: a robot that lags within the
// window is never flagged; one that halts is, within a window; bad options are
// refused naming the field.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "allocation_counter.hpp"
#include "twin/planner/following_monitor.hpp"

namespace twin::planner {
namespace {

using models::JointVector;

constexpr std::array<bool, models::kAxes> kA1Moves{true, false, false, false, false, false, false};

// A1 at 100 deg/s after a 0.5 s ramp, 4 ms cycles, KUKA units.
double command_at(int k) {
  const double t = k * 0.004;
  return t < 0.5 ? 100 * t * t : 25 + 100 * (t - 0.5);
}

TEST(FollowingMonitor, ARobotThatLagsWithinTheWindowFollows) {
  FollowingMonitor monitor({}, kA1Moves, JointVector{});
  int axis;
  double low, high;
  for (int k = 0; k < 500; ++k) {
    JointVector reported{};
    reported[0] = k >= 12 ? command_at(k - 12) : 0;  // 48 ms late: latency and servo lag
    ASSERT_TRUE(monitor.follows(reported, &axis, &low, &high)) << "cycle " << k;
    JointVector command{};
    command[0] = command_at(k);
    monitor.commanded(command);
  }
}

TEST(FollowingMonitor, ARobotThatHaltsIsFlaggedWithinAWindow) {
  FollowingMonitor::Options options;
  FollowingMonitor monitor(options, kA1Moves, JointVector{});
  int axis = -1, flagged_at = -1;
  double low, high;
  const int halt = 200;
  for (int k = 0; k < 500 && flagged_at < 0; ++k) {
    JointVector reported{};
    reported[0] = command_at(std::min(k, halt) - 1 < 0 ? 0 : std::min(k, halt) - 1);
    if (!monitor.follows(reported, &axis, &low, &high)) flagged_at = k;
    JointVector command{};
    command[0] = command_at(k);
    monitor.commanded(command);
  }
  ASSERT_GE(flagged_at, halt);
  // A window, plus the cycles the commands take to cover the tolerance (0.4 deg a cycle).
  EXPECT_LE(flagged_at, halt + options.window_cycles + static_cast<int>(std::ceil(options.tolerance / 0.4)));
  EXPECT_EQ(axis, 0);
  EXPECT_GT(low, command_at(halt - 1));
  // Axes that do not move are not judged; a NaN report on a moving axis is.
  JointVector nan_report{};
  nan_report[0] = std::numeric_limits<double>::quiet_NaN();
  FollowingMonitor fresh(options, kA1Moves, JointVector{});
  EXPECT_FALSE(fresh.follows(nan_report, &axis, &low, &high));
  JointVector other_axis_off{};
  other_axis_off[3] = 50;
  EXPECT_TRUE(fresh.follows(other_axis_off, &axis, &low, &high));
}

TEST(FollowingMonitor, BadOptionsAreRefusedNamingTheField) {
  FollowingMonitor::Options options;
  options.window_cycles = 0;
  try {
    FollowingMonitor m(options, kA1Moves, JointVector{});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("following window"), std::string::npos);
  }
  options = {};
  options.tolerance = std::nan("");
  EXPECT_THROW(FollowingMonitor(options, kA1Moves, JointVector{}), std::invalid_argument);
}

TEST(FollowingMonitor, ACycleAllocatesNothing) {
  FollowingMonitor monitor({}, kA1Moves, JointVector{});
  int axis;
  double low, high;
  twin::testing::CountAllocations counting;
  for (int k = 0; k < 1000; ++k) {
    JointVector q{};
    q[0] = command_at(k);
    monitor.follows(q, &axis, &low, &high);
    monitor.commanded(q);
  }
  EXPECT_EQ(counting.count(), 0);
}

}  // namespace
}  // namespace twin::planner
