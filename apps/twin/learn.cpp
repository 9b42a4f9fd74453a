// twin derive, twin train, twin evaluate: the learned Limiter's workflow.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/training.hpp"

namespace twin::app {
namespace fs = std::filesystem;

namespace {

constexpr const char* kDefaultData = "data/grid";
constexpr const char* kDefaultExtended = "data/extended";

std::vector<limiter::ModelKind> parse_models(const std::string& text) {
  std::vector<limiter::ModelKind> kinds;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
    try {
      kinds.push_back(limiter::model_kind_from_string(item));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("--models: ") + e.what());
    }
  if (kinds.empty()) throw std::invalid_argument("--models: expected at least one model");
  return kinds;
}

}  // namespace

void add_learning_options(CLI::App* cmd, LearningOptions* o) {
  cmd->add_option("--data", o->data,
                  "recordings folders, DIR/<AXIS>/*.csv, comma-separated (default: the thesis grid, recorded on first use)");
  cmd->add_option("--model", o->model, "model folder, DIR/<model>/<AXIS>.json")->capture_default_str();
  cmd->add_option("--joint", o->joints, "axes")->capture_default_str();
  cmd->add_option("--models", o->models, "linear, rf, xgb, xgb_conservative (a list)")->capture_default_str();
  cmd->add_option("--alpha", o->training.alpha, "alpha of the conservative objective, eq. 3-3")->capture_default_str();
  cmd->add_option("--gamma", o->training.gamma, "gamma of the conservative objective, eq. 3-3")->capture_default_str();
  cmd->add_option("--envelope-alpha", o->envelope.alpha,
                  "alpha of eq. 3-3 in the envelope's fit of each peak (0 = least squares)")
      ->capture_default_str();
  cmd->add_option("--envelope-gamma", o->envelope.gamma, "gamma of eq. 3-3 in the envelope's fit")
      ->capture_default_str();
  cmd->add_option("--rounds", o->training.xgb_rounds, "boosting rounds (xgb, xgb_conservative)")->capture_default_str();
  cmd->add_option("--calibrate-share", o->training.calibrate_share,
                  "xgb_conservative: share of cross-validated predictions made conservative by a margin (0 = off)")
      ->capture_default_str();
  cmd->add_option("--depth", o->training.xgb_depth, "tree depth (xgb, xgb_conservative)")->capture_default_str();
  cmd->add_option("--eta", o->training.xgb_eta, "learning rate (xgb, xgb_conservative)")->capture_default_str();
  cmd->add_option("--seed", o->training.seed, "training seed (row and column sampling)")->capture_default_str();
  cmd->add_option("--threads", o->training.threads, "training threads (0 = all cores)")->capture_default_str();
  cmd->add_flag("--no-payload-transform", o->no_transform, "predict v, a, j instead of v * n_pw (eq. 3-2)");
}

std::vector<std::string> LearningOptions::data_dirs() const {
  if (!data.empty()) {
    std::vector<std::string> dirs;
    std::stringstream in(data);
    std::string dir;
    while (std::getline(in, dir, ',')) {
      if (!fs::is_directory(dir)) throw std::invalid_argument("--data: " + dir + " is not a folder");
      dirs.push_back(dir);
    }
    if (dirs.empty()) throw std::invalid_argument("--data: expected a folder");
    return dirs;
  }
  // The default dataset is recorded where missing (resumable, so a broken run heals).
  record_grid(kDefaultData, parse_joints(joints), 1, static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  return {kDefaultData};
}

std::string LearningOptions::data_label() const { return data.empty() ? kDefaultData : data; }

limiter::DatasetOptions LearningOptions::dataset_options() const {
  limiter::DatasetOptions d;
  d.payload_transform = !no_transform;
  return d;
}

std::unique_ptr<limiter::BoundsPredictor> LearningOptions::fresh_model(limiter::ModelKind kind,
                                                                      const limiter::Dataset& dataset) const {
  const std::string path = limiter::model_path(model, kind, dataset.axis);
  if (!fs::exists(path)) return nullptr;
  std::unique_ptr<limiter::BoundsPredictor> loaded;
  try {
    loaded = limiter::load_predictor(path, dataset.axis);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "twin: retraining, the cached model is not usable: %s\n", e.what());
    return nullptr;
  }
  const limiter::ModelInfo& i = loaded->info();
  if (i.dataset_hash != dataset.hash || i.training != training.describe(kind) ||
      i.payload_transform != dataset.options.payload_transform)
    return nullptr;
  return loaded;
}

