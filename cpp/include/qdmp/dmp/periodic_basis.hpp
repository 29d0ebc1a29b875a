// The forcing term of a rhythmic DMP: N periodic (von Mises) kernels on the
// phase angle phi, f(phi) = sum_i psi_i(phi) w_i / sum_i psi_i(phi), with
// psi_i(phi) = exp(h (cos(phi - c_i) - 1)), c_i = 2 pi i / N, h = 2.5 N
// (Ijspeert et al. 2013's rhythmic DMP). For the step, f is tabulated over
// one cycle and read by cubic Hermite interpolation (PeriodicForcing).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <string>

#include "qdmp/errors.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// Kernels per radian of width: h = kPeriodicWidth N, so that neighbouring
// kernels (2 pi / N apart) overlap at about exp(-2.5 (2 pi)^2 / (2 N)) of their peak.
constexpr double kPeriodicWidth = 2.5;

class PeriodicBasis {
 public:
  PeriodicBasis() = default;
  explicit PeriodicBasis(int n_kernels) {
    require_in_range(n_kernels, 2, kMaxKernels, "n_kernels");
    n_ = n_kernels;
    h_ = kPeriodicWidth * n_kernels;
  }

  int size() const { return n_; }
  double width() const { return h_; }
  double centre(int i) const { return 2.0 * kPi * i / n_; }

  // The normalised activations psi_i / sum_j psi_j at phi, and, where asked,
  // their derivatives in phi.
  void normalised(double phi, Eigen::VectorXd& out, Eigen::VectorXd* slope = nullptr) const {
    out.resize(n_);
    Eigen::VectorXd dpsi(n_);
    for (int i = 0; i < n_; ++i) {
      const double d = phi - centre(i);
      out[i] = std::exp(h_ * (std::cos(d) - 1.0));
      dpsi[i] = -h_ * std::sin(d) * out[i];
    }
    const double sum = out.sum(), dsum = dpsi.sum();
    if (slope) *slope = (dpsi * sum - out * dsum) / (sum * sum);
    out /= sum;
  }

  // f(phi) (D) summed over every kernel, and its derivative in phi.
  void forcing(double phi, const Eigen::MatrixXd& weights, Eigen::VectorXd& out, Eigen::VectorXd* slope = nullptr) const {
    Eigen::VectorXd a, da;
    normalised(phi, a, slope ? &da : nullptr);
    out = weights.transpose() * a;
    if (slope) *slope = weights.transpose() * da;
  }

  // Weights (N x D) with f(phi_t) ~ target.row(t): argmin |Phi w - F|^2 +
  // ridge |w|^2, Phi_ti the normalised activations. Samples over several
  // cycles are averaged by the least squares themselves.
  Eigen::MatrixXd fit(const Eigen::VectorXd& phi, const Eigen::MatrixXd& target, double ridge) const {
    require(std::isfinite(ridge) && ridge >= 0.0, "ridge", "must be a finite number >= 0");
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(n_, n_);
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n_, target.cols());
    Eigen::VectorXd a;
    for (Eigen::Index t = 0; t < phi.size(); ++t) {
      normalised(phi[t], a);
      normal.selfadjointView<Eigen::Lower>().rankUpdate(a);
      rhs += a * target.row(t);
    }
    normal.diagonal().array() += std::max(ridge, 1e-12 * normal.diagonal().maxCoeff());
    return normal.selfadjointView<Eigen::Lower>().ldlt().solve(rhs);
  }

 private:
  int n_ = 0;
  double h_ = 0.0;
};

// f over one cycle for the step: values and slopes at kTablePointsPerKernel N
// points, read by cubic Hermite interpolation (within 3e-6 of the weights'
// largest magnitude at 16 points a kernel, for random weights;
// tests/cpp/test_rhythmic.cpp), or
// summed over every kernel on the plain path. Allocates nothing to evaluate.
class PeriodicForcing {
 public:
  static constexpr int kTablePointsPerKernel = 16;

  void build(const PeriodicBasis& basis, const Eigen::MatrixXd& weights) {
    basis_ = basis;
    weights_ = weights;
    const int m = kTablePointsPerKernel * basis.size();
    points_ = m;
    step_ = 2.0 * kPi / m;
    value_.resize(m + 1, weights.cols());
    slope_.resize(m + 1, weights.cols());
    Eigen::VectorXd f, df;
    for (int j = 0; j <= m; ++j) {
      basis.forcing(j * step_, weights, f, &df);
      value_.row(j) = f.transpose();
      slope_.row(j) = df.transpose();
    }
    out_.setZero(weights.cols());
    last_phi_ = NAN;
  }

  void use_table(bool table) {
    table_ = table;
    last_phi_ = NAN;
  }

  // f(phi) for any phi (wrapped into one cycle). The last phase's value is
  // kept: Runge-Kutta's two middle stages ask for the same phase.
  const Eigen::VectorXd& at(double phi) {
    if (phi == last_phi_) return table_ ? out_ : plain_;
    last_phi_ = phi;
    if (!table_) {
      basis_.forcing(phi, weights_, plain_);
      return plain_;
    }
    double u = phi / step_;
    u -= points_ * std::floor(u / points_);
    int j = static_cast<int>(u);
    if (j >= points_) j = points_ - 1;
    const double s = u - j, s2 = s * s, s3 = s2 * s;
    const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0, h10 = (s3 - 2.0 * s2 + s) * step_;
    const double h01 = -2.0 * s3 + 3.0 * s2, h11 = (s3 - s2) * step_;
    for (Eigen::Index c = 0; c < out_.size(); ++c)
      out_[c] = h00 * value_(j, c) + h10 * slope_(j, c) + h01 * value_(j + 1, c) + h11 * slope_(j + 1, c);
    return out_;
  }

 private:
  PeriodicBasis basis_;
  Eigen::MatrixXd weights_;
  int points_ = 1;
  double step_ = 1.0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> value_, slope_;
  Eigen::VectorXd out_, plain_;
  bool table_ = true;
  double last_phi_ = NAN;  // the phase of out_ (or plain_)
};

}  // namespace qdmp
