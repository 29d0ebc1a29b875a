// Rhythmic DMPs: the periodic basis, the period estimate, learning a cycle
// from a noisy recording of a few cycles, and the online changes of anchor,
// amplitude and period, for position and orientation.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "helpers.hpp"
#include "qdmp/dmp/period.hpp"
#include "qdmp/dmp/periodic_basis.hpp"
#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_dmp.hpp"
#include "qdmp/io/model_json.hpp"
#include "qdmp/lie/finite_difference.hpp"

using namespace qdmp;
using qdmp::test::axis_angle;

namespace {

// A wiping-like cycle: a figure eight in the plane (m) and a rocking tool
// (a rotation vector about a fixed centre, rad), period T, at phase
// 2 pi t / T + start.
struct Wiping {
  double period = 1.3;
  double start = 0.7;
  Eigen::Vector2d centre{0.5, -0.2};
  Quat q_centre = axis_angle(0.4, Vec3(0.3, -1.0, 0.5));

  double angle(double t) const { return 2.0 * kPi * t / period + start; }
  Eigen::VectorXd y(double t) const {
    const double a = angle(t);
    return Eigen::Vector2d(centre.x() + 0.12 * std::sin(a), centre.y() + 0.05 * std::sin(2.0 * a) + 0.01 * std::cos(a));
  }
  Vec3 rotation(double t) const {
    const double a = angle(t);
    return Vec3(0.4 * std::sin(a), 0.25 * std::sin(2.0 * a + 0.5), 0.15 * std::cos(a));
  }
  Quat q(double t) const { return quat::mul(quat::exp(0.5 * rotation(t)), q_centre); }
};

struct Recording {
  Eigen::VectorXd t;
  RowMatrix y;
  QuatStack q;
};

// cycles of `w` sampled at `rate` Hz with Gaussian noise (m and rad).
Recording record(const Wiping& w, double cycles, double rate, double position_noise, double angle_noise,
                 unsigned seed = 3) {
  const Eigen::Index n = static_cast<Eigen::Index>(cycles * w.period * rate) + 1;
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Recording r;
  r.t.resize(n);
  r.y.resize(n, 2);
  r.q.resize(n, 4);
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rate;
    r.t[k] = t;
    r.y.row(k) = (w.y(t) + position_noise * Eigen::Vector2d(normal(rng), normal(rng))).transpose();
    const Vec3 noise = angle_noise * Vec3(normal(rng), normal(rng), normal(rng));
    r.q.row(k) = quat::mul(quat::exp(0.5 * noise), w.q(t)).transpose();
  }
  return r;
}

// The largest distance of a rollout from the noise-free cycle once the start
// from rest has passed (after two periods), at the rollout's own phase: the
// model's period (checked on its own) sets the rollout's clock.
double position_gap(const PositionTrajectory& run, const Wiping& w, double period) {
  double gap = 0.0;
  for (Eigen::Index k = 0; k < run.t.size(); ++k)
    if (run.t[k] >= 2.0 * period)
      gap = std::max(gap, (run.y.row(k).transpose() - w.y(run.t[k] * w.period / period)).norm());
  return gap;
}

double orientation_gap(const OrientationTrajectory& run, const Wiping& w, double period) {
  double gap = 0.0;
  for (Eigen::Index k = 0; k < run.t.size(); ++k) {
    if (run.t[k] < 2.0 * period) continue;
    const Quat q = run.q.row(k).transpose();
    gap = std::max(gap, quat::error(quat::same_hemisphere(w.q(run.t[k] * w.period / period), q), q).norm());
  }
  return gap;
}

// The period of a signal from its upward crossings of its mean after t_from.
double measured_period(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double t_from) {
  double mean = 0.0;
  int count = 0;
  for (Eigen::Index k = 0; k < t.size(); ++k)
    if (t[k] >= t_from) mean += x[k], ++count;
  mean /= count;
  std::vector<double> crossings;
  for (Eigen::Index k = 1; k < t.size(); ++k)
    if (t[k - 1] >= t_from && x[k - 1] < mean && x[k] >= mean)
      crossings.push_back(t[k - 1] + (mean - x[k - 1]) / (x[k] - x[k - 1]) * (t[k] - t[k - 1]));
  EXPECT_GE(crossings.size(), 3u);
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

}  // namespace

