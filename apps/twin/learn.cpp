// twin derive, twin train, twin evaluate, twin coverage: the learned Limiter's
// workflow (closed_loop/learning.hpp); here its options and what it prints.
#include <cstdio>
#include <iostream>

#include "commands.hpp"

namespace twin::app {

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
  cmd->add_option("--calibrate-folds", o->training.calibrate_folds,
                  "xgb_conservative: calibration folds (0 = one per interior payload)")->capture_default_str();
  cmd->add_option("--scale-quantile", o->training.scale_quantile, "xgb_conservative: the margin follows this quantile "
                  "of the needed reduction (0 = the mean |error|)")->capture_default_str();
  cmd->add_option("--depth", o->training.xgb_depth, "tree depth (xgb, xgb_conservative)")->capture_default_str();
  cmd->add_option("--eta", o->training.xgb_eta, "learning rate (xgb, xgb_conservative)")->capture_default_str();
  cmd->add_option("--seed", o->training.seed, "training seed (row and column sampling)")->capture_default_str();
  cmd->add_option("--threads", o->training.threads, "training threads (0 = all cores)")->capture_default_str();
  cmd->add_flag("--no-payload-transform", o->no_transform, "predict v, a, j instead of v * n_pw (eq. 3-2)");
  cmd->add_option("--robot,--robot-urdf", o->robot_urdf, closed_loop::kRobotUrdfHelp);
}

