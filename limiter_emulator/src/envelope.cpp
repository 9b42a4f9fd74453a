#include "twin/limiter/envelope.hpp"

#include "finite_json.hpp"
#include "twin/core/checked_input.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include <Eigen/Dense>
#include "twin/limiter/recording.hpp"
#include "twin/limiter/training.hpp"

namespace twin::limiter {
namespace {

// As the file's "targets" name them, for messages.
constexpr const char* kPeakNames[kEnvelopeTargets] = {"v", "1/a_accel", "1/a_brake", "1/j"};
const std::vector<std::string> kTargets(std::begin(kPeakNames), std::end(kPeakNames));

// The distance scale of each geometry feature over a model's motions (payload: 1,
// it is fitted, not a distance), floored at 1 deg (or mm): a pose that differs
// only by encoder noise is the same pose, and noise-sized spreads would otherwise
// set the distance scale.
EnvelopeFeatures distance_scales(const std::vector<EnvelopeFeatures>& motions) {
  EnvelopeFeatures scale;
  scale.fill(1);
  for (int f = 1; f < kEnvelopeFeatures; ++f) {
    double mean = 0, var = 0;
    for (const auto& x : motions) mean += x[f] / motions.size();
    for (const auto& x : motions) var += (x[f] - mean) * (x[f] - mean) / motions.size();
    scale[f] = std::max(1.0, std::sqrt(var));
  }
  return scale;
}

using nlohmann::json;
// 2: the jerk peak held 20 ms, not the largest (ringing) sample; 3: and the
// conservative factor graded by the distance to the nearest recorded pose; 4: a
// and j fitted as the torque they take; 5: the fit's alpha and gamma (eq. 3-3);
// 6: the torque budget's loss with speed, the fitted torques taken back to rest;
// 7: the jerk peak read only where it drives |a| up, and an inertia offset; 8: the
// rigid-body model (URDF) the torques were fitted with.
constexpr const char* kFormat = "twin-envelope-model 8";

// Gravity shares of its help the fit tries (see EnvelopeModel::gravity_credit).
constexpr int kCreditSteps = 10;
// The inertia offset (see EnvelopeModel::train) is identified from pairs of
// motions at the same payload whose nominal inertias differ by at least this
// share (a pair of nearly the same inertia says nothing about an offset) and
// whose recorded peaks differ by at least this share (peaks a cap holds equal say
// nothing about the torque). It is kept within these shares of the smallest
// nominal inertia of the training motions.
constexpr double kOffsetInertiaSpread = 0.05, kOffsetPeakSpread = 0.02;
constexpr double kOffsetLowest = -0.3, kOffsetHighest = 0.5;
constexpr double kOffsetExplains = 0.5;

// Two motions closer than this (squared, in standardized geometry units) are the
// same pose: the grid records each pose at many payloads, and encoder noise is far
// below the 1 deg (or mm) floor of the scales.
constexpr double kSameGeometry2 = 1e-2;

// The jerk peak is the largest level the profile holds for this many samples
// (20 ms), not its largest sample: the recorded jerk rings past the Limiter's
// limit where a jerk phase ends (the servo and the derivation's filter: on A4 up
// to 9 % for a few samples), and safe-brake, which plans at 90 % of the envelope's
// jerk, then rode 98 % of the true limit, where the monitor's jitter tripped it.
// Every jerk phase of a PTP lasts longer (a / j is 100 ms or more on every axis).
// Holding 40 ms removes the rest of the overshoot but also some of the jerk the
// limit allows (the test split's slowest motion, A2 "shorter", short and
// jerk-bound, went from 1.047 to 1.051 times the controller's PTP).
constexpr int kJerkHold = 5;

// The largest value held for `hold` consecutive samples (the largest window
// minimum), and the middle of that window.
double held_peak(const std::vector<double>& values, int hold, size_t* at) {
  double best = 0;
  for (size_t k = 0; k + hold <= values.size(); ++k) {
    double low = values[k];
    for (int i = 1; i < hold; ++i) low = std::min(low, values[k + i]);
    if (low > best) best = low, *at = k + hold / 2;
  }
  return best;
}

// The jerk the Limiter allows is read only where the jerk drives the acceleration
// away from zero (a j > 0: leaving rest, the onset of braking), not where it
// brings it back (the end of an acceleration or of a braking). There the reading
// is not clean: where the Limiter leaves the motor less headroom than the
// friction takes at speed (an effort share of 0.95 against A1's viscous 10 % of
// its torque at 110 deg/s), the motor saturates, the axis lags its command and
// catches up where the acceleration is cut, at up to 1.5x the limit. Measured on
// random cells at spread 0.05: the learned A1 jerk came out 23-37 % over the
// truth, and safe-brake stopped in its first cycles. Reading only the phases that
// leave rest missed the limit on short ones (A2 lowering heavy payloads reaches its
// acceleration within 20-40 ms) and cost 1 % of the nominal test split's time.
double away_from_zero(double accel, double jerk) { return accel * jerk > 0 ? std::abs(jerk) : 0.0; }

// A plateau of the acceleration is where the profile rides its limit: the
// acceleration well above 0 and the jerk far below its peak (on it the limit
// drifts with gravity and speed, a few % of the jerk limit). The filtered
// derivative rounds the corners where the jerk phases meet it, so its ends are
// dropped: the rounding would read as a limit lower at the plateau's ends.
constexpr double kRideShareOfPeak = 0.5, kRideJerkShare = 0.1;
constexpr int kRideTrim = 5, kRideMinSamples = 10;
// A plateau's speed must change by this share of its largest for a slope; the
// loss is capped where it would take 90 % of the budget at that speed (the
// reference Limiter refuses more).
constexpr double kRideMinSpan = 0.2, kMaxSpeedLoss = 0.9;

// Samples at (nearly) a peak that make a plateau: 40 ms for v, 12 ms for a (the
// jerk's is held by its reading).
bool dwells(const std::vector<double>& values, double peak, int target) {
  const int needed = target == kPeakVelocity ? 10 : 3;
  const double share = target == kPeakVelocity ? 0.999 : 0.99;
  int run = 0;
  for (double value : values) {
    run = value >= share * peak ? run + 1 : 0;
    if (run >= needed) return true;
  }
  return false;
}


}  // namespace

double EnvelopeModel::resisting(int target, const MotionDrive& drive) const {
  return credited(target, drive.resist[target]);
}

double EnvelopeModel::credited(int target, double g) const { return g > 0 ? g : credit_[target] * g; }

double EnvelopeModel::inertia(const MotionDrive& drive) const { return drive.inertia + inertia_offset_; }

double EnvelopeModel::to_fitted(int target, double peak, const MotionDrive& drive) const {
  return target == kPeakVelocity ? peak : peak * inertia(drive) + resisting(target, drive);
}

double EnvelopeModel::to_peak(int target, double fitted, const MotionDrive& drive) const {
  return target == kPeakVelocity ? fitted : (fitted - resisting(target, drive)) / inertia(drive);
}

namespace {

// The holding torque at `progress` (0 = start, 1 = target) along the motion.
double gravity_at(const MotionContext& c, double progress) {
  const double at = std::clamp(progress, 0.0, 1.0) * (MotionContext::kGravitySamples - 1);
  const int k = std::min(static_cast<int>(at), MotionContext::kGravitySamples - 2);
  return c.gravity[k] + (at - k) * (c.gravity[k + 1] - c.gravity[k]);
}

MotionDrive drive_of(const MotionContext& c, double accel_resist, double brake_resist) {
  MotionDrive d;
  d.inertia = c.inertia / models::kuka_per_si(c.axis);  // N m per deg/s^2 (N per mm/s^2): peaks are in KUKA units
  d.resist[kPeakAcceleration] = accel_resist;
  d.resist[kPeakBraking] = brake_resist;
  return d;
}

double towards_target(const MotionContext& c) { return c.distance >= 0 ? 1 : -1; }

}  // namespace

MotionDrive motion_drive(const MotionContext& c) {
  // A limit the whole motion keeps is the one at its worst pose: gravity resists
  // each acceleration most somewhere along the path (and the planner may brake
  // anywhere).
  double accel = -INFINITY, brake = -INFINITY;
  for (double g : c.gravity) {
    accel = std::max(accel, towards_target(c) * g);
    brake = std::max(brake, -towards_target(c) * g);
  }
  return drive_of(c, accel, brake);
}

MotionDrive motion_drive_at_peaks(const MotionContext& c, double accel_progress, double brake_progress) {
  return drive_of(c, towards_target(c) * gravity_at(c, accel_progress),
                  -towards_target(c) * gravity_at(c, brake_progress));
}

const char* envelope_target_name(int target) {
  static const char* names[] = {"v", "a_accel", "a_brake", "j"};
  return target >= 0 && target < kEnvelopeTargets ? names[target] : "?";
}

std::vector<std::string> envelope_feature_names(int axis) {
  std::vector<std::string> names = {"payload_kg", "start", "distance"};
  for (int other = 0; other < models::kAxes; ++other)
    if (other != axis) names.push_back(std::string("q_") + models::axis_name(other));
  return names;
}

void make_envelope_features(const MotionContext& c, EnvelopeFeatures* out) {
  EnvelopeFeatures& x = *out;
  x[0] = c.payload_kg;
  x[1] = c.start;
  x[2] = c.distance;
  int f = 3;
  for (int other = 0; other < models::kAxes; ++other)
    if (other != c.axis) x[f++] = c.pose_kuka[other];
}

EnvelopeData envelope_data(const Dataset& d) {
  EnvelopeData e;
  for (const DatasetMotion& m : d.motions) {
    // Rows hold value * factor; dividing by n_pw alone leaves the direction frame
    // (positive towards the target). A program at speed level p runs under limits
    // scaled by p (the twin's controller, sim/ptp.hpp), so its peaks / p are the
    // 100 % envelope's.
    const double n = (d.options.payload_transform ? normalized_payload(m.payload_kg) : 1.0) * m.context.speed;
    std::array<std::vector<double>, kEnvelopeTargets> series;
    std::vector<double> driving;  // |j| where it drives |a| up, else 0
    for (size_t r = m.begin; r < m.end; ++r) {
      series[kPeakVelocity].push_back(d.y[r][kVelocity] / n);
      series[kPeakAcceleration].push_back(d.y[r][kAcceleration] / n);
      series[kPeakBraking].push_back(-d.y[r][kAcceleration] / n);
      series[kPeakJerk].push_back(std::abs(d.y[r][kJerk]) / n);
      driving.push_back(away_from_zero(d.y[r][kAcceleration], d.y[r][kJerk]) / n);
    }
    std::array<double, kEnvelopeTargets> peak{};
    std::array<bool, kEnvelopeTargets> plateau{};
    std::array<size_t, kEnvelopeTargets> at{};  // the sample of the peak
    for (int t = 0; t < kEnvelopeTargets; ++t) {
      if (t == kPeakJerk) continue;  // below: only where the jerk drives |a| up
      for (size_t k = 0; k < series[t].size(); ++k)
        if (series[t][k] > peak[t]) peak[t] = series[t][k], at[t] = k;
      plateau[t] = peak[t] > 0 && dwells(series[t], peak[t], t);
    }
    peak[kPeakJerk] = held_peak(driving, kJerkHold, &at[kPeakJerk]);
    plateau[kPeakJerk] = peak[kPeakJerk] > 0;
    // The speed the axis really had (a program at level p moves at p times the
    // envelope's velocity), where each peak was reached and along each plateau.
    const auto speed_at = [&](size_t k) { return series[kPeakVelocity][k] * m.context.speed; };
    std::array<double, kEnvelopeTargets> speed{};
    for (int t = 0; t < kEnvelopeTargets; ++t) speed[t] = series[t].empty() ? 0 : std::abs(speed_at(at[t]));
    std::array<std::vector<RideSample>, 2> ride;
    for (int i = 0; i < 2; ++i) {
      const int t = i == 0 ? kPeakAcceleration : kPeakBraking;
      const std::vector<double>& a = series[t];
      const auto riding = [&](size_t k) {
        return a[k] > kRideShareOfPeak * peak[t] && series[kPeakJerk][k] < kRideJerkShare * peak[kPeakJerk];
      };
      if (a.empty() || !(peak[t] > 0) || !riding(at[t])) continue;
      size_t first = at[t], last = at[t];
      while (first > 0 && riding(first - 1)) --first;
      while (last + 1 < a.size() && riding(last + 1)) ++last;
      if (last - first + 1 < 2 * kRideTrim + kRideMinSamples) continue;
      const double towards = towards_target(m.context) * (t == kPeakAcceleration ? 1 : -1);
      for (size_t k = first + kRideTrim; k + kRideTrim <= last; ++k)
        ride[i].push_back({std::abs(speed_at(k)), a[k],
                           towards * gravity_at(m.context, d.x[m.begin + k][kProgressFeature])});
    }
    e.speed.push_back(speed);
    e.ride.push_back(std::move(ride));
    EnvelopeFeatures x;
    make_envelope_features(m.context, &x);
    e.x.push_back(x);
    e.peaks.push_back(peak);
    e.plateau.push_back(plateau);
    e.test.push_back(m.test);
    // Fitted where each peak was reached: what gravity took there.
    e.drive.push_back(motion_drive_at_peaks(m.context, d.x[m.begin + at[kPeakAcceleration]][kProgressFeature],
                                            d.x[m.begin + at[kPeakBraking]][kProgressFeature]));
  }
  return e;
}

bool EnvelopeOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (!(bandwidth > 0 && std::isfinite(bandwidth))) return fail("bandwidth: expected > 0, got " + std::to_string(bandwidth));
  if (!(alpha >= 0 && std::isfinite(alpha))) return fail("alpha: expected >= 0, got " + std::to_string(alpha));
  if (!(gamma >= 0 && std::isfinite(gamma))) return fail("gamma: expected >= 0, got " + std::to_string(gamma));
  return true;
}

