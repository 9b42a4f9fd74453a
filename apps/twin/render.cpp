// twin render: off-screen pictures of the twin. A recording's motion as PNG frames
// and/or an MP4, or a still of every thesis pose with an index.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/models/robot.hpp"
#include "twin/renders/render.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::app {
namespace {

namespace fs = std::filesystem;


// Wall time of each render call, for the summary.
class FrameTimer {
 public:
  using Clock = std::chrono::steady_clock;
  void add(Clock::time_point since) {
    ms_.push_back(std::chrono::duration<double, std::milli>(Clock::now() - since).count());
  }
  double percentile(double p) const {
    if (ms_.empty()) return 0;
    std::vector<double> sorted = ms_;
    std::sort(sorted.begin(), sorted.end());
    return sorted[std::min(sorted.size() - 1, static_cast<size_t>(p * (sorted.size() - 1) + 0.5))];
  }

 private:
  std::vector<double> ms_;
};

void make_folder(const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw std::runtime_error("--out: cannot make the folder " + dir +
                                                             (ec ? " (" + ec.message() + ")" : " (a file is in the way)"));
}

renders::RenderOptions render_options(const RenderRequest& o) {
  renders::RenderOptions r;
  r.width = o.width;
  r.height = o.height;
  r.camera = renders::parse_camera(o.camera);
  return r;
}

models::JointVector si_of(const models::JointVector& kuka) {
  models::JointVector q;
  for (int i = 0; i < models::kAxes; ++i) q[i] = models::from_kuka(i, kuka[i]);
  return q;
}

}  // namespace

nlohmann::json render_recording(const RenderRequest& o) {
  if (o.out.empty() && o.mp4.empty()) throw std::invalid_argument("--out/--mp4: --recording needs a frames folder or an MP4 file");
  if (o.every < 0) throw std::invalid_argument("--every: expected >= 1, got " + std::to_string(o.every));
  if (!o.mp4.empty() && (o.width % 2 || o.height % 2))
    throw std::invalid_argument("--width/--height: an MP4 needs even sizes, got " + std::to_string(o.width) + "x" +
                                std::to_string(o.height));
  const renders::RenderOptions options = render_options(o);
  const limiter::Recording rec = limiter::read_recording(o.recording);
  if (rec.position_kuka.empty()) throw std::runtime_error(o.recording + ": no samples");
  const double dt = rec.meta.dt_s;
  const int every = o.every > 0 ? o.every : std::max(1, static_cast<int>(std::lround(0.04 / dt)));
  const double fps = 1 / (every * dt);  // the video runs in real time

  models::Payload payload;
  try {
    payload = models::barbell_payload(rec.meta.payload_kg, rec.meta.disc_offset_m);
  } catch (const std::exception& e) {
    throw std::runtime_error(o.recording + ": payload_kg: " + e.what());
  }
  const models::RobotDescription robot = models::load_default_robot();
  renders::Renderer renderer(robot, payload, options);

  std::vector<models::JointVector> q(rec.position_kuka.size());
  for (size_t k = 0; k < q.size(); ++k) q[k] = si_of(rec.position_kuka[k]);
  std::vector<size_t> frames;
  for (size_t k = 0; k < q.size(); k += every) frames.push_back(k);
  // One camera for the whole video: everything the motion sweeps stays in view.
  renders::Bounds box;
  for (size_t k : frames) box.extend(renderer.bounds(q[k]));
  box.extend(renderer.bounds(q.back()));
  renderer.fit(box);
  std::vector<Eigen::Vector3d> path;
  if (o.path) {
    path.reserve(q.size());
    for (const models::JointVector& sample : q) path.push_back(renderer.flange_position(sample));
  }

  if (!o.out.empty()) make_folder(o.out);
  std::unique_ptr<renders::Mp4Writer> video;
  if (!o.mp4.empty()) {
    const fs::path parent = fs::path(o.mp4).parent_path();
    std::error_code ec;
    if (!parent.empty()) fs::create_directories(parent, ec);
    video = std::make_unique<renders::Mp4Writer>(o.mp4, o.width, o.height, fps);
  }
  FrameTimer timer;
  char label[160];
  for (size_t n = 0; n < frames.size(); ++n) {
    const size_t k = frames[n];
    renders::Frame frame;
    frame.q = q[k];
    if (o.path) {
      frame.path = path.data();
      frame.path_size = k + 1;
    }
    std::snprintf(label, sizeof label, "%s %s, %g kg\nt = %.2f s", rec.meta.joints.c_str(), rec.meta.pose.c_str(),
                  rec.meta.payload_kg, rec.time_s[k] - rec.time_s.front());
    if (!o.no_label) frame.label = label;
    const auto t0 = FrameTimer::Clock::now();
    const renders::Image& image = renderer.render(frame);
    timer.add(t0);
    if (!o.out.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05zu.png", n);
      renders::write_png((fs::path(o.out) / name).string(), image);
    }
    if (video) video->add(image);
  }
  if (video) video->finish();
  return {{"mode", "recording"},
          {"recording", o.recording},
          {"frames", frames.size()},
          {"every", every},
          {"fps", fps},
          {"camera", renders::camera_name(options.camera)},
          {"width", o.width},
          {"height", o.height},
          {"out", o.out},
          {"mp4", o.mp4},
          {"render_ms_p50", timer.percentile(0.5)},
          {"render_ms_p95", timer.percentile(0.95)}};
}

