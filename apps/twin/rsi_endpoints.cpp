// twin serve (the fake robot: the twin behind the RSI protocol) and twin drive
// (the sensor client a user deploys: the planner answering each <Rob>).
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "twin/closed_loop/closed_loop.hpp"
#include "commands.hpp"
#include "rsi_endpoints.hpp"
#include "twin/closed_loop/sensor_client.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/rsi/config.hpp"
#include "twin/rsi/message.hpp"
#include "twin/rsi/robot_lock.hpp"
#include "twin/rsi/udp.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {
namespace {

using Clock = std::chrono::steady_clock;
using models::JointVector;
using models::kAxes;

double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}


// A late answer at speed is a controlled stop (HOLDON halts the command), so an
// endpoint that shares its cores runs at a real-time priority, its memory locked
// (no page faults mid-cycle), as a sensor PC does. 0 leaves the process as it is.
void enter_realtime(int priority) {
  if (priority == 0) return;
  if (priority < 1 || priority > 99) throw std::invalid_argument("--rt-priority: expected 1..99 (0 = off)");
  sched_param param{};
  param.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &param) != 0)
    throw std::runtime_error(std::string("--rt-priority: SCHED_FIFO refused (") + std::strerror(errno) +
                             "; needs root or CAP_SYS_NICE)");
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
    throw std::runtime_error(std::string("--rt-priority: cannot lock memory (") + std::strerror(errno) + ")");
}

// Appends every exchanged datagram to a log (one line each: time, direction, text).
class MessageLog {
 public:
  explicit MessageLog(const std::string& path) : file_(path.empty() ? nullptr : std::fopen(path.c_str(), "w")) {
    if (!path.empty() && !file_) throw std::runtime_error(path + ": cannot write the message log");
  }
  ~MessageLog() {
    if (file_) std::fclose(file_);
  }
  void add(double t, const char* direction, const char* data, size_t n) {
    if (file_) std::fprintf(file_, "%.6f %s %.*s\n", t, direction, static_cast<int>(n), data);
  }

 private:
  std::FILE* file_;
};


}  // namespace

