// The Cartesian DMP has every capability of the single DMPs: goal change
// (instant and filtered), initial velocities, coupling terms of both parts,
// and phase stopping / tau adaptation / spatial coupling on the pose distance.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"

using namespace qdmp;
using qdmp::test::max_step;

namespace {

CartesianDMP fitted(Formulation f = Formulation::Error) {
  const Demo demo = kinesthetic_demo();
  CartesianDMP dmp(40, Gains{}, f);
  dmp.fit(demo.t, demo.y, demo.q);
  return dmp;
}

const Quat kNewGoal = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();
const Eigen::Vector3d kNewY(0.6, 0.05, 0.5);


}  // namespace

TEST(CartesianDMP, GoalChangeMidRunReachesBothGoals) {
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    CartesianDMP dmp = fitted(f);
    for (double gain : {0.0, 20.0}) {
      const CartesianTrajectory tr =
          dmp.rollout(1e-3, 3.0, CartesianStart{}, GoalSwitch<CartesianGoal>{0.4, {kNewY, kNewGoal}, gain});
      const Eigen::Index last = tr.t.size() - 1;
      EXPECT_LT((tr.y.row(last).transpose() - kNewY).norm(), 1e-4) << formulation_name(f) << " gain " << gain;
      EXPECT_LT(quat::error(kNewGoal, tr.q.row(last).transpose()).norm(), 1e-3) << formulation_name(f);
      EXPECT_NEAR(tr.t[400], 0.4, 1e-12);
      ASSERT_TRUE(dmp.goal().y && dmp.goal().q);
      EXPECT_MATRIX_NEAR(*dmp.goal().y, kNewY, 1e-9);
    }
  }
}

TEST(CartesianDMP, FilteredGoalChangeKeepsOmegaSmootherThanAnInstantOne) {
  CartesianDMP dmp = fitted();
  const auto filtered = dmp.rollout(1e-3, 2.0, CartesianStart{}, GoalSwitch<CartesianGoal>{0.4, {std::nullopt, kNewGoal}, 20.0});
  const auto instant = dmp.rollout(1e-3, 2.0, CartesianStart{}, GoalSwitch<CartesianGoal>{0.4, {std::nullopt, kNewGoal}, 0.0});
  EXPECT_LT(max_step(filtered.omega.middleRows(395, 100)), 0.5 * max_step(instant.omega.middleRows(395, 100)));
}

TEST(CartesianDMP, SetGoalOfOnePartKeepsTheOther) {
  CartesianDMP dmp = fitted();
  const Eigen::VectorXd y_goal = *dmp.goal().y;
  dmp.set_goal(CartesianGoal{std::nullopt, kNewGoal});
  EXPECT_MATRIX_NEAR(*dmp.goal().y, y_goal, 0.0);
  EXPECT_MATRIX_NEAR(*dmp.goal().q, quat::same_hemisphere(kNewGoal, dmp.model().orientation.goal), 1e-12);
  EXPECT_THROW(dmp.set_goal(CartesianGoal{}), InvalidArgument);
  EXPECT_THROW(dmp.set_goal(CartesianGoal{Eigen::VectorXd::Zero(2), std::nullopt}), InvalidArgument);
}

TEST(CartesianDMP, StartsWithTheGivenVelocities) {
  CartesianDMP dmp = fitted();
  CartesianStart start;
  start.yd0 = Eigen::Vector3d(0.1, -0.2, 0.3);
  start.omega0 = Vec3(0.5, 0.1, -0.4);
  dmp.reset(start);
  EXPECT_MATRIX_NEAR(dmp.sample().yd, *start.yd0, 1e-12);
  EXPECT_MATRIX_NEAR(dmp.sample().omega, *start.omega0, 1e-9);
}

