// The renderer: the scene's MJCF, the OSMesa and MuJoCo GL contexts, camera fitting.
#include <GL/osmesa.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "twin/renders/render.hpp"

namespace twin::renders {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Share of the picture's half-width/height the fitted box may fill: a margin so
// that the robot never touches the border.
constexpr double kFill = 0.92;

// Room in the scene for the path's segments beyond the model's own geoms.
constexpr int kPathGeoms = 1500;

struct View {
  double azimuth, elevation;  // deg, MuJoCo's free camera convention
  // The headlight's ambient and diffuse strength. From straight above, the
  // headlight and the sun both fall on the floor and the robot's upper faces
  // head-on: at the side cameras' strength they wash out to white.
  float ambient = 0.35f, diffuse = 0.5f;
};

// The robot faces world +y and the track runs along world x (models/ URDF).
View view_of(CameraPreset preset) {
  switch (preset) {
    case CameraPreset::kSide: return {-90, -8};    // from in front of the track
    case CameraPreset::kTop: return {90, -90, 0.2f, 0.25f};  // +x to the right, +y up in the picture
    case CameraPreset::kThesis: return {-45, -20}; // from the robot's front-left (its -x side)
  }
  return {-45, -20};
}

void replace_once(std::string* text, const std::string& key, const std::string& with, bool before) {
  const std::size_t at = text->find(key);
  if (at == std::string::npos)
    throw std::runtime_error("make_scene_mjcf: the robot's MJCF has no " + key);
  text->insert(before ? at : at + key.size(), with);
}

}  // namespace

CameraPreset parse_camera(const std::string& name) {
  if (name == "side") return CameraPreset::kSide;
  if (name == "top") return CameraPreset::kTop;
  if (name == "thesis") return CameraPreset::kThesis;
  throw std::invalid_argument("--camera: unknown camera \"" + name + "\" (expected side, top or thesis)");
}

const char* camera_name(CameraPreset preset) {
  switch (preset) {
    case CameraPreset::kSide: return "side";
    case CameraPreset::kTop: return "top";
    case CameraPreset::kThesis: return "thesis";
  }
  return "?";
}

std::string make_scene_mjcf(const models::RobotDescription& robot, const models::Payload& payload) {
  std::string text = models::make_mjcf(robot, payload);
  // A light, plain background like the thesis's figures; the floor a shade darker
  // so that the robot's footprint reads.
  replace_once(&text, "\n  <asset>", R"(
  <visual>
    <headlight specular="0.1 0.1 0.1"/>
    <map znear="0.005" zfar="60" haze="0.1"/>
  </visual>
)", true);
  replace_once(&text, "  </asset>", R"(    <texture name="render_sky" type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.86 0.89 0.93"
             width="64" height="384"/>
    <texture name="render_checker" type="2d" builtin="checker" rgb1="0.74 0.76 0.78" rgb2="0.66 0.68 0.71"
             width="64" height="64"/>
    <material name="render_floor" texture="render_checker" texuniform="true" texrepeat="1 1"/>
)", true);
  replace_once(&text, "  </worldbody>", R"(    <geom name="render_floor" type="plane" size="20 20 0.05" pos="2 0 -0.001" material="render_floor"
          contype="0" conaffinity="0" group="0"/>
    <light name="render_sun" directional="true" pos="0 0 10" dir="0.3 -0.4 -1" diffuse="0.55 0.55 0.55"
           specular="0.1 0.1 0.1" castshadow="true"/>
)", true);
  return text;
}

// OSMesa first (it owns the pixels MuJoCo's FBO lives beside), then MuJoCo's
// context and scene; torn down in reverse with the OSMesa context current.
struct Renderer::Gl {
  OSMesaContext osmesa = nullptr;
  std::vector<unsigned char> window;  // OSMesa's own colour buffer; we draw off-screen
  int width = 0, height = 0;
  mjvScene scene;
  mjrContext context;
  mjvOption option;
  mjvCamera camera;
  mjvPerturb perturb;
  bool scene_made = false, context_made = false;

  void make_current() {
    if (OSMesaGetCurrentContext() == osmesa) return;
    if (!OSMesaMakeCurrent(osmesa, window.data(), GL_UNSIGNED_BYTE, width, height))
      throw std::runtime_error("render: OSMesaMakeCurrent failed");
  }

  ~Gl() {
    if (osmesa) OSMesaMakeCurrent(osmesa, window.data(), GL_UNSIGNED_BYTE, width, height);
    if (context_made) mjr_freeContext(&context);
    if (scene_made) mjv_freeScene(&scene);
    if (osmesa) OSMesaDestroyContext(osmesa);
  }
};

