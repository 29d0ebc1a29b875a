// The LWR4+ through KDL: FK against hand-computed poses and an independent DH
// product, the Jacobian against finite differences of FK, the damped
// pseudo-inverse, limits, URDF loading, and the control loop's tracking.
#include <gtest/gtest.h>

#include <Eigen/SVD>

#include <Eigen/LU>

#include <cmath>
#include <random>
#include <string>

#include "helpers.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/paper/experiment.hpp"
#include "qdmp/robot/ik.hpp"
#include "qdmp/robot/kinematics.hpp"
#include "qdmp/robot/rt_loop.hpp"

using namespace qdmp;
using namespace qdmp::robot;

namespace {

// Standard DH written out: T_i = Rz(theta) Tz(d) Tx(a) Rx(alpha).
Eigen::Matrix4d dh_product(const std::vector<DHRow>& rows, const JointVector& q) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const double th = q[i] + rows[i].theta, ca = std::cos(rows[i].alpha), sa = std::sin(rows[i].alpha);
    Eigen::Matrix4d A;
    A << std::cos(th), -std::sin(th) * ca, std::sin(th) * sa, rows[i].a * std::cos(th),
        std::sin(th), std::cos(th) * ca, -std::cos(th) * sa, rows[i].a * std::sin(th),
        0, sa, ca, rows[i].d,
        0, 0, 0, 1;
    T = T * A;
  }
  return T;
}

JointVector random_joints(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  JointVector q(7);
  for (int i = 0; i < 7; ++i) q[i] = u(rng);
  return q;
}

JointVector nominal() { return experiment_seed(); }

}  // namespace

TEST(Robot, ForwardKinematicsAtZeroIsStraightUp) {
  KinematicChain arm = lwr4p();
  const Pose p = arm.forward(JointVector::Zero(7));
  EXPECT_MATRIX_NEAR(p.position, Eigen::Vector3d(0, 0, 1.1785), 1e-12);
  EXPECT_MATRIX_NEAR(p.orientation, quat::identity(), 1e-12);
  // Joint 1 turns about the base z axis: the straight arm stays where it is.
  JointVector q = JointVector::Zero(7);
  q[0] = 0.7;
  EXPECT_MATRIX_NEAR(arm.forward(q).position, Eigen::Vector3d(0, 0, 1.1785), 1e-12);
  // Joint 2 at +90 deg lays the arm horizontal at shoulder height 0.3105 m.
  q.setZero();
  q[1] = kPi / 2;
  const Pose side = arm.forward(q);
  EXPECT_NEAR(side.position.z(), 0.3105, 1e-12);
  EXPECT_NEAR(side.position.head<2>().norm(), 0.868, 1e-12);
}

TEST(Robot, ForwardKinematicsMatchesTheDHProduct) {
  KinematicChain arm = lwr4p();
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const JointVector q = random_joints(rng);
    const Eigen::Matrix4d T = dh_product(lwr4p_dh(), q);
    const Pose p = arm.forward(q);
    EXPECT_MATRIX_NEAR(p.position, Eigen::Vector3d(T.block<3, 1>(0, 3)), 1e-12);
    EXPECT_MATRIX_NEAR(quat::to_rotation_matrix(p.orientation), Mat3(T.block<3, 3>(0, 0)), 1e-12);
  }
}

TEST(Robot, JacobianMatchesFiniteDifferencesOfForwardKinematics) {
  KinematicChain arm = lwr4p();
  std::mt19937 rng(4);
  for (int trial = 0; trial < 10; ++trial) {
    const JointVector q = random_joints(rng);
    const Jacobian6 J = arm.jacobian(q);
    const double h = 1e-6;
    for (int j = 0; j < 7; ++j) {
      JointVector qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      const Pose a = arm.forward(qp), b = arm.forward(qm);
      const Eigen::Vector3d v = (a.position - b.position) / (2 * h);
      // omega in the base frame: 2 log(Q(q + h) conj(Q(q - h))) / 2h.
      const Vec3 w = quat::error(quat::same_hemisphere(a.orientation, b.orientation), b.orientation) / (2 * h);
      EXPECT_MATRIX_NEAR(Eigen::Vector3d(J.block<3, 1>(0, j)), v, 1e-8);
      EXPECT_MATRIX_NEAR(Vec3(J.block<3, 1>(3, j)), w, 1e-8);
    }
  }
}