TEST(PeriodicBasis, ActivationsSumToOneAndTheirSlopesAreTheirDerivatives) {
  const PeriodicBasis basis(20);
  for (double phi : {0.0, 0.1, 1.0, 3.1, 2.0 * kPi - 1e-3, 7.0, -2.0}) {
    Eigen::VectorXd a, slope;
    basis.normalised(phi, a, &slope);
    EXPECT_NEAR(a.sum(), 1.0, 1e-14);
    const Eigen::VectorXd numeric = numerical_derivative([&](double p) {
      Eigen::VectorXd v;
      basis.normalised(p, v);
      return v;
    }, phi);
    EXPECT_MATRIX_NEAR(slope, numeric, 1e-6);
  }
}

TEST(PeriodicBasis, ForcingIsPeriodicAndTheTableFollowsTheSum) {
  const PeriodicBasis basis(50);
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd weights(50, 3);
  for (Eigen::Index i = 0; i < weights.size(); ++i) weights.data()[i] = 100.0 * normal(rng);
  PeriodicForcing table;
  table.build(basis, weights);
  double worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double phi = -10.0 + 0.0071 * k;
    Eigen::VectorXd exact, shifted;
    basis.forcing(phi, weights, exact);
    basis.forcing(phi + 2.0 * kPi, weights, shifted);
    EXPECT_MATRIX_NEAR(exact, shifted, 1e-9);
    worst = std::max(worst, (table.at(phi) - exact).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 3e-6 * weights.cwiseAbs().maxCoeff()) << "table error " << worst;
}

TEST(PeriodicBasis, FitRecoversACycleItCanCarry) {
  const PeriodicBasis basis(30);
  Eigen::MatrixXd weights(30, 2);
  for (int i = 0; i < 30; ++i) weights.row(i) << std::sin(0.7 * i), 0.3 * std::cos(2.1 * i);
  Eigen::VectorXd phi(900);
  Eigen::MatrixXd target(900, 2);
  Eigen::VectorXd f;
  for (Eigen::Index k = 0; k < 900; ++k) {
    phi[k] = 0.021 * k;  // three cycles, unevenly against the kernels
    basis.forcing(phi[k], weights, f);
    target.row(k) = f.transpose();
  }
  EXPECT_MATRIX_NEAR(basis.fit(phi, target, 1e-12), weights, 1e-6);
}

TEST(PeriodicBasis, RefusesKernelCountsOutOfRange) {
  EXPECT_THROW(PeriodicBasis(1), InvalidArgument);
  EXPECT_THROW(PeriodicBasis(kMaxKernels + 1), InvalidArgument);
}

TEST(Period, EstimatedWithinHalfAPercentFromThreeToSixNoisyCycles) {
  for (double period : {0.4, 1.3, 4.0}) {
    for (double cycles : {3.0, 4.5, 6.0}) {
      for (double start : {0.0, 4.5}) {
        Wiping w;
        w.period = period;
        w.start = start;
        const Recording r = record(w, cycles, 200.0, 1e-4, 1e-3);
        const double estimate = estimate_period(r.t, r.y, "y");
        EXPECT_NEAR(estimate / period, 1.0, 0.005) << period << " s, " << cycles << " cycles, start " << start;
        const double from_q = estimate_period(r.t, RowMatrix(r.q), "q");
        EXPECT_NEAR(from_q / period, 1.0, 0.005) << period << " s, " << cycles << " cycles (q)";
      }
    }
  }
}

TEST(Period, ARecordingWithoutARepeatIsRefused) {
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(500, 0.0, 5.0);
  RowMatrix ramp(500, 1), still = RowMatrix::Constant(500, 1, 0.3);
  ramp.col(0) = t;
  EXPECT_THROW(estimate_period(t, ramp, "y"), InvalidArgument);
  EXPECT_THROW(estimate_period(t, still, "y"), InvalidArgument);
}

TEST(RhythmicPosition, FollowsTheNoiseFreeCycleFromANoisyRecording) {
  for (double cycles : {3.0, 4.4, 6.0}) {
    Wiping w;
    const Recording r = record(w, cycles, 200.0, 1e-4, 1e-3);
    RhythmicPositionDMP dmp(50, rhythmic_gains());
    dmp.fit(r.t, r.y);
    EXPECT_NEAR(dmp.model().period / w.period, 1.0, 0.005);
    EXPECT_MATRIX_NEAR(dmp.model().anchor, Eigen::Vector2d(w.centre), 1e-3);
    const PositionTrajectory run = dmp.rollout(1e-3, 6.0 * w.period);
    EXPECT_LT(position_gap(run, w, dmp.model().period), 1e-3) << cycles << " cycles";
  }
}

