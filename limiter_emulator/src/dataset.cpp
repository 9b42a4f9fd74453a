#include "twin/limiter/dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <array>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "twin/limiter/recording.hpp"
#include "twin/core/checked_input.hpp"

namespace twin::limiter {
namespace fs = std::filesystem;

namespace {

constexpr double kRatedPayloadKg = 210;

std::vector<double> column(const Recording& r, int axis) {
  std::vector<double> out(r.position_kuka.size());
  for (size_t k = 0; k < out.size(); ++k) out[k] = r.position_kuka[k][axis];
  return out;
}

// Recordings hold one moving axis: any other axis travelling more than this is a
// mixed recording. Encoder noise is 1e-5 deg and a held axis's following error
// 0.02 deg, but a heavily loaded A2 yields up to 0.16 deg while A3 swings 176 kg
// (the extended set's A3 conf1 mid-range motion); a deliberate motion is degrees.
constexpr double kStillTolerance = 0.5;

void check_recording(const Recording& r, const std::string& file, int axis, const DatasetOptions& options) {
  const std::string name = models::axis_name(axis);
  if (r.meta.program_steps > 0)
    throw std::runtime_error(file + ": a program's recording (" + std::to_string(r.meta.program_steps) +
                             " steps): the dataset takes single PTP motions start -> target -> start (twin record)");
  if (r.meta.joints != name)
    throw std::runtime_error(file + ": joints is \"" + r.meta.joints + "\", expected \"" + name +
                             "\" (the folder's axis; one moving axis per recording)");
  if (std::abs(r.meta.dt_s - options.dt_s) > 1e-9)
    throw std::runtime_error(file + ": dt_s is " + std::to_string(r.meta.dt_s) + " s, expected " +
                             std::to_string(options.dt_s) + " s (the dataset's sample time)");
  for (int other = 0; other < models::kAxes; ++other) {
    if (other == axis) continue;
    for (size_t k = 0; k < r.position_kuka.size(); ++k)
      if (std::abs(r.position_kuka[k][other] - r.position_kuka[0][other]) > kStillTolerance)
        throw std::runtime_error(file + ":" + std::to_string(r.line.empty() ? 0 : r.line[k]) + ": " +
                                 models::axis_name(other) + " moves in a recording of " + name +
                                 " (one moving axis per recording)");
  }
}

}  // namespace

const char* quantity_name(int quantity) {
  static const char* names[] = {"v", "a", "j"};
  return quantity >= 0 && quantity < kQuantities ? names[quantity] : "?";
}

std::vector<std::string> feature_names(int axis) {
  std::vector<std::string> names = {"payload_kg", "start", "distance", "progress", "v", "a", "j"};
  for (int other = 0; other < models::kAxes; ++other)
    if (other != axis) names.push_back(std::string("q_") + models::axis_name(other));
  for (const char* n : {"inertia_x", "inertia_y", "inertia_z", "com_x", "com_y", "com_z", "to_go", "stop_decel", "j_previous", "speed"})
    names.push_back(n);
  return names;
}

double normalized_payload(double payload_kg) { return -0.9 * payload_kg / kRatedPayloadKg + 1.0; }

double target_factor(double payload_kg, double distance, bool payload_transform) {
  return (distance < 0 ? -1.0 : 1.0) * (payload_transform ? normalized_payload(payload_kg) : 1.0);
}

void make_features(const MotionContext& c, bool payload_transform, const AxisState& state, FeatureVector* out) {
  const double q = state.q, v = state.v;
  FeatureVector& x = *out;
  const double n = target_factor(c.payload_kg, c.distance, payload_transform);
  x[0] = c.payload_kg;
  x[1] = c.start;
  x[2] = c.distance;
  x[kProgressFeature] = c.distance != 0 ? (q - c.start) / c.distance : 0.0;
  x[kStateFeature + 0] = v * n;
  x[kStateFeature + 1] = state.a * n;
  x[kStateFeature + 2] = state.j * n;
  int f = kStateFeature + 3;
  for (int other = 0; other < models::kAxes; ++other)
    if (other != c.axis) x[f++] = c.pose_kuka[other];
  for (int i = 0; i < 3; ++i) x[f++] = c.tool_inertia[i];
  for (int i = 0; i < 3; ++i) x[f++] = c.tool_com[i];
  const double to_go = c.distance - (q - c.start);
  x[f++] = c.distance < 0 ? -to_go : to_go;
  // Capped where the target is (nearly) reached: the value only has to rank states.
  x[f++] = std::min(v * v / (2 * std::abs(to_go) + 1e-9), 1e5);
  x[f++] = state.j_previous * n;
  x[f++] = c.speed;
}

bool DatasetOptions::IsValid(std::string* why) const {
  std::string dummy;
  std::string& reason = why ? *why : dummy;
  if (!(dt_s > 0)) return reason = "dt_s: expected > 0", false;
  if (!derivation.IsValid(dt_s, &reason)) return false;
  if (!(moving_share > 0 && moving_share < 1)) return reason = "moving_share: expected 0 < share < 1", false;
  return true;
}

std::vector<size_t> Dataset::rows(bool test) const {
  std::vector<size_t> out;
  for (const DatasetMotion& m : motions)
    if (m.test == test)
      for (size_t r = m.begin; r < m.end; ++r) out.push_back(r);
  return out;
}

void Dataset::fold(int fold, int folds, std::vector<size_t>* train, std::vector<size_t>* validate) const {
  if (folds < 2 || fold < 0 || fold >= folds)
    throw std::invalid_argument("fold: expected 0 <= fold < folds and folds >= 2, got " + std::to_string(fold) +
                                " of " + std::to_string(folds));
  train->clear();
  validate->clear();
  int index = 0;
  for (const DatasetMotion& m : motions) {
    if (m.test) continue;
    std::vector<size_t>* to = (index++ % folds == fold) ? validate : train;
    for (size_t r = m.begin; r < m.end; ++r) to->push_back(r);
  }
}

namespace {

// One compiled model per tool the recordings carry (a grid has a dozen payloads).
class DynamicsByTool {
 public:
  explicit DynamicsByTool(const models::RobotDescription& robot) : robot_(robot) {}
  models::AxisDynamics* of(const RecordingMeta& meta) {
    // A tool of its own (tool_load), or the barbell of payload_kg (keyed by a
    // negative mass, never a tool's).
    const models::LoadData& t = meta.tool_load ? *meta.tool_load : models::LoadData{};
    const Key key = meta.tool_load ? Key{t.mass, t.x, t.y, t.z, t.a, t.b, t.c, t.jx, t.jy, t.jz}
                                   : Key{-1, meta.payload_kg, meta.disc_offset_m};
    auto& dynamics = by_tool_[key];
    if (!dynamics) {
      dynamics = std::make_unique<models::AxisDynamics>(
          robot_, meta.tool_load ? models::payload_of(t) : models::barbell_payload(meta.payload_kg, meta.disc_offset_m));
    }
    return dynamics.get();
  }