TEST(Robot, DampedPseudoInverseReproducesTheTwistAndStaysBoundedNearSingularity) {
  KinematicChain arm = lwr4p();
  const JointVector q = nominal();
  const Jacobian6 J = arm.jacobian(q);
  Vec6 twist;
  twist << 0.05, -0.02, 0.03, 0.4, -0.2, 0.3;
  JointVector qdot(7);
  DampingOptions exact;
  exact.damping = 1e-6;
  damped_pinv_solve(J, twist, exact, qdot);
  EXPECT_MATRIX_NEAR(Vec6(J * qdot), twist, 1e-9);
  // Straight arm (q = 0) is singular: the damped solution stays bounded.
  const Jacobian6 Js = arm.jacobian(JointVector::Zero(7));
  for (bool manip : {false, true}) {
    DampingOptions d;
    d.damping = 0.05;
    d.manipulability_damping = manip;
    damped_pinv_solve(Js, twist, d, qdot);
    EXPECT_TRUE(qdot.allFinite());
    EXPECT_LT(qdot.norm(), 100.0) << "manipulability damping " << manip;
  }
  EXPECT_LT(manipulability(Js), 1e-6);
  EXPECT_GT(manipulability(J), 1e-3);
}

// LimitAvoidance's null-space step against (I - J^+ J) s formed explicitly,
// J^+ = J^T (J J^T + lambda^2 I)^-1 by LU, at random configurations, and the
// task it leaves: J (I - J^+ J) s = lambda^2 (J J^T + lambda^2 I)^-1 J s, the
// damping's share only. Without a gain or redundancy it adds nothing.
TEST(Robot, LimitAvoidanceAddsTheProjectedLimitStep) {
  KinematicChain arm = lwr4p();
  const JointLimits& limits = arm.limits();
  std::mt19937 rng(5);
  LimitAvoidance avoidance;
  avoidance.allocate(7);
  DampingOptions options;
  options.damping = 0.05;
  const double gain = 2.0, lambda2 = options.damping * options.damping + DampingOptions::kFloor;
  for (int trial = 0; trial < 20; ++trial) {
    const JointVector q = random_joints(rng);
    const Jacobian6 J = arm.jacobian(q);
    const JointVector before = JointVector::LinSpaced(7, -0.3, 0.4);
    JointVector qdot = before;
    avoidance.add(J, options, q, limits, gain, qdot);
    const JointVector mid = 0.5 * (limits.upper + limits.lower), half = 0.5 * (limits.upper - limits.lower);
    const JointVector s = (-gain * (q - mid).array() / half.array().square()).matrix();
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda2 * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(7, 7) - J.transpose() * A.inverse() * J;
    const JointVector added = qdot - before;
    EXPECT_MATRIX_NEAR(added, JointVector(projector * s), 1e-12) << "trial " << trial;
    EXPECT_MATRIX_NEAR(Vec6(J * added), Vec6(lambda2 * A.inverse() * J * s), 1e-12) << "trial " << trial;
  }
  const JointVector q = random_joints(rng), before = JointVector::Constant(7, 0.2);
  JointVector qdot = before;
  avoidance.add(arm.jacobian(q), options, q, limits, 0.0, qdot);
  EXPECT_MATRIX_NEAR(qdot, before, 0.0);
  const Jacobian6 J6 = arm.jacobian(q).leftCols(6);  // six joints: no self-motion
  JointVector qdot6 = before.head(6);
  avoidance.add(J6, options, q.head(6), limits, gain, qdot6);
  EXPECT_MATRIX_NEAR(qdot6, JointVector(before.head(6)), 0.0);
}

