// `twin render` and the demo's pictures: a recording's motion as PNG frames and/or
// an MP4, or a still of every thesis pose with an index. A render that fails or is
// stopped removes what it wrote (frames, stills, the folders it made).
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>

namespace twin::renders {

struct RenderRequest {
  std::string recording;
  int every = 0;  // 0: 25 frames per second of the recording's time
  std::string camera = "thesis";
  int width = 640, height = 480;
  bool path = false;
  std::string out;
  std::string mp4;
  bool poses = false;
  double payload_kg = 76;
  bool no_label = false;
  bool json = false;
  // Called after each picture with how many are done of how many; unset: quiet.
  std::function<void(size_t done, size_t total)> progress;
  // Asked after each picture; true stops the render, which then removes what it
  // wrote and throws Interrupted. Unset: runs to the end.
  std::function<bool()> stop_requested;
};

struct Interrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A recording's motion as PNG frames (out) and/or an MP4; returns the summary
// (frames, every, fps, the moving axes the labels name, render times). A
// program's recording labels each frame with its step; step_frames: frames per step.
nlohmann::json render_recording(const RenderRequest& request);
// A still of every thesis pose into out, with index.json; returns the summary.
nlohmann::json render_poses(const RenderRequest& request);

// SIGINT and SIGTERM turned into a flag while alive, so that a long job stops
// between two steps and cleans up; the previous handlers come back after. A
// signal the process ignores (a background job's SIGINT) stays ignored. One at a time.
class SignalStop {
 public:
  SignalStop();
  ~SignalStop();
  SignalStop(const SignalStop&) = delete;
  SignalStop& operator=(const SignalStop&) = delete;
  int received() const;  // the signal that arrived, 0 while none
  // Ends the program by the signal received, as it would have ended without the
  // handler (a shell sees 130 for SIGINT); returns when none arrived.
  void end_by_received() const;
};

}  // namespace twin::renders
