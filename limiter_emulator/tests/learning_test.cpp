// The learned Limiter's pieces on synthetic recordings with known profiles: the
// dataset's rows and splits, refused inputs, the conservative objective's
// derivatives, the flat tree evaluator against XGBoost's own predictions, model
// files, and allocation-free prediction.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <random>
#include <set>
#include <utility>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "allocation_counter.hpp"
#include "twin/limiter/bounds_predictor.hpp"
#include "twin/limiter/dataset.hpp"
#include "twin/limiter/envelope.hpp"
#include "twin/limiter/recording.hpp"
#include "twin/limiter/training.hpp"
#include "twin/models/robot.hpp"


namespace twin::limiter {
namespace {

namespace fs = std::filesystem;

int property_count() {
  const char* env = std::getenv("TWIN_PROPERTY_COUNT");
  return env ? std::max(1, std::atoi(env)) : 200;
}

// A cycloidal A1 motion start -> target -> start, slower with more payload, with
// rest before, between and after: known, smooth profiles.
Recording synthetic(double payload, double start, double target, int axis = 0) {
  Recording r;
  r.meta.joints = models::axis_name(axis);
  r.meta.pose = "synthetic";
  r.meta.payload_kg = payload;
  r.meta.tool_mass_kg = payload;
  r.meta.tool_inertia = Eigen::Vector3d(0.01 * payload, 0.02 * payload, 0.01 * payload);
  r.meta.tool_com_m = Eigen::Vector3d(0, 0, payload > 0 ? 0.1 : 0);
  models::JointVector pose = {0, -90, 90, 0, -90, 0, -4000};
  pose[axis] = start;
  r.meta.start_kuka = pose;
  r.meta.target_kuka = pose;
  r.meta.target_kuka[axis] = target;
  const double duration = 1.0 + payload / 200.0;
  const double dt = 0.004;
  double t = 0;
  auto push = [&](double q) {
    models::JointVector p = pose;
    p[axis] = q;
    r.time_s.push_back(t);
    r.position_kuka.push_back(p);
    t += dt;
  };
  auto rest = [&](double q) {
    for (int k = 0; k < 25; ++k) push(q);
  };
  auto move = [&](double from, double to) {
    const int n = static_cast<int>(duration / dt);
    for (int k = 1; k <= n; ++k) {
      const double u = static_cast<double>(k) / n;
      push(from + (to - from) * (u - std::sin(2 * M_PI * u) / (2 * M_PI)));
    }
  };
  rest(start);
  move(start, target);
  rest(target);
  move(target, start);
  rest(start);
  return r;
}

class LearningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("twin-learning-test-" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "A1");
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const Recording& r) {
    const std::string path = (dir_ / "A1" / name).string();
    write_recording(path, r);
    return path;
  }
  // Payloads in the train split and the two test payloads of table 3-1.
  void write_grid() {
    for (double p : {0.0, 6.0, 16.0, 36.0, 56.0, 76.0, 106.0, 126.0}) {
      char name[32];
      std::snprintf(name, sizeof name, "synthetic_%03.0fkg.csv", p);
      write(name, synthetic(p, -60, 60));
    }
  }
  // Saved to `path` and loaded back, it predicts the test rows to the bit.
  static void expect_reloads_identically(const BoundsPredictor& model, const Dataset& d, const std::string& path) {
    save_predictor(path, model);
    const auto back = load_predictor(path, 0);
    for (size_t r : d.rows(true)) {
      Bounds a, b;
      ASSERT_EQ(model.predict(d.x[r], &a), Status::kOk);
      ASSERT_EQ(back->predict(d.x[r], &b), Status::kOk);
      for (int q = 0; q < kQuantities; ++q) ASSERT_EQ(a.value[q], b.value[q]) << "row " << r;
    }
  }
  fs::path dir_;
};

TEST(ConservativeLoss, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> value(-1.5, 1.5), alpha(0, 1), gamma(0, 3);
  const int n = property_count();
  for (int k = 0; k < n; ++k) {
    const ConservativeLoss loss{alpha(rng), gamma(rng)};
    const double zhat = value(rng), z = value(rng), h = 1e-5;
    double g, hess;
    loss.derivatives(zhat, z, &g, &hess);
    const double fd_g = (loss.value(zhat + h, z) - loss.value(zhat - h, z)) / (2 * h);
    double g_plus, g_minus, unused;
    loss.derivatives(zhat + h, z, &g_plus, &unused);
    loss.derivatives(zhat - h, z, &g_minus, &unused);
    const double fd_h = (g_plus - g_minus) / (2 * h);
    EXPECT_NEAR(g, fd_g, 1e-6 * std::max(1.0, std::abs(g))) << "alpha " << loss.alpha << " gamma " << loss.gamma;
    EXPECT_NEAR(hess, fd_h, 1e-5 * std::max(1.0, std::abs(hess)));
    EXPECT_GT(hess, 0);
  }
}