double weighted_conservative_objective(double alpha, double gamma, const std::vector<double>& w,
                                       const std::vector<double>& q, const std::vector<double>& y, int terms,
                                       double scale, const Eigen::Vector3d& c, Eigen::Vector3d* gradient,
                                       Eigen::Matrix3d* hessian) {
  const ConservativeLoss loss{alpha, gamma};
  double value = 0;
  if (gradient) gradient->setZero();
  if (hessian) hessian->setZero();
  for (size_t r = 0; r < w.size(); ++r) {
    Eigen::Vector3d basis(1, q[r], q[r] * q[r]);
    basis.tail(3 - terms).setZero();
    const double zhat = basis.dot(c) / scale, z = y[r] / scale;
    value += w[r] * loss.value(zhat, z);
    double g, h;
    loss.derivatives(zhat, z, &g, &h);
    if (gradient) *gradient += w[r] * g / scale * basis;
    if (hessian) *hessian += w[r] * h / (scale * scale) * basis * basis.transpose();
  }
  return value;
}

EnvelopeModel EnvelopeModel::train(const Dataset& d, const EnvelopeOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("envelope options: " + why);
  const EnvelopeData e = envelope_data(d);
  EnvelopeModel m;
  m.axis_ = d.axis;
  m.dataset_hash_ = d.hash;
  m.robot_ = d.robot;
  m.bandwidth_ = options.bandwidth;
  m.alpha_ = options.alpha;
  m.gamma_ = options.gamma;
  m.calibrated_ = options.calibrate;
  // Where no motion dwells at a peak (an axis too fast to reach its velocity on
  // the recorded motions), every motion's peak is used: what it reached.
  std::array<bool, kEnvelopeTargets> any_plateau{};
  std::array<bool, kEnvelopeTargets> any_motion{};
  for (size_t r = 0; r < e.x.size(); ++r)
    for (int t = 0; t < kEnvelopeTargets; ++t) {
      any_plateau[t] = any_plateau[t] || (!e.test[r] && e.plateau[r][t]);
      any_motion[t] = any_motion[t] || (!e.test[r] && e.peaks[r][t] > 0);
    }
  std::vector<std::array<double, kEnvelopeTargets>> peaks;  // NaN where a peak is not learned from
  std::vector<std::array<double, kEnvelopeTargets>> speeds;
  for (size_t r = 0; r < e.x.size(); ++r) {
    if (e.test[r]) continue;
    if (!(e.drive[r].inertia > 0 && std::isfinite(e.drive[r].inertia)))
      throw std::invalid_argument(std::string("envelope of ") + models::axis_name(d.axis) +
                                  ": a training motion without a positive inertia");
    std::array<double, kEnvelopeTargets> peak;
    for (int t = 0; t < kEnvelopeTargets; ++t) {
      const bool use = any_plateau[t] ? e.plateau[r][t] : e.peaks[r][t] > 0;
      peak[t] = use ? e.peaks[r][t] : NAN;
    }
    m.x_.push_back(e.x[r]);
    m.drive_.push_back(e.drive[r]);
    m.rides_.push_back(e.ride[r]);
    peaks.push_back(peak);
    speeds.push_back(e.speed[r]);
  }
  for (int t = 0; t < kEnvelopeTargets; ++t)
    if (!any_motion[t])
      throw std::invalid_argument(std::string("envelope of ") + models::axis_name(d.axis) +
                                  ": no training motion reaches a peak " + envelope_target_name(t));
  m.scale_ = distance_scales(m.x_);
  // The share of gravity's help the Limiter credits is not known (the reference
  // takes half, a real KR C4 its own): the one whose fit extrapolates best across
  // the recorded poses (the largest worst leave-one-pose-out factor) is taken.
  // The torque's loss with speed depends on the credit too (gravity changes
  // along a plateau of A2, A3, A5), so it is fitted again with each. Then the
  // inertia our model lacks (fit_inertia_offset), and the credit again with it.
  const auto fit = [&](const std::array<double, kEnvelopeTargets>& credit) {
    m.credit_ = credit;
    m.fit_speed_loss();
    m.fill_fitted(peaks, speeds);
    m.calibrate();
  };
  const auto best_credit = [&] {
    std::array<double, kEnvelopeTargets> best{1, 1, 1, 1}, best_worst{-1, -1, -1, -1};
    for (int step = 0; step <= kCreditSteps; ++step) {
      const double credit = static_cast<double>(step) / kCreditSteps;
      fit({1, credit, credit, 1});
      // Both accelerations share one fit per credit; each keeps its own best.
      for (int t : {kPeakAcceleration, kPeakBraking}) {
        const auto& steps = m.geometry_steps_[t];
        const double worst = steps.empty() ? m.factor_[t] : steps.back().second;
        if (worst > best_worst[t] + 1e-12) best_worst[t] = worst, best[t] = credit;
      }
    }
    return best;
  };
  fit(best_credit());
  m.fit_inertia_offset();
  // Without an offset the fit stands as it is.
  if (m.inertia_offset_ != 0) fit(best_credit());
  if (!m.calibrated_) {
    m.factor_.fill(1);
    for (auto& steps : m.geometry_steps_) steps.clear();
  }
  m.rides_.clear();
  m.set_smallest_peaks();
  return m;
}

