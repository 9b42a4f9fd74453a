// The Limiter's envelope of a motion, learned: the peaks of the 100 % profile.
//
// The next-sample predictors (bounds_predictor.hpp) answer "what comes next on
// the 100 % profile from here"; a controller needs "what may this axis do on this
// motion". Rolling a next-sample model forward from rest to get it fails as the
// thesis's artificial state update did (figure 5-2): at rest the model cannot know
// when the motion starts, and its errors compound over hundreds of samples (we
// measured rollouts that ran off to 200 % of the rated velocity). The envelope is
// learned directly instead: per motion, from the motion parameters p_m of eq. 3-1,
// the largest |v|, the largest acceleration towards the target, the largest
// braking deceleration and the largest |j|.
//
// With two to four dozen motions per axis, recorded at a few poses and many
// payloads, the model is a locally weighted regression: for a motion, training
// motions are weighted by how close their geometry is (start, distance, the
// other axes; Gaussian kernel on standardized values), and each peak is fitted
// as a quadratic in the payload mass by weighted least squares. Physics shapes
// it: the Limiter caps torque, so a and j are fitted as the torque they take,
// peak * inertia (+ the gravity torque that resisted the acceleration where it
// peaked), with the inertia and gravity of the twin's rigid-body model at the
// motion's pose and payload (models::AxisDynamics). Carried to a pose no
// recording has, that torque gives the limit there: A1's inertia doubles as A2
// and A3 stretch the arm, and the positions alone, from four recorded poses,
// over-predicted its jerk by 12 % there. The share of gravity's help the Limiter
// credits is learned (the one that extrapolates best leave-one-pose-out); no
// peak is predicted above the largest recorded (where a cap, not the torque,
// limits). For a limit the whole motion keeps, gravity is taken where it resists
// most along the path; LearnedLimiter asks per pose. Velocity is fitted as it
// is. A peak is learned only from motions that dwell at it (a plateau): a short
// motion that never reaches its velocity limit says nothing about it. The tool
// enters through its mass and the rigid-body model.
// The jerk peak is the largest level held for 20 ms (the recorded jerk rings past
// the limit for a few samples where a jerk phase ends) where the jerk drives the
// acceleration away from zero (where it brings it back, a saturated motor's
// catching up reads over the limit; see envelope.cpp).
// Each peak is finally scaled down by its leave-one-out worst case (see
// conservative_factor): a controller or planner that trusts it stays under the
// recorded peaks.
//
// That factor only knows interpolation in the payload: leaving one motion out
// still leaves its pose's other payloads, at distance zero. A motion away from
// every recorded pose (started mid-range, e.g. by a client restarted mid-motion)
// is an extrapolation in the geometry, and there the fit over-predicts more (we
// measured A2 and A3 accelerations 10-13 % above the weakest limit on the path,
// against a leave-one-out factor of 0.89 and 0.86). So each peak is also
// calibrated leave-one-pose-out: every training motion predicted without any
// motion of its pose, which gives, per motion, how far its nearest remaining
// neighbour was and how much the fit over-predicted from there. The worst of
// those seen at distances <= d, as a function of d, starts at the leave-one-out
// factor at d = 0; a prediction at distance d from the nearest training motion is
// scaled by it, interpolated linearly in d between the calibrated distances (so
// that it already falls towards the next, worse, step) and held past the last
// (geometry_factor). On a recorded pose that is the leave-one-out factor; the
// further a motion is from every recorded pose, the larger the extrapolation
// errors it is covered for. It costs time off the grid (safe-brake's time ratio
// to the controller's PTP on random mid-range motions: mean 1.024, up to 1.11)
// and nothing on it.
//
// A drive's torque budget falls with speed (a motor's torque-speed curve), so on
// a real cell the acceleration a plateau rides falls as the axis gathers speed,
// and the jerk limit at speed (where braking begins) is below the one at the
// start. Holding the peak seen early in the plateau, safe-brake ran 0.1-0.4 %
// over A1's true acceleration limit at speed on a random cell (spread 0.15:
// 11 of 56 test-split motions stopped). The torque along each recorded plateau
// is fitted as a line in |v| (speed_loss): the peaks are fitted as torques at
// rest and predicted with what they lose per unit of speed (Envelope::loss),
// which LearnedLimiter applies at the state's velocity.
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "twin/limiter/dataset.hpp"
#include "twin/limiter/limiter.hpp"
#include "twin/limiter/plausible.hpp"