TEST(PinballLoss, GradientMatchesFiniteDifferencesAndTheMinimumIsTheQuantile) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> value(-1.5, 1.5), tau(0.01, 0.99);
  const int n = property_count();
  for (int k = 0; k < n; ++k) {
    const PinballLoss loss{tau(rng)};
    const double zhat = value(rng), z = value(rng), h = 1e-6;
    if (std::abs(zhat - z) < 10 * h) continue;  // the kink
    const double fd = (loss.value(zhat + h, z) - loss.value(zhat - h, z)) / (2 * h);
    EXPECT_NEAR(loss.gradient(zhat, z), fd, 1e-6) << "tau " << loss.tau;
  }
  // Over a sample, the summed loss is least at its tau-quantile.
  std::vector<double> sample(1000);
  std::exponential_distribution<double> tail(1.0);
  for (double& x : sample) x = tail(rng);
  const PinballLoss loss{0.9};
  auto total = [&](double zhat) {
    double sum = 0;
    for (double x : sample) sum += loss.value(zhat, x);
    return sum;
  };
  std::vector<double> sorted = sample;
  std::sort(sorted.begin(), sorted.end());
  const double q90 = sorted[900];
  EXPECT_LT(total(q90), total(q90 * 0.9));
  EXPECT_LT(total(q90), total(q90 * 1.1));
}

TEST(ConservativeLoss, AlphaZeroIsTheSquaredError) {
  const ConservativeLoss loss{0, 1.5};
  double g, h;
  loss.derivatives(0.3, 0.5, &g, &h);
  EXPECT_DOUBLE_EQ(loss.value(0.3, 0.5), 0.04);
  EXPECT_DOUBLE_EQ(g, -0.4);
  EXPECT_DOUBLE_EQ(h, 2.0);
  // Over-predicting a magnitude costs more than under-predicting it by as much.
  const ConservativeLoss conservative{0.5, 1.5};
  EXPECT_GT(conservative.value(0.6, 0.5), conservative.value(0.4, 0.5));
  EXPECT_GT(conservative.value(-0.6, -0.5), conservative.value(-0.4, -0.5));
}

TEST_F(LearningTest, RowsAreTheNextSampleOfEachMotionWithTheThesisSplit) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  ASSERT_EQ(d.motions.size(), 16u);  // 8 recordings, out and back
  EXPECT_EQ(d.feature_names.size(), static_cast<size_t>(kFeatures));
  EXPECT_EQ(d.feature_names, feature_names(0));
  size_t test_motions = 0;
  for (const DatasetMotion& m : d.motions) {
    EXPECT_EQ(m.test, m.payload_kg == 6 || m.payload_kg == 76) << m.file;
    test_motions += m.test;
    EXPECT_NEAR(std::abs(m.context.distance), 120, 1e-6);
    // Progress runs 0 -> 1 along the motion.
    EXPECT_NEAR(d.x[m.begin][3], 0, 0.01);
    EXPECT_GT(d.x[m.end - 1][3], 0.98);
    for (size_t r = m.begin; r + 1 < m.end; ++r)
      for (int q = 0; q < kQuantities; ++q)
        ASSERT_DOUBLE_EQ(d.y[r][q], d.x[r + 1][kStateFeature + q]) << "row " << r << " " << quantity_name(q);
    // The bound (target / factor) is the derived profile: peak v = 2 D / T.
    double peak_v = 0, peak_transformed = 0;
    for (size_t r = m.begin; r < m.end; ++r) {
      peak_v = std::max(peak_v, std::abs(d.y[r][kVelocity] / d.factor[r]));
      peak_transformed = std::max(peak_transformed, d.y[r][kVelocity]);  // towards + in the direction frame
    }
    const double exact = 2 * 120 / (1.0 + m.payload_kg / 200.0);
    EXPECT_NEAR(peak_v, exact, 0.01 * exact);
    EXPECT_NEAR(peak_transformed, exact * normalized_payload(m.payload_kg), 0.01 * exact);
  }
  EXPECT_EQ(test_motions, 4u);
  EXPECT_EQ(d.rows(false).size() + d.rows(true).size(), d.x.size());
  // Folds: whole motions, disjoint, together the train split.
  std::vector<size_t> train, validate, all;
  for (int f = 0; f < 3; ++f) {
    d.fold(f, 3, &train, &validate);
    EXPECT_EQ(train.size() + validate.size(), d.rows(false).size());
    all.insert(all.end(), validate.begin(), validate.end());
  }
  std::sort(all.begin(), all.end());
  EXPECT_EQ(all, d.rows(false));
  EXPECT_THROW(d.fold(3, 3, &train, &validate), std::invalid_argument);
}

