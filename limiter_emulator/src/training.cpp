#include "twin/limiter/training.hpp"

#include <xgboost/c_api.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "least_squares.hpp"

namespace twin::limiter {
namespace {

using nlohmann::json;

void check(int status, const char* what) {
  if (status != 0) throw std::runtime_error(std::string("XGBoost ") + what + ": " + XGBGetLastError());
}

// Owns the C API's handles.
struct Matrix {
  DMatrixHandle handle = nullptr;
  Matrix() = default;
  Matrix(Matrix&& other) noexcept : handle(other.handle) { other.handle = nullptr; }
  Matrix(const Matrix&) = delete;
  Matrix& operator=(const Matrix&) = delete;
  ~Matrix() {
    if (handle) XGDMatrixFree(handle);
  }
};
struct Booster {
  BoosterHandle handle = nullptr;
  ~Booster() {
    if (handle) XGBoosterFree(handle);
  }
};

std::array<double, kQuantities> target_scales(const Dataset& d, const std::vector<size_t>& rows) {
  std::array<double, kQuantities> scale{};
  for (size_t r : rows)
    for (int q = 0; q < kQuantities; ++q) scale[q] = std::max(scale[q], std::abs(d.y[r][q]));
  for (double& s : scale) s = s > 1e-12 ? s : 1.0;
  return scale;
}

ModelInfo base_info(ModelKind kind, const Dataset& d, const std::vector<size_t>& rows, const TrainingOptions& o) {
  ModelInfo info;
  info.kind = kind;
  info.axis = d.axis;
  info.features = d.feature_names;
  info.payload_transform = d.options.payload_transform;
  info.target_scale = target_scales(d, rows);
  if (kind == ModelKind::kXgbConservative) {
    info.alpha = o.alpha;
    info.gamma = o.gamma;
  }
  info.dataset_hash = d.hash;
  info.training = o.describe(kind);
  return info;
}

LinearParameters fit_linear(const Dataset& d, const std::vector<size_t>& rows) {
  const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
  Eigen::MatrixXd x(n, kFeatures), y(n, kQuantities);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (int f = 0; f < kFeatures; ++f) x(i, f) = d.x[rows[i]][f];
    for (int q = 0; q < kQuantities; ++q) y(i, q) = d.y[rows[i]][q];
  }
  const LeastSquaresFit fit = fit_least_squares(x, y);
  LinearParameters p;
  for (int f = 0; f < kFeatures; ++f) {
    p.mean[f] = fit.mean(f);
    p.scale[f] = fit.scale(f);
    for (int q = 0; q < kQuantities; ++q) p.coef[q][f] = fit.coef(f, q);
  }
  for (int q = 0; q < kQuantities; ++q) p.intercept[q] = fit.intercept(q);
  return p;
}

void set(BoosterHandle b, const char* key, const std::string& value) {
  check(XGBoosterSetParam(b, key, value.c_str()), key);
}

std::string number(double x) {
  std::ostringstream s;
  s.precision(17);
  s << x;
  return s.str();
}

// Our flat copy of the booster's trees, from its JSON model.
TreeEnsemble flatten(BoosterHandle b) {
  bst_ulong length = 0;
  const char* buffer = nullptr;
  check(XGBoosterSaveModelToBuffer(b, "{\"format\": \"json\"}", &length, &buffer), "save model");
  const json model = json::parse(buffer, buffer + length);
  const json& learner = model.at("learner");
  TreeEnsemble t;
  t.base_score = std::stof(learner.at("learner_model_param").at("base_score").get<std::string>());
  for (const json& tree : learner.at("gradient_booster").at("model").at("trees")) {
    const auto left = tree.at("left_children").get<std::vector<int>>();
    const auto right = tree.at("right_children").get<std::vector<int>>();
    const auto index = tree.at("split_indices").get<std::vector<int>>();
    const auto condition = tree.at("split_conditions").get<std::vector<float>>();
    const json& default_left = tree.at("default_left");  // 0/1 or false/true, by version
    const int offset = static_cast<int>(t.feature.size());
    t.root.push_back(offset);
    for (size_t k = 0; k < left.size(); ++k) {
      const bool leaf = left[k] < 0;
      t.feature.push_back(leaf ? -1 : index[k]);
      t.left.push_back(leaf ? -1 : left[k] + offset);
      t.right.push_back(leaf ? -1 : right[k] + offset);
      t.threshold_or_value.push_back(condition[k]);  // a leaf's value sits in split_conditions
      const json& dl = default_left.at(k);
      t.default_left.push_back((dl.is_boolean() ? dl.get<bool>() : dl.get<int>() != 0) ? 1 : 0);
    }
  }
  return t;
}

Matrix feature_matrix(const Dataset& d, const std::vector<size_t>& rows) {
  const size_t n = rows.size();
  std::vector<float> x(n * kFeatures);
  for (size_t i = 0; i < n; ++i)
    for (int f = 0; f < kFeatures; ++f) x[i * kFeatures + f] = static_cast<float>(d.x[rows[i]][f]);
  Matrix m;
  check(XGDMatrixCreateFromMat(x.data(), n, kFeatures, NAN, &m.handle), "matrix");
  return m;
}

int thread_count(const TrainingOptions& o) {
  return o.threads > 0 ? o.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

// A booster on `m` with the parameters every kind shares.
void start_booster(Booster* b, const Matrix& m, const TrainingOptions& o) {
  check(XGBoosterCreate(&m.handle, 1, &b->handle), "booster");
  set(b->handle, "tree_method", "hist");
  set(b->handle, "objective", "reg:squarederror");
  set(b->handle, "nthread", std::to_string(thread_count(o)));
  set(b->handle, "seed", std::to_string(o.seed));
  set(b->handle, "verbosity", "0");
}

std::unique_ptr<BoundsPredictor> train_trees(ModelInfo info, const Dataset& d, const std::vector<size_t>& rows,
                                             const TrainingOptions& o, TrainingReport* report,
                                             std::array<TreeEnsemble, kQuantities> scale = {}) {
  XGBSetGlobalConfig("{\"verbosity\": 0}");
  const size_t n = rows.size();
  const Matrix m = feature_matrix(d, rows);
  const ConservativeLoss loss{info.alpha, info.gamma};
  std::array<TreeEnsemble, kQuantities> forests;
  std::vector<float> label(n), grad(n), hess(n);
  std::vector<double> current(n), target(n);
  // Trees learn, in scaled units, what the linear base leaves (bounds_predictor.hpp).
  const LinearParameters base = fit_linear(d, rows);
  std::vector<std::array<double, kQuantities>> base_prediction(n);
  for (size_t i = 0; i < n; ++i) predict_linear(base, d.x[rows[i]], &base_prediction[i]);
  for (int q = 0; q < kQuantities; ++q) {
    const double scale = info.target_scale[q];
    for (size_t i = 0; i < n; ++i) {
      current[i] = base_prediction[i][q] / scale;
      target[i] = d.y[rows[i]][q] / scale;
      label[i] = static_cast<float>(target[i] - current[i]);
    }
    check(XGDMatrixSetFloatInfo(m.handle, "label", label.data(), n), "labels");
    Booster b;
    start_booster(&b, m, o);
    set(b.handle, "base_score", "0");
    int rounds = o.xgb_rounds;
    if (info.kind == ModelKind::kRandomForest) {
      rounds = 1;
      set(b.handle, "num_parallel_tree", std::to_string(o.rf_trees));
      set(b.handle, "max_depth", std::to_string(o.rf_depth));
      set(b.handle, "subsample", number(o.rf_subsample));
      set(b.handle, "colsample_bynode", number(o.rf_colsample));
      set(b.handle, "eta", "1");
      set(b.handle, "lambda", "0");
      set(b.handle, "min_child_weight", std::to_string(o.rf_min_rows));
    } else {
      set(b.handle, "max_depth", std::to_string(o.xgb_depth));
      set(b.handle, "eta", number(o.xgb_eta));
    }
    for (int round = 0; round < rounds; ++round) {
      if (info.kind != ModelKind::kXgbConservative) {
        check(XGBoosterUpdateOneIter(b.handle, round, m.handle), "update");
        continue;
      }
      bst_ulong length = 0;
      const float* margin = nullptr;
      check(XGBoosterPredict(b.handle, m.handle, 1, 0, 1, &length, &margin), "predict");
      for (size_t i = 0; i < n; ++i) {
        double g, h;
        loss.derivatives(current[i] + margin[i], target[i], &g, &h);
        // XGBoost's squared error uses (pred - label) and 1: half of Phi's, so the
        // same eta means the same step for alpha = 0.
        grad[i] = static_cast<float>(0.5 * g);
        hess[i] = static_cast<float>(0.5 * h);
      }
      check(XGBoosterBoostOneIter(b.handle, m.handle, grad.data(), hess.data(), n), "boost");
    }
    forests[q] = flatten(b.handle);
    if (report) {
      bst_ulong length = 0;
      const float* margin = nullptr;
      check(XGBoosterPredict(b.handle, m.handle, 1, 0, 0, &length, &margin), "predict");
      report->library_margin[q].assign(margin, margin + length);
    }
  }
  return make_forest_predictor(std::move(info), base, std::move(forests), std::move(scale));
}

// The value below which `share` of `values` lie (values reordered).
double quantile(std::vector<double>* values, double share) {
  if (values->empty()) return 0;
  const size_t k = std::min(values->size() - 1, static_cast<size_t>(std::ceil(share * values->size())));
  std::nth_element(values->begin(), values->begin() + k, values->end());
  return (*values)[k];
}

// The margin's scale model of `label` (one per row of `rows`): squared-error
// trees from the mean or, with o.scale_quantile > 0, pinball-loss trees of that
// quantile from the unconditional one.
TreeEnsemble fit_scale(const Dataset& d, const std::vector<size_t>& rows, const std::vector<float>& label,
                       const TrainingOptions& o) {
  const Matrix m = feature_matrix(d, rows);
  const size_t n = rows.size();
  check(XGDMatrixSetFloatInfo(m.handle, "label", label.data(), n), "labels");
  const bool pinball = o.scale_quantile > 0;
  double start = 0;
  for (float l : label) start += static_cast<double>(l) / n;
  std::vector<double> sorted(label.begin(), label.end());
  if (pinball) start = quantile(&sorted, o.scale_quantile);
  // Pinball's gradient is +-1 whatever the label's size: a constant hessian of
  // 1 / start makes a leaf's step a share of the quantile instead of 1.
  const double curvature = 1 / std::max(start, 1e-9);
  Booster b;
  start_booster(&b, m, o);
  set(b.handle, "base_score", number(start));
  set(b.handle, "max_depth", std::to_string(o.scale_depth));
  set(b.handle, "eta", number(o.xgb_eta));
  // A leaf's quantile needs rows on both sides of it: 1 in 1 - tau above.
  if (pinball) set(b.handle, "min_child_weight", number(std::ceil(20 / (1 - o.scale_quantile)) * curvature));
  const PinballLoss loss{o.scale_quantile};
  std::vector<float> grad(n), hess(n, static_cast<float>(curvature));
  for (int round = 0; round < o.scale_rounds; ++round) {
    if (!pinball) {
      check(XGBoosterUpdateOneIter(b.handle, round, m.handle), "update");
      continue;
    }
    bst_ulong length = 0;
    const float* margin = nullptr;
    check(XGBoosterPredict(b.handle, m.handle, 0, 0, 1, &length, &margin), "predict");
    for (size_t i = 0; i < n; ++i) grad[i] = static_cast<float>(loss.gradient(margin[i], label[i]));
    check(XGBoosterBoostOneIter(b.handle, m.handle, grad.data(), hess.data(), n), "boost");
  }
  TreeEnsemble t = flatten(b.handle);
  t.pack();
  return t;
}

struct Calibration {
  std::array<double, kQuantities> margin{}, margin_scale{};
  std::array<TreeEnsemble, kQuantities> scale;
};

// The margin of ModelInfo from held-out predictions of the training rows
// (calibration_folds). needed = max(0, |zhat| - |z|) is the reduction that makes
// a row conservative. The margin is k (floor + s): s for a row comes from a scale
// model fitted without the row's fold (in sample, s would follow each row's own
// error and k would come out too small), k is calibrate_share's quantile of
// needed / (floor + s). Where s misses a large error on a held-out payload, a
// small floor lets that row's ratio set k for all, so the floor is chosen among
// multiples of the mean error, and no scale model at all (one margin), by the
// held-out MAE each gives.
Calibration calibrate(const Dataset& d, const std::vector<size_t>& rows, const TrainingOptions& o,
                      const std::array<double, kQuantities>& target_scale) {
  const std::vector<std::vector<size_t>> folds = calibration_folds(d, rows, o);
  TrainingOptions plain = o;
  plain.calibrate_share = 0;
  std::vector<size_t> held;                                    // every held-out row, fold by fold
  std::vector<std::array<double, kQuantities>> zhat, z;        // scaled units, per held row
  std::vector<size_t> fold_end;
  for (const std::vector<size_t>& out : folds) {
    std::vector<char> is_out(d.x.size(), 0);
    for (size_t r : out) is_out[r] = 1;
    std::vector<size_t> fit;
    for (size_t r : rows)
      if (!is_out[r]) fit.push_back(r);
    if (!fit.empty() && !out.empty()) {
      const auto model = train_trees(base_info(ModelKind::kXgbConservative, d, fit, plain), d, fit, plain, nullptr);
      for (size_t r : out) {
        std::array<double, kQuantities> p, t;
        model->predict_transformed(d.x[r], &p);
        for (int q = 0; q < kQuantities; ++q) {
          p[q] /= target_scale[q];
          t[q] = d.y[r][q] / target_scale[q];
        }
        held.push_back(r);
        zhat.push_back(p);
        z.push_back(t);
      }
    }
    fold_end.push_back(held.size());
  }
  int filled = 0;  // folds with held-out rows: each needs another's to fit its scale model
  for (size_t f = 0; f < fold_end.size(); ++f) filled += fold_end[f] > (f ? fold_end[f - 1] : 0);
  const size_t n = held.size();
  Calibration c;
  for (int q = 0; q < kQuantities; ++q) {
    std::vector<double> needed(n), size(n, 0.0);
    std::vector<float> error(n);  // what the scale model learns: |zhat - z|, or needed for a quantile
    double mean_error = 0;
    for (size_t i = 0; i < n; ++i) {
      needed[i] = std::max(0.0, std::abs(zhat[i][q]) - std::abs(z[i][q]));
      const double e = std::abs(zhat[i][q] - z[i][q]);
      error[i] = static_cast<float>(o.scale_quantile > 0 ? needed[i] : e);
      mean_error += e / static_cast<double>(n);
    }
    const bool scaled = o.scale_rounds > 0 && filled >= 2;
    if (scaled) {
      size_t begin = 0;
      for (size_t end : fold_end) {
        std::vector<size_t> others;
        std::vector<float> others_error;
        for (size_t i = 0; i < n; ++i)
          if (i < begin || i >= end) {
            others.push_back(held[i]);
            others_error.push_back(error[i]);
          }
        if (end > begin) {
          const TreeEnsemble s = fit_scale(d, others, others_error, o);
          std::array<float, kFeatures> xf;
          for (size_t i = begin; i < end; ++i) {
            for (int f = 0; f < kFeatures; ++f) xf[f] = static_cast<float>(d.x[held[i]][f]);
            size[i] = std::max(0.0, static_cast<double>(s.evaluate(xf.data())));
          }
        }
        begin = end;
      }
    }
    // Floor multiples to try; the last stands for one margin (s ignored).
    const std::vector<double> floors = scaled ? std::vector<double>{0.1, 0.3, 1, 3, -1} : std::vector<double>{-1};
    double best_cost = INFINITY;
    for (double multiple : floors) {
      const bool constant = multiple < 0;
      const double floor = constant ? 1 : multiple * mean_error;
      std::vector<double> ratio(n);
      for (size_t i = 0; i < n; ++i) ratio[i] = needed[i] / (floor + (constant ? 0 : size[i]));
      const double k = quantile(&ratio, o.calibrate_share);
      double cost = 0;
      for (size_t i = 0; i < n; ++i) {
        const double m = k * (floor + (constant ? 0 : size[i]));
        cost += std::abs(std::copysign(std::max(0.0, std::abs(zhat[i][q]) - m), zhat[i][q]) - z[i][q]);
      }
      if (!(cost < best_cost)) continue;
      best_cost = cost;
      c.margin[q] = k * floor * target_scale[q];
      c.margin_scale[q] = constant ? 0 : k;
    }
    if (c.margin_scale[q] > 0) c.scale[q] = fit_scale(d, held, error, o);
  }
  return c;
}

}  // namespace

std::vector<std::vector<size_t>> calibration_folds(const Dataset& d, const std::vector<size_t>& rows,
                                                   const TrainingOptions& o) {
  std::vector<int> motion_of(d.x.size(), -1);
  for (size_t m = 0; m < d.motions.size(); ++m)
    for (size_t r = d.motions[m].begin; r < d.motions[m].end; ++r) motion_of[r] = static_cast<int>(m);
  std::vector<double> payloads;
  for (size_t r : rows) payloads.push_back(d.motions[motion_of[r]].payload_kg);
  std::sort(payloads.begin(), payloads.end());
  payloads.erase(std::unique(payloads.begin(), payloads.end()), payloads.end());
  const size_t interior = payloads.size() > 2 ? payloads.size() - 2 : 0;
  const int k_by_payload = o.calibrate_folds > 0 ? o.calibrate_folds : static_cast<int>(interior);
  const size_t most_held_out = k_by_payload > 0 ? (interior + k_by_payload - 1) / k_by_payload : interior;
  const bool by_payload = o.calibrate_by_payload && k_by_payload >= 2 && interior >= static_cast<size_t>(k_by_payload) &&
                          payloads.size() - most_held_out >= static_cast<size_t>(o.calibrate_min_fit_payloads);
  const int k = by_payload ? k_by_payload : (o.calibrate_folds > 0 ? o.calibrate_folds : 3);
  std::vector<std::vector<size_t>> folds(k);
  for (size_t r : rows) {
    const int m = motion_of[r];
    if (!by_payload) {
      folds[m % k].push_back(r);
      continue;
    }
    const size_t i = std::lower_bound(payloads.begin(), payloads.end(), d.motions[m].payload_kg) - payloads.begin();
    if (i > 0 && i + 1 < payloads.size()) folds[(i - 1) % k].push_back(r);
  }
  return folds;
}

double PinballLoss::value(double zhat, double z) const {
  return z >= zhat ? tau * (z - zhat) : (1 - tau) * (zhat - z);
}

double PinballLoss::gradient(double zhat, double z) const { return z > zhat ? -tau : 1 - tau; }

double ConservativeLoss::value(double zhat, double z) const {
  return (z - zhat) * (z - zhat) + alpha * std::exp(gamma * (zhat * zhat - z * z));
}

void ConservativeLoss::derivatives(double zhat, double z, double* gradient, double* hessian) const {
  const double e = alpha * std::exp(gamma * (zhat * zhat - z * z));
  *gradient = -2.0 * (z - zhat) + 2.0 * gamma * zhat * e;
  *hessian = 2.0 + e * (2.0 * gamma + 4.0 * gamma * gamma * zhat * zhat);
}

bool TrainingOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (rf_trees < 1) return fail("rf_trees: expected >= 1, got " + std::to_string(rf_trees));
  if (rf_depth < 1) return fail("rf_depth: expected >= 1, got " + std::to_string(rf_depth));
  if (!(rf_subsample > 0 && rf_subsample <= 1)) return fail("rf_subsample: expected 0 < share <= 1");
  if (!(rf_colsample > 0 && rf_colsample <= 1)) return fail("rf_colsample: expected 0 < share <= 1");
  if (rf_min_rows < 1) return fail("rf_min_rows: expected >= 1, got " + std::to_string(rf_min_rows));
  if (xgb_rounds < 1) return fail("xgb_rounds: expected >= 1, got " + std::to_string(xgb_rounds));
  if (xgb_depth < 1) return fail("xgb_depth: expected >= 1, got " + std::to_string(xgb_depth));
  if (!(xgb_eta > 0 && xgb_eta <= 1)) return fail("xgb_eta: expected 0 < eta <= 1");
  if (!(alpha >= 0 && std::isfinite(alpha))) return fail("alpha: expected >= 0, got " + number(alpha));
  if (!(gamma >= 0 && gamma <= 50)) return fail("gamma: expected 0..50, got " + number(gamma));
  if (threads < 0) return fail("threads: expected >= 0 (0 = all cores)");
  if (!(calibrate_share >= 0 && calibrate_share < 1)) return fail("calibrate_share: expected 0 (off) .. < 1");
  if (calibrate_share > 0 && (calibrate_folds < 0 || calibrate_folds == 1))
    return fail("calibrate_folds: expected 0 (one per payload) or >= 2, got " + std::to_string(calibrate_folds));
  if (scale_rounds < 0) return fail("scale_rounds: expected >= 0 (0 = one margin per quantity)");
  if (scale_depth < 1) return fail("scale_depth: expected >= 1, got " + std::to_string(scale_depth));
  if (!(scale_quantile >= 0 && scale_quantile < 1)) return fail("scale_quantile: expected 0 (off) .. < 1");
  return true;
}

