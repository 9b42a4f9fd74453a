// twin demo: the main job on the embedded default, end to end, into a report
// folder that opens from disk: the learned Limiter (recorded and trained on first
// use), the default motion planned in closed loop against the twin through the
// RSI endpoints in lock-step, the same run in process (traced), playbacks at the
// limits with their controlled stops, renders, an MP4, plots and a summary.
#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <iostream>
#include <thread>

#include "twin/closed_loop/closed_loop.hpp"
#include "commands.hpp"
#include "twin/closed_loop/fake_robot.hpp"
#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/models/robot.hpp"
#include "twin/plots/plots.hpp"
#include "twin/renders/render_job.hpp"
#include "twin/sim/truth.hpp"

namespace twin::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using plots::PeaksRequest;
using plots::PlotRequest;
using renders::RenderRequest;

struct DemoOptions {
  std::string out = "out/demo";
  std::string model_dir = "data/models";
  std::string truth = "reference";
  int playbacks = 8;
  bool json = false;
  std::string command_line, commit;  // said in the report, so that it can be rerun
};

// "demo [k/n] what ... 1.2 s" on stderr, so that stdout stays the summary.
class Steps {
 public:
  explicit Steps(int total) : total_(total) {}
  template <class F>
  auto run(const char* what, F&& f) {
    std::fprintf(stderr, "demo [%d/%d] %s ...\n", ++done_, total_, what);
    const auto t0 = Clock::now();
    struct Report {
      Clock::time_point t0;
      ~Report() { std::fprintf(stderr, "           %.1f s\n", std::chrono::duration<double>(Clock::now() - t0).count()); }
    } report{t0};
    return f();
  }

 private:
  int total_, done_ = 0;
};

// twin serve and twin drive in one process, on loopback, in lock-step.
std::pair<nlohmann::json, nlohmann::json> run_over_rsi(const ClosedLoopSpec& spec, const std::string& log) {
  DriveOptions drive;
  drive.listen = "127.0.0.1:0";
  drive.spec = spec;
  ServeOptions serve;
  serve.motion = spec.motion;
  serve.lockstep = true;
  serve.log = log;
  const auto [robot, client] = run_serve_and_drive(serve, drive);
  return {to_json(robot), to_json(client)};
}

std::string utc_date() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  return text;
}

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return out;
}

