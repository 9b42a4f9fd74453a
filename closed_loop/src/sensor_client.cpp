#include "twin/closed_loop/sensor_client.hpp"

#include <algorithm>

namespace twin::app {

using models::JointVector;
using models::kAxes;

JointVector reported_pose(const rsi::RobotMessage& rob, const JointVector& fallback) {
  JointVector q = fallback;
  if (rob.aipos.present)
    for (int i = 0; i < 6; ++i) q[i] = models::from_kuka(i, rob.aipos.v[i]);
  if (rob.eipos.present) q[models::kE1] = models::from_kuka(models::kE1, rob.eipos.v[0]);
  return q;
}

namespace {

std::array<bool, kAxes> moving_axes(const StreamingPlanner& plan) {
  std::array<bool, kAxes> moving{};
  for (int i = 0; i < kAxes; ++i) moving[i] = plan.start()[i] != plan.target()[i];
  return moving;
}

JointVector kuka_units(const JointVector& q) {
  JointVector k;
  for (int i = 0; i < kAxes; ++i) k[i] = models::to_kuka(i, q[i]);
  return k;
}

}  // namespace

SensorClient::SensorClient(const rsi::RsiConfig& config, StreamingPlanner* plan, const Options& options)
    : layout_(config),
      plan_(plan),
      options_(options),
      following_(options.following, moving_axes(*plan), kuka_units(plan->start())),
      last_command_kuka_(kuka_units(plan->start())) {}

size_t SensorClient::answer(const rsi::RobotMessage& rob, char* out, size_t capacity) {
  // The robot's pose against what was commanded: axes the config does not
  // report are taken as following.
  if (!stop_sent_) {
    JointVector reported = last_command_kuka_;
    if (rob.aipos.present) std::copy_n(rob.aipos.v.begin(), 6, reported.begin());
    if (rob.eipos.present) reported[models::kE1] = rob.eipos.v[0];
    if (!following_.follows(reported, &halt_.axis, &halt_.low, &halt_.high)) {
      halt_.halted = true;
      halt_.reported = reported[halt_.axis];
    }
  }
  rsi::SensorMessage sen;
  sen.ipoc = rob.ipoc;
  JointVector command;
  if (!halt_.halted) {
    result_ = plan_->step(&command);
    last_command_kuka_ = kuka_units(command);
    following_.commanded(last_command_kuka_);
  } else {
    // No new command for a robot that does not follow: the last one again, and Stop.
    for (int i = 0; i < kAxes; ++i) command[i] = models::from_kuka(i, last_command_kuka_[i]);
  }
  const JointVector& start = plan_->start();
  for (int i = 0; i < kAxes; ++i) {
    const double absolute = models::to_kuka(i, command[i]) - models::to_kuka(i, start[i]);
    const double value = options_.relative ? wire_value(absolute - sent_[i]) : absolute;
    sent_[i] += value;
    if (i < 6) sen.ak.v[i] = value;
    else sen.ek.v[0] = value;
  }
  // The robot runs no cycle on a Stop, so it goes out only after the settle.
  if (halt_.halted || (result_ != planner::Result::kWorking && ++settled_ > options_.settle_cycles)) {
    sen.stop = true;
    stop_sent_ = true;
  }
  return layout_.write_sensor(sen, out, capacity);
}

}  // namespace twin::app