TEST(RhythmicOrientation, FollowsTheNoiseFreeCycleFromANoisyRecording) {
  for (double cycles : {3.0, 4.4, 6.0}) {
    Wiping w;
    const Recording r = record(w, cycles, 200.0, 1e-4, 1e-3);
    RhythmicOrientationDMP dmp(50, rhythmic_gains());
    dmp.fit(r.t, r.q);
    EXPECT_NEAR(dmp.model().period / w.period, 1.0, 0.005);
    const OrientationTrajectory run = dmp.rollout(1e-3, 6.0 * w.period);
    EXPECT_LT(orientation_gap(run, w, dmp.model().period), 0.01) << cycles << " cycles";
  }
}

TEST(Rhythmic, AGivenPeriodOverridesTheEstimate) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicPositionDMP dmp(50, rhythmic_gains());
  RhythmicFitOptions options;
  options.period = 1.3;
  dmp.fit(r.t, r.y, options);
  EXPECT_EQ(dmp.model().period, 1.3);
  options.period = 10.0;  // longer than the recording
  EXPECT_THROW(dmp.fit(r.t, r.y, options), InvalidArgument);
  options.period = -1.0;
  EXPECT_THROW(dmp.fit(r.t, r.y, options), InvalidArgument);
}

TEST(Rhythmic, SeveralRecordingsStartingAnywhereFitOneCycle) {
  Wiping w;
  Wiping later = w;
  later.start = w.start + 2.1;  // recorded from another point of the cycle
  later.period = 1.33;           // a little slower
  const Recording a = record(w, 3.5, 200.0, 1e-4, 1e-3, 1), b = record(later, 4.0, 200.0, 1e-4, 1e-3, 2);
  RhythmicPositionDMP position(50, rhythmic_gains());
  position.fit(std::vector<PositionDemo>{PositionDemo{a.t, a.y, std::nullopt, std::nullopt},
                                         PositionDemo{b.t, b.y, std::nullopt, std::nullopt}},
               RhythmicFitOptions{});
  EXPECT_NEAR(position.model().period / w.period, 1.0, 0.005);
  EXPECT_LT(position_gap(position.rollout(1e-3, 6.0 * w.period), w, position.model().period), 1e-3);
  RhythmicOrientationDMP orientation(50, rhythmic_gains());
  orientation.fit(std::vector<OrientationDemo>{OrientationDemo{a.t, a.q, std::nullopt, std::nullopt},
                                               OrientationDemo{b.t, b.q, std::nullopt, std::nullopt}},
                  RhythmicFitOptions{});
  EXPECT_LT(orientation_gap(orientation.rollout(1e-3, 6.0 * w.period), w, orientation.model().period), 0.01);
}

TEST(RhythmicOrientation, ACycleTooWideForItsAnchorIsRefused) {
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(801, 0.0, 4.0);
  QuatStack q(801, 4);
  for (Eigen::Index k = 0; k < 801; ++k)
    q.row(k) = quat::exp(Vec3(0.5 * 2.9 * std::sin(2.0 * kPi * t[k]), 0.0, 0.0)).transpose();
  RhythmicOrientationDMP dmp(50, rhythmic_gains());
  EXPECT_THROW(dmp.fit(t, q), InvalidArgument);
}