TEST(CartesianDMP, CouplingTermsOfBothPartsActInTheirDirection) {
  // A coupling term held over many steps moves the output the way it pushes;
  // the same run with the opposite sign moves the other way.
  for (int part = 0; part < 4; ++part) {
    double moved[2];
    for (int sign = 0; sign < 2; ++sign) {
      CartesianDMP dmp = fitted();
      const double s = sign == 0 ? 1.0 : -1.0;
      const Eigen::VectorXd push = Eigen::Vector3d(s, 0.0, 0.0);
      const Vec3 push3(s, 0.0, 0.0);
      CartesianInput in;
      if (part == 0) in.position.z_c = &push;
      if (part == 1) in.position.y_c = &push;
      if (part == 2) in.orientation.z_c = &push3;
      if (part == 3) in.orientation.e_c = &push3;
      for (int k = 0; k < 100; ++k) dmp.step(1e-3, in);
      moved[sign] = part < 2 ? dmp.sample().y[0] : quat::error(dmp.model().orientation.goal, dmp.sample().q)[0];
    }
    EXPECT_GT(moved[0] - moved[1], 1e-3) << "coupling term " << part;
  }
}

TEST(CartesianDMP, PhaseStoppingUsesThePoseDistance) {
  CartesianDMP free = fitted(), by_position = fitted(), by_orientation = fitted(), weightless = fitted();
  Modulation m;
  m.stop = Stop::Phase;
  m.stop_gain = 100.0;
  by_position.set_modulation(m);
  by_orientation.set_modulation(m);
  m.rotation_weight = 0.0;
  weightless.set_modulation(m);
  const Eigen::VectorXd y_held = free.model().position.y0;
  const Quat q_held = free.model().orientation.q0;
  for (int k = 0; k < 500; ++k) {
    free.step(1e-3);
    CartesianInput in_y, in_q;
    in_y.position.y_robot = &y_held;
    in_q.orientation.q_robot = &q_held;
    by_position.step(1e-3, in_y);
    by_orientation.step(1e-3, in_q);
    weightless.step(1e-3, in_q);
  }
  EXPECT_GT(by_position.phase(), 1.5 * free.phase());
  EXPECT_GT(by_orientation.phase(), 1.5 * free.phase());
  EXPECT_DOUBLE_EQ(weightless.phase(), free.phase());  // rotation_weight 0: orientation does not count
}

TEST(CartesianDMP, TauAdaptationWaitsForABlockedRobotAndThenCompletes) {
  CartesianDMP dmp = fitted();
  Modulation m;
  m.stop = Stop::Tau;
  m.stop_gain = 100.0;
  dmp.set_modulation(m);
  const Eigen::VectorXd y_held = dmp.model().position.y0;
  CartesianInput held;
  held.position.y_robot = &y_held;
  for (int k = 0; k < 300; ++k) dmp.step(1e-3, held);
  EXPECT_GT(dmp.sample().tau, 1.5);
  for (int k = 0; k < 3000; ++k) dmp.step(1e-3);
  EXPECT_LT((dmp.sample().y - dmp.model().position.goal).norm(), 1e-4);
}

TEST(CartesianDMP, SpatialCouplingPullsBothPartsTowardTheRobot) {
  CartesianDMP free = fitted(), coupled = fitted();
  Modulation m;
  m.coupling = Coupling::Spatial;
  m.coupling_gain = 20.0;
  coupled.set_modulation(m);
  const Eigen::VectorXd y_held = free.model().position.y0;
  const Quat q_held = free.model().orientation.q0;
  CartesianInput in;
  in.position.y_robot = &y_held;
  in.orientation.q_robot = &q_held;
  for (int k = 0; k < 400; ++k) {
    free.step(1e-3, in);
    coupled.step(1e-3, in);
  }
  EXPECT_LT((coupled.sample().y - y_held).norm(), 0.5 * (free.sample().y - y_held).norm());
  EXPECT_LT(quat::error(q_held, coupled.sample().q).norm(), 0.6 * quat::error(q_held, free.sample().q).norm());
}

