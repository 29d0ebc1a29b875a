// Quaternion identities, the paper's numbers, and every Jacobian and relation
// (19)-(22) against central finite differences, with theta -> 0, theta -> pi
// and w ~ 0 among the fixtures.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "helpers.hpp"
#include "qdmp/lie/finite_difference.hpp"
#include "qdmp/lie/quaternion.hpp"

using namespace qdmp;
using qdmp::test::fixtures;

namespace {

const Quat kPaperQ0 = Quat(-0.0092, -0.7126, 0.7015, 0.0090).normalized();
const Quat kPaperQg = Quat(0.8104, 0.3364, 0.2141, 0.4293).normalized();

// A smooth curve on S^3 with a turning rotation axis, for the relations.
Quat curve(double t) {
  const Vec3 a(0.9 * t + 0.3 * std::sin(3 * t), -0.4 * t * t + 0.2, 0.5 * std::cos(2 * t));
  return quat::mul(quat::exp(a), Quat(0.5, -0.5, 0.5, 0.5));
}

Quat curve_rate(double t) { return numerical_derivative([](double s) { return curve(s); }, t, 1e-5); }

Vec3 curve_omega(double t) { return 2.0 * quat::vec(quat::mul(curve_rate(t), quat::conj(curve(t)))); }

}  // namespace

TEST(Quaternion, ProductIdentityConjugateAndAssociativity) {
  std::mt19937 rng(1);
  for (const auto& [name, a] : fixtures()) {
    SCOPED_TRACE(name);
    const Quat b = test::axis_angle(0.7, Vec3(1, 2, -1)), c = test::axis_angle(-1.9, Vec3(0, 1, 3));
    EXPECT_MATRIX_NEAR(quat::mul(a, quat::identity()), a, 1e-15);
    EXPECT_MATRIX_NEAR(quat::mul(quat::identity(), a), a, 1e-15);
    EXPECT_MATRIX_NEAR(quat::mul(a, quat::conj(a)), quat::identity(), 1e-15);
    EXPECT_MATRIX_NEAR(quat::mul(quat::mul(a, b), c), quat::mul(a, quat::mul(b, c)), 1e-15);
    EXPECT_MATRIX_NEAR(quat::conj(quat::mul(a, b)), quat::mul(quat::conj(b), quat::conj(a)), 1e-15);
  }
}

TEST(Quaternion, LeftProductMatrixMultipliesFromTheLeft) {
  for (const auto& [name_a, a] : fixtures())
    for (const auto& [name_b, b] : fixtures()) {
      SCOPED_TRACE(name_a + " * " + name_b);
      EXPECT_MATRIX_NEAR(Quat(quat::left_product_matrix(a) * b), quat::mul(a, b), 1e-15);
      EXPECT_MATRIX_NEAR(Quat(quat::left_product_matrix(1.009 * a) * b), quat::mul(1.009 * a, b), 1e-15);
    }
}

TEST(Quaternion, ProductMatchesHamiltonConvention) {
  // i * j = k with [w, x, y, z] order.
  EXPECT_MATRIX_NEAR(quat::mul(Quat(0, 1, 0, 0), Quat(0, 0, 1, 0)), Quat(0, 0, 0, 1), 0.0);
}

TEST(Quaternion, ExpOfLogIsIdentityAndLogIsInRange) {
  for (const auto& [name, q] : fixtures()) {
    SCOPED_TRACE(name);
    const Vec3 l = quat::log(q);
    EXPECT_LE(l.norm(), kPi);
    EXPECT_MATRIX_NEAR(quat::exp(l), q, 1e-14);
  }
  // No flip to w >= 0: log of a w < 0 quaternion has theta > pi/2.
  EXPECT_GT(quat::log(test::axis_angle(2.5, Vec3(1, 0, 0))).norm(), kPi / 2);
  // theta = pi exactly: an axis is chosen and exp(log) still holds.
  EXPECT_MATRIX_NEAR(quat::exp(quat::log(Quat(-1, 0, 0, 0))), Quat(-1, 0, 0, 0), 1e-15);
  EXPECT_MATRIX_NEAR(quat::log(quat::identity()), Vec3::Zero(), 0.0);
}

// The angle of the log from atan of the ratio (angle_of) is atan2's to a
// few ulp of pi over the whole half circle, w = +-0 and s = 0 included,
// and a NaN stays a NaN.
TEST(Quaternion, AngleOfIsAtan2) {
  for (int k = 0; k <= 2000; ++k) {
    const double theta = kPi * k / 2000.0;
    for (const double r : {1.0, 1e-3, 1e3}) {
      const double s = r * std::sin(theta), w = r * std::cos(theta);
      EXPECT_NEAR(quat::angle_of(s, w), std::atan2(s, w), 4.0 * std::numeric_limits<double>::epsilon() * kPi)
          << "theta = " << theta << ", r = " << r;
    }
  }
  for (const double w : {0.0, -0.0, 1e-310, -1e-310, 1.0, -1.0})
    for (const double s : {0.0, 1e-310, 1.0})
      EXPECT_NEAR(quat::angle_of(s, w), std::atan2(s, w), 4.0 * std::numeric_limits<double>::epsilon() * kPi)
          << "s = " << s << ", w = " << w;
  EXPECT_TRUE(std::isnan(quat::angle_of(1.0, std::nan(""))));
  EXPECT_TRUE(std::isnan(quat::angle_of(std::nan(""), 1.0)));
  EXPECT_TRUE(std::isnan(quat::angle_of(std::nan(""), -1.0)));
}

