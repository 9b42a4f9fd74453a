#include "twin/closed_loop/sensor_client.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>

#include "twin/rsi/host.hpp"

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

// The axes any step moves: the robot must follow all of them throughout, a
// step's still axes standing where the commands hold them.
std::array<bool, kAxes> moving_axes(const std::vector<SensorClient::Step>& steps) {
  std::array<bool, kAxes> moving{};
  for (const SensorClient::Step& s : steps)
    for (int i = 0; i < kAxes; ++i) moving[i] = moving[i] || s.plan->start()[i] != s.plan->target()[i];
  return moving;
}

JointVector kuka_units(const JointVector& q) {
  JointVector k;
  for (int i = 0; i < kAxes; ++i) k[i] = models::to_kuka(i, q[i]);
  return k;
}

}  // namespace

SensorClient::SensorClient(const rsi::RsiConfig& config, StreamingPlanner* plan, const Options& options)
    : SensorClient(config, std::vector<Step>{{plan, options.settle_cycles}}, options) {}

SensorClient::SensorClient(const rsi::RsiConfig& config, std::vector<Step> steps, const Options& options)
    : layout_(config),
      steps_(std::move(steps)),
      ends_(steps_.size()),
      plan_(steps_.at(0).plan),
      base_(plan_->start()),
      options_(options),
      following_(options.following, moving_axes(steps_), kuka_units(plan_->start())),
      last_command_kuka_(kuka_units(plan_->start())) {
  if (config.only_send)
    throw std::runtime_error(config.file + ": ONLYSEND is TRUE: the robot takes no answer, so there is nothing to "
                             "steer it with (twin serve still streams to a listener)");
  if (options_.target_source && steps_.size() > 1)
    throw std::invalid_argument("a moving target (target_source) drives one motion, not a program's steps");
  const std::array<bool, kAxes> moving = moving_axes(steps_);
  for (int i = 0; i < kAxes; ++i)
    if (moving[i] && !layout_.corrects_axis(i))
      throw std::runtime_error(config.file + ": RECEIVE has no axis correction for " + models::axis_name(i) +
                               ", which the motion moves: twin drive needs a value with member " +
                               models::axis_name(i) + " (e.g. " + (i < 6 ? "AK." : "EK.") + models::axis_name(i) +
                               "; Cartesian corrections such as RKorr.X are not what it sends)");
}

rsi::ParseStatus SensorClient::read(std::string_view datagram, rsi::RobotMessage* rob) {
  const rsi::ParseStatus status = layout_.parse_robot(datagram, rob);
  if (status != rsi::ParseStatus::kOk) return status;
  undeclared_ += rob->undeclared;
  for (int k = 0; k < layout_.values(rsi::Side::kSend); ++k) received_[k] = received_[k] || rob->data.present[k];
  return status;
}

std::vector<std::string> SensorClient::never_received() const {
  return rsi::tags_where(layout_, rsi::Side::kSend, [&](int k) { return !received_[k]; });
}

std::vector<std::string> SensorClient::unfilled_receive() const {
  return rsi::tags_where(layout_, rsi::Side::kReceive, [&](int k) {
    const rsi::Binding b = layout_.binding(rsi::Side::kReceive, k);
    return b == rsi::Binding::kNone || b == rsi::Binding::kCartesianCorrection;
  });
}

