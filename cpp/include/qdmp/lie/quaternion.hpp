// Unit-quaternion maths of the paper (Appendix A and B, eqs. (9), (16)-(22)).
//
// Conventions, used everywhere in qdmp:
//  * A quaternion is an Eigen 4-vector [w, x, y, z] (scalar first). This is
//    NOT the coefficient order of Eigen::Quaterniond::coeffs() (x, y, z, w).
//  * log(Q) = theta n with theta = atan2(|v|, w) in [0, pi]: no flip to w >= 0,
//    so 2 log(Qg * conj(Q)) has norm up to 2 pi, as in the paper.
//  * Angular velocity omega is expressed in the base (world) frame:
//    dQ/dt = 1/2 [0, omega] * Q, and Q(t+dt) = exp(1/2 omega dt) * Q(t)  (33).
//  * Jacobians are named by what they differentiate: dq_dlog = dQ/d(log Q) is
//    J_logQ of (19), dlog_dq = d(log Q)/dQ is J_Q of (20).
// Quaternion maths lives only in this file.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "qdmp/errors.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// A quaternion whose norm is within this of 1 is accepted (and normalised);
// farther from 1 it is rejected as "not a unit quaternion".
constexpr double kUnitNormTolerance = 1e-2;

namespace quat {

namespace detail {
// Below these magnitudes the closed forms lose digits to cancellation and
// their Taylor series (checked against 40-digit arithmetic) are used instead.
constexpr double kSeriesAngle = 2e-2;
constexpr double kSeriesAngleC3 = 1e-1;
// A |vec(Q)| below this counts as 0: theta / |vec(Q)| could overflow, and the
// axis of such a Q (1 or -1 to 1e-300) is not defined to rounding anyway.
constexpr double kTinySine = 1e-300;

// The series of sin(r) / r and cos(r) in r2 = r^2, for r < kSeriesAngle (the
// exponential map of a 1 ms step), multiplied by the constants' reciprocals:
// divisions would be most of their cost. Grouped in powers of r2^2 (Estrin's
// scheme) rather than nested (Horner's): fewer operations wait on each other,
// and Ude's Runge-Kutta step waits on four of these exps in a row.
inline double sinc_series(double r2) {
  return (1.0 - r2 * (1.0 / 6.0)) + (r2 * r2) * (1.0 / 120.0 - r2 * (1.0 / 5040.0));
}
inline double cosine_series(double r2) {
  const double r4 = r2 * r2;
  return (1.0 - 0.5 * r2) + r4 * ((1.0 / 24.0 - r2 * (1.0 / 720.0)) + r4 * (1.0 / 40320.0));
}
// The same series to 14 terms, for r^2 < kWideSeriesAngle2 (r < 2.5, the
// half error of Ude's chart step, quat::from_error): there they are sin(r) / r
// and cos(r) to two units in the last place (checked against 40-digit
// arithmetic), without the square root, sine, cosine and division of the
// closed form.
constexpr double kWideSeriesAngle2 = 6.25;
constexpr int kWideSeriesTerms = 14;
// (-1)^n / (2n + 1)! and (-1)^n / (2n)!, n < kWideSeriesTerms
constexpr double kSincSeries[kWideSeriesTerms] = {
    1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0, -1.0 / 39916800.0, 1.0 / 6227020800.0,
    -1.0 / 1307674368000.0, 1.0 / 355687428096000.0, -1.0 / 121645100408832000.0, 1.0 / 51090942171709440000.0,
    -1.0 / 25852016738884976640000.0, 1.0 / 15511210043330985984000000.0,
    -1.0 / 10888869450418352160768000000.0};
constexpr double kCosineSeries[kWideSeriesTerms] = {
    1.0, -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0, -1.0 / 3628800.0, 1.0 / 479001600.0,
    -1.0 / 87178291200.0, 1.0 / 20922789888000.0, -1.0 / 6402373705728000.0, 1.0 / 2432902008176640000.0,
    -1.0 / 1124000727777607680000.0, 1.0 / 620448401733239439360000.0,
    -1.0 / 403291461126605635584000000.0};
// The series of c2(r) = (cos r - sin r / r) / r^2 and c3(r) = -(sin r / r +
// 3 c2) / r^2 (below) in r^2, to 14 terms: (-1)^(n+1) / ((2n + 3) (2n + 1)!)
// and (-1)^n / ((2n + 5) (2n + 3) (2n + 1)!). For r^2 < kWideSeriesAngle2
// they meet 40-digit values to a few units in the last place, where the
// closed forms lose digits to cancellation (c3 by 1 / r^2 below r = 1).
constexpr double factorial(int n) {
  double f = 1.0;
  for (int i = 2; i <= n; ++i) f *= i;
  return f;
}
constexpr double c2_series_term(int n) {
  return (n % 2 == 1 ? 1.0 : -1.0) / (double(2 * n + 3) * factorial(2 * n + 1));
}
constexpr double c3_series_term(int n) {
  return (n % 2 == 1 ? -1.0 : 1.0) / (double(2 * n + 5) * double(2 * n + 3) * factorial(2 * n + 1));
}
constexpr double kC2Series[kWideSeriesTerms] = {
    c2_series_term(0), c2_series_term(1), c2_series_term(2),  c2_series_term(3),  c2_series_term(4),
    c2_series_term(5), c2_series_term(6), c2_series_term(7),  c2_series_term(8),  c2_series_term(9),
    c2_series_term(10), c2_series_term(11), c2_series_term(12), c2_series_term(13)};
constexpr double kC3Series[kWideSeriesTerms] = {
    c3_series_term(0), c3_series_term(1), c3_series_term(2),  c3_series_term(3),  c3_series_term(4),
    c3_series_term(5), c3_series_term(6), c3_series_term(7),  c3_series_term(8),  c3_series_term(9),
    c3_series_term(10), c3_series_term(11), c3_series_term(12), c3_series_term(13)};
// Two of these series side by side, term by term ({a_n, b_n}), so that one
// SSE register evaluates both.
struct SeriesPair {
  alignas(16) double c[kWideSeriesTerms][2];
};
constexpr SeriesPair series_pair(const double (&a)[kWideSeriesTerms], const double (&b)[kWideSeriesTerms]) {
  SeriesPair pair{};
  for (int n = 0; n < kWideSeriesTerms; ++n) pair.c[n][0] = a[n], pair.c[n][1] = b[n];
  return pair;
}
constexpr SeriesPair kCosineSincSeries = series_pair(kCosineSeries, kSincSeries);
constexpr SeriesPair kC2C3Series = series_pair(kC2Series, kC3Series);
// {sum a_n x^n, sum b_n x^n}, n < 14, by Horner's scheme (fewer instructions
// than Estrin's, which only shortens the chain of dependent ones): both sums
// in one register, each rounded as alone.
EIGEN_ALWAYS_INLINE Eigen::Array2d wide_series(const SeriesPair& p, double x) {
  Eigen::Array2d sum = Eigen::Map<const Eigen::Array2d, Eigen::Aligned16>(p.c[kWideSeriesTerms - 1]);
  for (int n = kWideSeriesTerms - 2; n >= 0; --n) sum = sum * x + Eigen::Map<const Eigen::Array2d, Eigen::Aligned16>(p.c[n]);
  return sum;
}
// sin(r) / r
inline double sinc(double r) { return r < kSeriesAngle ? sinc_series(r * r) : std::sin(r) / r; }
// (cos r - sin r / r) / r^2, so that d/du [sinc(|u|) u] = sinc I + c2 u u^T
inline double c2(double r) {
  if (r < kSeriesAngle) {
    const double r2 = r * r;
    return -1.0 / 3.0 + r2 / 30.0 - r2 * r2 / 840.0 + r2 * r2 * r2 / 45360.0;
  }
  return (std::cos(r) - std::sin(r) / r) / (r * r);
}
// c2'(r) / r = -(sinc + 3 c2) / r^2, the third coefficient of d^2 exp
inline double c3(double r) {
  if (r < kSeriesAngleC3) { const double r2 = r * r; return 1.0 / 15.0 - r2 / 210.0 + r2 * r2 / 7560.0; }
  return -(sinc(r) + 3.0 * c2(r)) / (r * r);
}
}  // namespace detail

inline Quat identity() { return Quat(1.0, 0.0, 0.0, 0.0); }

// The pure quaternion [0, v].
inline Quat pure(const Vec3& v) { return Quat(0.0, v.x(), v.y(), v.z()); }

// The vector part vec(Q) = [x, y, z].
inline Vec3 vec(const Quat& q) { return q.tail<3>(); }

// v = 0 exactly, as Eigen's isZero(0.0) but without its scaled comparisons
// (the step asks it of the chart several times).
inline bool is_zero(const Vec3& v) { return (v[0] == 0.0) & (v[1] == 0.0) & (v[2] == 0.0); }

// Q1 * Q2, Appendix A: [w1 w2 - v1.v2, w1 v2 + w2 v1 + v1 x v2], written out
// and always inlined, like exp: a step of Ude's formulation takes five
// products and four exps, which GCC would otherwise call out of line.
EIGEN_ALWAYS_INLINE Quat mul(const Quat& a, const Quat& b) {
  return Quat(a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
              a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
              a[0] * b[2] + a[2] * b[0] + a[3] * b[1] - a[1] * b[3],
              a[0] * b[3] + a[3] * b[0] + a[1] * b[2] - a[2] * b[1]);
}

inline Quat conj(const Quat& q) { return Quat(q[0], -q[1], -q[2], -q[3]); }

// The matrix L(a) of the product from the left, L(a) b = a * b: for a
// product by the same a many times, which Eigen computes as four columns.
inline Eigen::Matrix4d left_product_matrix(const Quat& a) {
  Eigen::Matrix4d m;
  m << a[0], -a[1], -a[2], -a[3],
       a[1],  a[0], -a[3],  a[2],
       a[2],  a[3],  a[0], -a[1],
       a[3], -a[2],  a[1],  a[0];
  return m;
}

// A quaternion with the angle of its log: theta = atan2(|vec(Q)|, w) (32).
struct Angled {
  Quat q;
  double sine = 0.0;   // |vec(Q)| (sin theta for a unit Q)
  double angle = 0.0;  // theta in [0, pi]
  double ratio = 0.0;  // theta / |vec(Q)|, so that log(Q) = ratio vec(Q); 0 where vec(Q) = 0
  double norm2 = 1.0;  // |Q|^2
};

namespace detail {
// |vec(Q)| with the components scaled by the largest first; out of line, so
// that this rare path stays out of the inlined common one.
EIGEN_DONT_INLINE inline double scaled_vec_norm(const Quat& q) {
  const double largest = q.tail<3>().cwiseAbs().maxCoeff();
  return largest > 0.0 ? largest * (q.tail<3>() / largest).norm() : 0.0;
}
}  // namespace detail

// |vec(Q)|, to rounding also where its square is subnormal or 0 (|vec(Q)| <
// 1.5e-154, e.g. Q a hair from -1): squaring there loses digits, and log(Q)'s
// norm was off by 2.4e-10 at |vec(Q)| = 1.1e-157.
inline double vec_norm(const Quat& q) {
  const double s2 = q.tail<3>().squaredNorm();
  return s2 >= std::numeric_limits<double>::min() ? std::sqrt(s2) : detail::scaled_vec_norm(q);
}

// atan2(s, w) for s = |vec(Q)| >= 0: from atan of the ratio, which costs
// half of glibc's atan2 (the log of every stage of Ude's step takes it);
// atan2 itself where w is 0 or not a number.
inline double angle_of(double s, double w) {
  if (w > 0.0) return std::atan(s / w);
  if (w < 0.0) return kPi + std::atan(s / w);
  return std::atan2(s, w);
}

inline Angled angled(const Quat& q) {
  const double s = vec_norm(q);
  const double angle = angle_of(s, q[0]);
  if (s < detail::kTinySine) return Angled{q, 0.0, angle, 0.0, q.squaredNorm()};
  return Angled{q, s, angle, angle / s, q.squaredNorm()};
}

// log(Q) = theta n (32) of a quaternion whose angle is known.
inline Vec3 log(const Angled& a) {
  if (a.sine == 0.0) return a.q[0] >= 0.0 ? Vec3::Zero() : Vec3(kPi, 0.0, 0.0);
  return a.ratio * a.q.tail<3>();
}

// Q / |Q| for a Q that is unit to rounding (| |Q|^2 - 1 | < 1e-8, as after a
// product of unit quaternions): one Newton step of 1 / sqrt, exact to
// rounding there, instead of a square root and a division; Q / |Q| otherwise.
inline Quat renormalized(const Quat& q) {
  const double n2 = q.squaredNorm();
  if (std::abs(n2 - 1.0) < 1e-8) return q * (1.5 - 0.5 * n2);
  return q / std::sqrt(n2);
}

// log(Q) = theta n, theta = atan2(|v|, w) in [0, pi] (32). It depends only on
// the direction of q, not its norm. For Q = [-1, 0, 0, 0] (theta = pi, axis
// undefined) it returns [pi, 0, 0], so that exp(log Q) = Q still holds.
inline Vec3 log(const Quat& q) { return log(angled(q)); }

namespace detail {
// exp(v) of a v not short (|v|^2 = r2 >= kSeriesAngle^2): the 14-term series
// below |v| = 2.5, which need no square root, the closed form beyond. Out of
// line: the steps' exps are of short v (a chart's step), and this path
// inlined there would cost them registers.
EIGEN_DONT_INLINE inline Quat exp_not_short(const Vec3& v, double r2) {
  Quat q;
  if (r2 < kWideSeriesAngle2) {
    const Eigen::Array2d cs_s = wide_series(kCosineSincSeries, r2);
    q[0] = cs_s[0];
    q.tail<3>() = cs_s[1] * v;
    return q;
  }
  const double r = std::isfinite(r2) ? std::sqrt(r2) : v.stableNorm();  // |v| past 1e154: its square overflows
  q[0] = std::cos(r);
  q.tail<3>() = (std::sin(r) / r) * v;
  return q;
}
}  // namespace detail

// exp(v) = [cos|v|, sin|v| v/|v|] (34): for a short v (the step of a control
// loop) 4 terms of the series in |v|^2; detail::exp_not_short beyond.
EIGEN_ALWAYS_INLINE Quat exp(const Vec3& v) {
  const double r2 = v.squaredNorm();
  if (!(r2 < detail::kSeriesAngle * detail::kSeriesAngle)) return detail::exp_not_short(v, r2);
  Quat q;
  q[0] = detail::cosine_series(r2);
  q.tail<3>() = detail::sinc_series(r2) * v;
  return q;
}

// The quaternion error e_Q = 2 log(Qg * conj(Q)) (9): the rotation vector that
// turns Q into Qg, in the base frame. Its norm lies in [0, 2 pi].
inline Vec3 error(const Quat& goal, const Quat& q) { return 2.0 * log(mul(goal, conj(q))); }

namespace detail {
constexpr double kUndefinedAxis = 1e-7;  // |vec(P)| / |P| below this: P = +-1 to rounding

// The lifts of Q's error: every e with exp(-1/2 e) * Qg = Q is s n with
// s = a + 4 pi m (m integer), a n the principal error (a in [0, 2 pi]).
// Where the axis is undefined (Q = +-Qg to rounding) n is the reference's.
struct ErrorLifts {
  Vec3 principal, n;
  double a = 0.0;
  bool axis_defined = true;