void EnvelopeModel::fit_inertia_offset() {
  // Where the Limiter caps torque, a torque-limited peak a at a pose of true
  // inertia M + offset and holding torque g takes the same budget everywhere:
  // a (M + offset) + g = B. Our nominal M_ii misses what is the same at every pose
  // (the rotor's armature, a share of the links' masses), and then the fitted
  // torque drifts with the pose: measured on a random cell at spread 0.15 whose
  // A1 armature is 14 % over ours, the nominal M_ii over the true one is 0.905
  // in the folded poses and 0.958 in the stretched ones; a pose between them (a
  // synchronized motion with A5 turned out) was predicted 6 % over its true
  // acceleration and safe-brake stopped. The leave-one-pose-out factors do not
  // see it: every recorded pose has a neighbour of nearly its inertia.
  // So the offset is the least-squares one over pairs (i, j) at one payload:
  // y_i - y_j + offset (a_i - a_j) = 0, y the fitted torques with no offset.
  inertia_offset_ = 0;
  double smallest = INFINITY;
  for (const MotionDrive& drive : drive_) smallest = std::min(smallest, drive.inertia);
  double num = 0, den = 0, spread = 0;
  for (int t : {kPeakAcceleration, kPeakBraking})
    for (size_t i = 0; i < y_.size(); ++i)
      for (size_t j = i + 1; j < y_.size(); ++j) {
        if (std::isnan(y_[i][t]) || std::isnan(y_[j][t]) || std::abs(x_[i][0] - x_[j][0]) > 1e-9) continue;
        const double mi = drive_[i].inertia, mj = drive_[j].inertia;
        const double ai = to_peak(t, y_[i][t], drive_[i]), aj = to_peak(t, y_[j][t], drive_[j]);
        if (std::abs(mi - mj) < kOffsetInertiaSpread * std::max(mi, mj) ||
            std::abs(ai - aj) < kOffsetPeakSpread * std::max(ai, aj))
          continue;
        // Relative to the pair's torque, so that heavy and light payloads count alike.
        const double w = 1 / (y_[i][t] * y_[j][t]);
        num += w * (y_[i][t] - y_[j][t]) * (ai - aj);
        spread += w * (y_[i][t] - y_[j][t]) * (y_[i][t] - y_[j][t]);
        den += w * (ai - aj) * (ai - aj);
      }
  // Kept only where it explains most of the torques' differences between poses
  // (the share num^2 / (den spread) of them it removes): elsewhere they come from
  // what an offset is not, and the kernel fit over the geometry keeps them.
  // Measured: A1 on cells 14-15 % off in armature 0.93-0.96, on the nominal cell
  // 0.68 (an offset of 0.2 % of the inertia); A3 0.01-0.11 on every cell tried,
  // nominal included (gravity dominates its torque; an offset of 14 % taken from
  // there slowed the nominal test split).
  if (den > 0 && spread > 0 && num * num >= kOffsetExplains * den * spread && std::isfinite(smallest))
    inertia_offset_ = std::clamp(-num / den, kOffsetLowest * smallest, kOffsetHighest * smallest);
}

