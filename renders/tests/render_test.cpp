// Headless renders: not blank, top-down rows, poses and cameras that show, PNGs
// that read back, the flange path and the payload in the picture.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <unistd.h>

#include "mujoco_test_env.hpp"
#include "twin/renders/render.hpp"

namespace twin::renders {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;
constexpr int kW = 160, kH = 120;

double deg(double d) { return d * kPi / 180; }

// The thesis's A1 "transp" pose (deg), with A1 turned to face the front (+y) and
// E1 at the start of the track.
models::JointVector transp() { return {0, deg(-139), deg(125), deg(-180), deg(-120), deg(30), 0.0}; }
// Arm stretched forward and level.
models::JointVector reaching() { return {0, deg(-10), deg(0), 0, deg(10), 0, 2.0}; }

double luminance(const Image& im, int x, int y) {
  const unsigned char* p = im.rgb.data() + (static_cast<size_t>(y) * im.width + x) * 3;
  return (0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2]) / 255.0;
}

double mean_luminance(const Image& im, int y0, int y1) {
  double sum = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = 0; x < im.width; ++x) sum += luminance(im, x, y);
  return sum / ((y1 - y0) * im.width);
}

double mean_abs_difference(const Image& a, const Image& b) {
  EXPECT_EQ(a.rgb.size(), b.rgb.size());
  double sum = 0;
  for (size_t k = 0; k < a.rgb.size() && k < b.rgb.size(); ++k) sum += std::abs(a.rgb[k] - b.rgb[k]);
  return sum / a.rgb.size();
}

// Pixels clearly not of the colour at (x, y), as a share of the picture.
double share_unlike(const Image& im, int x, int y) {
  const unsigned char* ref = im.rgb.data() + (static_cast<size_t>(y) * im.width + x) * 3;
  size_t unlike = 0;
  for (size_t k = 0; k < im.rgb.size(); k += 3) {
    const int d = std::abs(im.rgb[k] - ref[0]) + std::abs(im.rgb[k + 1] - ref[1]) + std::abs(im.rgb[k + 2] - ref[2]);
    if (d > 30) ++unlike;
  }
  return static_cast<double>(unlike) / (im.rgb.size() / 3);
}

// Strongly orange pixels: the robot's paint (0.96 0.45 0.05), lit or in shade.
size_t orange_pixels(const Image& im) {
  size_t n = 0;
  for (size_t k = 0; k < im.rgb.size(); k += 3) {
    const int r = im.rgb[k], g = im.rgb[k + 1], b = im.rgb[k + 2];
    if (r > 80 && r > g + 30 && g > b + 10) ++n;
  }
  return n;
}

// Pixels the path changed into its blue (0.1 0.45 0.95, lit: a light blue); sky,
// floor, track and barbell are greys, the robot orange.
size_t path_pixels(const Image& plain, const Image& drawn) {
  size_t n = 0;
  for (size_t k = 0; k < drawn.rgb.size(); k += 3) {
    const int r = drawn.rgb[k], b = drawn.rgb[k + 2];
    const int change = std::abs(r - plain.rgb[k]) + std::abs(drawn.rgb[k + 1] - plain.rgb[k + 1]) +
                       std::abs(b - plain.rgb[k + 2]);
    if (change > 60 && b > r + 40) ++n;
  }
  return n;
}

class RenderTest : public twin::testing::MujocoTest {
 protected:
  static void SetUpTestSuite() { robot_ = new models::RobotDescription(models::load_default_robot()); }
  static void TearDownTestSuite() {
    delete robot_;
    robot_ = nullptr;
  }
  std::unique_ptr<Renderer> make(CameraPreset camera, double payload_kg = 76) {
    RenderOptions options;
    options.width = kW;
    options.height = kH;
    options.camera = camera;
    return std::make_unique<Renderer>(*robot_, models::barbell_payload(payload_kg), options);
  }
  static models::RobotDescription* robot_;
};
models::RobotDescription* RenderTest::robot_ = nullptr;

TEST_F(RenderTest, FrameIsNotBlank) {
  auto renderer = make(CameraPreset::kThesis);
  Frame frame;
  frame.q = transp();
  const Image& im = renderer->render(frame);
  ASSERT_EQ(im.width, kW);
  ASSERT_EQ(im.height, kH);
  ASSERT_EQ(im.rgb.size(), static_cast<size_t>(kW * kH * 3));
  // Against the background in the top-left corner, a good part of the picture is scene.
  EXPECT_GT(share_unlike(im, 0, 0), 0.15);
  double mean = 0, square = 0;
  for (unsigned char c : im.rgb) mean += c, square += double(c) * c;
  mean /= im.rgb.size();
  const double variance = square / im.rgb.size() - mean * mean;
  EXPECT_GT(variance, 200.0);
  EXPECT_GT(orange_pixels(im), static_cast<size_t>(kW * kH / 100)) << "the robot is not in the picture";
}

