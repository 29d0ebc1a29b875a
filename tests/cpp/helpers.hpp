// Test helpers: matrix comparison that prints both sides, and the hand-picked
// quaternion fixtures (identity, near identity, w ~ 0, theta -> pi, random).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "qdmp/dmp/basis.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/lie/quaternion.hpp"

namespace qdmp::test {

template <class A, class B>
::testing::AssertionResult matrices_near(const A& a, const B& b, double tolerance) {
  if (a.rows() != b.rows() || a.cols() != b.cols())
    return ::testing::AssertionFailure() << "shapes differ: " << a.rows() << "x" << a.cols() << " vs " << b.rows()
                                         << "x" << b.cols();
  const double diff = (a - b).cwiseAbs().maxCoeff();
  if (diff <= tolerance) return ::testing::AssertionSuccess();
  std::ostringstream out;
  out << "max |a - b| = " << diff << " > " << tolerance << "\na =\n" << a << "\nb =\n" << b;
  return ::testing::AssertionFailure() << out.str();
}

#define EXPECT_MATRIX_NEAR(a, b, tol) EXPECT_TRUE(::qdmp::test::matrices_near((a), (b), (tol)))

// The forcing term (2) summed over every kernel, without the truncation of
// GaussianBasis::forcing: the oracle of the basis tests.
template <class Weights, class Out>
void forcing_all_kernels(const GaussianBasis& basis, double x, const Weights& weights, Out& out) {
  out.setZero();
  double sum = 0.0;
  for (int i = 0; i < basis.size(); ++i) {
    const double psi = basis.activation(i, x);
    sum += psi;
    out += psi * weights.row(i).transpose();
  }
  if (sum > 0.0) out *= x / sum;
  else out = x * weights.row(basis.nearest(x)).transpose();
}

struct NamedQuat {
  std::string name;
  Quat q;
};

// Unit quaternion with half-angle theta about axis n.
inline Quat axis_angle(double theta, Vec3 n) { return Quat(std::cos(theta), 0, 0, 0) + quat::pure(std::sin(theta) * n.normalized()); }

inline std::vector<NamedQuat> fixtures(int n_random = 20) {
  std::vector<NamedQuat> out = {
      {"identity", quat::identity()},
      {"near identity 1e-9", axis_angle(1e-9, Vec3(1, 2, 3))},
      {"near identity 1e-5", axis_angle(1e-5, Vec3(-1, 0.5, 2))},
      {"small 1e-2", axis_angle(1e-2, Vec3(0, 1, 0))},
      {"series edge 0.02", axis_angle(0.02, Vec3(1, 1, 0))},
      {"w ~ 0", axis_angle(kPi / 2 - 1e-7, Vec3(0.3, -0.2, 0.9))},
      {"w < 0", axis_angle(2.5, Vec3(1, -1, 1))},
      {"theta -> pi", axis_angle(kPi - 1e-4, Vec3(0.2, 0.7, -0.1))},
      // |vec|^2 subnormal: a norm that squares loses digits there.
      {"near identity, |vec| 1e-160", Quat(1.0, 1e-160, -2e-160, 3e-160)},
      {"near -1, |vec| 1e-157", Quat(-1.0, 6.5e-158, 6.5e-158, 6.5e-158)},
      // Subnormal components: theta / |vec| overflows.
      {"near -1, |vec| 4e-311", Quat(-1.0, 2.2e-311, 2.2e-311, 2.2e-311)},
      {"near identity, |vec| 4e-311", Quat(1.0, -2.2e-311, 2.2e-311, 1e-311)},
      {"paper Q0", Quat(-0.0092, -0.7126, 0.7015, 0.0090).normalized()},
      {"paper Qg", Quat(0.8104, 0.3364, 0.2141, 0.4293).normalized()},
  };
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int i = 0; i < n_random; ++i) {
    Quat q(normal(rng), normal(rng), normal(rng), normal(rng));
    out.push_back({"random " + std::to_string(i), q.normalized()});
  }
  return out;
}

inline Vec3 random_vector(std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> normal;
  return scale * Vec3(normal(rng), normal(rng), normal(rng));
}

// Forcing-term weights for n kernels, one random_vector(rng, scale) a row, in
// the layout Weights (the models' column-major one, or the step's row-major).
template <class Weights = Eigen::MatrixXd>
Weights random_weights(std::mt19937& rng, int n, double scale = 100.0) {
  Weights w(n, 3);
  for (int i = 0; i < n; ++i) w.row(i) = random_vector(rng, scale).transpose();
  return w;
}

// Fit options without Ude's checks (ude_max_amplification, ude_max_deviation):
// for tests of (8) on demos it does not follow, as the paper's study runs it.
inline FitOptions ude_unchecked() {
  FitOptions options;
  options.ude_max_amplification = std::numeric_limits<double>::infinity();
  options.ude_max_deviation = std::numeric_limits<double>::infinity();
  return options;
}

// The goal of the paper's fig. 6 (a new goal for the case-1 demo).
inline const Quat kFig6Goal = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();

// The largest change between consecutive rows (a jump in a sampled signal).
inline double max_step(const Vec3Stack& w) {
  double out = 0.0;
  for (Eigen::Index k = 1; k < w.rows(); ++k) out = std::max(out, (w.row(k) - w.row(k - 1)).norm());
  return out;
}

}  // namespace qdmp::test
