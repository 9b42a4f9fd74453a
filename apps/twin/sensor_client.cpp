#include "sensor_client.hpp"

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

SensorClient::SensorClient(const rsi::RsiConfig& config, StreamingPlanner* plan, const Options& options)
    : layout_(config), plan_(plan), options_(options) {}

size_t SensorClient::answer(const rsi::RobotMessage& rob, char* out, size_t capacity) {
  JointVector command;
  result_ = plan_->step(&command);
  rsi::SensorMessage sen;
  sen.ipoc = rob.ipoc;
  const JointVector& start = plan_->start();
  for (int i = 0; i < kAxes; ++i) {
    const double absolute = models::to_kuka(i, command[i]) - models::to_kuka(i, start[i]);
    const double value = options_.relative ? wire_value(absolute - sent_[i]) : absolute;
    sent_[i] += value;
    if (i < 6) sen.ak.v[i] = value;
    else sen.ek.v[0] = value;
  }
  // The robot runs no cycle on a Stop, so it goes out only after the settle.
  if (result_ != planner::Result::kWorking && ++settled_ > options_.settle_cycles) {
    sen.stop = true;
    stop_sent_ = true;
  }
  return layout_.write_sensor(sen, out, capacity);
}

}  // namespace twin::app
