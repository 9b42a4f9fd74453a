// Training the bounds predictors of bounds_predictor.hpp on a dataset.
//
// Linear: Eigen least squares (minimum norm, so constant features such as a CoM
// that never changes get no weight). The tree ensembles go through XGBoost's C
// API: random forest = one round of `rf_trees` parallel trees on row subsamples;
// XGBoost = boosted trees with squared error; conservative XGBoost = the same
// trees boosted on the gradient and hessian of eq. 3-3 (ConservativeLoss) passed
// in through XGBoosterBoostOneIter. Targets are divided by their largest |value|
// in the training rows first, so alpha and gamma do not depend on the units.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/dataset.hpp"

namespace twin::limiter {

// Thesis eq. 3-3 on one scaled target z and its prediction zhat:
//   Phi(zhat, z) = (z - zhat)^2 + alpha * exp(gamma * (zhat^2 - z^2)).
// With E = exp(gamma * (zhat^2 - z^2)), dE/dzhat = 2 gamma zhat E, so
//   dPhi/dzhat   = -2 (z - zhat) + 2 alpha gamma zhat E
//   d2Phi/dzhat2 = 2 + alpha E (2 gamma + 4 gamma^2 zhat^2)
// The hessian is > 0 for alpha, gamma >= 0, which boosting's Newton step needs.
// alpha = 0 is the plain squared error (up to the factor 2 XGBoost leaves out).
struct ConservativeLoss {
  double alpha = 0;
  double gamma = 0;
  double value(double zhat, double z) const;
  void derivatives(double zhat, double z, double* gradient, double* hessian) const;
};

// The tau-quantile's loss (pinball): tau (z - zhat) where z lies above zhat,
// (1 - tau) (zhat - z) below; over a set of z it is least at their tau-quantile.
// Its hessian is 0 wherever it exists, so boosting it takes a constant one.
struct PinballLoss {
  double tau = 0.5;
  double value(double zhat, double z) const;
  double gradient(double zhat, double z) const;  // d/dzhat, one-sided at z = zhat
};

struct TrainingOptions {
  // Random forest (thesis: 70 trees, depth 25).
  int rf_trees = 70;
  int rf_depth = 25;
  double rf_subsample = 0.632;  // the share of distinct rows in a bootstrap sample
  double rf_colsample = 0.8;
  // Rows a leaf needs (XGBoost's min_child_weight, the hessian being 1 per row):
  // at 1, depth-25 trees split the residual's noise down to single samples, grow
  // to ~50k nodes each and double the prediction time for no accuracy.
  int rf_min_rows = 5;
  // Boosted trees.
  int xgb_rounds = 400;
  int xgb_depth = 10;
  double xgb_eta = 0.1;
  // Conservative objective, eq. 3-3.
  // alpha = 0 by default: on the twin's recordings the exponential term buys
  // conservativeness at 50-4000x the squared error's MAE, the calibrated margin
  // below at 1.5-8x (see README). gamma = 1.5, the thesis's Set 1.
  double alpha = 0.0;
  double gamma = 1.5;
  // Beyond eq. 3-3: after training, each prediction's magnitude is reduced by a
  // margin (never past zero), the smallest that makes `calibrate_share` of the
  // held-out predictions of a `calibrate_folds`-fold cross-validation of the
  // training rows conservative (0 = off). The objective alone cannot get there
  // near zero: where z is noise around 0, zhat^2 <= z^2 is a coin toss unless zhat
  // is 0, and the exponential term's pull vanishes with zhat.
  double calibrate_share = 0.995;
  // 0: by payload, one fold per interior payload (leave one out); by motion, 3.
  // Each held-out payload then sits in a gap twice the width of the one a new
  // payload between two recorded ones does; with 3 folds by payload (two or three
  // held out at once) the gaps were wider still and the test split's shares came
  // out at 99.5-100 % for the jerk at 2.9-5.1x xgb's MAE (README).
  int calibrate_folds = 0;
  // The folds hold out whole payloads (calibration_folds): the test split's
  // payloads are never in the fit, and folds by motion, whose held-out motions
  // have siblings at the same payload in the fit, found 99.5 % where the test
  // split then had 96.5 %. False: folds by motion, as before.
  bool calibrate_by_payload = true;
  // Folds by payload only while every fit keeps this many payloads: the tool's
  // inertia and CoM are functions of the payload, so on few the linear base under
  // the trees fits them exactly and runs off between them (inside a cross-
  // validation by payload, a fit on 0, 56, 126 and 176 kg predicted v 1781 target
  // scales at 36 kg, where it is 0.002, and every margin followed; fits on six of
  // the grid's payloads, one held out, made v's MAE 5,000-63,000x xgb's).
  int calibrate_min_fit_payloads = 7;
  // The margin follows the error's local size: k * (floor + s(x)), s a second
  // boosted model per quantity of the held-out |zhat - z| (`scale_rounds` rounds
  // of depth `scale_depth`; 0 rounds = one margin per quantity, as before). A
  // margin that fits the largest errors (jerk where a phase changes) is 5-10x too
  // much where they are small (cruise).
  int scale_rounds = 60;
  int scale_depth = 6;
  // > 0: s is instead a pinball-loss model of that quantile of the reduction a
  // row needs, max(0, |zhat| - |z|), which follows the tail where the errors'
  // mean does not (v's errors are heavy-tailed within each phase).
  double scale_quantile = 0.9;
  int threads = 0;  // 0 = all cores
  std::uint64_t seed = 1;
  bool IsValid(std::string* why) const;
  std::string describe(ModelKind kind) const;  // the parameters that matter for `kind`
};

// What training saw, for reports and tests.
struct TrainingReport {
  double seconds = 0;
  // XGBoost's own prediction (its margin, scaled units) of each training row: what
  // our flat evaluator must reproduce. Filled for tree ensembles only.
  std::array<std::vector<float>, kQuantities> library_margin;
};

// Trains one model on `rows` of `dataset`. Throws std::invalid_argument on bad
// options or no rows, std::runtime_error with XGBoost's message if it fails.
std::unique_ptr<BoundsPredictor> train_predictor(ModelKind kind, const Dataset& dataset,
                                                 const std::vector<size_t>& rows, const TrainingOptions& options,
                                                 TrainingReport* report = nullptr);

// Prediction errors on some rows, in bound units (transform undone): thesis tables
// 3-3..3-5. Percentages are of the largest |value| of that quantity in the rows.
struct QuantityErrors {
  double max_err = 0, max_err_pct = 0, mae = 0, mae_pct = 0;
  double largest = 0;             // the percentages' reference
  double conservative_share = 0;  // share of rows with zhat^2 <= z^2
};
struct SplitErrors {
  std::array<QuantityErrors, kQuantities> quantity;
  size_t rows = 0;
};
SplitErrors evaluate_predictor(const BoundsPredictor& model, const Dataset& dataset, const std::vector<size_t>& rows);

// A margin's cost with its calibration set aside: the factor on every row's
// margin (predict_unshrunk) that makes exactly `share` of `rows` conservative,
// the smallest such by bisection, and the errors with it. On the test split it
// says how much of a conservative model's cost over xgb is its calibrated k
// (which held-out payloads set) and how much the margin's shape. A quantity
// without a margin keeps factor 0 and its plain errors.
struct MarginAtShare {
  std::array<double, kQuantities> factor{};
  SplitErrors errors;
};
MarginAtShare margin_at_share(const BoundsPredictor& model, const Dataset& dataset, const std::vector<size_t>& rows,
                              double share);

// k-fold cross-validation on the train split: the mean of each fold's validation
// errors. Folds by motion (Dataset::fold) keep siblings of every held-out motion,
// at its payload, in the fit; folds by payload (calibration_folds) do not, as the
// test split does not, so the two tell how much of a shift is the payload's.
SplitErrors cross_validate(ModelKind kind, const Dataset& dataset, int folds, const TrainingOptions& options,
                           bool by_payload = false);

// The held-out rows of each calibration fold of `rows`. By payload: the distinct
// payloads but the lightest and the heaviest, in turn (the i-th to fold i mod
// folds), each fold holding out every row at its payloads; the two extremes stay
// in every fit, since the test split's payloads lie between others and
// extrapolation would calibrate for what it never asks. When a fold's fit would
// keep fewer than calibrate_min_fit_payloads payloads, or by motion: whole motions, motion m
// to fold m mod folds.
// (TrainingOptions::calibrate_min_fit_payloads says why).
std::vector<std::vector<size_t>> calibration_folds(const Dataset& dataset, const std::vector<size_t>& rows,
                                                   const TrainingOptions& options);

}  // namespace twin::limiter
