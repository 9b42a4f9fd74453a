// Least squares on standardized columns with an intercept, minimum norm: a column
// that never changes (a CoM no payload moves) gets no weight instead of making
// the problem singular. Shared by the linear bounds model and the envelope.
#pragma once

#include <Eigen/Dense>

namespace twin::limiter {

struct LeastSquaresFit {
  Eigen::VectorXd mean, scale;  // per feature
  Eigen::MatrixXd coef;         // features x targets, on standardized features
  Eigen::VectorXd intercept;    // per target
};

// x: rows x features, y: rows x targets.
inline LeastSquaresFit fit_least_squares(const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
  LeastSquaresFit fit;
  const Eigen::Index n = x.rows(), f = x.cols();
  fit.mean = x.colwise().mean().transpose();
  fit.scale.resize(f);
  Eigen::MatrixXd a(n, f + 1);
  for (Eigen::Index c = 0; c < f; ++c) {
    const Eigen::VectorXd centred = x.col(c).array() - fit.mean(c);
    const double sd = std::sqrt(centred.squaredNorm() / static_cast<double>(n));
    fit.scale(c) = sd > 1e-12 * std::max(1.0, std::abs(fit.mean(c))) ? sd : 1.0;
    a.col(c) = centred / fit.scale(c);
  }
  a.col(f).setOnes();
  const Eigen::MatrixXd solution = a.completeOrthogonalDecomposition().solve(y);
  fit.coef = solution.topRows(f);
  fit.intercept = solution.row(f).transpose();
  return fit;
}

}  // namespace twin::limiter