std::string LearningOptions::save_envelope(const limiter::Dataset& dataset) const {
  const std::string path = limiter::envelope_path(model, dataset.axis);
  fs::create_directories(fs::path(path).parent_path());
  limiter::EnvelopeModel::train(dataset, envelope).save(path);
  return path;
}

std::unique_ptr<limiter::BoundsPredictor> LearningOptions::train_and_save(limiter::ModelKind kind,
                                                                         const limiter::Dataset& dataset,
                                                                         double* seconds) const {
  limiter::TrainingReport report;
  auto trained = limiter::train_predictor(kind, dataset, dataset.rows(false), training, &report);
  const std::string path = limiter::model_path(model, kind, dataset.axis);
  fs::create_directories(fs::path(path).parent_path());
  limiter::save_predictor(path, *trained);
  if (seconds) *seconds = report.seconds;
  return trained;
}

// Truth against prediction, one CSV per test motion (thesis figures 3-3..3-7).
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
      model.predict(d.x[r], &b);
      const double n = d.factor[r];
      std::snprintf(buf, sizeof buf, "%zu,%.6f,%.6f,%.6f,%.5f,%.5f,%.4f,%.4f\n", r - m.begin, d.x[r][3], d.y[r][0] / n,
                    b.value[0], d.y[r][1] / n, b.value[1], d.y[r][2] / n, b.value[2]);
      text += buf;
    }
    limiter::write_file_atomically(path, text);
  }
}

namespace {

nlohmann::json errors_json(const limiter::QuantityErrors& e) {
  return {{"max_err", e.max_err}, {"max_err_pct", e.max_err_pct}, {"mae", e.mae},
          {"mae_pct", e.mae_pct}, {"largest", e.largest}, {"conservative_share", e.conservative_share}};
}

void print_table(const char* model, int axis, const limiter::SplitErrors& train, const limiter::SplitErrors& test) {
  const char* u = models::is_linear(axis) ? "mm" : "deg";
  std::printf("\n%s, %s (train %zu rows, test %zu rows; %% of the largest |value| in the split)\n", model,
              models::axis_name(axis), train.rows, test.rows);
  std::printf("  %-4s %12s %9s %10s %8s | %12s %9s %10s %8s | %s\n", "", "max err", "max err%", "MAE", "MAE%",
              "max err", "max err%", "MAE", "MAE%", "conservative");
  static const char* units[] = {"/s", "/s^2", "/s^3"};
  for (int q = 0; q < limiter::kQuantities; ++q) {
    const auto& a = train.quantity[q];
    const auto& b = test.quantity[q];
    std::printf("  %-4s %12.4g %8.3f%% %10.4g %7.3f%% | %12.4g %8.3f%% %10.4g %7.3f%% | %6.2f%%   [%s%s]\n",
                limiter::quantity_name(q), a.max_err, a.max_err_pct, a.mae, a.mae_pct, b.max_err, b.max_err_pct, b.mae,
                b.mae_pct, 100 * b.conservative_share, u, units[q]);
  }
}


// Per peak: max error, MAE (KUKA units) and both as % of the split's largest peak.
nlohmann::json envelope_errors(const limiter::EnvelopeModel& model, const limiter::Dataset& d,
                               const limiter::EnvelopeData& data, bool test) {
  nlohmann::json out;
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
    out[limiter::envelope_target_name(t)] = {{"max_err", max_err}, {"max_err_pct", 100 * max_err / ref},
                                             {"mae", n ? sum / n : 0}, {"mae_pct", n ? 100 * sum / n / ref : 0},
                                             {"motions", n}};
  }
  return out;
}

void print_envelope(int axis, const nlohmann::json& e) {
  std::printf("\nenvelope, %s (limits per motion, scored on the motions that dwell at them)\n",
              models::axis_name(axis));
  for (int t = 0; t < limiter::kEnvelopeTargets; ++t) {
    const char* name = limiter::envelope_target_name(t);
    const auto& a = e["train"][name];
    const auto& b = e["test"][name];
    std::printf("  %-8s train max %7.3f%% MAE %7.3f%% (%2d) | test max %7.3f%% MAE %7.3f%% (%2d)\n", name,
                a["max_err_pct"].get<double>(), a["mae_pct"].get<double>(), a["motions"].get<int>(),
                b["max_err_pct"].get<double>(), b["mae_pct"].get<double>(), b["motions"].get<int>());
  }
}

}  // namespace

