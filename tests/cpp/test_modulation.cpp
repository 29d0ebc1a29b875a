// DMP properties of the paper's section 3.2 and 4.2 through the C++ API:
// spatial scaling per component, goal filter, phase stopping, tau adaptation,
// coupling terms, the linear-part gate, and the simulated robot (29).
#include <gtest/gtest.h>

#include <cstdio>

#include "helpers.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/position_dmp.hpp"
#include "qdmp/paper/sim.hpp"

using namespace qdmp;
using qdmp::test::kFig6Goal;
using qdmp::test::max_step;

namespace {

struct SimRun {
  Eigen::VectorXd t, x, tau;
  QuatStack q_dmp, q_robot;
  Vec3Stack w_dmp, w_robot;
};

SimRun simulate_for(OrientationDMP& dmp, double duration, const TrapezoidalDisturbance& dist) {
  const double dt = 1e-3;
  const Eigen::Index n = rollout_samples(dt, duration);
  SimRun r{Eigen::VectorXd(n), Eigen::VectorXd(n), Eigen::VectorXd(n), QuatStack(n, 4), QuatStack(n, 4),
           Vec3Stack(n, 3), Vec3Stack(n, 3)};
  simulate(dmp, SimulatedRobot{}, dist, dt, r.t, r.q_dmp, r.q_robot, r.w_dmp, r.w_robot, r.x, r.tau);
  return r;
}

// A DMP fitted to the embedded demo, reset, with the stop of (26) or (27)
// at `gain` (Stop::None: unmodulated).
OrientationDMP stopping_dmp(Formulation f, Stop stop, double gain, Integrator integrator = Integrator::RungeKutta4) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, f);
  dmp.fit(demo.t, demo.q);
  dmp.set_integrator(integrator);
  Modulation m;
  m.stop = stop;
  m.stop_gain = gain;
  dmp.set_modulation(m);
  dmp.reset();
  return dmp;
}

}  // namespace

TEST(Modulation, Fig6GoalScalesEachErrorComponent) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, Formulation::Error);
  dmp.fit(demo.t, demo.q);
  const OrientationTrajectory base = dmp.rollout(1e-3);
  OrientationStart start;
  start.goal = kFig6Goal;
  const OrientationTrajectory moved = dmp.rollout(1e-3, std::nullopt, start);
  // Least-squares ratio of each error component, new goal over original.
  Vec3 ratio;
  for (int c = 0; c < 3; ++c) {
    Eigen::VectorXd a(base.q.rows()), b(base.q.rows());
    for (Eigen::Index k = 0; k < a.size(); ++k) {
      a[k] = quat::error(dmp.model().goal, base.q.row(k).transpose())[c];
      b[k] = quat::error(kFig6Goal, moved.q.row(k).transpose())[c];
    }
    ratio[c] = a.dot(b) / a.dot(a);
  }
  // The error formulation is linear per component, so the scaled run is
  // exactly S_g times the original: S_g = diag(e'_Q0) diag(e_Q0)^-1.
  const Vec3 s_g = quat::error(kFig6Goal, dmp.model().q0).cwiseQuotient(quat::error(dmp.model().goal, dmp.model().q0));
  std::printf("fig. 6 per-component scale measured: [%.4f, %.4f, %.4f], S_g [%.4f, %.4f, %.4f]\n", ratio[0], ratio[1],
              ratio[2], s_g[0], s_g[1], s_g[2]);
  EXPECT_MATRIX_NEAR(ratio, s_g, 1e-6);
  // The paper rounds S_g to diag(1.8, 0.5, 0.4); the embedded demo's ends are
  // the paper's Q0 and Qg up to the filtered recording noise.
  EXPECT_MATRIX_NEAR(ratio, Vec3(1.8, 0.5, 0.4), 0.05);
}

TEST(Modulation, FilteredGoalSwitchReachesTheGoalWithContinuousOmega) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q);
    const Quat new_goal = quat::mul(quat::exp(Vec3(0.2, -0.3, 0.1)), dmp.model().goal);
    const OrientationTrajectory filtered = dmp.rollout(1e-3, 3.0, OrientationStart{}, GoalSwitch<Quat>{0.4, new_goal, 20.0});
    const OrientationTrajectory instant = dmp.rollout(1e-3, 3.0, OrientationStart{}, GoalSwitch<Quat>{0.4, new_goal, 0.0});
    const Quat end = filtered.q.row(filtered.q.rows() - 1).transpose();
    EXPECT_LT(quat::error(new_goal, end).norm(), 1e-3) << formulation_name(f);
    const double jump_filtered = max_step(filtered.omega), jump_instant = max_step(instant.omega);
    std::printf("%s: largest omega change per 1 ms step: filtered %.4f, instant %.4f rad/s\n", formulation_name(f),
                jump_filtered, jump_instant);
    EXPECT_LT(jump_filtered, 0.5 * jump_instant) << formulation_name(f);
  }
}