TEST_F(LearningTest, TheHashFollowsTheBytes) {
  write_grid();
  const std::string h1 = build_dataset(dir_.string(), 0).hash;
  EXPECT_EQ(build_dataset(dir_.string(), 0).hash, h1);
  write("synthetic_176kg.csv", synthetic(176, -60, 60));
  EXPECT_NE(build_dataset(dir_.string(), 0).hash, h1);
}

// The error names the file (and the line where there is one).
void expect_refused(const std::string& dir, const std::string& file, const std::string& word) {
  try {
    build_dataset(dir, 0);
    FAIL() << "expected " << file << " to be refused";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << what;
    EXPECT_NE(what.find(word), std::string::npos) << what;
  }
}

TEST_F(LearningTest, RefusesRecordingsThatCannotBeLearnedFrom) {
  write_grid();
  // A second axis moving.
  Recording mixed = synthetic(16, -60, 60);
  for (size_t k = 40; k < mixed.position_kuka.size(); ++k) mixed.position_kuka[k][1] += 2.0;
  const std::string mixed_file = write("synthetic_016kg.csv", mixed);
  expect_refused(dir_.string(), mixed_file + ":", "A2 moves");
  // A recording of another axis in A1's folder.
  Recording other = synthetic(16, -60, 60);
  other.meta.joints = "A2";
  write("synthetic_016kg.csv", other);
  expect_refused(dir_.string(), mixed_file, "expected \"A1\"");
  // Another sample time (consistent with its own time column).
  Recording slow = synthetic(16, -60, 60);
  slow.meta.dt_s = 0.012;
  for (size_t k = 0; k < slow.time_s.size(); ++k) slow.time_s[k] = 0.012 * k;
  write("synthetic_016kg.csv", slow);
  expect_refused(dir_.string(), mixed_file, "dt_s");
  // A gap, a NaN, a missing header line: refused by the reader, with the line.
  write("synthetic_016kg.csv", synthetic(16, -60, 60));
  std::ifstream in(mixed_file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  auto rewrite = [&](const std::string& t) { std::ofstream(mixed_file, std::ios::trunc) << t; };
  std::string gap = text;
  const size_t row = gap.find("\n0.100,");
  gap.erase(row, gap.find('\n', row + 1) - row);
  rewrite(gap);
  expect_refused(dir_.string(), mixed_file + ":", "gap");
  std::string nan = text;
  nan.replace(nan.find(",-90.000000", nan.find("\n0.100,")), 11, ",nan");
  rewrite(nan);
  expect_refused(dir_.string(), mixed_file + ":", "not a finite number");
  std::string headless = text;
  const size_t payload_line = headless.find("# payload_kg:");
  headless.erase(payload_line, headless.find('\n', payload_line) + 1 - payload_line);
  rewrite(headless);
  expect_refused(dir_.string(), mixed_file + ":", "payload_kg");
  // An empty folder.
  EXPECT_THROW(build_dataset((dir_ / "nothing").string(), 0), std::runtime_error);
}

TrainingOptions small_training() {
  TrainingOptions o;
  o.rf_trees = 10;
  o.rf_depth = 8;
  o.xgb_rounds = 60;
  o.xgb_depth = 6;
  o.threads = 2;
  o.calibrate_share = 0;  // the margin has its own test
  return o;
}

TEST_F(LearningTest, FlatTreesReproduceXgboostAndReloadIdentically) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const std::vector<size_t> train = d.rows(false);
  const auto linear = train_predictor(ModelKind::kLinear, d, train, small_training());
  for (ModelKind kind : all_model_kinds()) {
    SCOPED_TRACE(to_string(kind));
    TrainingReport report;
    const auto model = train_predictor(kind, d, train, small_training(), &report);
    EXPECT_EQ(model->info().kind, kind);
    EXPECT_EQ(model->info().dataset_hash, d.hash);
    if (kind != ModelKind::kLinear) {
      // The library's margin is the trees' output (base_score 0), in scaled units;
      // ours adds it, times the scale, to the linear base fitted on the same rows.
      ASSERT_EQ(report.library_margin[0].size(), train.size());
      double worst = 0;
      for (size_t i = 0; i < train.size(); ++i) {
        std::array<double, kQuantities> total, base;
        ASSERT_EQ(model->predict_transformed(d.x[train[i]], &total), Status::kOk);
        ASSERT_EQ(linear->predict_transformed(d.x[train[i]], &base), Status::kOk);
        for (int q = 0; q < kQuantities; ++q) {
          const double trees = (total[q] - base[q]) / model->info().target_scale[q];
          worst = std::max(worst, std::abs(trees - report.library_margin[q][i]));
        }
      }
      EXPECT_LT(worst, 1e-5) << "largest difference to XGBoost's own prediction (scaled units)";
    }
    const std::string path = (dir_ / (std::string(to_string(kind)) + ".json")).string();
    expect_reloads_identically(*model, d, path);
    EXPECT_THROW(load_predictor(path, 1), std::runtime_error);
  }
}