 private:
  using Key = std::array<double, 10>;
  const models::RobotDescription& robot_;
  std::map<Key, std::unique_ptr<models::AxisDynamics>> by_tool_;
};

void add_motions(Dataset* d, const Recording& r, const std::string& file, DynamicsByTool* dynamics) {
  const int axis = d->axis;
  const DatasetOptions& o = d->options;
  const Derivatives p = derive(column(r, axis), r.meta.dt_s, o.derivation);
  double peak = 0;
  for (double v : p.v) peak = std::max(peak, std::abs(v));
  const double moving_v = o.moving_share * peak;
  const size_t n = p.v.size();
  const bool is_test = o.all_test || std::find(o.test_payloads.begin(), o.test_payloads.end(), r.meta.payload_kg) !=
                       o.test_payloads.end();
  size_t k = 0;
  while (k < n) {
    if (std::abs(p.v[k]) <= moving_v) {
      ++k;
      continue;
    }
    // One motion: from the rest sample before the run to the rest sample after it.
    const size_t first = k > 0 ? k - 1 : 0;
    size_t last = k;
    while (last + 1 < n && std::abs(p.v[last + 1]) > moving_v) ++last;
    if (last + 1 < n) ++last;
    k = last + 1;
    // Start and target are where the axis rests: the middle of the quiet runs
    // either side (a jerk-limited departure and arrival creep below the threshold).
    size_t rest_before = first;
    while (rest_before > 0 && std::abs(p.v[rest_before - 1]) <= moving_v) --rest_before;
    size_t settle = last;
    while (settle + 1 < n && std::abs(p.v[settle + 1]) <= moving_v) ++settle;
    DatasetMotion motion;
    motion.file = file;
    motion.pose = r.meta.pose;
    motion.payload_kg = r.meta.payload_kg;
    motion.speed_percent = r.meta.speed_percent;
    motion.test = is_test;
    MotionContext& c = motion.context;
    c.axis = axis;
    c.payload_kg = r.meta.payload_kg;
    c.start = r.position_kuka[(rest_before + first) / 2][axis];
    c.distance = r.position_kuka[(last + settle) / 2][axis] - c.start;
    c.pose_kuka = r.position_kuka[first];
    c.tool_inertia = r.meta.tool_inertia;
    c.tool_com = r.meta.tool_com_m;
    c.speed = r.meta.speed_percent / 100.0;
    if (std::abs(c.distance) < 1e-3) continue;  // a wobble, not a motion
    if (!fill_motion_dynamics(dynamics->of(r.meta), &c))
      throw std::runtime_error(file + ": non-finite positions");
    motion.begin = d->x.size();
    const double factor = target_factor(c.payload_kg, c.distance, o.payload_transform);
    for (size_t s = first; s < last; ++s) {
      FeatureVector x;
      const AxisState state{r.position_kuka[s][axis], p.v[s], p.a[s], p.j[s], s > 0 ? p.j[s - 1] : p.j[s]};
      make_features(c, o.payload_transform, state, &x);
      d->x.push_back(x);
      d->y.push_back({p.v[s + 1] * factor, p.a[s + 1] * factor, p.j[s + 1] * factor});
      d->factor.push_back(factor);
    }
    motion.end = d->x.size();
    d->motions.push_back(motion);
  }
}

}  // namespace

bool fill_motion_dynamics(models::AxisDynamics* dynamics, MotionContext* c) {
  models::JointVector q, inertia, gravity;
  for (int i = 0; i < models::kAxes; ++i) q[i] = models::from_kuka(i, c->pose_kuka[i]);
  for (int k = 0; k < MotionContext::kGravitySamples; ++k) {
    // The inertia about an axis does not depend on its own position.
    q[c->axis] = models::from_kuka(c->axis, c->start + c->distance * k / (MotionContext::kGravitySamples - 1));
    if (!dynamics->at(q, &inertia, &gravity)) return false;
    c->inertia = inertia[c->axis];
    c->gravity[k] = gravity[c->axis];
  }
  return true;
}

Dataset build_dataset(const std::string& dir, int axis, const DatasetOptions& options) {
  return build_dataset(std::vector<std::string>{dir}, axis, options);
}

Dataset build_dataset(const std::vector<std::string>& dirs, int axis, const DatasetOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("dataset options: " + why);
  if (axis < 0 || axis >= models::kAxes)
    throw std::invalid_argument("dataset: expected an axis 0.." + std::to_string(models::kAxes - 1) + ", got " +
                                std::to_string(axis));
  Dataset d;
  d.axis = axis;
  d.options = options;
  d.feature_names = feature_names(axis);
  std::ostringstream key;
  key << "dataset 2 axis " << axis << " transform " << options.payload_transform << " order "
      << options.derivation.order << " cutoff " << options.derivation.cutoff_hz << " diff "
      << static_cast<int>(options.derivation.difference) << " moving " << options.moving_share << " test";
  for (double p : options.test_payloads) key << ' ' << p;
  if (options.all_test) key << " all";
  static const models::RobotDescription shipped = models::load_default_robot();
  const models::RobotDescription& robot = options.robot ? *options.robot : shipped;
  d.robot = models::robot_model_id(robot);
  DynamicsByTool dynamics(robot);
  for (const std::string& dir : dirs) {
    const fs::path folder = fs::path(dir) / models::axis_name(axis);
    std::vector<std::string> files;
    if (fs::is_directory(folder))
      for (const auto& entry : fs::directory_iterator(folder))
        if (entry.is_regular_file() && entry.path().extension() == ".csv") files.push_back(entry.path().string());
    std::sort(files.begin(), files.end());
    if (files.empty())
      throw std::runtime_error(folder.string() + ": no recordings (*.csv) of " + models::axis_name(axis));
    key << "\nfolder";
    for (const std::string& file : files) {
      const Recording r = read_recording(file);
      check_recording(r, file, axis, options);
      key << '\n' << fs::path(file).filename().string() << ' ' << models::hash_text(core::read_file(file, core::kMaxRecordingBytes, "recording"));
      add_motions(&d, r, file, &dynamics);
    }
  }
  d.hash = models::hash_text(key.str());
  if (d.rows(options.all_test).empty())
    throw std::runtime_error("dataset of " + std::string(models::axis_name(axis)) + ": no motion in the " +
                             (options.all_test ? "recordings" : "train split"));
  return d;
}

}  // namespace twin::limiter