namespace twin::limiter {

enum EnvelopeTarget { kPeakVelocity = 0, kPeakAcceleration = 1, kPeakBraking = 2, kPeakJerk = 3 };
constexpr int kEnvelopeTargets = 4;
const char* envelope_target_name(int target);  // "v", "a_accel", "a_brake", "j"

// Payload, then the geometry: start, distance, the six other axes.
constexpr int kEnvelopeFeatures = 9;
using EnvelopeFeatures = std::array<double, kEnvelopeFeatures>;
std::vector<std::string> envelope_feature_names(int axis);
void make_envelope_features(const MotionContext& context, EnvelopeFeatures* out);

// What the drive works against for each peak: the inertia it moves, and per peak
// the holding torque that resists it (N m, N), none for v and j.
struct MotionDrive {
  double inertia = 0;  // per KUKA unit: N m / (deg/s^2), N / (mm/s^2) for E1
  std::array<double, kEnvelopeTargets> resist{};
};
// For a limit the whole motion keeps: the most resisting torque along the path.
MotionDrive motion_drive(const MotionContext& context);
// For a recorded peak: the torque where it was reached (progress 0..1 from the
// start to the target).
MotionDrive motion_drive_at_peaks(const MotionContext& context, double accel_progress, double brake_progress);

// One row per motion of a dataset; the peaks in the direction of motion (>= 0),
// and whether the profile dwells at each (the rows a peak is learned from).
// A sample where the profile rides the acceleration (or braking) limit: |v| there
// (KUKA units, as the axis really moved), the acceleration (100 % frame, towards
// the peak's direction) and the holding torque that resisted it there (as
// MotionDrive::resist).
struct RideSample {
  double speed = 0, accel = 0, resist = 0;
};
struct EnvelopeData {
  std::vector<EnvelopeFeatures> x;
  std::vector<std::array<double, kEnvelopeTargets>> peaks;
  // Per motion: |v| where each peak was reached, and the samples that ride the
  // acceleration and the braking limit (index 0 and 1).
  std::vector<std::array<double, kEnvelopeTargets>> speed;
  std::vector<std::array<std::vector<RideSample>, 2>> ride;
  std::vector<std::array<bool, kEnvelopeTargets>> plateau;
  std::vector<bool> test;
  std::vector<MotionDrive> drive;
};
EnvelopeData envelope_data(const Dataset& dataset);

struct Envelope {
  std::array<double, kEnvelopeTargets> peak{};  // KUKA units, >= 0, at rest
  // What each peak loses per unit of the axis's |v| (KUKA units, >= 0): the peak
  // at speed is max(0, peak - loss |v|). See EnvelopeModel::speed_loss.
  std::array<double, kEnvelopeTargets> loss{};
};

struct EnvelopeOptions {
  double bandwidth = 0.5;  // of the kernel, in standardized geometry units
  // The fit of each peak minimizes eq. 3-3 (training.hpp's ConservativeLoss) over
  // the kernel-weighted motions, on values scaled by the largest of them;
  // alpha = 0 is the weighted least squares. alpha > 0 pulls the fit under the
  // recorded peaks before the leave-one-out and leave-one-pose-out factors.
  double alpha = 0;
  double gamma = 1.5;
  // false: no leave-one-out or leave-one-pose-out factors, so that alpha and
  // gamma alone make the envelope conservative (the thesis's way, tuned by `twin tune`).
  bool calibrate = true;
  bool IsValid(std::string* why) const;
};

// Eq. 3-3 over weighted rows for a polynomial of `terms` coefficients c in q
// (the envelope's fit of one peak in the payload): sum_r w_r Phi(yhat_r / s,
// y_r / s) with yhat_r = sum_k c_k q_r^k, and its gradient and hessian in c
// (zero past `terms`). Public for the gradient test.
double weighted_conservative_objective(double alpha, double gamma, const std::vector<double>& w,
                                       const std::vector<double>& q, const std::vector<double>& y, int terms,
                                       double scale, const Eigen::Vector3d& c, Eigen::Vector3d* gradient,
                                       Eigen::Matrix3d* hessian);

class EnvelopeModel {
 public:
  // Fitted on the train split of `dataset`. Throws std::invalid_argument without
  // training motions or for invalid options.
  static EnvelopeModel train(const Dataset& dataset, const EnvelopeOptions& options = {});
  // Throws std::runtime_error naming the file for a malformed file or a model of
  // another axis or feature list.
  // Every peak must be finite and > 0 (or null: not learned).
  static EnvelopeModel load(const std::string& path, int expected_axis = -1);
  void save(const std::string& path) const;
  // Throws std::runtime_error("<file>: y[<motion>] <peak>: the peak <value> ...")
  // for a recorded peak no drive of this robot reaches (plausible.hpp).
  void check_plausible(const PlausibleLimits& limits) const;
  const std::string& file() const { return file_; }  // as loaded; "" when trained