TEST_F(LearningTest, ModelFilesForAnotherAxisOrFeatureListAreRefused) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const std::string path = (dir_ / "xgb.json").string();
  save_predictor(path, *train_predictor(ModelKind::kXgb, d, d.rows(false), small_training()));
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto refused = [&](const std::string& edited, const std::string& word) {
    std::ofstream(path, std::ios::trunc) << edited;
    try {
      load_predictor(path, 0);
      ADD_FAILURE() << "expected a refusal naming " << word;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  std::string other_axis = text;
  other_axis.replace(other_axis.find("\"axis\":\"A1\""), 11, "\"axis\":\"A2\"");
  refused(other_axis, "axis");
  std::string other_features = text;
  other_features.replace(other_features.find("\"to_go\""), 7, "\"to_gx\"");
  refused(other_features, "features");
  refused(text.substr(0, text.size() / 2), "JSON");
  std::string bad_node = text;
  bad_node.replace(bad_node.find("\"left\":[") + 8, 1, "-7,");
  refused(bad_node, "tree");
  // A file of the format before the scale ensembles: its margin alone would be too small.
  std::string old_format = text;
  old_format.replace(old_format.find("twin-bounds-model 2"), 19, "twin-bounds-model 1");
  refused(old_format, "format");
  std::string huge_leaf = text;  // past FLT_MAX: read as an infinite float
  const size_t leaves = huge_leaf.find("\"threshold_or_value\":[") + 22;
  huge_leaf.replace(leaves, huge_leaf.find_first_of(",]", leaves) - leaves, "1e39");
  refused(huge_leaf, "threshold_or_value is not a finite float");
  std::string margin = text;  // a plain xgb model predicts without one
  margin.replace(margin.find("\"margin\":[0.0") + 10, 3, "0.5");
  refused(margin, "not 0 in a model of kind \"xgb\"");
}

// The target scales are the largest |v|, |a|, |j| a model was trained on: past
// what the robot's drives reach, the file is not one this robot's data made.
TEST_F(LearningTest, ModelFilesPastTheRobotsRatedValuesAreRefused) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const std::string path = (dir_ / "linear.json").string();
  save_predictor(path, *train_predictor(ModelKind::kLinear, d, d.rows(false), small_training()));
  // The synthetic motions are faster than A1's rated velocity: a robot twice as fast.
  const auto model = load_predictor(path, 0);
  const std::array<double, kQuantities>& scale = model->info().target_scale;
  PlausibleLimits limits = plausible_limits(models::load_default_robot(), 0);
  limits.velocity = 2 * scale[0], limits.acceleration = 2 * scale[1], limits.jerk = 2 * scale[2];
  EXPECT_NO_THROW(check_plausible(*model, limits, path));
  std::ifstream in(path);
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["target_scale"][1] = 3 * limits.acceleration;
  std::ofstream(path, std::ios::trunc) << doc.dump();
  try {
    check_plausible(*load_predictor(path, 0), limits, path);
    ADD_FAILURE() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": target_scale a: the largest trained on, "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("2x A1's acceleration cap"), std::string::npos) << e.what();
  }
}

TEST_F(LearningTest, AlphaZeroIsThePlainFitAndAlphaMakesPredictionsConservative) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const auto train = d.rows(false);
  TrainingOptions o = small_training();
  const auto plain = train_predictor(ModelKind::kXgb, d, train, o);
  o.alpha = 0;
  o.calibrate_share = 0;
  const auto alpha_zero = train_predictor(ModelKind::kXgbConservative, d, train, o);
  double worst = 0;
  for (size_t r : train) {
    Bounds a, b;
    plain->predict(d.x[r], &a);
    alpha_zero->predict(d.x[r], &b);
    for (int q = 0; q < kQuantities; ++q)
      worst = std::max(worst, std::abs(a.value[q] - b.value[q]) / (1e-9 + std::abs(a.value[q]) + 1));
  }
  EXPECT_LT(worst, 1e-4) << "custom-gradient training with alpha = 0 against XGBoost's squared error";
  o.alpha = 0.5;
  o.gamma = 1.5;
  const auto conservative = train_predictor(ModelKind::kXgbConservative, d, train, o);
  const SplitErrors e_plain = evaluate_predictor(*plain, d, train);
  const SplitErrors e_cons = evaluate_predictor(*conservative, d, train);
  for (int q = 0; q < kQuantities; ++q) {
    EXPECT_GT(e_cons.quantity[q].conservative_share, e_plain.quantity[q].conservative_share) << quantity_name(q);
    EXPECT_GT(e_cons.quantity[q].mae, e_plain.quantity[q].mae) << "conservativeness costs accuracy";
  }
}

