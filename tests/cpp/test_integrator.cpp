// The integrators: Runge-Kutta (order 4, the default) meets the accuracy
// targets at dt = 1 ms against the dt -> 0 solution, and its error falls with
// dt as its order says; semi-implicit Euler is order 1. Measured on the
// embedded demo, to its own goal and to the paper's fig. 6 goal.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "helpers.hpp"
#include "qdmp/cartesian_dmp.hpp"
#include "qdmp/kinesthetic_demo.hpp"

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

// A run of step() over 1.2 s that calls set_goal(goal, filter_gain) at
// switch_time, a sample time of every grid, so that runs at different dt
// switch at the same time.
CartesianTrajectory run_with_switch(CartesianDMP& dmp, double dt, double switch_time, const CartesianGoal& goal,
                                    double filter_gain) {
  dmp.reset();
  const Eigen::Index n = rollout_samples(dt, 1.2), at = std::lround(switch_time / dt);
  CartesianTrajectory out(n, dmp.system());
  for (Eigen::Index k = 0; k < n; ++k) {
    if (k > 0) dmp.step(dt);
    out.store(k, dmp.sample());
    if (k == at) dmp.set_goal(goal, filter_gain);
  }
  return out;
}

// Runs whose goal is filtered (gain 20) to the fig. 6 goal and to the
// position goal + 0.1 m from switch_time on, gap() at dt against one at 1e-5.
struct FilteredRuns {
  static constexpr double kFine = 1e-5;
  CartesianDMP dmp;
  CartesianGoal goal;
  double switch_time;
  CartesianTrajectory fine;

  FilteredRuns(Integrator integrator, Formulation f, double switch_time_) : dmp(fitted(f)), switch_time(switch_time_) {
    dmp.set_integrator(integrator);
    goal = CartesianGoal{Eigen::VectorXd(dmp.model().position.goal.array() + 0.1), kFig6Goal};
    fine = run_with_switch(dmp, kFine, switch_time, goal, 20.0);
  }
  Gap gap(double dt) { return gap_between(run_with_switch(dmp, dt, switch_time, goal, 20.0), fine, dt, kFine); }
};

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
  // The goal filter moves the goal within each step (split_goal_motion), so
  // the rollout stays of order 4 while it does, from the start and from a
  // switch in mid-run.
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (double switch_time : {0.0, 0.3}) {
      FilteredRuns runs(Integrator::RungeKutta4, f, switch_time);
      const Gap at_1ms = runs.gap(1e-3), rk_4 = runs.gap(1.5e-3), rk_2 = runs.gap(7.5e-4);
      std::printf("%s, filtered from t = %.1f: rk4 at 1 ms %.2e rad, %.2e m; 1.5 -> 0.75 ms: %.2e -> %.2e rad "
                  "(ratio %.1f), %.2e -> %.2e m (ratio %.1f)\n",
                  formulation_name(f), switch_time, at_1ms.rad, at_1ms.m, rk_4.rad, rk_2.rad, rk_4.rad / rk_2.rad,
                  rk_4.m, rk_2.m, rk_4.m / rk_2.m);
      EXPECT_LE(at_1ms.rad, f == Formulation::Error ? 1e-5 : 1e-4);
      EXPECT_LE(at_1ms.m, 1e-6);
      EXPECT_GT(rk_4.rad / rk_2.rad, 10.0);  // order 4: 16
      EXPECT_GT(rk_4.m / rk_2.m, 10.0);
    }
  }
}

TEST(Integrator, EulerWithAGoalFilterStaysFirstOrder) {
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    FilteredRuns runs(Integrator::SemiImplicitEuler, f, 0.3);
    const double eu_4 = runs.gap(1.5e-3).rad, eu_2 = runs.gap(7.5e-4).rad;
    std::printf("%s, filtered, Euler: %.2e -> %.2e rad (ratio %.1f)\n", formulation_name(f), eu_4, eu_2, eu_4 / eu_2);
    EXPECT_GT(eu_4 / eu_2, 1.6);
    EXPECT_LT(eu_4 / eu_2, 2.6);
  }
}
