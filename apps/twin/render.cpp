// twin render: off-screen pictures of the twin. A recording's motion as PNG frames
// and/or an MP4, or a still of every thesis pose with an index (renders library).
#include <cstdio>
#include <iostream>
#include <string>
#include <utility>

#include "commands.hpp"
#include "twin/renders/render.hpp"
#include "twin/renders/render_job.hpp"

namespace twin::app {
namespace {

void add_render_options(CLI::App* cmd, renders::RenderRequest* o) {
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
}

// "\rrender: 12/51 pictures into DIR" on stderr, the line ended however the render ends.
class ProgressLine {
 public:
  explicit ProgressLine(std::string where) : where_(std::move(where)) {}
  ~ProgressLine() { end(); }
  void show(size_t done, size_t total) {
    std::fprintf(stderr, "\rrender: %zu/%zu pictures into %s", done, total, where_.c_str());
    open_ = true;
  }
  void end() {
    if (open_) std::fputc('\n', stderr);
    open_ = false;
  }

 private:
  std::string where_;
  bool open_ = false;
};

void print_render(const renders::RenderRequest& o, const nlohmann::json& summary) {
  if (o.json) {
    std::cout << summary.dump() << std::endl;
  } else if (o.poses) {
    std::printf("render: %zu stills of the thesis's poses in %s (index.json), %.1f ms per frame (p50)\n",
                summary["stills"].get<size_t>(), o.out.c_str(), summary["render_ms_p50"].get<double>());
  } else {
    std::printf("render: %zu frames of %s every %d samples (%g fps)%s%s%s%s, %.1f ms per frame (p50)\n",
                summary["frames"].get<size_t>(), o.recording.c_str(), summary["every"].get<int>(),
                summary["fps"].get<double>(), o.out.empty() ? "" : " into ", o.out.c_str(),
                o.mp4.empty() ? "" : ", video ", o.mp4.c_str(), summary["render_ms_p50"].get<double>());
  }
}

}  // namespace

void register_render(CLI::App& app) {
  auto* cmd = app.add_subcommand("render", "off-screen pictures: a recording as PNG frames or MP4, or the thesis's poses");
  auto* o = new renders::RenderRequest;  // lives as long as the app
  add_render_options(cmd, o);
  cmd->callback([o] {
    // Ctrl-C or a job's end stops it between two pictures; what was written is removed.
    const renders::SignalStop stop;
    guarded("render", [&] {
      if (o->poses == !o->recording.empty())
        throw std::invalid_argument(o->poses ? "--poses: give either --poses or --recording, not both"
                                             : "--recording: give a recording FILE.csv or --poses");
      renders::parse_camera(o->camera);  // a bad name fails before any work
      ProgressLine line(o->out.empty() ? o->mp4 : o->out + (o->mp4.empty() ? "" : ", " + o->mp4));
      renders::RenderRequest request = *o;
      request.progress = [&line](size_t done, size_t total) { line.show(done, total); };
      request.stop_requested = [&stop] { return stop.received() != 0; };
      const nlohmann::json summary = o->poses ? renders::render_poses(request) : renders::render_recording(request);
      line.end();
      print_render(*o, summary);
    });
    stop.end_by_received();
  });
}

}  // namespace twin::app