TEST_F(LearningTest, CalibrationFoldsHoldOutWholeInteriorPayloads) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const std::vector<size_t> train = d.rows(false);  // payloads 0, 16, 36, 56, 106, 126
  auto payload_of = [&](size_t r) {
    for (const DatasetMotion& m : d.motions)
      if (r >= m.begin && r < m.end) return m.payload_kg;
    return -1.0;
  };
  TrainingOptions o;
  // Six payloads, one held out (the default, one fold per interior payload): five
  // stay in the fit, below the default floor of seven, so the folds are by motion.
  const auto default_folds = calibration_folds(d, train, o);
  EXPECT_EQ(default_folds.size(), 3u);
  size_t every = 0;
  for (const auto& f : default_folds) every += f.size();
  EXPECT_EQ(every, train.size());
  o.calibrate_min_fit_payloads = 4;
  const auto one_out = calibration_folds(d, train, o);
  ASSERT_EQ(one_out.size(), 4u);
  const double interior_payloads[] = {16, 36, 56, 106};
  for (int f = 0; f < 4; ++f) {
    std::set<double> payloads;
    for (size_t r : one_out[f]) payloads.insert(payload_of(r));
    EXPECT_EQ(payloads, (std::set<double>{interior_payloads[f]})) << "fold " << f;
  }
  o.calibrate_folds = 3;
  const auto folds = calibration_folds(d, train, o);
  ASSERT_EQ(folds.size(), 3u);
  std::vector<std::set<double>> held(3);
  size_t rows = 0;
  for (int f = 0; f < 3; ++f) {
    for (size_t r : folds[f]) held[f].insert(payload_of(r));
    rows += folds[f].size();
  }
  // The interior payloads in turn; the lightest and heaviest stay in every fit.
  EXPECT_EQ(held[0], (std::set<double>{16, 106}));
  EXPECT_EQ(held[1], (std::set<double>{36}));
  EXPECT_EQ(held[2], (std::set<double>{56}));
  // Every row of a held-out payload, and nothing of the test split.
  size_t interior = 0;
  for (size_t r : train) interior += payload_of(r) != 0 && payload_of(r) != 126;
  EXPECT_EQ(rows, interior);
  // By motion: every train row once, whole motions.
  o.calibrate_by_payload = false;
  const auto by_motion = calibration_folds(d, train, o);
  std::vector<size_t> all;
  for (const auto& f : by_motion) all.insert(all.end(), f.begin(), f.end());
  std::sort(all.begin(), all.end());
  EXPECT_EQ(all, train);
  // Too few payloads for the folds: by motion too.
  o.calibrate_by_payload = true;
  o.calibrate_folds = 5;
  const auto few = calibration_folds(d, train, o);
  EXPECT_EQ(few.size(), 5u);
  size_t few_rows = 0;
  for (const auto& f : few) few_rows += f.size();
  EXPECT_EQ(few_rows, train.size());
}

TEST_F(LearningTest, TheMarginAtAShareIsTheSmallestFactorOnTheMarginThatReachesIt) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const auto train = d.rows(false), test = d.rows(true);
  TrainingOptions o = small_training();
  o.calibrate_share = 0.95;
  o.calibrate_min_fit_payloads = 4;
  o.calibrate_folds = 3;
  const auto model = train_predictor(ModelKind::kXgbConservative, d, train, o);
  const SplitErrors as_trained = evaluate_predictor(*model, d, test);
  for (int q = 0; q < kQuantities; ++q) {
    SCOPED_TRACE(quantity_name(q));
    const double reached = as_trained.quantity[q].conservative_share;
    const MarginAtShare at = margin_at_share(*model, d, test, reached);
    EXPECT_GT(at.factor[q], 0);
    EXPECT_LE(at.factor[q], 1 + 1e-9);  // the calibrated margin reaches it, so no more is needed
    EXPECT_GE(at.errors.quantity[q].conservative_share, reached);
    EXPECT_LE(at.errors.quantity[q].mae, as_trained.quantity[q].mae * (1 + 1e-12));
    const double higher = std::min(1.0, reached + 0.02);
    const MarginAtShare more = margin_at_share(*model, d, test, higher);
    EXPECT_GT(more.factor[q], at.factor[q]);
    EXPECT_GE(more.errors.quantity[q].conservative_share, higher);
    EXPECT_GT(more.errors.quantity[q].mae, at.errors.quantity[q].mae);
  }
  // Without a margin: factor 0 and the plain errors.
  const auto plain = train_predictor(ModelKind::kXgb, d, train, o);
  const MarginAtShare none = margin_at_share(*plain, d, test, 0.99);
  const SplitErrors plain_errors = evaluate_predictor(*plain, d, test);
  for (int q = 0; q < kQuantities; ++q) {
    EXPECT_EQ(none.factor[q], 0);
    EXPECT_DOUBLE_EQ(none.errors.quantity[q].mae, plain_errors.quantity[q].mae);
  }
  EXPECT_THROW(margin_at_share(*model, d, test, 0), std::invalid_argument);
  EXPECT_THROW(margin_at_share(*model, d, test, 1.5), std::invalid_argument);
}

