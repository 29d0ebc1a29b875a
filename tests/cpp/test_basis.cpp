// Kernels, the truncated forcing term against the full sum, and training.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>
#include <cstdio>
#include <random>

#include "helpers.hpp"
#include "qdmp/dmp/basis.hpp"
#include "qdmp/lie/finite_difference.hpp"
#include "qdmp/dmp/inline_exp.hpp"
#include "qdmp/dmp/phase.hpp"

using namespace qdmp;

namespace {
// |a - b| in units of the last place of b.
double ulps(double a, long double exact) {
  const double b = static_cast<double>(exact);
  const double ulp = std::nextafter(b, INFINITY) - b;
  return static_cast<double>(std::abs(static_cast<long double>(a) - exact) / ulp);
}
}  // namespace

// The kernels' exp: within 1.5 ulp of the exact value (long double's expl) over
// the exponents the forcing term takes, [-30, 0], over the whole normal range,
// and near 0, at a million points each; at the edges of the range and at the
// special values it returns what std::exp returns.
TEST(InlineExp, IsWithinOneAndAHalfUlpOfTheExactValue) {
  std::mt19937_64 rng(5);
  const double ranges[][2] = {{-30.0, 0.0}, {-707.9, 707.9}, {-1e-3, 1e-3}};
  for (const auto& range : ranges) {
    std::uniform_real_distribution<double> a(range[0], range[1]);
    double worst = 0.0, worst_at = 0.0;
    for (int i = 0; i < 1000000; ++i) {
      const double v = a(rng);
      const double err = ulps(inline_exp(v), std::exp(static_cast<long double>(v)));
      if (err > worst) worst = err, worst_at = v;
    }
    EXPECT_LE(worst, 1.5) << "in [" << range[0] << ", " << range[1] << "], worst at a = " << worst_at;
  }
  for (int j = 0; j <= 64; ++j) {  // the table's points, exact to rounding
    const double v = j * std::log(2.0) / 64.0 - 20.0 * std::log(2.0);
    EXPECT_LE(ulps(inline_exp(v), std::exp(static_cast<long double>(v))), 1.5) << "a = " << v;
  }
  EXPECT_EQ(inline_exp(0.0), 1.0);
  EXPECT_EQ(inline_exp(-0.0), 1.0);
  for (double v : {-707.999, 707.999})  // the last of the inline range
    EXPECT_LE(ulps(inline_exp(v), std::exp(static_cast<long double>(v))), 1.5) << "a = " << v;
  for (double v : {-708.0, 708.0, -745.0, -745.2, -746.0, 709.7, 710.0, -HUGE_VAL, HUGE_VAL})
    EXPECT_EQ(inline_exp(v), std::exp(v)) << "a = " << v;
  EXPECT_TRUE(std::isnan(inline_exp(NAN)));
}

TEST(Basis, CentresAreEquallySpacedInTime) {
  const GaussianBasis basis(60, kDefaultAlphaX);
  EXPECT_DOUBLE_EQ(basis.centres()[0], 1.0);
  EXPECT_NEAR(basis.centres()[59], 0.01, 1e-12);
  for (int i = 0; i < 60; ++i) EXPECT_NEAR(basis.centres()[i], phase_at(i / 59.0, 1.0, kDefaultAlphaX), 1e-12);
  // Neighbours cross at exp(-1/4) of their peak.
  for (int i = 0; i + 1 < 60; ++i)
    EXPECT_NEAR(basis.activation(i, basis.centres()[i + 1]), std::exp(-1.0), 1e-12);
}

TEST(Basis, RejectsBadArguments) {
  EXPECT_THROW(GaussianBasis(0, 1.0), InvalidArgument);
  EXPECT_THROW(GaussianBasis(10, -1.0), InvalidArgument);
  EXPECT_THROW(GaussianBasis(10, NAN), InvalidArgument);
}

TEST(Basis, TruncatedForcingEqualsTheFullSum) {
  std::mt19937 rng(11);
  for (int n : {1, 2, 10, 60, 240}) {
    const GaussianBasis basis(n, kDefaultAlphaX);
    const Eigen::MatrixXd w = test::random_weights(rng, n);
    for (double x : {1.0, 0.999, 0.7, 0.3, 0.05, 0.0101, 0.01, 0.005, 1e-4, 1e-9}) {
      Vec3 fast, full;
      basis.forcing(x, w, fast);
      test::forcing_all_kernels(basis, x, w, full);
      EXPECT_MATRIX_NEAR(fast, full, 1e-8 * 100.0) << "n = " << n << ", x = " << x;
    }
  }
}

