// The closed loop: planners streaming into the emulated KR C4 in RSI mode, the
// twin's reference Limiter as the truth and its monitor stopping what exceeds it.
#include <gtest/gtest.h>

#include "allocation_counter.hpp"
#include "twin/closed_loop/closed_loop.hpp"
#include "mujoco_test_env.hpp"
#include "twin/closed_loop/sensor_client.hpp"
#include "twin/closed_loop/fake_robot.hpp"
#include "twin/closed_loop/thesis_tables.hpp"
#include "twin/sim/truth.hpp"
#include "twin/models/inverse_kinematics.hpp"

namespace twin::app {
namespace {

class ClosedLoop : public twin::testing::MujocoTest {
 protected:
  static const models::RobotDescription& robot() {
    static const models::RobotDescription r = models::load_default_robot();
    return r;
  }
  static ClosedLoopSpec motion(std::vector<int> joints, const std::string& pose, double payload, std::uint64_t seed) {
    ClosedLoopSpec spec;
    spec.motion.joints = std::move(joints);
    spec.motion.pose = pose;
    spec.motion.payload_kg = payload;
    spec.motion.seed = seed;
    spec.bounds = BoundsKind::kOracle;
    return spec;
  }
};

TEST_F(ClosedLoop, SafeBrakeReachesTheTargetWithoutStopsNearThePtpTime) {
  for (const auto& [axis, pose, payload] : {std::tuple{0, "transp", 76.0}, std::tuple{1, "conf1", 6.0},
                                           std::tuple{2, "conf2", 176.0}, std::tuple{6, "shorter", 76.0}}) {
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      const ClosedLoopResult r = run_closed_loop(robot(), motion({axis}, pose, payload, seed));
      SCOPED_TRACE(std::string(models::axis_name(axis)) + " " + pose);
      EXPECT_TRUE(r.reached) << r.planner_result;
      EXPECT_TRUE(r.stops.empty()) << (r.stops.empty() ? "" : r.stops[0].describe());
      EXPECT_LT(r.final_error, 1e-3);
      EXPECT_LE(r.time_ratio, 1.05);
      EXPECT_LT(r.max_limit_ratio, 1.0) << r.max_limit;
      if (seed == 1)
        std::printf("[ measured ] safe-brake, oracle, %s %s %.0f kg: time ratio %.4f, final error %.1e, limit ratio %.4f\n",
                    models::axis_name(axis), pose, payload, r.time_ratio, r.final_error, r.max_limit_ratio);
    }
  }
}

TEST_F(ClosedLoop, SynchronizedMultiAxisMotions) {
  ClosedLoopSpec spec = motion({0, 1, 2}, "transp", 76, 1);
  spec.motion.target_kuka = {60, -100, 100};
  ClosedLoopResult r = run_closed_loop(robot(), spec);
  std::printf("[ measured ] safe-brake, A1+A2+A3: reached %d, time ratio %.4f to the controller's multi-axis PTP\n",
              r.reached, r.time_ratio);
  EXPECT_TRUE(r.reached) << r.planner_result;
  EXPECT_TRUE(r.stops.empty());
  EXPECT_LE(r.time_ratio, 1.10);
  spec = motion({0, 1, 2, 3, 4, 5, 6}, "transp", 176, 2);
  spec.motion.target_kuka = {0, -100, 90, -90, -60, 90, -3000};
  r = run_closed_loop(robot(), spec);
  std::printf("[ measured ] safe-brake, all 7 axes: reached %d, time ratio %.4f\n", r.reached, r.time_ratio);
  EXPECT_TRUE(r.reached) << r.planner_result;
  EXPECT_TRUE(r.stops.empty());
  EXPECT_LE(r.time_ratio, 1.10);
}

TEST_F(ClosedLoop, TheSameSeedGivesTheSameRun) {
  const ClosedLoopResult a = run_closed_loop(robot(), motion({0}, "shorter", 6, 5));
  const ClosedLoopResult b = run_closed_loop(robot(), motion({0}, "shorter", 6, 5));
  EXPECT_EQ(a.command, b.command);
  EXPECT_EQ(a.measured, b.measured);
}

TEST_F(ClosedLoop, AStoppedRunTracesTheControllersBrakingToRestApartFromItsCommands) {
  // Planned at the true limits against a monitor that measures with a 3 % jitter:
  // it stops (seeded, so always at the same place).
  ClosedLoopSpec spec = motion({0}, "transp", 76, 1);
  spec.margin = 1.0;
  spec.rsi.monitor_jitter = 0.03;
  const ClosedLoopResult r = run_closed_loop(robot(), spec);
  ASSERT_EQ(r.stops.size(), 1u);
  size_t stop_row = r.trace.size(), first_braking = r.trace.size();
  for (size_t k = 0; k < r.trace.size(); ++k) {
    if (r.trace[k].stop) stop_row = k;
    if (r.trace[k].braking && first_braking == r.trace.size()) first_braking = k;
  }
  ASSERT_LT(stop_row, r.trace.size());
  ASSERT_LT(first_braking, r.trace.size()) << "no braking traced";
  // The commands first (up to and past the stop, as the latency delivers them), then
  // only braking rows, a cycle apart, ending at rest.
  EXPECT_GT(first_braking, stop_row);
  for (size_t k = first_braking; k < r.trace.size(); ++k) {
    EXPECT_TRUE(r.trace[k].braking) << k;
    if (k > first_braking) EXPECT_NEAR(r.trace[k].t - r.trace[k - 1].t, 0.004, 1e-9);
  }
  const TraceAxis& last = r.trace.back().axes[0];
  EXPECT_LT(std::abs(last.v), 0.05) << "deg/s at the end of the braking";
  EXPECT_GT(r.trace.size() - first_braking, 10u);
  // The braking's measured positions are the run's (the recording ends at rest).
  EXPECT_NEAR(last.q_measured, models::to_kuka(0, r.final_position[0]), 1e-9);
  std::printf("[ measured ] stopped at %.3f s (%s), braking and holding traced for %zu cycles, %.2f deg after the stop\n",
              r.stops[0].time, r.stops[0].describe().c_str(), r.trace.size() - first_braking,
              last.q - r.trace[stop_row].axes[0].q);
}

TEST_F(ClosedLoop, TheThesisOneStepPlannerOnTheRecordedProfileEndsAsTheThesisSaw) {
  // Chapter 4: on the recorded 100 % profile as bounds, the one-step problem
  // tracks the profile at its limits; the monitor stops it or it runs infeasible.
  // Either way it is reported, never thrown.
  ClosedLoopSpec spec = motion({0}, "transp", 76, 1);
  spec.planner = PlannerKind::kThesisOneStep;
  const ClosedLoopResult r = run_closed_loop(robot(), spec);
  std::printf("[ measured ] thesis-one-step, oracle, A1 transp 76 kg: reached %d, planner %s, %zu stop(s)%s%s\n",
              r.reached, r.planner_result.c_str(), r.stops.size(), r.stops.empty() ? "" : ": ",
              r.stops.empty() ? "" : r.stops[0].describe().c_str());
  EXPECT_FALSE(r.reached);
  EXPECT_TRUE(!r.stops.empty() || r.planner_result == "infeasible");
}

// A cell of the thesis's tables 4-1/4-2 as plan-grid judges it: the five Q2 runs,
// successful when they solve through the recorded duration.
void expect_thesis_cell(const ClosedLoopSpec& base, int axis, const std::string& pose, double payload) {
  int successes = 0;
  double offset = 0;
  for (double q2 : {1.0, 10.0, 100.0, 1000.0, 10000.0}) {
    ClosedLoopSpec spec = base;
    spec.planner = PlannerKind::kThesisOneStep;
    spec.rsi.monitor = false;
    spec.q2 = q2;
    const ClosedLoopResult r = run_closed_loop(models::load_default_robot(), spec);
    if (r.solved_through) ++successes, offset += r.final_command_error;
  }
  if (successes) offset /= successes;
  const closed_loop::ThesisCell thesis = closed_loop::thesis_table_cell(axis, pose, payload);
  std::printf("[ measured ] %s %s %g kg: %d of 5 solved through, mean end offset %.2f deg (thesis %d/5, %.2f)\n",
              models::axis_name(axis), pose.c_str(), payload, successes, offset, thesis.successes,
              thesis.mean_offset_deg);
  ASSERT_GT(thesis.successes, 0);
  const closed_loop::CellAgreement a = closed_loop::agree(thesis, successes, offset);
  EXPECT_TRUE(a.successes);
  EXPECT_TRUE(a.offset);
}

TEST_F(ClosedLoop, ThesisTable41CellA1Transp76kgIsReproduced) {
  expect_thesis_cell(motion({0}, "transp", 76, 1), 0, "transp", 76);  // thesis: 3 of 5, 10.20 deg
}

TEST_F(ClosedLoop, ThesisTable42CellA2Conf2176kgIsReproduced) {
  expect_thesis_cell(motion({1}, "conf2", 176, 1), 1, "conf2", 176);  // thesis: 5 of 5, 2.53 deg
}

TEST_F(ClosedLoop, AThesisRunSaysWhereItFellBehindAndWhereItFailed) {
  // A1 shorter 76 kg, Q2 100: 0 of 5 solve through here (4 of 5 in the thesis).
  ClosedLoopSpec spec = motion({0}, "shorter", 76, 1);
  spec.planner = PlannerKind::kThesisOneStep;
  spec.rsi.monitor = false;
  spec.q2 = 100;
  const ClosedLoopResult r = run_closed_loop(robot(), spec);
  const ClosedLoopResult::ThesisTrail& t = r.thesis;
  std::printf("[ measured ] A1 shorter 76 kg, Q2 100: %s at cycle %d in the profile's %s; lag %.2f deg at its cruise, "
              "%.2f at its braking; the look-ahead needs a snap in [%.0f, %.0f], (4-6) allows |u| <= %.0f deg/s^4\n",
              r.planner_result.c_str(), r.cycles, t.failed_in.c_str(), t.lag_at_cruise, t.lag_at_braking,
              t.needed_lower, t.needed_upper, t.allowed);
  EXPECT_FALSE(r.solved_through);
  EXPECT_EQ(t.failed_in, "braking");
  // Behind at the cruise already, further behind when braking begins.
  EXPECT_GT(t.lag_at_cruise, 0.5);
  EXPECT_GT(t.lag_at_braking, t.lag_at_cruise);
  // Velocity still >= 0 at the end of the look-ahead needs the deceleration to
  // end faster than the profile's jerk changes allow.
  EXPECT_GT(t.needed_lower, t.allowed);
  EXPECT_GE(t.allowed, 0);

  spec.motion.pose = "transp";  // 4 of 5 solve through here: nothing failed
  const ClosedLoopResult solved = run_closed_loop(robot(), spec);
  EXPECT_TRUE(solved.solved_through);
  EXPECT_TRUE(solved.thesis.failed_in.empty());
  EXPECT_GT(solved.thesis.lag_at_braking, 0.0);
  // The long cruise brought its speed back near the profile's before braking;
  // the short one did not, and braking from there came to rest too soon.
  std::printf("[ measured ] slower than the profile when braking began: transp %.2f, shorter %.2f deg/s\n",
              solved.thesis.slower_at_braking, t.slower_at_braking);
  EXPECT_LT(solved.thesis.slower_at_braking, t.slower_at_braking);
}

TEST_F(ClosedLoop, ThesisOptionsSetTheProfilesFilterAndDatingOrSayWhatIsWrong) {
  ClosedLoopSpec spec = motion({1}, "conf2", 176, 1);
  spec.planner = PlannerKind::kThesisOneStep;
  spec.rsi.monitor = false;
  const ClosedLoopResult plain = run_closed_loop(robot(), spec);
  spec.thesis_options = "cutoff=40,order=2,causal=0,delay=1";
  const ClosedLoopResult other = run_closed_loop(robot(), spec);
  EXPECT_NE(plain.final_command_error, other.final_command_error);  // another profile, another run
  for (const char* bad : {"cutoff=200", "order=9", "delay=11", "delay=-1", "filter=1"}) {
    spec.thesis_options = bad;
    try {
      run_closed_loop(robot(), spec);
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--thesis-options"), std::string::npos) << e.what();
    }
  }
}

// A robot that follows at once (it stands where the last correction put it),
// answered by `client` until it sends Stop: the last answer, the cycles, and
// what the client's cycles allocated.
struct EchoRun {
  rsi::SensorMessage last;
  int cycles = 0;
  long allocations = 0;
};
EchoRun echo_until_stop(SensorClient& client, const StreamingPlanner& plan, const rsi::RsiConfig& config) {
  const rsi::Layout robot_layout(config);
  rsi::RobotMessage rob;
  rob.aipos.present = rob.eipos.present = true;
  char rob_text[rsi::kMaxDatagram], sen_text[rsi::kMaxDatagram];
  EchoRun run;
  while (!client.stop_sent() && run.cycles < 5000) {
    for (int i = 0; i < 6; ++i) rob.aipos.v[i] = models::to_kuka(i, plan.start()[i]) + run.last.ak.v[i];
    rob.eipos.v[0] = models::to_kuka(models::kE1, plan.start()[models::kE1]) + run.last.ek.v[0];
    rob.ipoc = 1000 + 4 * run.cycles;
    const size_t n = robot_layout.write_robot(rob, rob_text, sizeof rob_text);
    twin::testing::CountAllocations counting;
    rsi::RobotMessage received;
    EXPECT_EQ(client.read(std::string_view(rob_text, n), &received), rsi::ParseStatus::kOk);
    const size_t m = client.answer(received, sen_text, sizeof sen_text);
    EXPECT_GT(m, 0u);
    EXPECT_EQ(robot_layout.parse_sensor(std::string_view(sen_text, m), &run.last), rsi::ParseStatus::kOk);
    run.allocations += counting.count();
    EXPECT_EQ(run.last.ipoc, rob.ipoc);
    ++run.cycles;
  }
  return run;
}

TEST_F(ClosedLoop, TheSensorClientAnswersEveryCycleWithoutAllocating) {
  // The RSI client's whole cycle: parse a <Rob>, step the planner, write the <Sen>.
  const rsi::RsiConfig config = rsi::read_config_or_example("");
  StreamingPlanner plan(robot(), motion({1}, "conf1", 76, 1));
  SensorClient client(config, &plan, {});
  const EchoRun run = echo_until_stop(client, plan, config);
  EXPECT_TRUE(client.stop_sent());
  EXPECT_FALSE(client.halt().halted);
  EXPECT_EQ(run.allocations, 0);
  // The last correction is the motion, start to target, in deg.
  EXPECT_NEAR(run.last.ak.v[1], models::to_kuka(1, plan.target()[1]) - models::to_kuka(1, plan.start()[1]), 1e-6);
}

// A sensor's target over RSI (SensorClient::Options::target_source): A1 is sent
// after a target that ramps away, then jumps back past the start; the client
// sends Stop only once the target is final and the robot has settled on it.
TEST_F(ClosedLoop, ASensorsMovingTargetIsFollowedUntilItIsFinal) {
  const rsi::RsiConfig config = rsi::read_config_or_example("");
  ClosedLoopSpec spec = motion({0}, "transp", 76, 1);
  spec.planner = PlannerKind::kFollow;
  PlannedMotion m = twin_motion(robot(), spec);
  m.both_ways = true;
  const double start_deg = models::to_kuka(0, m.start[0]);
  StreamingPlanner plan(robot(), spec, m);
  SensorClient::Options options;
  int calls = 0;
  double latest = -1;
  options.target_source = [&](double t, models::JointVector* target) {
    ++calls;
    EXPECT_GT(t, latest);
    latest = t;
    const double deg = t < 1.0 ? start_deg + 60 * t : start_deg + 20;  // 60 deg/s for 1 s, then back to +20
    (*target)[0] = models::from_kuka(0, deg);
    return t >= 1.0;
  };
  SensorClient client(config, &plan, options);
  const EchoRun run = echo_until_stop(client, plan, config);
  EXPECT_TRUE(client.stop_sent());
  EXPECT_FALSE(client.halt().halted);
  EXPECT_EQ(run.allocations, 0);
  EXPECT_EQ(calls, run.cycles);
  EXPECT_GT(latest, 1.0);
  ASSERT_EQ(client.step_ends().size(), 1u);
  EXPECT_TRUE(client.step_ends()[0].reached);
  EXPECT_NEAR(run.last.ak.v[0], 20, 1e-6);  // the final target, relative to the start
  std::printf("[ measured ] moving target over RSI: Stop after %d cycles (%.3f s), the target final at 1 s\n", run.cycles,
              run.cycles * kRsiCycleS);
}

TEST_F(ClosedLoop, TheFakeRobotReportsTheDrivesTorquesAsMuJoCoAppliesThem) {
  using models::JointVector;
  using models::kAxes;
  // GEARTORQUE on channels 1..7, motor currents internal; a sensor moving A2 by
  // 2 deg under absolute corrections, the default motion's pose and tool.
  std::string send = "<ELEMENT TAG=\"DEF_AIPos\" TYPE=\"DOUBLE\" INDX=\"INTERNAL\"/>"
                     "<ELEMENT TAG=\"DEF_MACur\" TYPE=\"DOUBLE\" INDX=\"INTERNAL\"/>";
  for (int i = 0; i < kAxes; ++i)
    send += "<ELEMENT TAG=\"GearTorque." + std::string(models::axis_name(i)) + "\" TYPE=\"DOUBLE\" INDX=\"" +
            std::to_string(i + 1) + "\"/>";
  const rsi::RsiConfig config = rsi::parse_config(
      "<ROOT><CONFIG><IP_NUMBER>127.0.0.1</IP_NUMBER><PORT>49152</PORT><SENTYPE>T</SENTYPE></CONFIG><SEND><ELEMENTS>" +
          send +
          "</ELEMENTS></SEND><RECEIVE><ELEMENTS><ELEMENT TAG=\"AK.A2\" TYPE=\"DOUBLE\" INDX=\"1\" HOLDON=\"1\"/>"
          "<ELEMENT TAG=\"Stop\" TYPE=\"BOOL\" INDX=\"2\"/></ELEMENTS></RECEIVE></ROOT>",
      "torques.xml");
  const sim::ExperimentSpec spec = motion({1}, "conf1", 76, 1).motion;
  JointVector start, target;
  sim::validate(robot(), spec, &start, &target);
  sim::Truth truth(spec.truth, robot(), models::barbell_payload(76));
  sim::RsiController controller(truth.twin(), truth.limiter(), {});
  controller.start(start);
  FakeRobot fake(config, &controller, start, {});
  const rsi::Layout layout(config);
  char text[rsi::kMaxDatagram];
  double worst = 0, largest = 0, worst_current = 0;
  for (int k = 0; k < 300; ++k) {
    rsi::RobotMessage rob;
    ASSERT_EQ(layout.parse_robot(std::string_view(text, fake.write_robot(text, sizeof text)), &rob), rsi::ParseStatus::kOk);
    const JointVector tau = controller.twin().actuator_torque();
    for (int i = 0; i < kAxes; ++i) {
      const double sent = i < 6 ? rob.torque.v[i] : rob.torque_ext.v[0];
      worst = std::max(worst, std::abs(sent - tau[i]));
      largest = std::max(largest, std::abs(tau[i]));
      if (i < 6)
        worst_current = std::max(worst_current, std::abs(rob.macur.v[i] - 100 * tau[i] / robot().axes[i].effort));
    }
    rsi::SensorMessage sen;
    sen.ipoc = rob.ipoc;
    sen.ak.v[1] = 1 - std::cos(M_PI * k / 300.0);  // deg: 0 -> 2, smooth
    ASSERT_TRUE(fake.offer(text, layout.write_sensor(sen, text, sizeof text)));
    ASSERT_EQ(fake.end_cycle(1000), FakeRobot::Ended::kNo);
  }
  std::printf("[ measured ] 300 cycles: gear torques up to %.1f N m, sent within %.1e of MuJoCo's; currents within %.1e %%\n",
              largest, worst, worst_current);
  EXPECT_GT(largest, 100);  // A2 holds the arm against gravity
  EXPECT_LE(worst, 1e-6);
  EXPECT_LE(worst_current, 1e-6);
  EXPECT_TRUE(fake.unfilled_send().empty());
}

// A sensor of our own sending Cartesian corrections (RKorr X..C) to the fake
// robot, in lock-step, from the default motion's start pose.
class CartesianSensor {
 public:
  CartesianSensor()
      : config_(rsi::parse_config(config_text(), "rkorr.xml")),
        layout_(config_),
        spec_(ClosedLoop_motion()),
        truth_(spec_.truth, ClosedLoop_robot(), models::barbell_payload(76)),
        controller_(truth_.twin(), truth_.limiter(), {}) {
    sim::validate(ClosedLoop_robot(), spec_, &start_, &target_);
    controller_.start(start_);
    fake_ = std::make_unique<FakeRobot>(config_, &controller_, start_, FakeRobot::Options{});
  }
  // One cycle with this correction (mm, deg); the robot's answer.
  FakeRobot::Ended cycle(const std::array<double, 6>& rk) {
    char text[rsi::kMaxDatagram];
    rsi::RobotMessage rob;
    layout_.parse_robot(std::string_view(text, fake_->write_robot(text, sizeof text)), &rob);
    rsi::SensorMessage sen;
    sen.ipoc = rob.ipoc;
    for (int k = 0; k < 6; ++k) sen.rk.v[k] = rk[k];
    fake_->offer(text, layout_.write_sensor(sen, text, sizeof text));
    return fake_->end_cycle(100000);
  }
  Eigen::Isometry3d flange() const { return models::flange_pose_dh(controller_.measured_position()); }
  const models::JointVector& start() const { return start_; }
  const FakeRobot& robot() const { return *fake_; }