std::string TrainingOptions::describe(ModelKind kind) const {
  std::ostringstream s;
  switch (kind) {
    case ModelKind::kLinear: s << "least squares, minimum norm"; break;
    case ModelKind::kRandomForest:
      s << "trees " << rf_trees << " depth " << rf_depth << " subsample " << rf_subsample << " colsample "
        << rf_colsample << " min rows " << rf_min_rows << " seed " << seed;
      break;
    case ModelKind::kXgb:
    case ModelKind::kXgbConservative:
      s << "rounds " << xgb_rounds << " depth " << xgb_depth << " eta " << xgb_eta << " seed " << seed;
      if (kind == ModelKind::kXgbConservative)
        s << " alpha " << alpha << " gamma " << gamma << " calibrated share " << calibrate_share << " folds "
          << (calibrate_folds > 0 ? std::to_string(calibrate_folds) : "one per payload")
          << (calibrate_by_payload ? " by payload" : " by motion") << " keeping "
          << calibrate_min_fit_payloads << " payloads scale rounds "
          << scale_rounds << " depth " << scale_depth << " quantile " << scale_quantile;
      break;
  }
  return s.str();
}

std::unique_ptr<BoundsPredictor> train_predictor(ModelKind kind, const Dataset& dataset,
                                                 const std::vector<size_t>& rows, const TrainingOptions& options,
                                                 TrainingReport* report) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("training options: " + why);
  if (rows.empty()) throw std::invalid_argument("training: no rows");
  for (size_t r : rows)
    if (r >= dataset.x.size())
      throw std::invalid_argument("training: row " + std::to_string(r) + " outside the dataset of " +
                                  std::to_string(dataset.x.size()));
  const auto t0 = std::chrono::steady_clock::now();
  ModelInfo info = base_info(kind, dataset, rows, options);
  Calibration c;
  if (kind == ModelKind::kXgbConservative && options.calibrate_share > 0) {
    c = calibrate(dataset, rows, options, info.target_scale);
    info.margin = c.margin;
    info.margin_scale = c.margin_scale;
  }
  std::unique_ptr<BoundsPredictor> model =
      kind == ModelKind::kLinear ? make_linear_predictor(std::move(info), fit_linear(dataset, rows))
                                 : train_trees(std::move(info), dataset, rows, options, report, std::move(c.scale));
  if (report) report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return model;
}