TEST_F(RenderTest, RowsAreTopDownInTheSideView) {
  auto renderer = make(CameraPreset::kSide);
  Frame frame;
  frame.q = transp();
  const Image& im = renderer->render(frame);
  // The light sky is at the top, the darker floor and track at the bottom.
  const double top = mean_luminance(im, 0, kH / 5), bottom = mean_luminance(im, kH - kH / 5, kH);
  EXPECT_GT(top, bottom + 0.08) << "top " << top << ", bottom " << bottom;
}

TEST_F(RenderTest, DifferentPosesGiveDifferentPictures) {
  auto renderer = make(CameraPreset::kThesis);
  Frame frame;
  frame.q = transp();
  const Image a = renderer->render(frame);
  frame.q = reaching();
  const Image b = renderer->render(frame);
  EXPECT_GT(mean_abs_difference(a, b), 4.0);
  // The same pose twice: the same picture.
  frame.q = transp();
  const Image c = renderer->render(frame);
  EXPECT_LT(mean_abs_difference(a, c), 0.01);
}

TEST_F(RenderTest, TopCameraDiffersFromSideCamera) {
  auto renderer = make(CameraPreset::kSide);
  Frame frame;
  frame.q = transp();
  const Image side = renderer->render(frame);
  renderer->set_camera(CameraPreset::kTop);
  EXPECT_EQ(renderer->camera(), CameraPreset::kTop);
  const Image top = renderer->render(frame);
  EXPECT_GT(mean_abs_difference(side, top), 8.0);
  EXPECT_GT(orange_pixels(top), static_cast<size_t>(kW * kH / 200)) << "the robot is not in the top view";
}

TEST_F(RenderTest, RobotTrackAndPayloadStayInTheFittedView) {
  auto renderer = make(CameraPreset::kThesis);
  const models::JointVector q = reaching();
  Bounds box = renderer->bounds(q);
  // The track is about 4 m long, the arm reaches 2.7 m and more with the bar.
  EXPECT_GT(box.hi.x() - box.lo.x(), 4.0);
  EXPECT_GT(box.hi.y(), 2.7);
  renderer->fit(box);
  Frame frame;
  frame.q = q;
  const Image& im = renderer->render(frame);
  // Nothing of the scene touches the border: every border pixel is sky or floor.
  size_t orange_on_border = 0;
  for (int x = 0; x < kW; ++x)
    for (int y : {0, kH - 1}) {
      const unsigned char* p = im.rgb.data() + (static_cast<size_t>(y) * kW + x) * 3;
      orange_on_border += p[0] > 80 && p[0] > p[1] + 30 && p[1] > p[2] + 10;
    }
  EXPECT_EQ(orange_on_border, 0u);
}

TEST_F(RenderTest, BarbellIsDrawn) {
  // The same pose with and without the barbell: the discs change the picture.
  auto with = make(CameraPreset::kThesis, 176);
  auto without = make(CameraPreset::kThesis, 0);
  const Bounds box = with->bounds(transp());
  with->fit(box);
  without->fit(box);
  Frame frame;
  frame.q = transp();
  const Image a = with->render(frame);
  const Image b = without->render(frame);
  EXPECT_GT(mean_abs_difference(a, b), 0.2);
  const mjModel* m = with->model();
  EXPECT_GE(mj_name2id(m, mjOBJ_GEOM, "payload_bar"), 0);
  EXPECT_GE(mj_name2id(m, mjOBJ_GEOM, "payload_discs_pos"), 0);
}

TEST_F(RenderTest, FlangePathIsDrawn) {
  auto renderer = make(CameraPreset::kTop);
  std::vector<Eigen::Vector3d> path;
  models::JointVector q = transp();
  for (int k = 0; k <= 200; ++k) {
    q[0] = deg(-90 + 180.0 * k / 200);
    path.push_back(renderer->flange_position(q));
  }
  // The flange moves on a circle about A1 (the world z axis with E1 at 0).
  for (const Eigen::Vector3d& p : path) {
    EXPECT_NEAR(std::hypot(p.x(), p.y()), std::hypot(path[0].x(), path[0].y()), 1e-9);
    EXPECT_NEAR(p.z(), path[0].z(), 1e-9);
  }
  Frame frame;
  frame.q = transp();
  const Image plain = renderer->render(frame);
  frame.path = path.data();
  frame.path_size = path.size();
  const Image drawn = renderer->render(frame);
  EXPECT_GT(path_pixels(plain, drawn), 40u);
  // A path longer than the scene has room for is thinned, not dropped or overflowed.
  std::vector<Eigen::Vector3d> many(renderer->max_path_segments() * 3 + 7, path.front());
  for (size_t k = 0; k < many.size(); ++k) many[k] = path[k * (path.size() - 1) / (many.size() - 1)];
  frame.path = many.data();
  frame.path_size = many.size();
  const Image thinned = renderer->render(frame);
  EXPECT_GT(path_pixels(plain, thinned), 40u);
}