// rotation_angle is |2 log(a conj(b))| with a in b's hemisphere, for every
// pair of fixtures (identity, near identity with a subnormal |vec|, w ~ 0,
// theta -> pi) and either sign of a; relative to the angle near 0, where
// acos of the dot product would lose half the digits.
TEST(Quaternion, RotationAngleIsTheNormOfTheShortestError) {
  const std::vector<test::NamedQuat> all = fixtures(8);
  for (const auto& [name_a, a] : all)
    for (const auto& [name_b, b] : all)
      for (const double sign : {1.0, -1.0}) {
        const Quat signed_a = sign * a;
        const double expected = quat::error(quat::same_hemisphere(signed_a, b), b).norm();
        EXPECT_NEAR(quat::rotation_angle(signed_a, b), expected, 1e-15 * std::max(1.0, expected))
            << name_a << " (sign " << sign << ") to " << name_b;
        // A measured quaternion is accepted within 1e-2 of unit norm, not normalised: the angle is scale-free.
        EXPECT_NEAR(quat::rotation_angle(1.009 * signed_a, 0.992 * b), expected, 1e-15 * std::max(1.0, expected))
            << name_a << " (sign " << sign << ", scaled) to " << name_b;
      }
  // A turn from the identity is exact to its rounding; from any other q the
  // product a conj(b) rounds its O(1) components, so the angle is exact to 1e-16 rad.
  const Quat q = test::axis_angle(0.7, Vec3(1, -2, 0.5));
  for (const double angle : {0.0, 1e-300, 1e-12, 1e-6, 0.02, 1.0, kPi / 2, kPi - 1e-9, kPi}) {
    const Quat turn = quat::exp(Vec3(0.0, 0.5 * angle, 0.0));
    EXPECT_NEAR(quat::rotation_angle(turn, quat::identity()), angle, 4e-16 * angle) << "angle " << angle;
    EXPECT_NEAR(quat::rotation_angle(quat::identity(), -turn), angle, 4e-16 * angle) << "angle " << angle;
    EXPECT_NEAR(quat::rotation_angle(quat::mul(turn, q), q), angle, 1e-15) << "angle " << angle;
    EXPECT_NEAR(quat::rotation_angle(q, quat::mul(turn, q)), angle, 1e-15) << "angle " << angle;
  }
}

TEST(Quaternion, LogOfExpIsIdentityInsidePi) {
  std::mt19937 rng(2);
  for (double r : {0.0, 1e-12, 1e-7, 1e-3, 0.0199, 0.0201, 0.5, 1.5, 3.0, kPi - 1e-6}) {
    const Vec3 v = r * test::random_vector(rng).normalized();
    EXPECT_MATRIX_NEAR(quat::log(quat::exp(v)), v, 1e-13 * std::max(1.0, r)) << "r = " << r;
  }
}

TEST(Quaternion, LogIsAccurateNearIdentity) {
  // atan2 keeps relative accuracy where acos(w) would lose half the digits.
  const Vec3 v(3e-10, -1e-10, 2e-10);
  EXPECT_MATRIX_NEAR(quat::log(quat::exp(v)), v, 1e-24);
}

TEST(Quaternion, ExpSeriesInTheSquaredNormMeetsTheClosedForm) {
  // exp takes its 4-term series in |v|^2 below |v| = kSeriesAngle, its
  // 14-term series below 2.5, cos/sin beyond: every side of both switches
  // agrees with the closed form to rounding (two units of 1 in the last
  // place on the wide series).
  for (double r : {1e-300, 1e-9, 1e-4, 0.019999, 0.02, 0.020001, 0.3, 1.0, 1.5707963, 2.0, 2.4999999, 2.5,
                   2.5000001, 3.0, kPi}) {
    const Vec3 v = r * Vec3(2, -1, 2).normalized();
    const Quat closed(std::cos(r), 0, 0, 0);
    const Quat expected = closed + quat::pure(std::sin(r) / r * v);
    EXPECT_MATRIX_NEAR(quat::exp(v), expected, r < 0.02 ? 2e-16 : 5e-16) << "r = " << r;
  }
}

