// `twin bench`: how fast the parts run, as the README's speed tables report them
// (p50, p99 and max over many samples, never one run: these machines are noisy).
// Each benchmark returns its figures as JSON and, given a `report` stream, prints
// one human line per figure there.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/closed_loop.hpp"
#include "twin/closed_loop/robustness.hpp"
#include "twin/limiter/dataset.hpp"
#include "twin/limiter/training.hpp"
#include "twin/models/robot.hpp"

namespace twin::benchmarks {

// The running twin: a synchronized 7-axis PTP with the heaviest thesis payload
// and back, `repeat` times: real-time factor, wall per 4 ms cycle, set-up.
nlohmann::json twin_speed(const models::RobotDescription& robot, int repeat, std::FILE* report);

// `twin record-grid` for all 7 axes into a temporary folder, on `jobs` workers.
nlohmann::json grid_wall(int jobs, std::FILE* report);

// Training time of every model on the whole train split of each axis, and the
// latency of one prediction (v, a and j together), timed call by call.
struct LearningBench {
  std::vector<std::string> dirs;  // the recordings
  std::vector<int> axes;
  limiter::DatasetOptions dataset;
  limiter::TrainingOptions training;
  int predictions = 20000;        // timed calls per model and axis
};
nlohmann::json learning(const LearningBench& bench, std::FILE* report);

// safe-brake's and ceres-horizon's cycle (planner step with its bounds) over whole
// closed-loop runs, pooled: every single-axis motion of the test split (its
// payloads from `test_payloads`), and 7-axis motions; and follow's over every target stream
// (*.csv) in the folder `streams`. The models of `base` must be in place.
nlohmann::json planner(const models::RobotDescription& robot, const app::ClosedLoopSpec& base,
                       const std::vector<double>& test_payloads, const std::string& streams, std::FILE* report);

// The sensor's cycle as a cell sees it, over loopback UDP: a <Rob> arrives, is
// parsed, safe-brake steps on its learned bounds, the <Sen> is written and sent.
// The robot side only echoes the commands as its pose: this times the client,
// not the twin. The models of `base` must be in place.
nlohmann::json rsi(const models::RobotDescription& robot, const app::ClosedLoopSpec& base,
                   const std::vector<double>& test_payloads, std::FILE* report);

// The wall time of a robustness sweep from nothing (a fresh temporary folder) and
// its parts, summed over the cells and per cell. Throws naming --robustness-*.
closed_loop::RobustnessOptions robustness_options(int cells, double spread);
nlohmann::json robustness(const closed_loop::RobustnessOptions& options, std::FILE* report);

}  // namespace twin::benchmarks