// The sample's rates are the derivatives of its own run, with every online
// change under way (the filter moving anchor, amplitude and period).
TEST(Rhythmic, SampleRatesAreTheDerivativesOfTheRunUnderTheFilter) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicPositionDMP position(50, rhythmic_gains());
  position.fit(r.t, r.y);
  RhythmicOrientationDMP orientation(50, rhythmic_gains());
  orientation.fit(r.t, r.q);
  const double h = 1e-5;
  position.reset();
  orientation.reset();
  for (int k = 0; k < 200; ++k) position.step(1e-3), orientation.step(1e-3);
  position.set_goal({Eigen::Vector2d(0.6, -0.1), Eigen::Vector2d(1.5, 0.7), 1.0}, 5.0);
  orientation.set_goal({axis_angle(0.5, Vec3(0.2, -1.0, 0.6)), Vec3(1.3, 0.8, 1.1), 1.0}, 5.0);
  for (int k = 0; k < 100; ++k) position.step(h), orientation.step(h);
  for (int k = 0; k < 5; ++k) {
    const PositionSample p0 = position.sample();
    const OrientationSample q0 = orientation.sample();
    position.step(h), orientation.step(h);
    const PositionSample p1 = position.sample();
    const OrientationSample q1 = orientation.sample();
    position.step(h), orientation.step(h);
    const PositionSample p2 = position.sample();
    const OrientationSample q2 = orientation.sample();
    EXPECT_MATRIX_NEAR(p1.yd, (p2.y - p0.y) / (2 * h), 1e-6 * (1.0 + p1.yd.norm()));
    EXPECT_MATRIX_NEAR(p1.ydd, (p2.yd - p0.yd) / (2 * h), 1e-5 * (1.0 + p1.ydd.norm()));
    const Vec3 omega = quat::error(q2.q, q0.q) / (2 * h);
    EXPECT_MATRIX_NEAR(q1.omega, omega, 1e-6 * (1.0 + q1.omega.norm()));
    EXPECT_MATRIX_NEAR(q1.domega, (q2.omega - q0.omega) / (2 * h), 1e-5 * (1.0 + q1.domega.norm()));
  }
}

// A period or amplitude change through the filter: no jump in velocity (its
// change over the step across the switch falls with dt), and the new period
// is the output's.
TEST(Rhythmic, APeriodChangeIsSmoothAndTakesHold) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  double jumps[2][2];
  for (int i = 0; i < 2; ++i) {
    const double dt = i == 0 ? 1e-3 : 1e-4;
    RhythmicPositionDMP position(50, rhythmic_gains());
    position.fit(r.t, r.y);
    RhythmicOrientationDMP orientation(50, rhythmic_gains());
    orientation.fit(r.t, r.q);
    position.reset();
    orientation.reset();
    const int before = static_cast<int>(2.0 * w.period / dt);
    for (int k = 0; k < before; ++k) position.step(dt), orientation.step(dt);
    const Eigen::VectorXd yd = position.sample().yd;
    const Vec3 omega = orientation.sample().omega;
    position.set_goal({position.goal().anchor, Eigen::Vector2d(1.4, 1.4), 0.9}, 20.0);
    orientation.set_goal({orientation.goal().anchor, Vec3(1.4, 1.4, 1.4), 0.9}, 20.0);
    position.step(dt);
    orientation.step(dt);
    jumps[i][0] = (position.sample().yd - yd).norm();
    jumps[i][1] = (orientation.sample().omega - omega).norm();
  }
  EXPECT_LT(jumps[1][0], 0.2 * jumps[0][0]) << jumps[0][0] << " -> " << jumps[1][0];
  EXPECT_LT(jumps[1][1], 0.2 * jumps[0][1]) << jumps[0][1] << " -> " << jumps[1][1];

  RhythmicPositionDMP position(50, rhythmic_gains());
  position.fit(r.t, r.y);
  position.reset();
  for (int k = 0; k < 2000; ++k) position.step(1e-3);
  position.set_goal({position.goal().anchor, Eigen::Vector2d(1.0, 1.0), 0.9}, 20.0);
  std::vector<double> t, x;
  for (int k = 0; k < 8000; ++k) {
    position.step(1e-3);
    t.push_back(position.sample().t);
    x.push_back(position.sample().y[0]);
  }
  const Eigen::Map<Eigen::VectorXd> tt(t.data(), t.size()), xx(x.data(), x.size());
  EXPECT_NEAR(measured_period(tt, xx, 2.0 + 1.5) / 0.9, 1.0, 0.005);
  EXPECT_NEAR(position.goal().period, 0.9, 1e-9);
}

// The filter turns the anchor about a fixed axis, as (25) the goal:
// Qa(t) = exp((1 - e^(-alpha_g t)) d / 2) Qa(0), d = 2 log(Qa_new conj(Qa(0))),
// at every step; then the anchor is the new one exactly.
TEST(Rhythmic, TheFilterTurnsTheAnchorAsItsClosedForm) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicOrientationDMP dmp(50, rhythmic_gains());
  dmp.fit(r.t, r.q);
  const double gain = 20.0, dt = 1e-3;
  for (int k = 0; k < 500; ++k) dmp.step(dt);
  const RhythmicOrientationTarget start = dmp.goal();
  const Quat target = quat::mul(quat::exp(Vec3(-0.1, 0.05, 0.2)), start.anchor);
  const Vec3 turn = quat::error(target, start.anchor);
  dmp.set_goal({target, start.amplitude, start.period}, gain);
  double worst = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    dmp.step(dt);
    const Quat expected = quat::mul(quat::exp((0.5 * (1.0 - std::exp(-gain * k * dt))) * turn), start.anchor);
    worst = std::max(worst, quat::rotation_angle(dmp.goal().anchor, expected));
  }
  EXPECT_LE(worst, 1e-9);
  EXPECT_MATRIX_NEAR(dmp.goal().anchor, target, 0.0);
}