// The 14-term series in r^2 that motion_from_error takes below r = 2.5 for
// sin r / r, c2 = (cos r - sin r / r) / r^2 and c3 = -(sin r / r + 3 c2) / r^2,
// against 40-digit values at hand-picked r: 0, near 0, both sides of the old
// switches of motion_from_error (0.02, 0.1), and up to the series' end.
TEST(Quaternion, ExpDerivativeSeriesAreTheirCoefficientsToRounding) {
  const struct {
    double r, sinc, c2, c3;
  } cases[] = {
      {0, 1.0, -0.33333333333333333333, 0.066666666666666666667},
      {1e-4, 0.99999999833333333417, -0.33333333300000000012, 0.066666666619047619061},
      {0.02, 0.99993333466665396832, -0.33332000019047477955, 0.066664761925925797660},
      {0.1, 0.99833416646828152307, -0.33300011902557569726, 0.066619060844556870586},
      {0.5, 0.95885107720840600055, -0.32507406127213313772, 0.065484426431973650468},
      {1, 0.84147098480789650665, -0.30116867893975678925, 0.062035052011373861102},
      {2, 0.45464871341284084770, -0.21769888748999580867, 0.049611987264286644581},
      {2.4999999, 0.23938889926288199307, -0.16648520611283178934, 0.041610678380952343890},
  };
  for (const auto& c : cases) {
    const double r2 = c.r * c.r;
    EXPECT_NEAR(quat::detail::wide_series(quat::detail::kCosineSincSeries, r2)[1], c.sinc, 5e-16 * c.sinc) << "r = " << c.r;
    EXPECT_NEAR(quat::detail::wide_series(quat::detail::kC2C3Series, r2)[0], c.c2, 5e-16 * -c.c2) << "r = " << c.r;
    EXPECT_NEAR(quat::detail::wide_series(quat::detail::kC2C3Series, r2)[1], c.c3, 5e-16 * c.c3) << "r = " << c.r;
  }
}

// omega_map_gain, the k of J_r^-1 = I + 1/2 [e]x + k [e]x^2, against k =
// 1/u - cot(t/2) / (2 t) in 40-digit arithmetic at hand-picked u = t^2: 0,
// near 0, a chart's step (about 1e-4), both sides of the switch from its
// series to its closed form (1), and the closed form beyond, up to near the
// pole at 4 pi^2.
TEST(Quaternion, OmegaMapGainIsKToRounding) {
  const struct {
    double u, k;
  } cases[] = {
      {0, 0.083333333333333333333},
      {1e-12, 0.083333333333334722222},
      {5e-5, 0.083333402777860449839},
      {9.999999999999999e-5, 0.083333472222552910880},
      {1e-4, 0.083333472222552910880},
      {1e-3, 0.083334722255291832031},
      {0.5, 0.084036149635014253708},
      {0.9999999999999999, 0.084756139143774040204},
      {1, 0.084756139143774040366},
      {3.75, 0.089054854414064621258},
      {11.5, 0.10545133627673317832},
      {17.2, 0.12444864489814531813},
      {22.2, 0.15108973083093771404},
      {23.999999999999996, 0.1647995262757198904},
      {24, 0.16479952627571992056},
      {24.000000000000004, 0.16479952627571995071},
      {30, 0.24746636412344409045},
      {39, 4.2183610486362354567},
  };
  for (const auto& c : cases) {
    // Two units in the last place on the series; the closed form loses digits toward the pole.
    const double tolerance = c.u < 1.0 ? 5e-16 : c.u < 35.0 ? 2e-15 : 5e-15;
    EXPECT_NEAR(quat::omega_map_gain(c.u), c.k, tolerance * c.k) << "u = " << c.u;
  }
}

// The series and the closed form against the closed form in long double on
// a fine grid of u (from 0.05 on, where long double's cancellation still
// leaves more digits than double's).
TEST(Quaternion, OmegaMapGainAgreesWithItsClosedFormInLongDouble) {
  const auto closed = [](double u) {
    const long double t = std::sqrt(static_cast<long double>(u));
    return static_cast<double>(1.0L / u - std::cos(t / 2) / (2 * t * std::sin(t / 2)));
  };
  for (double u = 0.05; u < 30.0; u += 0.01237) {
    const double k = quat::omega_map_gain(u);
    EXPECT_NEAR(k, closed(u), (u < 1.0 ? 1e-15 : 3e-15) * k) << "u = " << u;
  }
}

// The chart's rate: for Q(t) = exp(u(t) / 2) * Q0 turning with base-frame
// omega, du/dt = J_l^-1(u) omega; checked against finite differences of
// exp(u / 2) * Q0 moved by omega, at u from 0 to near pi and at every fixture.
TEST(Quaternion, ChartRateIsTheLeftJacobianInverse) {
  std::mt19937 rng(11);
  for (double size : {0.0, 1e-9, 1e-3, 0.3, 1.5, 3.0}) {
    for (int trial = 0; trial < 6; ++trial) {
      const Vec3 u = size * test::random_vector(rng).normalized(), omega = test::random_vector(rng);
      const Quat base = test::axis_angle(0.7 * trial, test::random_vector(rng));
      const Vec3 du = quat::left_jacobian_inverse(u, omega);
      // d/dt [exp((u + t du) / 2) base] must equal 1/2 [0, omega] * Q.
      const double h = 1e-6;
      const Quat q_plus = quat::mul(quat::exp(0.5 * (u + h * du)), base);
      const Quat q_minus = quat::mul(quat::exp(0.5 * (u - h * du)), base);
      const Quat q = quat::mul(quat::exp(0.5 * u), base);
      EXPECT_MATRIX_NEAR((q_plus - q_minus) / (2 * h), Quat(0.5 * quat::mul(quat::pure(omega), q)), 1e-8)
          << "|u| = " << size;
      EXPECT_MATRIX_NEAR(quat::chart_point(base, u), q, 1e-15);
      // Re-centred, the chart's base is the point and u = 0 gives it back.
      const Quat recentred = quat::renormalized(quat::chart_point(base, u));
      EXPECT_MATRIX_NEAR(recentred, q, 1e-15);
      EXPECT_TRUE((quat::chart_point(recentred, Vec3::Zero()).array() == recentred.array()).all());
    }
  }
}

