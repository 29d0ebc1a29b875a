// The integrators: Runge-Kutta (order 4, the default) meets the accuracy
// targets at dt = 1 ms against the dt -> 0 solution, and its error falls with
// dt as its order says; semi-implicit Euler is order 1. Measured on the
// embedded demo, to its own goal and to the paper's fig. 6 goal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "helpers.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"

using namespace qdmp;
using qdmp::test::kFig6Goal;

namespace {

// Largest orientation (rad) and position (m) gap of a rollout at dt from the
// one at dt_fine, compared at the common sample times.
struct Gap {
  double rad = 0.0, m = 0.0;
};

// The gap of `coarse` (step dt) from `fine` (step dt_fine) at their common sample times.
Gap gap_between(const CartesianTrajectory& coarse, const CartesianTrajectory& fine, double dt, double dt_fine) {
  const Eigen::Index every = std::lround(dt / dt_fine);
  Gap g;
  for (Eigen::Index k = 0; k < coarse.t.size(); ++k) {
    const Eigen::Index j = k * every;
    g.rad = std::max(g.rad, quat::error(fine.q.row(j).transpose(), coarse.q.row(k).transpose()).norm());
    g.m = std::max(g.m, (fine.y.row(j) - coarse.y.row(k)).norm());
  }
  return g;
}

CartesianDMP fitted(Formulation f) {
  const Demo demo = kinesthetic_demo();
  CartesianDMP dmp(60, Gains{}, f);
  dmp.fit(demo.t, demo.y, demo.q);
  return dmp;
}

Gap gap(Integrator integrator, Formulation f, double dt, const std::optional<Quat>& goal, double dt_fine = 1e-5) {
  CartesianDMP dmp = fitted(f);
  CartesianStart start;
  start.q_goal = goal;
  dmp.set_integrator(integrator);
  return gap_between(dmp.rollout(dt, 1.0, start), dmp.rollout(dt_fine, 1.0, start), dt, dt_fine);
}

// A run of step(dt, in) over 1.2 s that calls set_goal(goal, filter_gain) at
// switch_time (if given), a sample time of every grid, so that runs at
// different dt switch at the same time.
CartesianTrajectory run_online(CartesianDMP& dmp, double dt, const CartesianInput& in,
                               std::optional<double> switch_time = std::nullopt, const CartesianGoal& goal = {},
                               double filter_gain = 0.0) {
  dmp.reset();
  const Eigen::Index n = rollout_samples(dt, 1.2), at = switch_time ? std::lround(*switch_time / dt) : -1;
  CartesianTrajectory out(n, dmp.system());
  for (Eigen::Index k = 0; k < n; ++k) {
    if (k > 0) dmp.step(dt, in);
    out.store(k, dmp.sample());
    if (k == at) dmp.set_goal(goal, filter_gain);
  }
  return out;
}

// Runs of step() at dt against one at 1e-5, with a modulation and a robot
// held at a pose 0.05 m and 0.1 rad off the demo's start (given one), and a
// goal filtered (gain 20) to q_goal (the fig. 6 goal unless given) and to the
// position goal + 0.1 m from switch_time on (given one).
struct OnlineRuns {
  static constexpr double kFine = 1e-5;
  CartesianDMP dmp;
  Eigen::VectorXd y_robot;
  Quat q_robot;
  CartesianInput in;
  std::optional<double> switch_time;
  CartesianGoal goal;
  CartesianTrajectory fine;

