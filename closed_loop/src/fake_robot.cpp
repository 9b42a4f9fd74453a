#include "twin/closed_loop/fake_robot.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <thread>
#include <stdexcept>

#include "twin/rsi/host.hpp"
#include "twin/rsi/udp.hpp"
#include "twin/sim/program.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {

using models::JointVector;
using models::kAxes;

bool FakeRobot::Options::IsValid(std::string* why) const {
  if (timeout < 1) return *why = "--timeout: expected >= 1 late packets", false;
  if (!(corr_limit_deg > 0)) return *why = "--corr-limit: expected > 0", false;
  if (!(max_correction_deg > 0)) return *why = "--max-correction: expected > 0", false;
  return true;
}

FakeRobot::FakeRobot(const rsi::RsiConfig& config, sim::RsiController* controller, const JointVector& start,
                     const Options& options)
    : config_(config),
      layout_(config_),
      controller_(controller),
      start_(start),
      options_(options),
      cartesian_(layout_.corrects_cartesian()),
      limits_(models::joint_limits(controller->twin().robot())),
      start_flange_(models::flange_pose_dh(start)),
      ik_seed_(start) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  for (const auto& [tag, value] : options.inputs) {
    int found = -1;
    for (int k = 0; k < layout_.values(rsi::Side::kSend); ++k)
      if (tag == layout_.value_tag(rsi::Side::kSend, k) && layout_.binding(rsi::Side::kSend, k) == rsi::Binding::kNone)
        found = found < 0 ? k : -2;  // a DEF_Tech value names ten: not one channel
    if (found < 0)
      throw std::invalid_argument("--input " + tag + ": not a user channel of " + config.file +
                                  "'s SEND (a TAG with a channel INDX, e.g. DiL or GPIO.01)");
    inputs_.value[found] = value;
    set_[found] = true;
  }
}

size_t FakeRobot::write_robot(char* out, size_t capacity) {
  rsi::RobotMessage rob;
  const JointVector q = controller_->measured_position();
  const sim::CycleSetpoint& sp = controller_->last_setpoint();
  for (int i = 0; i < 6; ++i) {
    rob.aipos.v[i] = models::to_kuka(i, q[i]);
    rob.aspos.v[i] = models::to_kuka(i, sp.at(i, sp.pieces * sp.piece_duration).q);
  }
  rob.eipos.v[0] = models::to_kuka(models::kE1, q[models::kE1]);
  rob.espos.v[0] = models::to_kuka(models::kE1, sp.at(models::kE1, sp.pieces * sp.piece_duration).q);
  // GEARTORQUE: the drives' torques at the joints (N m; E1 N). MOTORCURRENT: the
  // twin has no motor model, so the current is the torque's share of the drive's
  // peak torque (its effort limit = 100 %).
  const sim::Twin& twin = controller_->twin();
  const JointVector tau = twin.actuator_torque();
  for (int i = 0; i < kAxes; ++i) {
    const double percent = 100 * tau[i] / twin.robot().axes[i].effort;
    if (i < 6) rob.torque.v[i] = tau[i], rob.macur.v[i] = percent;
    else rob.torque_ext.v[0] = tau[i], rob.mecur.v[0] = percent;
  }
  const Eigen::Isometry3d flange = models::flange_pose_dh(q);
  const Eigen::Vector3d zyx = flange.rotation().eulerAngles(2, 1, 0) * 180 / M_PI;
  for (int k = 0; k < 3; ++k) {
    rob.rist.v[k] = flange.translation()[k] * 1000;
    rob.rist.v[3 + k] = zyx[k];  // KUKA's A, B, C: rotations about Z, Y, X
  }
  rob.rsol = rob.rist;
  rob.data = inputs_;
  rob.delay = late_;
  rob.ipoc = ipoc_;
  answered_ = false;
  return layout_.write_robot(rob, out, capacity);
}