  // The limits that hold over the whole motion, or with `progress` (0 = start,
  // 1 = target) those at that point of it (gravity as it is there).
  // kInvalidInput for non-finite features or a context without a positive
  // inertia (fill_motion_dynamics); kOutsideModel when a peak comes out <= 0.
  Status predict(const MotionContext& context, Envelope* out, double progress = NAN) const;

  int axis() const { return axis_; }
  // The smallest of each peak over the training motions.
  const Envelope& smallest_peaks() const { return smallest_; }
  double alpha() const { return alpha_; }
  double gamma() const { return gamma_; }
  bool calibrated() const { return calibrated_; }
  const std::string& dataset_hash() const { return dataset_hash_; }
  // The rigid-body model its inertia and gravity fits were made with: predicting
  // with another carries the fitted torques to the wrong limits.
  const models::RobotModelId& robot() const { return robot_; }
  // Per peak, the scale that makes the leave-one-out predictions of the training
  // motions conservative (<= 1); applied by predict().
  const std::array<double, kEnvelopeTargets>& conservative_factor() const { return factor_; }
  // The factor predict() applies to peak `target` at squared distance `d2`
  // (standardized geometry) from the nearest training motion: <= the above,
  // non-increasing in d2.
  double geometry_factor(int target, double d2) const;
  // The share of the drive's torque budget lost per unit of |v| (KUKA units): the
  // budget at speed is budget(0) (1 - speed_loss |v|), for a and j alike. Fitted
  // on the recorded plateaus (see envelope.cpp), 0 when they show none.
  double speed_loss() const { return speed_loss_; }
  // The inertia added to the nominal model's M_ii at every pose (KUKA units, as
  // MotionDrive::inertia; may be negative), identified from pairs of recorded
  // peaks at one payload and different inertias (see fit_inertia_offset).
  double inertia_offset() const { return inertia_offset_; }