// Ude's chart: for Q(t) = c(p(t)) * Q0 turning with base-frame omega,
// dp/dt = cayley_rate(p, omega); checked against finite differences of the
// coordinates of Q(t), at p from 0 to a turn near pi (|p| = 2 tan(theta / 2)
// up to 2e3) and at the fixtures' bases.
TEST(Quaternion, CayleyRateMovesThePointWithOmega) {
  std::mt19937 rng(12);
  for (double angle : {0.0, 1e-9, 1e-3, 0.3, 1.5, 3.0, kPi - 2e-3}) {
    for (const auto& fixture : fixtures(4)) {
      const Vec3 axis = test::random_vector(rng).normalized(), omega = test::random_vector(rng);
      const Vec3 p = 2.0 * std::tan(0.5 * angle) * axis;
      const Quat& base = fixture.q;
      const Quat q = quat::cayley_point(base, p);
      EXPECT_NEAR(q.norm(), 1.0, 1e-15);
      // The point is the rotation by angle about axis, with w >= 0.
      EXPECT_MATRIX_NEAR(quat::mul(q, quat::conj(base)), quat::exp(0.5 * angle * axis), 1e-15)
          << "angle " << angle << ", base " << fixture.name;
      // dp/dt against central differences of the chart's coordinates of the
      // true motion exp(t omega / 2) * Q, 2 vec(c) / w(c) for c = Q(t) conj(base).
      const auto chart_of = [&](double t) {
        const Quat c = quat::mul(quat::mul(quat::exp(0.5 * t * omega), q), quat::conj(base));
        return Vec3(2.0 * quat::vec(c) / c[0]);
      };
      const double h = 1e-6 / ((1.0 + p.norm()) * omega.norm());
      const Vec3 dp = quat::cayley_rate(p, omega);
      EXPECT_MATRIX_NEAR((chart_of(h) - chart_of(-h)) / (2 * h), dp, 1e-6 * dp.norm())
          << "angle " << angle << ", base " << fixture.name;
    }
  }
  // At p = 0 the point is the base, bit for bit, and the rate is omega.
  for (const auto& fixture : fixtures(4))
    EXPECT_TRUE((quat::cayley_point(fixture.q, Vec3::Zero()).array() == fixture.q.array()).all()) << fixture.name;
  const Vec3 omega(0.3, -2.0, 1.1);
  EXPECT_TRUE((quat::cayley_rate(Vec3::Zero(), omega).array() == omega.array()).all());
}

// cayley_ratio(|u|^2) u is the Cayley point of the rotation vector u: the
// turn exp(u / 2), on both sides of the series' switch at |u| = 0.02.
TEST(Quaternion, CayleyRatioGivesTheTurnOfARotationVector) {
  const Vec3 axis = Vec3(0.3, -0.8, 0.5).normalized();
  for (double t : {0.0, 1e-8, 1e-4, 0.0199999, 0.02, 0.0200001, 0.5, 2.0, 3.1}) {
    const Vec3 u = t * axis;
    const Quat expected = quat::exp(0.5 * u);
    EXPECT_MATRIX_NEAR(quat::cayley_point(quat::identity(), quat::cayley_ratio(t * t) * u), expected, 2e-16 / (std::cos(0.5 * t)))
        << "|u| = " << t;
    const double closed = t > 0.0 ? std::tan(0.5 * t) / (0.5 * t) : 1.0;
    EXPECT_NEAR(quat::cayley_ratio(t * t), closed, 2.5e-16 * closed) << "|u| = " << t;
  }
}

TEST(Quaternion, RenormalizedEqualsTheNormalisedQuaternion) {
  // A Newton step where |Q| is 1 to rounding, the square root elsewhere.
  const Quat q = test::axis_angle(1.1, Vec3(1, -2, 0.5));
  for (double scale : {1.0, 1.0 + 2e-16, 1.0 - 3e-9, 1.0 + 4e-9, 1.5, 0.2}) {
    const Quat scaled = scale * q;
    EXPECT_MATRIX_NEAR(quat::renormalized(scaled), scaled.normalized(), 3e-16) << "scale " << scale;
  }
}