size_t SensorClient::answer(const rsi::RobotMessage& rob, char* out, size_t capacity) {
  // The robot's pose against what was commanded: axes the config does not
  // report are taken as following.
  JointVector reported = last_command_kuka_;
  if (rob.aipos.present) std::copy_n(rob.aipos.v.begin(), 6, reported.begin());
  if (rob.eipos.present) reported[models::kE1] = rob.eipos.v[0];
  if (!stop_sent_ && !following_.follows(reported, &halt_.axis, &halt_.low, &halt_.high)) {
    halt_.halted = true;
    halt_.reported = reported[halt_.axis];
  }
  rsi::SensorMessage sen;
  sen.ipoc = rob.ipoc;
  JointVector command;
  bool target_final = true;
  if (options_.target_source && !halt_.halted) {
    JointVector target = plan_->current_target();
    target_final = options_.target_source(cycles_ * kRsiCycleS, &target);
    plan_->set_target(target);
  }
  if (!halt_.halted) {
    result_ = plan_->step(&command);
    last_command_kuka_ = kuka_units(command);
    following_.commanded(last_command_kuka_);
  } else {
    // No new command for a robot that does not follow: the last one again, and Stop.
    for (int i = 0; i < kAxes; ++i) command[i] = models::from_kuka(i, last_command_kuka_[i]);
  }
  for (int i = 0; i < kAxes; ++i) {
    const double absolute = models::to_kuka(i, command[i]) - models::to_kuka(i, base_[i]);
    const double value = options_.relative ? wire_value(absolute - sent_[i]) : absolute;
    sent_[i] += value;
    if (i < 6) sen.ak.v[i] = value;
    else sen.ek.v[0] = value;
  }
  ++cycles_;
  // The robot runs no cycle on a Stop, so it goes out only after the hold, on a
  // final target (a failed plan ends at once).
  const bool done = result_ != planner::Result::kWorking && (target_final || result_ != planner::Result::kFinished);
  if (!done) settled_ = 0;
  if (halt_.halted || (done && ++settled_ > steps_[step_].hold_cycles && !end_step(reported))) {
    sen.stop = true;
    stop_sent_ = true;
  }
  return layout_.write_sensor(sen, out, capacity);
}

bool SensorClient::end_step(const JointVector& reported_kuka) {
  StepEnd& end = ends_[step_];
  end.ended = true;
  end.cycle = cycles_;
  end.reported_kuka = reported_kuka;
  for (int i = 0; i < kAxes; ++i)
    if (plan_->start()[i] != plan_->target()[i])
      end.final_error =
          std::max(end.final_error, std::abs(reported_kuka[i] - models::to_kuka(i, plan_->current_target()[i])));
  end.reached = plan_->finished_at() > 0 && end.final_error < kReachedError;
  if (!end.reached || step_ + 1 == steps_.size()) return false;
  // The next step: its plan starts at the target this one held.
  plan_ = steps_[++step_].plan;
  settled_ = 0;
  result_ = planner::Result::kWorking;
  return true;
}

}  // namespace twin::app

// ---- twin drive: the client on its socket ----

namespace twin::app {
namespace {

using Clock = std::chrono::steady_clock;

Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

// A <Rob> sender that keeps standing in another pose: a robot, not noise.
constexpr int kRefusedInARow = 25;

rsi::RobotLock::Options lock_options(const std::string& robot) {
  rsi::RobotLock::Options options;
  if (!robot.empty())
    options.allowed = rsi::Endpoint::parse(robot.find(':') == std::string::npos ? robot + ":0" : robot, "--robot");
  return options;
}

// The moving axes as the robot reports them at RSI start, when they are not where
// --start says (further than the final-error target): the motion then starts from
// there, as a client restarted mid-motion must, or one on a cell that stands
// elsewhere. The other axes must be in the motion's pose; throws naming the axis.
std::optional<std::vector<double>> adopted_start(const ClosedLoopSpec& spec, const JointVector& start,
                                                 const JointVector& reported, double pose_tolerance) {
  // A moving axis elsewhere than --start by more than the final-error target is
  // planned from where it stands: absolute corrections start from there.
  constexpr double kTolerance = 1e-3;  // deg or mm
  bool moved = false;
  for (int i = 0; i < kAxes; ++i) {
    const double off = models::to_kuka(i, reported[i]) - models::to_kuka(i, start[i]);
    const bool moving = std::find(spec.motion.joints.begin(), spec.motion.joints.end(), i) != spec.motion.joints.end();
    if (!moving && std::abs(off) > pose_tolerance) {
      char why[200];
      std::snprintf(why, sizeof why, "the robot reports %s = %.4f at RSI start, the pose %s has %.4f: start RSI in the motion's pose",
                    models::axis_name(i), models::to_kuka(i, reported[i]), spec.motion.pose.c_str(),
                    models::to_kuka(i, start[i]));
      throw std::runtime_error(why);
    }
    moved = moved || std::abs(off) > kTolerance;
  }
  if (!moved) return std::nullopt;
  std::vector<double> start_kuka;
  for (int axis : spec.motion.joints) start_kuka.push_back(models::to_kuka(axis, reported[axis]));
  return start_kuka;
}

std::string describe_halt(const SensorClient::Halt& h) {
  char text[300];
  std::snprintf(text, sizeof text,
                "the robot stopped following the commands: it reports %s = %.4f, the commands swept %.4f..%.4f "
                "(widened by the following tolerance)",
                models::axis_name(h.axis), h.reported, h.low, h.high);
  return text;
}

// One drive run: the socket, the lock on the robot, the plan and its client.
class DriveSession {
 public:
  DriveSession(DriveOptions* o, const std::function<void(const rsi::Endpoint&)>& listening)
      : o_(*o),
        robot_(models::load_learner_robot(o->spec.robot_urdf)),
        lock_(lock_options(o->robot)),
        config_(rsi::read_config_or_example(o->config)),
        listen_at_(rsi::Endpoint::parse(o->listen, "--listen")),
        log_(o->log) {
    // `twin plan` holds the target for the settle plus the controller's latency.
    o_.client.settle_cycles = o->settle_cycles + 8;
    make_steps();
    for (size_t k = 0; k < specs_.size(); ++k) plans_.push_back(build_plan(k));
    build_client();
    // Bound once ready to answer: nothing (a flood, a robot early) queues up
    // while the models load and the plan is built.
    socket_ = std::make_unique<rsi::UdpSocket>(listen_at_);
    if (listening) listening(socket_->local());
    measured_ = plans_[0]->start();
    // Room for about an hour of cycles: the answer path does not allocate.
    compute_us_.reserve(1 << 20);
    arrival_us_.reserve(1 << 20);
  }

