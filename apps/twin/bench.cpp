// twin bench: the twin's speed (multiple of real time) and the grid's wall time.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <thread>
#include <unistd.h>

#include "twin/closed_loop/closed_loop.hpp"
#include "commands.hpp"
#include "twin/closed_loop/sensor_client.hpp"
#include "twin/closed_loop/robustness.hpp"
#include "twin/rsi/udp.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/models/robot.hpp"

namespace twin::app {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;


// A synchronized 7-axis PTP with the heaviest thesis payload, and back.
struct BenchMotion {
  models::JointVector start_kuka{-90, -120, 110, -90, -60, -90, -4000};
  models::JointVector target_kuka{90, -60, 60, 90, 60, 90, -2000};
};

// Training time of every model on the whole train split of each axis, and the
// latency of one prediction (v, a and j together), timed call by call.
nlohmann::json bench_learning(const std::string& data, const std::string& joints, int predictions, bool print) {
  LearningOptions learning;
  learning.data = data;
  learning.joints = joints;
  const std::vector<std::string> dir = learning.data_dirs();
  nlohmann::json out;
  std::map<std::string, std::vector<double>> latency_us;
  for (int axis : parse_joints(joints)) {
    const limiter::Dataset d = limiter::build_dataset(dir, axis, learning.dataset_options());
    const std::vector<size_t> rows = d.rows(false);
    double total = 0;
    nlohmann::json axis_out;
    for (limiter::ModelKind kind : limiter::all_model_kinds()) {
      limiter::TrainingReport report;
      const auto model = limiter::train_predictor(kind, d, rows, learning.training, &report);
      total += report.seconds;
      axis_out[limiter::to_string(kind)]["train_s"] = report.seconds;
      std::vector<double>& us = latency_us[limiter::to_string(kind)];
      limiter::Bounds b;
      for (int k = 0; k < predictions; ++k) {
        const limiter::FeatureVector& x = d.x[(static_cast<size_t>(k) * 7919) % d.x.size()];
        const auto t0 = Clock::now();
        model->predict(x, &b);
        us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
      }
    }
    axis_out["train_all_s"] = total;
    axis_out["rows"] = rows.size();
    out["train"][models::axis_name(axis)] = axis_out;
    if (print)
      std::printf("training on the whole train split of %s (%zu rows): linear %.2f s, rf %.1f s, xgb %.1f s, "
                  "xgb_conservative %.1f s; all %.1f s\n",
                  models::axis_name(axis), rows.size(), axis_out["linear"]["train_s"].get<double>(),
                  axis_out["rf"]["train_s"].get<double>(), axis_out["xgb"]["train_s"].get<double>(),
                  axis_out["xgb_conservative"]["train_s"].get<double>(), total);
  }
  for (const auto& [kind, us] : latency_us) {
    const Percentiles p = percentiles(us);
    out["predict_us"][kind] = {{"p50", p.p50}, {"p99", p.p99}, {"max", p.max}, {"calls", us.size()}};
    if (print)
      std::printf("one prediction (v, a, j), %s: p50 %.2f us  p99 %.2f us  max %.1f us (%zu calls)\n", kind.c_str(),
                  p.p50, p.p99, p.max, us.size());
  }
  return out;
}

// safe-brake's cycle (planner step with its bounds) over whole closed-loop runs,
// pooled: every single-axis motion of the test split, and 7-axis motions.
nlohmann::json bench_planner(const models::RobotDescription& robot, bool print) {
  ClosedLoopSpec base;
  base.bounds = BoundsKind::kReal;
  closed_loop::prepare_models([&] {
    ClosedLoopSpec s = base;
    s.motion.joints = {0, 1, 2, 3, 4, 5, 6};
    return s;
  }());
  std::vector<double> one_axis, seven_axes;
  for (int axis = 0; axis < models::kAxes; ++axis)
    for (const std::string& pose : sim::pose_names())
      for (double payload : {6.0, 76.0}) {
        ClosedLoopSpec spec = base;
        spec.motion.joints = {axis};
        spec.motion.pose = pose;
        spec.motion.payload_kg = payload;
        const ClosedLoopResult r = run_closed_loop(robot, spec);
        one_axis.insert(one_axis.end(), r.cycle_us.begin(), r.cycle_us.end());
      }
  for (double payload : {6.0, 76.0, 176.0}) {
    ClosedLoopSpec spec = base;
    spec.motion.joints = {0, 1, 2, 3, 4, 5, 6};
    spec.motion.pose = "transp";
    spec.motion.payload_kg = payload;
    spec.motion.target_kuka = {0, -100, 90, -90, -60, 90, -3000};
    const ClosedLoopResult r = run_closed_loop(robot, spec);
    seven_axes.insert(seven_axes.end(), r.cycle_us.begin(), r.cycle_us.end());
  }
  const Percentiles a = percentiles(one_axis), b = percentiles(seven_axes);
  if (print) {
    std::printf("safe-brake cycle incl. bounds, 1 axis (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                one_axis.size(), a.p50, a.p99, a.max);
    std::printf("safe-brake cycle incl. bounds, 7 axes (%zu cycles): p50 %.1f us  p99 %.1f us  max %.1f us\n",
                seven_axes.size(), b.p50, b.p99, b.max);
  }
  return {{"one_axis", {{"cycles", one_axis.size()}, {"p50_us", a.p50}, {"p99_us", a.p99}, {"max_us", a.max}}},
          {"seven_axes", {{"cycles", seven_axes.size()}, {"p50_us", b.p50}, {"p99_us", b.p99}, {"max_us", b.max}}}};
}

// The sensor's cycle as a cell sees it, over loopback UDP: a <Rob> arrives, is
// parsed, safe-brake steps on its learned bounds, the <Sen> is written and sent.
// Timed from the receive's return to the send's return (answer), and from the
// robot's send to the answer's arrival (round trip). The robot side here only
// echoes the commands as its pose: this times the client, not the twin.
nlohmann::json bench_rsi(const models::RobotDescription& robot, bool print) {
  const rsi::RsiConfig config = rsi::read_config_or_example("");
  const rsi::Layout layout(config);
  rsi::UdpSocket robot_socket(rsi::Endpoint::parse("127.0.0.1:0", "robot")),
      sensor_socket(rsi::Endpoint::parse("127.0.0.1:0", "sensor"));
  const rsi::Endpoint sensor_at = sensor_socket.local();
  ClosedLoopSpec base;
  base.bounds = BoundsKind::kReal;
  base.motion.joints = {0};
  closed_loop::prepare_models(base);
  std::vector<double> answer_us, round_trip_us;
  char rob_text[rsi::kMaxDatagram], in[rsi::kMaxDatagram + 1], out[rsi::kMaxDatagram];
  int lost = 0;
  for (const std::string& pose : sim::pose_names())
    for (double payload : {6.0, 76.0}) {
      ClosedLoopSpec spec = base;
      spec.motion.pose = pose;
      spec.motion.payload_kg = payload;
      StreamingPlanner plan(robot, spec);
      SensorClient client(config, &plan, {});
      rsi::RobotMessage rob;
      rob.aipos.present = rob.eipos.present = true;
      for (int i = 0; i < 6; ++i) rob.aipos.v[i] = models::to_kuka(i, plan.start()[i]);
      rob.eipos.v[0] = models::to_kuka(models::kE1, plan.start()[models::kE1]);
      for (std::uint64_t ipoc = 1000; !client.stop_sent(); ipoc += 4) {
        rob.ipoc = ipoc;
        const size_t n = layout.write_robot(rob, rob_text, sizeof rob_text);
        const auto sent = Clock::now();
        robot_socket.send_to(sensor_at, rob_text, n);
        rsi::Endpoint from;
        const long got = sensor_socket.receive(in, rsi::kMaxDatagram, &from, 1000000);
        const auto t0 = Clock::now();
        rsi::RobotMessage received;
        if (got <= 0 || rsi::parse_robot_message(std::string_view(in, got), &received) != rsi::ParseStatus::kOk)
          throw std::runtime_error("bench --rsi: a <Rob> was lost on loopback");
        const size_t m = client.answer(received, out, sizeof out);
        sensor_socket.send_to(from, out, m);
        const auto t1 = Clock::now();
        rsi::SensorMessage sen;
        const long back = robot_socket.receive(in, rsi::kMaxDatagram, &from, 1000000);
        const auto t2 = Clock::now();
        if (back <= 0 || rsi::parse_sensor_message(std::string_view(in, back), config.sentype, &sen) != rsi::ParseStatus::kOk ||
            sen.ipoc != ipoc) {
          ++lost;
          continue;
        }
        answer_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        round_trip_us.push_back(std::chrono::duration<double, std::micro>(t2 - sent).count());
        for (int i = 0; i < 6; ++i) rob.aipos.v[i] = models::to_kuka(i, plan.start()[i]) + sen.ak.v[i];
        rob.eipos.v[0] = models::to_kuka(models::kE1, plan.start()[models::kE1]) + sen.ek.v[0];
      }
    }
  const Percentiles a = percentiles(answer_us), r = percentiles(round_trip_us);
  if (print) {
    std::printf("RSI client cycle (receive, parse, safe-brake step with learned bounds, write, send), A1, %zu cycles:\n",
                answer_us.size());
    std::printf("  answer: p50 %.1f us  p99 %.1f us  max %.1f us;  round trip on loopback: p50 %.1f us  p99 %.1f us  max %.1f us\n",
                a.p50, a.p99, a.max, r.p50, r.p99, r.max);
  }
  return {{"cycles", answer_us.size()}, {"lost", lost},
          {"answer_us", {{"p50", a.p50}, {"p99", a.p99}, {"max", a.max}}},
          {"round_trip_us", {{"p50", r.p50}, {"p99", r.p99}, {"max", r.max}}}};
}

// The wall time of a robustness sweep from nothing (a fresh folder) and its parts,
// summed over the cells and per cell. The parts run `jobs` workers each, so
// they add up to the wall time.
closed_loop::RobustnessOptions robustness_bench_options(int cells, double spread) {
  closed_loop::RobustnessOptions o;
  o.cells = cells;
  o.spread = spread;
  o.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.out = (fs::temp_directory_path() / ("twin-bench-robustness-" + std::to_string(::getpid()))).string();
  std::string why;
  // Its messages name the sweep's options; here they are --robustness-*.
  if (!o.IsValid(&why)) throw std::invalid_argument("--robustness-" + why.substr(2));
  return o;
}

nlohmann::json bench_robustness(int cells, double spread, bool print) {
  const closed_loop::RobustnessOptions o = robustness_bench_options(cells, spread);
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
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  fs::remove_all(dir);
  std::vector<double> record, train, plan;
  for (const closed_loop::CellResult& c : s.cells) {
    record.push_back(c.record_s);
    train.push_back(c.train_s);
    plan.push_back(c.plan_s);
  }
  const Percentiles r = percentiles(record), t = percentiles(train), p = percentiles(plan);
  const auto part = [](double total, const Percentiles& per_cell) {
    return nlohmann::json{{"total_s", total}, {"per_cell_s", {{"p50", per_cell.p50}, {"p99", per_cell.p99}, {"max", per_cell.max}}}};
  };
  if (print) {
    std::printf("twin robustness --cells %d --spread %g, %d workers: %.1f s wall (%zu runs, %zu stops)\n", cells, spread,
                o.jobs, wall, s.stats.runs, s.stats.stops);
    std::printf("  recording %.1f s (per cell p50 %.1f  p99 %.1f  max %.1f s)\n", s.record_s, r.p50, r.p99, r.max);
    std::printf("  training  %.1f s (per cell p50 %.1f  p99 %.1f  max %.1f s)\n", s.train_s, t.p50, t.p99, t.max);
    std::printf("  planning  %.1f s (per cell p50 %.1f  p99 %.1f  max %.1f s)\n", s.plan_s, p.p50, p.p99, p.max);
  }
  return {{"cells", cells}, {"spread", spread}, {"jobs", o.jobs}, {"wall_s", wall}, {"runs", s.stats.runs},
          {"stops", s.stats.stops}, {"recording", part(s.record_s, r)}, {"training", part(s.train_s, t)},
          {"planning", part(s.plan_s, p)}};
}

}  // namespace

void register_bench(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "speed of the twin (x real time) and wall time of record-grid");
  struct Options {
    int repeat = 20;
    bool grid = false;
    bool learning = false;
    bool planner = false;
    bool rsi = false;
    bool robustness = false;
    int robustness_cells = 20;
    double robustness_spread = 0.15;
    int predictions = 20000;
    std::string data;
    std::string joints = "A1,A2,A3,A4,A5,A6,E1";
    bool json = false;
  };
  auto* o = new Options;
  cmd->add_option("--repeat", o->repeat, "runs of the 7-axis PTP")->capture_default_str();
  cmd->add_flag("--grid", o->grid, "also time `record-grid` for all 7 axes (about a minute)");
  cmd->add_flag("--learning", o->learning,
                "also time training every model on the whole grid of each axis, and single predictions");
  cmd->add_flag("--planner", o->planner,
                "also time safe-brake's cycle (bounds included) in closed loop: the test split's single-axis motions, "
                "and 7-axis motions");
  cmd->add_flag("--rsi", o->rsi,
                "also time the RSI client's cycle over loopback UDP: receive, parse, plan, write, send (A1, the 8 test "
                "split motions)");
  cmd->add_flag("--robustness", o->robustness,
                "also time `twin robustness` from an empty folder, with its parts (recording, training, planning)");
  cmd->add_option("--robustness-cells", o->robustness_cells, "cells of --robustness")->capture_default_str();
  cmd->add_option("--robustness-spread", o->robustness_spread, "spread of --robustness")->capture_default_str();
  cmd->add_option("--predictions", o->predictions, "timed single predictions per model (--learning)")
      ->capture_default_str();
  cmd->add_option("--data", o->data, "recordings for --learning (default: the thesis grid, recorded on first use)");
  cmd->add_option("--joint", o->joints, "axes for --learning")->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o, cmd] {
    guarded("bench", [&] {
      if (o->repeat < 1) throw std::invalid_argument("--repeat: expected >= 1");
      if (o->predictions < 1) throw std::invalid_argument("--predictions: expected >= 1");
      if (!o->robustness && (cmd->count("--robustness-cells") || cmd->count("--robustness-spread")))
        throw std::invalid_argument("--robustness-cells, --robustness-spread: only with --robustness");
      if (o->robustness) robustness_bench_options(o->robustness_cells, o->robustness_spread);
      const models::RobotDescription robot = models::load_default_robot();
      const BenchMotion motion;
      sim::JointVector start, target;
      for (int i = 0; i < models::kAxes; ++i) {
        start[i] = models::from_kuka(i, motion.start_kuka[i]);
        target[i] = models::from_kuka(i, motion.target_kuka[i]);
      }
      std::vector<double> factors, cycle_us, setup_ms;
      double sim_s = 0;
      for (int r = 0; r < o->repeat; ++r) {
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
        const double wall = std::chrono::duration<double>(Clock::now() - t1).count();
        if (!result.ok()) throw std::runtime_error("bench motion failed: " + result.error);
        sim_s = result.time.back();
        factors.push_back(sim_s / wall);
        cycle_us.push_back(wall / result.time.size() * 1e6);
        setup_ms.push_back(std::chrono::duration<double>(t1 - t0).count() * 1e3);
      }
      const Percentiles f = percentiles(factors), c = percentiles(cycle_us), u = percentiles(setup_ms);
      nlohmann::json summary = {{"motion_s", sim_s},
                                {"repeat", o->repeat},
                                {"realtime_factor_p50", f.p50},
                                {"realtime_factor_p99", f.p99},
                                {"realtime_factor_max", f.max},
                                {"realtime_factor_min", *std::min_element(factors.begin(), factors.end())},
                                {"cycle_us_p50", c.p50},
                                {"cycle_us_p99", c.p99},
                                {"cycle_us_max", c.max},
                                {"setup_ms_p50", u.p50},
                                {"setup_ms_p99", u.p99},
                                {"setup_ms_max", u.max}};
      if (!o->json) {
        std::printf("7-axis PTP, 176 kg, %.2f s of motion, %d runs on one core\n", sim_s, o->repeat);
        std::printf("  real-time factor of the running twin: p50 %.0fx  p99 %.0fx  max %.0fx  (min %.0fx)\n", f.p50, f.p99, f.max,
                    summary["realtime_factor_min"].get<double>());
        std::printf("  wall per 4 ms cycle (PTP + 4 physics steps with servo, us): p50 %.1f  p99 %.1f  max %.1f\n",
                    c.p50, c.p99, c.max);
        std::printf("  set-up per run (MJCF compile, Limiter, ms): p50 %.1f  p99 %.1f  max %.1f\n", u.p50, u.p99,
                    u.max);
      }
      if (o->grid) {
        const fs::path dir = fs::temp_directory_path() / ("twin-bench-grid-" + std::to_string(::getpid()));
        fs::remove_all(dir);
        const std::string self = fs::read_symlink("/proc/self/exe").string();
        const std::string command = "'" + self + "' record-grid --out '" + dir.string() + "' --json > '" +
                                    (dir.string() + ".json") + "' 2>/dev/null";
        const auto t0 = Clock::now();
        const int rc = std::system(command.c_str());
        const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
        fs::remove_all(dir);
        fs::remove(dir.string() + ".json");
        if (rc != 0) throw std::runtime_error("record-grid failed");
        summary["grid_wall_s"] = wall;
        if (!o->json) std::printf("record-grid, all 7 axes (238 experiments): %.1f s wall\n", wall);
      }
      if (o->learning) summary["learning"] = bench_learning(o->data, o->joints, o->predictions, !o->json);
      if (o->planner) summary["planner"] = bench_planner(robot, !o->json);
      if (o->rsi) summary["rsi"] = bench_rsi(robot, !o->json);
      if (o->robustness)
        summary["robustness"] = bench_robustness(o->robustness_cells, o->robustness_spread, !o->json);
      if (o->json) std::cout << summary.dump() << std::endl;
    });
  });
}

}  // namespace twin::app