// The amplitude scales the cycle about its anchor; 0 brings the motion to
// rest at the anchor (the stop).
TEST(Rhythmic, AmplitudeScalesTheCycleAndZeroStopsAtTheAnchor) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicPositionDMP position(50, rhythmic_gains());
  position.fit(r.t, r.y);
  RhythmicPositionStart doubled;
  doubled.amplitude = Eigen::Vector2d(2.0, 0.5);
  const PositionTrajectory plain = position.rollout(1e-3, 5.0 * w.period);
  const PositionTrajectory scaled = position.rollout(1e-3, 5.0 * w.period, doubled);
  const Eigen::Index late = plain.t.size() - 1;
  const Eigen::VectorXd anchor = position.model().anchor;
  for (Eigen::Index k = late - 1300; k <= late; k += 97) {
    const Eigen::VectorXd a = plain.y.row(k).transpose() - anchor, b = scaled.y.row(k).transpose() - anchor;
    EXPECT_NEAR(b[0], 2.0 * a[0], 1e-6);
    EXPECT_NEAR(b[1], 0.5 * a[1], 1e-6);
  }
  // The stop: amplitude to 0 through the filter, at rest at the anchor within two periods.
  RhythmicOrientationDMP orientation(50, rhythmic_gains());
  orientation.fit(r.t, r.q);
  position.reset();
  orientation.reset();
  for (int k = 0; k < 3000; ++k) position.step(1e-3), orientation.step(1e-3);
  const double gain = std::log(1000.0) / (1.5 * w.period);
  position.set_goal({anchor, Eigen::Vector2d::Zero(), w.period}, gain);
  orientation.set_goal({orientation.model().anchor, Vec3::Zero(), w.period}, gain);
  for (int k = 0; k < static_cast<int>(2.0 * w.period / 1e-3); ++k) position.step(1e-3), orientation.step(1e-3);
  EXPECT_LT((position.sample().y - anchor).norm(), 1e-4);
  EXPECT_LT(position.sample().yd.norm(), 1e-3);
  EXPECT_LT(quat::error(orientation.model().anchor, orientation.sample().q).norm(), 1e-3);
  EXPECT_LT(orientation.sample().omega.norm(), 1e-2);
}

// A new anchor through the filter carries the cycle there, Q and omega
// continuous; at once, Q and omega are held across the switch.
TEST(RhythmicOrientation, ANewAnchorMovesTheCycleSmoothly) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicOrientationDMP dmp(50, rhythmic_gains());
  dmp.fit(r.t, r.q);
  const Quat new_anchor = quat::mul(quat::exp(Vec3(0.0, 0.0, 0.3)), dmp.model().anchor);
  for (double gain : {0.0, 10.0}) {
    dmp.reset();
    for (int k = 0; k < 2000; ++k) dmp.step(1e-3);
    const OrientationSample before = dmp.sample();
    dmp.set_goal({new_anchor, Vec3::Ones(), dmp.model().period}, gain);
    if (gain == 0.0) {
      EXPECT_MATRIX_NEAR(dmp.sample().q, before.q, 1e-12);
      EXPECT_MATRIX_NEAR(dmp.sample().omega, before.omega, 1e-9);
    }
    dmp.step(1e-3);
    EXPECT_LT(quat::error(dmp.sample().q, before.q).norm(), 1e-3 * (before.omega.norm() + 1.0) * 1.01);
    for (int k = 0; k < 6000; ++k) dmp.step(1e-3);
  }
  // An anchor given with the other sign is the same rotation: Q keeps its sign.
  dmp.reset();
  for (int k = 0; k < 500; ++k) dmp.step(1e-3);
  const Quat q_before = dmp.sample().q;
  dmp.set_goal({-new_anchor, Vec3::Ones(), dmp.model().period}, 0.0);
  EXPECT_MATRIX_NEAR(dmp.sample().q, q_before, 1e-12);
  dmp.step(1e-3);
  EXPECT_GT(dmp.sample().q.dot(q_before), 0.99);
  // Long after, the cycle is the old one carried by the anchor's turn.
  RhythmicOrientationStart moved;
  moved.anchor = new_anchor;
  const OrientationTrajectory reference = dmp.rollout(1e-3, 6.0 * w.period, moved);
  dmp.reset();
  for (int k = 0; k < 1000; ++k) dmp.step(1e-3);
  dmp.set_goal({new_anchor, Vec3::Ones(), dmp.model().period}, 10.0);
  for (Eigen::Index k = 1001; k < reference.t.size(); ++k) {
    dmp.step(1e-3);
    if (k > 5000 && k % 97 == 0) {
      EXPECT_LT(quat::error(quat::same_hemisphere(reference.q.row(k).transpose(), dmp.sample().q), dmp.sample().q).norm(), 1e-3) << k;
    }
  }
}

