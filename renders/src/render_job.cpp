// twin render: a recording's motion as PNG frames and/or an MP4, or a still of
// every thesis pose with an index.
#include "twin/renders/render_job.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "twin/limiter/recording.hpp"
#include "twin/models/robot.hpp"
#include "twin/renders/render.hpp"
#include "twin/sim/experiment.hpp"

namespace twin::renders {
namespace {

namespace fs = std::filesystem;

constexpr double kFramePeriod = 0.04;  // s: 25 frames per second of the motion by default
// An axis whose positions span less than this (deg, mm) holds still: the servo's
// hold under the others' motion stays below 0.002 on the twin's grid.
constexpr double kStillSpan = 0.1;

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

// What a render wrote: removed when the render does not finish (an error, or a
// stop), the folders it made included, so that nothing half-done is left.
class Written {
 public:
  ~Written() {
    if (kept_) return;
    std::error_code ignored;
    for (const fs::path& f : files_) fs::remove(f, ignored);
    for (auto f = folders_.rbegin(); f != folders_.rend(); ++f) fs::remove(*f, ignored);  // only when empty
  }
  // Makes `dir` and its missing parents; `required`: a failure throws naming --out.
  void make_folder(const fs::path& dir, bool required) {
    std::vector<fs::path> missing;
    for (fs::path p = dir; !p.empty() && !fs::exists(p); p = p.parent_path()) missing.push_back(p);
    std::error_code ec;
    if (!dir.empty()) fs::create_directories(dir, ec);
    folders_.insert(folders_.end(), missing.rbegin(), missing.rend());
    if (required && (ec || !fs::is_directory(dir)))
      throw std::runtime_error("--out: cannot make the folder " + dir.string() +
                               (ec ? " (" + ec.message() + ")" : " (a file is in the way)"));
  }
  void add(const fs::path& file) { files_.push_back(file); }
  void keep() { kept_ = true; }

