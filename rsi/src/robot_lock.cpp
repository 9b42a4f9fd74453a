#include "twin/rsi/robot_lock.hpp"

namespace twin::rsi {

bool RobotLock::allowed(const Endpoint& from) const {
  const sockaddr_in& a = options_.allowed.address;
  return (a.sin_addr.s_addr == 0 || a.sin_addr.s_addr == from.address.sin_addr.s_addr) &&
         (a.sin_port == 0 || a.sin_port == from.address.sin_port);
}

RobotLock::Verdict RobotLock::sender(const Endpoint& from) {
  if (!locked_) {
    if (allowed(from)) return Verdict::kRobot;
    ++counts_.not_allowed;
    return Verdict::kNotAllowed;
  }
  if (from == robot_) return Verdict::kRobot;
  ++counts_.other_sender;
  return Verdict::kOtherSender;
}

RobotLock::Verdict RobotLock::ipoc(std::uint64_t ipoc) {
  if (ipoc <= last_ipoc_) {
    ++counts_.stale_ipoc;
    return Verdict::kStaleIpoc;
  }
  last_ipoc_ = ipoc;
  return Verdict::kRobot;
}

void RobotLock::lock(const Endpoint& robot, std::uint64_t ipoc) {
  robot_ = robot;
  last_ipoc_ = ipoc;
  locked_ = true;
}

int RobotLock::refuse(const Endpoint& from, std::uint64_t ipoc) {
  ++counts_.not_in_pose;
  for (Refused& r : refused_)
    if (r.in_a_row > 0 && r.from == from) {
      r.in_a_row = ipoc > r.ipoc ? r.in_a_row + 1 : 1;
      r.ipoc = ipoc;
      return r.in_a_row;
    }
  // A sender not seen before takes the oldest slot.
  refused_[next_refused_] = {from, ipoc, 1};
  next_refused_ = (next_refused_ + 1) % kRefusedSenders;
  return 1;
}

const char* to_string(RobotLock::Verdict verdict) {
  switch (verdict) {
    case RobotLock::Verdict::kRobot: return "the robot";
    case RobotLock::Verdict::kNotAllowed: return "a sender outside the allowed robot address";
    case RobotLock::Verdict::kOtherSender: return "another sender than the robot";
    case RobotLock::Verdict::kStaleIpoc: return "an IPOC that does not advance";
  }
  return "?";
}

}  // namespace twin::rsi
