// Time-derivation of position recordings (thesis section 2-2).
//
// Finite differences (forward, eq. 2-5, or backward, eq. 2-3) with a Butterworth
// low-pass after each derivative. The filter is an order-m digital Butterworth
// (bilinear transform, pre-warped cut-off) run forward then backward: zero phase,
// and the combined magnitude response is exactly the thesis's eq. 2-4,
// B(f, f0) = 1 / (1 + (f / f0)^(2m)).
#pragma once

#include <string>
#include <vector>

namespace twin::limiter {

enum class Difference { kForward, kBackward };

struct DerivationOptions {
  Difference difference = Difference::kForward;
  int order = 2;             // m in eq. 2-4; 0 disables the filter
  double cutoff_hz = 20.0;   // f0
  // Eq. 2-4 read as the amplitude response: forward then backward, no lag. false:
  // one causal pass, eq. 2-4 read as the power response |H|^2, the profile then
  // lagging by the filter's group delay (about 11 ms at 20 Hz, order 2). The
  // thesis does not say which it ran.
  bool zero_phase = true;
  bool IsValid(double dt, std::string* why) const;
};

struct Derivatives {
  std::vector<double> v, a, j;  // same length as the input
};

// Throws std::invalid_argument on bad options or fewer than 4 samples.
Derivatives derive(const std::vector<double>& position, double dt,
                   const DerivationOptions& options = {});

// The largest |v|, |a| and |j| of one axis of a recording (its KUKA units per
// s^n), derived as above: what `twin record` reports and `twin peaks` tabulates.
struct Recording;
struct ProfilePeaks {
  int axis = 0;
  double max_abs_v = 0, max_abs_a = 0, max_abs_j = 0;
};
ProfilePeaks profile_peaks(const Recording& recording, int axis, const DerivationOptions& options = {});

// The Kalman estimator of section 2-2: a 4th-order integrator (position, v, a, j)
// observed through the position only, run as the thesis's eq. 2-7 predictor
// x(k+1) = (A - K C) x(k) + K y(k) with the steady-state gain K. K comes from the
// Riccati recursion for jerk driven by white noise of variance `process_noise`
// (per cycle, in units^2/s^6) and a position noise of variance
// `measurement_noise`; only their ratio matters (the defaults suit positions in
// deg with the twin's 1e-5 deg encoder noise). Causal, hence the lag the thesis
// saw in figure 2-10.
struct KalmanOptions {
  double process_noise = 1e-2;
  double measurement_noise = 1e-10;
  bool IsValid(std::string* why) const;
};
Derivatives derive_kalman(const std::vector<double>& position, double dt, const KalmanOptions& options = {});

// Zero-phase Butterworth low-pass (forward-backward), in place.
void butterworth_zero_phase(std::vector<double>* signal, double dt, int order, double cutoff_hz);

}  // namespace twin::limiter
