// Gaussian kernels (3), the forcing term (2), and its training by locally
// weighted regression or regularised least squares.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "qdmp/errors.hpp"
#include "qdmp/dmp/inline_exp.hpp"
#include "qdmp/limits.hpp"

namespace qdmp {

enum class Regression { LocallyWeighted, RidgeLeastSquares };

// N kernels with centres c_i = exp(-alpha_x i / (N - 1)), i.e. equally spaced
// in time along the phase x of (4), and inverse widths h_i = 1 / (c_{i+1} - c_i)^2
// (h_{N-1} = h_{N-2}), so neighbouring kernels cross at exp(-1/4) of their peak.
// One kernel: centre exp(-alpha_x / 2), h = 1 (the forcing term is then w x).
class GaussianBasis {
 public:
  // A kernel is skipped when its activation is below this fraction of the
  // activation of the most active kernel at x; the forcing term changes by less
  // than about 1e-10 of max |w| (tests compare against all kernels).
  static constexpr double kRelativeTruncation = 1e-10;

  GaussianBasis() = default;
  GaussianBasis(int n_kernels, double alpha_x) : alpha_x_(alpha_x) {
    require_in_range(n_kernels, 1, kMaxKernels, "n_kernels");
    require_positive(alpha_x, "alpha_x");
    centres_.resize(n_kernels);
    widths_.resize(n_kernels);
    if (n_kernels == 1) {
      centres_[0] = std::exp(-0.5 * alpha_x);
      widths_[0] = 1.0;
      return;
    }
    for (int i = 0; i < n_kernels; ++i) centres_[i] = std::exp(-alpha_x * i / (n_kernels - 1));
    for (int i = 0; i + 1 < n_kernels; ++i) {
      const double d = centres_[i + 1] - centres_[i];
      widths_[i] = 1.0 / (d * d);
    }
    widths_[n_kernels - 1] = widths_[n_kernels - 2];
  }

  int size() const { return static_cast<int>(centres_.size()); }
  double alpha_x() const { return alpha_x_; }
  const Eigen::VectorXd& centres() const { return centres_; }
  const Eigen::VectorXd& widths() const { return widths_; }

  // Psi_i(x) = exp(-h_i (x - c_i)^2) (3).
  double activation(int i, double x) const { return std::exp(-exponent(i, x)); }
  double exponent(int i, double x) const {
    const double d = x - centres_[i];
    return widths_[i] * d * d;
  }

  // The kernel whose centre is nearest to x in time.
  int nearest(double x) const {
    const int n = size();
    if (n == 1 || x >= 1.0) return 0;
    if (x <= 0.0) return n - 1;
    const double i = -std::log(x) * (n - 1) / alpha_x_;
    return std::min(n - 1, static_cast<int>(std::lround(i)));
  }

  // The kernel of the largest activation at x (the smallest exponent
  // h_i (x - c_i)^2), walking from kernel i: O(1) from the previous step's
  // answer. The exponent ((x / c_i - 1) / (1 - r))^2 falls, then rises over
  // the kernels, so the walk ends at its minimum. That is not the kernel
  // nearest to x when the kernels are far apart (3 kernels, alpha_x = 15:
  // at x = 0.3 the nearest is c_1 = 5.5e-4, whose activation is e^-3e5 of
  // c_0's), and the activations are taken relative to this one's.
  int most_active_from(double x, int i) const {
    const int n = size();
    i = std::min(std::max(i, 0), n - 1);
    double e = exponent(i, x);
    while (i + 1 < n) {
      const double next = exponent(i + 1, x);
      if (!(next < e)) break;
      ++i;
      e = next;
    }
    while (i > 0) {
      const double next = exponent(i - 1, x);
      if (!(next < e)) break;
      --i;
      e = next;
    }
    return i;
  }

  // Calls visit(i, psi_i) for the kernels that matter at x: the most active
  // one (most_active_from), then outwards on each side while
  // Psi_i >= kRelativeTruncation * Psi_most, tested on the exponents so that
  // no left-out kernel is evaluated (past x the exponent grows monotonically
  // on either side). `hint`, when given, is the most active kernel of the
  // previous call and is updated. relative: psi_i is Psi_i / Psi_most instead
  // (1 for the most active, which needs no exp; none is above 1).
  template <class Visit>
  void for_active(double x, Visit&& visit, int* hint = nullptr, bool relative = false) const {
    const int n = size();
    const int i0 = most_active_from(x, hint ? *hint : nearest(x));
    if (hint) *hint = i0;
    const double e0 = exponent(i0, x);
    const double limit = e0 + kLogTruncation;
    const double shift = relative ? e0 : 0.0;
    visit(i0, relative ? 1.0 : inline_exp(-e0));
    for (int i = i0 - 1; i >= 0; --i) {
      const double d = x - centres_[i], e = widths_[i] * d * d;
      if (e > limit && centres_[i] >= x) break;
      visit(i, inline_exp(shift - e));
    }
    for (int i = i0 + 1; i < n; ++i) {
      const double d = x - centres_[i], e = widths_[i] * d * d;
      if (e > limit && centres_[i] <= x) break;
      visit(i, inline_exp(shift - e));
    }
  }

