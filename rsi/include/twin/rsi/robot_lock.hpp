// Which datagrams reaching a sensor are its robot's. UDP lets anyone send to the
// sensor's port; a client that stepped its plan on every <Rob> would answer a
// forger, lose its robot's own cycle and report the forger's pose as the
// robot's. So the first <Rob> the client accepts (in the motion's pose: the
// caller decides) fixes the robot's address and port, and from then on only that
// sender with an advancing IPOC is the robot. Nothing here allocates or throws:
// it runs on every datagram, inside the 4 ms cycle.
//
// Not covered: a forger that spoofs the robot's own source address and port
// (that takes raw sockets, i.e. root, on the sensor's network).
#pragma once

#include <cstdint>

#include "twin/rsi/udp.hpp"

namespace twin::rsi {

class RobotLock {
 public:
  struct Options {
    // Only this IPv4 address may become the robot (0.0.0.0: any), and only from
    // this port (0: any). A cell's controller has a fixed address: narrow it.
    Endpoint allowed{};
  };
  enum class Verdict {
    kRobot = 0,     // the locked robot, IPOC advanced: answer it
    kNotAllowed,    // before the lock, a sender outside Options::allowed
    kOtherSender,   // after the lock, anyone but the robot
    kStaleIpoc,     // the robot's address, an IPOC that does not advance (a replay or a duplicate)
  };
  // Datagrams ignored, by why. `unparsed` and `not_in_pose` are counted by the
  // caller (they need the message layer and the motion).
  struct Counts {
    long not_allowed = 0, other_sender = 0, stale_ipoc = 0, unparsed = 0, not_in_pose = 0;
    long ignored() const { return not_allowed + other_sender + stale_ipoc + unparsed + not_in_pose; }
  };

  RobotLock() = default;
  explicit RobotLock(const Options& options) : options_(options) {}

  // Before the lock: kRobot if `from` may become the robot (the caller then
  // parses the message, checks its pose and calls lock()). After: kRobot only
  // for the robot's own address and port. Counts the rest. Called before
  // parsing, so a flood costs no XML work.
  Verdict sender(const Endpoint& from);
  // After the lock, for the robot's parsed <Rob>: kRobot if its IPOC is past the
  // last accepted one (then remembered), else kStaleIpoc, counted.
  Verdict ipoc(std::uint64_t ipoc);
  void lock(const Endpoint& robot, std::uint64_t ipoc);
  // Before the lock: the caller refused `from`'s <Rob> (it does not stand in the
  // motion's pose). Returns how many such <Rob>s in a row, each IPOC past the
  // one before, that sender has sent: a robot in the wrong pose soon reaches a
  // few dozen, a forger's random IPOCs almost never do. Counts not_in_pose.
  int refuse(const Endpoint& from, std::uint64_t ipoc);
  bool locked() const { return locked_; }
  const Endpoint& robot() const { return robot_; }
  std::uint64_t last_ipoc() const { return last_ipoc_; }
  Counts& counts() { return counts_; }
  const Counts& counts() const { return counts_; }

 private:
  bool allowed(const Endpoint& from) const;

  Options options_;
  Endpoint robot_{};
  std::uint64_t last_ipoc_ = 0;
  bool locked_ = false;
  Counts counts_;
  struct Refused {
    Endpoint from{};
    std::uint64_t ipoc = 0;
    int in_a_row = 0;
  };
  static constexpr int kRefusedSenders = 8;
  Refused refused_[kRefusedSenders];
  int next_refused_ = 0;
};

const char* to_string(RobotLock::Verdict verdict);

}  // namespace twin::rsi