nlohmann::json render_poses(const RenderRequest& o) {
  if (o.out.empty()) throw std::invalid_argument("--out: --poses needs a folder for the stills");
  if (!o.mp4.empty()) throw std::invalid_argument("--mp4: only with --recording");
  const renders::RenderOptions options = render_options(o);
  models::Payload payload;
  try {
    payload = models::barbell_payload(o.payload_kg);
  } catch (const std::invalid_argument& e) {
    std::string why = e.what();
    if (why.rfind("payload: ", 0) == 0) why.erase(0, 9);
    throw std::invalid_argument("--payload: " + why);
  }
  const models::RobotDescription robot = models::load_default_robot();
  renders::Renderer renderer(robot, payload, options);
  make_folder(o.out);

  FrameTimer timer;
  nlohmann::json stills = nlohmann::json::array();
  std::vector<Eigen::Vector3d> path;
  for (const sim::PoseDefinition& pose : sim::thesis_poses()) {
    const models::JointVector q = si_of(pose.position);
    // The pose's motion: the moving joint from its start to its target.
    models::JointVector target = pose.position;
    target[pose.joint] = pose.target;
    const models::JointVector q_target = si_of(target);
    renders::Bounds box = renderer.bounds(q);
    path.clear();
    if (o.path) {
      constexpr int kSteps = 120;
      for (int s = 0; s <= kSteps; ++s) {
        models::JointVector between = q;
        between[pose.joint] = q[pose.joint] + (q_target[pose.joint] - q[pose.joint]) * s / kSteps;
        path.push_back(renderer.flange_position(between));
        if (s % 20 == 0) box.extend(renderer.bounds(between));
      }
    }
    renderer.fit(box);
    const std::string axis = models::axis_name(pose.joint);
    char label[96];
    std::snprintf(label, sizeof label, "%s %s, %g kg", axis.c_str(), pose.name, o.payload_kg);
    renders::Frame frame;
    frame.q = q;
    frame.path = path.empty() ? nullptr : path.data();
    frame.path_size = path.size();
    if (!o.no_label) frame.label = label;
    const auto t0 = FrameTimer::Clock::now();
    const renders::Image& image = renderer.render(frame);
    timer.add(t0);
    const std::string file = axis + "_" + pose.name + ".png";
    renders::write_png((fs::path(o.out) / file).string(), image);
    nlohmann::json position;  // the table's own numbers, free of degree round trips
    for (int i = 0; i < models::kAxes; ++i) position[models::axis_name(i)] = pose.position[i];
    stills.push_back({{"file", file},
                      {"axis", axis},
                      {"pose", pose.name},
                      {"position", position},
                      {"target", pose.target},
                      {"units", models::is_linear(pose.joint) ? "mm" : "deg"}});
  }
  const nlohmann::json index = {{"camera", renders::camera_name(options.camera)},
                                {"width", o.width},
                                {"height", o.height},
                                {"payload_kg", o.payload_kg},
                                {"path", o.path},
                                {"stills", stills}};
  const std::string index_file = (fs::path(o.out) / "index.json").string();
  limiter::write_file_atomically(index_file, index.dump(2) + "\n");
  return {{"mode", "poses"},
          {"out", o.out},
          {"index", index_file},
          {"stills", stills.size()},
          {"camera", renders::camera_name(options.camera)},
          {"width", o.width},
          {"height", o.height},
          {"payload_kg", o.payload_kg},
          {"render_ms_p50", timer.percentile(0.5)},
          {"render_ms_p95", timer.percentile(0.95)}};
}