  OnlineRuns(Integrator integrator, Formulation f, std::optional<double> switch_time_,
             std::optional<Modulation> modulation = std::nullopt, const Quat& q_goal = kFig6Goal)
      : dmp(fitted(f)), switch_time(switch_time_) {
    dmp.set_integrator(integrator);
    goal = CartesianGoal{Eigen::VectorXd(dmp.model().position.goal.array() + 0.1), q_goal};
    y_robot = dmp.model().position.y0.array() + 0.05 / std::sqrt(3.0);
    q_robot = quat::mul(quat::exp(Vec3(0.05, 0.0, 0.0)), dmp.model().orientation.q0);  // 0.1 rad
    if (modulation) {
      dmp.set_modulation(*modulation);
      in.position.y_robot = &y_robot;
      in.orientation.q_robot = &q_robot;
    }
    fine = run(kFine);
  }
  CartesianTrajectory run(double dt) { return run_online(dmp, dt, in, switch_time, goal, 20.0); }
  Gap gap(double dt) { return gap_between(run(dt), fine, dt, kFine); }
};

Modulation stopping(Stop stop, double gain) {
  Modulation m;
  m.stop = stop;
  m.stop_gain = gain;
  return m;
}

// A goal 0.3 rad off the trained one and the position goal 0.1 m off.
CartesianGoal goal_near_the_trained(const CartesianDMP& dmp) {
  return CartesianGoal{Eigen::VectorXd(dmp.model().position.goal.array() + 0.1),
                       quat::mul(quat::exp(Vec3(0.0, 0.15, 0.0)), dmp.model().orientation.goal)};
}

// The targets at 1 ms and order 4 (halving dt from 1.5 ms divides the gap
// by more than 10; 16 in theory), printed with `label`.
void expect_order_four(Formulation f, const std::string& label, const Gap& at_1ms, const Gap& rk_4, const Gap& rk_2) {
  std::printf("%s, %s: rk4 at 1 ms %.2e rad, %.2e m; 1.5 -> 0.75 ms: %.2e -> %.2e rad (ratio %.1f), "
              "%.2e -> %.2e m (ratio %.1f)\n",
              formulation_name(f), label.c_str(), at_1ms.rad, at_1ms.m, rk_4.rad, rk_2.rad, rk_4.rad / rk_2.rad,
              rk_4.m, rk_2.m, rk_4.m / rk_2.m);
  EXPECT_LE(at_1ms.rad, f == Formulation::Error ? 1e-5 : 1e-4) << label;
  EXPECT_LE(at_1ms.m, 1e-6) << label;
  EXPECT_GT(rk_4.rad / rk_2.rad, 10.0) << label;
  EXPECT_GT(rk_4.m / rk_2.m, 10.0) << label;
}

}  // namespace

TEST(Integrator, RungeKuttaMeetsTheTargetsAtOneMillisecond) {
  for (const std::optional<Quat>& goal : {std::optional<Quat>{}, std::optional<Quat>{kFig6Goal}}) {
    const Gap error = gap(Integrator::RungeKutta4, Formulation::Error, 1e-3, goal);
    const Gap ude = gap(Integrator::RungeKutta4, Formulation::Ude, 1e-3, goal);
    const Gap euler = gap(Integrator::SemiImplicitEuler, Formulation::Ude, 1e-3, goal);
    std::printf("%s goal: rk4 error formulation %.2e rad, Ude %.2e rad, position %.2e m; Euler (Ude) %.2e rad\n",
                goal ? "fig. 6" : "trained", error.rad, ude.rad, error.m, euler.rad);
    EXPECT_LE(error.rad, 1e-5);
    EXPECT_LE(ude.rad, 1e-4);
    EXPECT_LE(error.m, 1e-6);
    EXPECT_LE(ude.m, 1e-6);
  }
}

TEST(Integrator, ErrorsFallWithDtAsTheOrderSays) {
  // Halving dt divides the error by about 2^order. (Both steps stay below
  // the substep threshold, dt alpha_z / tau <= 0.1, so dt is the true step.)
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    const double rk_2 = gap(Integrator::RungeKutta4, f, 8e-4, std::nullopt).rad;
    const double rk_4 = gap(Integrator::RungeKutta4, f, 1.6e-3, std::nullopt).rad;
    const double eu_2 = gap(Integrator::SemiImplicitEuler, f, 8e-4, std::nullopt).rad;
    const double eu_4 = gap(Integrator::SemiImplicitEuler, f, 1.6e-3, std::nullopt).rad;
    std::printf("%s: rk4 %.2e -> %.2e (ratio %.1f), Euler %.2e -> %.2e (ratio %.1f)\n", formulation_name(f), rk_4,
                rk_2, rk_4 / rk_2, eu_4, eu_2, eu_4 / eu_2);
    EXPECT_GT(rk_4 / rk_2, 10.0);  // order 4: 16
    EXPECT_GT(eu_4 / eu_2, 1.6);   // order 1: 2
    EXPECT_LT(eu_4 / eu_2, 2.6);
  }
}