  // f(x) = sum_i w_i Psi_i(x) / sum_i Psi_i(x) * x (2), for every column of the
  // weights (one kernel a row) at once. `out` must have weights.cols() rows.
  // The activations are taken relative to the most active kernel's: the ratio is
  // the same, an exp is saved, and far from every centre none underflows.
  template <class Weights, class Out>
  void forcing(double x, const Weights& weights, Out& out, int* hint = nullptr) const {
    accumulate_forcing<false>(x, weights, out, out, hint);
  }

  // f(x) (2) summed over every kernel, with no truncation: the plain path
  // (StepPath::Plain) and the oracle of the tests. The activations are taken
  // relative to the most active kernel's, so that none underflows.
  template <class Weights, class Out>
  void forcing_every_kernel(double x, const Weights& weights, Out& out) const {
    double nearest_exponent = exponent(0, x);
    for (int i = 1; i < size(); ++i) nearest_exponent = std::min(nearest_exponent, exponent(i, x));
    out.setZero();
    double sum = 0.0;
    for (int i = 0; i < size(); ++i) {
      const double psi = std::exp(nearest_exponent - exponent(i, x));
      sum += psi;
      out += psi * weights.row(i).transpose();
    }
    out *= x / sum;
  }

  // f(x) as forcing() gives it, and its slope df/dx over the same kernels
  // from the same activations (dPsi_i/dx = -2 h_i (x - c_i) Psi_i): with
  // m = A / S, A = sum Psi_i w_i, S = sum Psi_i, df/dx = m + x dm/dx and
  // dm/dx = (sum Psi_i' w_i - m sum Psi_i') / S. A common factor of the
  // activations cancels in m, so the relative ones serve here too.
  template <class Weights, class Out>
  void forcing_and_slope(double x, const Weights& weights, Out& out, Out& slope, int* hint = nullptr) const {
    accumulate_forcing<true>(x, weights, out, slope, hint);
  }

  // Weights (N x D) such that f(x_t) approximates target.row(t), each sample
  // t counted with weight[t] (all 1 without `weight`).
  // LocallyWeighted: per kernel, w_i = sum_t Psi_i x_t F_t / sum_t Psi_i x_t^2.
  // RidgeLeastSquares: argmin |Phi w - F|^2 + ridge |w|^2 with
  // Phi_ti = Psi_i(x_t) x_t / sum_j Psi_j(x_t).
  Eigen::MatrixXd fit(const Eigen::VectorXd& x, const Eigen::MatrixXd& target, Regression regression, double ridge,
                      const Eigen::VectorXd* weight = nullptr) const {
    return regression == Regression::LocallyWeighted ? fit_locally_weighted(x, target, weight)
                                                     : fit_ridge(x, target, ridge, weight);
  }

  Eigen::MatrixXd fit_locally_weighted(const Eigen::VectorXd& x, const Eigen::MatrixXd& target,
                                       const Eigen::VectorXd* weight = nullptr) const {
    const int n = size();
    Eigen::MatrixXd numerator = Eigen::MatrixXd::Zero(n, target.cols());
    Eigen::VectorXd denominator = Eigen::VectorXd::Zero(n);
    for (Eigen::Index t = 0; t < x.size(); ++t) {
      const double s = x[t], w = weight ? (*weight)[t] : 1.0;
      for_active(s, [&](int i, double psi) {
        numerator.row(i) += (w * psi * s) * target.row(t);
        denominator[i] += w * psi * s * s;
      });
    }
    // A kernel that no sample reached within the truncation (a demo with fewer
    // samples than kernels) is fitted from all samples, untruncated.
    for (int i = 0; i < n; ++i) {
      if (denominator[i] > 0.0) continue;
      for (Eigen::Index t = 0; t < x.size(); ++t) {
        const double psi = activation(i, x[t]) * (weight ? (*weight)[t] : 1.0);
        numerator.row(i) += (psi * x[t]) * target.row(t);
        denominator[i] += psi * x[t] * x[t];
      }
    }
    Eigen::MatrixXd weights(n, target.cols());
    for (int i = 0; i < n; ++i)
      weights.row(i) = denominator[i] > 0.0 ? Eigen::RowVectorXd(numerator.row(i) / denominator[i])
                                            : Eigen::RowVectorXd::Zero(target.cols());
    return weights;
  }

