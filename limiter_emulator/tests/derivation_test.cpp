// Time-derivation on a trajectory whose derivatives are known.
#include <gtest/gtest.h>

#include <cmath>

#include "twin/limiter/derivation.hpp"

namespace twin::limiter {
namespace {

TEST(Derivation, ForwardDifferencesWithButterworthRecoverASine) {
  // theta = A sin(w t): v, a, j known in closed form. 0.5 Hz, well below the cut-off.
  const double dt = 0.004, w = 2 * M_PI * 0.5, amp = 1.0;
  std::vector<double> x;
  for (int k = 0; k < 2000; ++k) x.push_back(amp * std::sin(w * k * dt));
  const Derivatives d = derive(x, dt);
  double worst_v = 0, worst_a = 0, worst_j = 0;
  // Away from the edges; FFD leads by half a sample per derivative, so compare at
  // the shifted time.
  for (int k = 200; k < 1800; ++k) {
    const double t = k * dt;
    worst_v = std::max(worst_v, std::abs(d.v[k] - amp * w * std::cos(w * (t + dt / 2))));
    worst_a = std::max(worst_a, std::abs(d.a[k] + amp * w * w * std::sin(w * (t + dt))));
    worst_j = std::max(worst_j, std::abs(d.j[k] + amp * w * w * w * std::cos(w * (t + 1.5 * dt))));
  }
  std::printf("[ measured ] worst error: v %.2e, a %.2e, j %.2e (peaks %.2f, %.2f, %.2f)\n", worst_v, worst_a,
              worst_j, amp * w, amp * w * w, amp * w * w * w);
  EXPECT_LT(worst_v, 1e-3 * amp * w);
  EXPECT_LT(worst_a, 1e-2 * amp * w * w);
  EXPECT_LT(worst_j, 2e-2 * amp * w * w * w);
}

TEST(Derivation, ZeroPhaseFilterHasTheThesisMagnitudeResponse) {
  // A sine at the cut-off comes out at B(f0, f0) = 1/2 of its amplitude.
  const double dt = 0.004, f0 = 20;
  std::vector<double> x;
  for (int k = 0; k < 5000; ++k) x.push_back(std::sin(2 * M_PI * f0 * k * dt));
  butterworth_zero_phase(&x, dt, 2, f0);
  double peak = 0;
  for (int k = 1000; k < 4000; ++k) peak = std::max(peak, std::abs(x[k]));
  std::printf("[ measured ] gain at the cut-off %.4f (thesis eq. 2-4: 0.5)\n", peak);
  EXPECT_NEAR(peak, 0.5, 0.01);
}

TEST(Derivation, RejectsBadOptions) {
  DerivationOptions o;
  o.cutoff_hz = 200;  // above Nyquist at 250 Hz
  EXPECT_THROW(derive(std::vector<double>(10, 0.0), 0.004, o), std::invalid_argument);
  EXPECT_THROW(derive(std::vector<double>(2, 0.0), 0.004), std::invalid_argument);
}

}  // namespace
}  // namespace twin::limiter

namespace twin::limiter {
namespace {

// The sample shift that best aligns an estimate with the truth (positive: late).
int lag_samples(const std::vector<double>& estimate, const std::vector<double>& truth) {
  int best = 0;
  double best_err = 1e300;
  for (int shift = -20; shift <= 20; ++shift) {
    double err = 0;
    for (size_t k = 40; k + 40 < truth.size(); ++k) {
      const double d = estimate[k + shift] - truth[k];
      err += d * d;
    }
    if (err < best_err) best_err = err, best = shift;
  }
  return best;
}

TEST(Derivation, KalmanLagsAndForwardDifferencesDoNot) {
  // Figure 2-10's finding on a motion with known derivatives: a sine acceleration.
  const double dt = 0.004, period = 0.8;
  const int n = 1000;
  std::vector<double> x(n), a_true(n);
  const double w = 2 * M_PI / period;
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    x[k] = -std::sin(w * t) / (w * w);
    a_true[k] = std::sin(w * t);
  }
  const Derivatives ffd = derive(x, dt), kalman = derive_kalman(x, dt);
  // Compare FFD's acceleration with the truth at the sample it estimates (k + 1).
  std::vector<double> a_ffd(n);
  for (int k = 0; k + 1 < n; ++k) a_ffd[k + 1] = ffd.a[k];
  const int lag_ffd = lag_samples(a_ffd, a_true), lag_kalman = lag_samples(kalman.a, a_true);
  std::printf("[ measured ] acceleration lag: FFD %d samples, Kalman %d samples (%.0f ms)\n", lag_ffd, lag_kalman,
              lag_kalman * dt * 1000);
  EXPECT_LE(std::abs(lag_ffd), 1);
  EXPECT_GE(lag_kalman, 2);
  // The Kalman estimate still follows the amplitude, roughly.
  double peak = 0;
  for (int k = 200; k < n; ++k) peak = std::max(peak, std::abs(kalman.a[k]));
  EXPECT_NEAR(peak, 1.0, 0.25);  // the thesis saw other maxima too
}

TEST(Derivation, KalmanRejectsBadOptions) {
  KalmanOptions o;
  o.measurement_noise = 0;
  EXPECT_THROW(derive_kalman(std::vector<double>(10, 0.0), 0.004, o), std::invalid_argument);
}

}  // namespace
}  // namespace twin::limiter