  ErrorLifts(const Quat& goal, const Quat& q, const Vec3& reference) {
    const Angled r = angled(mul(goal, conj(q)));
    principal = 2.0 * log(r);
    // |principal| rather than 2 r.angle: where the axis is undefined, at(0) rebuilds a principal
    // reference as a * reference / |reference|, itself bit for bit only with its own norm.
    a = principal.norm();
    axis_defined = r.sine * r.sine >= kUndefinedAxis * kUndefinedAxis * r.norm2;
    n = axis_defined ? Vec3(r.q.tail<3>() / r.sine) : Vec3(reference / reference.norm());
  }
  // The lift nearest s n on the lifts' line: the principal error where
  // |s - a| < 2 pi (checked before round's libm call: every stage of the goal
  // filter asks, and the principal error is the answer at every step of a run).
  Vec3 nearest(double s) const {
    const double m = (s - a) / (4.0 * kPi);
    return at(std::abs(m) < 0.5 ? 0.0 : std::round(m));
  }
  // The lift a + 4 pi m; the principal error itself (bit for bit) for m = 0.
  Vec3 at(double m) const {
    if (m == 0.0 && (axis_defined || a < kPi)) return principal;
    return (a + 4.0 * kPi * m) * n;
  }
};
}  // namespace detail

// The quaternion error nearest to `reference` among all e with
// exp(-1/2 e) * Qg = Q: e_Q unwrapped past |e_Q| = 2 pi, for motions that
// turn more than once relative to the goal (detail::ErrorLifts). It returns
// the principal error itself where that is the nearest.
inline Vec3 error_near(const Quat& goal, const Quat& q, const Vec3& reference) {
  if (reference.squaredNorm() == 0.0) return error(goal, q);
  const detail::ErrorLifts lifts(goal, q, reference);
  return lifts.nearest(lifts.n.dot(reference));
}

// The lift of Q's error with the whole turns of `reference`: on the lifts'
// line s n, the s nearest to +-|reference|, signed as reference's side of the
// line. For a new goal of a motion that turns: unlike error_near it keeps the
// turns when the new goal swings the lifts' axis, as a goal rotated sideways
// from a start a whole turn away does (there the axis is undefined and swings
// the most).
inline Vec3 error_with_turns(const Quat& goal, const Quat& q, const Vec3& reference) {
  const double ref_norm = reference.norm();
  if (ref_norm == 0.0) return error(goal, q);
  const detail::ErrorLifts lifts(goal, q, reference);
  return lifts.nearest(lifts.n.dot(reference) >= 0.0 ? ref_norm : -ref_norm);
}

// A new motion's goal and start error, from q to a goal given as a rotation
// (either sign), for a model whose demo started at `trained` (its e_Q0: a
// turn of theta = |trained| about its axis, whose whole turns W are counted
// within kWholeTurnMargin of the next one). The goal's lifts are
// (a + 2 pi j) n, a n its shortest rotation from q; read along the demo's
// sense, they are turns s, 2 pi apart. The one taken lies in the window
// (T - pi, T + pi] around T = W + min(theta - W, pi - kTurnBackMargin):
//  * a goal at the start turns the demo's whole turns W and no more (no
//    motion for a demo short of a turn), one near it little more;
//  * the trained goal gives the demo's own turn, and a new goal the turn
//    nearest the demo's (the paper's fig. 6 goal: 305 deg along a 191 deg
//    demo, not 55 deg back), so that spatial scaling stays the paper's;
//  * only a goal less than kTurnBackMargin behind the start against the
//    demo's sense is reached by turning back, not by nearly a whole turn.
// within_one_turn keeps |e| < 2 pi (Ude's (8)). The goal comes back with the
// sign for which exp(-1/2 e) * goal = q.
struct GoalLift {
  Quat goal;
  Vec3 error;
};
constexpr double kWholeTurnMargin = 0.125;  // of a turn
constexpr double kTurnBackMargin = 0.25 * kPi;

// The whole turns W of a turn of `turn` rad, counted within kWholeTurnMargin
// of the next one (rad, a multiple of 2 pi).
inline double whole_turns(double turn) { return 2.0 * kPi * std::floor(turn / (2.0 * kPi) + kWholeTurnMargin); }
// The centre T = W + min(turn - W, pi - kTurnBackMargin) of the window
// (T - pi, T + pi] a new motion's turn is taken from.
inline double turn_window_centre(double turn) {
  const double whole = whole_turns(turn);
  return whole + std::min(turn - whole, kPi - kTurnBackMargin);
}

inline GoalLift lift_toward_goal(const Quat& goal, const Quat& q, const Vec3& trained, bool within_one_turn) {
  const double turn = trained.norm();
  const double centre = turn_window_centre(turn);
  Quat r = mul(goal, conj(q));
  Quat signed_goal = goal;
  if (r[0] < 0.0) {
    r = -r;
    signed_goal = -goal;
  }
  const Vec3 principal = 2.0 * log(r);
  const double a = principal.norm();  // in [0, pi]
  const bool axis_defined = r.tail<3>().norm() >= detail::kUndefinedAxis * r.norm();
  const Vec3 n = axis_defined ? Vec3(principal / a) : turn > 0.0 ? Vec3(trained / turn) : Vec3::UnitX();
  const double target = n.dot(trained) >= 0.0 ? centre : -centre;
  double j = std::round((target - a) / (2.0 * kPi));
  if (within_one_turn) j = std::min(0.0, std::max(-1.0, j));
  if (j == 0.0) return {signed_goal, axis_defined ? principal : Vec3(a * n)};
  return {std::fmod(j, 2.0) != 0.0 ? Quat(-signed_goal) : signed_goal, (a + 2.0 * kPi * j) * n};
}

// The distance of |e_Q| to the nearest 2 pi k, k >= 1: where the relation
// (16)/(22) between omega and de_Q/dt is singular (Q = -Qg, or Q = Qg after
// whole turns). Infinite below pi, where no such shell is near.
inline double turn_shell_distance(const Vec3& e) {
  const double a = e.norm();
  if (a < kPi) return std::numeric_limits<double>::infinity();
  return std::abs(a - 2.0 * kPi * std::round(a / (2.0 * kPi)));
}

// The orientation with error e from the goal: Q = exp(-1/2 e_Q) * Qg. This is
// the corrected eq. (15); the printed exp(+1/2 e_Q) contradicts (9).
inline Quat from_error(const Quat& goal, const Vec3& e) { return mul(exp(-0.5 * e), goal); }

// Q(t + dt) = exp(1/2 omega dt) * Q(t) (33), omega in the base frame.
inline Quat integrate(const Quat& q, const Vec3& omega, double dt) {
  return mul(exp((0.5 * dt) * omega), q);
}

// d exp(u) / du, 4x3, at any u (the tangent-space form of (19)).
inline Mat43 dexp_du(const Vec3& u) {
  const double r = u.norm();
  const double s = detail::sinc(r);
  Mat43 J;
  J.row(0) = -s * u.transpose();
  J.bottomRows<3>() = s * Mat3::Identity() + detail::c2(r) * (u * u.transpose());
  return J;
}

// d^2/dt^2 exp(u(t)) given u, du/dt and d^2u/dt^2.
inline Quat d2exp_dt2(const Vec3& u, const Vec3& du, const Vec3& ddu) {
  const double r = u.norm();
  const double s = detail::sinc(r), k2 = detail::c2(r), k3 = detail::c3(r);
  const double u_du = u.dot(du);
  Quat out;
  out[0] = -s * (du.squaredNorm() + u.dot(ddu)) - k2 * u_du * u_du;
  out.tail<3>() = s * ddu + (2.0 * k2 * u_du) * du +
                  (k2 * (du.squaredNorm() + u.dot(ddu)) + k3 * u_du * u_du) * u;
  return out;
}

// J_logQ(Q) = dQ / d(log Q), 4x3, eq. (19). At theta = 0 it is [0; I].
inline Mat43 dq_dlog(const Quat& q) { return dexp_du(log(q)); }

// J_Q(Q) = d(log Q) / dQ, 3x4, for a unit quaternion: eq. (20) with its sign
// corrected, [-(sin t - t cos t)/sin^2 t n, t/sin t I]. (The printed
// "+ t cos t" breaks J_Q J_logQ = I.) Singular as theta -> pi.
inline Mat34 dlog_dq(const Quat& q) {
  const Vec3 v = q.tail<3>();
  const double s = v.norm();          // sin(theta) for a unit quaternion
  const double t = angle_of(s, q[0]);
  double t_over_s, k;  // theta / sin(theta) and (sin t - t cos t) / sin^3 t
  if (t < detail::kSeriesAngle) {
    const double t2 = t * t;
    t_over_s = 1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0;
    k = 1.0 / 3.0 + 2.0 * t2 / 15.0 + 2.0 * t2 * t2 / 63.0;
  } else {
    t_over_s = t / s;
    k = (s - t * q[0]) / (s * s * s);
  }
  Mat34 J;
  J.col(0) = -k * v;
  J.rightCols<3>() = t_over_s * Mat3::Identity();
  return J;
}

// ---- Relations between the error derivatives and the motion of Q ----------
// With P = Qg * conj(Q) = exp(u), u = e_Q / 2, and Qg fixed:
//   omega = -2 vec(conj(P) dP/dt),  d omega/dt = -2 vec(conj(P) d^2P/dt^2).

// Base-frame omega from the error e_Q and its rate (16) with (21).
inline Vec3 omega_from_edot(const Vec3& e, const Vec3& edot) {
  const Vec3 u = 0.5 * e;
  const Quat dP = dexp_du(u) * (0.5 * edot);
  return -2.0 * vec(mul(conj(exp(u)), dP));
}

// Base-frame angular acceleration from e_Q, its rate and its acceleration.
inline Vec3 domega_from_eddot(const Vec3& e, const Vec3& edot, const Vec3& eddot) {
  const Vec3 u = 0.5 * e;
  const Quat ddP = d2exp_dt2(u, 0.5 * edot, 0.5 * eddot);
  return -2.0 * vec(mul(conj(exp(u)), ddP));
}

// The coefficients of exp(u) and its derivatives at r = |u|: cos r,
// sin r / r, c2 and c3 (detail::c2, detail::c3). Below r = 2.5 their series
// in r^2, with no square root, sine, cosine or division (the error
// formulation's step takes them at every sample); their closed forms
// beyond, 1 / r^2 taken once.
struct ExpCoefficients {
  double cs, s, k2, k3;
};

inline ExpCoefficients exp_coefficients(double r2) {
  if (r2 < detail::kWideSeriesAngle2) {
    const Eigen::Array2d cs_s = detail::wide_series(detail::kCosineSincSeries, r2);
    const Eigen::Array2d k = detail::wide_series(detail::kC2C3Series, r2);
    return {cs_s[0], cs_s[1], k[0], k[1]};
  }
  const double r = std::sqrt(r2), inv_r2 = 1.0 / r2;
  const double cs = std::cos(r), s = std::sin(r) / r, k2 = (cs - s) * inv_r2;
  return {cs, s, k2, -(s + 3.0 * k2) * inv_r2};
}

namespace detail {
// P = exp(u) = [cs, su] along u(t) = e_Q(t) / 2, which moves at erate / 2:
// [dw, dv] = D[edot / 2], [mw, mv] = D[erate / 2] = dP/dt and [ddw, ddv] =
// D2[erate / 2, edot / 2] + D[eddot / 2] = d/dt D[edot / 2], D and D2 the
// first and second derivatives of exp at u, from exp_coefficients. erate
// is edot where the goal holds still (then [mw, mv] = [dw, dv]); while the
// goal filter turns the goal it is edot plus what follows the goal.
struct ExpRates {
  double cs;
  Vec3 su;
  double dw;
  Vec3 dv;
  double mw;
  Vec3 mv;
  double ddw;
  Vec3 ddv;
};
EIGEN_ALWAYS_INLINE ExpRates exp_rates(const ExpCoefficients& c, const Vec3& e, const Vec3& edot, const Vec3& erate,
                                       const Vec3& eddot) {
  const Vec3 u = 0.5 * e, du = 0.5 * edot, dm = 0.5 * erate, ddu = 0.5 * eddot;
  const auto [cs, s, k2, k3] = c;
  const double u_du = u.dot(du), u_dm = u.dot(dm), dm_du = dm.dot(du), u_ddu = u.dot(ddu);
  return {cs,
          s * u,
          -s * u_du,
          s * du + (k2 * u_du) * u,
          -s * u_dm,
          s * dm + (k2 * u_dm) * u,
          -s * (dm_du + u_ddu) - k2 * u_dm * u_du,
          s * ddu + k2 * (u_dm * du + u_du * dm) + (k2 * (dm_du + u_ddu) + k3 * u_dm * u_du) * u};
}
// vec(conj(P) X) of P = [cs, su] and X = [w, v]: cs v - w su - su x v.
EIGEN_ALWAYS_INLINE Vec3 vec_of_conj_product(double cs, const Vec3& su, double w, const Vec3& v) {
  return cs * v - w * su - su.cross(v);
}
}  // namespace detail

// Orientation, base-frame omega and angular acceleration of the error state
// (e_Q, de_Q, d2e_Q) toward a fixed goal, in one pass: Q = exp(-e/2) * Qg
// (corrected 15), omega = -2 vec(conj(P) dP), domega = -2 vec(conj(P) d2P),
// P = exp(e/2). Equal to from_error, omega_from_edot and domega_from_eddot,
// with one evaluation of exp's coefficients: the error formulation's step calls it.
struct ErrorMotion {
  Quat q;
  Vec3 omega, domega;
};

namespace detail {
// motion_from_error's pass with e moving at erate (exp_rates); kFollowing:
// with the term of conj(dP/dt), 0 where erate = edot.
template <bool kFollowing, class Motion>
EIGEN_ALWAYS_INLINE void error_motion(const Quat& goal, const Vec3& e, const Vec3& edot, const Vec3& erate,
                                      const Vec3& eddot, Motion& out) {
  const ExpRates p = exp_rates(exp_coefficients(0.25 * e.squaredNorm()), e, edot, erate, eddot);
  const Vec3 gv = goal.tail<3>();
  out.q[0] = p.cs * goal[0] + p.su.dot(gv);
  out.q.template tail<3>() = vec_of_conj_product(p.cs, p.su, goal[0], gv);
  out.omega = -2.0 * vec_of_conj_product(p.cs, p.su, p.dw, p.dv);
  out.domega = -2.0 * vec_of_conj_product(p.cs, p.su, p.ddw, p.ddv);
  if constexpr (kFollowing) out.domega -= 2.0 * vec_of_conj_product(p.mw, p.mv, p.dw, p.dv);
}
}  // namespace detail

// `out`: an ErrorMotion, or any type with its members q, omega, domega (a sample).
template <class Motion>
void motion_from_error(const Quat& goal, const Vec3& e, const Vec3& edot, const Vec3& eddot, Motion& out) {
  detail::error_motion<false>(goal, e, edot, edot, eddot, out);
}

// motion_from_error while the goal filter turns the goal (`goal`: the goal
// at e): e_Q moves at erate = edot + J_l^-1(e) omega_g, whose second term
// keeps Q where the goal's turn would carry it, and Q's omega is still
// M(e) edot; so domega = d/dt (M(e) edot) = -2 vec(conj(P) d/dt D[edot / 2]
// + conj(dP/dt) D[edot / 2]), dP/dt = D[erate / 2]. Equal to
// motion_from_error plus domega_of_goal_follow(e, edot, erate - edot), with
// exp's coefficients taken once.
template <class Motion>
void motion_from_error_following_goal(const Quat& goal, const Vec3& e, const Vec3& edot, const Vec3& erate,
                                      const Vec3& eddot, Motion& out) {
  detail::error_motion<true>(goal, e, edot, erate, eddot, out);
}

// What a moving goal adds to domega in the error formulation. While the goal
// filter turns the goal, e_Q moves at edot + follow, where `follow` =
// J_l^-1(e) omega_g keeps Q where the goal's turn would carry it, and Q's
// omega is M(e) edot (omega_from_edot); so domega = d/dt (M(e) edot) has,
// beside motion_from_error's terms, DM(e)[follow] edot =
// -2 vec(conj(D[f]) D[v] + conj(P) D2[f, v]): P = exp(u), u = e / 2, D and D2
// the first and second derivatives of exp at u, f = follow / 2, v = edot / 2.
inline Vec3 domega_of_goal_follow(const Vec3& e, const Vec3& edot, const Vec3& follow) {
  const Vec3 u = 0.5 * e, v = 0.5 * edot, f = 0.5 * follow;
  const auto [cs, s, k2, k3] = exp_coefficients(u.squaredNorm());
  const double u_f = u.dot(f), u_v = u.dot(v), f_v = f.dot(v);
  const Quat P(cs, s * u.x(), s * u.y(), s * u.z());
  Quat Df, Dv, D2;
  Df[0] = -s * u_f;
  Df.tail<3>() = s * f + (k2 * u_f) * u;
  Dv[0] = -s * u_v;
  Dv.tail<3>() = s * v + (k2 * u_v) * u;
  D2[0] = -s * f_v - k2 * u_f * u_v;
  D2.tail<3>() = k2 * (u_f * v + u_v * f) + (k2 * f_v + k3 * u_f * u_v) * u;
  return -2.0 * vec(Quat(mul(conj(Df), Dv) + mul(conj(P), D2)));
}

// dQ/dt from the error rate, eq. (21): -1/2 Q * conj(Qg) * J_logQ(Qg conj(Q)) de_Q * Q.
inline Quat qdot_from_edot(const Quat& goal, const Quat& q, const Vec3& edot) {
  const Quat P = mul(goal, conj(q));
  return -0.5 * mul(mul(mul(q, conj(goal)), Quat(dq_dlog(P) * edot)), q);
}

// de_Q/dt from the quaternion rate, eq. (22): -2 J_Q(Qg conj(Q)) (Qg conj(Q) dQ conj(Q)).
inline Vec3 edot_from_qdot(const Quat& goal, const Quat& q, const Quat& qdot) {
  const Quat P = mul(goal, conj(q));
  return -2.0 * dlog_dq(P) * mul(mul(P, qdot), conj(q));
}

// de_Q/dt from base-frame omega: (22) with dQ/dt = 1/2 [0, omega] Q.
inline Vec3 edot_from_omega(const Quat& goal, const Quat& q, const Vec3& omega) {
  const Quat P = mul(goal, conj(q));
  return -dlog_dq(P) * mul(P, pure(omega));
}

// The 3x3 map M(e) with omega = M(e) de_Q/dt; at any e_Q (unwrapped too);
// singular where |e_Q| = 2 pi k, k >= 1 (turn_shell_distance).
inline Mat3 omega_map(const Vec3& e) {
  const Vec3 u = 0.5 * e;
  const Quat Pc = conj(exp(u));
  const Mat43 J = dexp_du(u);
  Mat3 M;
  for (int c = 0; c < 3; ++c) M.col(c) = -vec(mul(Pc, Quat(J.col(c))));
  return M;
}

namespace detail {
// |B_(2n+2)| / (2n+2)!, n < 10: the series of omega_map_gain in u = t^2.
constexpr double kGainSeries[10] = {1.0 / 12.0,
                                    1.0 / 720.0,
                                    1.0 / 30240.0,
                                    1.0 / 1209600.0,
                                    1.0 / 47900160.0,
                                    691.0 / 1307674368000.0,
                                    1.0 / 74724249600.0,
                                    3617.0 / 10670622842880000.0,
                                    43867.0 / 5109094217170944000.0,
                                    174611.0 / 802857662698291200000.0};
}  // namespace detail

// The gain k = 1/t^2 - cot(t/2) / (2 t) of J_r^-1 below, t = |e|, as a
// function of u = t^2: its series below u = 1 (the closed form cancels
// there; the series' truncation is below 1e-16 of k), the closed form
// beyond. Not finite on a shell t = 2 pi k, k >= 1.
inline double omega_map_gain(double u) {
  if (u < 1.0) {
    double k = detail::kGainSeries[9];
    for (int n = 8; n >= 0; --n) k = k * u + detail::kGainSeries[n];
    return k;
  }
  const double t = std::sqrt(u);
  return 1.0 / u - 0.5 / (t * std::tan(0.5 * t));
}

namespace detail {
// edot_at with its gain k = omega_map_gain(|e|^2) known.
EIGEN_ALWAYS_INLINE Vec3 solve_omega_map(const Vec3& e, double k, const Vec3& omega) {
  return -((1.0 - k * e.squaredNorm()) * omega + 0.5 * e.cross(omega) + (k * e.dot(omega)) * e);
}
}  // namespace detail

// de_Q/dt from base-frame omega at the error e (unwrapped or not), eq. (22):
// x with omega_map(e) x = omega, in closed form. omega_map(e) = -J_r(e), the
// right Jacobian of SO(3) at the rotation vector e, whose inverse is
// J_r^-1(e) = I + 1/2 [e]x + k [e]x^2, k = omega_map_gain(|e|^2), with
// [e]x^2 v = e (e . v) - |e|^2 v. Unbounded at a shell |e| = 2 pi k, k >= 1
// (on it, rounding leaves tan(|e| / 2) about 1e-16: huge, but finite).
inline Vec3 edot_at(const Vec3& e, const Vec3& omega) {
  return detail::solve_omega_map(e, omega_map_gain(e.squaredNorm()), omega);
}

// J_l^-1(e) v = J_r^-1(-e) v = I - 1/2 [e]x + k [e]x^2, the left Jacobian's
// inverse of SO(3) at the rotation vector e: the rate of e for
// exp(e / 2) * Q0 turning with base-frame omega = v (Q0 fixed), and of
// e_Q = 2 log(Qg conj(Q)) for a goal turning with v (Q fixed).
inline Vec3 left_jacobian_inverse(const Vec3& e, const Vec3& v) { return -edot_at(-e, v); }

// The unit quaternion at u in the exponential chart of a base: Q = exp(u / 2)
// * base, u a base-frame rotation vector: the chart of a goal (or anchor)
// that turns about a fixed axis, whose chart rate is its angular velocity
// itself. The integrator moves u by vector addition and re-centres the chart
// after each step. At u = 0 (a chart just re-centred) it is the base itself.
inline Quat chart_point(const Quat& base, const Vec3& u) { return is_zero(u) ? base : Quat(mul(exp(0.5 * u), base)); }

// The unit quaternion at p in the Cayley chart of a base: Q = c(p) * base,
// c(p) = [1, p / 2] / |[1, p / 2]|, p = 2 tan(theta / 2) n for a base-frame
// rotation by theta about n (p = u + O(|u|^3) of its rotation vector u). Ude's
// Q is integrated in the Cayley chart of the step's start (cayley_rate),
// re-centred after each step: Runge-Kutta in a chart keeps |Q| = 1 and the
// method's order, and this chart costs neither a sine nor a series, its rate
// no gain. It covers theta < pi, a step turning Q by less than half a turn;
// at p = 0 it is the base itself, exactly.
inline Quat cayley_point(const Quat& base, const Vec3& p) {
  const Quat c(1.0, 0.5 * p[0], 0.5 * p[1], 0.5 * p[2]);
  return mul(c / std::sqrt(1.0 + 0.25 * p.squaredNorm()), base);
}

// dp/dt of Q = cayley_point(base, p) turning with base-frame omega, the base
// held (dQ/dt = 1/2 omega * Q): omega + 1/2 omega x p + 1/4 (omega . p) p.
inline Vec3 cayley_rate(const Vec3& p, const Vec3& omega) {
  return omega + 0.5 * omega.cross(p) + (0.25 * omega.dot(p)) * p;
}

// The Cayley coordinates p of the rotation vector u (|u| < pi) are
// cayley_ratio(|u|^2) u: cayley_point(base, p) = exp(u / 2) * base for the
// ratio tan(t / 2) / (t / 2), t = |u|. Below t = detail::kSeriesAngle from
// four terms of its series in r = t^2, past which the truncation is below 1e-17.
inline double cayley_ratio(double r) {
  if (r < detail::kSeriesAngle * detail::kSeriesAngle) return 1.0 + r * (1.0 / 12.0 + r * (1.0 / 120.0 + r * (17.0 / 20160.0)));
  const double half = 0.5 * std::sqrt(r);
  return std::tan(half) / half;
}

namespace detail {
// J_r^-1's gain k = omega_map_gain(|e|^2) from exp's coefficients at e / 2:
// with r = |e| / 2, cot r = cos r / sin r gives k = -c2(r) / (4 sinc r).
inline double omega_map_gain_of(const ExpCoefficients& c) { return -c.k2 / (4.0 * c.s); }
// d^2 e_Q/dt^2 at e from domega, e's rate, exp's coefficients at e / 2 and
// the gain: omega_map's inverse of domega less the part that edot makes
// alone (d2e_Q = 0), motion_from_error's.
inline Vec3 eddot_with(const ExpCoefficients& c, double gain, const Vec3& e, const Vec3& edot, const Vec3& domega) {
  const ExpRates p = exp_rates(c, e, edot, edot, Vec3::Zero());
  return solve_omega_map(e, gain, domega + 2.0 * vec_of_conj_product(p.cs, p.su, p.ddw, p.ddv));
}
}  // namespace detail

// d^2 e_Q/dt^2 from e_Q, its rate and the base-frame angular acceleration: the
// inverse of domega_from_eddot.
inline Vec3 eddot_from_domega(const Vec3& e, const Vec3& edot, const Vec3& domega) {
  const ExpCoefficients c = exp_coefficients(0.25 * e.squaredNorm());
  return detail::eddot_with(c, detail::omega_map_gain_of(c), e, edot, domega);
}

// de_Q/dt and d^2 e_Q/dt^2 at e from the base-frame omega and domega
// (edot_at, then eddot_from_domega), with exp's coefficients at e / 2 taken
// once: the fit of the error formulation takes them at every sample.
inline void error_rates(const Vec3& e, const Vec3& omega, const Vec3& domega, Vec3& edot, Vec3& eddot) {
  const ExpCoefficients c = exp_coefficients(0.25 * e.squaredNorm());
  const double gain = detail::omega_map_gain_of(c);
  edot = detail::solve_omega_map(e, gain, omega);
  eddot = detail::eddot_with(c, gain, e, edot, domega);
}

// The unit quaternion [w, x, y, z] of a rotation matrix (Shepperd's method:
// the largest of w, x, y, z is computed first, so no branch divides by ~0).
inline Quat from_rotation_matrix(const Mat3& R) {
  const double trace = R.trace();
  Quat q;
  if (trace >= R(0, 0) && trace >= R(1, 1) && trace >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + trace);
    q << 0.25 * s, (R(2, 1) - R(1, 2)) / s, (R(0, 2) - R(2, 0)) / s, (R(1, 0) - R(0, 1)) / s;
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + R(0, 0) - R(1, 1) - R(2, 2));
    q << (R(2, 1) - R(1, 2)) / s, 0.25 * s, (R(0, 1) + R(1, 0)) / s, (R(0, 2) + R(2, 0)) / s;
  } else if (R(1, 1) >= R(2, 2)) {
    const double s = 2.0 * std::sqrt(1.0 + R(1, 1) - R(0, 0) - R(2, 2));
    q << (R(0, 2) - R(2, 0)) / s, (R(0, 1) + R(1, 0)) / s, 0.25 * s, (R(1, 2) + R(2, 1)) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + R(2, 2) - R(0, 0) - R(1, 1));
    q << (R(1, 0) - R(0, 1)) / s, (R(0, 2) + R(2, 0)) / s, (R(1, 2) + R(2, 1)) / s, 0.25 * s;
  }
  return q.normalized();
}