TEST(Quaternion, PaperErrorNumbers) {
  // Section 2, case 1: e_Q0 = [2.9199, -0.8740, -1.3364].
  EXPECT_MATRIX_NEAR(quat::error(kPaperQg, kPaperQ0), Vec3(2.9199, -0.8740, -1.3364), 1e-3);
  // Case 2 new goal: e'_Q0 = [3.5039, -1.0488, -1.6036].
  const Quat g2 = Quat(0.7442, 0.5414, -0.0343, 0.3897).normalized();
  EXPECT_MATRIX_NEAR(quat::error(g2, kPaperQ0), Vec3(3.5039, -1.0488, -1.6036), 1e-3);
  // Fig. 6 goal: e'_Q0 = [5.2725, -0.4505, -0.5420] (norm > pi: no flip). The
  // printed goal has 4 digits; at |e| near 2 pi the log amplifies that
  // rounding to 1.3e-3 in e_Q.
  const Quat g6 = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();
  EXPECT_MATRIX_NEAR(quat::error(g6, kPaperQ0), Vec3(5.2725, -0.4505, -0.5420), 2e-3);
  // Section 5 experiment: e_Q0 = [1.682, -0.2751, 1.1065].
  const Quat q0 = Quat(0.6659, 0.5281, 0.4669, -0.2443).normalized();
  const Quat qg = Quat(0.146, 0.5587, 0.5857, 0.5688).normalized();
  EXPECT_MATRIX_NEAR(quat::error(qg, q0), Vec3(1.682, -0.2751, 1.1065), 2e-3);
}

TEST(Quaternion, CorrectedEq15InvertsTheError) {
  for (const auto& [name, q] : fixtures()) {
    SCOPED_TRACE(name);
    const Vec3 e = quat::error(kPaperQg, q);
    EXPECT_MATRIX_NEAR(quat::from_error(kPaperQg, e), q, 1e-13);
  }
  // The printed (15), exp(+1/2 e_Q) * Qg, does not give Q back.
  const Vec3 e = quat::error(kPaperQg, kPaperQ0);
  const Quat printed = quat::mul(quat::exp(0.5 * e), kPaperQg);
  EXPECT_GT((printed - kPaperQ0).norm(), 0.1);
}

TEST(Quaternion, IntegrationUsesBaseFrameOmega) {
  // Constant base-frame omega about z for 1 s from q0: Q(1) = exp(1/2 omega) * q0.
  const Quat q0 = test::axis_angle(0.4, Vec3(1, 0, 0));
  const Vec3 omega(0, 0, 0.8);
  Quat q = q0;
  for (int k = 0; k < 1000; ++k) q = quat::integrate(q, omega, 1e-3);
  EXPECT_MATRIX_NEAR(q, quat::mul(quat::exp(0.5 * omega), q0), 1e-12);
  // and omega = 2 vec(dQ/dt conj(Q)) recovers it.
  const Quat qdot = 0.5 * quat::mul(quat::pure(omega), q0);
  EXPECT_MATRIX_NEAR(2.0 * quat::vec(quat::mul(qdot, quat::conj(q0))), omega, 1e-15);
}

TEST(Quaternion, DexpMatchesFiniteDifferences) {
  std::mt19937 rng(3);
  for (double r : {0.0, 1e-8, 1e-3, 0.0199, 0.0201, 0.3, 1.5, 3.0, kPi - 1e-3, 4.0}) {
    const Vec3 u = r * test::random_vector(rng).normalized();
    const Mat43 fd = numerical_jacobian<4, 3>([](const Vec3& v) { return quat::exp(v); }, u);
    EXPECT_MATRIX_NEAR(quat::dexp_du(u), fd, 1e-9) << "|u| = " << r;
  }
}

TEST(Quaternion, DqDlogIsEq19AndMatchesFiniteDifferences) {
  for (const auto& [name, q] : fixtures()) {
    SCOPED_TRACE(name);
    const Vec3 l = quat::log(q);
    const Mat43 fd = numerical_jacobian<4, 3>([](const Vec3& v) { return quat::exp(v); }, l);
    EXPECT_MATRIX_NEAR(quat::dq_dlog(q), fd, 1e-9);
    // Eq. (19) written out, where theta is not 0.
    const double theta = l.norm();
    if (theta > 1e-6) {
      const Vec3 n = l / theta;
      Mat43 printed;
      printed.row(0) = -std::sin(theta) * n.transpose();
      printed.bottomRows<3>() = std::sin(theta) / theta * (Mat3::Identity() - n * n.transpose()) +
                                std::cos(theta) * n * n.transpose();
      EXPECT_MATRIX_NEAR(quat::dq_dlog(q), printed, 1e-12);
    }
  }
  Mat43 at_identity = Mat43::Zero();
  at_identity.bottomRows<3>().setIdentity();
  EXPECT_MATRIX_NEAR(quat::dq_dlog(quat::identity()), at_identity, 0.0);
}

