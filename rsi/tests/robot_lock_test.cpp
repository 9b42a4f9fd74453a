// The sensor client's robot: the first sender it accepts, with an advancing
// IPOC; everyone else is counted and ignored, without allocating.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <random>

#include "allocation_counter.hpp"
#include "twin/rsi/robot_lock.hpp"
#include "twin/rsi/udp.hpp"

namespace twin::rsi {
namespace {

Endpoint at(const char* text) { return Endpoint::parse(text, "test"); }

TEST(RobotLock, TheFirstAcceptedSenderIsTheRobotAndItsIpocMustAdvance) {
  RobotLock lock;
  EXPECT_EQ(lock.sender(at("127.0.0.1:5000")), RobotLock::Verdict::kRobot);  // any sender before the lock
  lock.lock(at("127.0.0.1:5000"), 1000);
  EXPECT_EQ(lock.sender(at("127.0.0.1:5001")), RobotLock::Verdict::kOtherSender);
  EXPECT_EQ(lock.sender(at("127.0.0.2:5000")), RobotLock::Verdict::kOtherSender);
  EXPECT_EQ(lock.sender(at("127.0.0.1:5000")), RobotLock::Verdict::kRobot);
  EXPECT_EQ(lock.ipoc(1000), RobotLock::Verdict::kStaleIpoc);  // a duplicate
  EXPECT_EQ(lock.ipoc(996), RobotLock::Verdict::kStaleIpoc);   // a replay
  EXPECT_EQ(lock.ipoc(1004), RobotLock::Verdict::kRobot);
  EXPECT_EQ(lock.ipoc(1004), RobotLock::Verdict::kStaleIpoc);
  EXPECT_EQ(lock.last_ipoc(), 1004u);
  EXPECT_EQ(lock.counts().other_sender, 2);
  EXPECT_EQ(lock.counts().stale_ipoc, 3);
  EXPECT_EQ(lock.counts().ignored(), 5);
}

TEST(RobotLock, TheAllowedAddressNarrowsWhoMayBecomeTheRobot) {
  RobotLock::Options options;
  options.allowed = at("10.0.0.2:0");  // the controller's address, any port
  RobotLock lock(options);
  EXPECT_EQ(lock.sender(at("10.0.0.3:6000")), RobotLock::Verdict::kNotAllowed);
  EXPECT_EQ(lock.sender(at("10.0.0.2:6000")), RobotLock::Verdict::kRobot);
  options.allowed = at("10.0.0.2:6001");
  RobotLock port_too(options);
  EXPECT_EQ(port_too.sender(at("10.0.0.2:6000")), RobotLock::Verdict::kNotAllowed);
  EXPECT_EQ(port_too.sender(at("10.0.0.2:6001")), RobotLock::Verdict::kRobot);
  EXPECT_EQ(port_too.counts().not_allowed, 1);
}

TEST(RobotLock, ARobotInAnotherPoseIsToldFromAForgersNoise) {
  RobotLock lock;
  const Endpoint robot = at("127.0.0.1:7000"), forger = at("127.0.0.1:7001");
  std::mt19937_64 rng(3);
  int robot_in_a_row = 0, forger_best = 0;
  for (int k = 0; k < 200; ++k) {
    robot_in_a_row = lock.refuse(robot, 1000 + 4 * k);
    // The forger interleaves random IPOCs; nine other forgers churn the table too.
    forger_best = std::max(forger_best, lock.refuse(forger, rng() % 100000));
    for (int f = 0; f < 9; ++f) lock.refuse(at(("127.0.0.2:" + std::to_string(8000 + f)).c_str()), rng());
  }
  // Ten senders share eight slots: the robot's streak restarts when evicted,
  // but it is never the forger's.
  EXPECT_GE(robot_in_a_row, 1);
  EXPECT_LT(forger_best, 10);
  RobotLock alone;
  for (int k = 0; k < 30; ++k) robot_in_a_row = alone.refuse(robot, 1000 + 4 * k);
  EXPECT_EQ(robot_in_a_row, 30);
  EXPECT_EQ(alone.refuse(robot, 1000), 1);  // an IPOC that goes back starts again
}

TEST(RobotLock, CheckingADatagramAllocatesNothing) {
  RobotLock lock;
  lock.lock(at("127.0.0.1:5000"), 0);
  const Endpoint robot = at("127.0.0.1:5000"), other = at("127.0.0.1:5001");
  twin::testing::CountAllocations counting;
  for (std::uint64_t k = 1; k < 10000; ++k) {
    lock.sender(k % 2 ? robot : other);
    lock.ipoc(k / 2);
  }
  EXPECT_EQ(counting.count(), 0);
}

}  // namespace
}  // namespace twin::rsi

// A flood must not push the robot's own datagram out of a full buffer: each socket
// asks for kReceiveBufferBytes and gets what net.core.rmem_max allows (Linux
// reports twice the data it allows).
TEST(RobotLock, EachSocketAsksForALargeReceiveBuffer) {
  long rmem_max = 0;
  if (std::FILE* f = std::fopen("/proc/sys/net/core/rmem_max", "r")) {
    if (std::fscanf(f, "%ld", &rmem_max) != 1) rmem_max = 0;
    std::fclose(f);
  }
  if (rmem_max <= 0) GTEST_SKIP() << "net.core.rmem_max is not readable here";
  twin::rsi::UdpSocket socket(twin::rsi::Endpoint::parse("127.0.0.1:0", "test"));
  const long expected = 2 * std::min<long>(rmem_max, twin::rsi::UdpSocket::kReceiveBufferBytes);
  std::printf("[ measured ] receive buffer granted %d bytes (rmem_max %ld)\n", socket.receive_buffer_bytes(), rmem_max);
  EXPECT_EQ(socket.receive_buffer_bytes(), expected);
}
