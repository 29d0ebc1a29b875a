// Kernels, the truncated forcing term against the full sum, and training.
#include <gtest/gtest.h>

#include <cstdio>

#include "helpers.hpp"
#include "qdmp/basis.hpp"
#include "qdmp/phase.hpp"

using namespace qdmp;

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
    Eigen::MatrixXd w(n, 3);
    for (int i = 0; i < n; ++i) w.row(i) = test::random_vector(rng, 100.0).transpose();
    for (double x : {1.0, 0.999, 0.7, 0.3, 0.05, 0.0101, 0.01, 0.005, 1e-4, 1e-9}) {
      Vec3 fast, full;
      basis.forcing(x, w, fast);
      test::forcing_all_kernels(basis, x, w, full);
      EXPECT_MATRIX_NEAR(fast, full, 1e-8 * 100.0) << "n = " << n << ", x = " << x;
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
  Eigen::MatrixXd w(n, 3);
  for (int i = 0; i < n; ++i) w.row(i) = test::random_vector(rng, 100.0).transpose();
  Vec3 f;
  basis.forcing(1e-9, w, f);
  EXPECT_MATRIX_NEAR(f, Vec3(1e-9 * w.row(n - 1).transpose()), 1e-22);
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