  void run() {
    rsi::enter_realtime(o_.rt_priority);
    t0_ = Clock::now();
    // Only the robot's own <Rob>s move this deadline: junk and forgers never keep
    // a client waiting for a robot that is gone.
    deadline_ = t0_ + seconds(o_.connect_s);
    while (!client_->stop_sent() && !log_.failed()) {
      if (o_.quit_after > 0 && cycles_ >= o_.quit_after) {
        ended_by_ = "quit after " + std::to_string(cycles_) + " cycles (--quit-after)";
        break;
      }
      const long wait = static_cast<long>(micros(Clock::now(), deadline_));
      if (wait <= 0) {
        ended_by_ = lock_.locked() ? "the robot went silent" : "no robot";
        break;
      }
      rsi::Endpoint from;
      // A timeout or an empty datagram: either way the deadline decides.
      const long got = socket_->receive(in_, rsi::kMaxDatagram, &from, wait);
      rsi::RobotMessage rob;
      if (!robot_message(got, from, &rob)) continue;
      auto arrival = Clock::now();
      if (!lock_.locked()) {
        if (!lock_on(got, from, &rob, &arrival)) continue;
      } else {
        log_robot(got);
      }
      answer(rob, arrival);
    }
    log_.close();
  }

  DriveSummary summary() const;