void EnvelopeModel::fit_speed_loss() {
  // A Limiter that caps torque, with a budget that falls with speed (a motor's
  // torque-speed curve), lets the acceleration along a plateau fall as the axis
  // gathers speed (and the braking deceleration rise as it slows): the torque it
  // takes there, tau = a M + resisting, is budget(0) (1 - loss |v|). Per plateau,
  // tau is fitted as a line in |v|; the loss is the largest any plateau shows (a
  // planner that trusts a smaller one runs over the limit at speed, one that
  // takes the largest loses a few % of acceleration at speed). Plateaus that
  // span little speed say nothing about the slope and are skipped.
  // A peak reached at speed is taken back to rest with the smallest loss any
  // plateau shows: with the largest, a plateau's slope that our model's gravity
  // error steepened (A2, A3: gravity changes along the plateau as the speed
  // does) would lift the limit below that speed over what any recording saw
  // (measured: A2 accelerating off the grid at 1.000-1.002x its true limit, on
  // the nominal cell too).
  speed_loss_ = 0;
  rest_loss_ = INFINITY;
  for (size_t r = 0; r < rides_.size(); ++r)
    for (int i = 0; i < 2; ++i) {
      const std::vector<RideSample>& ride = rides_[r][i];
      if (ride.size() < static_cast<size_t>(kRideMinSamples)) continue;
      const int t = i == 0 ? kPeakAcceleration : kPeakBraking;
      double n = 0, sv = 0, st = 0, svv = 0, svt = 0, low = INFINITY, high = 0;
      for (const RideSample& k : ride) {
        const double tau = k.accel * inertia(drive_[r]) + credited(t, k.resist);
        n += 1, sv += k.speed, st += tau, svv += k.speed * k.speed, svt += k.speed * tau;
        low = std::min(low, k.speed), high = std::max(high, k.speed);
      }
      if (!(high - low >= kRideMinSpan * high)) continue;
      const double slope = (n * svt - sv * st) / (n * svv - sv * sv);
      const double at_rest = (st - slope * sv) / n;
      if (!(at_rest > 0)) continue;
      const double loss = std::min(kMaxSpeedLoss / high, -slope / at_rest);
      speed_loss_ = std::max(speed_loss_, loss);
      rest_loss_ = std::min(rest_loss_, loss);
    }
  rest_loss_ = std::isfinite(rest_loss_) ? std::max(0.0, rest_loss_) : 0.0;
}

