// The period of a recording of a few cycles, and its mean cycle as a
// Fourier series in the phase.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "qdmp/errors.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// The coarse estimate looks at most this many evenly spaced samples (its
// cost grows with their square).
constexpr Eigen::Index kPeriodSamples = 4000;

namespace detail {

// A recording's cycle as a Fourier series in its phase phi = 2 pi (t - t0) /
// period, fitted by least squares to every sample: the cycles are averaged
// and the noise with them, and the cycle's rates in phi come from the series,
// not from differences of noisy samples. kHarmonicsPerKernel harmonics a
// kernel: the detail the kernels can carry.
constexpr double kHarmonicsPerKernel = 0.25;

struct FourierCycle {
  Eigen::RowVectorXd mean;
  Eigen::MatrixXd cosine, sine;  // harmonics x D

  FourierCycle(const Eigen::VectorXd& phi, const Eigen::MatrixXd& values, int harmonics) {
    const Eigen::Index n = phi.size(), columns = 2 * harmonics + 1;
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(columns, columns), rhs = Eigen::MatrixXd::Zero(columns, values.cols());
    Eigen::VectorXd row(columns);
    for (Eigen::Index k = 0; k < n; ++k) {
      row[0] = 1.0;
      for (int h = 1; h <= harmonics; ++h) row[2 * h - 1] = std::cos(h * phi[k]), row[2 * h] = std::sin(h * phi[k]);
      normal.selfadjointView<Eigen::Lower>().rankUpdate(row);
      rhs += row * values.row(k);
    }
    normal.diagonal().array() += 1e-12 * normal.diagonal().maxCoeff();
    const Eigen::MatrixXd c = normal.selfadjointView<Eigen::Lower>().ldlt().solve(rhs);
    mean = c.row(0);
    cosine.resize(harmonics, values.cols());
    sine.resize(harmonics, values.cols());
    for (int h = 1; h <= harmonics; ++h) cosine.row(h - 1) = c.row(2 * h - 1), sine.row(h - 1) = c.row(2 * h);
  }

  // The sum of squares the series leaves unexplained at the samples.
  double residual(const Eigen::VectorXd& phi, const Eigen::MatrixXd& values) const {
    Eigen::RowVectorXd y, dy, ddy;
    double sum = 0.0;
    for (Eigen::Index k = 0; k < phi.size(); ++k) {
      at(phi[k], y, dy, ddy);
      sum += (values.row(k) - y).squaredNorm();
    }
    return sum;
  }

  // The cycle at phi and its first and second derivatives in phi.
  void at(double phi, Eigen::RowVectorXd& y, Eigen::RowVectorXd& dy, Eigen::RowVectorXd& ddy) const {
    y = mean;
    dy.setZero(mean.size());
    ddy.setZero(mean.size());
    for (Eigen::Index h = 1; h <= cosine.rows(); ++h) {
      const double c = std::cos(h * phi), s = std::sin(h * phi), hh = static_cast<double>(h * h);
      y += c * cosine.row(h - 1) + s * sine.row(h - 1);
      dy += static_cast<double>(h) * (c * sine.row(h - 1) - s * cosine.row(h - 1));
      ddy -= hh * (c * cosine.row(h - 1) + s * sine.row(h - 1));
    }
  }
};

// values (N x D) resampled at n evenly spaced times over t's span, each column
// less its mean.
inline Eigen::MatrixXd evenly_resampled(const Eigen::VectorXd& t, const Eigen::MatrixXd& values, Eigen::Index n) {
  Eigen::MatrixXd out(n, values.cols());
  const double t0 = t[0], span = t[t.size() - 1] - t0;
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double ti = t0 + span * static_cast<double>(i) / static_cast<double>(n - 1);
    while (k + 2 < t.size() && t[k + 1] < ti) ++k;
    const double a = std::clamp((ti - t[k]) / (t[k + 1] - t[k]), 0.0, 1.0);
    out.row(i) = (1.0 - a) * values.row(k) + a * values.row(k + 1);
  }
  out.rowwise() -= out.colwise().mean();
  return out;
}

// The mean square difference of x and x `lag` samples later (the
// difference function of de Cheveigne and Kawahara's YIN).
inline double difference(const Eigen::MatrixXd& x, Eigen::Index lag) {
  const Eigen::Index n = x.rows() - lag;
  return (x.bottomRows(n) - x.topRows(n)).squaredNorm() / static_cast<double>(n);
}