TEST_F(LearningTest, TheCalibratedMarginMakesTheChosenShareConservativeOnHeldOutPayloads) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const auto train = d.rows(false);
  TrainingOptions o = small_training();
  const auto uncalibrated = train_predictor(ModelKind::kXgbConservative, d, train, o);
  o.calibrate_share = 0.95;
  o.calibrate_min_fit_payloads = 4;  // this grid's six payloads leave four in each fit (by motion it reaches ~76 %)
  // Three folds: one payload out leaves five in the fit, and on gaps this wide the
  // held-out errors are smaller than the test payloads' (the jerk reached 0.90).
  o.calibrate_folds = 3;
  const SplitErrors before = evaluate_predictor(*uncalibrated, d, d.rows(true));
  // One margin; k (floor + s) with s of the mean |error|; with s of a quantile of the needed reduction.
  for (auto [scale_rounds, scale_quantile] : {std::pair{0, 0.0}, {30, 0.0}, {30, 0.9}}) {
    o.scale_rounds = scale_rounds;
    o.scale_quantile = scale_quantile;
    const auto model = train_predictor(ModelKind::kXgbConservative, d, train, o);
    const SplitErrors after = evaluate_predictor(*model, d, d.rows(true));
    for (int q = 0; q < kQuantities; ++q) {
      SCOPED_TRACE(std::string(quantity_name(q)) + (scale_rounds ? ", scaled" : ", one margin"));
      std::printf("[ measured ] %s, scale rounds %d quantile %.1f: margin %.4g + %.4g s(x), test share %.3f -> %.3f, "
                  "MAE %.4g -> %.4g\n",
                  quantity_name(q), scale_rounds, scale_quantile, model->info().margin[q], model->info().margin_scale[q],
                  before.quantity[q].conservative_share, after.quantity[q].conservative_share,
                  before.quantity[q].mae, after.quantity[q].mae);
      EXPECT_GT(model->info().margin[q] + model->info().margin_scale[q], 0);
      if (scale_rounds == 0) {
        EXPECT_EQ(model->info().margin_scale[q], 0);
      }
      // Calibrated on held-out payloads, checked on the test payloads (6 and 76 kg,
      // never in the fit).
      EXPECT_GE(after.quantity[q].conservative_share, 0.95);
      EXPECT_GT(after.quantity[q].conservative_share, before.quantity[q].conservative_share);
    }
    // The scale ensembles go through the file.
    expect_reloads_identically(*model, d, (dir_ / "scaled.json").string());
  }
}

TEST_F(LearningTest, CrossValidationByPayloadHoldsOutWholeInteriorPayloads) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const TrainingOptions o = small_training();
  const SplitErrors by_motion = cross_validate(ModelKind::kXgb, d, 2, o);
  const SplitErrors by_payload = cross_validate(ModelKind::kXgb, d, 2, o, true);
  // By motion every train row is validated once; by payload the lightest and
  // heaviest are only ever fitted.
  EXPECT_EQ(by_motion.rows, d.rows(false).size());
  EXPECT_GT(by_payload.rows, 0u);
  EXPECT_LT(by_payload.rows, by_motion.rows);
  for (int q = 0; q < kQuantities; ++q) EXPECT_GT(by_payload.quantity[q].mae, 0);
}