void EnvelopeModel::fill_fitted(const std::vector<std::array<double, kEnvelopeTargets>>& peaks,
                                const std::vector<std::array<double, kEnvelopeTargets>>& speeds) {
  // Each torque as it would be at rest: what the budget is a share of.
  y_.resize(peaks.size());
  for (size_t r = 0; r < peaks.size(); ++r)
    for (int t = 0; t < kEnvelopeTargets; ++t) {
      const double rest = t == kPeakVelocity ? 1 : 1 - rest_loss_ * speeds[r][t];
      y_[r][t] = std::isnan(peaks[r][t]) ? NAN : to_fitted(t, peaks[r][t], drive_[r]) / rest;
    }
}

void EnvelopeModel::set_smallest_peaks() {
  for (int t = 0; t < kEnvelopeTargets; ++t) {
    double low = INFINITY;
    for (size_t r = 0; r < y_.size(); ++r)
      if (!std::isnan(y_[r][t])) low = std::min(low, to_peak(t, y_[r][t], drive_[r]));
    smallest_.peak[t] = std::isfinite(low) ? std::max(0.0, low) : 0.0;
  }
}

void EnvelopeModel::calibrate() {
  // Conservative: each peak is scaled by the smallest truth / prediction over the
  // training motions, each predicted without itself (leave-one-out), capped at 1.
  // A planner that trusts the envelope then stays under the peaks it has seen.
  // The same with the motion's whole pose left out (all payloads recorded there),
  // kept with the distance it was predicted from: how wrong the fit is that far
  // from the nearest recorded pose. Where only one pose knows a peak nothing is left
  // to predict it from, and a dataset of a single pose gives no steps at all (its
  // predictions keep the leave-one-out factor).
  factor_.fill(1);
  for (auto& steps : geometry_steps_) steps.clear();
  std::array<std::vector<std::pair<double, double>>, kEnvelopeTargets> raw;
  for (size_t r = 0; r < x_.size(); ++r) {
    Envelope loo, lpo;
    std::array<double, kEnvelopeTargets> nearest;
    const bool have_loo = predict_raw(x_[r], drive_[r], r, 0, &loo) == Status::kOk;
    const bool have_lpo = predict_raw(x_[r], drive_[r], r, kSameGeometry2, &lpo, &nearest) == Status::kOk;
    for (int t = 0; t < kEnvelopeTargets; ++t) {
      if (std::isnan(y_[r][t])) continue;
      const double truth = to_peak(t, y_[r][t], drive_[r]);
      if (have_loo) factor_[t] = std::min(factor_[t], truth / loo.peak[t]);
      if (have_lpo) raw[t].push_back({nearest[t], truth / lpo.peak[t]});
    }
  }
  for (int t = 0; t < kEnvelopeTargets; ++t) {
    std::sort(raw[t].begin(), raw[t].end());
    double worst = factor_[t];
    for (const auto& [d2, ratio] : raw[t]) {
      if (ratio >= worst) continue;  // only where the running worst gets worse
      worst = ratio;
      // Motions at the same distance (the two directions of a recording, the
      // payloads of a pose) make one step, at the worst of them.
      auto& steps = geometry_steps_[t];
      if (!steps.empty() && d2 - steps.back().first <= kSameGeometry2) steps.back().second = worst;
      else steps.push_back({d2, worst});
    }
  }
}