nlohmann::json run_serve(const ServeOptions& o) {
  const rsi::RsiConfig config = rsi::read_config_or_example(o.config);
  const rsi::Layout layout(config);
  const rsi::Endpoint sensor = rsi::Endpoint::parse(o.sensor, "--sensor");
  rsi::UdpSocket socket(rsi::Endpoint::parse(o.bind, "--bind"));
  if (o.timeout < 1) throw std::invalid_argument("--timeout: expected >= 1 late packets");
  const models::RobotDescription robot = models::load_default_robot();
  JointVector start, target;
  sim::validate(robot, o.motion.spec, &start, &target);
  const models::Payload payload = models::barbell_payload(o.motion.spec.payload_kg, o.motion.spec.disc_offset_m);
  sim::Truth truth(sim::parse_truth(o.motion.spec.limiter, "--limiter"), robot, payload);
  sim::RsiModeOptions rsi_options;
  rsi_options.seed = o.motion.spec.seed;
  rsi_options.monitor_jitter = o.jitter;
  truth.apply(&rsi_options);  // a cell's jitter and latency
  sim::RsiController controller(truth.twin(), truth.limiter(), rsi_options);
  controller.start(start);
  MessageLog log(o.log);
  enter_realtime(o.rt_priority);

  std::uint64_t ipoc = 1000;
  JointVector correction{}, total_kuka{};
  int late = 0, late_in_a_row = 0, ignored = 0, cycles = 0;
  // The robot's own clock: cycles that began over 1 ms after their tick (this
  // process was not scheduled), which a real controller never has.
  int overruns = 0;
  double worst_overrun_us = 0;
  std::string ended_by = "max cycles";
  std::vector<std::string> stops;
  char out[rsi::kMaxDatagram], in[rsi::kMaxDatagram + 1];
  timespec tick;
  clock_gettime(CLOCK_MONOTONIC, &tick);
  const auto t0 = Clock::now();
  while (cycles < o.max_cycles) {
    // The robot's state, as RSI reports it.
    rsi::RobotMessage rob;
    const JointVector q = controller.measured_position();
    const sim::CycleSetpoint& sp = controller.last_setpoint();
    for (int i = 0; i < 6; ++i) {
      rob.aipos.v[i] = models::to_kuka(i, q[i]);
      rob.aspos.v[i] = models::to_kuka(i, sp.at(i, sp.pieces * sp.piece_duration).q);
    }
    rob.eipos.v[0] = models::to_kuka(models::kE1, q[models::kE1]);
    const Eigen::Isometry3d flange = models::flange_pose_dh(q);
    const Eigen::Vector3d zyx = flange.rotation().eulerAngles(2, 1, 0) * 180 / M_PI;
    for (int k = 0; k < 3; ++k) {
      rob.rist.v[k] = flange.translation()[k] * 1000;
      rob.rist.v[3 + k] = zyx[k];  // KUKA's A, B, C: rotations about Z, Y, X
    }
    rob.rsol = rob.rist;
    rob.delay = late;
    rob.ipoc = ipoc;
    const size_t n = layout.write_robot(rob, out, sizeof out);
    socket.send_to(sensor, out, n);
    log.add(micros(t0, Clock::now()) * 1e-6, "rob>", out, n);

    // The reply of this cycle: from the sensor, with this IPOC, before the deadline.
    bool answered = false, stop_flag = false;
    rsi::SensorMessage sen;
    const auto deadline = Clock::now() + (o.lockstep ? std::chrono::seconds(5) : std::chrono::microseconds(3800));
    while (!answered) {
      const long wait = static_cast<long>(micros(Clock::now(), deadline));
      if (wait <= 0) break;
      rsi::Endpoint from;
      const long got = socket.receive(in, rsi::kMaxDatagram, &from, wait);
      if (got <= 0) break;
      if (!(from == sensor)) {
        ++ignored;  // a third address never moves the robot
        continue;
      }
      log.add(micros(t0, Clock::now()) * 1e-6, "<sen", in, std::min<size_t>(got, rsi::kMaxDatagram));
      if (got > static_cast<long>(rsi::kMaxDatagram)) continue;
      if (rsi::parse_sensor_message(std::string_view(in, got), config.sentype, &sen) != rsi::ParseStatus::kOk) continue;
      if (sen.ipoc != ipoc) continue;  // a stale or wrong IPOC is a late packet
      answered = true;
      stop_flag = sen.stop;
    }
    if (answered) {
      late_in_a_row = 0;
      if (stop_flag) {
        ended_by = "client stop";
        break;
      }
      for (int i = 0; i < kAxes; ++i) {
        const double value = i < 6 ? sen.ak.v[i] : sen.ek.v[0];
        const double unit = i < 6 ? 1 : 1000;  // the limits are deg; E1's are mm, x1000
        // The correction so far, KUKA units from the pose at RSI start: #ABSOLUTE
        // sends it, #RELATIVE adds to it. AXISCORR clamps the sum, AXISCORRMON watches it.
        total_kuka[i] = std::clamp(o.relative ? total_kuka[i] + value : value, -o.corr_limit_deg * unit,
                                   o.corr_limit_deg * unit);
        if (std::abs(total_kuka[i]) > o.max_correction_deg * unit) {
          stops.push_back(std::string("AXISCORRMON: ") + models::axis_name(i) + " correction " +
                          std::to_string(total_kuka[i]) + " beyond its maximum");
          ended_by = "AXISCORRMON";
        }
        correction[i] = models::from_kuka(i, models::to_kuka(i, start[i]) + total_kuka[i]) - start[i];
      }
      if (ended_by == "AXISCORRMON") break;
    } else {
      ++late;
      if (++late_in_a_row >= o.timeout) {
        stops.push_back("RSI timeout: " + std::to_string(late_in_a_row) + " late packets in a row");
        ended_by = "timeout";
        break;
      }
      // HOLDON: the last correction stays.
    }
    controller.cycle(correction);
    ++cycles;
    ipoc += 4;
    if (controller.stopped()) {
      while (controller.state() != sim::RsiState::kStopped && cycles < o.max_cycles) {
        controller.cycle(correction);
        ++cycles;
      }
      std::string reason = controller.stop().describe();
      // Why a commanded motion halts at speed: the sensor stopped answering.
      if (late_in_a_row > 0)
        reason += " (HOLDON held the last correction through " + std::to_string(late_in_a_row) + " late packets)";
      stops.push_back(reason);
      ended_by = "controlled stop";
      break;
    }
    if (!o.lockstep) {
      tick.tv_nsec += 4000000;
      if (tick.tv_nsec >= 1000000000) tick.tv_nsec -= 1000000000, ++tick.tv_sec;
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &tick, nullptr);
      timespec now;
      clock_gettime(CLOCK_MONOTONIC, &now);
      const double behind_us = (now.tv_sec - tick.tv_sec) * 1e6 + (now.tv_nsec - tick.tv_nsec) * 1e-3;
      if (behind_us > 1000) ++overruns;
      worst_overrun_us = std::max(worst_overrun_us, behind_us);
    }
  }
  const nlohmann::json summary = {{"cycles", cycles},          {"late_packets", late},
                                  {"robot_overruns", overruns}, {"robot_worst_overrun_us", worst_overrun_us},
                                  {"ignored_datagrams", ignored}, {"stops", stops.size()},
                                  {"stop_reasons", stops},     {"ended_by", ended_by},
                                  {"final_position", kuka_pose(controller.measured_position())},
                                  {"sensor", sensor.str()},    {"lockstep", o.lockstep}};
  return summary;
}