void write_index(const fs::path& dir, const nlohmann::json& summary,
                 const std::vector<std::pair<std::string, std::string>>& stills,
                 const std::vector<std::pair<std::string, std::string>>& plots) {
  std::string h =
      "<!doctype html><html><head><meta charset=\"utf-8\"><title>KR 210 twin demo</title><style>"
      "body{font-family:sans-serif;margin:2em;max-width:1300px}table{border-collapse:collapse}"
      "td,th{border:1px solid #999;padding:4px 10px;text-align:left}img,video{max-width:100%}"
      ".grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(300px,1fr));gap:8px}"
      "</style></head><body><h1>KR 210 R2700 extra on its track: the demo</h1>\n";
  const nlohmann::json& m = summary["motion"];
  h += "<p>" + html_escape(m["axis"].get<std::string>() + ", pose " + m["pose"].get<std::string>() + ", " +
                           std::to_string(m["payload_kg"].get<int>()) + " kg") +
       ": safe-brake on the learned envelope, streamed over RSI (lock-step, loopback) into the emulated KR C4 "
       "under the reference Limiter.</p>\n<table><tr><th>what</th><th>value</th></tr>\n";
  const nlohmann::json& rsi = summary["rsi"];
  const auto row = [&](const std::string& what, const std::string& value) {
    h += "<tr><td>" + html_escape(what) + "</td><td>" + html_escape(value) + "</td></tr>\n";
  };
  char buf[200];
  const nlohmann::json& in_process = summary["in_process"];
  row("reached", rsi["reached"].get<bool>() ? "yes" : "no");
  row("controlled stops", std::to_string(summary["robot"]["stops"].get<int>()));
  std::snprintf(buf, sizeof buf, "%.3f s against %.3f s: %.4f", in_process["time_to_target"].get<double>(),
                in_process["ptp_time"].get<double>(), rsi["time_ratio"].get<double>());
  row("time to target against the controller's own 100 % PTP", buf);
  std::snprintf(buf, sizeof buf, "%.2e deg measured at rest (the robot's last report over RSI: %.2e deg); the last "
                "command's: %.2e deg", in_process["final_error"].get<double>(), rsi["final_error"].get<double>(),
                in_process["final_command_error"].get<double>());
  row("final error", buf);
  std::snprintf(buf, sizeof buf, "p50 %.1f us, p99 %.1f us, max %.1f us", rsi["cycle_us_p50"].get<double>(),
                rsi["cycle_us_p99"].get<double>(), rsi["cycle_us_max"].get<double>());
  row("per-cycle compute (receive, parse, plan, write)", buf);
  row("late packets", std::to_string(summary["robot"]["late_packets"].get<int>()));
  row("final state over RSI = in process, to the last digit", summary["identical_in_process"].get<bool>() ? "yes" : "no");
  std::snprintf(buf, sizeof buf, "%d of %d stopped", summary["playbacks"]["stopped"].get<int>(),
                summary["playbacks"]["runs"].get<int>());
  row("playbacks planned at 98.5 % of the true limits, monitor jitter 0.5 %", buf);
  const nlohmann::json& run = summary["run"];
  row("command", run["command"].get<std::string>());
  row("commit, date", run["commit"].get<std::string>() + ", " + run["date"].get<std::string>());
  h += "</table>\n<h2>The motion</h2><video src=\"motion.mp4\" controls loop muted></video>\n<div class=\"grid\">";
  for (const char* camera : {"thesis", "side", "top"})
    h += std::string("<figure><img src=\"stills/") + camera + ".png\"><figcaption>" + camera + "</figcaption></figure>";
  h += "</div>\n<h2>Plots</h2>\n";
  std::snprintf(buf, sizeof buf, "%d of %d", summary["playbacks"]["stopped"].get<int>(), summary["playbacks"]["runs"].get<int>());
  h += std::string("<p>The playbacks are the expected finding, not a fault: one input planned at 98.5 % of the true "
                   "limits, played ") + buf + " times stopped, each at its own place, because the monitor measures "
       "with 0.5 % jitter and the input runs within 1.5 % of its limits. The thesis saw the same non-determinism on the "
       "real cell, 7 of 8 playbacks stopped (figure 2-5: A2, 70 kg, conf1); its margin to the limits is not known, so "
       "only the kind of finding compares, not the count. The planner's own runs above keep 2.5 % and do not stop.</p>\n";
  for (const auto& [file, caption] : plots)
    h += "<figure><img src=\"" + file + "\"><figcaption>" + html_escape(caption) + "</figcaption></figure>\n";
  h += "<h2>The thesis's poses</h2><div class=\"grid\">";
  for (const auto& [file, caption] : stills)
    h += "<figure><img src=\"poses/" + file + "\"><figcaption>" + html_escape(caption) + "</figcaption></figure>";
  h += "</div>\n<h2>Files</h2><ul><li><a href=\"summary.json\">summary.json</a></li><li><a href=\"trace.csv\">trace.csv</a>"
       "</li><li><a href=\"motion.csv\">motion.csv</a> (the run as a recording)</li><li><a href=\"rsi/robot.log\">rsi/robot.log"
       "</a> (every datagram)</li><li><a href=\"model/kr210.xml\">model/kr210.xml</a> (MJCF)</li></ul></body></html>\n";
  limiter::write_file_atomically((dir / "index.html").string(), h);
}