// Few kernels far apart (a large alpha_x): the kernel nearest to x is not
// the most active one (3 kernels, alpha_x = 15, x = 0.3: c_1 = 5.5e-4 is
// nearer than c_0 = 1, its activation e^-3e5 of c_0's). The activations are
// taken relative to the most active kernel, so none overflows; relative to
// the nearest, the step's walk from the previous kernel gave NaN. Every x
// of a run (decreasing, with the step's hint) and each alone, against the
// full sum.
TEST(Basis, ForcingWhereTheNearestKernelIsNotTheMostActive) {
  std::mt19937 rng(16);
  for (double alpha_x : {kDefaultAlphaX, 10.0, 15.0, 25.0}) {
    for (int n : {2, 3, 4, 5, 8}) {
      const GaussianBasis basis(n, alpha_x);
      const Eigen::MatrixXd w = test::random_weights(rng, n);
      int hint = 0;
      for (int k = 0; k <= 400; ++k) {
        const double x = std::exp(-alpha_x * 1.5 * k / 400.0);
        Vec3 walked, alone, slope, full;
        basis.forcing(x, w, walked, &hint);
        basis.forcing_and_slope(x, w, alone, slope);
        test::forcing_all_kernels(basis, x, w, full);
        ASSERT_TRUE(walked.allFinite() && slope.allFinite())
            << "alpha_x = " << alpha_x << ", n = " << n << ", x = " << x;
        EXPECT_MATRIX_NEAR(walked, full, 1e-9 * 100.0 * x + 1e-300) << "alpha_x = " << alpha_x << ", n = " << n;
        EXPECT_MATRIX_NEAR(alone, full, 1e-9 * 100.0 * x + 1e-300) << "alpha_x = " << alpha_x << ", n = " << n;
      }
    }
  }
}

TEST(Basis, ForcingWhereEveryActivationUnderflows) {
  // 2000 kernels and x far below the last centre: every Psi_i(x) underflows
  // to 0, but the forcing term takes the activations relative to the nearest
  // kernel's, so it is the nearest kernel's weight times x, finite.
  const int n = 2000;
  const GaussianBasis basis(n, kDefaultAlphaX);
  ASSERT_EQ(basis.activation(n - 1, 1e-9), 0.0);
  std::mt19937 rng(12);
  const Eigen::MatrixXd w = test::random_weights(rng, n);
  Vec3 f;
  basis.forcing(1e-9, w, f);
  EXPECT_MATRIX_NEAR(f, Vec3(1e-9 * w.row(n - 1).transpose()), 1e-22);
}

TEST(Basis, ForcingSlopeMatchesFiniteDifferences) {
  // df/dx against central differences of the untruncated sum, with a step
  // far below the kernels' width at x, compared relative to the largest slope.
  std::mt19937 rng(13);
  for (int n : {1, 2, 10, 60, 240}) {
    const GaussianBasis basis(n, kDefaultAlphaX);
    const Eigen::MatrixXd w = test::random_weights(rng, n);
    for (double x : {1.0, 0.999, 0.7, 0.3, 0.05, 0.0101, 0.01, 0.005, 1e-4}) {
      Vec3 f, slope, plain;
      basis.forcing_and_slope(x, w, f, slope);
      basis.forcing(x, w, plain);
      EXPECT_EQ(f, plain) << "the value must not depend on whether the slope is asked for";
      const double step = 1e-6 * x;
      const Vec3 fd = numerical_derivative(
          [&](double s) {
            Vec3 out;
            test::forcing_all_kernels(basis, s, w, out);
            return out;
          },
          x, step);
      EXPECT_MATRIX_NEAR(slope, fd, 1e-6 * (1.0 + fd.cwiseAbs().maxCoeff())) << "n = " << n << ", x = " << x;
    }
  }
}

// A sample's weight in fit() counts it that many times: weights of 1, 2 and
// 3 equal the unweighted fit of the samples repeated so; all 1, the
// unweighted fit bit for bit. Both regressions, and a kernel count above the
// sample count (the untruncated columns of unreached kernels).
TEST(Basis, ASamplesWeightCountsItThatManyTimes) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int kernels : {12, 40}) {
    const GaussianBasis basis(kernels, kDefaultAlphaX);
    const int n = 30;
    Eigen::VectorXd x(n), weight(n);
    Eigen::MatrixXd target(n, 2);
    std::vector<int> repeat;
    for (int k = 0; k < n; ++k) {
      x[k] = phase_at(unit(rng), 1.0, kDefaultAlphaX);
      target.row(k) << unit(rng) - 0.5, 3.0 * unit(rng);
      weight[k] = 1 + k % 3;
      for (int r = 0; r < weight[k]; ++r) repeat.push_back(k);
    }
    Eigen::VectorXd x_repeated(repeat.size());
    Eigen::MatrixXd target_repeated(repeat.size(), 2);
    for (size_t j = 0; j < repeat.size(); ++j) {
      x_repeated[j] = x[repeat[j]];
      target_repeated.row(j) = target.row(repeat[j]);
    }
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(n);
    for (Regression r : {Regression::LocallyWeighted, Regression::RidgeLeastSquares}) {
      SCOPED_TRACE(kernels);
      const Eigen::MatrixXd weighted = basis.fit(x, target, r, 1e-6, &weight);
      EXPECT_MATRIX_NEAR(weighted, basis.fit(x_repeated, target_repeated, r, 1e-6), 1e-9 * (1.0 + weighted.norm()));
      EXPECT_TRUE((basis.fit(x, target, r, 1e-6, &ones).array() == basis.fit(x, target, r, 1e-6).array()).all());
    }
  }
}