namespace {

// The moving axes as the robot reports them at RSI start, when they are not where
// --start says (further than the final-error target): the motion then starts from
// there, as a client restarted mid-motion must, or one on a cell that stands
// elsewhere. The other axes must be in the motion's pose; throws naming the axis.
std::optional<std::vector<double>> adopted_start(const ClosedLoopSpec& spec, const JointVector& start,
                                                 const JointVector& reported) {
  constexpr double kTolerance = 1e-3;  // deg or mm
  bool moved = false;
  std::vector<double> start_kuka;
  for (int i = 0; i < kAxes; ++i) {
    const double off = models::to_kuka(i, reported[i]) - models::to_kuka(i, start[i]);
    const bool moving = std::find(spec.motion.joints.begin(), spec.motion.joints.end(), i) != spec.motion.joints.end();
    if (!moving && std::abs(off) > kTolerance) {
      char why[200];
      std::snprintf(why, sizeof why, "the robot reports %s = %.4f at RSI start, the pose %s has %.4f: start RSI in the motion's pose",
                    models::axis_name(i), models::to_kuka(i, reported[i]), spec.motion.pose.c_str(),
                    models::to_kuka(i, start[i]));
      throw std::runtime_error(why);
    }
    moved = moved || std::abs(off) > kTolerance;
  }
  if (!moved) return std::nullopt;
  for (int axis : spec.motion.joints) start_kuka.push_back(models::to_kuka(axis, reported[axis]));
  return start_kuka;
}

}  // namespace

namespace {

// A <Rob> sender that keeps standing in another pose: a robot, not noise.
constexpr int kRefusedInARow = 25;

rsi::RobotLock::Options lock_options(const std::string& robot) {
  rsi::RobotLock::Options options;
  if (!robot.empty())
    options.allowed = rsi::Endpoint::parse(robot.find(':') == std::string::npos ? robot + ":0" : robot, "--robot");
  return options;
}

std::string describe_halt(const SensorClient::Halt& h) {
  char text[300];
  std::snprintf(text, sizeof text,
                "the robot stopped following the commands: it reports %s = %.4f, the commands swept %.4f..%.4f "
                "(widened by the following tolerance)",
                models::axis_name(h.axis), h.reported, h.low, h.high);
  return text;
}

}  // namespace

