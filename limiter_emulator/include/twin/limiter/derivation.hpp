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
  bool IsValid(double dt, std::string* why) const;
};

struct Derivatives {
  std::vector<double> v, a, j;  // same length as the input
};

// Throws std::invalid_argument on bad options or fewer than 4 samples.
Derivatives derive(const std::vector<double>& position, double dt,
                   const DerivationOptions& options = {});

// Zero-phase Butterworth low-pass (forward-backward), in place.
void butterworth_zero_phase(std::vector<double>* signal, double dt, int order, double cutoff_hz);

}  // namespace twin::limiter
