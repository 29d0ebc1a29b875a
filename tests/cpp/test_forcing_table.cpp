// The step's forcing term: the table against the full kernel sum, its slope,
// where it falls back to the sum, and the step's memo built on it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "helpers.hpp"
#include "qdmp/lie/finite_difference.hpp"
#include "qdmp/dmp/forcing_table.hpp"
#include "qdmp/dmp/integrator.hpp"
#include "qdmp/dmp/phase.hpp"

using namespace qdmp;

namespace {
using Weights3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

ForcingTable<Weights3> table_of(const GaussianBasis& basis, const Weights3& w) {
  ForcingTable<Weights3> table;
  table.build(basis, w);
  return table;
}

}  // namespace

// m = f / x from the table is within 2e-11 of max |w| of the sum over every
// kernel, for few and many kernels, small and large alpha_x, weights from
// 1e-3 to 1e5, at x from 1 to the table's end (log-uniform): closer than
// forcing()'s truncated sum may be (1e-10).
TEST(ForcingTable, FollowsTheFullKernelSum) {
  std::mt19937 rng(31);
  for (double alpha_x : {1.0, kDefaultAlphaX, 15.0}) {
    for (int n : {2, 3, 5, 10, 30, 60, 240}) {
      const GaussianBasis basis(n, alpha_x);
      for (double scale : {1e-3, 1e2, 1e5}) {
        const Weights3 w = test::random_weights<Weights3>(rng, n, scale);
        const ForcingTable<Weights3> table = table_of(basis, w);
        if (!table.tabulated()) {
          std::printf("alpha_x = %g, n = %d: not tabulated\n", alpha_x, n);
          continue;
        }
        const double largest = w.cwiseAbs().maxCoeff();
        std::uniform_real_distribution<double> s(0.0, -std::log(table.x_end()));
        double worst = 0.0;
        ForcingHint hint;
        for (int k = 0; k < 2000; ++k) {
          const double x = k == 0 ? 1.0 : std::exp(-s(rng));
          Vec3 f, full;
          table.forcing(x, f, hint);
          test::forcing_all_kernels(basis, x, w, full);
          worst = std::max(worst, (f - full).cwiseAbs().maxCoeff() / (x * largest));
        }
        if (scale == 1e2)
          std::printf("alpha_x = %g, n = %3d: %2d pieces a spacing, m off by %.1e of max |w|\n", alpha_x, n,
                      table.pieces_per_spacing(), worst);
        EXPECT_LT(worst, 2e-11) << "alpha_x = " << alpha_x << ", n = " << n << ", scale = " << scale;
      }
    }
  }
}

// The default basis and its neighbours are tabulated; a basis whose kernels
// are too far apart for kMaxPieces (3 kernels, alpha_x = 40: each spacing is
// 20 in s) is not, and its forcing term is forcing()'s, bit for bit.
TEST(ForcingTable, ABasisItCannotHoldIsSummedAsBefore) {
  std::mt19937 rng(32);
  for (int n : {10, 30, 60, 120, 240}) {
    const GaussianBasis basis(n, kDefaultAlphaX);
    EXPECT_TRUE(table_of(basis, test::random_weights<Weights3>(rng, n)).tabulated()) << "n = " << n;
  }
  const GaussianBasis sparse(3, 40.0);
  const Weights3 w = test::random_weights<Weights3>(rng, 3);
  const ForcingTable<Weights3> table = table_of(sparse, w);
  ASSERT_FALSE(table.tabulated());
  const GaussianBasis single(1, kDefaultAlphaX);
  EXPECT_FALSE(table_of(single, test::random_weights<Weights3>(rng, 1)).tabulated()) << "one kernel: f = w x";
  for (double x : {1.0, 0.3, 1e-3, 1e-9}) {
    Vec3 f, expected, slope, expected_slope;
    ForcingHint hint;
    int hint_expected = 0;
    table.forcing_and_slope(x, f, slope, hint);
    sparse.forcing_and_slope(x, w, expected, expected_slope, &hint_expected);
    EXPECT_EQ(f, expected) << "x = " << x;
    EXPECT_EQ(slope, expected_slope) << "x = " << x;
  }
}

// Past the table's end (long after tau) and above x = 1 the kernels are
// summed, as forcing() sums them.
TEST(ForcingTable, OutsideItsRangeTheKernelsAreSummed) {
  std::mt19937 rng(33);
  const GaussianBasis basis(60, kDefaultAlphaX);
  const Weights3 w = test::random_weights<Weights3>(rng, 60);
  const ForcingTable<Weights3> table = table_of(basis, w);
  ASSERT_TRUE(table.tabulated());
  const double spacing = kDefaultAlphaX / 59;
  EXPECT_NEAR(table.x_end(), std::exp(-spacing * (59 + KernelTable::kExtraSpacings)), 1e-15)
      << "the table holds to kExtraSpacings past the last centre";
  for (double x : {table.x_end(), table.x_end() * 0.999, 1e-4, 1e-30, 1.0 + 1e-12, 1.5}) {
    Vec3 f, expected;
    ForcingHint hint;
    int hint_expected = 0;
    table.forcing(x, f, hint);
    basis.forcing(x, w, expected, &hint_expected);
    EXPECT_EQ(f, expected) << "x = " << x;
  }
}

