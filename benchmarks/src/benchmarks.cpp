#include "twin/benchmarks/benchmarks.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <thread>

#include "twin/closed_loop/campaign.hpp"
#include "twin/closed_loop/target_loop.hpp"
#include "twin/closed_loop/sensor_client.hpp"
#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/rsi/udp.hpp"
#include "twin/sim/kr_c4.hpp"
#include "twin/sim/twin.hpp"

namespace twin::benchmarks {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using app::ClosedLoopResult;
using app::ClosedLoopSpec;
using app::Percentiles;
using app::percentiles;
using app::micros;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

nlohmann::json p50_p99_max(const Percentiles& p) { return {{"p50", p.p50}, {"p99", p.p99}, {"max", p.max}}; }

// A synchronized 7-axis PTP with the heaviest thesis payload, and back.
struct BenchMotion {
  models::JointVector start_kuka{-90, -120, 110, -90, -60, -90, -4000};
  models::JointVector target_kuka{90, -60, 60, 90, 60, 90, -2000};
};

// Pooled planner cycles of one closed-loop run per motion.
void pool_cycles(const models::RobotDescription& robot, const ClosedLoopSpec& spec, std::vector<double>* pool) {
  const ClosedLoopResult r = app::run_closed_loop(robot, spec);
  pool->insert(pool->end(), r.cycle_us.begin(), r.cycle_us.end());
}

// One motion over loopback: the robot echoes the commands; the client answers.
struct RsiTimes {
  std::vector<double> answer_us, round_trip_us;
  int lost = 0;
};
void time_rsi_motion(const models::RobotDescription& robot, const ClosedLoopSpec& spec, const rsi::RsiConfig& config,
                     rsi::UdpSocket* robot_socket, rsi::UdpSocket* sensor_socket, RsiTimes* times) {
  const rsi::Layout layout(config);
  const rsi::Endpoint sensor_at = sensor_socket->local();
  char rob_text[rsi::kMaxDatagram], in[rsi::kMaxDatagram + 1], out[rsi::kMaxDatagram];
  app::StreamingPlanner plan(robot, spec);
  app::SensorClient client(config, &plan, {});
  rsi::RobotMessage rob;
  rob.aipos.present = rob.eipos.present = true;
  for (int i = 0; i < 6; ++i) rob.aipos.v[i] = models::to_kuka(i, plan.start()[i]);
  rob.eipos.v[0] = models::to_kuka(models::kE1, plan.start()[models::kE1]);
  for (std::uint64_t ipoc = 1000; !client.stop_sent(); ipoc += 4) {
    rob.ipoc = ipoc;
    const size_t n = layout.write_robot(rob, rob_text, sizeof rob_text);
    const auto sent = Clock::now();
    robot_socket->send_to(sensor_at, rob_text, n);
    rsi::Endpoint from;
    const long got = sensor_socket->receive(in, rsi::kMaxDatagram, &from, 1000000);
    const auto t0 = Clock::now();
    rsi::RobotMessage received;
    if (got <= 0 || client.read(std::string_view(in, got), &received) != rsi::ParseStatus::kOk)
      throw std::runtime_error("bench --rsi: a <Rob> was lost on loopback");
    const size_t m = client.answer(received, out, sizeof out);
    sensor_socket->send_to(from, out, m);
    const auto t1 = Clock::now();
    rsi::SensorMessage sen;
    const long back = robot_socket->receive(in, rsi::kMaxDatagram, &from, 1000000);
    const auto t2 = Clock::now();
    if (back <= 0 || rsi::parse_sensor_message(std::string_view(in, back), config.sentype, &sen) != rsi::ParseStatus::kOk ||
        sen.ipoc != ipoc) {
      ++times->lost;
      continue;
    }
    times->answer_us.push_back(micros(t0, t1));
    times->round_trip_us.push_back(micros(sent, t2));
    for (int i = 0; i < 6; ++i) rob.aipos.v[i] = models::to_kuka(i, plan.start()[i]) + sen.ak.v[i];
    rob.eipos.v[0] = models::to_kuka(models::kE1, plan.start()[models::kE1]) + sen.ek.v[0];
  }
}

fs::path temporary_folder(const std::string& what) {
  return fs::temp_directory_path() / ("twin-bench-" + what + "-" + std::to_string(::getpid()));
}

}  // namespace