 private:
  // From x_, y_, drive_: factor_ and geometry_steps_.
  void calibrate();
  // Moves the least-squares coefficients c of peak t to the minimum of eq. 3-3
  // over the same kernel-weighted motions (alpha_ > 0).
  void conservative_fit(int t, const std::vector<double>& d2, double nearest, int terms, Eigen::Vector3d* c) const;
  // The torque resisting a peak as the fit counts it, and the fitted value of a
  // peak and back.
  double resisting(int target, const MotionDrive& drive) const;
  double credited(int target, double resist) const;  // the same for one holding torque
  double inertia(const MotionDrive& drive) const;      // with inertia_offset_
  double to_fitted(int target, double peak, const MotionDrive& drive) const;
  double to_peak(int target, double fitted, const MotionDrive& drive) const;
  // f(row, target, fitted, peak) for every fitted peak of the training motions
  // (NaN: a peak the motion never reached, skipped): what the file checks look at.
  template <class F>
  void for_each_peak(F&& f) const {
    for (size_t r = 0; r < y_.size(); ++r)
      for (int t = 0; t < kEnvelopeTargets; ++t)
        if (!std::isnan(y_[r][t])) f(r, t, y_[r][t], to_peak(t, y_[r][t], drive_[r]));
  }

  // The fit without the training motion `excluded` (x_.size() = none), nor any
  // within `exclude_d2` of x (squared standardized geometry distance; 0 = none),
  // unscaled. `nearest_d2`, if given, receives per peak the squared distance to the
  // nearest training motion that knows it.
  Status predict_raw(const EnvelopeFeatures& x, const MotionDrive& drive, size_t excluded, double exclude_d2,
                     Envelope* out,
                     std::array<double, kEnvelopeTargets>* nearest_d2 = nullptr) const;

  int axis_ = 0;
  std::string dataset_hash_;
  models::RobotModelId robot_;
  double bandwidth_ = 0.5;        // of the kernel, in standardized units
  double alpha_ = 0, gamma_ = 1.5;  // EnvelopeOptions
  bool calibrated_ = true;
  EnvelopeFeatures scale_{};      // per geometry feature, for the distance
  std::array<double, kEnvelopeTargets> factor_{{1, 1, 1, 1}};
  // Per peak, from the leave-one-pose-out predictions: (nearest d2, the worst
  // truth / prediction at that distance or nearer), ascending in d2, the factor
  // non-increasing.
  std::array<std::vector<std::pair<double, double>>, kEnvelopeTargets> geometry_steps_;
  // The training motions: features, drive, and per target the fitted value (v,
  // or the torque peak * inertia + resisting torque for a and j), NaN where the
  // motion did not dwell at that peak.
  std::vector<EnvelopeFeatures> x_;
  std::vector<MotionDrive> drive_;
  // From rides_ with credit_: speed_loss_ and rest_loss_ (fit_speed_loss); and
  // the fitted values at rest, from `peaks` and `speeds` (the recorded ones, where
  // they were reached).
  void fit_speed_loss();
  // From y_ (fitted with no offset), x_ and drive_: inertia_offset_.
  void fit_inertia_offset();
  void fill_fitted(const std::vector<std::array<double, kEnvelopeTargets>>& peaks,
                   const std::vector<std::array<double, kEnvelopeTargets>>& speeds);
  double speed_loss_ = 0;
  double rest_loss_ = 0;  // the smallest a plateau shows: for training only
  double inertia_offset_ = 0;
  std::string file_;
  // The training motions' plateaus (not stored: only what they gave, speed_loss_).
  std::vector<std::array<std::vector<RideSample>, 2>> rides_;
  // Per peak, the share of a helping (negative) resisting torque the fit counts.
  std::array<double, kEnvelopeTargets> credit_{{1, 1, 1, 1}};
  Envelope smallest_;  // from y_ and drive_ (set_smallest_peaks)
  void set_smallest_peaks();
  // At load: the fields agree with each other (the training motions' features in
  // the recording ranges, the scales the motions give, the calibration's factors
  // ordered and consistent with "calibrated"). Throws naming the file and key.
  void check_metadata() const;
  std::vector<std::array<double, kEnvelopeTargets>> y_;
};

// DIR/envelope/<AXIS>.json
std::string envelope_path(const std::string& model_dir, int axis);

}  // namespace twin::limiter