Renderer::Renderer(const models::RobotDescription& robot, const models::Payload& payload,
                   const RenderOptions& options)
    : options_(options), preset_(options.camera) {
  if (options.width < 16 || options.width > 4096)
    throw std::invalid_argument("--width: expected 16..4096, got " + std::to_string(options.width));
  if (options.height < 16 || options.height > 4096)
    throw std::invalid_argument("--height: expected 16..4096, got " + std::to_string(options.height));
  if (options.samples < 0 || options.samples > 16)
    throw std::invalid_argument("render: samples expected 0..16, got " + std::to_string(options.samples));

  models::ModelPtr compiled =
      models::compile_mjcf(make_scene_mjcf(robot, payload), "render_scene.xml", robot.assets_dir);
  mjModel* m = compiled.get();
  // MuJoCo sizes its off-screen framebuffer from the model when the context is made.
  m->vis.global.offwidth = options.width;
  m->vis.global.offheight = options.height;
  m->vis.quality.offsamples = options.samples;
  m->vis.quality.shadowsize = 1024;
  const View view = view_of(options.camera);
  for (int k = 0; k < 3; ++k) {
    m->vis.headlight.ambient[k] = view.ambient;
    m->vis.headlight.diffuse[k] = view.diffuse;
  }
  model_.reset(compiled.release());
  data_.reset(mj_makeData(m));
  if (!data_) throw std::runtime_error("render: mj_makeData failed");
  map_ = models::AxisMap::of(m);

  gl_ = std::make_unique<Gl>();
  Gl& g = *gl_;
  g.width = options.width;
  g.height = options.height;
  g.window.assign(static_cast<std::size_t>(g.width) * g.height * 4, 0);
  g.osmesa = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr);
  if (!g.osmesa) throw std::runtime_error("render: OSMesaCreateContextExt failed (no software OpenGL)");
  g.make_current();

  mjv_defaultScene(&g.scene);
  mjv_makeScene(m, &g.scene, m->ngeom + kPathGeoms);
  g.scene_made = true;
  mjr_defaultContext(&g.context);
  // The label's font in proportion to the picture (MuJoCo's fonts are fixed in pixels).
  const int font = options.height < 300 ? mjFONTSCALE_50 : options.height < 700 ? mjFONTSCALE_100 : mjFONTSCALE_150;
  mjr_makeContext(m, &g.context, font);
  g.context_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &g.context);
  if (g.context.currentBuffer != mjFB_OFFSCREEN)
    throw std::runtime_error("render: MuJoCo could not make its off-screen framebuffer");
  if (g.context.offWidth < options.width || g.context.offHeight < options.height)
    throw std::runtime_error("render: the off-screen framebuffer is smaller than the image");

  mjv_defaultOption(&g.option);
  for (int i = 0; i < mjNGROUP; ++i) g.option.sitegroup[i] = 0;  // the flange site is a marker, not a part
  mjv_defaultPerturb(&g.perturb);
  mjv_defaultCamera(&g.camera);
  g.camera.type = mjCAMERA_FREE;
  g.scene.flags[mjRND_SHADOW] = options.shadows;
  g.scene.flags[mjRND_REFLECTION] = 0;

  image_.width = options.width;
  image_.height = options.height;
  image_.rgb.assign(static_cast<std::size_t>(options.width) * options.height * 3, 0);
  row_.resize(static_cast<std::size_t>(options.width) * 3);
  path_width_ = std::max(2.0, options.height / 160.0);

  // At rest (arm up, forearm level) at both ends of the track.
  models::JointVector rest{};
  rest[1] = -kPi / 2;
  rest[2] = kPi / 2;
  Bounds box;
  for (int end = 0; end < 2; ++end) {
    rest[models::kE1] = end ? robot.axes[models::kE1].upper : robot.axes[models::kE1].lower;
    box.extend(bounds(rest));
  }
  fit(box);
}

Renderer::~Renderer() = default;

const mjModel* Renderer::model() const { return model_.get(); }

int Renderer::max_path_segments() const { return gl_->scene.maxgeom - model_->ngeom; }

void Renderer::place(const models::JointVector& q) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int i = 0; i < models::kAxes; ++i) d->qpos[map_.qpos[i]] = q[i];
  mj_kinematics(m, d);
  mj_camlight(m, d);
}

Bounds Renderer::bounds(const models::JointVector& q) {
  place(q);
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  Bounds box;
  for (int g = 0; g < m->ngeom; ++g) {
    if (m->geom_type[g] == mjGEOM_PLANE) continue;  // the floor has no extent worth framing
    const Eigen::Map<const Eigen::Vector3d> pos(d->geom_xpos + 3 * g);
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> rot(d->geom_xmat + 9 * g);
    const int mesh = m->geom_dataid[g];
    if (m->geom_type[g] == mjGEOM_MESH && mesh >= 0) {
      // Mesh vertices exactly: a bounding sphere of the 4 m track would frame a cube.
      const float* v = m->mesh_vert + 3 * m->mesh_vertadr[mesh];
      for (int k = 0; k < m->mesh_vertnum[mesh]; ++k, v += 3)
        box.extend(pos + rot * Eigen::Vector3d(v[0], v[1], v[2]));
    } else {
      box.extend(pos - Eigen::Vector3d::Constant(m->geom_rbound[g]));
      box.extend(pos + Eigen::Vector3d::Constant(m->geom_rbound[g]));
    }
  }
  return box;
}

Eigen::Vector3d Renderer::flange_position(const models::JointVector& q) {
  place(q);
  return Eigen::Map<const Eigen::Vector3d>(data_->site_xpos + 3 * map_.flange_site);
}