// The parts learn their weights together (one set of normal equations from
// one demo): each part's weights are those of its own DMP fitted alone, to
// the bit, with one demo and with several, in either regression.
TEST(CartesianDMP, ItsPartsLearnTheWeightsOfTheirOwnFits) {
  DemoSpec slower;
  slower.duration = 1.5;
  slower.samples = 751;
  slower.seed = 2;
  const Demo one = kinesthetic_demo(), other = kinesthetic_demo(slower);
  const std::vector<std::vector<const Demo*>> demo_sets = {{&one}, {&one, &other}};
  for (Formulation f : {Formulation::Error, Formulation::Ude})
    for (Regression r : {Regression::RidgeLeastSquares, Regression::LocallyWeighted})
      for (const std::vector<const Demo*>& set : demo_sets) {
        FitOptions options;
        options.regression = r;
        options.ude_max_deviation = std::numeric_limits<double>::infinity();  // the weights are compared, not Ude's run
        std::vector<CartesianDemo> poses;
        std::vector<PositionDemo> positions;
        std::vector<OrientationDemo> orientations;
        for (const Demo* d : set) {
          poses.push_back(CartesianDemo{d->t, d->y, d->q});
          positions.push_back(PositionDemo{d->t, d->y, std::nullopt, std::nullopt});
          orientations.push_back(OrientationDemo{d->t, d->q, std::nullopt, std::nullopt});
        }
        CartesianDMP pose(30, Gains{}, f);
        PositionDMP position(30, Gains{});
        OrientationDMP orientation(30, Gains{}, f);
        pose.fit(poses, options);
        position.fit(positions, options);
        orientation.fit(orientations, options);
        const std::string where = std::string(formulation_name(f)) +
                                  (r == Regression::LocallyWeighted ? ", lwr, " : ", ridge, ") +
                                  std::to_string(set.size()) + " demos";
        EXPECT_EQ((pose.model().position.weights - position.model().weights).cwiseAbs().maxCoeff(), 0.0) << where;
        EXPECT_EQ((pose.model().orientation.weights - orientation.model().weights).cwiseAbs().maxCoeff(), 0.0) << where;
        EXPECT_EQ(pose.model().position.scaled, position.model().scaled) << where;
        EXPECT_EQ(pose.model().orientation.scaled, orientation.model().scaled) << where;
      }
}

TEST(CartesianDMP, AFailedFitOrResetLeavesTheDmpAsItWas) {
  CartesianDMP dmp = fitted();
  const CartesianTrajectory before = dmp.rollout(1e-2);
  const Demo demo = kinesthetic_demo();
  QuatStack bad_q = demo.q;
  bad_q(5, 0) = std::nan("");
  EXPECT_THROW(dmp.fit(demo.t, demo.y + RowMatrix::Ones(demo.y.rows(), 3), bad_q), InvalidArgument);
  CartesianStart bad_start;
  bad_start.y0 = Eigen::Vector3d(0.0, 0.0, 0.0);
  bad_start.q0 = Quat(2.0, 0.0, 0.0, 0.0);
  EXPECT_THROW(dmp.reset(bad_start), InvalidArgument);
  const CartesianTrajectory after = dmp.rollout(1e-2);
  EXPECT_MATRIX_NEAR(after.y, before.y, 0.0);
  EXPECT_MATRIX_NEAR(after.q, before.q, 0.0);
  // Mid-run, a refused start leaves the run where it was: it steps on as an untouched copy.
  dmp.reset();
  for (int k = 0; k < 200; ++k) dmp.step(1e-3);
  CartesianDMP untouched = dmp;
  CartesianStart nan_y0;
  nan_y0.y0 = Eigen::Vector3d(0.0, std::nan(""), 0.0);
  for (const CartesianStart& refused : {bad_start, nan_y0}) {
    EXPECT_THROW(dmp.reset(refused), InvalidArgument);
    const CartesianSample& a = dmp.step(1e-3);
    const CartesianSample& b = untouched.step(1e-3);
    EXPECT_MATRIX_NEAR(a.y, b.y, 0.0);
    EXPECT_MATRIX_NEAR(a.q, b.q, 0.0);
  }
}

TEST(CartesianDMP, RejectsBadOnlineInputsWithoutChangingItsState) {
  CartesianDMP dmp = fitted();
  for (int k = 0; k < 10; ++k) dmp.step(1e-3);
  const CartesianSample before = dmp.sample();
  const Eigen::VectorXd y_nan = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  const Quat q_zero = Quat::Zero();
  CartesianInput bad_y, bad_q;
  bad_y.position.y_robot = &y_nan;
  bad_q.orientation.q_robot = &q_zero;
  EXPECT_THROW(dmp.step(1e-3, bad_y), InvalidArgument);
  EXPECT_THROW(dmp.step(1e-3, bad_q), InvalidArgument);
  EXPECT_EQ(dmp.sample().t, before.t);
  EXPECT_MATRIX_NEAR(dmp.sample().y, before.y, 0.0);
  EXPECT_MATRIX_NEAR(dmp.sample().q, before.q, 0.0);
}
