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

Gap gap(Integrator integrator, Formulation f, double dt, const std::optional<Quat>& goal, double dt_fine = 1e-5) {
  const Demo demo = kinesthetic_demo();
  CartesianDMP dmp(60, Gains{}, f);
  dmp.fit(demo.t, demo.y, demo.q);
  CartesianStart start;
  start.q_goal = goal;
  dmp.set_integrator(integrator);
  const CartesianTrajectory coarse = dmp.rollout(dt, 1.0, start);
  const CartesianTrajectory fine = dmp.rollout(dt_fine, 1.0, start);
  const Eigen::Index every = std::lround(dt / dt_fine);
  Gap g;
  for (Eigen::Index k = 0; k < coarse.t.size(); ++k) {
    const Eigen::Index j = k * every;
    g.rad = std::max(g.rad, quat::error(fine.q.row(j).transpose(), coarse.q.row(k).transpose()).norm());
    g.m = std::max(g.m, (fine.y.row(j) - coarse.y.row(k)).norm());
  }
  return g;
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