TEST(Rhythmic, PhaseStoppingHoldsTheCycleWhileTheRobotIsHeld) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicPositionDMP dmp(50, rhythmic_gains());
  dmp.fit(r.t, r.y);
  Modulation m;
  m.stop = Stop::Phase;
  m.stop_gain = 1e4;
  dmp.set_modulation(m);
  dmp.reset();
  for (int k = 0; k < 2000; ++k) dmp.step(1e-3);
  const Eigen::VectorXd held = dmp.sample().y + Eigen::Vector2d(0.05, 0.0);
  const double phase = dmp.phase();
  PositionInput in;
  in.y_robot = &held;
  for (int k = 0; k < 1000; ++k) dmp.step(1e-3, in);
  // 5 cm behind: the phase advances 1 / (1 + 1e4 0.05^2) = 1/26 as fast, at most.
  const double advanced = std::remainder(dmp.phase() - phase, 2.0 * kPi);
  EXPECT_LT(std::abs(advanced), 2.0 * kPi * (1.0 / w.period) / 20.0);
}

TEST(Rhythmic, BadTargetsAreRefusedAndLeaveTheRunAsItWas) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicPositionDMP dmp(50, rhythmic_gains());
  dmp.fit(r.t, r.y);
  dmp.reset();
  for (int k = 0; k < 100; ++k) dmp.step(1e-3);
  const Eigen::VectorXd state = dmp.state();
  const Eigen::VectorXd anchor = dmp.model().anchor;
  EXPECT_THROW(dmp.set_goal({anchor, Eigen::Vector2d(-1.0, 1.0), 1.0}, 0.0), InvalidArgument);
  EXPECT_THROW(dmp.set_goal({anchor, Eigen::Vector2d(1.0, 1.0), 0.0}, 0.0), InvalidArgument);
  EXPECT_THROW(dmp.set_goal({anchor, Eigen::Vector3d(1.0, 1.0, 1.0), 1.0}, 0.0), InvalidArgument);
  EXPECT_THROW(dmp.set_goal({Eigen::Vector3d(0, 0, 0), Eigen::Vector2d(1.0, 1.0), 1.0}, 0.0), InvalidArgument);
  EXPECT_THROW(dmp.set_goal({anchor, Eigen::Vector2d(1.0, 1.0), 1.0}, -1.0), InvalidArgument);
  EXPECT_EQ((dmp.state() - state).norm(), 0.0);
  RhythmicPositionStart bad;
  bad.period = 1e9;
  EXPECT_THROW(dmp.reset(bad), InvalidArgument);
  RhythmicPositionDMP untrained;
  EXPECT_THROW(untrained.reset(), InvalidArgument);
}

// Semi-implicit Euler takes the run's speed factor too: after a period
// change, one step moves y by h (yd + h ydd), the velocity first.
TEST(Rhythmic, SemiImplicitEulerStepsAtTheChangedPeriod) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicPositionDMP dmp;
  dmp.fit(r.t, r.y);
  dmp.set_integrator(Integrator::SemiImplicitEuler);
  dmp.reset();
  for (int k = 0; k < 500; ++k) dmp.step(1e-3);
  dmp.set_goal({dmp.model().anchor, Eigen::Vector2d(1.0, 1.0), 0.7}, 0.0);
  const PositionSample before = dmp.sample();
  const double h = 1e-3;
  dmp.step(h);
  EXPECT_MATRIX_NEAR(dmp.sample().y, before.y + h * (before.yd + h * before.ydd), 1e-13);
}