nlohmann::json demo(const DemoOptions& o) {
  if (o.playbacks < 1 || o.playbacks > 64) throw std::invalid_argument("--playbacks: expected 1..64");
  const fs::path dir = o.out;
  fs::create_directories(dir / "rsi");
  const models::RobotDescription robot = models::load_default_robot();
  MotionOptions motion;
  motion.joints = "A1";
  motion.spec.pose = "transp";
  motion.spec.payload_kg = 76;
  finish_motion_options(&motion);
  // Another cell than the nominal one: the learner records and trains on that
  // cell (its own grid and models, under data/cells/), as on a real cell.
  const sim::TruthSpec truth = sim::parse_truth(o.truth);
  motion.spec.limiter = o.truth;
  ClosedLoopSpec spec;
  spec.motion = motion.spec;
  spec.model_dir = o.model_dir;
  spec.truth = o.truth;
  std::string cell_data;
  if (truth.kind == sim::TruthSpec::Kind::kCell) {
    if (o.model_dir != DemoOptions().model_dir)
      throw std::invalid_argument("--model: with --truth cell:FILE the models are the cell's own, under data/cells/");
    const std::string folder = "data/cells/" + truth.key.substr(5);
    cell_data = folder + "/data";
    spec.data = cell_data;
    spec.model_dir = folder + "/models";
  }
  Steps steps(7);

  steps.run("the model (MJCF, 76 kg barbell)", [&] {
    fs::create_directories(dir / "model");
    limiter::write_file_atomically((dir / "model" / "kr210.xml").string(),
                                   models::make_mjcf(robot, models::barbell_payload(spec.motion.payload_kg)));
    return 0;
  });
  steps.run("the learned Limiter (the A1 grid recorded and its envelope trained on first use)", [&] {
    if (!cell_data.empty()) record_grid(cell_data, {0}, 1, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())),
                                        GridKind::kThesis, o.truth);
    return closed_loop::prepare_models(spec, true), 0;
  });
  const auto [robot_summary, rsi_summary] = steps.run("closed loop over RSI: twin serve + twin drive, lock-step",
                                                      [&] { return run_over_rsi(spec, (dir / "rsi" / "robot.log").string()); });
  nlohmann::json playbacks = {{"runs", o.playbacks}, {"stopped", 0}, {"stop_times_s", nlohmann::json::array()}};
  const ClosedLoopResult run = steps.run("the same in process, traced; playbacks at the limits", [&] {
    const ClosedLoopResult r = run_closed_loop(robot, spec);
    write_trace((dir / "trace.csv").string(), r, spec.motion);
    write_run_recording((dir / "motion.csv").string(), r, spec.motion);
    // Thesis figure 2-5: one input at the limits, played back with the monitor's
    // jitter seeded differently, stops sometimes and at different places.
    fs::create_directories(dir / "playbacks");
    for (int k = 1; k <= o.playbacks; ++k) {
      ClosedLoopSpec p = spec;
      p.bounds = BoundsKind::kOracle;
      p.margin = 0.985;  // at the monitor's jitter (0.5 %): some stop, at different places
      p.motion.seed = k;
      const ClosedLoopResult pr = run_closed_loop(robot, p);
      char name[32];
      std::snprintf(name, sizeof name, "playback_%02d.csv", k);
      write_trace((dir / "playbacks" / name).string(), pr, p.motion);
      if (!pr.stops.empty()) {
        playbacks["stopped"] = playbacks["stopped"].get<int>() + 1;
        playbacks["stop_times_s"].push_back(pr.stops[0].time);
      }
    }
    return r;
  });
  std::vector<std::pair<std::string, std::string>> stills;  // file, caption
  steps.run("renders: the motion as MP4, stills from three cameras, the thesis's poses", [&] {
    RenderRequest video;
    video.recording = (dir / "motion.csv").string();
    video.mp4 = (dir / "motion.mp4").string();
    video.path = true;
    render_recording(video);
    // One still per camera, at the middle of the motion, with the flange's path.
    limiter::Recording rec = limiter::read_recording(video.recording);
    const size_t middle = rec.time_s.size() / 2;
    limiter::Recording half = rec;
    half.time_s.resize(middle + 1);
    half.position_kuka.resize(middle + 1);
    const std::string half_path = (dir / "stills" / "first_half.csv").string();
    fs::create_directories(dir / "stills");
    limiter::write_recording(half_path, half);
    for (const char* camera : {"thesis", "side", "top"}) {
      RenderRequest still;
      still.recording = half_path;
      still.camera = camera;
      still.path = true;
      still.every = static_cast<int>(middle);
      still.out = (dir / "stills" / camera).string();
      render_recording(still);
      fs::rename(dir / "stills" / camera / "frame_00001.png", dir / "stills" / (std::string(camera) + ".png"));
      fs::remove_all(dir / "stills" / camera);
    }
    fs::remove(half_path);
    RenderRequest poses;
    poses.poses = true;
    poses.width = 480;
    poses.height = 360;
    poses.out = (dir / "poses").string();
    render_poses(poses);
    // Each still captioned with its joint values, from the index render_poses wrote.
    std::ifstream index_file(dir / "poses" / "index.json");
    for (const nlohmann::json& still : nlohmann::json::parse(index_file)["stills"]) {
      std::string caption = still["axis"].get<std::string>() + " " + still["pose"].get<std::string>() + ":";
      char value[48];
      for (int i = 0; i < models::kAxes; ++i) {
        std::snprintf(value, sizeof value, " %s %g", models::axis_name(i), still["position"][models::axis_name(i)].get<double>());
        caption += value;
      }
      std::snprintf(value, sizeof value, "; %s moves to %g %s", still["axis"].get<std::string>().c_str(),
                    still["target"].get<double>(), still["units"].get<std::string>().c_str());
      stills.push_back({still["file"].get<std::string>(), caption + value});
    }
    return 0;
  });
  std::vector<std::pair<std::string, std::string>> plots;
  steps.run("plots (gnuplot; the next-sample models trained on first use)", [&] {
    fs::create_directories(dir / "plots");
    const auto draw = [&](const std::string& kind, const std::string& in, const std::string& file,
                          const std::string& caption) {
      PlotRequest p;
      p.kind = kind;
      p.in = in;
      p.out = (dir / "plots" / file).string();
      draw_plot(p);
      plots.push_back({"plots/" + file, caption});
    };
    draw("trace", (dir / "trace.csv").string(), "trace.png",
         "The run against the true limits (thesis figures 4-2, 5-2): position, v, a, j of the command, tracking error");
    draw("stops", (dir / "playbacks").string(), "playbacks.png",
         "Playbacks at 98.5 % of the true limits against the monitor's 0.5 % jitter: which stopped, and where (thesis figure 2-5)");
    LearningOptions learning;
    learning.joints = "A1";
    learning.data = cell_data;
    PeaksRequest peaks;
    peaks.data = learning.data_dirs().front();
    peaks.joint = "A1";
    peaks.out = (dir / "plots" / "peaks_A1.csv").string();
    write_peaks(peaks);
    draw("peaks", peaks.out, "peaks_A1.png", "A1: peak acceleration and jerk against payload per pose (thesis figures 2-20, 2-21)");
    // The next-sample predictors of chapter 3 on a held-out motion (76 kg, transp).
    const limiter::Dataset d = limiter::build_dataset(learning.data_dirs(), 0, learning.dataset_options());
    // Trained on first use, then cached while it matches this dataset and these
    // options; a cached file says which alpha, gamma it has.
    const auto predictions = [&](limiter::ModelKind kind, const std::string& model_dir, const std::string& out) {
      learning.model = model_dir;
      std::unique_ptr<limiter::BoundsPredictor> model = learning.fresh_model(kind, d);
      if (!model) model = learning.train_and_save(kind, d, nullptr);
      write_predictions((dir / out).string(), *model, d);
      char label[96];
      if (kind == limiter::ModelKind::kXgb) std::snprintf(label, sizeof label, "xgb (squared error)");
      else std::snprintf(label, sizeof label, "alpha %g gamma %g", model->info().alpha, model->info().gamma);  // no comma: the list separator
      return label + std::string("=") + (dir / out / limiter::to_string(kind) / "A1" / "transp_076kg_0.csv").string();
    };
    std::string compared;
    for (limiter::ModelKind kind : {limiter::ModelKind::kXgb, limiter::ModelKind::kXgbConservative}) {
      const std::string labelled = predictions(kind, spec.model_dir, "predictions");
      compared += (compared.empty() ? "" : ",") + labelled;
      const std::string name = limiter::to_string(kind);
      draw("prediction", labelled.substr(labelled.find('=') + 1), "prediction_" + name + ".png",
           "A1, " + name + ": the next sample's v, a, j predicted on a held-out motion (76 kg, transp) and the error "
           "(thesis figures 3-3..3-7)");
    }
    // A more conservative pair beside it (thesis figure 5-4).
    learning.training.alpha = 0.2;
    learning.training.gamma = 1.5;
    compared += "," + predictions(limiter::ModelKind::kXgbConservative, spec.model_dir + "/alpha0.2_gamma1.5",
                                  "predictions_alpha0.2_gamma1.5");
    draw("compare", compared, "compare_alpha_gamma.png",
         "A1: squared error and the conservative objective (3-3) with two (alpha, gamma) pairs on the same held-out "
         "motion (thesis figure 5-4)");
    return 0;
  });
  const nlohmann::json in_process = closed_loop_json(run);
  nlohmann::json summary = {
      {"motion", {{"axis", "A1"}, {"pose", spec.motion.pose}, {"payload_kg", spec.motion.payload_kg}}},
      {"rsi", rsi_summary},
      {"robot", robot_summary},
      {"in_process", in_process},
      {"identical_in_process", robot_summary["final_position"] == in_process["final_position"]},
      {"playbacks", playbacks},
      {"report", fs::absolute(dir / "index.html").lexically_normal().string()},
      {"run", {{"command", o.command_line}, {"commit", o.commit}, {"date", utc_date()}}}};
  steps.run("the report (index.html)", [&] {
    limiter::write_file_atomically((dir / "summary.json").string(), summary.dump(2) + "\n");
    write_index(dir, summary, stills, plots);
    return 0;
  });
  return summary;
}

}  // namespace