// manipulability (the LDL^T pivots' product) against sqrt(det(J J^T)) by LU,
// at random configurations and at the singular straight arm.
TEST(Robot, ManipulabilityIsTheRootOfTheDeterminant) {
  KinematicChain arm = lwr4p();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-2.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    JointVector q(7);
    for (int i = 0; i < 7; ++i) q[i] = angle(rng);
    const Jacobian6 J = arm.jacobian(q);
    const Eigen::Matrix<double, 6, 6> A = J * J.transpose();
    const double expected = std::sqrt(std::max(0.0, A.partialPivLu().determinant()));
    EXPECT_NEAR(manipulability(J), expected, 1e-12 * std::max(expected, 1.0)) << "trial " << trial;
  }
  EXPECT_NEAR(manipulability(arm.jacobian(JointVector::Zero(7))), 0.0, 1e-7);
}

TEST(Robot, LimitsAreRespectedAndFlagged) {
  const JointLimits limits = lwr4p_limits();
  JointVector q = JointVector::Zero(7), qdot = JointVector::Zero(7);
  qdot[0] = 10.0;  // far above 110 deg/s
  qdot[1] = 1.0;
  LimitReport r = apply_limits(q, qdot, limits, 1e-3);
  EXPECT_TRUE(r.velocity_scaled);
  EXPECT_FALSE(r.position_clamped);
  EXPECT_NEAR(qdot[0], limits.velocity[0], 1e-12);
  EXPECT_NEAR(qdot[1], limits.velocity[0] / 10.0, 1e-12);  // direction kept
  q[3] = limits.upper[3] - 1e-4;
  qdot.setZero();
  qdot[3] = 1.0;
  r = apply_limits(q, qdot, limits, 1e-3);
  EXPECT_TRUE(r.position_clamped);
  EXPECT_NEAR(q[3] + 1e-3 * qdot[3], limits.upper[3], 1e-15);
  EXPECT_EQ(r.flags(), 2);
}

// A NaN or infinite command, or a NaN joint reading, never reaches the arm:
// the limits give zero velocity and say so.
TEST(Robot, LimitsTurnANonFiniteCommandIntoZero) {
  const JointLimits limits = lwr4p_limits();
  for (double bad : {std::nan(""), double(INFINITY), -double(INFINITY)}) {
    for (bool in_reading : {false, true}) {
      JointVector q = JointVector::Zero(7), qdot = JointVector::Constant(7, 0.1);
      (in_reading ? q : qdot)[3] = bad;
      const LimitReport r = apply_limits(q, qdot, limits, 1e-3);
      EXPECT_TRUE(r.not_finite);
      EXPECT_EQ(r.flags() & 4, 4);
      EXPECT_TRUE(qdot.isZero(0.0)) << qdot.transpose();
    }
  }
}

TEST(Robot, UrdfChainMatchesTheBuiltInLwr4p) {
  KinematicChain from_file = KinematicChain::from_urdf(QDMP_TEST_DATA "/lwr4p.urdf", "base", "flange");
  KinematicChain built_in = lwr4p();
  ASSERT_EQ(from_file.dof(), 7);
  EXPECT_MATRIX_NEAR(from_file.limits().upper, built_in.limits().upper, 1e-12);
  EXPECT_MATRIX_NEAR(from_file.limits().velocity, built_in.limits().velocity, 1e-12);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const JointVector q = random_joints(rng);
    const Pose a = from_file.forward(q), b = built_in.forward(q);
    EXPECT_MATRIX_NEAR(a.position, b.position, 1e-12);
    EXPECT_MATRIX_NEAR(quat::same_hemisphere(a.orientation, b.orientation), b.orientation, 1e-12);
    EXPECT_MATRIX_NEAR(from_file.jacobian(q), built_in.jacobian(q), 1e-12);
  }
  EXPECT_THROW(KinematicChain::from_urdf(QDMP_TEST_DATA "/lwr4p.urdf", "base", "hand"), InvalidArgument);
  EXPECT_THROW(KinematicChain::from_urdf(QDMP_TEST_DATA "/missing.urdf", "base", "flange"), InvalidArgument);
}