Status EnvelopeModel::predict(const MotionContext& context, Envelope* out, double progress) const {
  EnvelopeFeatures x;
  make_envelope_features(context, &x);
  for (double value : x)
    if (!std::isfinite(value)) return Status::kInvalidInput;
  if (!(context.inertia > 0 && std::isfinite(context.inertia))) return Status::kInvalidInput;
  std::array<double, kEnvelopeTargets> nearest_d2;
  const MotionDrive drive =
      std::isnan(progress) ? motion_drive(context) : motion_drive_at_peaks(context, progress, progress);
  const Status st = predict_raw(x, drive, x_.size(), 0, out, &nearest_d2);
  if (st != Status::kOk) return st;
  for (int t = 0; t < kEnvelopeTargets; ++t) {
    const double f = geometry_factor(t, nearest_d2[t]);
    out->peak[t] *= f;
    out->loss[t] *= f;
  }
  return Status::kOk;
}

double EnvelopeModel::geometry_factor(int target, double d2) const {
  // Piecewise linear in the distance through (0, leave-one-out factor) and the
  // steps: between two calibrated distances the errors are taken to grow
  // steadily, which is below the step of the nearer one; past the last, its value.
  const double d = std::sqrt(std::max(0.0, d2));
  double at = 0, factor = factor_[target];
  for (const auto& [step_d2, step_factor] : geometry_steps_[target]) {
    const double step_d = std::sqrt(step_d2);
    if (d <= step_d) return step_d > at ? factor + (step_factor - factor) * (d - at) / (step_d - at) : step_factor;
    at = step_d;
    factor = step_factor;
  }
  return factor;
}

Status EnvelopeModel::predict_raw(const EnvelopeFeatures& x, const MotionDrive& drive, size_t excluded, double exclude_d2,
                                  Envelope* out,
                                  std::array<double, kEnvelopeTargets>* nearest_d2) const {
  // Kernel weights on the geometry, relative to the nearest motion so that a pose
  // far from all of them still gets its nearest neighbours' fit.
  std::vector<double> d2(x_.size());
  for (size_t r = 0; r < x_.size(); ++r) {
    double sum = 0;
    for (int f = 1; f < kEnvelopeFeatures; ++f) {
      const double z = (x[f] - x_[r][f]) / scale_[f];
      sum += z * z;
    }
    d2[r] = r == excluded || sum < exclude_d2 ? INFINITY : sum;
  }
  const double p = x[0] / 100;  // payload in units of 100 kg
  for (int t = 0; t < kEnvelopeTargets; ++t) {
    // Nearest among the motions that know this peak (not all dwell at every one).
    // As a torque, a fit carries past where the recordings went, which is right
    // while the drive's torque is what limits; where a cap limits (the Limiter's
    // own, or the velocity) it is not, so no peak is predicted above the largest
    // one recorded.
    double nearest = INFINITY, largest = 0;
    for (size_t r = 0; r < x_.size(); ++r)
      if (!std::isnan(y_[r][t]) && std::isfinite(d2[r])) {
        nearest = std::min(nearest, d2[r]);
        largest = std::max(largest, to_peak(t, y_[r][t], drive_[r]));
      }
    if (!std::isfinite(nearest)) return Status::kOutsideModel;
    if (nearest_d2) (*nearest_d2)[t] = nearest;
    // Weighted least squares of y on (1, m, m^2). The degree is at most what the
    // payloads that carry weight can determine, and drops further where the fit
    // comes out non-positive (an extrapolation gone wrong).
    double distinct[3];
    int n_distinct = 0;
    for (size_t r = 0; r < x_.size() && n_distinct < 3; ++r) {
      if (std::isnan(y_[r][t]) || d2[r] - nearest > 2 * bandwidth_ * bandwidth_ * 4.6) continue;  // w > 1 %
      bool seen = false;
      for (int k = 0; k < n_distinct; ++k) seen = seen || std::abs(distinct[k] - x_[r][0]) < 1e-9;
      if (!seen) distinct[n_distinct++] = x_[r][0];
    }
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (size_t r = 0; r < x_.size(); ++r) {
      if (std::isnan(y_[r][t])) continue;
      const double w = std::exp(-(d2[r] - nearest) / (2 * bandwidth_ * bandwidth_));
      if (!(w >= 1e-12)) continue;
      const double q = x_[r][0] / 100;
      const Eigen::Vector3d basis(1, q, q * q);
      normal += w * basis * basis.transpose();
      rhs += w * y_[r][t] * basis;
    }
    double y = NAN;
    for (int terms = std::max(1, n_distinct); terms >= 1 && !(y > 0 && std::isfinite(y)); --terms) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      c.head(terms) = normal.topLeftCorner(terms, terms).ldlt().solve(rhs.head(terms));
      if (alpha_ > 0) conservative_fit(t, d2, nearest, terms, &c);
      y = c(0) + c(1) * p + c(2) * p * p;
    }
    const double peak = to_peak(t, y, drive);
    if (!(y > 0 && peak > 0) || !std::isfinite(peak)) return Status::kOutsideModel;
    out->peak[t] = std::min(largest, peak);
    // d peak / d|v| of the torque budget (1 - loss |v|): taken from the fit as it
    // is, not from the cap (a capped peak then falls faster than the truth's).
    out->loss[t] = t == kPeakVelocity ? 0 : y * speed_loss_ / inertia(drive);
  }
  return Status::kOk;
}

