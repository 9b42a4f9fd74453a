// The learned Limiter's workflow as `twin derive`, `train`, `evaluate` and
// `coverage` run it: profiles of a recording (thesis section 2-2), the models
// trained into the store (model_store.hpp), their errors (thesis tables
// 3-3..3-5), and the thesis grid against the extended set. Each returns what a
// command prints; a callback per axis lets it print as the work goes.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "twin/closed_loop/model_store.hpp"
#include "twin/limiter/derivation.hpp"
#include "twin/limiter/training.hpp"

namespace twin::closed_loop {

// --- derive ---
enum class DeriveMethod { kForward, kBackward, kKalman };  // ffd, bfd (+ Butterworth), kalman
DeriveMethod parse_derive_method(const std::string& text);  // throws naming --method
const char* to_string(DeriveMethod method);
struct DeriveOptions {
  std::string in, out;
  std::string joints;  // "" = the recording's moving axes
  DeriveMethod method = DeriveMethod::kForward;
  limiter::DerivationOptions derivation;  // its difference is set from `method`
  limiter::KalmanOptions kalman;
};
// Writes the profile (CSV: time_s, then q, v, a, j per axis) atomically; returns
// {file, method, samples, axes: {AXIS: {max_abs_v, max_abs_a, max_abs_j}}}.
nlohmann::json derive_profile(const DeriveOptions& options);

// --- train ---
// Per axis: {dataset_hash, rows, motions, <kind>: {seconds, file[, cv_folds_by, cv_mae_pct,
// cv_conservative_share]}, envelope: {file}}; with --cv, xgb and xgb_conservative,
// xgb_conservative.cv_mae_over_xgb.
struct TrainedAxis {
  int axis = 0;
  size_t train_rows = 0;
  nlohmann::json json;
};
// Trains `options.models` and the envelope of every axis into options.model;
// `cv_folds` >= 2 also cross-validates. Returns {data, model, axes: {AXIS: ...}}.
nlohmann::json train_models(const LearningOptions& options, int cv_folds,
                            const std::function<void(const TrainedAxis&)>& on_axis = {});

// --- evaluate ---
// One peak's errors over the motions that dwell at it: max error and MAE (KUKA
// units) and both as % of the split's largest peak.
struct PeakErrors {
  double max_err = 0, max_err_pct = 0, mae = 0, mae_pct = 0;
  size_t motions = 0;
};
using EnvelopeErrors = std::array<PeakErrors, limiter::kEnvelopeTargets>;
EnvelopeErrors envelope_errors(const limiter::EnvelopeModel& model, const limiter::Dataset& dataset,
                               const limiter::EnvelopeData& data, bool test);
nlohmann::json envelope_errors_json(const EnvelopeErrors& errors);
struct ModelErrors {
  limiter::ModelKind kind = limiter::ModelKind::kLinear;
  limiter::SplitErrors train, test;
};
struct AxisEvaluation {
  int axis = 0;
  std::vector<ModelErrors> models;
  EnvelopeErrors envelope_train, envelope_test;
};
// The saved models of every axis (refused in one line when missing or stale:
// evaluating never trains) on their dataset's splits, or with options.test_data
// "test" on every motion of those recordings instead; with `predictions_dir`
// also write_predictions() of each. Returns {models: {kind: {AXIS: {train,
// test}}}, envelope: {AXIS: {train, test}}[, test_data]}.
nlohmann::json evaluate_models(const LearningOptions& options, const std::string& predictions_dir,
                               const std::function<void(const AxisEvaluation&)>& on_axis = {});

// Truth against prediction, one CSV per test motion of `dataset`, into
// DIR/<model>/<AXIS>/<recording>_<n>.csv (thesis figures 3-3..3-7).
void write_predictions(const std::string& dir, const limiter::BoundsPredictor& model, const limiter::Dataset& dataset);

// --- coverage ---
struct CoverageOptions {
  std::string grid, extended;  // "" = the defaults, recorded where missing
  std::string joints = "A1,A2,A3,A4,A5,A6,E1";
  limiter::TrainingOptions training;
};
// XGBoost and the envelope, trained on the thesis set and on both sets, on the
// extended set's held-out motions (and XGBoost on the grid's test split).
struct CoverageRow {
  int axis = 0;
  const char* label = "";  // "thesis", "extended"
  limiter::SplitErrors off_profile, on_profile;
  EnvelopeErrors envelope_off_profile;
};
// Returns {grid, extended, axes: {AXIS: {label: {xgb_off_profile_mae_pct,
// xgb_grid_test_mae_pct, envelope_off_profile}}}}.
nlohmann::json coverage(const CoverageOptions& options, const std::function<void(const CoverageRow&)>& on_row = {});

}  // namespace twin::closed_loop