nlohmann::json twin_speed(const models::RobotDescription& robot, int repeat, std::FILE* report) {
  if (repeat < 1) throw std::invalid_argument("--repeat: expected >= 1");
  const BenchMotion motion;
  sim::JointVector start, target;
  for (int i = 0; i < models::kAxes; ++i) {
    start[i] = models::from_kuka(i, motion.start_kuka[i]);
    target[i] = models::from_kuka(i, motion.target_kuka[i]);
  }
  std::vector<double> factors, cycle_us, setup_ms;
  double sim_s = 0;
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    // Set-up (MJCF compile, Limiter) is timed on its own: record-grid pays it
    // once per file, a running twin once.
    sim::Twin twin(robot, models::barbell_payload(176));
    limiter::ReferenceLimiter limiter(twin.model(), robot);
    sim::KrC4 controller(twin, limiter);
    sim::ProgramOptions program;
    program.rest_cycles = 0;
    const auto t1 = Clock::now();
    const sim::ProgramResult result = controller.run(start, {target, start}, program);
    const double wall = seconds_since(t1);
    if (!result.ok()) throw std::runtime_error("bench motion failed: " + result.error);
    sim_s = result.time.back();
    factors.push_back(sim_s / wall);
    cycle_us.push_back(wall / result.time.size() * 1e6);
    setup_ms.push_back(std::chrono::duration<double>(t1 - t0).count() * 1e3);
  }
  const Percentiles f = percentiles(factors), c = percentiles(cycle_us), u = percentiles(setup_ms);
  const double slowest = *std::min_element(factors.begin(), factors.end());
  if (report) {
    std::fprintf(report, "7-axis PTP, 176 kg, %.2f s of motion, %d runs on one core\n", sim_s, repeat);
    std::fprintf(report, "  real-time factor of the running twin: p50 %.0fx  p99 %.0fx  max %.0fx  (min %.0fx)\n", f.p50,
                 f.p99, f.max, slowest);
    std::fprintf(report, "  wall per 4 ms cycle (PTP + 4 physics steps with servo, us): p50 %.1f  p99 %.1f  max %.1f\n",
                 c.p50, c.p99, c.max);
    std::fprintf(report, "  set-up per run (MJCF compile, Limiter, ms): p50 %.1f  p99 %.1f  max %.1f\n", u.p50, u.p99,
                 u.max);
  }
  return {{"motion_s", sim_s},           {"repeat", repeat},           {"realtime_factor_p50", f.p50},
          {"realtime_factor_p99", f.p99}, {"realtime_factor_max", f.max}, {"realtime_factor_min", slowest},
          {"cycle_us_p50", c.p50},       {"cycle_us_p99", c.p99},       {"cycle_us_max", c.max},
          {"setup_ms_p50", u.p50},       {"setup_ms_p99", u.p99},       {"setup_ms_max", u.max}};
}