TEST(Modulation, TauAdaptationWaitsUnderDisturbanceThenCompletes) {
  OrientationDMP dmp = stopping_dmp(Formulation::Error, Stop::Tau, 100.0);
  const SimRun r = simulate_for(dmp, 8.0, TrapezoidalDisturbance{});
  const double tau_max = r.tau.maxCoeff();
  std::printf("tau adaptation: tau_max = %.2f\n", tau_max);
  EXPECT_GT(tau_max, 10.0);
  // While tau is large the phase barely moves.
  Eigen::Index k_max;
  r.tau.maxCoeff(&k_max);
  const double nominal_drop = r.x[k_max - 50] * (1.0 - std::exp(-kDefaultAlphaX * 0.1 / dmp.model().tau));
  EXPECT_LT(std::abs(r.x[k_max + 50] - r.x[k_max - 50]), 0.1 * nominal_drop);
  const Quat goal = dmp.model().goal;
  EXPECT_LT(quat::error(goal, r.q_dmp.row(r.q_dmp.rows() - 1).transpose()).norm(), 1e-3);
  EXPECT_LT(quat::error(goal, r.q_robot.row(r.q_robot.rows() - 1).transpose()).norm(), 1e-3);
}

TEST(Modulation, PhaseStoppingSlowsOnlyThePhase) {
  // With either scheme: semi-implicit Euler's step starts from the phase's
  // rate at the last sample, which Runge-Kutta's does not read.
  for (Formulation f : {Formulation::Error, Formulation::Ude})
    for (Integrator integrator : {Integrator::RungeKutta4, Integrator::SemiImplicitEuler}) {
      SCOPED_TRACE(std::string(formulation_name(f)) + (integrator == Integrator::RungeKutta4 ? ", rk4" : ", euler"));
      OrientationDMP free_dmp = stopping_dmp(f, Stop::None, 0.0, integrator);
      OrientationDMP dmp = stopping_dmp(f, Stop::Phase, 100.0, integrator);
      const SimRun free_run = simulate_for(free_dmp, 1.0, TrapezoidalDisturbance{});
      const SimRun stopped = simulate_for(dmp, 1.0, TrapezoidalDisturbance{});
      EXPECT_GT(stopped.x[900], 5.0 * free_run.x[900]);
      EXPECT_DOUBLE_EQ(stopped.tau.maxCoeff(), dmp.model().tau);
    }
}

TEST(Modulation, TheStagesDistanceIsTheRobotsTurnFromTheDmp) {
  // Within a step whose goal holds still the error formulation takes the
  // distance of (26), (27) from the step's Q_robot conj(Qg): it is
  // |2 log(Q_robot conj(Q))| at every state, also after a goal switched at
  // once and after the goal filter has brought the goal to its target.
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    SCOPED_TRACE(formulation_name(f));
    OrientationDMP dmp = stopping_dmp(f, Stop::Tau, 20.0);
    const Modulation m = dmp.modulation();
    const Quat goal = quat::mul(quat::exp(Vec3(0.0, 0.15, 0.0)), dmp.model().goal);
    double worst = 0.0;
    for (int k = 1; k <= 1500; ++k) {
      if (k == 300) dmp.set_goal(goal);
      if (k == 600) dmp.set_goal(dmp.model().goal, 200.0);  // its filter ends within the run
      const Quat q_robot = quat::mul(quat::exp(Vec3(0.1 * std::sin(0.01 * k), 0.05, -0.02)), dmp.sample().q);
      OrientationInput in;
      in.q_robot = &q_robot;
      dmp.step(1e-3, in);
      const double expected = robot_distance2(q_robot, dmp.system().orientation(dmp.state()));
      const double taken = dmp.system().distance2(dmp.state(), in, m);
      worst = std::max(worst, std::abs(taken - expected) / expected);
    }
    EXPECT_FALSE(dmp.system().goal_moves());
    EXPECT_LT(worst, 1e-13);
  }
}