TEST(Quaternion, DlogDqMatchesFiniteDifferencesAlongTheSphere) {
  std::mt19937 rng(4);
  for (const auto& [name, q] : fixtures()) {
    SCOPED_TRACE(name);
    if (quat::log(q).norm() > kPi - 1e-9) continue;  // J_Q is singular at theta = pi: not defined there
    const Mat34 J = quat::dlog_dq(q);
    // A tangent direction of S^3 at q, and log along the unit-norm curve.
    for (int trial = 0; trial < 3; ++trial) {
      Quat d(test::random_vector(rng)[0], 0, 0, 0);
      d.tail<3>() = test::random_vector(rng);
      d -= d.dot(q) * q;
      const auto along = [&](double h) { return quat::log((q + h * d).normalized()); };
      const double theta = quat::log(q).norm();
      const double h = theta > 3.0 ? 1e-9 : 1e-6;  // the Jacobian grows as theta -> pi
      const Vec3 fd = numerical_derivative(along, 0.0, h);
      const double scale = std::max(1.0, fd.norm());
      EXPECT_MATRIX_NEAR(Vec3(J * d), fd, 2e-7 * scale);
    }
  }
}

TEST(Quaternion, DlogDqIsALeftInverseOfDqDlog) {
  for (const auto& [name, q] : fixtures()) {
    SCOPED_TRACE(name);
    if (quat::log(q).norm() > kPi - 1e-9) continue;  // J_Q is singular at theta = pi: not defined there
    const Mat3 product = quat::dlog_dq(q) * quat::dq_dlog(q);
    const double theta = quat::log(q).norm();
    const double tol = theta > 3.0 ? 1e-8 : 1e-12;
    EXPECT_MATRIX_NEAR(product, Mat3::Identity(), tol);
    // J_logQ J_Q is idempotent (a projection) and not symmetric.
    // Rounding grows with |J_Q|^2, which is huge as theta -> pi.
    const Eigen::Matrix4d P = quat::dq_dlog(q) * quat::dlog_dq(q);
    const double size = std::max(1.0, quat::dlog_dq(q).norm());
    EXPECT_MATRIX_NEAR(Eigen::Matrix4d(P * P), P, 1e-13 * size * size);
  }
}

TEST(Quaternion, PrintedEq20SignBreaksTheInverse) {
  // Eq. (20) as printed: -(sin t + t cos t) / sin^2 t n.
  const Quat q = test::axis_angle(1.1, Vec3(0.2, -0.5, 0.8));
  const Vec3 l = quat::log(q);
  const double t = l.norm();
  const Vec3 n = l / t;
  Mat34 printed;
  printed.col(0) = -(std::sin(t) + t * std::cos(t)) / (std::sin(t) * std::sin(t)) * n;
  printed.rightCols<3>() = t / std::sin(t) * Mat3::Identity();
  EXPECT_GT((printed * quat::dq_dlog(q) - Mat3::Identity()).norm(), 0.1);
  Mat34 corrected = printed;
  corrected.col(0) = -(std::sin(t) - t * std::cos(t)) / (std::sin(t) * std::sin(t)) * n;
  EXPECT_MATRIX_NEAR(corrected, quat::dlog_dq(q), 1e-12);
}

TEST(Quaternion, SecondDerivativeOfExpMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  for (double r : {0.0, 1e-6, 0.05, 0.0999, 0.1001, 0.8, 2.5, 3.1}) {
    const Vec3 u0 = r * test::random_vector(rng).normalized();
    const Vec3 u1 = test::random_vector(rng), u2 = test::random_vector(rng);
    const auto u = [&](double t) { return Vec3(u0 + t * u1 + 0.5 * t * t * u2); };
    const auto first = [&](double t) { return Quat(quat::dexp_du(u(t)) * (u1 + t * u2)); };
    const Quat fd = numerical_derivative(first, 0.0, 1e-5);
    EXPECT_MATRIX_NEAR(quat::d2exp_dt2(u0, u1, u2), fd, 1e-8) << "|u| = " << r;
  }
}

TEST(Quaternion, RelationsBetweenErrorRateAndMotion) {
  for (double t : {0.0, 0.4, 1.3, 2.2}) {
    SCOPED_TRACE(t);
    const Quat q = curve(t), qdot = curve_rate(t);
    const Vec3 omega = curve_omega(t);
    const auto e_at = [](double s) { return quat::error(kPaperQg, curve(s)); };
    const Vec3 e = e_at(t);
    const Vec3 edot = numerical_derivative(e_at, t, 1e-5);
    const Vec3 eddot = numerical_derivative([&](double s) { return Vec3(numerical_derivative(e_at, s, 1e-4)); }, t, 1e-4);
    const Vec3 domega = numerical_derivative([](double s) { return curve_omega(s); }, t, 1e-4);

    EXPECT_MATRIX_NEAR(quat::edot_from_qdot(kPaperQg, q, qdot), edot, 1e-8);      // (22)
    EXPECT_MATRIX_NEAR(quat::edot_from_omega(kPaperQg, q, omega), edot, 1e-8);    // (22) with omega
    EXPECT_MATRIX_NEAR(quat::qdot_from_edot(kPaperQg, q, edot), qdot, 1e-8);      // (21)
    EXPECT_MATRIX_NEAR(quat::omega_from_edot(e, edot), omega, 1e-8);              // (16) + (21)
    EXPECT_MATRIX_NEAR(quat::omega_map(e) * edot, omega, 1e-8);
    EXPECT_MATRIX_NEAR(quat::domega_from_eddot(e, edot, eddot), domega, 2e-6);
    EXPECT_MATRIX_NEAR(quat::eddot_from_domega(e, edot, domega), eddot, 2e-6);
  }
}