nlohmann::json grid_wall(int jobs, std::FILE* report) {
  const fs::path dir = temporary_folder("grid");
  fs::remove_all(dir);
  const auto t0 = Clock::now();
  try {
    closed_loop::record_grid(dir.string(), {0, 1, 2, 3, 4, 5, 6}, 1, jobs);
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  const double wall = seconds_since(t0);
  fs::remove_all(dir);
  if (report) std::fprintf(report, "record-grid, all 7 axes (238 experiments), %d workers: %.1f s wall\n", jobs, wall);
  return wall;
}

nlohmann::json learning(const LearningBench& bench, std::FILE* report) {
  if (bench.predictions < 1) throw std::invalid_argument("--predictions: expected >= 1");
  nlohmann::json out;
  std::map<std::string, std::vector<double>> latency_us;
  for (int axis : bench.axes) {
    const limiter::Dataset d = limiter::build_dataset(bench.dirs, axis, bench.dataset);
    const std::vector<size_t> rows = d.rows(false);
    double total = 0;
    nlohmann::json axis_out;
    for (limiter::ModelKind kind : limiter::all_model_kinds()) {
      limiter::TrainingReport trained;
      const auto model = limiter::train_predictor(kind, d, rows, bench.training, &trained);
      total += trained.seconds;
      axis_out[limiter::to_string(kind)]["train_s"] = trained.seconds;
      std::vector<double>& us = latency_us[limiter::to_string(kind)];
      limiter::Bounds b;
      for (int k = 0; k < bench.predictions; ++k) {
        const limiter::FeatureVector& x = d.x[(static_cast<size_t>(k) * 7919) % d.x.size()];
        const auto t0 = Clock::now();
        model->predict(x, &b);
        us.push_back(micros(t0, Clock::now()));
      }
    }
    axis_out["train_all_s"] = total;
    axis_out["rows"] = rows.size();
    out["train"][models::axis_name(axis)] = axis_out;
    if (report)
      std::fprintf(report,
                   "training on the whole train split of %s (%zu rows): linear %.2f s, rf %.1f s, xgb %.1f s, "
                   "xgb_conservative %.1f s; all %.1f s\n",
                   models::axis_name(axis), rows.size(), axis_out["linear"]["train_s"].get<double>(),
                   axis_out["rf"]["train_s"].get<double>(), axis_out["xgb"]["train_s"].get<double>(),
                   axis_out["xgb_conservative"]["train_s"].get<double>(), total);
  }
  for (const auto& [kind, us] : latency_us) {
    const Percentiles p = percentiles(us);
    out["predict_us"][kind] = {{"p50", p.p50}, {"p99", p.p99}, {"max", p.max}, {"calls", us.size()}};
    if (report)
      std::fprintf(report, "one prediction (v, a, j), %s: p50 %.2f us  p99 %.2f us  max %.1f us (%zu calls)\n",
                   kind.c_str(), p.p50, p.p99, p.max, us.size());
  }
  return out;
}

nlohmann::json planner(const models::RobotDescription& robot, const ClosedLoopSpec& base,
                       const std::vector<double>& test_payloads, const std::string& streams, std::FILE* report) {
  // safe-brake, and ceres-horizon beside it on the same motions.
  const auto streaming = [&](app::PlannerKind kind, std::vector<double>* one_axis, std::vector<double>* seven_axes) {
    for (int axis = 0; axis < models::kAxes; ++axis)
      for (const std::string& pose : sim::pose_names())
        for (double payload : test_payloads) {
          ClosedLoopSpec spec = base;
          spec.planner = kind;
          spec.motion.joints = {axis};
          spec.motion.pose = pose;
          spec.motion.payload_kg = payload;
          pool_cycles(robot, spec, one_axis);
        }
    for (double payload : {6.0, 76.0, 176.0}) {  // light, the test split's heavy, the heaviest
      ClosedLoopSpec spec = base;
      spec.planner = kind;
      spec.motion.joints = {0, 1, 2, 3, 4, 5, 6};
      spec.motion.pose = "transp";
      spec.motion.payload_kg = payload;
      spec.motion.target_kuka = {0, -100, 90, -90, -60, 90, -3000};
      pool_cycles(robot, spec, seven_axes);
    }
  };
  std::vector<double> one_axis, seven_axes, following, horizon_one, horizon_seven, horizon_streams;
  streaming(app::PlannerKind::kSafeBrake, &one_axis, &seven_axes);
  streaming(app::PlannerKind::kCeresHorizon, &horizon_one, &horizon_seven);
  // follow, and ceres-horizon on it, after the shipped target streams, from the
  // pose they are written for.
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(streams))
    if (entry.path().extension() == ".csv") files.push_back(entry.path().string());
  if (files.empty()) throw std::invalid_argument("--streams " + streams + ": no .csv target stream there");
  std::sort(files.begin(), files.end());
  for (const auto& [kind, pool] : {std::pair{app::PlannerKind::kFollow, &following},
                                   std::pair{app::PlannerKind::kCeresHorizon, &horizon_streams}})
    for (const std::string& file : files) {
      ClosedLoopSpec spec = base;
      spec.planner = kind;
      spec.motion.start_pose_kuka = {0, -90, 90, 0, -90, 0, -4000};
      const closed_loop::TargetStreamResult r =
          closed_loop::run_target_stream(robot, spec, closed_loop::read_target_stream(robot, file));
      pool->insert(pool->end(), r.loop.cycle_us.begin(), r.loop.cycle_us.end());
    }
  const Percentiles a = percentiles(one_axis), b = percentiles(seven_axes), c = percentiles(following);
  const Percentiles d = percentiles(horizon_one), e = percentiles(horizon_seven), f = percentiles(horizon_streams);
  if (report) {
    std::fprintf(report, "safe-brake cycle incl. bounds, 1 axis (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                 one_axis.size(), a.p50, a.p99, a.max);
    std::fprintf(report, "safe-brake cycle incl. bounds, 7 axes (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                 seven_axes.size(), b.p50, b.p99, b.max);
    std::fprintf(report, "ceres-horizon cycle incl. bounds, 1 axis (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                 horizon_one.size(), d.p50, d.p99, d.max);
    std::fprintf(report, "ceres-horizon cycle incl. bounds, 7 axes (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                 horizon_seven.size(), e.p50, e.p99, e.max);
    std::fprintf(report,
                 "follow cycle incl. bounds, %zu target streams (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                 files.size(), following.size(), c.p50, c.p99, c.max);
    std::fprintf(report,
                 "ceres-horizon cycle incl. bounds, %zu target streams (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                 files.size(), horizon_streams.size(), f.p50, f.p99, f.max);
  }
  return {{"one_axis", {{"cycles", one_axis.size()}, {"p50_us", a.p50}, {"p99_us", a.p99}, {"max_us", a.max}}},
          {"seven_axes", {{"cycles", seven_axes.size()}, {"p50_us", b.p50}, {"p99_us", b.p99}, {"max_us", b.max}}},
          {"follow_streams", {{"cycles", following.size()}, {"p50_us", c.p50}, {"p99_us", c.p99}, {"max_us", c.max}}},
          {"ceres_horizon_one_axis",
           {{"cycles", horizon_one.size()}, {"p50_us", d.p50}, {"p99_us", d.p99}, {"max_us", d.max}}},
          {"ceres_horizon_seven_axes",
           {{"cycles", horizon_seven.size()}, {"p50_us", e.p50}, {"p99_us", e.p99}, {"max_us", e.max}}},
          {"ceres_horizon_streams",
           {{"cycles", horizon_streams.size()}, {"p50_us", f.p50}, {"p99_us", f.p99}, {"max_us", f.max}}}};
}

nlohmann::json rsi(const models::RobotDescription& robot, const ClosedLoopSpec& base,
                   const std::vector<double>& test_payloads, std::FILE* report) {
  const rsi::RsiConfig config = rsi::read_config_or_example("");
  rsi::UdpSocket robot_socket(rsi::Endpoint::parse("127.0.0.1:0", "robot")),
      sensor_socket(rsi::Endpoint::parse("127.0.0.1:0", "sensor"));
  RsiTimes times;
  for (const std::string& pose : sim::pose_names())
    for (double payload : test_payloads) {
      ClosedLoopSpec spec = base;
      spec.motion.pose = pose;
      spec.motion.payload_kg = payload;
      time_rsi_motion(robot, spec, config, &robot_socket, &sensor_socket, &times);
    }
  const Percentiles a = percentiles(times.answer_us), r = percentiles(times.round_trip_us);
  if (report) {
    std::fprintf(report,
                 "RSI client cycle (receive, parse, safe-brake step with learned bounds, write, send), A1, %zu cycles:\n",
                 times.answer_us.size());
    std::fprintf(report,
                 "  answer: p50 %.1f us  p99 %.1f us  max %.1f us;  round trip on loopback: p50 %.1f us  p99 %.1f us  "
                 "max %.1f us\n",
                 a.p50, a.p99, a.max, r.p50, r.p99, r.max);
  }
  return {{"cycles", times.answer_us.size()},
          {"lost", times.lost},
          {"answer_us", p50_p99_max(a)},
          {"round_trip_us", p50_p99_max(r)}};
}

closed_loop::RobustnessOptions robustness_options(int cells, double spread) {
  closed_loop::RobustnessOptions o;
  o.cells = cells;
  o.spread = spread;
  o.jobs = closed_loop::default_jobs();
  o.out = temporary_folder("robustness").string();
  std::string why;
  // Its messages name the sweep's options; here they are --robustness-*.
  if (!o.IsValid(&why)) throw std::invalid_argument("--robustness-" + why.substr(2));
  return o;
}

nlohmann::json robustness(const closed_loop::RobustnessOptions& o, std::FILE* report) {
  const fs::path dir = o.out;
  fs::remove_all(dir);
  const auto t0 = Clock::now();
  closed_loop::RobustnessSummary s;
  try {
    s = closed_loop::run_robustness(o);
  } catch (...) {
    fs::remove_all(dir);
    throw;
  }
  const double wall = seconds_since(t0);
  fs::remove_all(dir);
  std::vector<double> record, train, plan;
  for (const closed_loop::CellResult& c : s.cells) {
    record.push_back(c.record_s);
    train.push_back(c.train_s);
    plan.push_back(c.plan_s);
  }
  const Percentiles r = percentiles(record), t = percentiles(train), p = percentiles(plan);
  const auto part = [](double total, const Percentiles& per_cell) {
    return nlohmann::json{{"total_s", total}, {"per_cell_s", p50_p99_max(per_cell)}};
  };
  if (report) {
    std::fprintf(report, "twin robustness --cells %d --spread %g, %d workers: %.1f s wall (%zu runs, %zu stops)\n",
                 o.cells, o.spread, o.jobs, wall, s.stats.runs, s.stats.stops);
    const auto line = [&](const char* what, double total, const Percentiles& q) {
      std::fprintf(report, "  %-9s %.1f s (per cell p50 %.1f  p99 %.1f  max %.1f s)\n", what, total, q.p50, q.p99, q.max);
    };
    line("recording", s.record_s, r);
    line("training", s.train_s, t);
    line("planning", s.plan_s, p);
  }
  return {{"cells", o.cells},         {"spread", o.spread},       {"jobs", o.jobs},
          {"wall_s", wall},           {"runs", s.stats.runs},     {"stops", s.stats.stops},
          {"recording", part(s.record_s, r)}, {"training", part(s.train_s, t)}, {"planning", part(s.plan_s, p)}};
}

}  // namespace twin::benchmarks