void Renderer::set_camera(CameraPreset preset) {
  preset_ = preset;
  fit(box_);
}

void Renderer::fit(const Bounds& box) {
  if (box.empty()) throw std::invalid_argument("render: cannot aim the camera at an empty box");
  box_ = box;
  const View view = view_of(preset_);
  const double az = view.azimuth * kPi / 180, el = view.elevation * kPi / 180;
  // MuJoCo's free camera: it sits at lookat - distance * forward.
  const Eigen::Vector3d forward(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
  const Eigen::Vector3d up(-std::sin(el) * std::cos(az), -std::sin(el) * std::sin(az), std::cos(el));
  const Eigen::Vector3d right = forward.cross(up);
  const double tan_y = std::tan(model_->vis.global.fovy * kPi / 360) * kFill;
  const double tan_x = tan_y * image_.width / image_.height;

  std::array<Eigen::Vector3d, 8> corners;
  for (int k = 0; k < 8; ++k)
    corners[k] = Eigen::Vector3d(k & 1 ? box.hi.x() : box.lo.x(), k & 2 ? box.hi.y() : box.lo.y(),
                                 k & 4 ? box.hi.z() : box.lo.z());
  Eigen::Vector3d lookat = (box.lo + box.hi) / 2;
  double distance = 1;
  // Perspective makes the box's picture lopsided: alternately fit the distance to
  // the farthest-out corner and shift the aim to centre the picture.
  for (int iteration = 0; iteration < 6; ++iteration) {
    distance = 0;
    for (const Eigen::Vector3d& c : corners) {
      const Eigen::Vector3d v = c - lookat;
      distance = std::max({distance, std::abs(v.dot(right)) / tan_x - v.dot(forward),
                           std::abs(v.dot(up)) / tan_y - v.dot(forward)});
    }
    double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
    for (const Eigen::Vector3d& c : corners) {
      const Eigen::Vector3d v = c - lookat;
      const double depth = v.dot(forward) + distance;
      const double x = v.dot(right) / depth, y = v.dot(up) / depth;
      x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x), y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
    }
    lookat += right * ((x_lo + x_hi) / 2 * distance) + up * ((y_lo + y_hi) / 2 * distance);
  }
  mjvCamera& cam = gl_->camera;
  for (int i = 0; i < 3; ++i) cam.lookat[i] = lookat[i];
  cam.distance = distance;
  cam.azimuth = view.azimuth;
  cam.elevation = view.elevation;
}

void Renderer::add_path(const Eigen::Vector3d* points, std::size_t n) {
  if (!points || n < 2) return;
  mjvScene& scn = gl_->scene;
  const std::size_t room = static_cast<std::size_t>(std::max(0, scn.maxgeom - scn.ngeom));
  if (room == 0) return;
  // Thinned evenly when the path has more segments than the scene has room for.
  const std::size_t stride = std::max<std::size_t>(1, (n - 1 + room - 1) / room);
  const float rgba[4] = {0.1f, 0.45f, 0.95f, 1.0f};
  for (std::size_t a = 0; a + 1 < n && scn.ngeom < scn.maxgeom; a += stride) {
    const std::size_t b = std::min(a + stride, n - 1);
    mjvGeom* geom = scn.geoms + scn.ngeom;
    // Lines, not capsules: a software renderer draws a thousand capsules (twice, with
    // shadows) in hundreds of milliseconds, lines in next to nothing.
    mjv_initGeom(geom, mjGEOM_LINE, nullptr, nullptr, nullptr, rgba);
    mjv_makeConnector(geom, mjGEOM_LINE, path_width_, points[a].x(), points[a].y(), points[a].z(), points[b].x(),
                      points[b].y(), points[b].z());
    geom->category = mjCAT_DECOR;
    ++scn.ngeom;
  }
}

const Image& Renderer::render(const Frame& frame) {
  Gl& g = *gl_;
  g.make_current();
  place(frame.q);
  mjv_updateScene(model_.get(), data_.get(), &g.option, &g.perturb, &g.camera, mjCAT_ALL, &g.scene);
  add_path(frame.path, frame.path_size);
  mjr_setBuffer(mjFB_OFFSCREEN, &g.context);
  const mjrRect viewport = {0, 0, image_.width, image_.height};
  mjr_render(viewport, &g.scene, &g.context);
  if (frame.label && *frame.label)
    mjr_overlay(mjFONT_NORMAL, mjGRID_TOPLEFT, viewport, frame.label, nullptr, &g.context);
  mjr_readPixels(image_.rgb.data(), nullptr, viewport, &g.context);
  // OpenGL's first row is the bottom one.
  const std::size_t stride = row_.size();
  unsigned char* top = image_.rgb.data();
  unsigned char* bottom = top + (image_.height - 1) * stride;
  for (; top < bottom; top += stride, bottom -= stride) {
    std::memcpy(row_.data(), top, stride);
    std::memcpy(top, bottom, stride);
    std::memcpy(bottom, row_.data(), stride);
  }
  return image_;
}

}  // namespace twin::renders