void register_demo(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "the main job on the embedded default: learn, plan over RSI, render, plot, report");
  auto* o = new DemoOptions;
  cmd->add_option("--out", o->out, "the report folder")->capture_default_str();
  cmd->add_option("--model", o->model_dir, "learned models (trained here on first use)")->capture_default_str();
  cmd->add_option("--playbacks", o->playbacks, "playbacks at the limits (thesis figure 2-5)")->capture_default_str();
  cmd->add_option("--truth", o->truth,
                  "the cell the twin plays: reference, or cell:FILE (twin cell; its grid and models go to data/cells/)")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("demo", [&] {
      o->command_line = command_line();
      o->commit = build_commit();
      const auto t0 = Clock::now();
      nlohmann::json summary = demo(*o);
      summary["wall_s"] = std::chrono::duration<double>(Clock::now() - t0).count();
      if (o->json) {
        std::cout << summary.dump() << std::endl;
        return;
      }
      const nlohmann::json& r = summary["rsi"];
      std::printf("demo: %s, %d controlled stops, time ratio %.4f, final error %.1e deg, cycle p99 %.1f us (%.0f s)\n",
                  r["reached"].get<bool>() ? "reached" : "NOT reached", summary["robot"]["stops"].get<int>(),
                  r["time_ratio"].get<double>(), r["final_error"].get<double>(), r["cycle_us_p99"].get<double>(),
                  summary["wall_s"].get<double>());
      std::printf("%s\n", summary["report"].get<std::string>().c_str());
    });
  });
}

}  // namespace twin::app