// A margin of any size and any scale prediction, even a negative one, only
// shrinks a prediction towards zero and never past it.
TEST(ScaledMargin, NeverGrowsAPredictionNorCrossesZero) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-2, 2), positive(0, 3);
  LinearParameters base;
  for (int f = 0; f < kFeatures; ++f) {
    base.mean[f] = u(rng);
    base.scale[f] = 0.5 + positive(rng);
    for (int q = 0; q < kQuantities; ++q) base.coef[q][f] = u(rng);
  }
  // Stumps on v (feature 4): a scale model's prediction below and above zero.
  auto stump = [](float low, float high) {
    TreeEnsemble t;
    t.root = {0};
    t.feature = {kStateFeature, -1, -1};
    t.left = {1, -1, -1};
    t.right = {2, -1, -1};
    t.threshold_or_value = {0.0f, low, high};
    t.default_left = {1, 0, 0};
    return t;
  };
  ModelInfo info;
  info.kind = ModelKind::kXgbConservative;
  info.features = feature_names(0);
  info.target_scale = {2, 3, 5};
  const auto plain = make_forest_predictor(info, base, {stump(0.1f, -0.2f), stump(0, 0), stump(-0.3f, 0.3f)});
  for (int trial = 0; trial < property_count(); ++trial) {
    for (int q = 0; q < kQuantities; ++q) {
      info.margin[q] = trial % 4 == 0 ? 0 : positive(rng);
      info.margin_scale[q] = trial % 3 == 0 ? 0 : 4 * positive(rng);
    }
    const auto scaled = make_forest_predictor(info, base, {stump(0.1f, -0.2f), stump(0, 0), stump(-0.3f, 0.3f)},
                                              {stump(-1, 0.5f), stump(0.2f, 2), stump(0, -0.5f)});
    FeatureVector x;
    for (double& value : x) value = u(rng);
    std::array<double, kQuantities> a, b;
    ASSERT_EQ(plain->predict_transformed(x, &a), Status::kOk);
    ASSERT_EQ(scaled->predict_transformed(x, &b), Status::kOk);
    for (int q = 0; q < kQuantities; ++q) {
      EXPECT_LE(std::abs(b[q]), std::abs(a[q])) << "trial " << trial << " " << quantity_name(q);
      EXPECT_GE(a[q] * b[q], 0) << "trial " << trial << " " << quantity_name(q);
      // Where s(x) <= 0 only the constant part acts.
      const bool negative_scale = (q == 0 && x[kStateFeature] < 0) || (q == 2 && x[kStateFeature] >= 0);
      if (negative_scale) {
        EXPECT_DOUBLE_EQ(std::abs(b[q]), std::max(0.0, std::abs(a[q]) - info.margin[q]));
      }
    }
  }
}

TEST_F(LearningTest, PredictionAllocatesNothing) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  TrainingOptions calibrated = small_training();
  calibrated.calibrate_share = 0.95;  // with the scale ensembles
  for (ModelKind kind : all_model_kinds()) {
    const auto model = train_predictor(kind, d, d.rows(false), calibrated);
    Bounds b;
    long allocations;
    {
      twin::testing::CountAllocations counting;
      for (size_t r = 0; r < d.x.size(); r += 3) model->predict(d.x[r], &b);
      allocations = counting.count();
    }
    EXPECT_EQ(allocations, 0) << to_string(kind);
    FeatureVector bad = d.x[0];
    bad[5] = NAN;
    EXPECT_EQ(model->predict(bad, &b), Status::kInvalidInput);
  }
}

// The envelope's conservative fit: eq. 3-3 over weighted rows, its analytic
// gradient and hessian against central differences on seeded random problems.
TEST(EnvelopeFit, ConservativeObjectiveGradientAndHessianMatchFiniteDifferences) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0, 1), coefficient(-0.5, 1.5);
  const int n = property_count();
  for (int k = 0; k < n; ++k) {
    const double alpha = 2 * unit(rng), gamma = 3 * unit(rng);
    const int terms = 1 + static_cast<int>(unit(rng) * 3) % 3;
    std::vector<double> w(12), q(12), y(12);
    for (size_t r = 0; r < w.size(); ++r) w[r] = unit(rng), q[r] = 2 * unit(rng), y[r] = 5000 + 4000 * unit(rng);
    const double scale = 9000;
    Eigen::Vector3d c(6000 * coefficient(rng), 1000 * coefficient(rng), 300 * coefficient(rng));
    c.tail(3 - terms).setZero();
    Eigen::Vector3d gradient;
    Eigen::Matrix3d hessian;
    weighted_conservative_objective(alpha, gamma, w, q, y, terms, scale, c, &gradient, &hessian);
    for (int i = 0; i < terms; ++i) {
      const double h = 1e-5 * scale;
      Eigen::Vector3d plus = c, minus = c, g_plus, g_minus;
      plus(i) += h, minus(i) -= h;
      const double fd = (weighted_conservative_objective(alpha, gamma, w, q, y, terms, scale, plus, &g_plus, nullptr) -
                         weighted_conservative_objective(alpha, gamma, w, q, y, terms, scale, minus, &g_minus, nullptr)) /
                        (2 * h);
      EXPECT_NEAR(gradient(i), fd, 1e-5 * std::max(1e-3, std::abs(fd))) << "alpha " << alpha << " gamma " << gamma;
      for (int j = 0; j < terms; ++j)
        EXPECT_NEAR(hessian(j, i), (g_plus(j) - g_minus(j)) / (2 * h), 1e-5 * std::max(1e-6, std::abs(hessian(j, i))));
    }
    for (int i = terms; i < 3; ++i) EXPECT_EQ(gradient(i), 0);
  }
}