TEST(Modulation, SpatialCouplingPullsTheDmpTowardTheRobot) {
  // A robot blocked at the start: the spatially coupled DMP stays near it.
  // (In the model (29) the robot's gap to the DMP is set by u / K alone, so
  // the blocked robot is the case that shows what the coupling does.)
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q);
    const Quat blocked = dmp.model().q0;
    auto gap_after = [&](double gain) {
      Modulation m;
      if (gain > 0) {
        m.coupling = Coupling::Spatial;
        m.coupling_gain = gain;
      }
      dmp.set_modulation(m);
      dmp.reset();
      OrientationInput in;
      in.q_robot = &blocked;
      for (int k = 0; k < 300; ++k) dmp.step(1e-3, in);
      return quat::error(blocked, dmp.sample().q).norm();
    };
    const double free_gap = gap_after(0.0), coupled_gap = gap_after(20.0), strong_gap = gap_after(100.0);
    std::printf("%s: DMP distance from a blocked robot after 0.3 s: free %.3f, gain 20 %.3f, gain 100 %.3f rad\n",
                formulation_name(f), free_gap, coupled_gap, strong_gap);
    EXPECT_LT(coupled_gap, 0.9 * free_gap);
    EXPECT_LT(strong_gap, 0.7 * coupled_gap);
  }
}

TEST(Modulation, PrintedCouplingSignPushesTheErrorAway) {
  // Erratum of (28): with e_C = +a 2 log(Q_robot conj(Q_dmp)) the DMP's error
  // moves away from the robot's; qdmp's e_C = a (e_robot - e_dmp) moves toward it.
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, Formulation::Error);
  dmp.fit(demo.t, demo.q);
  const Quat goal = dmp.model().goal;
  const Quat robot = quat::mul(quat::exp(Vec3(0.05, 0.0, 0.0)), dmp.model().q0);  // a robot a bit off
  auto gap_after = [&](bool printed) {
    dmp.reset();
    for (int k = 0; k < 20; ++k) {
      const Quat q = dmp.sample().q;
      const Vec3 e_c = printed ? Vec3(2.0 * quat::error(robot, q))
                               : Vec3(2.0 * (quat::error(goal, robot) - quat::error(goal, q)));
      OrientationInput in;
      in.e_c = &e_c;
      dmp.step(1e-3, in);
    }
    return (quat::error(goal, robot) - quat::error(goal, dmp.sample().q)).norm();
  };
  dmp.reset();
  for (int k = 0; k < 20; ++k) dmp.step(1e-3);
  const double no_coupling = (quat::error(goal, robot) - quat::error(goal, dmp.sample().q)).norm();
  EXPECT_LT(gap_after(false), no_coupling);
  EXPECT_GT(gap_after(true), no_coupling);
}

TEST(Modulation, CouplingSlotsEnterTheTransformationSystem) {
  // Semi-implicit Euler: a step uses the derivatives of the previous
  // evaluation, so the effect of each term after two steps is exact.
  // Runge-Kutta: the terms act from the first stage; after two steps e_c has
  // moved e_Q by 2 dt e_c / tau and z_c by (2 dt)^2 / 2 z_c / tau^2, less the
  // little the damping takes back.
  const Demo demo = kinesthetic_demo();
  for (Integrator integrator : {Integrator::SemiImplicitEuler, Integrator::RungeKutta4}) {
    const bool euler = integrator == Integrator::SemiImplicitEuler;
    OrientationDMP dmp(60, Gains{}, Formulation::Error), plain(60, Gains{}, Formulation::Error);
    for (OrientationDMP* d : {&dmp, &plain}) {
      d->fit(demo.t, demo.q);
      d->set_integrator(integrator);
    }
    const Vec3 e_c(0.3, 0.0, 0.0);
    const Vec3 e_before = dmp.system().error(dmp.state());
    OrientationInput in;
    in.e_c = &e_c;
    dmp.step(1e-3, in);
    dmp.step(1e-3, in);
    plain.step(1e-3);
    plain.step(1e-3);
    const double moved = (dmp.system().error(dmp.state()) - plain.system().error(plain.state())).x();
    if (euler) EXPECT_NEAR(moved, 1e-3 * 0.3, 1e-9);
    else EXPECT_NEAR(moved, 2e-3 * 0.3, 2e-3 * 0.3 * 0.15);
    EXPECT_MATRIX_NEAR(e_before, quat::error(dmp.model().goal, dmp.model().q0), 1e-12);
    for (double zy : {5.0, 0.0, -5.0}) {
      const Vec3 z_c(0.0, zy, 0.0);
      dmp.reset();
      OrientationInput zin;
      zin.z_c = &z_c;
      dmp.step(1e-3, zin);
      dmp.step(1e-3, zin);
      const double dy = dmp.system().error(dmp.state()).y() - plain.system().error(plain.state()).y();
      if (euler) EXPECT_NEAR(dy, 1e-6 * zy, 1e-9) << "z_c.y = " << zy;
      else EXPECT_NEAR(dy, 2e-6 * zy, 0.15 * 2e-6 * std::abs(zy) + 1e-15) << "z_c.y = " << zy;
    }
  }
}

