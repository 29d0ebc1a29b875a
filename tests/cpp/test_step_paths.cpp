// The step's two paths and its outputs: the fast path (forcing table,
// quat::motion_from_error) against the plain one (every kernel summed, the
// separate relations (15), (16), (21)) over whole online runs, and each
// system's sample (velocity, acceleration) against finite differences of
// its own run; with and without phase stopping, spatial coupling and the
// goal filter, in both formulations.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "helpers.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"

using namespace qdmp;

namespace {

// What a run does besides following its demo.
enum class Scenario { Plain, Stopping, StoppingAndCoupling, TauAdaptation, GoalFilter };

const char* scenario_name(Scenario s) {
  switch (s) {
    case Scenario::Plain: return "plain";
    case Scenario::Stopping: return "phase stopping";
    case Scenario::StoppingAndCoupling: return "phase stopping + spatial coupling";
    case Scenario::TauAdaptation: return "tau adaptation + spatial coupling";
    case Scenario::GoalFilter: return "goal filter";
  }
  return "";
}

constexpr Scenario kScenarios[] = {Scenario::Plain, Scenario::Stopping, Scenario::StoppingAndCoupling,
                                   Scenario::TauAdaptation, Scenario::GoalFilter};

// A Cartesian run of step(dt) over 1.2 s on the embedded demo: under
// stopping or tau adaptation (with spatial coupling), the robot held 0.05 m and 0.1 rad off the demo's start;
// under the goal filter (gain 20), toward goals 0.1 m and 0.3 rad off the
// trained ones from t = 0.3 s on.
CartesianTrajectory run(Formulation f, Scenario scenario, StepPath path, double dt) {
  const Demo demo = kinesthetic_demo();
  CartesianDMP dmp(60, Gains{}, f);
  dmp.fit(demo.t, demo.y, demo.q);
  dmp.set_step_path(path);
  const CartesianModel model = dmp.model();
  const Eigen::VectorXd y_robot = model.position.y0.array() + 0.05 / std::sqrt(3.0);
  const Quat q_robot = quat::mul(quat::exp(Vec3(0.05, 0.0, 0.0)), model.orientation.q0);
  CartesianInput in;
  if (scenario == Scenario::Stopping || scenario == Scenario::StoppingAndCoupling ||
      scenario == Scenario::TauAdaptation) {
    Modulation m;
    m.stop = scenario == Scenario::TauAdaptation ? Stop::Tau : Stop::Phase;
    m.stop_gain = 20.0;
    if (scenario != Scenario::Stopping) {
      m.coupling = Coupling::Spatial;
      m.coupling_gain = 5.0;
    }
    dmp.set_modulation(m);
    in.position.y_robot = &y_robot;
    in.orientation.q_robot = &q_robot;
  }
  const CartesianGoal goal{Eigen::VectorXd(model.position.goal.array() + 0.1),
                           quat::mul(quat::exp(Vec3(0.0, 0.15, 0.0)), model.orientation.goal)};
  dmp.reset();
  const Eigen::Index n = rollout_samples(dt, 1.2), at = std::lround(0.3 / dt);
  CartesianTrajectory out(n, dmp.system());
  for (Eigen::Index k = 0; k < n; ++k) {
    if (k > 0) dmp.step(dt, in);
    out.store(k, dmp.sample());
    if (scenario == Scenario::GoalFilter && k == at) dmp.set_goal(goal, 20.0);
  }
  return out;
}

}  // namespace

// The fast path changes a run by rounding only: the two paths' forcing
// terms agree to the table's tolerance (5e-12 of max |w|), and their
// difference, integrated, stays within a few 1e-12 rad (measured: 1.2-1.8e-12
// rad for the error formulation; Ude's (8) amplifies it, 2.4e-12 rad on the
// plain run and 2e-11 rad under phase stopping).
TEST(StepPath, FastAndPlainPathsGiveTheSameRun) {
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (Scenario scenario : kScenarios) {
      const CartesianTrajectory fast = run(f, scenario, StepPath::Fast, 1e-3);
      const CartesianTrajectory plain = run(f, scenario, StepPath::Plain, 1e-3);
      double rad = 0.0, rad_s = 0.0, m = 0.0;
      for (Eigen::Index k = 0; k < fast.t.size(); ++k) {
        rad = std::max(rad, quat::error(fast.q.row(k).transpose(), plain.q.row(k).transpose()).norm());
        rad_s = std::max(rad_s, (fast.omega.row(k) - plain.omega.row(k)).norm());
        m = std::max(m, (fast.y.row(k) - plain.y.row(k)).norm());
      }
      std::printf("%s, %s: fast - plain: %.2e rad, %.2e rad/s, %.2e m\n", formulation_name(f),
                  scenario_name(scenario), rad, rad_s, m);
      EXPECT_LE(rad, f == Formulation::Error ? 5e-12 : 5e-11) << formulation_name(f) << ", " << scenario_name(scenario);
      EXPECT_LE(rad_s, 1e-9) << formulation_name(f) << ", " << scenario_name(scenario);
      EXPECT_LE(m, 1e-12) << formulation_name(f) << ", " << scenario_name(scenario);
    }
  }
}

