// Position, orientation (both formulations) and Cartesian DMPs reproducing
// demos, scaling in space and time, and the degenerate-scaling policy.
#include <gtest/gtest.h>

#include <cstdio>

#include "helpers.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/position_dmp.hpp"

using namespace qdmp;
using qdmp::test::kFig6Goal;

namespace {

Gains case1() { return Gains{60.0, 15.0, kDefaultAlphaX}; }

// Error trajectory 2 log(goal conj(q_k)) of a stack of quaternions.
Vec3Stack errors(const QuatStack& q, const Quat& goal) {
  Vec3Stack e(q.rows(), 3);
  for (Eigen::Index k = 0; k < q.rows(); ++k) e.row(k) = quat::error(goal, q.row(k).transpose()).transpose();
  return e;
}

// Largest row distance between two error trajectories sampled alike.
double max_deviation(const Vec3Stack& a, const Vec3Stack& b) {
  return (a - b).rowwise().norm().maxCoeff();
}

struct FormulationDeviation {
  double error_formulation, ude;
};

// Fit both formulations on `demo`, roll out to `goal` at the demo's sampling
// and measure the distance from the demo's (scaled) error trajectory.
FormulationDeviation deviations(const Demo& demo, const Gains& gains, const Quat& goal) {
  FormulationDeviation out{};
  const Quat q0 = demo.q.row(0).transpose(), g_demo = demo.q.row(demo.q.rows() - 1).transpose();
  const Vec3Stack e_demo = errors(demo.q, g_demo);
  const Vec3 e0_demo = e_demo.row(0).transpose();
  const Vec3 e0_new = quat::error(goal, q0);
  const Vec3 s = e0_new.cwiseQuotient(e0_demo);  // S_g
  const Vec3Stack e_scaled = e_demo * s.asDiagonal();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, gains, f);
    dmp.fit(demo.t, demo.q);
    OrientationStart start;
    start.goal = goal;
    const double dt = demo.t[1] - demo.t[0];
    const OrientationTrajectory tr = dmp.rollout(dt, demo.t[demo.t.size() - 1], start);
    EXPECT_EQ(tr.q.rows(), demo.q.rows());
    EXPECT_TRUE(tr.q.allFinite() && tr.omega.allFinite() && tr.domega.allFinite());
    const double dev = max_deviation(errors(tr.q, goal), e_scaled);
    (f == Formulation::Error ? out.error_formulation : out.ude) = dev;
  }
  return out;
}

}  // namespace

TEST(OrientationDMP, ErrorFormulationFollowsTheDemoAndUdeDeviates) {
  const Demo demo = kinesthetic_demo();
  const Quat goal = demo.q.row(demo.q.rows() - 1).transpose();
  const FormulationDeviation d = deviations(demo, case1(), goal);
  std::printf("case 1 (alpha_z = 60): max deviation from demo: error formulation %.4f rad, Ude %.4f rad\n",
              d.error_formulation, d.ude);
  EXPECT_LT(d.error_formulation, 0.1);
  EXPECT_GT(d.ude, 3.0 * d.error_formulation);
}

TEST(OrientationDMP, ErrorFormulationFollowsTheScaledDemoToANewGoal) {
  const Demo demo = kinesthetic_demo();
  const FormulationDeviation d = deviations(demo, case1(), kFig6Goal);
  std::printf("fig. 6 goal: max deviation from S_g e_Q,d: error formulation %.4f rad, Ude %.4f rad\n",
              d.error_formulation, d.ude);
  EXPECT_LT(d.error_formulation, 0.15);
  EXPECT_GT(d.ude, 3.0 * d.error_formulation);
}

TEST(OrientationDMP, BothFormulationsReachTheGoal) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, Gains{15.0, 3.75, kDefaultAlphaX}, f);
    dmp.fit(demo.t, demo.q);
    OrientationStart start;
    start.goal = kFig6Goal;
    const OrientationTrajectory tr = dmp.rollout(1e-3, 3.0, start);
    const Quat end = tr.q.row(tr.q.rows() - 1).transpose();
    EXPECT_LT(quat::error(quat::same_hemisphere(kFig6Goal, dmp.model().goal), end).norm(), 1e-2)
        << formulation_name(f);
    EXPECT_LT(tr.omega.row(tr.omega.rows() - 1).norm(), 2e-2) << formulation_name(f);
  }
}