TEST(Integrator, UnitNormByConstruction) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, Formulation::Ude);
  dmp.fit(demo.t, demo.q);
  const OrientationTrajectory tr = dmp.rollout(1e-2, 3.0);
  for (Eigen::Index k = 0; k < tr.q.rows(); ++k) EXPECT_NEAR(tr.q.row(k).norm(), 1.0, 1e-14);
}

TEST(Integrator, AGoalFilterKeepsTheOrderAndTheTargets) {
  // The goal filter moves the goal within each step (its closed form at the
  // stages' times), so the rollout stays of order 4 while it does, from the
  // start and from a switch in mid-run.
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (double switch_time : {0.0, 0.3}) {
      OnlineRuns runs(Integrator::RungeKutta4, f, switch_time);
      expect_order_four(f, "filtered from t = " + std::to_string(switch_time), runs.gap(1e-3), runs.gap(1.5e-3),
                        runs.gap(7.5e-4));
    }
  }
}

// (25) turns the goal about a fixed axis: Qg(t) = exp((1 - e^(-alpha_g t))
// d / 2) Qg(0), d = 2 log(Qg_new conj(Qg(0))). The filtered goal is this
// closed form at every step, to rounding, under either scheme and at any
// dt (one of 10 ms is split into substeps), and then is the new goal exactly.
TEST(Integrator, TheGoalFilterTurnsTheGoalAsItsClosedForm) {
  const Demo demo = kinesthetic_demo();
  const double gain = 20.0;
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (Integrator integrator : {Integrator::RungeKutta4, Integrator::SemiImplicitEuler}) {
      for (double dt : {1e-3, 1e-2}) {
        SCOPED_TRACE(std::string(formulation_name(f)) + ", " + integrator_name(integrator) + ", dt " +
                     std::to_string(dt));
        OrientationDMP dmp(60, Gains{}, f);
        dmp.fit(demo.t, demo.q);
        dmp.set_integrator(integrator);
        for (int k = 0; k < 300; ++k) dmp.step(1e-3);
        const Quat start = dmp.goal();
        const Quat target = quat::mul(quat::exp(Vec3(0.05, 0.15, -0.1)), start);
        const Vec3 turn = quat::error(target, start);
        dmp.set_goal(target, gain);
        const int steps = static_cast<int>(std::lround(3.0 / dt));
        double worst = 0.0;
        for (int k = 1; k <= steps; ++k) {
          dmp.step(dt);
          const Quat expected = quat::mul(quat::exp((0.5 * (1.0 - std::exp(-gain * k * dt))) * turn), start);
          worst = std::max(worst, quat::rotation_angle(dmp.goal(), expected));
        }
        EXPECT_LE(worst, 3e-12);  // the rounding of 3000 steps
        EXPECT_MATRIX_NEAR(dmp.goal(), target, 0.0);
      }
    }
  }
}

TEST(Integrator, EulerWithAGoalFilterStaysFirstOrder) {
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OnlineRuns runs(Integrator::SemiImplicitEuler, f, 0.3);
    const double eu_4 = runs.gap(1.5e-3).rad, eu_2 = runs.gap(7.5e-4).rad;
    std::printf("%s, filtered, Euler: %.2e -> %.2e rad (ratio %.1f)\n", formulation_name(f), eu_4, eu_2, eu_4 / eu_2);
    EXPECT_GT(eu_4 / eu_2, 1.6);
    EXPECT_LT(eu_4 / eu_2, 2.6);
  }
}