void register_learning(CLI::App& app) {
  {
    auto* cmd = app.add_subcommand("derive", "write the v, a, j profiles of a recording (thesis section 2-2)");
    struct Options {
      std::string in, out, joint, method = "ffd";
      limiter::DerivationOptions derivation;
      limiter::KalmanOptions kalman;
      bool json = false;
    };
    auto* o = new Options;
    cmd->add_option("--in", o->in, "recording (CSV)")->required();
    cmd->add_option("--out", o->out, "profile file (CSV: time_s, q, v, a, j per axis)")->required();
    cmd->add_option("--joint", o->joint, "axes to derive (default: the recording's moving axes)");
    cmd->add_option("--method", o->method, "ffd, bfd (finite differences + Butterworth) or kalman")
        ->capture_default_str();
    cmd->add_option("--order", o->derivation.order, "Butterworth order m (0 = no filter)")->capture_default_str();
    cmd->add_option("--cutoff", o->derivation.cutoff_hz, "Butterworth cut-off f0, Hz")->capture_default_str();
    cmd->add_option("--process-noise", o->kalman.process_noise, "Kalman: jerk noise variance per cycle")
        ->capture_default_str();
    cmd->add_option("--measurement-noise", o->kalman.measurement_noise, "Kalman: position noise variance")
        ->capture_default_str();
    cmd->add_flag("--json", o->json, "print one JSON summary line last");
    cmd->callback([o] {
      guarded("derive", [&] {
        if (o->method != "ffd" && o->method != "bfd" && o->method != "kalman")
          throw std::invalid_argument("--method: expected ffd, bfd or kalman, got \"" + o->method + "\"");
        o->derivation.difference =
            o->method == "bfd" ? limiter::Difference::kBackward : limiter::Difference::kForward;
        const limiter::Recording r = limiter::read_recording(o->in);
        const std::vector<int> axes = parse_joints(o->joint.empty() ? r.meta.joints : o->joint);
        std::vector<limiter::Derivatives> d;
        for (int axis : axes) {
          std::vector<double> q(r.position_kuka.size());
          for (size_t k = 0; k < q.size(); ++k) q[k] = r.position_kuka[k][axis];
          d.push_back(o->method == "kalman" ? limiter::derive_kalman(q, r.meta.dt_s, o->kalman)
                                            : limiter::derive(q, r.meta.dt_s, o->derivation));
        }
        std::string text = "# twin-profile 1\n# source: " + fs::path(o->in).filename().string() + "\n# method: " +
                           o->method + "\n# units: KUKA (deg or mm, per s^n)\ntime_s";
        for (int axis : axes)
          for (const char* q : {"", "_v", "_a", "_j"}) text += std::string(",") + models::axis_name(axis) + q;
        text += '\n';
        char buf[64];
        nlohmann::json peaks = nlohmann::json::object();
        for (size_t k = 0; k < r.time_s.size(); ++k) {
          std::snprintf(buf, sizeof buf, "%.3f", r.time_s[k]);
          text += buf;
          for (size_t i = 0; i < axes.size(); ++i) {
            std::snprintf(buf, sizeof buf, ",%.6f,%.6f,%.5f,%.4f", r.position_kuka[k][axes[i]], d[i].v[k], d[i].a[k],
                          d[i].j[k]);
            text += buf;
          }
          text += '\n';
        }
        limiter::write_file_atomically(o->out, text);
        for (size_t i = 0; i < axes.size(); ++i) {
          double v = 0, a = 0, j = 0;
          for (size_t k = 0; k < r.time_s.size(); ++k) {
            v = std::max(v, std::abs(d[i].v[k]));
            a = std::max(a, std::abs(d[i].a[k]));
            j = std::max(j, std::abs(d[i].j[k]));
          }
          peaks[models::axis_name(axes[i])] = {{"max_abs_v", v}, {"max_abs_a", a}, {"max_abs_j", j}};
        }
        const nlohmann::json summary = {{"file", o->out}, {"method", o->method}, {"samples", r.time_s.size()},
                                        {"axes", peaks}};
        if (o->json) std::cout << summary.dump() << std::endl;
        else std::printf("derive: %s (%s), %zu samples\n", o->out.c_str(), o->method.c_str(), r.time_s.size());
      });
    });
  }
  {
    auto* cmd = app.add_subcommand("train", "train the bounds predictors of every axis (thesis chapter 3)");
    auto* o = new LearningOptions;
    auto* folds = new int(0);
    auto* json = new bool(false);
    add_learning_options(cmd, o);
    cmd->add_option("--cv", *folds, "also report k-fold cross-validation on the train split (k >= 2)");
    cmd->add_flag("--json", *json, "print one JSON summary line last");
    cmd->callback([o, folds, json] {
      guarded("train", [&] {
        if (*folds == 1 || *folds < 0) throw std::invalid_argument("--cv: expected 0 (off) or k >= 2, got " + std::to_string(*folds));
        const std::vector<limiter::ModelKind> kinds = parse_models(o->models);
        const std::vector<std::string> data = o->data_dirs();
        nlohmann::json out = {{"data", o->data_label()}, {"model", o->model}, {"axes", nlohmann::json::object()}};
        for (int axis : parse_joints(o->joints)) {
          const limiter::Dataset d = limiter::build_dataset(data, axis, o->dataset_options());
          nlohmann::json axis_out = {{"dataset_hash", d.hash}, {"rows", d.x.size()}, {"motions", d.motions.size()}};
          for (limiter::ModelKind kind : kinds) {
            double seconds = 0;
            o->train_and_save(kind, d, &seconds);
            nlohmann::json m = {{"seconds", seconds}, {"file", limiter::model_path(o->model, kind, axis)}};
            if (*folds >= 2) {
              const limiter::SplitErrors cv = limiter::cross_validate(kind, d, *folds, o->training);
              for (int q = 0; q < limiter::kQuantities; ++q)
                m["cv_mae_pct"][limiter::quantity_name(q)] = cv.quantity[q].mae_pct;
            }
            if (!*json) {
              std::printf("train: %s %s, %zu rows, %.1f s -> %s", limiter::to_string(kind), models::axis_name(axis),
                          d.rows(false).size(), seconds, m["file"].get<std::string>().c_str());
              if (*folds >= 2)
                std::printf("  (%d-fold CV MAE %%: v %.3f a %.3f j %.3f)", *folds, m["cv_mae_pct"]["v"].get<double>(),
                            m["cv_mae_pct"]["a"].get<double>(), m["cv_mae_pct"]["j"].get<double>());
              std::printf("\n");
            }
            axis_out[limiter::to_string(kind)] = m;
          }
          const std::string envelope = o->save_envelope(d);
          axis_out["envelope"] = {{"file", envelope}};
          if (!*json) std::printf("train: envelope %s -> %s\n", models::axis_name(axis), envelope.c_str());
          out["axes"][models::axis_name(axis)] = axis_out;
        }
        if (*json) std::cout << out.dump() << std::endl;
      });
    });
  }
  {
    auto* cmd = app.add_subcommand("evaluate", "prediction errors of the trained models: thesis tables 3-3..3-5");
    auto* o = new LearningOptions;
    auto* json = new bool(false);
    auto* predictions = new std::string;
    add_learning_options(cmd, o);
    cmd->add_option("--predictions", *predictions,
                    "also write truth and prediction of every test motion, DIR/<model>/<AXIS>/<recording>_<n>.csv");
    cmd->add_flag("--json", *json, "print the tables as one JSON line");
    cmd->callback([o, json, predictions] {
      guarded("evaluate", [&] {
        const std::vector<limiter::ModelKind> kinds = parse_models(o->models);
        const std::vector<std::string> data = o->data_dirs();
        nlohmann::json out = {{"models", nlohmann::json::object()}};
        for (int axis : parse_joints(o->joints)) {
          const limiter::Dataset d = limiter::build_dataset(data, axis, o->dataset_options());
          for (limiter::ModelKind kind : kinds) {
            std::unique_ptr<limiter::BoundsPredictor> model = o->fresh_model(kind, d);
            if (!model) model = o->train_and_save(kind, d, nullptr);  // trained on first use, then cached
            const limiter::SplitErrors train = limiter::evaluate_predictor(*model, d, d.rows(false));
            const limiter::SplitErrors test = limiter::evaluate_predictor(*model, d, d.rows(true));
            nlohmann::json& m = out["models"][limiter::to_string(kind)][models::axis_name(axis)];
            for (int q = 0; q < limiter::kQuantities; ++q) {
              m["train"][limiter::quantity_name(q)] = errors_json(train.quantity[q]);
              m["test"][limiter::quantity_name(q)] = errors_json(test.quantity[q]);
            }
            if (!*json) print_table(limiter::to_string(kind), axis, train, test);
            if (!predictions->empty()) write_predictions(*predictions, *model, d);
          }
          // Trained in milliseconds: always anew, so it never lags behind the code.
          const limiter::EnvelopeModel envelope = limiter::EnvelopeModel::load(o->save_envelope(d), axis);
          nlohmann::json& e = out["envelope"][models::axis_name(axis)];
          const limiter::EnvelopeData data = limiter::envelope_data(d);
          for (bool test : {false, true}) e[test ? "test" : "train"] = envelope_errors(envelope, d, data, test);
          if (!*json) print_envelope(axis, e);
        }
        if (*json) std::cout << out.dump() << std::endl;
        else
          std::printf("\nErrors in bound units (the payload transform undone); %% of the largest |value| of that "
                      "quantity in the split; conservative = share of test predictions with zhat^2 <= z^2.\n");
      });
    });
  }
  {
    auto* cmd = app.add_subcommand(
        "coverage", "the thesis's dataset against the extended one, on held-out states a planner visits");
    struct Options {
      std::string grid, extended, joints = "A1,A2,A3,A4,A5,A6,E1";
      limiter::TrainingOptions training;
      bool json = false;
    };
    auto* o = new Options;
    cmd->add_option("--grid", o->grid, "the thesis grid (default: recorded on first use)");
    cmd->add_option("--extended", o->extended, "the extended set (default: recorded on first use)");
    cmd->add_option("--joint", o->joints, "axes")->capture_default_str();
    cmd->add_option("--rounds", o->training.xgb_rounds, "boosting rounds")->capture_default_str();
    cmd->add_flag("--json", o->json, "print one JSON line");
    cmd->callback([o] {
      guarded("coverage", [&] {
        const std::vector<int> axes = parse_joints(o->joints);
        const int jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
        auto folder = [&](const std::string& given, const char* fallback, GridKind kind, const char* option) {
          if (!given.empty()) {
            if (!fs::is_directory(given)) throw std::invalid_argument(std::string(option) + ": " + given + " is not a folder");
            return given;
          }
          record_grid(fallback, axes, 1, jobs, kind);
          return std::string(fallback);
        };
        const std::string grid = folder(o->grid, kDefaultData, GridKind::kThesis, "--grid");
        const std::string extended = folder(o->extended, kDefaultExtended, GridKind::kExtended, "--extended");
        nlohmann::json out = {{"grid", grid}, {"extended", extended}, {"axes", nlohmann::json::object()}};
        if (!o->json)
          std::printf("Held out of all training: the extended set's 6 and 76 kg motions (50 %% speed, mid-range "
                      "starts). MAE %% of the largest |value| in that split.\n");
        for (int axis : axes) {
          const limiter::Dataset thesis = limiter::build_dataset(grid, axis);
          const limiter::Dataset both = limiter::build_dataset(std::vector<std::string>{grid, extended}, axis);
          const limiter::Dataset off = limiter::build_dataset(extended, axis);
          const std::vector<size_t> held_out = off.rows(true);
          nlohmann::json& a = out["axes"][models::axis_name(axis)];
          for (const auto& [label, d] : {std::pair<const char*, const limiter::Dataset*>{"thesis", &thesis},
                                         std::pair<const char*, const limiter::Dataset*>{"extended", &both}}) {
            const auto xgb = limiter::train_predictor(limiter::ModelKind::kXgb, *d, d->rows(false), o->training);
            const limiter::SplitErrors off_profile = limiter::evaluate_predictor(*xgb, off, held_out);
            const limiter::SplitErrors on_profile = limiter::evaluate_predictor(*xgb, thesis, thesis.rows(true));
            for (int q = 0; q < limiter::kQuantities; ++q) {
              a[label]["xgb_off_profile_mae_pct"][limiter::quantity_name(q)] = off_profile.quantity[q].mae_pct;
              a[label]["xgb_grid_test_mae_pct"][limiter::quantity_name(q)] = on_profile.quantity[q].mae_pct;
            }
            const limiter::EnvelopeModel envelope = limiter::EnvelopeModel::train(*d);
            a[label]["envelope_off_profile"] = envelope_errors(envelope, off, limiter::envelope_data(off), true);
            if (!o->json) {
              const auto& e = a[label]["envelope_off_profile"];
              std::printf("%s, trained on the %-8s set: next-sample xgb MAE %% v %.4f a %.4f j %.4f (grid test: v %.4f "
                          "a %.4f j %.4f); envelope MAE %% v %.3f a %.3f/%.3f j %.3f\n",
                          models::axis_name(axis), label, off_profile.quantity[0].mae_pct,
                          off_profile.quantity[1].mae_pct, off_profile.quantity[2].mae_pct,
                          on_profile.quantity[0].mae_pct, on_profile.quantity[1].mae_pct,
                          on_profile.quantity[2].mae_pct, e["v"]["mae_pct"].get<double>(),
                          e["a_accel"]["mae_pct"].get<double>(), e["a_brake"]["mae_pct"].get<double>(),
                          e["j"]["mae_pct"].get<double>());
            }
          }
        }
        if (o->json) std::cout << out.dump() << std::endl;
      });
    });
  }
}

}  // namespace twin::app
