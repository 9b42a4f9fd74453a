// The KR C4 in RSI correction mode: latency and following error measured from
// what the twin records, and the controlled stop: never inside the limits, always
// clearly beyond them, sometimes and at different places right at them.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "mujoco_test_env.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/sim/experiment.hpp"
#include "twin/sim/rsi_mode.hpp"

namespace twin::sim {
namespace {

// The reference Limiter with every limit scaled: commands planned under it ride
// `factor` times the true limits.
class ScaledLimiter final : public limiter::Limiter {
 public:
  ScaledLimiter(limiter::Limiter& base, double factor) : base_(base), factor_(factor) {}
  limiter::Status limits(const limiter::LimiterInput& state, limiter::Limits* out) override {
    const limiter::Status st = base_.limits(state, out);
    for (limiter::AxisLimits& a : out->axis) {
      a.velocity *= factor_;
      a.accel_pos *= factor_;
      a.accel_neg *= factor_;
      a.jerk *= factor_;
    }
    return st;
  }
  const char* name() const override { return "scaled"; }

 private:
  limiter::Limiter& base_;
  double factor_;
};

struct Playback {
  std::vector<JointVector> commands, measured, setpoints;
  bool stopped = false;
  ControlledStop stop;
  double rest_speed = 0;  // |v| of the moving axis at the end
};

class RsiMode : public twin::testing::MujocoTest {
 protected:
  static const models::RobotDescription& robot() {
    static const models::RobotDescription r = models::load_default_robot();
    return r;
  }

  // A1, pose transp, 76 kg, planned by the controller's own PTP under limits
  // scaled by `factor` (speed 1) and streamed as absolute corrections.
  static Playback stream(double factor, std::uint64_t seed, double jitter = 0.005, double travel_deg = 120) {
    ExperimentSpec spec;
    spec.joints = {0};
    spec.pose = "transp";
    spec.payload_kg = 76;
    JointVector start, target;
    validate(robot(), spec, &start, &target);
    target[0] = start[0] + travel_deg * M_PI / 180;
    Twin twin(robot(), models::barbell_payload(76));
    limiter::ReferenceLimiter truth(twin.model(), robot());
    ScaledLimiter planned(truth, factor);
    PtpMotion motion(start, target, planned, PtpOptions{});
    EXPECT_EQ(motion.status(), PtpStatus::kOk) << motion.error();
    RsiModeOptions options;
    options.seed = seed;
    options.monitor_jitter = jitter;
    RsiController controller(twin, truth, options);
    controller.start(start);
    Playback run;
    CycleSetpoint sp;
    bool done = false;
    int after_done = 0;
    while (run.commands.size() < 5000 && controller.state() != RsiState::kStopped && after_done < 20) {
      JointVector command = target;
      if (!done) {
        done = motion.step(&sp) == PtpStatus::kFinished;
        for (int i = 0; i < kAxes; ++i) command[i] = sp.at(i, sp.pieces * sp.piece_duration).q;
      } else if (controller.state() == RsiState::kRunning) {
        ++after_done;  // the command has arrived at the target: let latency pass
      }
      JointVector correction;
      for (int i = 0; i < kAxes; ++i) correction[i] = command[i] - start[i];
      controller.cycle(correction);
      run.commands.push_back(command);
      run.measured.push_back(controller.measured_position());
      const CycleSetpoint& last = controller.last_setpoint();
      JointVector end;
      for (int i = 0; i < kAxes; ++i) end[i] = last.at(i, last.pieces * last.piece_duration).q;
      run.setpoints.push_back(end);
    }
    // Let it settle, holding the last command, then read the moving axis's speed.
    JointVector hold;
    for (int i = 0; i < kAxes; ++i) hold[i] = run.commands.back()[i] - start[i];
    for (int k = 0; k < 30; ++k) controller.cycle(hold);
    run.stopped = controller.stopped();
    run.stop = controller.stop();
    run.rest_speed = std::abs(twin.measured_velocity()[0]);
    return run;
  }
};

TEST_F(RsiMode, LatencyIsSevenCyclesAndTheFollowingErrorIsTable2_3) {
  const Playback run = stream(0.8, 1, 0.0, 300);
  ASSERT_FALSE(run.stopped) << run.stop.describe();
  // The lag that best lines the measured positions up with the commands.
  int best_lag = -1;
  double best = INFINITY;
  for (int lag = 0; lag <= 12; ++lag) {
    double sum = 0;
    for (size_t k = lag; k < run.commands.size(); ++k) sum += std::abs(run.measured[k][0] - run.commands[k - lag][0]);
    if (sum < best) best = sum, best_lag = lag;
  }
  std::printf("[ measured ] RSI latency: measured position lags the command by %d cycles (%d ms)\n", best_lag,
              best_lag * 4);
  EXPECT_EQ(best_lag, 7);
  // Following error: the measured position against the servo's setpoint at speed.
  double sum = 0;
  int n = 0;
  for (size_t k = 8; k < run.commands.size(); ++k) {
    const double v = (run.setpoints[k][0] - run.setpoints[k - 1][0]) / 0.004;
    const double a = (run.setpoints[k][0] - 2 * run.setpoints[k - 1][0] + run.setpoints[k - 2][0]) / 1.6e-5;
    if (std::abs(v) > 0.75 * robot().axes[0].rated_velocity && std::abs(a) < 1e-3) {
      sum += std::abs(run.setpoints[k][0] - run.measured[k][0]) * 180 / M_PI;
      ++n;
    }
  }
  ASSERT_GT(n, 20);
  std::printf("[ measured ] RSI following error at 80 %% of the rated speed: %.4f deg (mean of %d cycles)\n", sum / n,
              n);
  EXPECT_GT(sum / n, 0.005);
  EXPECT_LT(sum / n, 0.03);
}

TEST_F(RsiMode, ClearlyInsideTheLimitsNeverStops) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    const Playback run = stream(0.975, seed);
    EXPECT_FALSE(run.stopped) << "seed " << seed << ": " << run.stop.describe();
  }
}

TEST_F(RsiMode, BeyondTheLimitsItStopsAndBrakesToRest) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Playback run = stream(1.15, seed);
    ASSERT_TRUE(run.stopped) << "seed " << seed;
    EXPECT_EQ(run.stop.axis, 0);
    EXPECT_GT(run.stop.ratio(), 1.0);
    EXPECT_LT(run.stop.ratio(), 1.2);
    EXPECT_LT(run.rest_speed, 1e-3) << "at rest after the stop";
    if (seed == 1) std::printf("[ measured ] 115 %% of the limits: stopped, %s\n", run.stop.describe().c_str());
  }
}

TEST_F(RsiMode, AtTheLimitsItStopsOnlySometimesAndAtDifferentPlaces) {
  int stops = 0;
  std::set<long> places;
  const int runs = 8;
  for (std::uint64_t seed = 1; seed <= runs; ++seed) {
    const Playback run = stream(0.985, seed);
    if (run.stopped) {
      ++stops;
      places.insert(std::lround(run.stop.time * 1000));
    }
  }
  std::printf("[ measured ] 98.5 %% of the limits, 0.5 %% monitor jitter: %d of %d playbacks stopped, at %zu places\n",
              stops, runs, places.size());
  EXPECT_GT(stops, 0);
  EXPECT_LT(stops, runs);
  EXPECT_GT(places.size(), 1u);
}

}  // namespace
}  // namespace twin::sim
