#include "twin/limiter/bounds_predictor.hpp"

#include "finite_json.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "twin/core/checked_input.hpp"
#include "twin/limiter/recording.hpp"

namespace twin::limiter {
namespace {

using nlohmann::json;
// 2: the margin's scale ensembles and margin_scale; a file of 1 would predict
// with its old margin alone, so it is refused (and retrained by the model store).
constexpr const char* kFormat = "twin-bounds-model 2";

json linear_json(const LinearParameters& p) {
  json coef = json::array();
  for (const FeatureVector& c : p.coef) coef.push_back(c);
  return {{"mean", p.mean}, {"scale", p.scale}, {"coef", coef}, {"intercept", p.intercept}};
}

LinearParameters linear_from_json(const json& m, const std::string& path) {
  LinearParameters p;
  p.mean = m.at("mean").get<FeatureVector>();
  p.scale = m.at("scale").get<FeatureVector>();
  p.coef = m.at("coef").get<std::array<FeatureVector, kQuantities>>();
  p.intercept = m.at("intercept").get<std::array<double, kQuantities>>();
  for (double s : p.scale)
    if (!(s > 0 && std::isfinite(s))) throw std::runtime_error(path + ": model.scale: expected positive feature scales");
  bool finite = true;
  for (int f = 0; f < kFeatures; ++f) finite = finite && std::isfinite(p.mean[f]);
  for (int q = 0; q < kQuantities; ++q) {
    finite = finite && std::isfinite(p.intercept[q]);
    for (double c : p.coef[q]) finite = finite && std::isfinite(c);
  }
  if (!finite) throw std::runtime_error(path + ": model: mean, coef and intercept must be finite");
  return p;
}

class LinearPredictor final : public BoundsPredictor {
 public:
  LinearPredictor(ModelInfo info, const LinearParameters& p) : BoundsPredictor(std::move(info)), p_(p) {}

  Status predict_transformed(const FeatureVector& x, std::array<double, kQuantities>* out) const override {
    predict_linear(p_, x, out);
    return Status::kOk;
  }
  std::string parameters_json() const override { return linear_json(p_).dump(); }

 private:
  LinearParameters p_;
};

class ForestPredictor final : public BoundsPredictor {
 public:
  ForestPredictor(ModelInfo info, const LinearParameters& base, std::array<TreeEnsemble, kQuantities> forests,
                  std::array<TreeEnsemble, kQuantities> scale)
      : BoundsPredictor(std::move(info)), base_(base), forests_(std::move(forests)), scale_(std::move(scale)) {
    for (TreeEnsemble& t : forests_) t.pack();
    for (TreeEnsemble& t : scale_) t.pack();
  }

  Status predict_transformed(const FeatureVector& x, std::array<double, kQuantities>* out) const override {
    std::array<double, kQuantities> margin;
    predict_unshrunk(x, out, &margin);
    for (int q = 0; q < kQuantities; ++q) (*out)[q] = std::copysign(std::max(0.0, std::abs((*out)[q]) - margin[q]), (*out)[q]);
    return Status::kOk;
  }

  Status predict_unshrunk(const FeatureVector& x, std::array<double, kQuantities>* unshrunk,
                          std::array<double, kQuantities>* margin) const override {
    predict_linear(base_, x, unshrunk);
    std::array<float, kFeatures> xf;
    for (int f = 0; f < kFeatures; ++f) xf[f] = static_cast<float>(x[f]);
    for (int q = 0; q < kQuantities; ++q) {
      (*unshrunk)[q] += static_cast<double>(forests_[q].evaluate(xf.data())) * info_.target_scale[q];
      const double size = std::max(0.0, static_cast<double>(scale_[q].evaluate(xf.data()))) * info_.target_scale[q];
      (*margin)[q] = info_.margin[q] + info_.margin_scale[q] * size;
    }
    return Status::kOk;
  }

  std::string parameters_json() const override {
    return json{{"base", linear_json(base_)}, {"ensembles", ensembles_json(forests_)},
                {"scale_ensembles", ensembles_json(scale_)}}
        .dump();
  }