namespace {

}  // namespace

void register_render(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "off-screen pictures: a recording as PNG frames or MP4, or the thesis's poses");
  auto* o = new RenderRequest;  // lives as long as the app
  cmd->add_option("--recording", o->recording, "a recorded or planned motion (CSV of twin record)");
  cmd->add_option("--every", o->every,
                  "render every Nth sample (default: 25 frames per second of motion, every 10th 4 ms sample)");
  cmd->add_option("--camera", o->camera, "side, top or thesis (3/4 view from the front-left)")->capture_default_str();
  cmd->add_option("--width", o->width, "image width, pixels")->capture_default_str();
  cmd->add_option("--height", o->height, "image height, pixels")->capture_default_str();
  cmd->add_flag("--path", o->path, "draw the flange's path");
  cmd->add_option("--out", o->out, "folder for the PNGs (frame_00000.png... or AXIS_POSE.png + index.json)");
  cmd->add_option("--mp4", o->mp4, "MP4 file of the recording (real time; needs the ffmpeg program)");
  cmd->add_flag("--poses", o->poses, "a still of every thesis pose of every axis (tables 2-5, 2-6, A-1..A-5)");
  cmd->add_option("--payload", o->payload_kg, "barbell payload of the stills, kg")->capture_default_str();
  cmd->add_flag("--no-label", o->no_label, "leave the pose name and time out of the pictures");
  cmd->add_flag("--json", o->json, "print one JSON summary line last");
  cmd->callback([o] {
    guarded("render", [&] {
      if (o->poses == !o->recording.empty())
        throw std::invalid_argument(o->poses ? "--poses: give either --poses or --recording, not both"
                                             : "--recording: give a recording FILE.csv or --poses");
      renders::parse_camera(o->camera);  // a bad name fails before any work
      const nlohmann::json summary = o->poses ? render_poses(*o) : render_recording(*o);
      if (o->json) {
        std::cout << summary.dump() << std::endl;
      } else if (o->poses) {
        std::printf("render: %zu stills of the thesis's poses in %s (index.json), %.1f ms per frame (p50)\n",
                    summary["stills"].get<size_t>(), o->out.c_str(), summary["render_ms_p50"].get<double>());
      } else {
        std::printf("render: %zu frames of %s every %d samples (%g fps)%s%s%s%s, %.1f ms per frame (p50)\n",
                    summary["frames"].get<size_t>(), o->recording.c_str(), summary["every"].get<int>(),
                    summary["fps"].get<double>(), o->out.empty() ? "" : " into ", o->out.c_str(),
                    o->mp4.empty() ? "" : ", video ", o->mp4.c_str(), summary["render_ms_p50"].get<double>());
      }
    });
  });
}

}  // namespace twin::app