namespace {

// Sums of one quantity's errors over rows; finish() turns them into QuantityErrors.
struct ErrorSums {
  QuantityErrors e;
  size_t rows = 0, conservative = 0;
  void add(double bound, double truth) {
    const double err = std::abs(bound - truth);
    e.max_err = std::max(e.max_err, err);
    e.mae += err;
    e.largest = std::max(e.largest, std::abs(truth));
    conservative += bound * bound <= truth * truth;
    ++rows;
  }
  QuantityErrors finish() const {
    QuantityErrors out = e;
    if (rows == 0) return out;
    out.mae /= rows;
    const double ref = out.largest > 0 ? out.largest : 1.0;
    out.max_err_pct = 100 * out.max_err / ref;
    out.mae_pct = 100 * out.mae / ref;
    out.conservative_share = static_cast<double>(conservative) / rows;
    return out;
  }
};

[[noreturn]] void non_finite_row(const Dataset& d, size_t r) {
  throw std::runtime_error("evaluate: row " + std::to_string(r) + " of " + d.motions.front().file +
                           "'s dataset has a non-finite feature");
}

}  // namespace

SplitErrors evaluate_predictor(const BoundsPredictor& model, const Dataset& d, const std::vector<size_t>& rows) {
  SplitErrors out;
  out.rows = rows.size();
  std::array<ErrorSums, kQuantities> sums;
  for (size_t r : rows) {
    Bounds b;
    if (model.predict(d.x[r], &b) != Status::kOk) non_finite_row(d, r);
    for (int q = 0; q < kQuantities; ++q) sums[q].add(b.value[q], d.y[r][q] / d.factor[r]);
  }
  for (int q = 0; q < kQuantities; ++q) out.quantity[q] = sums[q].finish();
  return out;
}