// The plain path's forcing term is (2) over every kernel.
TEST(StepPath, PlainForcingIsTheSumOverEveryKernel) {
  const GaussianBasis basis(30, 3.0);
  std::mt19937 rng(4);
  std::normal_distribution<double> normal(0.0, 100.0);
  Eigen::MatrixXd w(30, 3);
  for (Eigen::Index i = 0; i < w.size(); ++i) w.data()[i] = normal(rng);
  for (double x : {1.0, 0.7, 0.2, 1e-3, 1e-9}) {
    Eigen::Vector3d plain, oracle;
    basis.forcing_every_kernel(x, w, plain);
    test::forcing_all_kernels(basis, x, w, oracle);
    EXPECT_MATRIX_NEAR(plain, oracle, 1e-12 * std::max(1.0, oracle.norm())) << "x = " << x;
  }
}

// The sample is the derivative of the run itself: omega and yd are the
// central differences of Q and y, domega and ydd those of omega and yd, to
// the differences' own error (O(dt^2)) at dt = 0.01 ms, in every scenario.
// (The reset's sample has no robot inputs, and the goal switch makes the
// acceleration jump: no difference spans either.)
TEST(StepPath, SampleRatesAreTheDerivativesOfTheRun) {
  const double dt = 1e-5;
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (Scenario scenario : kScenarios) {
      const CartesianTrajectory tr = run(f, scenario, StepPath::Fast, dt);
      double omega_gap = 0.0, domega_gap = 0.0, yd_gap = 0.0, ydd_gap = 0.0;
      double omega_max = 0.0, domega_max = 0.0, yd_max = 0.0, ydd_max = 0.0;
      for (Eigen::Index k = 2; k + 1 < tr.t.size(); ++k) {
        if (scenario == Scenario::GoalFilter && std::abs(tr.t[k] - 0.3) < 1.5 * dt) continue;
        const Quat qm = tr.q.row(k - 1).transpose(), qp = tr.q.row(k + 1).transpose();
        const Vec3 omega = tr.omega.row(k).transpose(), domega = tr.domega.row(k).transpose();
        omega_gap = std::max(omega_gap, (quat::error(qp, qm) / (2 * dt) - omega).norm());
        domega_gap = std::max(domega_gap, ((tr.omega.row(k + 1) - tr.omega.row(k - 1)).transpose() / (2 * dt) - domega).norm());
        yd_gap = std::max(yd_gap, ((tr.y.row(k + 1) - tr.y.row(k - 1)) / (2 * dt) - tr.yd.row(k)).norm());
        ydd_gap = std::max(ydd_gap, ((tr.yd.row(k + 1) - tr.yd.row(k - 1)) / (2 * dt) - tr.ydd.row(k)).norm());
        omega_max = std::max(omega_max, omega.norm());
        domega_max = std::max(domega_max, domega.norm());
        yd_max = std::max(yd_max, tr.yd.row(k).norm());
        ydd_max = std::max(ydd_max, tr.ydd.row(k).norm());
      }
      std::printf("%s, %s: |omega - FD| %.1e of %.1f rad/s, |domega - FD| %.1e of %.1f rad/s^2, |yd - FD| %.1e "
                  "of %.2f m/s, |ydd - FD| %.1e of %.2f m/s^2\n",
                  formulation_name(f), scenario_name(scenario), omega_gap, omega_max, domega_gap, domega_max, yd_gap,
                  yd_max, ydd_gap, ydd_max);
      const std::string label = std::string(formulation_name(f)) + ", " + scenario_name(scenario);
      EXPECT_LE(omega_gap, 1e-6 * omega_max) << label;
      EXPECT_LE(domega_gap, 1e-5 * domega_max) << label;
      EXPECT_LE(yd_gap, 1e-6 * yd_max) << label;
      EXPECT_LE(ydd_gap, 1e-5 * ydd_max) << label;
    }
  }
}