TEST(OrientationDMP, RolloutEqualsRepeatedSteps) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(30, case1(), f);
    dmp.fit(demo.t, demo.q);
    const OrientationTrajectory tr = dmp.rollout(2e-3, 0.5);
    dmp.reset();
    for (Eigen::Index k = 1; k < tr.t.size(); ++k) {
      const OrientationSample& s = dmp.step(2e-3);
      ASSERT_NEAR(s.t, tr.t[k], 1e-12);
      ASSERT_TRUE(test::matrices_near(s.q, Quat(tr.q.row(k).transpose()), 0.0));
      ASSERT_TRUE(test::matrices_near(s.omega, Vec3(tr.omega.row(k).transpose()), 0.0));
    }
  }
}

TEST(OrientationDMP, OmegaAndDomegaAreTheDerivativesOfTheOutput) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, case1(), f);
    dmp.fit(demo.t, demo.q);
    const double dt = 1e-4;
    const OrientationTrajectory tr = dmp.rollout(dt, 1.0);
    for (Eigen::Index k : {Eigen::Index(200), Eigen::Index(3000), Eigen::Index(8000)}) {
      const Quat qm = tr.q.row(k - 1).transpose(), qp = tr.q.row(k + 1).transpose();
      const Vec3 omega_fd = quat::error(qp, qm) / (2 * dt);
      EXPECT_MATRIX_NEAR(omega_fd, Vec3(tr.omega.row(k).transpose()), 5e-3) << formulation_name(f) << " k " << k;
      const Vec3 domega_fd = (tr.omega.row(k + 1) - tr.omega.row(k - 1)).transpose() / (2 * dt);
      EXPECT_MATRIX_NEAR(domega_fd, Vec3(tr.domega.row(k).transpose()), 2e-2 * std::max(1.0, domega_fd.norm()))
          << formulation_name(f) << " k " << k;
    }
  }
}

// While the goal filter (25) turns the goal (switched at 0.3 s, gain 20,
// toward a goal 0.35 rad away), the sample's omega and domega are still the
// derivatives of its own q and omega: Q held by e_Q's follow of the goal,
// and domega with the follow's term, on the fast path and the plain one.
TEST(OrientationDMP, UnderTheGoalFilterOmegaAndDomegaAreTheDerivativesOfTheOutput) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (StepPath path : {StepPath::Fast, StepPath::Plain}) {
      SCOPED_TRACE(std::string(formulation_name(f)) + (path == StepPath::Fast ? ", fast path" : ", plain path"));
      OrientationDMP dmp(60, case1(), f);
      dmp.fit(demo.t, demo.q);
      dmp.set_step_path(path);
      const Quat goal = quat::mul(quat::exp(Vec3(0.1, -0.15, 0.1)), dmp.model().goal);
      const double dt = 1e-4;
      const OrientationTrajectory tr = dmp.rollout(dt, 1.0, OrientationStart{}, OrientationDMP::Switch{0.3, goal, 20.0});
      for (Eigen::Index k : {Eigen::Index(3050), Eigen::Index(3500), Eigen::Index(6000)}) {
        const Quat qm = tr.q.row(k - 1).transpose(), qp = tr.q.row(k + 1).transpose();
        const Vec3 omega_fd = quat::error(qp, qm) / (2 * dt);
        EXPECT_MATRIX_NEAR(omega_fd, Vec3(tr.omega.row(k).transpose()), 1e-4 * std::max(1.0, omega_fd.norm())) << "k " << k;
        const Vec3 domega_fd = (tr.omega.row(k + 1) - tr.omega.row(k - 1)).transpose() / (2 * dt);
        EXPECT_MATRIX_NEAR(domega_fd, Vec3(tr.domega.row(k).transpose()), 1e-4 * std::max(1.0, domega_fd.norm()))
            << "k " << k;
      }
    }
  }
}

TEST(OrientationDMP, TemporalScalingStretchesTheRun) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, case1(), f);
    dmp.fit(demo.t, demo.q);
    const OrientationTrajectory fast = dmp.rollout(1e-4, 1.0);
    OrientationStart slow_start;
    slow_start.tau = 2.0;
    const OrientationTrajectory slow = dmp.rollout(2e-4, 2.0, slow_start);
    ASSERT_EQ(fast.t.size(), slow.t.size());
    EXPECT_MATRIX_NEAR(slow.q, fast.q, 1e-9);
    EXPECT_MATRIX_NEAR(slow.omega, Vec3Stack(0.5 * fast.omega), 1e-8);
    EXPECT_MATRIX_NEAR(slow.domega, Vec3Stack(0.25 * fast.domega), 1e-6);
  }
}