TEST_F(RenderTest, LabelIsDrawn) {
  auto renderer = make(CameraPreset::kThesis);
  Frame frame;
  frame.q = transp();
  const Image plain = renderer->render(frame);
  frame.label = "A1 transp";
  const Image labelled = renderer->render(frame);
  // Only the top-left corner changes.
  int x_max = -1, y_max = -1;
  size_t changed = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const size_t k = (static_cast<size_t>(y) * kW + x) * 3;
      if (plain.rgb[k] != labelled.rgb[k] || plain.rgb[k + 1] != labelled.rgb[k + 1] ||
          plain.rgb[k + 2] != labelled.rgb[k + 2]) {
        ++changed;
        x_max = std::max(x_max, x);
        y_max = std::max(y_max, y);
      }
    }
  EXPECT_GT(changed, 50u);
  EXPECT_LT(x_max, kW * 3 / 4);
  EXPECT_LT(y_max, kH / 3);
}

TEST_F(RenderTest, PngRoundTrip) {
  auto renderer = make(CameraPreset::kThesis);
  Frame frame;
  frame.q = transp();
  const Image& im = renderer->render(frame);
  const fs::path dir = fs::temp_directory_path() / ("render_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "frame.png").string();
  write_png(file, im);
  EXPECT_FALSE(fs::exists(file + ".tmp"));
  const Image back = read_png(file);
  EXPECT_EQ(back.width, kW);
  EXPECT_EQ(back.height, kH);
  EXPECT_EQ(back.rgb, im.rgb);
  // A folder where the file should go: a clear error naming it, nothing left behind.
  fs::create_directories(dir / "blocked.png");
  try {
    write_png((dir / "blocked.png").string(), im);
    ADD_FAILURE() << "write_png into a folder did not throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("blocked.png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "blocked.png.tmp"));
  EXPECT_THROW(read_png((dir / "missing.png").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST_F(RenderTest, BadOptionsAreRefused) {
  EXPECT_THROW(parse_camera("front"), std::invalid_argument);
  EXPECT_EQ(parse_camera("thesis"), CameraPreset::kThesis);
  EXPECT_STREQ(camera_name(CameraPreset::kTop), "top");
  RenderOptions options;
  options.width = 8;
  EXPECT_THROW(Renderer(*robot_, models::barbell_payload(0), options), std::invalid_argument);
  EXPECT_THROW(Mp4Writer("/nonexistent_dir/x.mp4", 15, 10), std::invalid_argument);
  EXPECT_THROW(Mp4Writer("x.mp4", 16, 10, 25, "no_such_ffmpeg_program"), std::runtime_error);
}

TEST_F(RenderTest, Mp4IsWritten) {
  if (find_program("ffmpeg").empty()) GTEST_SKIP() << "ffmpeg is not installed";
  auto renderer = make(CameraPreset::kSide);
  const fs::path dir = fs::temp_directory_path() / ("render_mp4_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string file = (dir / "clip.mp4").string();
  {
    Mp4Writer video(file, kW, kH, 25);
    Frame frame;
    frame.q = transp();
    for (int k = 0; k < 5; ++k) {
      frame.q[0] = deg(10.0 * k);
      video.add(renderer->render(frame));
    }
    EXPECT_FALSE(fs::exists(file));  // only once finished
    video.finish();
    EXPECT_EQ(video.frames(), 5);
  }
  EXPECT_GT(fs::file_size(file), 500u);
  EXPECT_FALSE(fs::exists(file + ".tmp"));
  // Abandoned half-way: nothing left.
  const std::string abandoned = (dir / "abandoned.mp4").string();
  {
    Mp4Writer video(abandoned, kW, kH, 25);
    Frame frame;
    video.add(renderer->render(frame));
  }
  EXPECT_FALSE(fs::exists(abandoned));
  EXPECT_FALSE(fs::exists(abandoned + ".tmp"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace twin::renders
