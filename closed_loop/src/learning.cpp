#include "twin/closed_loop/learning.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <thread>
#include <utility>

#include "twin/closed_loop/campaign.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/models/robot.hpp"

namespace twin::closed_loop {
namespace fs = std::filesystem;
using nlohmann::json;

DeriveMethod parse_derive_method(const std::string& text) {
  if (text == "ffd") return DeriveMethod::kForward;
  if (text == "bfd") return DeriveMethod::kBackward;
  if (text == "kalman") return DeriveMethod::kKalman;
  throw std::invalid_argument("--method: expected ffd, bfd or kalman, got \"" + text + "\"");
}

const char* to_string(DeriveMethod method) {
  switch (method) {
    case DeriveMethod::kForward: return "ffd";
    case DeriveMethod::kBackward: return "bfd";
    case DeriveMethod::kKalman: return "kalman";
  }
  return "?";
}

json derive_profile(const DeriveOptions& o) {
  limiter::DerivationOptions derivation = o.derivation;
  derivation.difference = o.method == DeriveMethod::kBackward ? limiter::Difference::kBackward : limiter::Difference::kForward;
  const limiter::Recording r = limiter::read_recording(o.in);
  const std::vector<int> axes = sim::parse_joints(o.joints.empty() ? r.meta.joints : o.joints);
  std::vector<limiter::Derivatives> d;
  for (int axis : axes) {
    std::vector<double> q(r.position_kuka.size());
    for (size_t k = 0; k < q.size(); ++k) q[k] = r.position_kuka[k][axis];
    d.push_back(o.method == DeriveMethod::kKalman ? limiter::derive_kalman(q, r.meta.dt_s, o.kalman)
                                                  : limiter::derive(q, r.meta.dt_s, derivation));
  }
  std::string text = "# twin-profile 1\n# source: " + fs::path(o.in).filename().string() + "\n# method: " +
                     to_string(o.method) + "\n# units: KUKA (deg or mm, per s^n)\ntime_s";
  for (int axis : axes)
    for (const char* q : {"", "_v", "_a", "_j"}) text += std::string(",") + models::axis_name(axis) + q;
  text += '\n';
  char buf[64];
  for (size_t k = 0; k < r.time_s.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.3f", r.time_s[k]);
    text += buf;
    for (size_t i = 0; i < axes.size(); ++i) {
      const auto field = [&](const char* q) {
        return [&, q] { return "sample " + std::to_string(k + 1) + ": " + models::axis_name(axes[i]) + q; };
      };
      limiter::check_finite_output(o.out, d[i].v[k], field("_v"));
      limiter::check_finite_output(o.out, d[i].a[k], field("_a"));
      limiter::check_finite_output(o.out, d[i].j[k], field("_j"));
      std::snprintf(buf, sizeof buf, ",%.6f,%.6f,%.5f,%.4f", r.position_kuka[k][axes[i]], d[i].v[k], d[i].a[k],
                    d[i].j[k]);
      text += buf;
    }
    text += '\n';
  }
  limiter::write_file_atomically(o.out, text);
  json peaks = json::object();
  for (size_t i = 0; i < axes.size(); ++i) {
    double v = 0, a = 0, j = 0;
    for (size_t k = 0; k < r.time_s.size(); ++k) {
      v = std::max(v, std::abs(d[i].v[k]));
      a = std::max(a, std::abs(d[i].a[k]));
      j = std::max(j, std::abs(d[i].j[k]));
    }
    peaks[models::axis_name(axes[i])] = {{"max_abs_v", v}, {"max_abs_a", a}, {"max_abs_j", j}};
  }
  return {{"file", o.out}, {"method", to_string(o.method)}, {"samples", r.time_s.size()}, {"axes", peaks}};
}

json train_models(const LearningOptions& o, int cv_folds, const std::function<void(const TrainedAxis&)>& on_axis) {
  if (cv_folds == 1 || cv_folds < 0)
    throw std::invalid_argument("--cv: expected 0 (off) or k >= 2, got " + std::to_string(cv_folds));
  const std::vector<limiter::ModelKind> kinds = parse_model_kinds(o.models);
  const std::vector<std::string> data = o.data_dirs();
  json out = {{"data", o.data_label()}, {"model", o.model}, {"axes", json::object()}};
  for (int axis : sim::parse_joints(o.joints)) {
    const limiter::Dataset d = limiter::build_dataset(data, axis, o.dataset_options());
    TrainedAxis trained{axis, d.rows(false).size(), {{"dataset_hash", d.hash}, {"rows", d.x.size()}, {"motions", d.motions.size()}}};
    std::map<limiter::ModelKind, limiter::SplitErrors> cv;
    for (limiter::ModelKind kind : kinds) {
      double seconds = 0;
      o.train_and_save(kind, d, &seconds);
      json m = {{"seconds", seconds}, {"file", limiter::model_path(o.model, kind, axis)}};
      if (cv_folds >= 2) {
        const limiter::SplitErrors& e = cv[kind] = limiter::cross_validate(kind, d, cv_folds, o.training, o.cv_by_payload);
        m["cv_folds_by"] = o.cv_by_payload ? "payload" : "motion";
        for (int q = 0; q < limiter::kQuantities; ++q) {
          m["cv_mae_pct"][limiter::quantity_name(q)] = e.quantity[q].mae_pct;
          m["cv_conservative_share"][limiter::quantity_name(q)] = e.quantity[q].conservative_share;
        }
      }
      trained.json[limiter::to_string(kind)] = m;
    }
    // The measure of a conservative model's cost: its MAE over the
    // squared-error model's, on the same folds.
    if (cv.count(limiter::ModelKind::kXgb) && cv.count(limiter::ModelKind::kXgbConservative))
      for (int q = 0; q < limiter::kQuantities; ++q)
        trained.json["xgb_conservative"]["cv_mae_over_xgb"][limiter::quantity_name(q)] =
            cv[limiter::ModelKind::kXgbConservative].quantity[q].mae / cv[limiter::ModelKind::kXgb].quantity[q].mae;
    trained.json["envelope"] = {{"file", o.save_envelope(d)}};
    if (on_axis) on_axis(trained);
    out["axes"][models::axis_name(axis)] = trained.json;
  }
  return out;
}

EnvelopeErrors envelope_errors(const limiter::EnvelopeModel& model, const limiter::Dataset& d,
                               const limiter::EnvelopeData& data, bool test) {
  EnvelopeErrors out;
  for (int t = 0; t < limiter::kEnvelopeTargets; ++t) {
    double max_err = 0, sum = 0, largest = 0;
    size_t n = 0;
    for (size_t m = 0; m < d.motions.size(); ++m) {
      // A motion that never dwells at a peak did not reach that limit: no truth.
      if (data.test[m] != test || !data.plateau[m][t]) continue;
      limiter::Envelope e;
      if (model.predict(d.motions[m].context, &e) != limiter::Status::kOk) e.peak[t] = 0;
      const double err = std::abs(e.peak[t] - data.peaks[m][t]);
      max_err = std::max(max_err, err);
      sum += err;
      largest = std::max(largest, data.peaks[m][t]);
      ++n;
    }
    const double ref = largest > 0 ? largest : 1;
    out[t] = {max_err, 100 * max_err / ref, n ? sum / n : 0, n ? 100 * sum / n / ref : 0, n};
  }
  return out;
}

json envelope_errors_json(const EnvelopeErrors& errors) {
  json out;
  for (int t = 0; t < limiter::kEnvelopeTargets; ++t) {
    const PeakErrors& e = errors[t];
    out[limiter::envelope_target_name(t)] = {{"max_err", e.max_err}, {"max_err_pct", e.max_err_pct},
                                             {"mae", e.mae}, {"mae_pct", e.mae_pct}, {"motions", e.motions}};
  }
  return out;
}

namespace {

json errors_json(const limiter::QuantityErrors& e) {
  return {{"max_err", e.max_err}, {"max_err_pct", e.max_err_pct}, {"mae", e.mae},
          {"mae_pct", e.mae_pct}, {"largest", e.largest}, {"conservative_share", e.conservative_share}};
}

}  // namespace

json evaluate_models(const LearningOptions& o, const std::string& predictions_dir,
                     const std::function<void(const AxisEvaluation&)>& on_axis) {
  const std::vector<limiter::ModelKind> kinds = parse_model_kinds(o.models);
  const std::vector<std::string> data = o.recorded_data_dirs();
  const std::vector<std::string> test_data = o.test_data.empty() ? data : recordings_folders(o.test_data, "--test-data");
  limiter::DatasetOptions test_options = o.dataset_options();
  test_options.all_test = !o.test_data.empty();
  json out = {{"models", json::object()}};
  if (!o.test_data.empty()) out["test_data"] = o.test_data;
  for (int axis : sim::parse_joints(o.joints)) {
    const limiter::Dataset d = limiter::build_dataset(data, axis, o.dataset_options());
    // The models' freshness is the training data's; the scores are the held-out data's.
    const limiter::Dataset t = o.test_data.empty() ? limiter::Dataset() : limiter::build_dataset(test_data, axis, test_options);
    const limiter::Dataset& test = o.test_data.empty() ? d : t;
    AxisEvaluation evaluation;
    evaluation.axis = axis;
    for (limiter::ModelKind kind : kinds) {
      const std::unique_ptr<limiter::BoundsPredictor> model = require_predictor(o, kind, d);
      ModelErrors& e = evaluation.models.emplace_back();
      e.kind = kind;
      e.train = limiter::evaluate_predictor(*model, d, d.rows(false));
      e.test = limiter::evaluate_predictor(*model, test, test.rows(true));
      json& m = out["models"][limiter::to_string(kind)][models::axis_name(axis)];
      for (int q = 0; q < limiter::kQuantities; ++q) {
        m["train"][limiter::quantity_name(q)] = errors_json(e.train.quantity[q]);
        m["test"][limiter::quantity_name(q)] = errors_json(e.test.quantity[q]);
      }
      if (kind == limiter::ModelKind::kXgbConservative) {
        // The margin scaled to exactly the 99 % on the scored rows: the cost
        // of its shape alone, the calibration's k set aside.
        const limiter::MarginAtShare at = limiter::margin_at_share(*model, test, test.rows(true), 0.99);
        for (int q = 0; q < limiter::kQuantities; ++q) {
          json& x = m["test_at_99"][limiter::quantity_name(q)];
          x = errors_json(at.errors.quantity[q]);
          x["margin_factor"] = at.factor[q];
        }
      }
      if (!predictions_dir.empty()) write_predictions(predictions_dir, *model, test);
    }
    const limiter::EnvelopeModel envelope = require_envelope(o, d);
    evaluation.envelope_train = envelope_errors(envelope, d, limiter::envelope_data(d), false);
    evaluation.envelope_test = envelope_errors(envelope, test, limiter::envelope_data(test), true);
    out["envelope"][models::axis_name(axis)] = {{"train", envelope_errors_json(evaluation.envelope_train)},
                                                {"test", envelope_errors_json(evaluation.envelope_test)}};
    if (on_axis) on_axis(evaluation);
  }
  return out;
}

void write_predictions(const std::string& dir, const limiter::BoundsPredictor& model, const limiter::Dataset& d) {
  const fs::path folder = fs::path(dir) / limiter::to_string(model.info().kind) / models::axis_name(d.axis);
  fs::create_directories(folder);
  std::map<std::string, int> count;
  for (const limiter::DatasetMotion& m : d.motions) {
    if (!m.test) continue;
    const std::string stem = fs::path(m.file).stem().string();
    const std::string path = (folder / (stem + "_" + std::to_string(count[stem]++) + ".csv")).string();
    std::string text = "# twin-predictions 1\n# recording: " + fs::path(m.file).filename().string() +
                       "\nsample,progress,v,v_pred,a,a_pred,j,j_pred\n";
    char buf[256];
    for (size_t r = m.begin; r < m.end; ++r) {
      limiter::Bounds b;
      if (model.predict(d.x[r], &b) != limiter::Status::kOk)
        throw std::runtime_error(path + ": sample " + std::to_string(r - m.begin) + " of " + m.file +
                                 ": a non-finite feature; this file not written");
      const double n = d.factor[r];
      // A broken model's NaN would be read back as a value: refused before the one write.
      for (int q = 0; q < limiter::kQuantities; ++q)
        limiter::check_finite_output(path, b.value[q], [&] {
          return "sample " + std::to_string(r - m.begin) + " " + limiter::quantity_name(q) + "_pred";
        });
      std::snprintf(buf, sizeof buf, "%zu,%.6f,%.6f,%.6f,%.5f,%.5f,%.4f,%.4f\n", r - m.begin, d.x[r][3], d.y[r][0] / n,
                    b.value[0], d.y[r][1] / n, b.value[1], d.y[r][2] / n, b.value[2]);
      text += buf;
    }
    limiter::write_file_atomically(path, text);
  }
}

namespace {

// A folder given, or the default one recorded where missing.
std::string coverage_folder(const std::string& given, const char* fallback, GridKind kind, const char* option,
                            const std::vector<int>& axes) {
  if (!given.empty()) {
    if (!fs::is_directory(given)) throw std::invalid_argument(std::string(option) + ": " + given + " is not a folder");
    return given;
  }
  record_grid(fallback, axes, 1, default_jobs(), kind);
  return fallback;
}

}  // namespace

json coverage(const CoverageOptions& o, const std::function<void(const CoverageRow&)>& on_row) {
  const std::vector<int> axes = sim::parse_joints(o.joints);
  const std::string grid = coverage_folder(o.grid, kDefaultData, GridKind::kThesis, "--grid", axes);
  const std::string extended = coverage_folder(o.extended, kDefaultExtended, GridKind::kExtended, "--extended", axes);
  json out = {{"grid", grid}, {"extended", extended}, {"axes", json::object()}};
  for (int axis : axes) {
    const limiter::Dataset thesis = limiter::build_dataset(grid, axis);
    const limiter::Dataset both = limiter::build_dataset(std::vector<std::string>{grid, extended}, axis);
    const limiter::Dataset off = limiter::build_dataset(extended, axis);
    const std::vector<size_t> held_out = off.rows(true);
    json& a = out["axes"][models::axis_name(axis)];
    for (const auto& [label, d] : {std::pair<const char*, const limiter::Dataset*>{"thesis", &thesis},
                                   std::pair<const char*, const limiter::Dataset*>{"extended", &both}}) {
      CoverageRow row;
      row.axis = axis;
      row.label = label;
      const auto xgb = limiter::train_predictor(limiter::ModelKind::kXgb, *d, d->rows(false), o.training);
      row.off_profile = limiter::evaluate_predictor(*xgb, off, held_out);
      row.on_profile = limiter::evaluate_predictor(*xgb, thesis, thesis.rows(true));
      for (int q = 0; q < limiter::kQuantities; ++q) {
        a[label]["xgb_off_profile_mae_pct"][limiter::quantity_name(q)] = row.off_profile.quantity[q].mae_pct;
        a[label]["xgb_grid_test_mae_pct"][limiter::quantity_name(q)] = row.on_profile.quantity[q].mae_pct;
      }
      const limiter::EnvelopeModel envelope = limiter::EnvelopeModel::train(*d);
      row.envelope_off_profile = envelope_errors(envelope, off, limiter::envelope_data(off), true);
      a[label]["envelope_off_profile"] = envelope_errors_json(row.envelope_off_profile);
      if (on_row) on_row(row);
    }
  }
  return out;
}

}  // namespace twin::closed_loop
