// Learned bounds of one axis: B(k+1) = f(x(k); p_m), thesis eq. 3-1.
//
// Every model predicts the next sample's v, a and j of the 100 % profile from the
// features of dataset.hpp. Linear models are Eigen least squares on standardized
// features. Tree ensembles (random forest, XGBoost, conservative XGBoost) are
// trained with XGBoost (training.hpp) and evaluated here from their own flat node
// arrays: the library's predictor allocates, ours must not on the 4 ms path.
//
// Tree ensembles boost from a linear least-squares fit instead of a constant: the
// next sample is close to linear in the state (v' ~ v + a dt + j dt^2 / 2), which
// piecewise-constant trees approximate poorly and a linear fit gets almost exactly;
// the trees learn what is left (the payload- and pose-dependent switching), in
// units of the target's scale. The prediction is still the next sample's bound.
//
// A model file is one JSON document per axis: kind, axis, feature list, payload
// transform, target scales, alpha/gamma, margins, the dataset's hash and the model
// (with the margin's scale ensembles, format 2).
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "twin/limiter/dataset.hpp"
#include "twin/limiter/limiter.hpp"
#include "twin/limiter/plausible.hpp"

namespace twin::limiter {

enum class ModelKind { kLinear, kRandomForest, kXgb, kXgbConservative };
const char* to_string(ModelKind kind);  // "linear", "rf", "xgb", "xgb_conservative"
// Throws std::invalid_argument listing the names.
ModelKind model_kind_from_string(const std::string& name);
const std::vector<ModelKind>& all_model_kinds();

// The next sample's bounds, KUKA units, the payload transform undone.
struct Bounds {
  std::array<double, kQuantities> value{};
};

// Everything about a model except its parameters.
struct ModelInfo {
  ModelKind kind = ModelKind::kLinear;
  int axis = 0;
  std::vector<std::string> features;
  bool payload_transform = true;
  std::array<double, kQuantities> target_scale{{1, 1, 1}};
  double alpha = 0, gamma = 0;  // eq. 3-3 (conservative XGBoost only)
  // Conservative XGBoost only: each prediction's magnitude is reduced by
  // margin + margin_scale * max(0, s(x)) (transformed units, never past 0), s the
  // scale ensembles' prediction of the error's size (in units of target_scale;
  // none: s = 0), calibrated by cross-validation so that a chosen share of
  // predictions is conservative (training.hpp).
  std::array<double, kQuantities> margin{};
  std::array<double, kQuantities> margin_scale{};
  std::string dataset_hash;
  std::string training;  // the training parameters, for the record
};

class BoundsPredictor {
 public:
  virtual ~BoundsPredictor() = default;
  const ModelInfo& info() const { return info_; }

  // The bounds at k+1 for the features at k. No allocation, no exception:
  // kInvalidInput for a non-finite feature.
  Status predict(const FeatureVector& x, Bounds* out) const;
  // The same in the model's own (transformed) target space.
  virtual Status predict_transformed(const FeatureVector& x, std::array<double, kQuantities>* out) const = 0;
  // Before the margin: the model's prediction and the margin it would take off
  // (>= 0, both transformed), so that predict_transformed is
  // sign(unshrunk) max(0, |unshrunk| - margin). A model without one gives 0.
  virtual Status predict_unshrunk(const FeatureVector& x, std::array<double, kQuantities>* unshrunk,
                                  std::array<double, kQuantities>* margin) const;

  // The model parameters as JSON text (the "model" field of the file).
  virtual std::string parameters_json() const = 0;

 protected:
  explicit BoundsPredictor(ModelInfo info) : info_(std::move(info)) {}
  ModelInfo info_;
};

// y_q = intercept_q + coef_q . (x - mean) / scale, per quantity q.
struct LinearParameters {
  FeatureVector mean{}, scale{};
  std::array<FeatureVector, kQuantities> coef{};
  std::array<double, kQuantities> intercept{};
};
std::unique_ptr<BoundsPredictor> make_linear_predictor(ModelInfo info, const LinearParameters& parameters);
void predict_linear(const LinearParameters& p, const FeatureVector& x, std::array<double, kQuantities>* out);

// Flat binary trees: node n splits on `feature[n]` (x < threshold goes left) or,
// with feature -1, is a leaf holding `value[n]`.
struct TreeEnsemble {
  std::vector<int> root;
  std::vector<int> feature, left, right;
  std::vector<float> threshold_or_value;
  std::vector<unsigned char> default_left;
  float base_score = 0;
  // Sum over trees in float, as XGBoost accumulates. x holds kFeatures floats.
  // Call pack() once after filling the arrays.
  float evaluate(const float* x) const;
  // The same nodes in one 16-byte record each, so a step down a tree touches one
  // cache line instead of five arrays.
  void pack();

 private:
  struct Node {
    int feature;
    float threshold_or_value;
    int left, right;
  };
  std::vector<Node> packed_;
};
// The trees' output times target_scale adds to the linear base's prediction;
// `scale` (empty ensembles: none) sizes the margin (ModelInfo::margin_scale).
std::unique_ptr<BoundsPredictor> make_forest_predictor(ModelInfo info, const LinearParameters& base,
                                                       std::array<TreeEnsemble, kQuantities> forests,
                                                       std::array<TreeEnsemble, kQuantities> scale = {});

// One JSON file, written atomically. Throws std::runtime_error naming the file.
void save_predictor(const std::string& path, const BoundsPredictor& predictor);
// Throws std::runtime_error naming the file for a malformed file, a model of
// another axis than `expected_axis` (-1 = any) or with another feature list than
// the dataset's for that axis, for a value that is not finite, and for fields that
// disagree with each other or the model's kind (a margin on a model without one).
std::unique_ptr<BoundsPredictor> load_predictor(const std::string& path, int expected_axis = -1);

// Throws std::runtime_error("<file>: target_scale <q>: ...") for a model whose
// target scales (the largest |v|, |a|, |j| of its training rows, payload-
// transformed: at most the recorded peaks) no drive of this robot reaches.
void check_plausible(const BoundsPredictor& model, const PlausibleLimits& limits, const std::string& file);

// A model folder holds DIR/<kind>/<AXIS>.json, e.g. models/xgb/A1.json.
std::string model_path(const std::string& dir, ModelKind kind, int axis);

}  // namespace twin::limiter