// df/dx from the table against central differences of the full sum.
TEST(ForcingTable, ItsSlopeIsTheForcingTermsDerivative) {
  std::mt19937 rng(34);
  for (int n : {5, 30, 60, 240}) {
    const GaussianBasis basis(n, kDefaultAlphaX);
    const Weights3 w = test::random_weights<Weights3>(rng, n);
    const ForcingTable<Weights3> table = table_of(basis, w);
    ASSERT_TRUE(table.tabulated()) << "n = " << n;
    for (double x : {0.97, 0.6, 0.2, 0.05, 0.012}) {
      Vec3 f, slope, plain;
      ForcingHint hint;
      table.forcing_and_slope(x, f, slope, hint);
      table.forcing(x, plain, hint);
      EXPECT_EQ(f, plain) << "the value must not depend on whether the slope is asked for";
      const Vec3 fd = numerical_derivative(
          [&](double s) {
            Vec3 out;
            test::forcing_all_kernels(basis, s, w, out);
            return out;
          },
          x, 1e-6 * x);
      EXPECT_MATRIX_NEAR(slope, fd, 1e-6 * (1.0 + fd.cwiseAbs().maxCoeff())) << "n = " << n << ", x = " << x;
    }
  }
}

// A position's table (any number of columns, dynamic) gives each column as
// orientation's three-column table gives it.
TEST(ForcingTable, ColumnsAreTabulatedAlike) {
  std::mt19937 rng(35);
  const GaussianBasis basis(40, kDefaultAlphaX);
  const Weights3 w3 = test::random_weights<Weights3>(rng, 40);
  const ForcingTable<Weights3> t3 = table_of(basis, w3);
  for (int dims : {1, 3, 7}) {
    RowMatrix w(40, dims);
    for (int c = 0; c < dims; ++c) w.col(c) = w3.col(c % 3);
    ForcingTable<RowMatrix> table;
    table.build(basis, w);
    ASSERT_TRUE(table.tabulated());
    for (double x : {0.9, 0.33, 0.011}) {
      Vec3 f3, s3;
      Eigen::VectorXd f(dims), slope(dims);
      ForcingHint hint, hint3;
      t3.forcing_and_slope(x, f3, s3, hint3);
      table.forcing_and_slope(x, f, slope, hint);
      for (int c = 0; c < dims; ++c) {
        EXPECT_NEAR(f[c], f3[c % 3], 1e-13 * std::abs(f3[c % 3]) + 1e-300) << "dims = " << dims;
        EXPECT_NEAR(slope[c], s3[c % 3], 1e-12 * std::abs(s3[c % 3]) + 1e-300) << "dims = " << dims;
      }
    }
  }
}

// The step's memo gives the table's value at every phase asked for, also
// when it holds it from an earlier call (two phases at a time).
TEST(ForcingTable, TheMemoGivesTheTablesValue) {
  const GaussianBasis basis(60, kDefaultAlphaX);
  std::mt19937 rng(5);
  const ForcingTable<Weights3> table = table_of(basis, test::random_weights<Weights3>(rng, 60, 1.0));
  ForcingMemo<Vec3> memo;
  memo.resize(3);
  ForcingHint hint;
  for (double x0 = 1.0; x0 > 1e-3; x0 *= std::exp(-kDefaultAlphaX * 1e-3)) {
    const double xs[] = {x0, x0 * 0.999, x0 * 0.999, x0 * 0.998, x0 * 0.998};
    for (double x : xs) {
      Vec3 expected;
      table.forcing(x, expected, hint);
      EXPECT_EQ(memo.at(table, x), expected) << "x = " << x;
    }
  }
}

// A fit keeps the basis's part of the table and sums new weights into it:
// the same forcing term, bit for bit, as a table built afresh; a table moved
// to another basis is that basis's.
TEST(ForcingTable, ARebuildEqualsAFreshTable) {
  std::mt19937 rng(36);
  ForcingTable<Weights3> reused;
  for (int n : {60, 60, 20, 60}) {
    const GaussianBasis basis(n, kDefaultAlphaX);
    const Weights3 w = test::random_weights<Weights3>(rng, n);
    reused.build(basis, w);
    const ForcingTable<Weights3> fresh = table_of(basis, w);
    ASSERT_TRUE(reused.tabulated() && fresh.tabulated());
    for (double x : {0.99, 0.45, 0.03, 0.011}) {
      Vec3 a, b, sa, sb;
      ForcingHint ha, hb;
      reused.forcing_and_slope(x, a, sa, ha);
      fresh.forcing_and_slope(x, b, sb, hb);
      EXPECT_EQ(a, b) << "n = " << n << ", x = " << x;
      EXPECT_EQ(sa, sb) << "n = " << n << ", x = " << x;
    }
  }
}