TEST(OrientationDMP, OneAxisDemoIsReproducedWithoutBlowUp) {
  // Rotation about z only: two components of e_Q0 are 0 (the degeneracy).
  const int n = 500;
  Eigen::VectorXd t(n);
  QuatStack q(n, 4);
  for (int k = 0; k < n; ++k) {
    t[k] = k / (n - 1.0);
    const double p = detail::minimum_jerk(t[k]);
    q.row(k) = quat::exp(Vec3(0, 0, 0.5 * 2.0 * p)).transpose();
  }
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, case1(), f);
    dmp.fit(t, q);
    EXPECT_FALSE(dmp.model().scaled[0]);
    EXPECT_FALSE(dmp.model().scaled[1]);
    EXPECT_TRUE(dmp.model().scaled[2]);
    const OrientationTrajectory tr = dmp.rollout(t[1] - t[0], 1.0);
    EXPECT_TRUE(tr.q.allFinite());
    EXPECT_LT(max_deviation(errors(tr.q, dmp.model().goal), errors(q, dmp.model().goal)), 0.05) << formulation_name(f);
    // A goal off the demo's plane: finite, reaches it.
    OrientationStart start;
    start.goal = quat::exp(Vec3(0.2, -0.1, 0.9));
    const OrientationTrajectory moved = dmp.rollout(1e-3, 3.0, start);
    EXPECT_TRUE(moved.q.allFinite() && moved.omega.allFinite());
    EXPECT_LT(quat::error(*start.goal, moved.q.row(moved.q.rows() - 1).transpose()).norm(), 1e-2);
  }
}

TEST(OrientationDMP, RejectsBadDemos) {
  Eigen::VectorXd t(3);
  t << 0, 0.5, 1;
  QuatStack q = QuatStack::Zero(3, 4);
  q.col(0).setOnes();
  OrientationDMP dmp;
  EXPECT_THROW(dmp.reset(), InvalidArgument);  // not trained
  QuatStack bad = q;
  bad(1, 0) = 2.0;
  EXPECT_THROW(dmp.fit(t, bad), InvalidArgument);
  bad = q;
  bad(2, 3) = NAN;
  EXPECT_THROW(dmp.fit(t, bad), InvalidArgument);
  Eigen::VectorXd t_bad = t;
  t_bad[2] = 0.5;
  EXPECT_THROW(dmp.fit(t_bad, q), InvalidArgument);
  EXPECT_THROW(dmp.fit(t.head(2), q.topRows(2)), InvalidArgument);
  EXPECT_THROW(OrientationDMP(0, Gains{}, Formulation::Error), InvalidArgument);
  EXPECT_THROW(OrientationDMP(10, Gains{-1.0, 1.0, 1.0}, Formulation::Error), InvalidArgument);
  dmp.fit(t, q);
  EXPECT_THROW(dmp.step(0.0), InvalidArgument);
  EXPECT_THROW(dmp.step(-1e-3), InvalidArgument);
  OrientationStart start;
  start.tau = 0.0;
  EXPECT_THROW(dmp.reset(start), InvalidArgument);
}

TEST(PositionDMP, ReproducesAndScalesToANewGoal) {
  const Demo demo = kinesthetic_demo();
  PositionDMP dmp(60, case1());
  dmp.fit(demo.t, demo.y);
  const PositionTrajectory tr = dmp.rollout(demo.t[1] - demo.t[0]);
  ASSERT_EQ(tr.y.rows(), demo.y.rows());
  const double dev = (tr.y - demo.y).rowwise().norm().maxCoeff();
  std::printf("position DMP: max deviation from demo %.2e m\n", dev);
  EXPECT_LT(dev, 5e-3);
  // New goal: the trajectory is the demo scaled per dimension by (g - y0) / (g_d - y0_d).
  PositionStart start;
  const Eigen::VectorXd y0 = demo.y.row(0).transpose(), gd = demo.y.row(demo.y.rows() - 1).transpose();
  start.goal = y0 + 2.0 * (gd - y0);
  const PositionTrajectory scaled = dmp.rollout(demo.t[1] - demo.t[0], std::nullopt, start);
  const RowMatrix expected = (demo.y.rowwise() - y0.transpose()) * 2.0;
  const double dev_scaled = ((scaled.y.rowwise() - y0.transpose()) - expected).rowwise().norm().maxCoeff();
  EXPECT_LT(dev_scaled, 1e-2);
}