TEST(Robot, InverseKinematicsReachesTheExperimentStart) {
  KinematicChain arm = lwr4p();
  const Quat q0 = Quat(0.6659, 0.5281, 0.4669, -0.2443).normalized();
  const Pose target{arm.forward(nominal()).position, q0};
  const JointVector q = inverse_kinematics(arm, target, nominal());
  const Pose reached = arm.forward(q);
  EXPECT_MATRIX_NEAR(reached.position, target.position, 1e-9);
  EXPECT_LT(quat::error(quat::same_hemisphere(q0, reached.orientation), reached.orientation).norm(), 1e-9);
  EXPECT_TRUE((q.array() <= arm.limits().upper.array()).all() && (q.array() >= arm.limits().lower.array()).all());
}

// Newton from the seed alone misses the default demo's start pose (it reaches
// nothing from there); the restarts find a solution, the same one every call.
TEST(Robot, InverseKinematicsRestartsWhereTheSeedDoesNotConverge) {
  KinematicChain arm = lwr4p();
  const Demo demo = kinesthetic_demo();
  const Pose target{demo.y.row(0).transpose(), demo.q.row(0).transpose()};
  EXPECT_THROW(inverse_kinematics(arm, target, nominal(), 1e-10, 500, /*restarts=*/0), InvalidArgument);
  const JointVector q = inverse_kinematics(arm, target, nominal());
  const Pose reached = arm.forward(q);
  EXPECT_MATRIX_NEAR(reached.position, target.position, 1e-9);
  EXPECT_LT(quat::error(quat::same_hemisphere(target.orientation, reached.orientation), reached.orientation).norm(), 1e-9);
  EXPECT_TRUE((q.array() <= arm.limits().upper.array()).all() && (q.array() >= arm.limits().lower.array()).all());
  EXPECT_MATRIX_NEAR(inverse_kinematics(arm, target, nominal()), q, 0.0);
  try {
    inverse_kinematics(arm, Pose{Eigen::Vector3d(3.0, 0.0, 0.0), target.orientation}, nominal());
    FAIL() << "a pose 3 m away was reached";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("nor from 64 other starts"), std::string::npos) << e.what();
  }
}