bool FakeRobot::offer(const char* data, size_t length) {
  if (answered_) return true;
  rsi::SensorMessage sen;
  const rsi::ParseStatus status = layout_.parse_sensor(std::string_view(data, length), &sen);
  if (status != rsi::ParseStatus::kOk) {
    refused_ += status != rsi::ParseStatus::kEmpty;  // an empty datagram is nothing, not an answer
    return false;
  }
  if (sen.ipoc != ipoc_) return false;  // a stale or wrong IPOC is a late packet
  undeclared_ += sen.undeclared;
  answer_ = sen;
  answered_ = true;
  return true;
}

std::vector<std::string> FakeRobot::never_received() const {
  return rsi::tags_where(layout_, rsi::Side::kReceive, [&](int k) { return !received_[k]; });
}

std::vector<std::string> FakeRobot::unfilled_send() const {
  // E2..E6 are 0 on a cell with E1 alone: filled.
  return rsi::tags_where(layout_, rsi::Side::kSend, [&](int k) {
    return layout_.binding(rsi::Side::kSend, k) == rsi::Binding::kNone && !set_[k];
  });
}

void FakeRobot::hold_on(const rsi::SensorMessage* answer) {
  for (int k = 0; k < layout_.values(rsi::Side::kReceive); ++k) {
    const bool came = answer && answer->data.present[k];
    received_[k] = received_[k] || came;
    last_.value[k] = came ? answer->data.value[k] : layout_.holdon(k) ? last_.value[k] : 0;
  }
  answer_.data = last_;
  layout_.bind_sensor(&answer_);
}

// The correction so far, KUKA units from the pose at RSI start: #ABSOLUTE sends
// it, #RELATIVE adds to it. AXISCORR clamps the sum, AXISCORRMON watches it.
// False when AXISCORRMON ends RSI.
bool FakeRobot::apply_answer() {
  bool within = true;
  for (int i = 0; i < kAxes; ++i) {
    const double value = i < 6 ? answer_.ak.v[i] : answer_.ek.v[0];
    const double unit = i < 6 ? 1 : 1000;  // the limits are deg; E1's are mm, x1000
    total_kuka_[i] = std::clamp(options_.relative ? total_kuka_[i] + value : value, -options_.corr_limit_deg * unit,
                                options_.corr_limit_deg * unit);
    if (std::abs(total_kuka_[i]) > options_.max_correction_deg * unit) {
      stops_.push_back(std::string("AXISCORRMON: ") + models::axis_name(i) + " correction " +
                       std::to_string(total_kuka_[i]) + " beyond its maximum");
      within = false;
    }
    correction_[i] = models::from_kuka(i, models::to_kuka(i, start_[i]) + total_kuka_[i]) - start_[i];
  }
  JointVector offsets{};
  if (cartesian_ && !cartesian_offsets(&offsets)) return true;  // the controller brakes
  for (int i = 0; i < kAxes; ++i) correction_[i] += offsets[i];
  return within;
}