// A reach in x with a bump in z (z ends where it starts: unscaled). The
// bump is replayed in full for a motion as large as the demo's or larger,
// shrinks with a smaller one, and a goal at the start moves nothing at all.
TEST(PositionDMP, AnUnscaledComponentsExcursionShrinksWithASmallerMotionAndVanishesAtTheStart) {
  const int n = 1001;
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  RowMatrix y(n, 3);
  for (int k = 0; k < n; ++k) {
    const double p = detail::minimum_jerk(t[k]);
    y.row(k) << 0.3 * p, 0.1, 0.08 * std::sin(kPi * p);
  }
  PositionDMP dmp(60, case1());
  dmp.fit(t, y);
  ASSERT_TRUE(dmp.model().scaled[0] && !dmp.model().scaled[2]);
  const Eigen::VectorXd y0 = y.row(0).transpose();
  const auto bump = [&](double reach) {
    PositionStart start;
    start.goal = Eigen::Vector3d(reach, 0.1, 0.0);
    const PositionTrajectory tr = dmp.rollout(1e-3, 1.5, start);
    return std::make_pair(tr.y.col(2).cwiseAbs().maxCoeff(), (tr.y.rowwise() - y0.transpose()).cwiseAbs().maxCoeff());
  };
  const double full = bump(0.3).first;
  EXPECT_NEAR(full, 0.08, 2e-3);
  EXPECT_NEAR(bump(0.6).first, full, 1e-9);  // larger than the demo: the demo's bump
  EXPECT_NEAR(bump(0.15).first, 0.5 * full, 1e-3);
  EXPECT_NEAR(bump(-0.15).first, 0.5 * full, 1e-3);
  EXPECT_EQ(bump(0.0).second, 0.0);  // a goal at the start: no motion
}

TEST(CartesianDMP, SharesOnePhaseAndMatchesTheSeparateDMPs) {
  const Demo demo = kinesthetic_demo();
  CartesianDMP cart(40, case1(), Formulation::Error);
  cart.fit(demo.t, demo.y, demo.q);
  const CartesianTrajectory tr = cart.rollout(1e-3);
  PositionDMP pos(40, case1());
  pos.fit(demo.t, demo.y);
  OrientationDMP ori(40, case1(), Formulation::Error);
  ori.fit(demo.t, demo.q);
  EXPECT_MATRIX_NEAR(tr.y, pos.rollout(1e-3).y, 1e-12);
  EXPECT_MATRIX_NEAR(tr.q, ori.rollout(1e-3).q, 1e-12);
}

TEST(OrientationDMP, StartingWithTheDemoVelocityRemovesTheStartTransient) {
  // A demo recorded from 30% into its motion: from rest the DMP lags at the
  // start; with the demo's own initial velocity it follows from the start.
  // (Without recording noise: the one-sided estimate of the first sample's
  // velocity from a noisy recording is itself noisy.)
  DemoSpec spec;
  spec.start_progress = 0.3;
  spec.noise = 0.0;
  const Demo demo = kinesthetic_demo(spec);
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    CartesianDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.y, demo.q, test::ude_unchecked());  // from rest Ude leaves this moving start by 0.64 rad
    CartesianStart moving;
    moving.demo_velocity = true;
    const CartesianTrajectory rest = dmp.rollout(1e-3), demo_start = dmp.rollout(1e-3, std::nullopt, moving);
    EXPECT_MATRIX_NEAR(demo_start.omega.row(0).transpose(), dmp.model().orientation.omega0, 1e-9);
    EXPECT_MATRIX_NEAR(demo_start.yd.row(0).transpose(), dmp.model().position.yd0, 1e-12);
    double from_rest = 0.0, from_demo = 0.0;
    for (Eigen::Index k = 0; k < 150; ++k) {  // the first 0.15 s, where a start at rest lags
      from_rest = std::max(from_rest, quat::error(demo.q.row(k).transpose(), rest.q.row(k).transpose()).norm());
      from_demo = std::max(from_demo, quat::error(demo.q.row(k).transpose(), demo_start.q.row(k).transpose()).norm());
    }
    std::printf("%s: first 0.15 s, max deviation from rest %.4f rad, from the demo's velocity %.4f rad\n",
                formulation_name(f), from_rest, from_demo);
    EXPECT_LT(from_demo, 0.8 * from_rest);
    // Twice as slow: half the initial velocity.
    moving.tau = 2.0;
    dmp.reset(moving);
    EXPECT_MATRIX_NEAR(dmp.sample().omega, 0.5 * dmp.model().orientation.omega0, 1e-9);
    EXPECT_MATRIX_NEAR(dmp.sample().yd, 0.5 * dmp.model().position.yd0, 1e-12);
    CartesianStart both = moving;
    both.omega0 = Vec3::Zero();
    EXPECT_THROW(dmp.reset(both), InvalidArgument);
  }
}