  // The normal equations are summed over the kernels that matter at each
  // sample (for_active; a left-out activation is below 1e-10 of the most active
  // one), so a fit costs O(samples) and no dense N x K matrix is formed. Those
  // kernels are a contiguous run, so each sample adds a rank-1 update to one
  // block of the normal matrix (its lower triangle: the one LDLT reads). A
  // kernel that no sample reached (a demo with fewer samples than kernels)
  // takes its column from every sample, untruncated.
  Eigen::MatrixXd fit_ridge(const Eigen::VectorXd& x, const Eigen::MatrixXd& target, double ridge,
                            const Eigen::VectorXd* weight = nullptr) const {
    require(std::isfinite(ridge) && ridge >= 0.0, "ridge", "must be a finite number >= 0");
    const int n = size();
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(n, n);
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, target.cols());
    Eigen::VectorXd psi(n);
    int hint = nearest(x.size() > 0 ? x[0] : 1.0);
    for (Eigen::Index t = 0; t < x.size(); ++t) {
      int first = n, last = -1;
      double sum = 0.0;
      for_active(x[t], [&](int i, double p) {
        psi[i] = p;
        first = std::min(first, i);
        last = std::max(last, i);
        sum += p;
      }, &hint);
      if (!(sum > 0.0)) continue;
      const double w = weight ? (*weight)[t] : 1.0;
      const double factor = x[t] / sum;
      for (int b = first; b <= last; ++b) psi[b] *= factor;
      for (int b = first; b <= last; ++b) {
        const double wb = w * psi[b];
        double* column = &normal(0, b);
        for (int a = b; a <= last; ++a) column[a] += wb * psi[a];
      }
      for (Eigen::Index c = 0; c < target.cols(); ++c) {
        const double wt = w * target(t, c);
        double* column = &rhs(0, c);
        for (int b = first; b <= last; ++b) column[b] += wt * psi[b];
      }
    }
    Eigen::VectorXd sums;  // of every activation at each sample, once a kernel needs them
    for (int i = 0; i < n; ++i) {
      if (normal(i, i) > 0.0) continue;
      if (sums.size() == 0) {
        sums = Eigen::VectorXd::Zero(x.size());
        for (Eigen::Index t = 0; t < x.size(); ++t)
          for (int j = 0; j < n; ++j) sums[t] += activation(j, x[t]);
      }
      normal.row(i).setZero();
      normal.col(i).setZero();
      rhs.row(i).setZero();
      for (Eigen::Index t = 0; t < x.size(); ++t) {
        const double sum = sums[t];
        const double w = weight ? (*weight)[t] : 1.0;
        const double pi = sum > 0.0 ? activation(i, x[t]) * x[t] / sum : 0.0;
        rhs.row(i) += (w * pi) * target.row(t);
        for (int j = 0; j < n; ++j) {
          const double pj = sum > 0.0 ? activation(j, x[t]) * x[t] / sum : 0.0;
          normal(std::max(i, j), std::min(i, j)) += w * pi * pj;
        }
      }
    }
    normal.diagonal().array() += std::max(ridge, 1e-12 * normal.diagonal().maxCoeff());
    return normal.selfadjointView<Eigen::Lower>().ldlt().solve(rhs);
  }

 private:
  double alpha_x_ = 0.0;
  static constexpr double kLogTruncation = 23.025850929940457;  // -ln(kRelativeTruncation)
  Eigen::VectorXd centres_, widths_;

  // The sums of forcing() and forcing_and_slope(). A fixed-size term
  // (orientation's 3) is summed in locals, which stay in registers in the
  // kernel loop; so is a dynamic one of 3 (a 3-D position), whose loop over
  // its entries would otherwise cost more than the rest of the sum; any
  // other in place.
  template <bool kSlope, class Weights, class Out>
  void accumulate_forcing(double x, const Weights& weights, Out& out, Out& slope, int* hint) const {
    if constexpr (Out::SizeAtCompileTime != Eigen::Dynamic) {
      typename Out::PlainObject f, df;
      sum_forcing<kSlope>(x, weights, f, df, hint);
      out = f;
      if (kSlope) slope = df;
    } else if (weights.cols() == 3) {
      Eigen::Vector3d f, df;
      sum_forcing<kSlope>(x, weights, f, df, hint);
      out = f;
      if (kSlope) slope = df;
    } else {
      sum_forcing<kSlope>(x, weights, out, slope, hint);
    }
  }

  template <bool kSlope, class Weights, class Out>
  void sum_forcing(double x, const Weights& weights, Out& out, Out& slope, int* hint) const {
    constexpr int kSize = Out::SizeAtCompileTime;
    const auto row = [&](int i) {
      if constexpr (kSize != Eigen::Dynamic)
        return weights.row(i).template head<kSize>().transpose();
      else
        return weights.row(i).transpose();
    };
    out.setZero();
    if (kSlope) slope.setZero();
    double sum = 0.0, sum_rate = 0.0;
    for_active(
        x,
        [&](int i, double psi) {
          sum += psi;
          out += psi * row(i);
          if (kSlope) {
            const double rate = -2.0 * widths_[i] * (x - centres_[i]) * psi;  // dPsi_i/dx, relative
            sum_rate += rate;
            slope += rate * row(i);
          }
        },
        hint, true);
    const double inv_sum = 1.0 / sum;  // sum >= 1: the most active kernel counts 1
    out *= inv_sum;                    // m = A / S
    if (kSlope) slope = (slope - sum_rate * out) * (x * inv_sum) + out;  // m + x dm/dx
    out *= x;
  }
};

}  // namespace qdmp