void EnvelopeModel::conservative_fit(int t, const std::vector<double>& d2, double nearest, int terms,
                                     Eigen::Vector3d* c) const {
  std::vector<double> w, q, y;
  double scale = 0;
  for (size_t r = 0; r < x_.size(); ++r) {
    if (std::isnan(y_[r][t])) continue;
    const double weight = std::exp(-(d2[r] - nearest) / (2 * bandwidth_ * bandwidth_));
    if (!(weight >= 1e-12)) continue;
    w.push_back(weight);
    q.push_back(x_[r][0] / 100);
    y.push_back(y_[r][t]);
    scale = std::max(scale, std::abs(y_[r][t]));
  }
  if (!(scale > 0)) return;
  // Newton from the least-squares fit, halving a step until the objective falls
  // (the objective is convex in c: its hessian is positive for alpha, gamma >= 0).
  Eigen::Vector3d gradient;
  Eigen::Matrix3d hessian;
  double value = weighted_conservative_objective(alpha_, gamma_, w, q, y, terms, scale, *c, &gradient, &hessian);
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Vector3d step = Eigen::Vector3d::Zero();
    step.head(terms) = hessian.topLeftCorner(terms, terms).ldlt().solve(gradient.head(terms));
    double shrink = 1;
    Eigen::Vector3d next;
    double next_value = INFINITY;
    for (int halving = 0; halving < 30; ++halving, shrink *= 0.5) {
      next = *c - shrink * step;
      next_value = weighted_conservative_objective(alpha_, gamma_, w, q, y, terms, scale, next, nullptr, nullptr);
      if (next_value <= value) break;
    }
    if (!(next_value <= value)) return;
    const bool converged = value - next_value <= 1e-14 * std::max(1.0, value);
    *c = next;
    value = weighted_conservative_objective(alpha_, gamma_, w, q, y, terms, scale, *c, &gradient, &hessian);
    if (converged) return;
  }
}

void EnvelopeModel::save(const std::string& path) const {
  json drive = json::array();  // per motion: inertia, then the resisting torque per peak
  for (const MotionDrive& d : drive_) drive.push_back({d.inertia, d.resist[0], d.resist[1], d.resist[2], d.resist[3]});
  json y = json::array();
  for (const auto& row : y_) {
    json r = json::array();
    for (double v : row) r.push_back(std::isnan(v) ? json(nullptr) : json(v));  // null: no plateau
    y.push_back(r);
  }
  const json doc = {{"format", kFormat},
                    {"axis", models::axis_name(axis_)},
                    {"features", envelope_feature_names(axis_)},
                    {"targets", kTargets},
                    {"dataset_hash", dataset_hash_},
                    {"robot", {{"urdf", robot_.file}, {"hash", robot_.hash}}},
                    {"bandwidth", bandwidth_},
                    {"alpha", alpha_},
                    {"gamma", gamma_},
                    {"calibrated", calibrated_},
                    {"scale", scale_},
                    {"conservative_factor", factor_},
                    {"geometry_steps", geometry_steps_},
                    {"x", x_},
                    {"drive", drive},
                    {"gravity_credit", credit_},
                    {"speed_loss", speed_loss_},
                    {"inertia_offset", inertia_offset_},
                    {"y", y}};
  check_finite_json(path, doc);
  write_file_atomically(path, doc.dump() + "\n");
}

EnvelopeModel EnvelopeModel::load(const std::string& path, int expected_axis) {
  const std::string text = core::read_file(path, core::kMaxModelBytes, "envelope file");
  try {
    const json doc = json::parse(text);
    if (doc.value("format", std::string()) != kFormat)
      throw std::runtime_error(path + ": expected \"format\": \"" + kFormat + "\"");
    EnvelopeModel m;
    const std::string axis = doc.at("axis").get<std::string>();
    m.axis_ = models::axis_index(axis);
    if (m.axis_ < 0) throw std::runtime_error(path + ": axis: unknown axis \"" + axis + "\"");
    if (expected_axis >= 0 && m.axis_ != expected_axis)
      throw std::runtime_error(path + ": axis: an envelope of " + axis + ", expected " +
                               models::axis_name(expected_axis));
    if (doc.at("features").get<std::vector<std::string>>() != envelope_feature_names(m.axis_))
      throw std::runtime_error(path + ": features: not this program's envelope features for " + axis);
    m.dataset_hash_ = doc.at("dataset_hash").get<std::string>();
    m.robot_.file = doc.at("robot").at("urdf").get<std::string>();
    m.robot_.hash = doc.at("robot").at("hash").get<std::string>();
    m.bandwidth_ = doc.at("bandwidth").get<double>();
    m.alpha_ = doc.at("alpha").get<double>();
    m.gamma_ = doc.at("gamma").get<double>();
    m.calibrated_ = doc.at("calibrated").get<bool>();
    if (!(m.alpha_ >= 0 && m.gamma_ >= 0 && std::isfinite(m.alpha_) && std::isfinite(m.gamma_)))
      throw std::runtime_error(path + ": alpha, gamma: expected finite values >= 0");
    m.scale_ = doc.at("scale").get<EnvelopeFeatures>();
    m.factor_ = doc.at("conservative_factor").get<std::array<double, kEnvelopeTargets>>();
    for (double f : m.factor_)
      if (!(f > 0 && f <= 1)) throw std::runtime_error(path + ": conservative_factor: expected 0 < factor <= 1");
    m.geometry_steps_ = doc.at("geometry_steps").get<decltype(m.geometry_steps_)>();
    for (const auto& steps : m.geometry_steps_)
      for (const auto& [d2, f] : steps)
        if (!(d2 >= 0 && f > 0 && f <= 1))
          throw std::runtime_error(path + ": geometry_steps: expected [d2 >= 0, 0 < factor <= 1] pairs");
    m.x_ = doc.at("x").get<std::vector<EnvelopeFeatures>>();
    m.credit_ = doc.at("gravity_credit").get<std::array<double, kEnvelopeTargets>>();
    m.speed_loss_ = doc.at("speed_loss").get<double>();
    m.inertia_offset_ = doc.at("inertia_offset").get<double>();
    if (!std::isfinite(m.inertia_offset_)) throw std::runtime_error(path + ": inertia_offset: expected a number");
    if (!(m.speed_loss_ >= 0 && std::isfinite(m.speed_loss_)))
      throw std::runtime_error(path + ": speed_loss: expected >= 0");
    for (double c : m.credit_)
      if (!(c >= 0 && c <= 1)) throw std::runtime_error(path + ": gravity_credit: expected 0 <= credit <= 1");
    for (const auto& row : doc.at("drive").get<std::vector<std::array<double, 1 + kEnvelopeTargets>>>()) {
      if (!(row[0] > 0 && row[0] + m.inertia_offset_ > 0))
        throw std::runtime_error(path + ": drive: expected an inertia > 0 (with inertia_offset) first per motion");
      MotionDrive d;
      d.inertia = row[0];
      for (int t = 0; t < kEnvelopeTargets; ++t) d.resist[t] = row[1 + t];
      m.drive_.push_back(d);
    }
    for (const json& row : doc.at("y")) {
      if (!row.is_array() || row.size() != kEnvelopeTargets) throw std::runtime_error(path + ": y: expected 4 per motion");
      std::array<double, kEnvelopeTargets> y;
      for (int t = 0; t < kEnvelopeTargets; ++t) y[t] = row[t].is_null() ? NAN : row[t].get<double>();
      m.y_.push_back(y);
    }
    if (m.x_.size() != m.y_.size() || m.x_.size() != m.drive_.size() || m.x_.empty())
      throw std::runtime_error(path + ": x, drive and y: expected one row per motion");
    m.for_each_peak([&](size_t r, int t, double fitted, double peak) {
      if (!(std::isfinite(fitted) && peak > 0 && std::isfinite(peak)))
        throw std::runtime_error(path + ": y[" + std::to_string(r) + "] " + kPeakNames[t] + ": " +
                                 core::format_value(fitted) + " gives the peak " + core::format_value(peak) +
                                 ", expected a finite peak > 0");
    });
    m.file_ = path;
    if (!(m.bandwidth_ > 0 && std::isfinite(m.bandwidth_))) throw std::runtime_error(path + ": bandwidth: expected > 0");
    if (doc.at("targets").get<std::vector<std::string>>() != kTargets)
      throw std::runtime_error(path + ": targets: not this program's envelope targets");
    m.check_metadata();
    m.set_smallest_peaks();
    return m;
  } catch (const json::exception& e) {
    throw std::runtime_error(path + ": malformed envelope file: " + e.what());
  }
}