TEST(Basis, LocallyWeightedRegressionFitsASmoothTarget) {
  const int n_samples = 1000;
  Eigen::VectorXd x(n_samples);
  Eigen::MatrixXd target(n_samples, 1);
  for (int k = 0; k < n_samples; ++k) {
    const double t = k / (n_samples - 1.0);
    x[k] = phase_at(t, 1.0, kDefaultAlphaX);
    target(k, 0) = std::sin(2 * kPi * t) + 0.5 * t;
  }
  const GaussianBasis basis(60, kDefaultAlphaX);
  for (Regression r : {Regression::LocallyWeighted, Regression::RidgeLeastSquares}) {
    const Eigen::MatrixXd w = basis.fit(x, target, r, 1e-9);
    double worst = 0, sum2 = 0;
    for (int k = 0; k < n_samples; ++k) {
      Eigen::Matrix<double, 1, 1> f;
      basis.forcing(x[k], w, f);
      worst = std::max(worst, std::abs(f[0] - target(k, 0)));
      sum2 += std::pow(f[0] - target(k, 0), 2);
    }
    const double rms = std::sqrt(sum2 / n_samples);
    std::printf("regression %d: rms %.2e, worst %.2e\n", int(r), rms, worst);
    // Locally weighted regression ignores the normalisation of (2) and is
    // worst at the ends of the phase; least squares fits the whole of it.
    EXPECT_LT(rms, r == Regression::LocallyWeighted ? 0.03 : 1e-3);
    EXPECT_LT(worst, r == Regression::LocallyWeighted ? 0.15 : 1e-2);
  }
}

// The dense normal equations of the ridge fit, every kernel at every sample.
Eigen::MatrixXd ridge_dense(const GaussianBasis& basis, const Eigen::VectorXd& x, const Eigen::MatrixXd& target,
                            double ridge) {
  Eigen::MatrixXd phi(x.size(), basis.size());
  for (Eigen::Index t = 0; t < x.size(); ++t) {
    double sum = 0.0;
    for (int i = 0; i < basis.size(); ++i) sum += (phi(t, i) = basis.activation(i, x[t]));
    phi.row(t) *= x[t] / sum;
  }
  Eigen::MatrixXd normal = phi.transpose() * phi;
  normal.diagonal().array() += std::max(ridge, 1e-12 * normal.diagonal().maxCoeff());
  return normal.ldlt().solve(phi.transpose() * target);
}

TEST(Basis, RidgeOverActiveKernelsEqualsTheDenseNormalEquations) {
  for (int samples : {5, 40, 1000}) {
    Eigen::VectorXd x(samples);
    Eigen::MatrixXd target(samples, 2);
    for (int k = 0; k < samples; ++k) {
      const double t = k / (samples - 1.0);
      x[k] = phase_at(t, 1.0, kDefaultAlphaX);
      target.row(k) << std::sin(3 * t) * 50.0, std::cos(7 * t);
    }
    for (int kernels : {1, 10, 60}) {
      const GaussianBasis basis(kernels, kDefaultAlphaX);
      const Eigen::MatrixXd dense = ridge_dense(basis, x, target, 1e-9);
      const Eigen::MatrixXd sparse = basis.fit_ridge(x, target, 1e-9);
      // Compared through the forcing term they give, where the fit is determined.
      for (int k = 0; k < samples; ++k) {
        Eigen::Vector2d a, b;
        basis.forcing(x[k], dense, a);
        basis.forcing(x[k], sparse, b);
        EXPECT_MATRIX_NEAR(a, b, 1e-6 * (1.0 + a.norm())) << samples << " samples, " << kernels << " kernels";
      }
      EXPECT_TRUE(sparse.allFinite());
    }
  }
}

TEST(Basis, FewerSamplesThanKernelsStillGivesFiniteWeights) {
  Eigen::VectorXd x(5);
  Eigen::MatrixXd target(5, 2);
  for (int k = 0; k < 5; ++k) {
    x[k] = phase_at(k / 4.0, 1.0, kDefaultAlphaX);
    target.row(k) << k, -k;
  }
  const GaussianBasis basis(60, kDefaultAlphaX);
  const Eigen::MatrixXd w = basis.fit_locally_weighted(x, target);
  EXPECT_TRUE(w.allFinite());
  EXPECT_GT(w.cwiseAbs().maxCoeff(), 0.0);
}