 private:
  // The motions the session runs: spec's one, or the program's steps that move an
  // axis, each from the target of the one before, held the settle plus its wait
  // (a wait-only step's wait goes to the step before it).
  void make_steps() {
    if (!o_.program) {
      specs_ = {o_.spec};
      holds_ = {o_.client.settle_cycles};
      step_index_ = {0};
      return;
    }
    const sim::MotionProgram& program = *o_.program;
    models::JointVector from = program.start_kuka;
    for (size_t k = 0; k < program.steps.size(); ++k) {
      const int wait = static_cast<int>(std::lround(program.steps[k].wait_s / kRsiCycleS));
      ClosedLoopSpec spec = o_.spec;
      if (!program_step_motion(program, k, from, &spec.motion)) {
        if (!holds_.empty()) holds_.back() += wait;
        continue;
      }
      specs_.push_back(spec);
      holds_.push_back(o_.client.settle_cycles + wait);
      step_index_.push_back(static_cast<int>(k));
      from = program.steps[k].target_kuka;
    }
    if (specs_.empty()) throw std::invalid_argument(program.file + ": steps: no step moves an axis: nothing to drive");
  }
  std::unique_ptr<StreamingPlanner> build_plan(size_t k) {
    return std::make_unique<StreamingPlanner>(robot_, specs_[k], o_.plan_motion(specs_[k]));
  }
  void build_client() {
    std::vector<SensorClient::Step> steps;
    for (size_t k = 0; k < plans_.size(); ++k) steps.push_back({plans_[k].get(), holds_[k]});
    client_ = std::make_unique<SensorClient>(config_, std::move(steps), o_.client);
  }
  DriveStepSummary step_summary(size_t k) const;
  void program_summary(DriveSummary* s) const;
  // The robot's <Rob> of this cycle, when `from` sent it: a parsed message, from
  // the robot's address and port, with an IPOC past the last one.
  bool robot_message(long got, const rsi::Endpoint& from, rsi::RobotMessage* rob) {
    if (got < 0 || lock_.sender(from) != rsi::RobotLock::Verdict::kRobot) return false;
    if (got > static_cast<long>(rsi::kMaxDatagram) || client_->read(std::string_view(in_, got), rob) != rsi::ParseStatus::kOk) {
      ++lock_.counts().unparsed;  // older RSI's empty first packet, or unanswerable: late
      return false;
    }
    return !lock_.locked() || lock_.ipoc(rob->ipoc) == rsi::RobotLock::Verdict::kRobot;
  }
  void log_robot(long got) { log_.add(micros(t0_, Clock::now()) * 1e-6, "<rob", in_, got); }
  // Set-up, once, off the cycle path: the first <Rob> in the motion's pose is the
  // robot's; plan from where it stands. False for a sender in another pose.
  bool lock_on(long got, const rsi::Endpoint& from, rsi::RobotMessage* rob, Clock::time_point* arrival);
  void answer(const rsi::RobotMessage& rob, Clock::time_point arrival) {
    deadline_ = arrival + seconds(o_.silence_s);
    if (cycles_ > 0) arrival_us_.push_back(micros(last_arrival_, arrival));
    last_arrival_ = arrival;
    robot_late_ = static_cast<int>(rob.delay);
    measured_ = reported_pose(rob, measured_);
    const size_t n = client_->answer(rob, out_, sizeof out_);
    socket_->send_to(lock_.robot(), out_, n);
    compute_us_.push_back(micros(arrival, Clock::now()));
    log_.add(micros(t0_, Clock::now()) * 1e-6, "sen>", out_, n);
    ++cycles_;
  }