 private:
  static std::string config_text() {
    std::string receive;
    int channel = 1;
    for (const char* m : {"X", "Y", "Z", "A", "B", "C"})
      receive += "<ELEMENT TAG=\"RKorr." + std::string(m) + "\" TYPE=\"DOUBLE\" INDX=\"" + std::to_string(channel++) +
                 "\" HOLDON=\"1\"/>";
    return "<ROOT><CONFIG><IP_NUMBER>127.0.0.1</IP_NUMBER><PORT>49152</PORT><SENTYPE>T</SENTYPE></CONFIG><SEND><ELEMENTS>"
           "<ELEMENT TAG=\"DEF_AIPos\" TYPE=\"DOUBLE\" INDX=\"INTERNAL\"/></ELEMENTS></SEND><RECEIVE><ELEMENTS>" +
           receive + "<ELEMENT TAG=\"Stop\" TYPE=\"BOOL\" INDX=\"7\"/></ELEMENTS></RECEIVE></ROOT>";
  }
  static sim::ExperimentSpec ClosedLoop_motion() {
    sim::ExperimentSpec spec;
    spec.joints = {1};
    spec.pose = "conf1";
    spec.payload_kg = 76;
    return spec;
  }
  static const models::RobotDescription& ClosedLoop_robot() {
    static const models::RobotDescription r = models::load_default_robot();
    return r;
  }
  rsi::RsiConfig config_;
  rsi::Layout layout_;
  sim::ExperimentSpec spec_;
  sim::Truth truth_;
  sim::RsiController controller_;
  models::JointVector start_{}, target_{};
  std::unique_ptr<FakeRobot> fake_;
};

TEST_F(ClosedLoop, ACartesianCorrectionMovesTheFlangeAlongAStraightLine) {
  CartesianSensor sensor;
  const Eigen::Isometry3d start = sensor.flange();
  double off_line = 0, turned = 0;
  const int ramp = 375, hold = 100;  // 1.5 s to 50 mm along X, then 0.4 s held
  for (int k = 0; k < ramp + hold; ++k) {
    const double x = 50 * 0.5 * (1 - std::cos(M_PI * std::min(k, ramp) / ramp));
    ASSERT_EQ(sensor.cycle({x, 0, 0, 0, 0, 0}), FakeRobot::Ended::kNo) << "cycle " << k;
    const Eigen::Isometry3d now = sensor.flange();
    const Eigen::Vector3d d = now.translation() - start.translation();
    off_line = std::max(off_line, std::hypot(d.y(), d.z()));
    turned = std::max(turned, Eigen::AngleAxisd(now.linear() * start.linear().transpose()).angle() * 180 / M_PI);
  }
  const double along = (sensor.flange().translation() - start.translation()).x() * 1000;
  std::printf("[ measured ] RKorr X 0 -> 50 mm: %.4f mm along X at rest; off the line %.4f mm, turned %.5f deg at most\n",
              along, off_line * 1000, turned);
  EXPECT_NEAR(along, 50, 0.1);
  EXPECT_LT(off_line * 1000, 0.1);
  EXPECT_LT(turned, 0.01);
}

TEST_F(ClosedLoop, ACartesianCorrectionIntoASingularityStopsUnderControl) {
  CartesianSensor sensor;
  // Outwards from A1's axis, slowly, until the arm is stretched.
  const Eigen::Vector3d at = sensor.flange().translation();
  Eigen::Vector2d out(at.x() - sensor.start()[models::kE1], at.y());
  out.normalize();
  FakeRobot::Ended ended = FakeRobot::Ended::kNo;
  double reach = 0;
  for (int k = 0; k < 60000 && ended == FakeRobot::Ended::kNo; ++k) {
    // mm: up to 10 mm/s over the first 2 s, smoothly (the monitor's jerk limit).
    const double t = k * 0.004, T = 2;
    reach = t < T ? 5 * (t - T / M_PI * std::sin(M_PI * t / T)) : 5 * T + 10 * (t - T);
    ended = sensor.cycle({reach * out.x(), reach * out.y(), 0, 0, 0, 0});
  }
  ASSERT_EQ(ended, FakeRobot::Ended::kControlledStop);
  ASSERT_FALSE(sensor.robot().stop_reasons().empty());
  const std::string reason = sensor.robot().stop_reasons().back();
  std::printf("[ measured ] pushed out %.1f mm: %s\n", reach, reason.c_str());
  EXPECT_NE(reason.find("POSCORR"), std::string::npos) << reason;
  EXPECT_NE(reason.find("singular"), std::string::npos) << reason;
}

TEST_F(ClosedLoop, BadOptionsAreRefused) {
  EXPECT_THROW(parse_planner("rrt"), std::invalid_argument);
  EXPECT_THROW(parse_bounds("psychic"), std::invalid_argument);
  EXPECT_EQ(parse_planner(to_string(PlannerKind::kThesisHorizon)), PlannerKind::kThesisHorizon);
  EXPECT_EQ(parse_bounds(to_string(BoundsKind::kArtificial)), BoundsKind::kArtificial);
  ClosedLoopSpec spec = motion({0}, "transp", 76, 1);
  spec.margin = 2;
  EXPECT_THROW(run_closed_loop(robot(), spec), std::invalid_argument);
}

}  // namespace
}  // namespace twin::app