TEST(Integrator, PhaseStoppingAndTauAdaptationKeepTheOrder) {
  // With a robot held off the DMP, the phase and tau of each stage come from
  // the distance at that stage's state, and the phase is integrated with the
  // system: the run stays of order 4, also with spatial coupling and with a
  // goal filter (whose motion re-expresses the coupling term). (The goal
  // is 0.3 rad off the trained one: on the way to the fig. 6 goal, phase
  // stopping holds Ude's DMP about pi from the robot, where the distance
  // |2 log(Q_robot conj(Q))| has its kink and no scheme keeps its order.)
  const Quat near_goal = *goal_near_the_trained(fitted(Formulation::Error)).q;
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (int mode = 0; mode < 3; ++mode) {
      // Phase stopping, tau adaptation, and phase stopping with spatial coupling (gain 5).
      const Stop stop = mode == 1 ? Stop::Tau : Stop::Phase;
      Modulation modulation = stopping(stop, 20.0);
      if (mode == 2) {
        modulation.coupling = Coupling::Spatial;
        modulation.coupling_gain = 5.0;
      }
      for (std::optional<double> switch_time : {std::optional<double>{}, std::optional<double>{0.3}}) {
        OnlineRuns runs(Integrator::RungeKutta4, f, switch_time, modulation, near_goal);
        // The modulation acts: at the end of the run the phase lags the
        // unmodulated run's (and, under tau adaptation, tau has grown).
        run_online(runs.dmp, 1e-3, CartesianInput{});
        const double free_phase = runs.dmp.phase();
        runs.run(1e-3);
        std::printf("phase %.4f against %.4f unmodulated, tau %.3f of %.3f\n", runs.dmp.phase(), free_phase,
                    runs.dmp.sample().tau, runs.dmp.tau());
        EXPECT_GT(runs.dmp.phase(), 1.5 * free_phase);
        if (stop == Stop::Tau) {
          EXPECT_GT(runs.dmp.sample().tau, 1.5 * runs.dmp.tau());
        }
        expect_order_four(f,
                          std::string("stop ") + (stop == Stop::Phase ? "phase" : "tau") +
                              (mode == 2 ? " +spatial coupling" : "") + (switch_time ? ", filtered goal" : ""),
                          runs.gap(1e-3), runs.gap(1.5e-3), runs.gap(7.5e-4));
      }
    }
  }
}

TEST(Integrator, ARolloutsGoalSwitchActsAtItsTimeWhateverDt) {
  // The step across the switch is split at its time, so the rollout keeps
  // order 4 whether or not the time is a sample time of the grid, with an
  // instant and with a filtered switch.
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    CartesianDMP dmp = fitted(f);
    const CartesianGoal goal = goal_near_the_trained(dmp);
    for (double gain : {0.0, 20.0}) {
      for (double time : {0.4, 0.40037}) {
        const CartesianDMP::Switch at{time, goal, gain};
        const auto run = [&](double dt) { return dmp.rollout(dt, 1.2, CartesianStart{}, at); };
        const CartesianTrajectory fine = run(1e-5);
        const auto gap_at = [&](double dt) { return gap_between(run(dt), fine, dt, 1e-5); };
        expect_order_four(f, "switch at " + std::to_string(time) + ", gain " + std::to_string(gain), gap_at(1e-3),
                          gap_at(1.5e-3), gap_at(7.5e-4));
      }
    }
  }
}

// From the start toward the fig. 6 goal, |e_Q| = 5.3 rad, near the shell
// 2 pi where Ude's principal log is steepest: the run keeps order 4.
TEST(Integrator, UdesRunFromFarFromItsGoalKeepsTheOrder) {
  const CartesianDMP dmp = fitted(Formulation::Ude);
  const OrientationModel& model = dmp.model().orientation;
  ASSERT_GT(quat::error(quat::same_hemisphere(kFig6Goal, model.goal), model.q0).norm(), 1.5 * kPi);
  const double rk_4 = gap(Integrator::RungeKutta4, Formulation::Ude, 1.6e-3, kFig6Goal).rad;
  const double rk_2 = gap(Integrator::RungeKutta4, Formulation::Ude, 8e-4, kFig6Goal).rad;
  std::printf("ude, fig. 6 goal: rk4 %.2e -> %.2e (ratio %.1f)\n", rk_4, rk_2, rk_4 / rk_2);
  EXPECT_GT(rk_4 / rk_2, 10.0);
}