namespace {

void register_derive(CLI::App& app) {
  auto* cmd = app.add_subcommand("derive", "write the v, a, j profiles of a recording (thesis section 2-2)");
  auto* o = new closed_loop::DeriveOptions;
  auto* json = new bool(false);
  cmd->add_option("--in", o->in, "recording (CSV)")->required();
  cmd->add_option("--out", o->out, "profile file (CSV: time_s, q, v, a, j per axis)")->required();
  cmd->add_option("--joint", o->joints, "axes to derive (default: the recording's moving axes)");
  add_mode_option(cmd, "--method", &o->method, closed_loop::parse_derive_method,
                  "ffd, bfd (finite differences + Butterworth) or kalman")
      ->default_str("ffd");
  cmd->add_option("--order", o->derivation.order, "Butterworth order m (0 = no filter)")->capture_default_str();
  cmd->add_option("--cutoff", o->derivation.cutoff_hz, "Butterworth cut-off f0, Hz")->capture_default_str();
  cmd->add_option("--process-noise", o->kalman.process_noise, "Kalman: jerk noise variance per cycle")
      ->capture_default_str();
  cmd->add_option("--measurement-noise", o->kalman.measurement_noise, "Kalman: position noise variance")
      ->capture_default_str();
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([o, json] {
    guarded("derive", [&] {
      const nlohmann::json summary = closed_loop::derive_profile(*o);
      if (*json) std::cout << summary.dump() << std::endl;
      else
        std::printf("derive: %s (%s), %zu samples\n", o->out.c_str(), closed_loop::to_string(o->method),
                    summary["samples"].get<size_t>());
    });
  });
}

void print_trained(const closed_loop::TrainedAxis& trained, const LearningOptions& o, int folds) {
  const char* axis = models::axis_name(trained.axis);
  for (limiter::ModelKind kind : closed_loop::parse_model_kinds(o.models)) {
    const nlohmann::json& m = trained.json[limiter::to_string(kind)];
    std::printf("train: %s %s, %zu rows, %.1f s -> %s", limiter::to_string(kind), axis, trained.train_rows,
                m["seconds"].get<double>(), m["file"].get<std::string>().c_str());
    if (folds >= 2)
      std::printf("  (%d-fold CV MAE %%: v %.3f a %.3f j %.3f)", folds, m["cv_mae_pct"]["v"].get<double>(),
                  m["cv_mae_pct"]["a"].get<double>(), m["cv_mae_pct"]["j"].get<double>());
    std::printf("\n");
  }
  std::printf("train: envelope %s -> %s\n", axis, trained.json["envelope"]["file"].get<std::string>().c_str());
}

void register_train(CLI::App& app) {
  auto* cmd = app.add_subcommand("train", "train the bounds predictors of every axis (thesis chapter 3)");
  auto* o = new LearningOptions;
  auto* folds = new int(0);
  auto* json = new bool(false);
  add_learning_options(cmd, o);
  cmd->add_option("--cv", *folds, "also report k-fold cross-validation on the train split (k >= 2)");
  cmd->add_flag("--cv-by-payload", o->cv_by_payload, "--cv's folds hold out whole payloads (default: whole motions)");
  cmd->add_flag("--json", *json, "print one JSON summary line last");
  cmd->callback([o, folds, json] {
    guarded("train", [&] {
      const nlohmann::json out = closed_loop::train_models(*o, *folds, [&](const closed_loop::TrainedAxis& trained) {
        if (!*json) print_trained(trained, *o, *folds);
      });
      if (*json) std::cout << out.dump() << std::endl;
    });
  });
}

void print_table(limiter::ModelKind kind, int axis, const limiter::SplitErrors& train, const limiter::SplitErrors& test) {
  const char* u = models::is_linear(axis) ? "mm" : "deg";
  std::printf("\n%s, %s (train %zu rows, test %zu rows; %% of the largest |value| in the split)\n",
              limiter::to_string(kind), models::axis_name(axis), train.rows, test.rows);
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

void print_envelope(const closed_loop::AxisEvaluation& e) {
  std::printf("\nenvelope, %s (limits per motion, scored on the motions that dwell at them)\n",
              models::axis_name(e.axis));
  for (int t = 0; t < limiter::kEnvelopeTargets; ++t) {
    const closed_loop::PeakErrors& a = e.envelope_train[t];
    const closed_loop::PeakErrors& b = e.envelope_test[t];
    std::printf("  %-8s train max %7.3f%% MAE %7.3f%% (%2d) | test max %7.3f%% MAE %7.3f%% (%2d)\n",
                limiter::envelope_target_name(t), a.max_err_pct, a.mae_pct, static_cast<int>(a.motions),
                b.max_err_pct, b.mae_pct, static_cast<int>(b.motions));
  }
}

void register_evaluate(CLI::App& app) {
  auto* cmd = app.add_subcommand("evaluate", "prediction errors of the trained models: thesis tables 3-3..3-5");
  auto* o = new LearningOptions;
  auto* json = new bool(false);
  auto* predictions = new std::string;
  add_learning_options(cmd, o);
  cmd->add_option("--test-data", o->test_data, "score every motion of these recordings folders (held out whole, e.g. "
                                               "recorded with another tool) instead of the test split of --data");
  cmd->add_option("--predictions", *predictions,
                  "also write truth and prediction of every test motion, DIR/<model>/<AXIS>/<recording>_<n>.csv");
  cmd->add_flag("--json", *json, "print the tables as one JSON line");
  cmd->callback([o, json, predictions] {
    guarded("evaluate", [&] {
      const nlohmann::json out = closed_loop::evaluate_models(*o, *predictions, [&](const closed_loop::AxisEvaluation& e) {
        if (*json) return;
        for (const closed_loop::ModelErrors& m : e.models) print_table(m.kind, e.axis, m.train, m.test);
        print_envelope(e);
      });
      if (*json) std::cout << out.dump() << std::endl;
      else
        std::printf("\nErrors in bound units (the payload transform undone); %% of the largest |value| of that "
                    "quantity in the split; conservative = share of test predictions with zhat^2 <= z^2.\n");
    });
  });
}

void print_coverage(const closed_loop::CoverageRow& r) {
  const closed_loop::EnvelopeErrors& e = r.envelope_off_profile;
  std::printf("%s, trained on the %-8s set: next-sample xgb MAE %% v %.4f a %.4f j %.4f (grid test: v %.4f "
              "a %.4f j %.4f); envelope MAE %% v %.3f a %.3f/%.3f j %.3f\n",
              models::axis_name(r.axis), r.label, r.off_profile.quantity[0].mae_pct, r.off_profile.quantity[1].mae_pct,
              r.off_profile.quantity[2].mae_pct, r.on_profile.quantity[0].mae_pct, r.on_profile.quantity[1].mae_pct,
              r.on_profile.quantity[2].mae_pct, e[limiter::kPeakVelocity].mae_pct,
              e[limiter::kPeakAcceleration].mae_pct, e[limiter::kPeakBraking].mae_pct, e[limiter::kPeakJerk].mae_pct);
}

void register_coverage(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "coverage", "the thesis's dataset against the extended one, on held-out states a planner visits");
  auto* o = new closed_loop::CoverageOptions;
  auto* json = new bool(false);
  cmd->add_option("--grid", o->grid, "the thesis grid (default: recorded on first use)");
  cmd->add_option("--extended", o->extended, "the extended set (default: recorded on first use)");
  cmd->add_option("--joint", o->joints, "axes")->capture_default_str();
  cmd->add_option("--rounds", o->training.xgb_rounds, "boosting rounds")->capture_default_str();
  cmd->add_flag("--json", *json, "print one JSON line");
  cmd->callback([o, json] {
    guarded("coverage", [&] {
      bool headed = false;
      const nlohmann::json out = closed_loop::coverage(*o, [&](const closed_loop::CoverageRow& row) {
        if (*json) return;
        if (!headed)
          std::printf("Held out of all training: the extended set's 6 and 76 kg motions (50 %% speed, mid-range "
                      "starts). MAE %% of the largest |value| in that split.\n");
        headed = true;
        print_coverage(row);
      });
      if (*json) std::cout << out.dump() << std::endl;
    });
  });
}

}  // namespace

void register_learning(CLI::App& app) {
  register_derive(app);
  register_train(app);
  register_evaluate(app);
  register_coverage(app);
}

}  // namespace twin::app