void EnvelopeModel::check_metadata() const {
  const auto bad = [this](const std::string& what) { throw std::runtime_error(file_ + ": " + what); };
  // The training motions' features: recorded poses and payloads.
  const std::vector<std::string> names = envelope_feature_names(axis_);
  const double reach = models::is_linear(axis_) ? 4200 : 800;  // the longest motion the ranges allow
  for (size_t r = 0; r < x_.size(); ++r)
    for (int f = 0; f < kEnvelopeFeatures; ++f) {
      const double v = x_[r][f];
      const int other = f - 3 < axis_ ? f - 3 : f - 2;  // the pose's axes, this one left out
      const std::string why = f == 0   ? core::out_of_range(v, 0, 1000, "kg")
                              : f == 1 ? position_out_of_range(axis_, v)
                              : f == 2 ? core::out_of_range(v, -reach, reach, models::is_linear(axis_) ? "mm" : "deg")
                                       : position_out_of_range(other, v);
      if (!why.empty()) bad("x[" + std::to_string(r) + "] " + names[f] + ": " + why);
    }
  // The distance scales are what training computes from those motions: an edited
  // scale moves every prediction's neighbours.
  const EnvelopeFeatures expected = distance_scales(x_);
  for (int f = 0; f < kEnvelopeFeatures; ++f)
    if (!(std::abs(scale_[f] - expected[f]) <= 1e-9 * expected[f]))
      bad("scale " + names[f] + ": " + core::format_value(scale_[f]) + ", but its motions (x) give " +
          core::format_value(expected[f]));
  for (int t = 0; t < kEnvelopeTargets; ++t) {
    const std::string peak = kPeakNames[t];
    if (!calibrated_ && (factor_[t] != 1 || !geometry_steps_[t].empty()))
      bad("conservative_factor, geometry_steps " + peak + ": an envelope with \"calibrated\": false has factor 1 and "
          "no steps");
    // Steps at growing distances, each at most the one before (starting from the
    // leave-one-out factor): geometry_factor's interpolation assumes it.
    double d2 = -1, factor = factor_[t];
    for (const auto& [step_d2, step_factor] : geometry_steps_[t]) {
      if (!(step_d2 > d2 && step_factor <= factor))
        bad("geometry_steps " + peak + ": [" + core::format_value(step_d2) + ", " + core::format_value(step_factor) +
            "]: expected distances that grow and factors that do not, from conservative_factor " +
            core::format_value(factor_[t]));
      d2 = step_d2;
      factor = step_factor;
    }
  }
  for (const MotionDrive& d : drive_)
    for (double resist : d.resist)
      if (!std::isfinite(resist) || std::abs(resist) > 1e5) bad("drive: a holding torque " + core::format_value(resist) +
                                                               " outside [-1e5, 1e5] N m or N");
}

void EnvelopeModel::check_plausible(const PlausibleLimits& limits) const {
  for_each_peak([&](size_t r, int t, double, double peak) {
    const int quantity = t == kPeakVelocity ? 0 : t == kPeakJerk ? 2 : 1;
    if (peak > limits.of(quantity))
      throw std::runtime_error((file_.empty() ? std::string("envelope of ") + models::axis_name(axis_) : file_) +
                               ": y[" + std::to_string(r) + "] " + kPeakNames[t] + ": the peak " +
                               limits.over(quantity, peak) + ": not a peak this robot reaches");
  });
}

std::string envelope_path(const std::string& model_dir, int axis) {
  return model_dir + "/envelope/" + models::axis_name(axis) + ".json";
}

}  // namespace twin::limiter