MarginAtShare margin_at_share(const BoundsPredictor& model, const Dataset& d, const std::vector<size_t>& rows,
                              double share) {
  if (!(share > 0 && share <= 1)) throw std::invalid_argument("margin_at_share: expected 0 < share <= 1");
  const size_t n = rows.size();
  std::vector<std::array<double, kQuantities>> unshrunk(n), margin(n);
  for (size_t i = 0; i < n; ++i) {
    for (double value : d.x[rows[i]])
      if (!std::isfinite(value)) non_finite_row(d, rows[i]);
    model.predict_unshrunk(d.x[rows[i]], &unshrunk[i], &margin[i]);
  }
  MarginAtShare out;
  out.errors.rows = n;
  for (int q = 0; q < kQuantities; ++q) {
    auto errors = [&](double factor) {
      ErrorSums sums;
      for (size_t i = 0; i < n; ++i) {
        const double u = unshrunk[i][q];
        const double z = std::copysign(std::max(0.0, std::abs(u) - factor * margin[i][q]), u);
        sums.add(z / d.factor[rows[i]], d.y[rows[i]][q] / d.factor[rows[i]]);
      }
      return sums.finish();
    };
    bool any_margin = false;
    for (size_t i = 0; i < n; ++i) any_margin |= margin[i][q] > 0;
    double lo = 0, hi = 1;
    // A larger factor never makes a row less conservative; past the largest
    // |unshrunk| / margin every prediction with a margin is 0.
    while (any_margin && errors(hi).conservative_share < share && hi < 1e12) hi *= 2;
    for (int step = 0; any_margin && step < 60; ++step) {
      const double mid = 0.5 * (lo + hi);
      (errors(mid).conservative_share >= share ? hi : lo) = mid;
    }
    out.factor[q] = any_margin ? hi : 0;
    out.errors.quantity[q] = errors(out.factor[q]);
  }
  return out;
}