nlohmann::json run_drive(DriveOptions* o, const std::function<void(const rsi::Endpoint&)>& listening) {
  finish_motion_options(&o->motion);
  o->spec.motion = o->motion.spec;
  validate(o->spec, models::load_default_robot());
  if (o->quit_after < 0) throw std::invalid_argument("--quit-after: expected >= 0 cycles");
  if (!(o->silence_s > 0 && o->silence_s <= 3600)) throw std::invalid_argument("--silence: expected 0 < s <= 3600");
  if (!(o->connect_s > 0 && o->connect_s <= 86400))
    throw std::invalid_argument("--connect-timeout: expected 0 < s <= 86400");
  rsi::RobotLock lock(lock_options(o->robot));
  const rsi::RsiConfig config = rsi::read_config_or_example(o->config);
  const rsi::Endpoint listen_at = rsi::Endpoint::parse(o->listen, "--listen");
  ensure_models(o->spec);
  const models::RobotDescription robot = models::load_default_robot();
  auto plan = std::make_unique<StreamingPlanner>(robot, o->spec);
  SensorClient::Options client_options;
  client_options.relative = o->relative;
  client_options.settle_cycles = o->settle_cycles + 8;  // + the controller's latency
  client_options.following = o->following;
  auto client = std::make_unique<SensorClient>(config, plan.get(), client_options);
  MessageLog log(o->log);
  // Bound once ready to answer: nothing (a flood, a robot early) queues up
  // while the models load and the plan is built.
  rsi::UdpSocket socket(listen_at);
  if (listening) listening(socket.local());
  char in[rsi::kMaxDatagram + 1], out[rsi::kMaxDatagram];
  JointVector measured = plan->start();
  int cycles = 0, robot_late = 0;
  std::vector<double> compute_us, arrival_us;
  // Room for about an hour of cycles: the answer path does not allocate.
  compute_us.reserve(1 << 20);
  arrival_us.reserve(1 << 20);
  Clock::time_point last_arrival{};
  std::string ended_by, restart_note, refused_pose;
  const auto seconds = [](double s) { return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s)); };
  enter_realtime(o->rt_priority);
  const auto t0 = Clock::now();
  // Only the robot's own <Rob>s move this deadline: junk and forgers never keep
  // a client waiting for a robot that is gone.
  auto deadline = t0 + seconds(o->connect_s);
  // The robot's <Rob> of this cycle, when `from` sent it: a parsed message, from
  // the robot's address and port, with an IPOC past the last one.
  const auto robot_message = [&](long got, const rsi::Endpoint& from, rsi::RobotMessage* rob) {
    if (got <= 0 || lock.sender(from) != rsi::RobotLock::Verdict::kRobot) return false;
    if (got > static_cast<long>(rsi::kMaxDatagram) ||
        rsi::parse_robot_message(std::string_view(in, got), rob) != rsi::ParseStatus::kOk) {
      ++lock.counts().unparsed;  // older RSI's empty first packet, or unanswerable: late
      return false;
    }
    return !lock.locked() || lock.ipoc(rob->ipoc) == rsi::RobotLock::Verdict::kRobot;
  };
  const auto log_robot = [&](long got) { log.add(micros(t0, Clock::now()) * 1e-6, "<rob", in, got); };
  while (!client->stop_sent()) {
    if (o->quit_after > 0 && cycles >= o->quit_after) {
      ended_by = "quit after " + std::to_string(cycles) + " cycles (--quit-after)";
      break;
    }
    const long wait = static_cast<long>(micros(Clock::now(), deadline));
    if (wait <= 0) {
      ended_by = lock.locked() ? "the robot went silent" : "no robot";
      break;
    }
    rsi::Endpoint from;
    // 0 is a timeout or an empty datagram: either way the deadline decides.
    const long got = socket.receive(in, rsi::kMaxDatagram, &from, wait);
    rsi::RobotMessage rob;
    if (!robot_message(got, from, &rob)) continue;
    auto arrival = Clock::now();
    if (!lock.locked()) {
      // Set-up, once, off the cycle path: the first <Rob> in the motion's pose
      // is the robot's; plan from where it stands.
      std::optional<std::vector<double>> start_kuka;
      try {
        start_kuka = adopted_start(o->spec, plan->start(), reported_pose(rob, plan->start()));
      } catch (const std::runtime_error& e) {
        refused_pose = e.what();
        if (lock.refuse(from, rob.ipoc) >= kRefusedInARow) throw;
        continue;
      }
      lock.lock(from, rob.ipoc);
      log_robot(got);
      if (start_kuka) {
        o->spec.motion.start_kuka = *start_kuka;
        client.reset();
        plan = std::make_unique<StreamingPlanner>(robot, o->spec);
        client = std::make_unique<SensorClient>(config, plan.get(), client_options);
        restart_note = "planned from the robot's pose at RSI start, not --start";
        std::fprintf(stderr, "drive: %s\n", restart_note.c_str());
        // The robot's <Rob>s that came in meanwhile are past; answer its newest one.
        rsi::RobotMessage newer;
        for (long more; (more = socket.receive(in, rsi::kMaxDatagram, &from, 0)) > 0;)
          if (robot_message(more, from, &newer)) {
            log_robot(more);
            rob = newer;
            arrival = Clock::now();
          }
      }
    } else {
      log_robot(got);
    }
    deadline = arrival + seconds(o->silence_s);
    if (cycles > 0) arrival_us.push_back(micros(last_arrival, arrival));
    last_arrival = arrival;
    robot_late = static_cast<int>(rob.delay);
    measured = reported_pose(rob, measured);
    const size_t n = client->answer(rob, out, sizeof out);
    socket.send_to(lock.robot(), out, n);
    compute_us.push_back(micros(arrival, Clock::now()));
    log.add(micros(t0, Clock::now()) * 1e-6, "sen>", out, n);
    ++cycles;
  }
  if (!lock.locked()) {
    // Nothing was answered: a robot in another pose, or none at all.
    if (!refused_pose.empty()) throw std::runtime_error(refused_pose);
    char why[160];
    std::snprintf(why, sizeof why, "no robot sent a <Rob> in the motion's pose within %g s (--connect-timeout)",
                  o->connect_s);
    throw std::runtime_error(why);
  }
  const bool halted = client->halt().halted;
  if (client->stop_sent()) ended_by = halted ? "the robot stopped following" : "motion done";
  const JointVector& target = plan->target();
  double final_error = 0;
  for (int axis : o->spec.motion.joints)
    final_error = std::max(final_error, std::abs(models::to_kuka(axis, measured[axis]) - models::to_kuka(axis, target[axis])));
  std::vector<double> jitter;
  for (double a : arrival_us) jitter.push_back(std::abs(a - 4000));
  const Percentiles c = percentiles(compute_us), j = percentiles(jitter);
  const bool reached = client->stop_sent() && !halted && plan->finished_at() > 0 && final_error < 1e-3;
  // The client sees no controlled stop itself: a robot that goes silent before the
  // motion is done, or stops following it, has stopped (a Limiter violation or
  // an RSI timeout on its side).
  nlohmann::json stop_reasons = nlohmann::json::array();
  if (halted) stop_reasons.push_back(describe_halt(client->halt()));
  if (!client->stop_sent() && ended_by == "the robot went silent")
    stop_reasons.push_back("the robot stopped sending before the motion was done");
  const rsi::RobotLock::Counts& ignored = lock.counts();
  const nlohmann::json summary = {
      {"reached", reached},
      {"stops", stop_reasons.size()},
      {"stop_reasons", stop_reasons},
      {"planner_result", planner::to_string(plan->result())},
      {"time_ratio", plan->finished_at() > 0 ? plan->finished_at() * 0.004 / plan->ptp_time() : 0},
      {"final_error", final_error},
      {"final_position", kuka_pose(measured)},
      {"start", kuka_pose(plan->start())},
      {"restart", restart_note},
      {"robot", lock.robot().str()},
      {"cycles", cycles},
      {"late_packets", robot_late},
      {"ignored_datagrams", ignored.ignored()},
      {"ignored",
       {{"other_sender", ignored.other_sender},
        {"stale_ipoc", ignored.stale_ipoc},
        {"not_allowed", ignored.not_allowed},
        {"unparsed", ignored.unparsed},
        {"not_in_pose", ignored.not_in_pose}}},
      {"cycle_us_p50", c.p50},
      {"cycle_us_p99", c.p99},
      {"cycle_us_max", c.max},
      {"cycle_jitter_us_p50", j.p50},
      {"cycle_jitter_us_p99", j.p99},
      {"cycle_jitter_us_max", j.max},
      {"ended_by", ended_by}};
  return summary;
}

