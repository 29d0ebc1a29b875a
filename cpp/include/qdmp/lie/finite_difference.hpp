// Central finite differences, shipped so that users can check the analytic
// Jacobians of qdmp (and their own) the way qdmp's tests do.
#pragma once

#include <Eigen/Core>

namespace qdmp {

// d f / d x at x by central differences with step h: column j is
// (f(x + h e_j) - f(x - h e_j)) / (2 h). f maps an N-vector to an M-vector.
template <int M, int N, class Function>
Eigen::Matrix<double, M, N> numerical_jacobian(Function&& f, const Eigen::Matrix<double, N, 1>& x,
                                               double h = 1e-6) {
  Eigen::Matrix<double, M, N> J;
  for (int j = 0; j < N; ++j) {
    Eigen::Matrix<double, N, 1> xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    J.col(j) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

// d/dt of a curve g(t) at t by central differences.
template <class Curve>
auto numerical_derivative(Curve&& g, double t, double h = 1e-6) {
  using Value = decltype(g(t));
  return Value((g(t + h) - g(t - h)) / (2.0 * h));
}

}  // namespace qdmp