// alpha > 0 pulls the fit under the recorded peaks: less over-prediction left
// for the leave-one-out factor to take off, and alpha = 0 is the least squares.
TEST_F(LearningTest, EnvelopeConservativeFitPullsUnderThePeaks) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  EnvelopeOptions least_squares, conservative;
  conservative.alpha = 2;
  const EnvelopeModel plain = EnvelopeModel::train(d, least_squares);
  const EnvelopeModel pulled = EnvelopeModel::train(d, conservative);
  int lower = 0;
  for (int t = 0; t < kEnvelopeTargets; ++t)
    EXPECT_GE(pulled.conservative_factor()[t], plain.conservative_factor()[t] - 1e-12) << envelope_target_name(t);
  for (const DatasetMotion& m : d.motions) {
    Envelope a, b;
    ASSERT_EQ(plain.predict(m.context, &a), Status::kOk);
    ASSERT_EQ(pulled.predict(m.context, &b), Status::kOk);
    for (int t = 0; t < kEnvelopeTargets; ++t) lower += b.peak[t] < a.peak[t] / plain.conservative_factor()[t];
  }
  EXPECT_GT(lower, 0);
  EnvelopeOptions bad;
  bad.alpha = -1;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_EQ(why.rfind("alpha", 0), 0u) << why;
  EXPECT_THROW(EnvelopeModel::train(d, bad), std::invalid_argument);
}

TEST_F(LearningTest, EnvelopeLearnsThePeaksAndInterpolatesThePayload) {
  write_grid();
  const Dataset d = build_dataset(dir_.string(), 0);
  const EnvelopeModel model = EnvelopeModel::train(d);
  const EnvelopeData data = envelope_data(d);
  for (size_t m = 0; m < d.motions.size(); ++m) {
    if (!d.motions[m].test) continue;
    Envelope e;
    ASSERT_EQ(model.predict(d.motions[m].context, &e), Status::kOk);
    // Cycloidal motions (peak v = 2 D / T, T affine in the payload): the fit is
    // close, and the leave-one-out factor keeps it at or under the truth. The
    // envelope fits the torque a jerk takes (peak * inertia, a quadratic in the
    // payload), which a jerk of 1 / T^3 is not: it comes out up to 11 % low.
    for (int t = 0; t < kEnvelopeTargets; ++t) {
      EXPECT_LE(e.peak[t], 1.005 * data.peaks[m][t]) << envelope_target_name(t);
      EXPECT_GE(e.peak[t], (t == kPeakJerk ? 0.85 : 0.9) * data.peaks[m][t]) << envelope_target_name(t);
    }
  }
  for (double f : model.conservative_factor()) {
    EXPECT_LE(f, 1.0);
    EXPECT_GT(f, 0.9);
  }
  // Away from the recorded poses the factor only shrinks: the leave-one-out one on
  // a recorded pose, non-increasing with the distance to the nearest.
  for (int t = 0; t < kEnvelopeTargets; ++t) {
    EXPECT_DOUBLE_EQ(model.geometry_factor(t, 0), model.conservative_factor()[t]);
    double previous = model.geometry_factor(t, 0);
    for (double d2 = 0.05; d2 < 100; d2 *= 1.5) {
      const double f = model.geometry_factor(t, d2);
      EXPECT_GT(f, 0);
      EXPECT_LE(f, previous + 1e-15) << envelope_target_name(t) << " at d2 " << d2;
      previous = f;
    }
  }
  const std::string path = (dir_ / "envelope.json").string();
  model.save(path);
  const EnvelopeModel back = EnvelopeModel::load(path, 0);
  Envelope a, b;
  model.predict(d.motions[0].context, &a);
  back.predict(d.motions[0].context, &b);
  EXPECT_EQ(a.peak, b.peak);
  EXPECT_THROW(EnvelopeModel::load(path, 2), std::runtime_error);
}

}  // namespace
}  // namespace twin::limiter