void add_closed_loop_options(CLI::App* cmd, ClosedLoopSpec* spec, bool with_q2);

void register_rsi_endpoints(CLI::App& app) {
  {
    auto* cmd = app.add_subcommand("serve", "the fake robot: the twin behind the RSI protocol (sends <Rob> every 4 ms)");
    auto* o = new ServeOptions;
    cmd->add_option("--config", o->config, "RSI Ethernet config XML (default: the shipped example, built in)");
    cmd->add_option("--sensor", o->sensor, "the sensor's ADDR:PORT (where <Rob> goes)")->required();
    cmd->add_option("--bind", o->bind, "this robot's own ADDR:PORT")->capture_default_str();
    add_motion_options(cmd, &o->motion, kWithSeed | kWithLimiter | kWithTruth);
    cmd->add_flag("--lockstep", o->lockstep, "wait for each reply instead of the 4 ms wall clock (same results, faster)");
    cmd->add_flag("--relative", o->relative, "corrections relative to the previous cycle (RSI_ON #RELATIVE)");
    cmd->add_option("--timeout", o->timeout, "late packets in a row before the RSI timeout")->capture_default_str();
    cmd->add_option("--corr-limit", o->corr_limit_deg, "AXISCORR: corrections clamped to +-this, deg (E1: x1000 mm)")
        ->capture_default_str();
    cmd->add_option("--max-correction", o->max_correction_deg, "AXISCORRMON: RSI stops beyond this, deg (E1: x1000 mm)")
        ->capture_default_str();
    cmd->add_option("--max-cycles", o->max_cycles, "end after this many cycles")->capture_default_str();
    cmd->add_option("--jitter", o->jitter, "relative jitter of the limit monitor")->capture_default_str();
    cmd->add_option("--rt-priority", o->rt_priority, "run the cycle at this SCHED_FIFO priority, memory locked (0 = off)")
        ->capture_default_str();
    cmd->add_option("--log", o->log, "log every exchanged message to this file");
    cmd->add_flag("--json", o->json, "print one JSON summary line last");
    cmd->callback([o] {
      guarded("serve", [&] {
        finish_motion_options(&o->motion);
        const nlohmann::json summary = run_serve(*o);
        if (o->json) {
          std::cout << summary.dump() << std::endl;
          return;
        }
        std::printf("serve: %d cycles, %d late packets, %d ignored datagrams, ended by %s%s%s\n",
                    summary["cycles"].get<int>(), summary["late_packets"].get<int>(),
                    summary["ignored_datagrams"].get<int>(), summary["ended_by"].get<std::string>().c_str(),
                    summary["stops"].get<int>() ? ": " : "",
                    summary["stops"].get<int>() ? summary["stop_reasons"][0].get<std::string>().c_str() : "");
      });
    });
  }
  {
    auto* cmd = app.add_subcommand("drive", "the sensor client: answers each <Rob> with the planner's next correction");
    auto* o = new DriveOptions;
    cmd->add_option("--config", o->config, "the cell's RSI Ethernet config XML (default: the shipped example, built in)");
    cmd->add_option("--listen", o->listen, "ADDR:PORT to bind (the config's IP_NUMBER:PORT on a cell)")->required();
    add_motion_options(cmd, &o->motion, kMotionOnly);
    add_closed_loop_options(cmd, &o->spec, true);
    cmd->add_flag("--relative", o->relative, "corrections relative to the previous (RSI_ON #RELATIVE)");
    cmd->add_option("--settle", o->settle_cycles, "cycles to hold the target before sending Stop")->capture_default_str();
    cmd->add_option("--robot", o->robot,
                    "the robot's ADDR or ADDR:PORT; only it is answered (default: the first sender in the motion's pose)");
    cmd->add_option("--silence", o->silence_s, "s without a <Rob> from the robot before it counts as stopped")
        ->capture_default_str();
    cmd->add_option("--connect-timeout", o->connect_s, "s to wait for the robot's first <Rob> in the motion's pose")
        ->capture_default_str();
    cmd->add_option("--follow-tolerance", o->following.tolerance,
                    "deg (E1: mm) the robot may lag outside the range of the recent commands before it counts as stopped")
        ->capture_default_str();
    cmd->add_option("--follow-window", o->following.window_cycles, "cycles of commands the robot's pose is checked against")
        ->capture_default_str();
    cmd->add_option("--rt-priority", o->rt_priority, "answer at this SCHED_FIFO priority, memory locked (0 = off)")
        ->capture_default_str();
    cmd->add_option("--quit-after", o->quit_after, "stop answering after this many cycles, sending no Stop (a crash)");
    cmd->add_option("--log", o->log, "log every exchanged message to this file");
    cmd->add_flag("--json", o->json, "print one JSON summary line last");
    cmd->callback([o] {
      guarded("drive", [&] {
        const nlohmann::json summary = run_drive(o);
        if (o->json) {
          std::cout << summary.dump() << std::endl;
          return;
        }
        std::printf("drive: %s, %d cycles, %d late packets (robot's count), answer p99 %.1f us, arrival jitter p99 "
                    "%.1f us; %s\n",
                    summary["reached"].get<bool>() ? "reached" : "NOT reached", summary["cycles"].get<int>(),
                    summary["late_packets"].get<int>(), summary["cycle_us_p99"].get<double>(),
                    summary["cycle_jitter_us_p99"].get<double>(), summary["ended_by"].get<std::string>().c_str());
      });
    });
  }
}

}  // namespace twin::app