// edot_at (closed form of J_r^-1) inverts omega_map at every angle:
// t -> 0, within its gain's table and both sides of its end (t^2 = 24), pi,
// and past one and two turns up to a hair from the shells 2 pi k, where
// omega_map is singular.
TEST(Quaternion, EdotAtInvertsOmegaMap) {
  std::mt19937 rng(11);
  for (double t : {0.0, 1e-9, 1e-4, 0.0999, 0.1, 0.1001, 1.0, 2.0, std::sqrt(24.0) - 1e-9, std::sqrt(24.0) + 1e-9,
                   kPi - 1e-6, kPi, kPi + 0.5, 2 * kPi - 0.3,
                   2 * kPi - 1e-3, 2 * kPi + 1e-3, 2 * kPi + 0.3, 4 * kPi - 0.5, 4 * kPi + 1.0, 6 * kPi + 0.2}) {
    for (int trial = 0; trial < 4; ++trial) {
      const Vec3 e = t * test::random_vector(rng).normalized(), v = test::random_vector(rng);
      SCOPED_TRACE(::testing::Message() << "|e| = " << t << ", e = " << e.transpose());
      const Mat3 M = quat::omega_map(e);
      const Vec3 x = quat::edot_at(e, v);
      // omega_map's condition number grows as 1 / (distance to the nearest shell).
      const double tolerance = 1e-13 * (1.0 + t) / std::min(quat::turn_shell_distance(e), 1.0);
      EXPECT_MATRIX_NEAR(M * x, v, tolerance * v.norm());
      EXPECT_MATRIX_NEAR(x, Vec3(M.partialPivLu().solve(v)), tolerance * x.norm());
    }
  }
}

// error_rates, the fit's one pass, inverts omega_from_edot and
// domega_from_eddot at every angle the fit takes them (away from the shells,
// where the fit takes the samples' differences): t -> 0, where exp's
// coefficients switch to their closed forms (|e| = 5), pi, past one and two
// turns; and its gain from exp's coefficients is omega_map_gain.
TEST(Quaternion, ErrorRatesInvertTheMotionOfTheError) {
  std::mt19937 rng(12);
  for (double t : {0.0, 1e-9, 1e-4, 0.5, 1.0, 2.0, kPi, 4.9999999, 5.0, 5.0000001, 2 * kPi - 0.3, 2 * kPi + 0.3,
                   4 * kPi - 0.5, 4 * kPi + 1.0}) {
    for (int trial = 0; trial < 4; ++trial) {
      const Vec3 e = t * test::random_vector(rng).normalized();
      const Vec3 edot = test::random_vector(rng), eddot = test::random_vector(rng);
      SCOPED_TRACE(::testing::Message() << "|e| = " << t << ", e = " << e.transpose());
      const Vec3 omega = quat::omega_from_edot(e, edot), domega = quat::domega_from_eddot(e, edot, eddot);
      Vec3 edot_back, eddot_back;
      quat::error_rates(e, omega, domega, edot_back, eddot_back);
      const double tolerance = 1e-12 * (1.0 + t) / std::min(quat::turn_shell_distance(e), 1.0);
      EXPECT_MATRIX_NEAR(edot_back, edot, tolerance);
      EXPECT_MATRIX_NEAR(eddot_back, eddot, tolerance * (1.0 + edot.squaredNorm()));
      EXPECT_MATRIX_NEAR(edot_back, quat::edot_at(e, omega), tolerance);
      EXPECT_MATRIX_NEAR(eddot_back, quat::eddot_from_domega(e, edot_back, domega), tolerance);
    }
  }
}

TEST(Quaternion, RelationsHoldNearTheGoal) {
  // theta -> 0 of Qg conj(Q): Q a hair away from the goal.
  const Quat q = quat::mul(quat::exp(Vec3(1e-9, -2e-9, 0.5e-9)), kPaperQg);
  const Vec3 omega(0.3, -0.1, 0.2);
  const Vec3 edot = quat::edot_from_omega(kPaperQg, q, omega);
  EXPECT_MATRIX_NEAR(edot, Vec3(-omega), 1e-8);  // near the goal de_Q/dt = -omega
  EXPECT_MATRIX_NEAR(quat::omega_from_edot(quat::error(kPaperQg, q), edot), omega, 1e-12);
}

TEST(Quaternion, MakeContinuousFlipsOnlyWhereNeeded) {
  QuatStack q(4, 4);
  q.row(0) = Quat(1, 0, 0, 0).transpose();
  q.row(1) = -test::axis_angle(0.1, Vec3(1, 0, 0)).transpose();
  q.row(2) = -test::axis_angle(0.2, Vec3(1, 0, 0)).transpose();
  q.row(3) = test::axis_angle(0.3, Vec3(1, 0, 0)).transpose();
  quat::make_continuous(q);
  for (int k = 1; k < 4; ++k) EXPECT_GE(q.row(k).dot(q.row(k - 1)), 0.0);
  EXPECT_MATRIX_NEAR(q.row(3).transpose(), test::axis_angle(0.3, Vec3(1, 0, 0)), 1e-15);
}