SplitErrors cross_validate(ModelKind kind, const Dataset& d, int folds, const TrainingOptions& options,
                           bool by_payload) {
  SplitErrors mean;
  std::vector<size_t> train, validate;
  TrainingOptions split = options;
  split.calibrate_folds = folds;
  split.calibrate_by_payload = true;
  split.calibrate_min_fit_payloads = 3;  // what is validated is the model's own fit, its calibration keeps the floor
  const std::vector<size_t> all = d.rows(false);
  const std::vector<std::vector<size_t>> payload_folds =
      by_payload ? calibration_folds(d, all, split) : std::vector<std::vector<size_t>>{};
  for (int f = 0; f < folds; ++f) {
    if (by_payload) {
      validate = payload_folds[f];
      std::vector<char> out(d.x.size(), 0);
      for (size_t r : validate) out[r] = 1;
      train.clear();
      for (size_t r : all)
        if (!out[r]) train.push_back(r);
    } else {
      d.fold(f, folds, &train, &validate);
    }
    if (train.empty() || validate.empty())
      throw std::invalid_argument("cross-validation: " + std::to_string(folds) + " folds leave one empty");
    const SplitErrors e = evaluate_predictor(*train_predictor(kind, d, train, options), d, validate);
    mean.rows += e.rows;
    for (int q = 0; q < kQuantities; ++q) {
      QuantityErrors& m = mean.quantity[q];
      const QuantityErrors& x = e.quantity[q];
      m.max_err = std::max(m.max_err, x.max_err);
      m.max_err_pct = std::max(m.max_err_pct, x.max_err_pct);
      m.mae += x.mae / folds;
      m.mae_pct += x.mae_pct / folds;
      m.largest = std::max(m.largest, x.largest);
      m.conservative_share += x.conservative_share / folds;
    }
  }
  return mean;
}

}  // namespace twin::limiter