TEST(Modulation, PhaseGateRemovesTheInitialAccelerationSpike) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP plain(60, Gains{}, f, LinearGate::None), gated(60, Gains{}, f, LinearGate::Phase);
    plain.fit(demo.t, demo.q);
    gated.fit(demo.t, demo.q, test::ude_unchecked());  // gated, Ude leaves this demo by 0.9 rad
    const OrientationTrajectory a = plain.rollout(1e-3), b = gated.rollout(1e-3);
    const double spike_plain = a.domega.topRows(30).rowwise().norm().maxCoeff();
    const double spike_gated = b.domega.topRows(30).rowwise().norm().maxCoeff();
    std::printf("%s: initial |domega| max, plain %.1f, gated %.1f rad/s^2\n", formulation_name(f), spike_plain,
                spike_gated);
    EXPECT_LT(spike_gated, 0.5 * spike_plain);
    // Both still end at the goal.
    EXPECT_LT(quat::error(gated.model().goal, b.q.row(b.q.rows() - 1).transpose()).norm(), 0.05);
  }
}

TEST(Modulation, PositionGoalFilterAndTauAdaptation) {
  const Demo demo = kinesthetic_demo();
  PositionDMP dmp(60);
  dmp.fit(demo.t, demo.y);
  const Eigen::VectorXd goal = Eigen::Vector3d(0.6, 0.3, 0.5);
  const PositionTrajectory tr = dmp.rollout(1e-3, 3.0, PositionStart{}, GoalSwitch<Eigen::VectorXd>{0.5, goal, 10.0});
  EXPECT_LT((tr.y.row(tr.y.rows() - 1).transpose() - goal).norm(), 1e-3);
  Modulation m;
  m.stop = Stop::Tau;
  m.stop_gain = 1000.0;
  dmp.set_modulation(m);
  dmp.reset();
  const Eigen::VectorXd held = dmp.model().y0;  // a robot stuck at the start
  PositionInput in;
  in.y_robot = &held;
  for (int k = 0; k < 500; ++k) dmp.step(1e-3, in);
  EXPECT_GT(dmp.sample().tau, 2.0);
  EXPECT_GT(dmp.phase(), 0.3);
}

TEST(Modulation, AnInstantGoalSwitchKeepsOmegaContinuous) {
  // Only the acceleration may jump: the change of omega across the switch
  // falls with dt (about tenfold for a tenfold smaller dt), in both formulations.
  const Demo demo = kinesthetic_demo();
  const Quat goal = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    double jump[2];
    for (int i = 0; i < 2; ++i) {
      const double dt = i == 0 ? 1e-3 : 1e-4;
      OrientationDMP dmp(60, Gains{}, f);
      dmp.fit(demo.t, demo.q);
      // The switch acts at t = 0.4, right after sample k.
      const Eigen::Index k = std::lround(0.4 / dt);
      const OrientationTrajectory tr = dmp.rollout(dt, 0.5, OrientationStart{}, GoalSwitch<Quat>{0.4, goal, 0.0});
      jump[i] = (tr.omega.row(k + 1) - tr.omega.row(k)).norm();
    }
    std::printf("%s: omega change across the switch %.3g (dt 1 ms), %.3g (dt 0.1 ms) rad/s\n", formulation_name(f),
                jump[0], jump[1]);
    EXPECT_GT(jump[0] / jump[1], 5.0) << formulation_name(f);
  }
}