TEST(Rhythmic, TheModelFileKeepsTheRunBitForBit) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 1e-4, 1e-3);
  RhythmicPositionDMP position;
  position.fit(r.t, r.y);
  Modulation m;
  m.stop = Stop::Phase;
  m.stop_gain = 3.0;
  position.set_modulation(m);
  RhythmicOrientationDMP orientation;
  orientation.fit(r.t, r.q);
  orientation.set_integrator(Integrator::SemiImplicitEuler);
  const AnyDMP p = dmp_from_json(to_json(position)), o = dmp_from_json(to_json(orientation));
  ASSERT_TRUE(std::holds_alternative<RhythmicPositionDMP>(p));
  ASSERT_TRUE(std::holds_alternative<RhythmicOrientationDMP>(o));
  RhythmicPositionDMP p2 = std::get<RhythmicPositionDMP>(p);
  RhythmicOrientationDMP o2 = std::get<RhythmicOrientationDMP>(o);
  EXPECT_EQ(p2.modulation().stop, Stop::Phase);
  EXPECT_EQ(o2.integrator(), Integrator::SemiImplicitEuler);
  EXPECT_EQ((position.rollout(1e-3).y - p2.rollout(1e-3).y).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((orientation.rollout(1e-3).q - o2.rollout(1e-3).q).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_STREQ(kind_name(p), "rhythmic_position");
}

// Position and orientation on one phase: one period for both, each part
// within the single kinds' accuracy, and several recordings aligned by both
// parts at once.
TEST(RhythmicCartesian, FollowsBothPartsOfTheCycleOnOnePhase) {
  Wiping w;
  Wiping later = w;
  later.start = w.start + 2.1;
  const Recording a = record(w, 4.0, 200.0, 1e-4, 1e-3, 1), b = record(later, 3.5, 200.0, 1e-4, 1e-3, 2);
  for (int several = 0; several < 2; ++several) {
    RhythmicCartesianDMP dmp;
    if (several)
      dmp.fit(std::vector<CartesianDemo>{CartesianDemo{a.t, a.y, a.q}, CartesianDemo{b.t, b.y, b.q}});
    else
      dmp.fit(a.t, a.y, a.q);
    const RhythmicCartesianModel m = dmp.model();
    EXPECT_EQ(m.position.period, m.orientation.period);
    EXPECT_NEAR(m.position.period / w.period, 1.0, 0.005);
    const CartesianTrajectory run = dmp.rollout(1e-3, 6.0 * w.period);
    PositionTrajectory p;
    p.t = run.t;
    p.y = run.y;
    OrientationTrajectory o;
    o.t = run.t;
    o.q = run.q;
    EXPECT_LT(position_gap(p, w, m.position.period), 1e-3) << several;
    EXPECT_LT(orientation_gap(o, w, m.position.period), 0.01) << several;
  }
}

TEST(RhythmicCartesian, APeriodChangeActsOnBothPartsAndMustBeOne) {
  Wiping w;
  const Recording r = record(w, 4.0, 200.0, 0.0, 0.0);
  RhythmicCartesianDMP dmp;
  dmp.fit(r.t, r.y, r.q);
  dmp.reset();
  for (int k = 0; k < 1000; ++k) dmp.step(1e-3);
  RhythmicCartesianTarget target = dmp.system().target();
  target.position.period = target.orientation.period = 0.8;
  dmp.set_goal(target, 10.0);
  for (int k = 0; k < 3000; ++k) dmp.step(1e-3);
  EXPECT_NEAR(dmp.goal().position.period, 0.8, 1e-9);
  EXPECT_NEAR(dmp.goal().orientation.period, 0.8, 1e-9);
  target.orientation.period = 0.9;
  EXPECT_THROW(dmp.set_goal(target, 10.0), InvalidArgument);
  const AnyDMP copy = dmp_from_json(to_json(dmp));
  RhythmicCartesianDMP restored = std::get<RhythmicCartesianDMP>(copy);
  EXPECT_EQ((restored.rollout(1e-3).q - dmp.rollout(1e-3).q).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((restored.rollout(1e-3).y - dmp.rollout(1e-3).y).cwiseAbs().maxCoeff(), 0.0);
}