 private:
  std::vector<fs::path> files_, folders_;  // folders outermost first
  bool kept_ = false;
};

// After each picture: progress, and a stop asked for.
void picture_done(const RenderRequest& o, size_t done, size_t total) {
  if (o.progress) o.progress(done, total);
  if (o.stop_requested && o.stop_requested())
    throw Interrupted("interrupted after " + std::to_string(done) + " of " + std::to_string(total) +
                      " pictures; removed what it wrote");
}

RenderOptions render_options(const RenderRequest& o) {
  RenderOptions r;
  r.width = o.width;
  r.height = o.height;
  r.camera = parse_camera(o.camera);
  return r;
}

models::JointVector si_of(const models::JointVector& kuka) {
  models::JointVector q;
  for (int i = 0; i < models::kAxes; ++i) q[i] = models::from_kuka(i, kuka[i]);
  return q;
}

// The axes the recording names and every other axis that moves in it: a
// synchronized motion is labelled by all of its axes, whatever its header lists.
std::vector<int> moving_axes(const limiter::Recording& rec) {
  std::vector<bool> moving(models::kAxes, false);
  try {
    for (int axis : sim::parse_joints(rec.meta.joints)) moving[axis] = true;
  } catch (const std::invalid_argument&) {
    // a header naming no axis we know: the positions alone tell
  }
  for (int i = 0; i < models::kAxes; ++i) {
    const auto [lo, hi] = std::minmax_element(rec.position_kuka.begin(), rec.position_kuka.end(),
                                              [i](const models::JointVector& a, const models::JointVector& b) {
                                                return a[i] < b[i];
                                              });
    if ((*hi)[i] - (*lo)[i] > kStillSpan) moving[i] = true;
  }
  std::vector<int> axes;
  for (int i = 0; i < models::kAxes; ++i)
    if (moving[i]) axes.push_back(i);
  return axes;
}

// A recording's samples as the renderer takes them, and which of them become frames.
struct Motion {
  limiter::Recording rec;
  std::vector<models::JointVector> q;  // SI
  std::vector<size_t> frames;          // sample indices
  int every = 1;
  double fps = 0;
  std::string axes;                    // "A1,A2": what the labels name
};

Motion read_motion(const RenderRequest& o) {
  Motion m;
  m.rec = limiter::read_recording(o.recording);
  if (m.rec.position_kuka.empty()) throw std::runtime_error(o.recording + ": no samples");
  const double dt = m.rec.meta.dt_s;
  m.every = o.every > 0 ? o.every : std::max(1, static_cast<int>(std::lround(kFramePeriod / dt)));
  m.fps = 1 / (m.every * dt);  // the video runs in real time
  m.q.resize(m.rec.position_kuka.size());
  for (size_t k = 0; k < m.q.size(); ++k) m.q[k] = si_of(m.rec.position_kuka[k]);
  for (size_t k = 0; k < m.q.size(); k += m.every) m.frames.push_back(k);
  for (int axis : moving_axes(m.rec)) m.axes += (m.axes.empty() ? "" : ",") + std::string(models::axis_name(axis));
  return m;
}

// The step of a program's recording a sample at t s (from the first) belongs to,
// by the steps' end times.
size_t program_step(const limiter::RecordingMeta& meta, double t) {
  const std::vector<double>& ends = meta.program_step_end_s;
  return std::min<size_t>(std::lower_bound(ends.begin(), ends.end(), t - 1e-9) - ends.begin(), ends.size() - 1);
}

void check_recording_request(const RenderRequest& o) {
  if (o.out.empty() && o.mp4.empty()) throw std::invalid_argument("--out/--mp4: --recording needs a frames folder or an MP4 file");
  if (o.every < 0) throw std::invalid_argument("--every: expected >= 1, got " + std::to_string(o.every));
  if (!o.mp4.empty() && (o.width % 2 || o.height % 2))
    throw std::invalid_argument("--width/--height: an MP4 needs even sizes, got " + std::to_string(o.width) + "x" +
                                std::to_string(o.height));
}

// The renderer for a recording: its payload, one camera for the whole video so
// that everything the motion sweeps stays in view.
std::unique_ptr<Renderer> recording_renderer(const RenderRequest& o, const Motion& m, const RenderOptions& options) {
  models::Payload payload;
  try {
    const limiter::RecordingMeta& meta = m.rec.meta;
    payload = meta.tool_load ? models::payload_of(*meta.tool_load) : models::barbell_payload(meta.payload_kg, meta.disc_offset_m);
  } catch (const std::exception& e) {
    throw std::runtime_error(o.recording + ": payload_kg: " + e.what());
  }
  auto renderer = std::make_unique<Renderer>(models::load_default_robot(), payload, options);
  Bounds box;
  for (size_t k : m.frames) box.extend(renderer->bounds(m.q[k]));
  box.extend(renderer->bounds(m.q.back()));
  renderer->fit(box);
  return renderer;
}

}  // namespace

nlohmann::json render_recording(const RenderRequest& o) {
  check_recording_request(o);
  const RenderOptions options = render_options(o);
  const Motion m = read_motion(o);
  const std::unique_ptr<Renderer> renderer = recording_renderer(o, m, options);
  std::vector<Eigen::Vector3d> path;
  if (o.path)
    for (const models::JointVector& sample : m.q) path.push_back(renderer->flange_position(sample));

  Written written;
  if (!o.out.empty()) written.make_folder(o.out, true);
  std::unique_ptr<Mp4Writer> video;  // after `written`: gone (with its temporary) before the frames are removed
  if (!o.mp4.empty()) {
    written.make_folder(fs::path(o.mp4).parent_path(), false);
    video = std::make_unique<Mp4Writer>(o.mp4, o.width, o.height, m.fps);
  }
  FrameTimer timer;
  char label[192];
  std::vector<size_t> step_frames(m.rec.meta.program_step_end_s.size(), 0);  // a program's frames per step
  for (size_t n = 0; n < m.frames.size(); ++n) {
    const size_t k = m.frames[n];
    Frame frame;
    frame.q = m.q[k];
    if (o.path) frame.path = path.data(), frame.path_size = k + 1;
    const double t = m.rec.time_s[k] - m.rec.time_s.front();
    std::string step;  // a program's frame says its step
    if (!step_frames.empty()) {
      const size_t at = program_step(m.rec.meta, t);
      ++step_frames[at];
      step = "step " + std::to_string(at + 1) + " of " + std::to_string(step_frames.size()) + ", ";
    }
    std::snprintf(label, sizeof label, "%s %s, %g kg\n%st = %.2f s", m.axes.c_str(), m.rec.meta.pose.c_str(),
                  m.rec.meta.payload_kg, step.c_str(), t);
    if (!o.no_label) frame.label = label;
    const auto t0 = FrameTimer::Clock::now();
    const Image& image = renderer->render(frame);
    timer.add(t0);
    if (!o.out.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05zu.png", n);
      write_png((fs::path(o.out) / name).string(), image);
      written.add(fs::path(o.out) / name);
    }
    if (video) video->add(image);
    picture_done(o, n + 1, m.frames.size());
  }
  if (video) video->finish();
  written.keep();
  nlohmann::json axes = nlohmann::json::array();
  for (const std::string& a : sim::split_text(m.axes, ',')) axes.push_back(a);
  nlohmann::json summary = {{"mode", "recording"},       {"recording", o.recording},
          {"frames", m.frames.size()}, {"every", m.every},
          {"fps", m.fps},              {"axes", axes},
          {"camera", camera_name(options.camera)},
          {"width", o.width},          {"height", o.height},
          {"out", o.out},              {"mp4", o.mp4},
          {"render_ms_p50", timer.percentile(0.5)},
          {"render_ms_p95", timer.percentile(0.95)}};
  if (!step_frames.empty()) summary["step_frames"] = step_frames;
  return summary;
}

namespace {

models::Payload stills_payload(double kg) {
  try {
    return models::barbell_payload(kg);
  } catch (const std::invalid_argument& e) {
    std::string why = e.what();
    if (why.rfind("payload: ", 0) == 0) why.erase(0, 9);
    throw std::invalid_argument("--payload: " + why);
  }
}

// One pose's still: the robot at its start, the camera on the pose's motion (the
// moving joint from its start to its target), the flange's path on request.
const Image& render_pose(Renderer& renderer, const sim::PoseDefinition& pose, const RenderRequest& o) {
  const models::JointVector q = si_of(pose.position);
  models::JointVector target = pose.position;
  target[pose.joint] = pose.target;
  const models::JointVector q_target = si_of(target);
  Bounds box = renderer.bounds(q);
  std::vector<Eigen::Vector3d> path;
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
  char label[96];
  std::snprintf(label, sizeof label, "%s %s, %g kg", models::axis_name(pose.joint), pose.name, o.payload_kg);
  Frame frame;
  frame.q = q;
  frame.path = path.empty() ? nullptr : path.data();
  frame.path_size = path.size();
  if (!o.no_label) frame.label = label;
  return renderer.render(frame);
}

nlohmann::json still_json(const sim::PoseDefinition& pose, const std::string& file) {
  nlohmann::json position;  // the table's own numbers, free of degree round trips
  for (int i = 0; i < models::kAxes; ++i) position[models::axis_name(i)] = pose.position[i];
  return {{"file", file},
          {"axis", models::axis_name(pose.joint)},
          {"pose", pose.name},
          {"position", position},
          {"target", pose.target},
          {"units", models::is_linear(pose.joint) ? "mm" : "deg"}};
}

}  // namespace

nlohmann::json render_poses(const RenderRequest& o) {
  if (o.out.empty()) throw std::invalid_argument("--out: --poses needs a folder for the stills");
  if (!o.mp4.empty()) throw std::invalid_argument("--mp4: only with --recording");
  const RenderOptions options = render_options(o);
  Renderer renderer(models::load_default_robot(), stills_payload(o.payload_kg), options);
  Written written;
  written.make_folder(o.out, true);

  FrameTimer timer;
  nlohmann::json stills = nlohmann::json::array();
  const std::vector<sim::PoseDefinition>& poses = sim::thesis_poses();
  for (const sim::PoseDefinition& pose : poses) {
    const auto t0 = FrameTimer::Clock::now();
    const Image& image = render_pose(renderer, pose, o);
    timer.add(t0);
    const std::string file = std::string(models::axis_name(pose.joint)) + "_" + pose.name + ".png";
    write_png((fs::path(o.out) / file).string(), image);
    written.add(fs::path(o.out) / file);
    stills.push_back(still_json(pose, file));
    picture_done(o, stills.size(), poses.size());
  }
  const nlohmann::json index = {{"camera", camera_name(options.camera)}, {"width", o.width},
                                {"height", o.height}, {"payload_kg", o.payload_kg},
                                {"path", o.path}, {"stills", stills}};
  const std::string index_file = (fs::path(o.out) / "index.json").string();
  limiter::write_file_atomically(index_file, index.dump(2) + "\n");
  written.keep();
  return {{"mode", "poses"},
          {"out", o.out},
          {"index", index_file},
          {"stills", stills.size()},
          {"camera", camera_name(options.camera)},
          {"width", o.width},
          {"height", o.height},
          {"payload_kg", o.payload_kg},
          {"render_ms_p50", timer.percentile(0.5)},
          {"render_ms_p95", timer.percentile(0.95)}};
}

}  // namespace twin::renders
