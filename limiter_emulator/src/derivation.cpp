#include "twin/limiter/derivation.hpp"

#include <algorithm>

#include <cmath>
#include <complex>

#include <Eigen/Dense>
#include <stdexcept>

#include "twin/limiter/recording.hpp"

namespace twin::limiter {
namespace {

// One second-order section (or first-order, b2 = a2 = 0), direct form II transposed.
struct Biquad {
  double b0, b1, b2, a1, a2;
};

// Digital Butterworth low-pass as cascaded sections: analog poles on the unit
// circle, scaled by the pre-warped cut-off, mapped by the bilinear transform.
std::vector<Biquad> design_lowpass(int order, double cutoff_hz, double dt) {
  const double warped = 2.0 / dt * std::tan(M_PI * cutoff_hz * dt);
  const double k = 2.0 / dt;
  std::vector<Biquad> sections;
  for (int p = 0; p < order / 2; ++p) {
    const double theta = M_PI * (2.0 * p + 1.0 + order) / (2.0 * order);
    const std::complex<double> pole = warped * std::complex<double>(std::cos(theta), std::sin(theta));
    // Analog section w^2 / (s^2 - 2 Re(p) s + |p|^2), bilinear s = k (1 - z^-1)/(1 + z^-1).
    const double c1 = -2.0 * pole.real();
    const double c0 = std::norm(pole);
    const double a0 = k * k + c1 * k + c0;
    sections.push_back({c0 / a0, 2 * c0 / a0, c0 / a0, (2 * c0 - 2 * k * k) / a0,
                        (k * k - c1 * k + c0) / a0});
  }
  if (order % 2 == 1) {
    const double a0 = k + warped;
    sections.push_back({warped / a0, warped / a0, 0.0, (warped - k) / a0, 0.0});
  }
  return sections;
}

void run_forward(std::vector<double>* x, const std::vector<Biquad>& sections) {
  for (const Biquad& s : sections) {
    // Start in the steady state of the first sample, so edges do not ring.
    const double gain = (s.b0 + s.b1 + s.b2) / (1.0 + s.a1 + s.a2);
    const double x0 = (*x)[0], y0 = gain * x0;
    double z2 = s.b2 * x0 - s.a2 * y0;
    double z1 = s.b1 * x0 - s.a1 * y0 + z2;
    for (double& value : *x) {
      const double in = value;
      const double out = s.b0 * in + z1;
      z1 = s.b1 * in - s.a1 * out + z2;
      z2 = s.b2 * in - s.a2 * out;
      value = out;
    }
  }
}

std::vector<double> differentiate(const std::vector<double>& x, double dt, Difference kind) {
  const size_t n = x.size();
  std::vector<double> d(n, 0.0);
  if (kind == Difference::kForward) {
    for (size_t k = 0; k + 1 < n; ++k) d[k] = (x[k + 1] - x[k]) / dt;
    d[n - 1] = d[n - 2];
  } else {
    for (size_t k = 1; k < n; ++k) d[k] = (x[k] - x[k - 1]) / dt;
    d[0] = 0.0;
  }
  return d;
}

}  // namespace

bool DerivationOptions::IsValid(double dt, std::string* why) const {
  if (!(dt > 0)) {
    if (why) *why = "dt: expected > 0";
    return false;
  }
  if (order < 0 || order > 8) {
    if (why) *why = "order: expected 0..8, got " + std::to_string(order);
    return false;
  }
  if (order > 0 && !(cutoff_hz > 0 && cutoff_hz < 0.5 / dt)) {
    if (why) *why = "cutoff_hz: expected 0 < f0 < " + std::to_string(0.5 / dt) + " (Nyquist), got " +
                    std::to_string(cutoff_hz);
    return false;
  }
  return true;
}

void butterworth_zero_phase(std::vector<double>* signal, double dt, int order, double cutoff_hz) {
  if (order == 0 || signal->empty()) return;
  const auto sections = design_lowpass(order, cutoff_hz, dt);
  run_forward(signal, sections);
  std::vector<double> reversed(signal->rbegin(), signal->rend());
  run_forward(&reversed, sections);
  signal->assign(reversed.rbegin(), reversed.rend());
}

namespace {
void low_pass(std::vector<double>* signal, double dt, const DerivationOptions& o) {
  if (o.zero_phase) return butterworth_zero_phase(signal, dt, o.order, o.cutoff_hz);
  if (o.order > 0 && !signal->empty()) run_forward(signal, design_lowpass(o.order, o.cutoff_hz, dt));
}
}  // namespace

Derivatives derive(const std::vector<double>& position, double dt, const DerivationOptions& options) {
  std::string why;
  if (!options.IsValid(dt, &why)) throw std::invalid_argument("derivation: " + why);
  if (position.size() < 4) throw std::invalid_argument("derivation: expected at least 4 samples, got " +
                                                       std::to_string(position.size()));
  Derivatives out;
  out.v = differentiate(position, dt, options.difference);
  low_pass(&out.v, dt, options);
  out.a = differentiate(out.v, dt, options.difference);
  low_pass(&out.a, dt, options);
  out.j = differentiate(out.a, dt, options.difference);
  low_pass(&out.j, dt, options);
  return out;
}

bool KalmanOptions::IsValid(std::string* why) const {
  if (!(process_noise > 0 && measurement_noise > 0)) {
    if (why) *why = "kalman: expected positive process_noise and measurement_noise";
    return false;
  }
  return true;
}

Derivatives derive_kalman(const std::vector<double>& position, double dt, const KalmanOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("derivation: " + why);
  if (!(dt > 0)) throw std::invalid_argument("derivation: dt: expected > 0");
  if (position.size() < 4) throw std::invalid_argument("derivation: expected at least 4 samples, got " +
                                                       std::to_string(position.size()));
  using Mat4 = Eigen::Matrix4d;
  using Vec4 = Eigen::Vector4d;
  Mat4 A;
  A << 1, dt, dt * dt / 2, dt * dt * dt / 6, 0, 1, dt, dt * dt / 2, 0, 0, 1, dt, 0, 0, 0, 1;
  const Vec4 B(dt * dt * dt / 6, dt * dt / 2, dt, 1);
  const Mat4 Q = options.process_noise * B * B.transpose();
  // Steady state of the predictor's Riccati recursion (observability makes it converge).
  Mat4 P = Mat4::Identity();
  Vec4 K = Vec4::Zero();
  for (int it = 0; it < 100000; ++it) {
    const double s = P(0, 0) + options.measurement_noise;
    const Vec4 K_next = A * P.col(0) / s;
    const Mat4 P_next = A * P * A.transpose() - K_next * s * K_next.transpose() + Q;
    const bool converged = (K_next - K).norm() <= 1e-14 * K_next.norm();
    K = K_next;
    P = 0.5 * (P_next + P_next.transpose());
    if (converged && it > 10) break;
  }
  Derivatives out;
  out.v.resize(position.size());
  out.a.resize(position.size());
  out.j.resize(position.size());
  Vec4 x(position[0], 0, 0, 0);
  for (size_t k = 0; k < position.size(); ++k) {
    out.v[k] = x(1);
    out.a[k] = x(2);
    out.j[k] = x(3);
    x = A * x + K * (position[k] - x(0));  // (A - K C) x + K y
  }
  return out;
}

ProfilePeaks profile_peaks(const Recording& recording, int axis, const DerivationOptions& options) {
  std::vector<double> position(recording.position_kuka.size());
  for (size_t k = 0; k < position.size(); ++k) position[k] = recording.position_kuka[k][axis];
  const Derivatives d = derive(position, recording.meta.dt_s, options);
  const auto max_abs = [](const std::vector<double>& x) {
    double m = 0;
    for (double value : x) m = std::max(m, std::abs(value));
    return m;
  };
  return {axis, max_abs(d.v), max_abs(d.a), max_abs(d.j)};
}

}  // namespace twin::limiter