// The search's own settings are checked before it starts, each named: a
// tolerance of 0 or NaN would never be met and read as an unreachable pose.
TEST(Robot, InverseKinematicsNamesABadSetting) {
  KinematicChain arm = lwr4p();
  const Pose target = arm.forward(nominal());
  const auto message = [&](double tolerance, int max_iterations, int restarts) {
    try {
      inverse_kinematics(arm, target, nominal(), tolerance, max_iterations, restarts);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(0.0, 500, 64), "tolerance: must be a finite number > 0, got 0");
  EXPECT_EQ(message(std::nan(""), 500, 64), "tolerance: must be a finite number > 0, got nan");
  EXPECT_EQ(message(1e-10, 0, 64), "max_iterations: must be in 1..1000000, got 0");
  EXPECT_EQ(message(1e-10, 500, -1), "restarts: must be in 0..1000000, got -1");
  EXPECT_EQ(message(1e-10, 500, 0), "no error");
}

// A seed outside the limits that already reaches the pose: the answer is
// still inside the limits (it was the seed itself).
TEST(Robot, InverseKinematicsAnswersInsideTheLimitsFromASeedOutsideThem) {
  KinematicChain arm = lwr4p();
  const JointLimits& limits = arm.limits();
  int reached_inside = 0;
  for (int joint = 0; joint < 7; ++joint) {
    JointVector seed = nominal();
    seed[joint] = limits.upper[joint] + 0.05;
    const Pose target = arm.forward(seed);
    try {
      const JointVector q = inverse_kinematics(arm, target, seed);
      EXPECT_TRUE((q.array() <= limits.upper.array()).all() && (q.array() >= limits.lower.array()).all())
          << "joint " << joint << ": " << q.transpose();
      EXPECT_MATRIX_NEAR(arm.forward(q).position, target.position, 1e-9);
      ++reached_inside;
    } catch (const InvalidArgument&) {  // a pose only that joint's excess reaches: refused, not answered outside
    }
  }
  EXPECT_GE(reached_inside, 1);  // the elbow's self-motion reaches some of them inside the limits
}

// LimitedVelocityIk: away from the limits it is the damped pseudo-inverse
// plus the avoidance step; where the pseudo-inverse would carry a joint past
// its position limit, that joint is held at its bound and the other six keep
// the task (J qdot = twist to the damping's share), where apply_limits alone
// clamps the joint and loses the task. Every result respects every bound.
TEST(Robot, TheVelocityIkKeepsTheTaskWhileAJointIsHeldAtItsLimit) {
  KinematicChain arm = lwr4p();
  const JointLimits& limits = arm.limits();
  DampingOptions options;
  options.damping = 1e-3;
  LimitedVelocityIk ik;
  ik.allocate(7);
  LimitAvoidance avoidance;
  avoidance.allocate(7);
  const double dt = 1e-3;
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  int held_cases = 0;
  for (int trial = 0; trial < 40; ++trial) {
    JointVector q = random_joints(rng);
    const int joint = trial % 7;
    q[joint] = (trial % 2 ? limits.upper[joint] - 1e-4 : limits.lower[joint] + 1e-4);
    const Jacobian6 J = arm.jacobian(q);
    Vec6 twist;
    for (int r = 0; r < 6; ++r) twist[r] = 0.3 * normal(rng);
    JointVector plain(7), qdot(7);
    damped_pinv_solve(J, twist, options, plain);
    const double gain = trial % 3 == 0 ? 0.0 : 0.5;
    avoidance.add(J, options, q, limits, gain, plain);
    const LimitReport report = ik.solve(J, twist, options, q, q, limits, dt, gain, qdot);
    for (int i = 0; i < 7; ++i) {
      double lo, hi;
      joint_bounds(q, limits, dt, i, lo, hi);
      EXPECT_GE(qdot[i], lo - 1e-15) << "trial " << trial << " joint " << i;
      EXPECT_LE(qdot[i], hi + 1e-15) << "trial " << trial << " joint " << i;
    }
    JointVector clamped = plain;
    const LimitReport plain_report = apply_limits(q, clamped, limits, dt);
    if (!plain_report.position_clamped && !plain_report.velocity_scaled) {
      EXPECT_MATRIX_NEAR(qdot, plain, 1e-12) << "trial " << trial;  // nothing to hold
      EXPECT_EQ(report.flags(), 0u);
      continue;
    }
    EXPECT_NE(report.flags(), 0u) << "trial " << trial;
    if (!report.velocity_scaled && !plain_report.velocity_scaled) {
      EXPECT_LE((J * qdot - twist).norm(), (J * clamped - twist).norm() + 1e-12) << "trial " << trial;
    }
    int at_bound = 0, held = -1;  // one joint held: the six others have the task to themselves
    for (int i = 0; i < 7; ++i) {
      double lo, hi;
      joint_bounds(q, limits, dt, i, lo, hi);
      if (std::abs(qdot[i] - lo) < 1e-12 || std::abs(qdot[i] - hi) < 1e-12) ++at_bound, held = i;
    }
    // More than one joint at a bound, or the command scaled down to the
    // velocity limits: the twist needs more than the arm has.
    if (at_bound != 1 || report.velocity_scaled) continue;
    Eigen::MatrixXd others(6, 6);
    for (int i = 0, c = 0; i < 7; ++i)
      if (i != held) others.col(c++) = J.col(i);
    // Without the elbow (joint 4) the arm cannot change its reach: the task
    // is then not feasible, and its least-squares part is what is kept.
    if (Eigen::JacobiSVD<Eigen::MatrixXd>(others).singularValues()[5] < 0.05) continue;
    ++held_cases;
    EXPECT_LT((J * qdot - twist).norm(), 1e-2 * twist.norm()) << "trial " << trial;
    EXPECT_GT((J * clamped - twist).norm(), 10.0 * (J * qdot - twist).norm()) << "trial " << trial;
  }
  EXPECT_GE(held_cases, 3);
}

TEST(Robot, LoopHoldsThePositionAndFollowsTheDmp) {
  KinematicChain arm = lwr4p();
  DemoSpec spec = experiment_demo_spec();
  const Demo demo = kinesthetic_demo(spec);
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q);
    dmp.reset();
    const Pose target{arm.forward(nominal()).position, dmp.model().q0};
    SimulatedArm robot(inverse_kinematics(arm, target, nominal()));
    LoopConfig config;
    config.wall_clock = false;
    config.duration = dmp.tau();
    ControlLoop loop(arm, robot, dmp, config);
    const TimingStats stats = loop.run();
    const LoopLog& log = loop.log();
    double drift = 0, gap = 0;
    for (Eigen::Index k = 0; k < log.rows(); ++k) {
      drift = std::max(drift, (log.position.row(k) - log.position.row(0)).norm());
      gap = std::max(gap, quat::error(log.q_dmp.row(k).transpose(), log.orientation.row(k).transpose()).norm());
    }
    std::printf("%s: position drift %.2e m, orientation gap to the DMP %.2e rad, limit flags %d; %s\n",
                formulation_name(f), drift, gap, int(log.limit_flags.maxCoeff()), stats.summary().c_str());
    EXPECT_LT(drift, 1e-3);
    EXPECT_LT(gap, 1e-3);
    EXPECT_EQ(stats.cycles, 5001);
  }
}