// The rotation matrix of a unit quaternion.
inline Mat3 to_rotation_matrix(const Quat& q) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  Mat3 R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
       2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
       2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

// Accepts q if its norm is within kUnitNormTolerance of 1 and returns it
// normalised; otherwise throws InvalidArgument naming the argument. A q whose
// norm is 1 to rounding is returned as it is, so that checking a model that
// was saved and loaded changes no bit of it.
inline Quat checked_unit(const Quat& q, const char* argument) {
  require_all_finite(q, argument);
  const double n = q.norm();
  if (!(std::abs(n - 1.0) <= kUnitNormTolerance)) fail(argument, "is not a unit quaternion [w, x, y, z] (norm " + number_text(n) + ")");
  return std::abs(n - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon() ? q : Quat(q / n);
}

// Sign continuity of a sequence of quaternions (one a row): flips rows so that
// q_k . q_{k-1} >= 0. The first row is kept as given.
inline void make_continuous(Eigen::Ref<QuatStack> q) {
  for (Eigen::Index k = 1; k < q.rows(); ++k)
    if (q.row(k).dot(q.row(k - 1)) < 0.0) q.row(k) *= -1.0;
}

// The sign of `q` that lies in the hemisphere of `reference` (q . ref >= 0).
inline Quat same_hemisphere(const Quat& q, const Quat& reference) {
  return q.dot(reference) < 0.0 ? Quat(-q) : q;
}

// The angle in [0, pi] of the rotation p, either sign: |2 log(p)| with p in
// the hemisphere w >= 0, 2 atan2(|vec(p)|, |w(p)|), without log's vector.
inline double rotation_angle(const Quat& p) { return 2.0 * angle_of(vec_norm(p), std::abs(p[0])); }

// The angle in [0, pi] of the shortest rotation between a and b, either
// sign of each: |2 log(a conj(b))| with a in b's hemisphere, 2 atan2(|vec(P)|,
// |w(P)|) for P = a conj(b), without log's vector (the distance of phase
// stopping takes it at every stage).
inline double rotation_angle(const Quat& a, const Quat& b) { return rotation_angle(mul(a, conj(b))); }

}  // namespace quat
}  // namespace qdmp