TEST(Quaternion, CheckedUnitNormalisesOrRejects) {
  EXPECT_MATRIX_NEAR(quat::checked_unit(Quat(1.001, 0, 0, 0), "q"), quat::identity(), 1e-15);
  try {
    quat::checked_unit(Quat(1.5, 0, 0, 0), "goal");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "goal");
    EXPECT_NE(std::string(e.what()).find("not a unit quaternion"), std::string::npos);
  }
  EXPECT_THROW(quat::checked_unit(Quat(NAN, 0, 0, 0), "q"), InvalidArgument);
}

TEST(Quaternion, RotationMatrixRoundTrip) {
  for (const auto& [name, q] : fixtures()) {
    SCOPED_TRACE(name);
    const Mat3 R = quat::to_rotation_matrix(q);
    EXPECT_MATRIX_NEAR(Mat3(R * R.transpose()), Mat3::Identity(), 1e-14);
    EXPECT_MATRIX_NEAR(quat::same_hemisphere(quat::from_rotation_matrix(R), q), q, 1e-12);
    // R rotates vectors as q * [0, v] * conj(q).
    const Vec3 v(0.3, -1.2, 0.5);
    EXPECT_MATRIX_NEAR(Vec3(R * v), quat::vec(quat::mul(quat::mul(q, quat::pure(v)), quat::conj(q))), 1e-14);
  }
}

TEST(Quaternion, MotionFromErrorEqualsTheSeparateRelations) {
  std::mt19937 rng(9);
  // |e| = 5 is where its series switch to the closed forms.
  for (double r : {0.0, 1e-9, 0.01, 0.05, 0.15, 1.0, 3.0, 4.9999999, 5.0, 5.0000001, 5.5, 9.0}) {
    const Vec3 e = r * test::random_vector(rng).normalized();
    const Vec3 de = test::random_vector(rng), dde = test::random_vector(rng);
    quat::ErrorMotion m;
    quat::motion_from_error(kPaperQg, e, de, dde, m);
    EXPECT_MATRIX_NEAR(m.q, quat::from_error(kPaperQg, e), 1e-14) << "|e| = " << r;
    EXPECT_MATRIX_NEAR(m.omega, quat::omega_from_edot(e, de), 1e-13) << "|e| = " << r;
    EXPECT_MATRIX_NEAR(m.domega, quat::domega_from_eddot(e, de, dde), 1e-12) << "|e| = " << r;
  }
}

// The one-pass sample of a goal-following e_Q equals the separate terms,
// on both sides of the series' bound |e| = 5 and at e = 0.
TEST(Quaternion, MotionFollowingGoalEqualsMotionPlusTheFollowTerm) {
  std::mt19937 rng(21);
  for (double r : {0.0, 1e-9, 0.3, 2.0, 4.9999999, 5.0000001, 8.0}) {
    const Vec3 e = r * test::random_vector(rng).normalized();
    const Vec3 edot = test::random_vector(rng), follow = test::random_vector(rng), eddot = test::random_vector(rng);
    quat::ErrorMotion still, following;
    quat::motion_from_error(kPaperQg, e, edot, eddot, still);
    quat::motion_from_error_following_goal(kPaperQg, e, edot, Vec3(edot + follow), eddot, following);
    EXPECT_MATRIX_NEAR(following.q, still.q, 0.0) << "|e| = " << r;
    EXPECT_MATRIX_NEAR(following.omega, still.omega, 0.0) << "|e| = " << r;
    EXPECT_MATRIX_NEAR(following.domega, Vec3(still.domega + quat::domega_of_goal_follow(e, edot, follow)), 1e-12)
        << "|e| = " << r;
  }
}

// While e_Q moves at edot + follow (the goal filter's goal-following rate)
// and omega = M(e) edot, d omega / dt is domega_from_eddot's terms plus
// domega_of_goal_follow: against central differences along the curve, from
// |e| = 0 to beyond the series' bound (|e| = 5).
TEST(Quaternion, DomegaOfGoalFollowIsTheRateOfOmega) {
  std::mt19937 rng(12);
  for (double r : {0.0, 1e-6, 0.3, 2.0, 4.9, 5.1, 8.0}) {
    const Vec3 e = r * test::random_vector(rng).normalized();
    const Vec3 edot = test::random_vector(rng), follow = test::random_vector(rng), eddot = test::random_vector(rng);
    const auto omega_at = [&](double t) { return quat::omega_from_edot(e + t * (edot + follow), edot + t * eddot); };
    const Vec3 fd = numerical_derivative(omega_at, 0.0, 1e-5);
    const Vec3 analytic = quat::domega_from_eddot(e, edot, eddot) + quat::domega_of_goal_follow(e, edot, follow);
    EXPECT_MATRIX_NEAR(analytic, fd, 1e-7 * std::max(1.0, fd.norm())) << "|e| = " << r;
  }
}