// The period (in samples of x) from YIN: the first dip of the cumulative-mean
// normalised difference below kYinThreshold (else its lowest point) within
// half the recording, refined between samples by a parabola.
constexpr double kYinThreshold = 0.2;

inline double coarse_period(const Eigen::MatrixXd& x, const char* argument) {
  const Eigen::Index half = x.rows() / 2;
  std::vector<double> d(static_cast<std::size_t>(half + 2), 1.0);
  double sum = 0.0;
  for (Eigen::Index l = 1; l <= half + 1; ++l) {
    const double value = difference(x, l);
    sum += value;
    d[static_cast<std::size_t>(l)] = sum > 0.0 ? value * static_cast<double>(l) / sum : 1.0;
  }
  Eigen::Index lag = 0, lowest = 2;
  for (Eigen::Index l = 2; l <= half; ++l) {
    const double v = d[static_cast<std::size_t>(l)];
    if (v < d[static_cast<std::size_t>(lowest)]) lowest = l;
    if (v < kYinThreshold && v <= d[static_cast<std::size_t>(l - 1)] && v <= d[static_cast<std::size_t>(l + 1)]) {
      lag = l;
      break;
    }
  }
  if (lag == 0) {
    if (!(d[static_cast<std::size_t>(lowest)] < 0.5) || lowest >= half)
      fail(argument, "shows no repeating cycle within half the recording: a rhythmic DMP learns from at least two "
                     "cycles of one motion, or give the period");
    lag = lowest;
  }
  const double a = d[static_cast<std::size_t>(lag - 1)], b = d[static_cast<std::size_t>(lag)],
               c = d[static_cast<std::size_t>(lag + 1)];
  const double curvature = a - 2.0 * b + c;
  return static_cast<double>(lag) + (curvature > 0.0 ? 0.5 * (a - c) / curvature : 0.0);
}

// The period in [lo, hi] whose Fourier series of `harmonics` leaves the least
// unexplained (golden-section search).
inline double best_fitting_period(const Eigen::VectorXd& t, const Eigen::MatrixXd& values, double lo, double hi,
                                  int harmonics) {
  const auto residual = [&](double period) {
    const Eigen::VectorXd phi = (t.array() - t[0]) * (2.0 * kPi / period);
    return FourierCycle(phi, values, harmonics).residual(phi, values);
  };
  const double ratio = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = lo, b = hi, c = b - ratio * (b - a), d = a + ratio * (b - a);
  double fc = residual(c), fd = residual(d);
  for (int i = 0; i < 40; ++i) {
    if (fc < fd) {
      b = d, d = c, fd = fc;
      c = b - ratio * (b - a);
      fc = residual(c);
    } else {
      a = c, c = d, fc = fd;
      d = a + ratio * (b - a);
      fd = residual(d);
    }
  }
  return 0.5 * (a + b);
}

}  // namespace detail

// The period (s) of a recording `values` (N x D, one sample a row) at times
// t: YIN's estimate (detail::coarse_period), then the period whose Fourier
// series fits every sample best, first with 2 harmonics within 3 % of it
// and then with 8 within 0.5 % (the least-squares period of a periodic
// signal in noise). Throws when the recording does not move or holds less
// than two cycles of a repeating motion.
inline double estimate_period(const Eigen::VectorXd& t, const Eigen::MatrixXd& values, const char* argument) {
  const double range = (values.colwise().maxCoeff() - values.colwise().minCoeff()).maxCoeff();
  const double size = values.cwiseAbs().maxCoeff();
  if (!(range > 1e-9 * std::max(size, 1e-300)))
    fail(argument, "does not move: a rhythmic DMP needs a recording of a repeating motion");
  const Eigen::Index n = std::min<Eigen::Index>(std::max<Eigen::Index>(t.size(), 16), kPeriodSamples);
  const double interval = (t[t.size() - 1] - t[0]) / static_cast<double>(n - 1);
  const double coarse = detail::coarse_period(detail::evenly_resampled(t, values, n), argument) * interval;
  const double first = detail::best_fitting_period(t, values, 0.97 * coarse, 1.03 * coarse, 2);
  return detail::best_fitting_period(t, values, 0.995 * first, 1.005 * first, 8);
}

}  // namespace qdmp
