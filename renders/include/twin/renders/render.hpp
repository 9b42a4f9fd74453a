// Off-screen pictures of the twin: MuJoCo 2.2 drawing through OSMesa (no display,
// no GPU), PNG stills through libpng and MP4 videos through the ffmpeg program.
//
// Images are 8-bit RGB with rows top-down (as PNG and video expect), whatever
// order OpenGL reads them in.
#pragma once

#include <cstddef>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "twin/models/robot.hpp"

namespace twin::renders {

enum class CameraPreset {
  kSide,    // across the track, nearly level: the track runs left to right
  kTop,     // straight down
  kThesis,  // 3/4 view from the robot's front-left, slightly above (the thesis's pose figures)
};
// "side", "top", "thesis"; parse_camera throws std::invalid_argument naming --camera.
CameraPreset parse_camera(const std::string& name);
const char* camera_name(CameraPreset preset);

struct Image {
  int width = 0, height = 0;
  std::vector<unsigned char> rgb;  // width * height * 3, rows top-down
};

struct RenderOptions {
  int width = 640, height = 480;  // 16..4096 each
  CameraPreset camera = CameraPreset::kThesis;
  int samples = 4;                // multisampling (anti-aliasing) of the off-screen buffer
  bool shadows = true;
};

// An axis-aligned box in the world frame (m).
struct Bounds {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300);
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-1e300);
  bool empty() const { return !(lo.x() <= hi.x()); }
  void extend(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void extend(const Bounds& b) {
    if (!b.empty()) extend(b.lo), extend(b.hi);
  }
};

// What one picture shows.
struct Frame {
  models::JointVector q{};               // axis positions, SI
  const Eigen::Vector3d* path = nullptr; // flange positions to draw as a polyline (world, m)
  std::size_t path_size = 0;
  const char* label = nullptr;           // drawn in the top-left corner when set
};

// The robot on its track with a payload, a floor and lights, and a camera. One
// renderer owns one OSMesa context; a thread may own several (each render makes
// its own context current). Not copyable; not for concurrent use.
class Renderer {
 public:
  // Throws std::invalid_argument (sizes) or std::runtime_error (model, GL).
  Renderer(const models::RobotDescription& robot, const models::Payload& payload,
           const RenderOptions& options = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Aims the camera preset at a box: the whole box is in view. The constructor
  // aims it at the robot at rest at both ends of the track.
  void set_camera(CameraPreset preset);
  void fit(const Bounds& box);
  // The world box of everything drawn (track, robot, payload; not the floor) at q.
  Bounds bounds(const models::JointVector& q);
  Eigen::Vector3d flange_position(const models::JointVector& q);

  // Draws the frame; the image stays valid until the next call. Allocates
  // nothing: the buffers are made by the constructor.
  const Image& render(const Frame& frame);

  int width() const { return image_.width; }
  int height() const { return image_.height; }
  CameraPreset camera() const { return preset_; }
  int max_path_segments() const;  // longer paths are thinned to fit the scene
  const mjModel* model() const;

 private:
  struct Gl;  // OSMesa and MuJoCo's GL context, kept out of this header
  void place(const models::JointVector& q);
  void add_path(const Eigen::Vector3d* points, std::size_t n);

  struct ConstModelDeleter {
    void operator()(const mjModel* m) const { mj_deleteModel(const_cast<mjModel*>(m)); }
  };
  RenderOptions options_;
  std::unique_ptr<const mjModel, ConstModelDeleter> model_;  // set up once by the constructor
  models::DataPtr data_;
  models::AxisMap map_;
  std::unique_ptr<Gl> gl_;
  CameraPreset preset_ = CameraPreset::kThesis;
  Bounds box_;
  double path_width_ = 2;  // pixels
  Image image_;
  std::vector<unsigned char> row_;  // scratch for flipping rows
};

// The MJCF the renderer draws: make_mjcf's robot and payload plus a floor,
// lights and a light background.
std::string make_scene_mjcf(const models::RobotDescription& robot, const models::Payload& payload);

// Writes through a temporary file renamed into place; throws std::runtime_error
// naming the file.
void write_png(const std::string& path, const Image& image);
// Reads an 8-bit RGB or RGBA PNG (alpha dropped); throws std::runtime_error naming the file.
Image read_png(const std::string& path);

// An MP4 (H.264, yuv420p) made by the ffmpeg program from frames piped to it.
// The file appears under its name only after finish(); a writer destroyed before
// that (an error on the way) leaves nothing behind.
class Mp4Writer {
 public:
  // Throws std::runtime_error if ffmpeg is not installed or does not start, and
  // std::invalid_argument for odd sizes (yuv420p needs even ones).
  Mp4Writer(const std::string& path, int width, int height, double fps = 25,
            const std::string& ffmpeg = "ffmpeg");
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  void add(const Image& image);  // throws if the size differs or ffmpeg quit
  void finish();                 // throws with ffmpeg's last message on failure
  int frames() const { return frames_; }

 private:
  void abort_quietly();
  std::string path_, temp_, log_;
  int width_, height_;
  int frames_ = 0;
  std::FILE* pipe_ = nullptr;
};

// A program's full path (looked up on PATH unless the name holds a '/'), else empty.
std::string find_program(const std::string& name);

}  // namespace twin::renders