bool FakeRobot::cartesian_offsets(JointVector* offsets) {
  for (int k = 0; k < 6; ++k) rk_total_[k] = options_.relative ? rk_total_[k] + answer_.rk.v[k] : answer_.rk.v[k];
  const double deg = M_PI / 180;
  Eigen::Isometry3d target = start_flange_;
  target.translation() += Eigen::Vector3d(rk_total_[0], rk_total_[1], rk_total_[2]) / 1000;
  target.linear() = (Eigen::AngleAxisd(rk_total_[3] * deg, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(rk_total_[4] * deg, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(rk_total_[5] * deg, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix() *
                    start_flange_.linear();
  JointVector q = ik_seed_;
  const models::IkStatus status = models::solve_ik_near(target, ik_seed_, limits_, &q, options_.singularity);
  if (status != models::IkStatus::kOk) {
    char why[256];
    std::snprintf(why, sizeof why, "POSCORR: the correction X %.3f Y %.3f Z %.3f mm, A %.3f B %.3f C %.3f deg is %s",
                  rk_total_[0], rk_total_[1], rk_total_[2], rk_total_[3], rk_total_[4], rk_total_[5],
                  models::to_string(status));
    poscorr_stop_ = why;
    if (status == models::IkStatus::kJointLimit)
      for (int i = 0; i < kAxes; ++i)
        if (q[i] < limits_.lower[i] || q[i] > limits_.upper[i])
          poscorr_stop_ += std::string(" (") + models::axis_name(i) + ")";
    controller_->stop_now();
    return false;
  }
  ik_seed_ = q;
  for (int i = 0; i < kAxes; ++i) (*offsets)[i] = q[i] - start_[i];
  return true;
}

FakeRobot::Ended FakeRobot::end_cycle(int max_cycles) {
  hold_on(answered_ ? &answer_ : nullptr);
  if (answered_) {
    late_in_a_row_ = 0;
  } else if (!config_.only_send) {
    ++late_;
    if (++late_in_a_row_ >= options_.timeout) {
      stops_.push_back("RSI timeout: " + std::to_string(late_in_a_row_) + " late packets in a row");
      return Ended::kTimeout;
    }
  }
  if (answer_.stop) return Ended::kClientStop;
  if (!apply_answer()) return Ended::kAxisCorrMon;
  controller_->cycle(correction_);
  ++cycles_;
  ipoc_ += 4;
  if (!controller_->stopped()) return Ended::kNo;
  while (controller_->state() != sim::RsiState::kStopped && cycles_ < max_cycles) {
    controller_->cycle(correction_);
    ++cycles_;
  }
  std::string reason = poscorr_stop_.empty() ? controller_->stop().describe() : poscorr_stop_;
  // Why a commanded motion halts at speed: the sensor stopped answering.
  if (late_in_a_row_ > 0) {
    bool held = true;
    for (int k = 0; k < layout_.values(rsi::Side::kReceive); ++k)
      if (layout_.binding(rsi::Side::kReceive, k) == rsi::Binding::kAxisCorrection ||
          layout_.binding(rsi::Side::kReceive, k) == rsi::Binding::kExternalCorrection)
        held = held && layout_.holdon(k);
    reason += held ? " (HOLDON held the last correction through " : " (HOLDON=0: corrections fell back to 0 after ";
    reason += std::to_string(late_in_a_row_) + " late packets)";
  }
  stops_.push_back(reason);
  return Ended::kControlledStop;
}

const char* to_string(FakeRobot::Ended ended) {
  switch (ended) {
    case FakeRobot::Ended::kNo: return "max cycles";
    case FakeRobot::Ended::kClientStop: return "client stop";
    case FakeRobot::Ended::kAxisCorrMon: return "AXISCORRMON";
    case FakeRobot::Ended::kTimeout: return "timeout";
    case FakeRobot::Ended::kControlledStop: return "controlled stop";
  }
  return "?";
}

nlohmann::json to_json(const ServeSummary& s) {
  return {{"cycles", s.cycles},
          {"late_packets", s.late_packets},
          {"robot_overruns", s.robot_overruns},
          {"robot_worst_overrun_us", s.robot_worst_overrun_us},
          {"ignored_datagrams", s.ignored_datagrams},
          {"receive_buffer_bytes", s.receive_buffer_bytes},
          {"undeclared_values", s.undeclared_values},
          {"refused_answers", s.refused_answers},
          {"never_received", s.never_received},
          {"unfilled_send", s.unfilled_send},
          {"stops", s.stop_reasons.size()},
          {"stop_reasons", s.stop_reasons},
          {"ended_by", s.ended_by},
          {"final_position", kuka_pose(s.final_position)},
          {"sensor", s.sensor},
          {"lockstep", s.lockstep},
          {"program", s.program},
          {"program_steps", s.program_steps}};
}

std::string describe(const ServeSummary& s) {
  char line[512];
  std::snprintf(line, sizeof line, "serve: %d cycles, %d late packets, %d ignored datagrams, ended by %s%s%s", s.cycles,
                s.late_packets, s.ignored_datagrams, s.ended_by.c_str(), s.stop_reasons.empty() ? "" : ": ",
                s.stop_reasons.empty() ? "" : s.stop_reasons[0].c_str());
  std::string text = line;
  if (!s.program.empty()) text += "; program " + s.program + " (" + std::to_string(s.program_steps) + " steps)";
  if (!s.never_received.empty()) text += "\n  declared, never sent by the sensor: " + rsi::join(s.never_received);
  if (!s.unfilled_send.empty()) text += "\n  declared, sent as 0 (the twin has no data for them): " + rsi::join(s.unfilled_send);
  if (s.undeclared_values > 0) text += "\n  undeclared values ignored: " + std::to_string(s.undeclared_values);
  return text;
}

namespace {

using Clock = std::chrono::steady_clock;

// The robot's 4 ms tick on the wall clock: sleeps to the next one and counts the
// ticks this process began over 1 ms late.
class CycleClock {
 public:
  CycleClock() { clock_gettime(CLOCK_MONOTONIC, &tick_); }
  void wait_next(ServeSummary* s) {
    tick_.tv_nsec += 4000000;
    if (tick_.tv_nsec >= 1000000000) tick_.tv_nsec -= 1000000000, ++tick_.tv_sec;
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &tick_, nullptr);
    timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double behind_us = (now.tv_sec - tick_.tv_sec) * 1e6 + (now.tv_nsec - tick_.tv_nsec) * 1e-3;
    if (behind_us > 1000) ++s->robot_overruns;
    s->robot_worst_overrun_us = std::max(s->robot_worst_overrun_us, behind_us);
  }

 private:
  timespec tick_;
};

}  // namespace

ServeSummary run_serve(const ServeOptions& options) {
  ServeOptions o = options;
  for (const std::string& input : o.inputs) {
    const auto eq = input.find('=');
    if (eq == std::string::npos || eq == 0)
      throw std::invalid_argument("--input: expected TAG=VALUE (e.g. DiL=5), got \"" + input + "\"");
    o.robot.inputs.emplace_back(input.substr(0, eq), sim::parse_number("--input " + input, input.substr(eq + 1)));
  }
  std::string why;
  if (!o.robot.IsValid(&why)) throw std::invalid_argument(why);
  const rsi::RsiConfig config = rsi::read_config_or_example(o.config);
  const rsi::Endpoint sensor = rsi::Endpoint::parse(o.sensor, "--sensor");
  rsi::UdpSocket socket(rsi::Endpoint::parse(o.bind, "--bind"));
  if (!(o.lockstep_wait_s > 0)) throw std::invalid_argument("lock-step wait: expected > 0 s");
  const models::RobotDescription robot = models::load_default_robot();
  int program_steps = 0;
  if (!o.program.empty()) {
    // The program's first step that moves an axis: the start pose and the tool.
    const sim::MotionProgram program = sim::read_program(o.program, robot);
    program_steps = static_cast<int>(program.steps.size());
    bool moves = false;
    for (size_t k = 0; k < program.steps.size() && !moves; ++k)
      moves = program_step_motion(program, k, program.start_kuka, &o.motion);
    if (!moves) throw std::invalid_argument(o.program + ": steps: no step moves an axis: nothing to serve");
  }
  JointVector start, target;
  sim::validate(robot, o.motion, &start, &target);
  const models::Payload payload = sim::declared_payload(o.motion);
  sim::Truth truth(o.motion.truth, robot, payload);
  sim::RsiModeOptions rsi_options;
  rsi_options.seed = o.motion.seed;
  rsi_options.monitor_jitter = o.jitter;
  truth.apply(&rsi_options);  // a cell's jitter and latency
  sim::RsiController controller(truth.twin(), truth.limiter(), rsi_options);
  controller.start(start);
  FakeRobot fake(config, &controller, start, o.robot);
  rsi::MessageLog log(o.log);
  rsi::enter_realtime(o.rt_priority);

  ServeSummary s;
  char out[rsi::kMaxDatagram], in[rsi::kMaxDatagram + 1];
  CycleClock clock;
  const auto t0 = Clock::now();
  const auto wait = o.lockstep ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(o.lockstep_wait_s))
                               : std::chrono::duration_cast<Clock::duration>(std::chrono::microseconds(3800));
  FakeRobot::Ended ended = FakeRobot::Ended::kNo;
  // In lock-step each unanswered cycle waits its full wait, so a client that is
  // gone would hold the run for Timeout of them (100 x 5 s); silent this long in
  // a row, it ends the run instead.
  const auto silence_limit = 2 * wait;
  auto last_answer = Clock::now();
  bool client_silent = false;
  while (fake.cycles() < o.max_cycles && !log.failed()) {
    const size_t n = fake.write_robot(out, sizeof out);
    socket.send_to(sensor, out, n);
    log.add(micros(t0, Clock::now()) * 1e-6, "rob>", out, n);
    // The reply of this cycle: from the sensor, with this IPOC, before the deadline.
    const auto deadline = Clock::now() + wait;
    for (bool answered = config.only_send; !answered;) {  // ONLYSEND: no answer is waited for
      const long left = static_cast<long>(micros(Clock::now(), deadline));
      if (left <= 0) break;
      rsi::Endpoint from;
      const long got = socket.receive(in, rsi::kMaxDatagram, &from, left);
      if (got < 0) break;  // the deadline (an empty datagram is as good as nothing, and waits on)
      if (!(from == sensor)) {
        ++s.ignored_datagrams;  // a third address never moves the robot
        continue;
      }
      log.add(micros(t0, Clock::now()) * 1e-6, "<sen", in, std::min<size_t>(got, rsi::kMaxDatagram));
      answered = got <= static_cast<long>(rsi::kMaxDatagram) && fake.offer(in, got);
      if (answered) last_answer = Clock::now();
    }
    if (o.lockstep && !config.only_send && Clock::now() - last_answer >= silence_limit) {
      client_silent = true;
      break;
    }
    if ((ended = fake.end_cycle(o.max_cycles)) != FakeRobot::Ended::kNo) break;
    if (!o.lockstep) clock.wait_next(&s);
  }
  log.close();
  s.cycles = fake.cycles();
  s.receive_buffer_bytes = socket.receive_buffer_bytes();
  s.late_packets = fake.late_packets();
  s.undeclared_values = fake.undeclared_values();
  s.refused_answers = fake.refused_answers();
  s.never_received = fake.never_received();
  s.unfilled_send = fake.unfilled_send();
  s.stop_reasons = fake.stop_reasons();
  s.ended_by = client_silent ? "client silent" : to_string(ended);
  s.final_position = controller.measured_position();
  s.sensor = sensor.str();
  s.lockstep = o.lockstep;
  s.program = o.program;
  s.program_steps = program_steps;
  return s;
}

std::pair<ServeSummary, DriveSummary> run_serve_and_drive(ServeOptions serve, DriveOptions drive) {
  if (!drive.plan_motion) {
    const models::RobotDescription robot = models::load_default_robot();
    drive.plan_motion = [robot](const ClosedLoopSpec& spec) { return twin_motion(robot, spec); };
  }
  std::promise<rsi::Endpoint> listening;
  DriveSummary client;
  std::exception_ptr client_error;
  std::thread sensor([&] {
    bool bound = false;
    try {
      client = run_drive(drive, [&](const rsi::Endpoint& at) {
        bound = true;
        listening.set_value(at);
      });
    } catch (...) {
      client_error = std::current_exception();
      if (!bound) listening.set_exception(client_error);
    }
  });
  ServeSummary robot;
  try {
    serve.sensor = listening.get_future().get().str();
    robot = run_serve(serve);
  } catch (...) {
    sensor.join();
    throw;
  }
  sensor.join();
  if (client_error) std::rethrow_exception(client_error);
  return {robot, client};
}

}  // namespace twin::app