  DriveOptions& o_;
  const models::RobotDescription robot_;
  rsi::RobotLock lock_;
  const rsi::RsiConfig config_;
  const rsi::Endpoint listen_at_;
  rsi::MessageLog log_;
  std::vector<ClosedLoopSpec> specs_;  // per motion the session runs
  std::vector<int> holds_, step_index_;  // its hold (cycles), its place in the program
  std::vector<std::unique_ptr<StreamingPlanner>> plans_;
  std::unique_ptr<SensorClient> client_;
  std::unique_ptr<rsi::UdpSocket> socket_;
  char in_[rsi::kMaxDatagram + 1], out_[rsi::kMaxDatagram];
  JointVector measured_{};
  int cycles_ = 0, robot_late_ = 0;
  std::vector<double> compute_us_, arrival_us_;
  Clock::time_point t0_{}, deadline_{}, last_arrival_{};
  std::string ended_by_, restart_note_, refused_pose_;
};

bool DriveSession::lock_on(long got, const rsi::Endpoint& from, rsi::RobotMessage* rob, Clock::time_point* arrival) {
  std::optional<std::vector<double>> start_kuka;
  try {
    start_kuka = adopted_start(specs_[0], plans_[0]->start(), reported_pose(*rob, plans_[0]->start()), o_.pose_tolerance);
  } catch (const std::runtime_error& e) {
    refused_pose_ = e.what();
    if (lock_.refuse(from, rob->ipoc) >= kRefusedInARow) throw;
    return false;
  }
  lock_.lock(from, rob->ipoc);
  log_robot(got);
  if (!start_kuka) return true;
  // Only the first motion starts elsewhere: the later ones start at targets.
  specs_[0].motion.start_kuka = *start_kuka;
  client_.reset();
  plans_[0] = build_plan(0);
  build_client();
  restart_note_ = "planned from the robot's pose at RSI start, not --start";
  std::fprintf(stderr, "drive: %s\n", restart_note_.c_str());
  // The robot's <Rob>s that came in meanwhile are past; answer its newest one.
  rsi::Endpoint sender;
  rsi::RobotMessage newer;
  for (long more; (more = socket_->receive(in_, rsi::kMaxDatagram, &sender, 0)) >= 0;)
    if (robot_message(more, sender, &newer)) {
      log_robot(more);
      *rob = newer;
      *arrival = Clock::now();
    }
  return true;
}

DriveSummary DriveSession::summary() const {
  if (!lock_.locked()) {
    // Nothing was answered: a robot in another pose, or none at all.
    if (!refused_pose_.empty()) throw std::runtime_error(refused_pose_);
    char why[160];
    std::snprintf(why, sizeof why, "no robot sent a <Rob> in the motion's pose within %g s (--connect-timeout)",
                  o_.connect_s);
    throw std::runtime_error(why);
  }
  DriveSummary s;
  const bool halted = client_->halt().halted;
  // The motion running when the session ended (a program's last step run).
  const size_t at = client_->step();
  const StreamingPlanner& plan = *plans_[at];
  s.ended_by = ended_by_;
  if (client_->stop_sent()) s.ended_by = halted ? "the robot stopped following" : "motion done";
  for (int axis : specs_[at].motion.joints)
    s.final_error = std::max(s.final_error, std::abs(models::to_kuka(axis, measured_[axis]) -
                                                     models::to_kuka(axis, plan.target()[axis])));
  std::vector<double> jitter;
  for (double a : arrival_us_) jitter.push_back(std::abs(a - 4000));
  s.cycle_us = percentiles(compute_us_);
  s.jitter_us = percentiles(jitter);
  s.reached = client_->stop_sent() && !halted && plan.finished_at() > 0 && s.final_error < kReachedError;
  // The client sees no controlled stop itself: a robot that goes silent before the
  // motion is done, or stops following it, has stopped (a Limiter violation or
  // an RSI timeout on its side).
  if (halted) s.stop_reasons.push_back(describe_halt(client_->halt()));
  if (!client_->stop_sent() && s.ended_by == "the robot went silent")
    s.stop_reasons.push_back("the robot stopped sending before the motion was done");
  s.planner_result = planner::to_string(plan.result());
  s.bounds_error = plan.bounds_failure();
  s.time_ratio = plan.finished_at() > 0 && plan.ptp_time() > 0 ? plan.finished_at() * kRsiCycleS / plan.ptp_time() : 0;
  s.final_position = measured_;
  s.start = plans_[0]->start();
  s.restart = restart_note_;
  s.robot = lock_.robot().str();
  s.cycles = cycles_;
  s.late_packets = robot_late_;
  s.ignored = lock_.counts();
  s.receive_buffer_bytes = socket_->receive_buffer_bytes();
  s.undeclared_values = client_->undeclared_values();
  s.never_received = client_->never_received();
  s.unfilled_receive = client_->unfilled_receive();
  if (o_.program) program_summary(&s);
  return s;
}

DriveStepSummary DriveSession::step_summary(size_t k) const {
  const StreamingPlanner& plan = *plans_[k];
  const SensorClient::StepEnd& end = client_->step_ends()[k];
  DriveStepSummary step;
  step.step = step_index_[k] + 1;
  step.axes = specs_[k].motion.joints;
  step.target = plan.target();
  step.run = k <= client_->step();
  step.reached = end.reached;
  step.ptp_time = plan.ptp_time();
  step.planner_result = planner::to_string(plan.result());
  if (plan.finished_at() > 0) {
    step.time_to_target = plan.finished_at() * kRsiCycleS;
    step.time_ratio = step.ptp_time > 0 ? step.time_to_target / step.ptp_time : 0;
  }
  // A step that ended: the robot's report at its end; the one running when the
  // session ended: its last report; one never run: nothing.
  if (end.ended)
    for (int i = 0; i < kAxes; ++i) step.final_position[i] = models::from_kuka(i, end.reported_kuka[i]);
  else if (step.run)
    step.final_position = measured_;
  if (step.run)
    for (int axis : step.axes)
      step.final_error = std::max(step.final_error, std::abs(models::to_kuka(axis, step.final_position[axis]) -
                                                             models::to_kuka(axis, plan.target()[axis])));
  return step;
}

// Every step's summary and the totals; the program is reached only when every
// step is, by the robot's own reports.
void DriveSession::program_summary(DriveSummary* s) const {
  s->program = o_.program->file;
  std::array<bool, kAxes> moving{};
  for (const ClosedLoopSpec& spec : specs_)
    for (int axis : spec.motion.joints) moving[axis] = true;
  for (int i = 0; i < kAxes; ++i)
    if (moving[i]) s->program_axes.push_back(i);
  bool all = client_->stop_sent() && !client_->halt().halted;
  for (size_t k = 0; k < plans_.size(); ++k) {
    DriveStepSummary step = step_summary(k);
    all = all && step.reached;
    if (step.run && !step.reached) {
      step.stop_reasons = s->stop_reasons;
      char why[200];
      std::snprintf(why, sizeof why, "step %d of %zu NOT reached (final error %.2e deg or mm, planner %s): the program "
                    "ended there", step.step, o_.program->steps.size(), step.final_error, step.planner_result.c_str());
      if (client_->stop_sent() && !client_->halt().halted) s->ended_by = why;
    }
    s->planned_s += step.time_to_target;
    if (step.run) s->ptp_s += step.ptp_time;
    s->steps.push_back(step);
  }
  s->reached = all;
  if (all) s->ended_by = "program done";
  // A program cut short has no time ratio: its planned time covers fewer steps.
  s->time_ratio = s->ptp_s > 0 && all ? s->planned_s / s->ptp_s : 0;
  s->controller_program_s = o_.program_yardstick_s;
  s->program_time_ratio = s->controller_program_s > 0 && all ? s->planned_s / s->controller_program_s : 0;
}

}  // namespace

void DriveOptions::check() const {
  if (!plan_motion) throw std::invalid_argument("drive: no plan_motion: the client cannot tell where the motion goes");
  if (quit_after < 0) throw std::invalid_argument("--quit-after: expected >= 0 cycles");
  if (!(silence_s > 0 && silence_s <= 3600)) throw std::invalid_argument("--silence: expected 0 < s <= 3600");
  if (!(connect_s > 0 && connect_s <= 86400)) throw std::invalid_argument("--connect-timeout: expected 0 < s <= 86400");
  if (!(pose_tolerance > 0 && pose_tolerance <= 10)) throw std::invalid_argument("--pose-tolerance: expected 0 < deg <= 10");
  lock_options(this->robot);
  rsi::Endpoint::parse(listen, "--listen");
  rsi::read_config_or_example(config);
}

DriveSummary run_drive(DriveOptions options, const std::function<void(const rsi::Endpoint&)>& listening) {
  options.check();
  DriveSession session(&options, listening);
  session.run();
  return session.summary();
}

std::string describe(const DriveSummary& s) {
  char line[512];
  std::snprintf(line, sizeof line,
                "drive: %s, %d cycles, %d late packets (robot's count), answer p99 %.1f us, arrival jitter p99 %.1f us; %s",
                s.reached ? "reached" : "NOT reached", s.cycles, s.late_packets, s.cycle_us.p99, s.jitter_us.p99,
                s.ended_by.c_str());
  std::string text = line;
  if (!s.never_received.empty()) text += "\n  declared, never sent by the robot: " + rsi::join(s.never_received);
  if (!s.unfilled_receive.empty()) text += "\n  declared, sent as 0 (the client has no data for them): " + rsi::join(s.unfilled_receive);
  if (s.undeclared_values > 0) text += "\n  undeclared values ignored: " + std::to_string(s.undeclared_values);
  for (const DriveStepSummary& step : s.steps) {
    if (!step.run) std::snprintf(line, sizeof line, "\n  step %d (%s): not run", step.step, axes_list(step.axes).c_str());
    else
      std::snprintf(line, sizeof line, "\n  step %d (%s): %s, %zu stops, %.3f s = %.4fx the controller's PTP; final error %.1e%s%s",
                    step.step, axes_list(step.axes).c_str(), step.reached ? "reached" : "NOT reached",
                    step.stop_reasons.size(), step.time_to_target, step.time_ratio, step.final_error,
                    step.stop_reasons.empty() ? "" : ": ", step.stop_reasons.empty() ? "" : step.stop_reasons[0].c_str());
    text += line;
  }
  if (!s.program.empty()) {
    std::snprintf(line, sizeof line,
                  "\nprogram %s (%s): %s, %zu stops; %.3f s planned = %.4fx the controller's PTPs at 100 %%, %.4fx its own "
                  "run of the program (%.3f s)",
                  s.program.c_str(), axes_list(s.program_axes).c_str(), s.reached ? "reached" : "NOT reached",
                  s.stop_reasons.size(), s.planned_s, s.time_ratio, s.program_time_ratio, s.controller_program_s);
    text += line;
  }
  return text;
}

namespace {

nlohmann::json to_json(const DriveStepSummary& s) {
  nlohmann::json axes = nlohmann::json::array();
  for (int axis : s.axes)
    axes.push_back({{"axis", models::axis_name(axis)},
                    {"target", models::to_kuka(axis, s.target[axis])},
                    {"final", models::to_kuka(axis, s.final_position[axis])},
                    {"error", std::abs(models::to_kuka(axis, s.final_position[axis]) - models::to_kuka(axis, s.target[axis]))}});
  return {{"step", s.step},
          {"run", s.run},
          {"reached", s.reached},
          {"stops", s.stop_reasons.size()},
          {"stop_reasons", s.stop_reasons},
          {"planner_result", s.planner_result},
          {"time_to_target", s.time_to_target},
          {"ptp_time", s.ptp_time},
          {"time_ratio", s.time_ratio},
          {"final_error", s.final_error},
          {"axes", axes}};
}

nlohmann::json base_json(const DriveSummary& s) {
  const rsi::RobotLock::Counts& ignored = s.ignored;
  return {{"reached", s.reached},
          {"stops", s.stop_reasons.size()},
          {"stop_reasons", s.stop_reasons},
          {"planner_result", s.planner_result},
          {"bounds_error", s.bounds_error},
          {"time_ratio", s.time_ratio},
          {"final_error", s.final_error},
          {"final_position", kuka_pose(s.final_position)},
          {"start", kuka_pose(s.start)},
          {"restart", s.restart},
          {"robot", s.robot},
          {"cycles", s.cycles},
          {"late_packets", s.late_packets},
          {"ignored_datagrams", ignored.ignored()},
          {"receive_buffer_bytes", s.receive_buffer_bytes},
          {"ignored",
           {{"other_sender", ignored.other_sender},
            {"stale_ipoc", ignored.stale_ipoc},
            {"not_allowed", ignored.not_allowed},
            {"unparsed", ignored.unparsed},
            {"not_in_pose", ignored.not_in_pose}}},
          {"undeclared_values", s.undeclared_values},
          {"never_received", s.never_received},
          {"unfilled_receive", s.unfilled_receive},
          {"cycle_us_p50", s.cycle_us.p50},
          {"cycle_us_p99", s.cycle_us.p99},
          {"cycle_us_max", s.cycle_us.max},
          {"cycle_jitter_us_p50", s.jitter_us.p50},
          {"cycle_jitter_us_p99", s.jitter_us.p99},
          {"cycle_jitter_us_max", s.jitter_us.max},
          {"ended_by", s.ended_by}};
}

}  // namespace

nlohmann::json to_json(const DriveSummary& s) {
  nlohmann::json j = base_json(s);
  if (s.program.empty()) return j;
  nlohmann::json axes = nlohmann::json::array(), steps = nlohmann::json::array();
  for (int axis : s.program_axes) axes.push_back(models::axis_name(axis));
  for (const DriveStepSummary& step : s.steps) steps.push_back(to_json(step));
  j.update({{"program", s.program},
            {"axes", axes},
            {"steps", steps},
            {"planned_s", s.planned_s},
            {"ptp_s", s.ptp_s},
            {"controller_program_s", s.controller_program_s},
            {"program_time_ratio", s.program_time_ratio}});
  return j;
}

}  // namespace twin::app