TEST(Robot, LogRingKeepsTheLastCycles) {
  KinematicChain arm = lwr4p();
  DemoSpec spec = experiment_demo_spec();
  const Demo demo = kinesthetic_demo(spec);
  OrientationDMP dmp(20, Gains{}, Formulation::Error);
  dmp.fit(demo.t, demo.q);
  dmp.reset();
  SimulatedArm robot(inverse_kinematics(arm, Pose{arm.forward(nominal()).position, dmp.model().q0}, nominal()));
  LoopConfig config;
  config.wall_clock = false;
  config.duration = 0.5;
  config.log_capacity = 100;
  ControlLoop loop(arm, robot, dmp, config);
  const TimingStats stats = loop.run();
  EXPECT_EQ(stats.cycles, 501);
  EXPECT_EQ(loop.log().rows(), 100);
  const LoopLog ordered = loop.log().ordered();
  EXPECT_NEAR(ordered.t[0], 0.401, 1e-9);
  EXPECT_NEAR(ordered.t[99], 0.500, 1e-9);
  // All of the loop's memory is bounded by log_capacity, timing included.
  EXPECT_EQ(ordered.compute.size(), 100);
  EXPECT_EQ(loop.log().compute.size(), 100);
  EXPECT_GE(stats.compute_max, stats.compute_p99);
  EXPECT_GE(stats.compute_p99, stats.compute_median);
}

TEST(Robot, AnUnboundedLogIsRefused) {
  KinematicChain arm = lwr4p();
  const Demo demo = kinesthetic_demo(experiment_demo_spec());
  OrientationDMP dmp(20);
  dmp.fit(demo.t, demo.q);
  SimulatedArm robot(experiment_start(arm, dmp.model().q0));
  LoopConfig config;
  config.duration = 3600.0;  // an hour at 1 kHz: 3.6 million cycles
  EXPECT_THROW(ControlLoop(arm, robot, dmp, config), InvalidArgument);
  config.log_capacity = 1000;
  EXPECT_NO_THROW(ControlLoop(arm, robot, dmp, config));
  config.log_capacity = kMaxLogRows + 1;
  EXPECT_THROW(ControlLoop(arm, robot, dmp, config), InvalidArgument);
}