 private:
  static json ensembles_json(const std::array<TreeEnsemble, kQuantities>& ensembles) {
    json trees = json::array();
    for (const TreeEnsemble& t : ensembles)
      trees.push_back({{"base_score", t.base_score},
                       {"root", t.root},
                       {"feature", t.feature},
                       {"left", t.left},
                       {"right", t.right},
                       {"threshold_or_value", t.threshold_or_value},
                       {"default_left", t.default_left}});
    return trees;
  }

  LinearParameters base_;
  std::array<TreeEnsemble, kQuantities> forests_;
  std::array<TreeEnsemble, kQuantities> scale_;
};

[[noreturn]] void bad_file(const std::string& path, const std::string& what) {
  throw std::runtime_error(path + ": " + what);
}

TreeEnsemble ensemble_from_json(const json& j, const std::string& path) {
  TreeEnsemble t;
  t.base_score = j.at("base_score").get<float>();
  t.root = j.at("root").get<std::vector<int>>();
  t.feature = j.at("feature").get<std::vector<int>>();
  t.left = j.at("left").get<std::vector<int>>();
  t.right = j.at("right").get<std::vector<int>>();
  t.threshold_or_value = j.at("threshold_or_value").get<std::vector<float>>();
  t.default_left = j.at("default_left").get<std::vector<unsigned char>>();
  const size_t n = t.feature.size();
  if (t.left.size() != n || t.right.size() != n || t.threshold_or_value.size() != n || t.default_left.size() != n)
    bad_file(path, "tree arrays of different lengths");
  auto valid_node = [n](int node) { return node >= 0 && static_cast<size_t>(node) < n; };
  for (int r : t.root)
    if (!valid_node(r)) bad_file(path, "tree root " + std::to_string(r) + " out of range");
  if (!std::isfinite(t.base_score)) bad_file(path, "tree base_score: expected a finite number");
  for (size_t k = 0; k < n; ++k) {
    if (!std::isfinite(t.threshold_or_value[k]))
      bad_file(path, "tree node " + std::to_string(k) + ": threshold_or_value is not a finite float");
    if (t.feature[k] == -1) continue;
    // Children come after their parent, so a corrupt file cannot loop.
    if (t.feature[k] < 0 || t.feature[k] >= kFeatures || !valid_node(t.left[k]) || !valid_node(t.right[k]) ||
        t.left[k] <= static_cast<int>(k) || t.right[k] <= static_cast<int>(k))
      bad_file(path, "tree node " + std::to_string(k) + " is malformed");
  }
  return t;
}

constexpr const char* kQuantityNames[kQuantities] = {"v", "a", "j"};

// The file's own fields agree with each other and with its kind: finite target
// scales > 0, alpha and gamma as training takes them, and a margin only on the
// conservative model (the others predict without one: a margin there is an
// edited file, not a model this program wrote).
void check_metadata(const ModelInfo& info, const std::string& path) {
  for (int q = 0; q < kQuantities; ++q) {
    const std::string name = kQuantityNames[q];
    if (!(info.target_scale[q] > 0 && std::isfinite(info.target_scale[q])))
      bad_file(path, "target_scale " + name + ": " + core::format_value(info.target_scale[q]) + ", expected a finite scale > 0");
    if (!(info.margin[q] >= 0 && std::isfinite(info.margin[q])) ||
        !(info.margin_scale[q] >= 0 && std::isfinite(info.margin_scale[q])))
      bad_file(path, "margin, margin_scale " + name + ": expected finite values >= 0, got " +
                         core::format_value(info.margin[q]) + ", " + core::format_value(info.margin_scale[q]));
  }
  if (!(info.alpha >= 0 && std::isfinite(info.alpha)) || !(info.gamma >= 0 && info.gamma <= 50))
    bad_file(path, "alpha, gamma: " + core::format_value(info.alpha) + ", " + core::format_value(info.gamma) +
                       ", expected alpha >= 0 and 0 <= gamma <= 50 (training's ranges)");
  if (info.kind == ModelKind::kXgbConservative) return;
  bool margin = info.alpha != 0 || info.gamma != 0;
  for (int q = 0; q < kQuantities; ++q) margin = margin || info.margin[q] != 0 || info.margin_scale[q] != 0;
  if (margin)
    bad_file(path, std::string("alpha, gamma, margin, margin_scale: not 0 in a model of kind \"") + to_string(info.kind) +
                       "\" (only xgb_conservative has them)");
}

}  // namespace

void check_plausible(const BoundsPredictor& model, const PlausibleLimits& limits, const std::string& file) {
  const ModelInfo& info = model.info();
  for (int q = 0; q < kQuantities; ++q)
    if (info.target_scale[q] > limits.of(q))
      throw std::runtime_error(file + ": target_scale " + kQuantityNames[q] + ": the largest trained on, " +
                               limits.over(q, info.target_scale[q]) + ": not a value this robot reaches");
}

const char* to_string(ModelKind kind) {
  switch (kind) {
    case ModelKind::kLinear: return "linear";
    case ModelKind::kRandomForest: return "rf";
    case ModelKind::kXgb: return "xgb";
    case ModelKind::kXgbConservative: return "xgb_conservative";
  }
  return "?";
}

const std::vector<ModelKind>& all_model_kinds() {
  static const std::vector<ModelKind> kinds = {ModelKind::kLinear, ModelKind::kRandomForest, ModelKind::kXgb,
                                               ModelKind::kXgbConservative};
  return kinds;
}

ModelKind model_kind_from_string(const std::string& name) {
  for (ModelKind kind : all_model_kinds())
    if (name == to_string(kind)) return kind;
  throw std::invalid_argument("unknown model \"" + name + "\" (expected linear, rf, xgb or xgb_conservative)");
}

void TreeEnsemble::pack() {
  packed_.resize(feature.size());
  for (size_t k = 0; k < feature.size(); ++k) packed_[k] = {feature[k], threshold_or_value[k], left[k], right[k]};
}

float TreeEnsemble::evaluate(const float* x) const {
  float sum = base_score;
  const Node* nodes = packed_.data();
  for (int node : root) {
    while (nodes[node].feature >= 0) {
      const Node& n = nodes[node];
      const float value = x[n.feature];
      node = std::isnan(value) ? (default_left[node] ? n.left : n.right)
                               : (value < n.threshold_or_value ? n.left : n.right);
    }
    sum += nodes[node].threshold_or_value;
  }
  return sum;
}

Status BoundsPredictor::predict(const FeatureVector& x, Bounds* out) const {
  for (double value : x)
    if (!std::isfinite(value)) return Status::kInvalidInput;
  std::array<double, kQuantities> z;
  const Status status = predict_transformed(x, &z);
  if (status != Status::kOk) return status;
  const double n = target_factor(x[0], x[2], info_.payload_transform);
  for (int q = 0; q < kQuantities; ++q) out->value[q] = z[q] / n;
  return Status::kOk;
}

Status BoundsPredictor::predict_unshrunk(const FeatureVector& x, std::array<double, kQuantities>* unshrunk,
                                        std::array<double, kQuantities>* margin) const {
  margin->fill(0);
  return predict_transformed(x, unshrunk);
}

std::unique_ptr<BoundsPredictor> make_linear_predictor(ModelInfo info, const LinearParameters& parameters) {
  return std::make_unique<LinearPredictor>(std::move(info), parameters);
}

std::unique_ptr<BoundsPredictor> make_forest_predictor(ModelInfo info, const LinearParameters& base,
                                                       std::array<TreeEnsemble, kQuantities> forests,
                                                       std::array<TreeEnsemble, kQuantities> scale) {
  return std::make_unique<ForestPredictor>(std::move(info), base, std::move(forests), std::move(scale));
}

void predict_linear(const LinearParameters& p, const FeatureVector& x, std::array<double, kQuantities>* out) {
  for (int q = 0; q < kQuantities; ++q) {
    double y = p.intercept[q];
    for (int f = 0; f < kFeatures; ++f) y += p.coef[q][f] * (x[f] - p.mean[f]) / p.scale[f];
    (*out)[q] = y;
  }
}

void save_predictor(const std::string& path, const BoundsPredictor& predictor) {
  const ModelInfo& i = predictor.info();
  const json doc = {{"format", kFormat},
                    {"kind", to_string(i.kind)},
                    {"axis", models::axis_name(i.axis)},
                    {"features", i.features},
                    {"payload_transform", i.payload_transform},
                    {"target_scale", i.target_scale},
                    {"alpha", i.alpha},
                    {"gamma", i.gamma},
                    {"margin", i.margin},
                    {"margin_scale", i.margin_scale},
                    {"dataset_hash", i.dataset_hash},
                    {"training", i.training},
                    {"model", json::parse(predictor.parameters_json())}};
  check_finite_json(path, doc);
  write_file_atomically(path, doc.dump() + "\n");
}

std::unique_ptr<BoundsPredictor> load_predictor(const std::string& path, int expected_axis) {
  const std::string text = core::read_file(path, core::kMaxModelBytes, "model file");
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    bad_file(path, std::string("not JSON: ") + e.what());
  }
  try {
    if (doc.value("format", std::string()) != kFormat)
      bad_file(path, std::string("expected \"format\": \"") + kFormat + "\"");
    ModelInfo info;
    info.kind = model_kind_from_string(doc.at("kind").get<std::string>());
    const std::string axis = doc.at("axis").get<std::string>();
    info.axis = models::axis_index(axis);
    if (info.axis < 0) bad_file(path, "axis: unknown axis \"" + axis + "\"");
    if (expected_axis >= 0 && info.axis != expected_axis)
      bad_file(path, "axis: a model of " + axis + ", expected " + models::axis_name(expected_axis));
    info.features = doc.at("features").get<std::vector<std::string>>();
    if (info.features != feature_names(info.axis)) {
      std::string expected;
      for (const std::string& f : feature_names(info.axis)) expected += (expected.empty() ? "" : ",") + f;
      bad_file(path, "features: not this program's feature list for " + axis + " (expected " + expected + ")");
    }
    info.payload_transform = doc.at("payload_transform").get<bool>();
    info.target_scale = doc.at("target_scale").get<std::array<double, kQuantities>>();
    info.alpha = doc.at("alpha").get<double>();
    info.gamma = doc.at("gamma").get<double>();
    info.margin = doc.at("margin").get<std::array<double, kQuantities>>();
    info.margin_scale = doc.at("margin_scale").get<std::array<double, kQuantities>>();
    check_metadata(info, path);
    info.dataset_hash = doc.at("dataset_hash").get<std::string>();
    info.training = doc.value("training", std::string());
    const json& m = doc.at("model");
    if (info.kind == ModelKind::kLinear) return make_linear_predictor(std::move(info), linear_from_json(m, path));
    auto ensembles = [&](const char* key) {
      const json& e = m.at(key);
      if (!e.is_array() || e.size() != kQuantities) bad_file(path, std::string("model.") + key + ": expected 3 (v, a, j)");
      std::array<TreeEnsemble, kQuantities> out;
      for (int q = 0; q < kQuantities; ++q) out[q] = ensemble_from_json(e[q], path);
      return out;
    };
    return make_forest_predictor(std::move(info), linear_from_json(m.at("base"), path), ensembles("ensembles"),
                                 ensembles("scale_ensembles"));
  } catch (const json::exception& e) {
    bad_file(path, std::string("malformed model file: ") + e.what());
  } catch (const std::invalid_argument& e) {
    bad_file(path, e.what());
  }
}

std::string model_path(const std::string& dir, ModelKind kind, int axis) {
  return dir + "/" + to_string(kind) + "/" + models::axis_name(axis) + ".json";
}

}  // namespace twin::limiter
