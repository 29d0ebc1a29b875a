// Motions that turn a full turn or more relative to their goal: the unwrapped
// quaternion error (quat::error_near, quat::edot_at) and the orientation DMPs
// on 360, 370 and 720 degree screwing motions.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "helpers.hpp"
#include "qdmp/io/model_json.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/ude_stability.hpp"

namespace qdmp {
namespace {

using test::axis_angle;

constexpr double kDeg = kPi / 180.0;

// Every lift of Q's error: n (a + 4 pi m) for the principal a n, m in -3..3.
Vec3 nearest_lift_brute_force(const Quat& goal, const Quat& q, const Vec3& reference) {
  const Vec3 p = quat::error(goal, q);
  const double a = p.norm();
  const Vec3 n = p / a;
  Vec3 best = p;
  for (int m = -3; m <= 3; ++m) {
    const Vec3 c = (a + 4.0 * kPi * m) * n;
    if ((c - reference).norm() < (best - reference).norm()) best = c;
  }
  return best;
}

TEST(ErrorNear, IsALiftOfQAndTheNearestToTheReference) {
  std::mt19937 rng(3);
  for (const auto& fx : test::fixtures()) {
    const Quat goal = axis_angle(0.4, Vec3(1, 2, -1));
    const Quat q = quat::mul(fx.q, goal);
    for (int i = 0; i < 20; ++i) {
      const Vec3 reference = test::random_vector(rng, 8.0);
      const Vec3 e = quat::error_near(goal, q, reference);
      SCOPED_TRACE(fx.name);
      // Where the axis is undefined (|vec(P)| < 1e-7) the reference's axis is taken: a lift to about 1e-7.
      EXPECT_LT((quat::from_error(goal, e) - q).norm(), 3e-7) << "a lift on the quaternion level, sign kept";
      if (quat::vec(quat::mul(goal, quat::conj(q))).norm() > 1e-6) {
        EXPECT_MATRIX_NEAR(e, nearest_lift_brute_force(goal, q, reference), 1e-9);
      }
    }
  }
}

TEST(ErrorNear, IsThePrincipalErrorBitForBitWhereThatIsNearest) {
  for (const auto& fx : test::fixtures()) {
    const Quat goal = axis_angle(-0.3, Vec3(0, 1, 1));
    const Quat q = quat::mul(fx.q, goal);
    const Vec3 p = quat::error(goal, q);
    EXPECT_TRUE((quat::error_near(goal, q, p).array() == p.array()).all()) << fx.name;
    EXPECT_TRUE((quat::error_near(goal, q, Vec3::Zero()).array() == p.array()).all()) << fx.name;
  }
}

// The lifts s n, s = a + 4 pi m, are 4 pi apart on their line: the principal
// one (m = 0) up to 2 pi from it on either side of a, the next one past.
TEST(ErrorNear, TakesTheNextLiftJustPastHalfwayBetweenTwo) {
  const Quat goal = axis_angle(0.7, Vec3(0.3, 0.1, 1));
  const Quat q = quat::mul(axis_angle(2.1, Vec3(1, -1, 2)), goal);
  const Vec3 p = quat::error(goal, q);
  const double a = p.norm();
  const Vec3 n = p / a;
  for (double side : {1.0, -1.0}) {
    SCOPED_TRACE(side);
    const Vec3 short_of_half = (a + side * (2.0 * kPi - 1e-6)) * n, past_half = (a + side * (2.0 * kPi + 1e-6)) * n;
    EXPECT_TRUE((quat::error_near(goal, q, short_of_half).array() == p.array()).all());
    EXPECT_MATRIX_NEAR(quat::error_near(goal, q, past_half), Vec3((a + side * 4.0 * kPi) * n), 1e-12);
  }
}

TEST(ErrorNear, WholeTurnsWhereTheAxisIsUndefined) {
  const Vec3 n = Vec3(1, -2, 0.5).normalized();
  const Quat goal = axis_angle(0.7, Vec3(0.3, 0.1, 1));
  // 360 degrees from the goal: Q = -Qg, every lift lies on the sphere |e| = 2 pi.
  const Quat minus_goal = -goal;
  EXPECT_MATRIX_NEAR(quat::error_near(goal, minus_goal, 2.0 * kPi * n + Vec3(0, 0, 1e-3)), Vec3(2.0 * kPi * n), 2e-3);
  // 720 degrees: Q = Qg, the lift 4 pi n.
  EXPECT_MATRIX_NEAR(quat::error_near(goal, goal, (4.0 * kPi - 0.01) * n), Vec3(4.0 * kPi * n), 1e-12);
  // Just short of and just past whole turns.
  for (double turn : {2.0 * kPi - 1e-3, 2.0 * kPi + 1e-3, 4.0 * kPi - 1e-3, 4.0 * kPi + 1e-3, 5.0 * kPi}) {
    const Quat q = quat::from_error(goal, turn * n);
    EXPECT_MATRIX_NEAR(quat::error_near(goal, q, (turn - 0.05) * n), Vec3(turn * n), 1e-9) << turn;
  }
}

TEST(ErrorWithTurns, KeepsTheReferencesTurnsWhateverTheAxis) {
  const Quat goal = axis_angle(0.3, Vec3(0, 1, 1));
  const Vec3 n = Vec3(0.2, -0.3, 1.0).normalized(), side = n.cross(Vec3(1, 0, 0)).normalized();
  for (double turns : {1.0, 2.0, 3.0}) {
    const Vec3 reference = 2.0 * kPi * turns * n + 0.1 * n;
    for (const Vec3& tilt : {Vec3(0.1 * side), Vec3(0.4 * side), Vec3(-0.2 * n)}) {
      const Quat q = quat::from_error(goal, tilt + reference);  // some orientation near the reference's
      const Vec3 e = quat::error_with_turns(goal, q, reference);
      EXPECT_LT((quat::from_error(goal, e) - q).norm(), 1e-9) << "a lift";
      EXPECT_NEAR(e.norm(), reference.norm(), 0.45) << turns << " turns";
    }
  }
  for (const auto& fx : test::fixtures()) {
    const Vec3 p = quat::error(goal, fx.q);
    EXPECT_TRUE((quat::error_with_turns(goal, fx.q, p).array() == p.array()).all()) << fx.name;
  }
}

// quat::lift_toward_goal: the turn a new motion takes from q to a goal,
// for demos of every length of turn (short of, at and past whole turns).
const double kTrainedTurns[] = {0.0, 0.3, 3.56, 5.4, 5.6, 2.0 * kPi, 2.0 * kPi + 0.1, 9.0, 4.0 * kPi - 0.1, 13.0};

TEST(LiftTowardGoal, IsALiftOfTheGoalEitherSignAndReturnsTheGoalsSign) {
  std::mt19937 rng(5);
  const Vec3 axis = Vec3(0.4, 1.0, -0.2).normalized();
  for (const auto& fx : test::fixtures()) {
    for (double turn : kTrainedTurns) {
      const Quat q = axis_angle(0.35, Vec3(1, 0, 2));
      const Quat goal = quat::mul(fx.q, q);
      const quat::GoalLift plus = quat::lift_toward_goal(goal, q, turn * axis, false);
      const quat::GoalLift minus = quat::lift_toward_goal(-goal, q, turn * axis, false);
      SCOPED_TRACE(fx.name + ", trained turn " + std::to_string(turn));
      EXPECT_LT((quat::from_error(plus.goal, plus.error) - q).norm(), 3e-7) << "exp(-e/2) goal = q, sign kept";
      EXPECT_TRUE(plus.goal == goal || plus.goal == Quat(-goal));
      EXPECT_MATRIX_NEAR(plus.error, minus.error, 1e-12);
      const quat::GoalLift ude = quat::lift_toward_goal(goal, q, turn * axis, true);
      EXPECT_LT(ude.error.norm(), 2.0 * kPi);
      EXPECT_LT((quat::from_error(ude.goal, ude.error) - q).norm(), 3e-7);
      const Vec3 trained = turn * test::random_vector(rng).normalized();
      EXPECT_LT(quat::lift_toward_goal(goal, q, trained, false).error.norm(), turn + 2.0 * kPi) << "never an extra turn";
    }
  }
}

TEST(LiftTowardGoal, TheTrainedGoalGivesTheDemosOwnTurn) {
  std::mt19937 rng(9);
  const Quat goal = axis_angle(0.6, Vec3(1, 1, 0));
  for (double turn : kTrainedTurns) {
    for (int i = 0; i < 10; ++i) {
      const Vec3 trained = turn * test::random_vector(rng).normalized();
      const Quat q0 = quat::from_error(goal, trained);
      for (const Quat& g : {goal, Quat(-goal)}) {
        const quat::GoalLift lift = quat::lift_toward_goal(g, q0, trained, false);
        EXPECT_MATRIX_NEAR(lift.error, trained, 1e-9) << "turn " << turn;
        EXPECT_TRUE(lift.goal == goal) << "the sign exp(-e/2) goal = q0 asks for";
      }
    }
  }
}

TEST(LiftTowardGoal, AGoalAtOrNearTheStartTurnsOnlyTheDemosWholeTurns) {
  std::mt19937 rng(13);
  const Vec3 axis = Vec3(0.2, -0.3, 1.0).normalized();
  for (double turn : kTrainedTurns) {
    const double whole = 2.0 * kPi * std::floor(turn / (2.0 * kPi) + 0.125);
    for (const auto& fx : test::fixtures(5)) {
      const Quat q = fx.q;
      EXPECT_NEAR(quat::lift_toward_goal(q, q, turn * axis, false).error.norm(), whole, 1e-6) << fx.name << ", " << turn;
      EXPECT_NEAR(quat::lift_toward_goal(-q, q, turn * axis, false).error.norm(), whole, 1e-6) << fx.name << ", " << turn;
      for (int i = 0; i < 10; ++i) {
        const double angle = 20.0 * kDeg * (i + 1) / 10.0;
        const Quat goal = quat::mul(quat::exp(0.5 * angle * test::random_vector(rng).normalized()), q);
        const Vec3 e = quat::lift_toward_goal(goal, q, turn * axis, false).error;
        EXPECT_NEAR(e.norm(), whole, angle + 1e-9) << fx.name << ", trained turn " << turn << ", goal " << angle << " rad away";
      }
    }
  }
}

TEST(EdotAt, InvertsOmegaMapBeyondOneTurnAndMatchesFiniteDifferences) {
  const Quat goal = axis_angle(0.2, Vec3(1, 0, 1));
  std::mt19937 rng(11);
  for (double turn : {1.0, 3.0, 7.0, 9.0, 11.0, 14.0}) {
    for (int i = 0; i < 5; ++i) {
      const Vec3 e = turn * test::random_vector(rng).normalized();
      const Vec3 edot = test::random_vector(rng);
      const Vec3 omega = quat::omega_from_edot(e, edot);
      EXPECT_MATRIX_NEAR(quat::edot_at(e, omega), edot, 1e-8) << "|e| = " << turn;
      // omega from finite differences of Q along e + t edot.
      const double h = 1e-6;
      const Quat qp = quat::from_error(goal, e + h * edot), qm = quat::from_error(goal, e - h * edot);
      const Vec3 omega_fd = quat::error(qp, qm) / (2.0 * h);
      EXPECT_MATRIX_NEAR(omega, omega_fd, 1e-6) << "|e| = " << turn;
    }
  }
  EXPECT_GT(quat::turn_shell_distance(Vec3(2.0 * kPi + 0.05, 0, 0)), 0.049);
  EXPECT_LT(quat::turn_shell_distance(Vec3(0, 4.0 * kPi - 0.01, 0)), 0.011);
  EXPECT_EQ(quat::turn_shell_distance(Vec3(1.0, 0, 0)), std::numeric_limits<double>::infinity());
}

// The linearisation ude_stability.hpp starts from: turned sideways by delta
// (perpendicular to n), Q's error 2 log(Qg conj(Q)) moves by
// -(a delta + b n x delta), a = (E/2) cot(E/2), b = E/2; against central
// differences, from near 0 to near a full turn.
TEST(UdeStability, TheErrorAcrossThePathMovesByTheRightJacobiansInverse) {
  const Quat goal = axis_angle(0.4, Vec3(1, -1, 2));
  std::mt19937 rng(5);
  for (double E : {1e-3, 0.5, 2.0, 3.1, kPi, 4.5, 6.0, 6.25}) {
    const Vec3 n = test::random_vector(rng).normalized();
    const Vec3 delta = n.cross(test::random_vector(rng)).normalized();
    const Quat on_path = quat::from_error(goal, E * n);
    const auto error_at = [&](double h) {
      return quat::error_near(goal, quat::mul(quat::exp(0.5 * h * delta), on_path), E * n);
    };
    const double h = 1e-6;
    const Vec3 numeric = (error_at(h) - error_at(-h)) / (2.0 * h);
    const double a = 0.5 * E / std::tan(0.5 * E), b = 0.5 * E;
    SCOPED_TRACE(E);
    EXPECT_MATRIX_NEAR(numeric, Vec3(-(a * delta + b * n.cross(delta))), 1e-7 * (1.0 + std::abs(a)));
  }
}

// The rate is the largest real part of the eigenvalues of the linearised
// system delta'' + alpha g delta' + alpha beta g (a + b n x) delta = 0 on the
// perpendicular plane, 4 x 4 (0 where none is positive).
TEST(UdeStability, TheGrowthRateIsTheLinearisationsLargestEigenvalue) {
  for (double g : {1.0, 0.3})
    for (double alpha : {48.0, 15.0})
      for (double E : {0.2, 2.0, 2.6, 3.5, 5.0, 6.2}) {
        const double beta = alpha / 4.0, a = 0.5 * E / std::tan(0.5 * E), b = 0.5 * E;
        Eigen::Matrix2d stiffness;
        stiffness << a, -b, b, a;  // a + b n x on the basis (u, n x u)
        Eigen::Matrix4d system = Eigen::Matrix4d::Zero();
        system.topRightCorner<2, 2>().setIdentity();
        system.bottomLeftCorner<2, 2>() = -alpha * beta * g * stiffness;
        system.bottomRightCorner<2, 2>() = -alpha * g * Eigen::Matrix2d::Identity();
        const double largest = Eigen::EigenSolver<Eigen::Matrix4d>(system).eigenvalues().real().maxCoeff();
        EXPECT_NEAR(ude_cross_growth_rate(E, alpha, beta, g), std::max(largest, 0.0), 1e-9 * (1.0 + std::abs(largest)))
            << "E " << E << " alpha " << alpha << " gate " << g;
      }
}

// With alpha_z = 4 beta_z the rate turns positive where cot(E/2) = E/8
// (the boundary a = (beta / alpha) b^2 of the roots' stability).
TEST(UdeStability, TheOnsetIsWhereTheRateTurnsPositive) {
  const double onset = ude_cross_growth_onset(48.0, 12.0);
  EXPECT_NEAR(onset, 2.53, 0.005);
  EXPECT_NEAR(1.0 / std::tan(0.5 * onset), onset / 8.0, 1e-9);
  EXPECT_EQ(ude_cross_growth_rate(onset - 1e-6, 48.0, 12.0, 1.0), 0.0);
  EXPECT_GT(ude_cross_growth_rate(onset + 1e-3, 48.0, 12.0, 1.0), 0.0);
  EXPECT_EQ(ude_cross_growth_rate(0.0, 48.0, 12.0, 1.0), 0.0);
  EXPECT_EQ(ude_cross_growth_rate(6.0, 48.0, 12.0, 0.0), 0.0) << "a closed gate holds nothing";
}

// A screwing motion: `turn` radians about n, ending at the goal, with a
// minimum-jerk profile over 1.5 s at 500 Hz, and a small sideways sway
// that vanishes at both ends.
struct Screw {
  Eigen::VectorXd t;
  QuatStack q;
  Quat goal;
  Vec3 n;
};

Screw screw(double turn, double duration = 1.5) {
  Screw s;
  s.n = Vec3(0.2, -0.3, 1.0).normalized();
  s.goal = axis_angle(0.6, Vec3(1, 1, 0));
  const Vec3 side = s.n.cross(Vec3(1, 0, 0)).normalized();
  const int samples = static_cast<int>(duration * 500) + 1;
  s.t = Eigen::VectorXd::LinSpaced(samples, 0.0, duration);
  s.q.resize(samples, 4);
  for (int k = 0; k < samples; ++k) {
    const double u = s.t[k] / duration;
    const double left = 1.0 - u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    const Vec3 e = turn * left * s.n + 0.3 * std::sin(kPi * u) * std::sin(kPi * u) * side;
    s.q.row(k) = quat::from_error(s.goal, e).transpose();
  }
  return s;
}

// The turn of a trajectory about n: the integral of omega . n.
double turned_about(const OrientationTrajectory& tr, const Vec3& n) {
  double sum = 0.0;
  for (Eigen::Index k = 1; k < tr.t.size(); ++k)
    sum += 0.5 * (tr.omega.row(k) + tr.omega.row(k - 1)).dot(n.transpose()) * (tr.t[k] - tr.t[k - 1]);
  return sum;
}

// The same of the demo's samples: the sum of the interval rotations about n.
double turned_about(const Screw& demo) {
  double sum = 0.0;
  for (Eigen::Index k = 1; k < demo.t.size(); ++k)
    sum += quat::error(demo.q.row(k).transpose(), demo.q.row(k - 1).transpose()).dot(demo.n);
  return sum;
}

// The angle turned along a trajectory: the integral of |omega|.
double angle_turned(const OrientationTrajectory& tr) {
  double sum = 0.0;
  for (Eigen::Index k = 1; k < tr.t.size(); ++k)
    sum += 0.5 * (tr.omega.row(k).norm() + tr.omega.row(k - 1).norm()) * (tr.t[k] - tr.t[k - 1]);
  return sum;
}

double largest_deviation(const OrientationTrajectory& tr, const Screw& demo) {
  double worst = 0.0;
  for (Eigen::Index k = 0; k < demo.t.size(); ++k) {
    const Eigen::Index i = std::min<Eigen::Index>(tr.t.size() - 1, std::lround(demo.t[k] / (tr.t[1] - tr.t[0])));
    const Quat a = tr.q.row(i).transpose(), b = demo.q.row(k).transpose();
    worst = std::max(worst, quat::error(quat::same_hemisphere(a, b), b).norm());
  }
  return worst;
}

class Turns : public ::testing::TestWithParam<double> {};

TEST_P(Turns, TheErrorFormulationFollowsTheDemoTheWholeWay) {
  const double turn = GetParam();
  const Screw demo = screw(turn);
  OrientationDMP dmp(50);
  dmp.fit(demo.t, demo.q);
  EXPECT_NEAR(dmp.model().e0.dot(demo.n), turn, 1e-6) << "the model keeps the start's whole turns";
  EXPECT_TRUE(dmp.model().weights.allFinite());
  EXPECT_LT(dmp.model().weights.cwiseAbs().maxCoeff(), 1e5);
  const OrientationTrajectory tr = dmp.rollout(1e-3);
  EXPECT_LT(largest_deviation(tr, demo), 0.02);
  EXPECT_NEAR(turned_about(tr, demo.n), turned_about(demo), 0.01) << "it turns the demo's way, all of it";
  EXPECT_NEAR(turned_about(demo), turn, 0.05);
  const Quat end = tr.q.row(tr.t.size() - 1).transpose();
  EXPECT_LT(quat::error(quat::same_hemisphere(demo.goal, end), end).norm(), 1e-3);
}

TEST_P(Turns, UdeRefusesAFullTurnAndNamesTheLimit) {
  const Screw demo = screw(GetParam());
  OrientationDMP dmp(50, Gains{}, Formulation::Ude);
  try {
    dmp.fit(demo.t, demo.q);
    FAIL() << "a full turn was accepted";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.argument(), "q");
    EXPECT_NE(what.find("full turn"), std::string::npos) << what;
    EXPECT_NE(what.find("formulation='error'"), std::string::npos) << what;
  }
  EXPECT_FALSE(dmp.trained()) << "nothing was kept";
}

TEST_P(Turns, ANewGoalKeepsTheDemosNumberOfTurns) {
  const double turn = GetParam();
  const Screw demo = screw(turn);
  OrientationDMP dmp(50);
  dmp.fit(demo.t, demo.q);
  for (double extra : {0.2, -0.3}) {  // further or less far about the screw axis
    const Quat goal = quat::mul(quat::exp(0.5 * extra * demo.n), demo.goal);
    OrientationStart start;
    start.goal = goal;
    const OrientationTrajectory tr = dmp.rollout(1e-3, std::nullopt, start);
    EXPECT_NEAR(turned_about(tr, demo.n), turned_about(demo) + extra, 0.02);
    const Quat end = tr.q.row(tr.t.size() - 1).transpose();
    EXPECT_LT(quat::error(quat::same_hemisphere(goal, end), end).norm(), 2e-3);
  }
  // A goal rotated sideways: the lifts of a rotation lie along its own axis,
  // so the screw axis swings toward the composite rotation's (the most at
  // whole turns, where q0 = +-goal leaves it undefined); the turns are kept.
  const Quat goal = quat::mul(quat::exp(0.5 * 0.1 * demo.n.cross(Vec3(0, 1, 0)).normalized()), demo.goal);
  OrientationStart start;
  start.goal = goal;
  dmp.reset(start);
  EXPECT_NEAR(dmp.system().error(dmp.state()).norm(), turn, 0.1 + 1e-9);
  const OrientationTrajectory tr = dmp.rollout(1e-3, std::nullopt, start);
  EXPECT_GT(angle_turned(tr), turn - 0.1);
  const Quat end = tr.q.row(tr.t.size() - 1).transpose();
  EXPECT_LT(quat::error(quat::same_hemisphere(goal, end), end).norm(), 2e-3);
}

TEST_P(Turns, AGoalSwitchMidMotionKeepsTheRemainingTurns) {
  const double turn = GetParam();
  const Screw demo = screw(turn);
  OrientationDMP dmp(50);
  dmp.fit(demo.t, demo.q);
  const Quat goal = quat::mul(quat::exp(0.5 * 0.25 * demo.n), demo.goal);
  for (double filter_gain : {0.0, 20.0}) {
    const OrientationTrajectory tr =
        dmp.rollout(1e-3, 2.5, OrientationStart{}, OrientationDMP::Switch{0.3, goal, filter_gain});
    EXPECT_NEAR(turned_about(tr, demo.n), turned_about(demo) + 0.25, 0.03) << "filter gain " << filter_gain;
    double jump = 0.0;
    for (Eigen::Index k = 1; k < tr.t.size(); ++k) jump = std::max(jump, (tr.omega.row(k) - tr.omega.row(k - 1)).norm());
    EXPECT_LT(jump, 0.2) << "omega stays continuous across the switch";
  }
}

TEST_P(Turns, TheTurnsSurviveSaveAndLoad) {
  const Screw demo = screw(GetParam());
  OrientationDMP dmp(50);
  dmp.fit(demo.t, demo.q);
  const OrientationDMP loaded = std::get<OrientationDMP>(dmp_from_json(to_json(dmp)));
  EXPECT_TRUE((loaded.model().e0.array() == dmp.model().e0.array()).all());
  OrientationDMP a = dmp, b = loaded;
  EXPECT_TRUE((a.rollout(1e-3).q.array() == b.rollout(1e-3).q.array()).all());
}

// The runs to the demo's own start as the goal, of either sign: no motion
// asked for beyond the demo's whole turns.
std::vector<OrientationTrajectory> runs_to_the_start(OrientationDMP& dmp, const Screw& demo) {
  const Quat q0 = demo.q.row(0).transpose();
  std::vector<OrientationTrajectory> out;
  for (const Quat& goal : {q0, Quat(-q0)}) {
    OrientationStart start;
    start.goal = goal;
    out.push_back(dmp.rollout(1e-3, std::nullopt, start));
  }
  return out;
}

double whole_turns_of(double turn) { return 2.0 * kPi * std::floor(turn / (2.0 * kPi) + 0.125); }

TEST_P(Turns, AGoalAtTheStartTurnsTheDemosWholeTurnsAndNoMore) {
  const Screw demo = screw(GetParam());
  OrientationDMP dmp(50);
  dmp.fit(demo.t, demo.q);
  const Quat q0 = demo.q.row(0).transpose();
  for (const OrientationTrajectory& tr : runs_to_the_start(dmp, demo)) {
    EXPECT_NEAR(angle_turned(tr), whole_turns_of(GetParam()), 0.15);
    const Quat end = tr.q.row(tr.t.size() - 1).transpose();
    EXPECT_LT(quat::error(quat::same_hemisphere(q0, end), end).norm(), 2e-3);
  }
}

INSTANTIATE_TEST_SUITE_P(Screwing, Turns, ::testing::Values(360.0 * kDeg, 370.0 * kDeg, 720.0 * kDeg),
                         [](const auto& info) { return std::to_string(std::lround(info.param / kDeg)) + "deg"; });

// A goal at the start of a demo short of a full turn asks for no motion and
// gets none; a goal a little away, a little motion (the hemisphere of the
// trained goal once added a whole turn here: 7-29 rad on a 204 degree demo).
TEST(Turns, AGoalAtOrNearTheStartOfADemoShortOfATurnMovesLittle) {
  std::mt19937 rng(17);
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (double degrees : {60.0, 150.0, 200.0, 300.0}) {
      if (f == Formulation::Ude && degrees > 200.0) continue;  // refused (below)
      const Screw demo = screw(degrees * kDeg);
      OrientationDMP dmp(50, Gains{}, f);
      dmp.fit(demo.t, demo.q);
      const Quat q0 = demo.q.row(0).transpose();
      SCOPED_TRACE((f == Formulation::Ude ? "Ude, " : "error, ") + std::to_string(degrees) + " degrees");
      for (const Quat& goal : {q0, Quat(-q0)}) {
        OrientationStart start;
        start.goal = goal;
        EXPECT_LT(angle_turned(dmp.rollout(1e-3, std::nullopt, start)), 1e-9) << "no motion asked, none made";
      }
      for (double angle : {2.0 * kDeg, 10.0 * kDeg}) {
        const Quat goal = quat::mul(quat::exp(0.5 * angle * test::random_vector(rng).normalized()), q0);
        OrientationStart start;
        start.goal = goal;
        const OrientationTrajectory tr = dmp.rollout(1e-3, std::nullopt, start);
        EXPECT_LT(angle_turned(tr), 8.0 * angle) << "a goal " << angle / kDeg << " degrees away";
        const Quat end = tr.q.row(tr.t.size() - 1).transpose();
        EXPECT_LT(quat::error(quat::same_hemisphere(goal, end), end).norm(), 2e-3);
      }
    }
  }
}

// Short of a full turn, Ude's (8) is unstable across its path where |e_Q| is
// large (ude_stability.hpp): it follows a 200 degree screw, but a 300 degree
// one it leaves by more than a radian, and that fit is refused unless the
// check is turned off.
TEST(Turns, UdeFollowsAScrewItsCheckAcceptsAndNotOneItRefuses) {
  const Screw accepted = screw(200.0 * kDeg);
  OrientationDMP ude(50, Gains{}, Formulation::Ude);
  ude.fit(accepted.t, accepted.q);
  EXPECT_LT(largest_deviation(ude.rollout(1e-3), accepted), 0.01);

  const Screw refused = screw(300.0 * kDeg);
  try {
    ude.fit(refused.t, refused.q);
    FAIL() << "a demo (8) leaves was accepted";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.argument(), "q");
    EXPECT_NE(what.find("amplify a deviation across its path"), std::string::npos) << what;
    EXPECT_NE(what.find("2.53 rad"), std::string::npos) << what;
    EXPECT_NE(what.find("formulation='error'"), std::string::npos) << what;
  }
  EXPECT_NEAR(ude.model().e0.dot(accepted.n), 200.0 * kDeg, 1e-6) << "a refused fit keeps the model";

  FitOptions unchecked;
  unchecked.ude_max_amplification = std::numeric_limits<double>::infinity();
  unchecked.ude_max_deviation = std::numeric_limits<double>::infinity();
  ude.fit(refused.t, refused.q, unchecked);
  EXPECT_GT(largest_deviation(ude.rollout(1e-3), refused), 1.0) << "what the check keeps from being used";
  OrientationDMP error(50);
  error.fit(refused.t, refused.q);
  EXPECT_LT(largest_deviation(error.rollout(1e-3), refused), 0.01);
}

// A demo held `held` from its goal about n for 0.8 s, then brought there
// (minimum jerk), with `noise` rad of recording noise per sample.
Screw held_demo(double held, double noise, unsigned seed) {
  Screw s;
  s.n = Vec3(0.2, -0.3, 1.0).normalized();
  s.goal = axis_angle(0.6, Vec3(1, 1, 0));
  s.t = Eigen::VectorXd::LinSpaced(801, 0.0, 1.6);
  s.q.resize(801, 4);
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, noise);
  for (int k = 0; k < 801; ++k) {
    const double u = std::clamp((s.t[k] - 0.8) / 0.8, 0.0, 1.0);
    const Vec3 e = held * (1.0 - u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)) * s.n +
                   Vec3(normal(rng), normal(rng), normal(rng));
    s.q.row(k) = quat::from_error(s.goal, e).transpose();
  }
  return s;
}

// Held near half a turn, (8) amplifies the recording's noise 12-37-fold
// (under ude_max_amplification), and how far its own run then goes depends
// on the noise drawn: the fit refuses exactly the demos that run leaves by
// more than ude_max_deviation, naming the deviation; every model it accepts
// follows its demo within the limit.
TEST(Turns, UdeRefusesTheNoisyDemosItsOwnRunLeaves) {
  int refused = 0, accepted = 0;
  for (const auto& [held, noise] : {std::pair{160.0, 3e-3}, std::pair{170.0, 3e-3}, std::pair{175.0, 1e-3},
                                    std::pair{180.0, 1e-3}, std::pair{180.0, 3e-3}})
    for (unsigned seed = 0; seed < 4; ++seed) {
      const Screw demo = held_demo(held * kDeg, noise, seed);
      OrientationDMP ude(50, Gains{}, Formulation::Ude);
      FitOptions unchecked;
      unchecked.ude_max_deviation = std::numeric_limits<double>::infinity();
      ude.fit(demo.t, demo.q, unchecked);
      const double deviation = largest_deviation(ude.rollout(1e-3), demo);
      try {
        ude.fit(demo.t, demo.q);
        ++accepted;
        EXPECT_LE(deviation, 0.5) << held << " deg, seed " << seed;
      } catch (const InvalidArgument& e) {
        ++refused;
        EXPECT_GT(deviation, 0.5 - 0.02) << held << " deg, seed " << seed;  // the check's run and this one: 1 ms apart at most
        EXPECT_EQ(e.argument(), "q");
        EXPECT_NE(std::string(e.what()).find("leaves this demo by"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("ude_max_deviation = 0.5 rad"), std::string::npos) << e.what();
      }
    }
  EXPECT_GT(refused, 4);
  EXPECT_GT(accepted, 4);
  FitOptions bad;
  for (double limit : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    bad.ude_max_deviation = limit;
    try {
      bad.validate();
      ADD_FAILURE() << "ude_max_deviation " << limit << " was accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), "ude_max_deviation");
    }
  }
}

TEST(Turns, TheAmplificationLimitMustBeAtLeastOne) {
  const Screw demo = screw(100.0 * kDeg);
  OrientationDMP ude(20, Gains{}, Formulation::Ude);
  for (double limit : {0.5, std::numeric_limits<double>::quiet_NaN()}) {
    FitOptions options;
    options.ude_max_amplification = limit;
    try {
      ude.fit(demo.t, demo.q, options);
      FAIL() << limit;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.argument(), "ude_max_amplification");
    }
  }
}

// A screw recorded by hand: `turn` about an axis that wobbles off n by
// `wobble` (three precessions), integrated from its angular velocity,
// minimum jerk. Its e_Q, unwrapped sample by sample, turns back near the
// shells |e_Q| = 2 pi k: the turns are in its path, not in e0.
Screw wobbling_screw(double turn, double wobble, double duration = 1.5) {
  Screw s;
  s.n = Vec3(0.2, -0.3, 1.0).normalized();
  const Vec3 u = s.n.cross(Vec3(1, 0, 0)).normalized(), v = s.n.cross(u);
  const int samples = static_cast<int>(duration * 500) + 1;
  s.t = Eigen::VectorXd::LinSpaced(samples, 0.0, duration);
  s.q.resize(samples, 4);
  const auto omega = [&](double t) {
    const double p = t / duration, speed = turn * 30.0 * p * p * (1.0 - p) * (1.0 - p) / duration;
    const double phase = 6.0 * kPi * p;
    return Vec3(speed * (std::cos(wobble) * s.n + std::sin(wobble) * (std::cos(phase) * u + std::sin(phase) * v)));
  };
  Quat q = axis_angle(0.6, Vec3(1, 1, 0));
  s.q.row(0) = q.transpose();
  for (int k = 0; k + 1 < samples; ++k) {
    q = quat::integrate(q, 0.5 * (omega(s.t[k]) + omega(s.t[k + 1])), s.t[k + 1] - s.t[k]);
    s.q.row(k + 1) = q.transpose();
  }
  s.goal = q;
  return s;
}

double peak_speed(const OrientationTrajectory& tr) { return tr.omega.rowwise().norm().maxCoeff(); }

Quat last(const OrientationTrajectory& tr) { return tr.q.row(tr.t.size() - 1).transpose(); }

double angle_between(const Quat& a, const Quat& b) { return quat::error(quat::same_hemisphere(a, b), b).norm(); }

TEST(TurnsInPath, AScrewAboutAFixedAxisHoldsItsTurnsInE0) {
  for (double turn : {200.0 * kDeg, 360.0 * kDeg, 370.0 * kDeg, 720.0 * kDeg}) {
    const Screw demo = screw(turn);
    OrientationDMP dmp(50);
    dmp.fit(demo.t, demo.q);
    const OrientationModel& m = dmp.model();
    // The sum of the intervals' rotations is not the log of their product:
    // under the sway it leans off e0 by a few degrees.
    EXPECT_LT(std::acos(m.e0.dot(m.path_turn) / (m.e0.norm() * m.path_turn.norm())), 12.0 * kDeg) << turn / kDeg;
    EXPECT_NEAR(m.path_turn.norm(), turn, 0.05 * turn) << turn / kDeg;
    EXPECT_FALSE(m.turns_in_path()) << turn / kDeg;
  }
}

TEST(TurnsInPath, AWobblingScrewHoldsThemInItsPath) {
  for (double turn : {365.0 * kDeg, 540.0 * kDeg, 720.0 * kDeg, 1080.0 * kDeg})
    for (double wobble : {3.0 * kDeg, 8.0 * kDeg}) {
      const Screw demo = wobbling_screw(turn, wobble);
      OrientationDMP dmp(50);
      dmp.fit(demo.t, demo.q);
      const OrientationModel& m = dmp.model();
      EXPECT_NEAR(m.path_turn.norm(), turn * std::cos(wobble), 0.01 * turn) << turn / kDeg;
      EXPECT_GT(m.path_turn.normalized().dot(demo.n), 0.999);
      EXPECT_TRUE(m.turns_in_path()) << turn / kDeg << " deg, |e0| " << m.e0.norm() / kDeg;
      OrientationDMP ude(50, Gains{}, Formulation::Ude);
      try {
        ude.fit(demo.t, demo.q);
        ADD_FAILURE() << "Ude accepted a demo past a full turn along its path";
      } catch (const InvalidArgument& e) {
        EXPECT_NE(std::string(e.what()).find("along its path"), std::string::npos) << e.what();
      }
    }
}

TEST(SweepToward, TheShortestRotationUnlessTheGoalIsWellBehind) {
  const Vec3 n = Vec3(0.2, -0.3, 1.0).normalized();
  const Quat from = axis_angle(0.6, Vec3(1, 1, 0));
  const auto sweep = [&](double about, const Vec3& path_turn) {
    return sweep_toward(quat::mul(quat::exp(0.5 * about * n), from), from, path_turn, true).dot(n);
  };
  // A demo of 720 degrees: the goal's rotation either way is the shortest.
  EXPECT_NEAR(sweep(170.0 * kDeg, 720.0 * kDeg * n), 170.0 * kDeg, 1e-9);
  EXPECT_NEAR(sweep(-170.0 * kDeg, 720.0 * kDeg * n), -170.0 * kDeg, 1e-9);
  // 540 degrees: the window is centred 45 degrees short of the demo's turn,
  // so a goal 170 degrees on is reached turning back 190.
  EXPECT_NEAR(sweep(170.0 * kDeg, 540.0 * kDeg * n), -190.0 * kDeg, 1e-9);
  EXPECT_NEAR(sweep(100.0 * kDeg, 540.0 * kDeg * n), 100.0 * kDeg, 1e-9);
  // Sideways the turn about the path's axis is the same either way: the shortest.
  const Vec3 side = n.cross(Vec3(1, 0, 0)).normalized();
  const Quat aside = quat::mul(quat::exp(0.5 * 2.0 * side), from);
  EXPECT_MATRIX_NEAR(sweep_toward(aside, from, 540.0 * kDeg * n, true), Vec3(2.0 * side), 1e-9);
  // Either sign of the goal, the same sweep; align_goal false keeps the sign.
  EXPECT_MATRIX_NEAR(sweep_toward(Quat(-aside), from, 540.0 * kDeg * n, true), Vec3(2.0 * side), 1e-9);
  EXPECT_NEAR(sweep_toward(Quat(-aside), from, 540.0 * kDeg * n, false).norm(), 2.0 * kPi - 2.0, 1e-9);
}

class WobblingScrew : public ::testing::TestWithParam<double> {};

TEST_P(WobblingScrew, IsFollowedToItsOwnGoalBitForBitWithTheTrainedPair) {
  const Screw demo = wobbling_screw(GetParam(), 5.0 * kDeg);
  OrientationDMP dmp(150);
  dmp.fit(demo.t, demo.q);
  const OrientationTrajectory plain = dmp.rollout(1e-3);
  EXPECT_LT(largest_deviation(plain, demo), 0.01);
  for (const Quat& goal : {dmp.model().goal, Quat(-dmp.model().goal)}) {
    OrientationStart start;
    start.goal = goal;
    start.q0 = dmp.model().q0;
    EXPECT_TRUE((dmp.rollout(1e-3, std::nullopt, start).q.array() == plain.q.array()).all());
  }
}

TEST_P(WobblingScrew, ANewGoalTurnsTheDemosTurnsAndTheGoalsRotation) {
  const Screw demo = wobbling_screw(GetParam(), 5.0 * kDeg);
  OrientationDMP dmp(150);
  dmp.fit(demo.t, demo.q);
  const double peak = peak_speed(dmp.rollout(1e-3));
  for (double about : {-90.0, -30.0, 30.0, 90.0}) {
    const Quat goal = quat::mul(quat::exp(0.5 * about * kDeg * demo.n), demo.goal);
    OrientationStart start;
    start.goal = goal;
    const OrientationTrajectory tr = dmp.rollout(1e-3, std::nullopt, start);
    EXPECT_NEAR(turned_about(tr, demo.n), turned_about(demo) + about * kDeg, 20.0 * kDeg) << about;
    EXPECT_LT(angle_turned(tr), std::abs(turned_about(demo) + about * kDeg) + 0.1 * GetParam()) << about;
    EXPECT_LT(peak_speed(tr), 1.3 * peak * (1.0 + std::abs(about) * kDeg / GetParam())) << about;
    EXPECT_LT(angle_between(goal, last(tr)), 1e-4) << about;
  }
  // A goal tilted sideways and a new start: reached from there, the turns kept.
  const Vec3 side = demo.n.cross(Vec3(1, 0, 0)).normalized();
  OrientationStart start;
  start.goal = Quat(quat::mul(quat::exp(0.5 * 0.5 * side), demo.goal));
  start.q0 = Quat(quat::mul(quat::exp(-0.5 * 0.3 * side), demo.q.row(0).transpose()));
  const OrientationTrajectory tr = dmp.rollout(1e-3, std::nullopt, start);
  EXPECT_LT(angle_between(*start.q0, Quat(tr.q.row(0).transpose())), 1e-12);
  EXPECT_LT(angle_between(*start.goal, last(tr)), 1e-4);
  EXPECT_NEAR(turned_about(tr, demo.n), turned_about(demo), 0.1 * GetParam());
  EXPECT_LT(peak_speed(tr), 1.3 * peak);
}

TEST_P(WobblingScrew, AGoalAtTheStartTurnsThePathsWholeTurns) {
  const Screw demo = wobbling_screw(GetParam(), 5.0 * kDeg);
  OrientationDMP dmp(150);
  dmp.fit(demo.t, demo.q);
  const double whole = whole_turns_of(GetParam());
  const Quat q0 = demo.q.row(0).transpose();
  for (const OrientationTrajectory& tr : runs_to_the_start(dmp, demo)) {
    EXPECT_NEAR(angle_turned(tr), whole, 0.06 * whole);
    EXPECT_NEAR(std::abs(turned_about(tr, demo.n)), whole, 0.1 * whole);
    EXPECT_LT(angle_between(q0, last(tr)), 1e-4);
  }
}

TEST_P(WobblingScrew, TheSampleIsTheDerivativeOfTheSweptRun) {
  const Screw demo = wobbling_screw(GetParam(), 5.0 * kDeg);
  OrientationDMP dmp(150);
  dmp.fit(demo.t, demo.q);
  OrientationStart start;
  start.goal = Quat(quat::mul(quat::exp(0.5 * 1.2 * demo.n.cross(Vec3(0, 1, 0)).normalized()), demo.goal));
  for (Stop stop : {Stop::None, Stop::Tau}) {
    Modulation m;
    m.stop = stop;
    m.stop_gain = stop == Stop::None ? 0.0 : 30.0;
    dmp.set_modulation(m);
    dmp.reset(start);
    const double h = 1e-5;
    const Quat held = axis_angle(0.3, Vec3(0, 1, 0));
    OrientationInput in;
    if (stop != Stop::None) in.q_robot = &held;
    std::vector<OrientationSample> run;
    for (int k = 0; k < 60000; ++k) {
      dmp.step(h, in);
      if (k % 5000 < 3) run.push_back(dmp.sample());
    }
    double worst_omega = 0.0, worst_domega = 0.0;
    for (size_t i = 0; i + 2 < run.size(); i += 3) {
      const Vec3 omega = quat::error(run[i + 2].q, run[i].q) / (2.0 * h);
      const Vec3 domega = (run[i + 2].omega - run[i].omega) / (2.0 * h);
      worst_omega = std::max(worst_omega, (omega - run[i + 1].omega).norm() / (1.0 + run[i + 1].omega.norm()));
      worst_domega = std::max(worst_domega, (domega - run[i + 1].domega).norm() / (1.0 + run[i + 1].domega.norm()));
    }
    EXPECT_LT(worst_omega, 1e-6) << static_cast<int>(stop);
    EXPECT_LT(worst_domega, 1e-4) << static_cast<int>(stop);
  }
}

TEST_P(WobblingScrew, AGoalSwitchDuringTheSweepKeepsOmega) {
  const Screw demo = wobbling_screw(GetParam(), 5.0 * kDeg);
  OrientationDMP dmp(150);
  dmp.fit(demo.t, demo.q);
  const Quat first = quat::mul(quat::exp(0.5 * 0.5 * demo.n), demo.goal);
  const Quat second = quat::mul(quat::exp(-0.5 * 0.4 * demo.n), demo.goal);
  OrientationStart start;
  start.goal = first;
  const double peak = peak_speed(dmp.rollout(1e-3, 3.0, start));
  for (double filter_gain : {0.0, 10.0}) {
    dmp.reset(start);
    for (int k = 0; k < 500; ++k) dmp.step(1e-3);
    const OrientationSample before = dmp.sample();
    dmp.set_goal(second, filter_gain);
    EXPECT_LT(angle_between(before.q, dmp.sample().q), 1e-12) << "filter gain " << filter_gain;
    EXPECT_LT((dmp.sample().omega - before.omega).norm(), 1e-9) << "filter gain " << filter_gain;
    double fastest = 0.0;
    for (int k = 0; k < 2500; ++k) fastest = std::max(fastest, dmp.step(1e-3).omega.norm());
    EXPECT_LT(fastest, 1.3 * peak) << "filter gain " << filter_gain;
    EXPECT_LT(angle_between(second, dmp.sample().q), 1e-3) << "filter gain " << filter_gain;
  }
}

TEST_P(WobblingScrew, ViaPointsAreRefusedWhereTheRunSweepsItsGoal) {
  const Screw demo = wobbling_screw(GetParam(), 5.0 * kDeg);
  OrientationDMP dmp(60);
  dmp.fit(demo.t, demo.q);
  dmp.reset();
  const OrientationTrajectory plain = dmp.rollout(1e-3);
  ViaPoint point;
  point.time = 0.5;
  point.q = Quat(plain.q.row(500).transpose());
  dmp.set_via_points({point});
  OrientationStart start;
  start.goal = Quat(quat::mul(quat::exp(0.5 * 0.5 * demo.n), demo.goal));
  EXPECT_THROW(dmp.reset(start), InvalidArgument);
  dmp.set_via_points({});
  dmp.reset(start);
  EXPECT_THROW(dmp.set_via_points({point}), InvalidArgument);
}

INSTANTIATE_TEST_SUITE_P(Screwing, WobblingScrew, ::testing::Values(365.0 * kDeg, 540.0 * kDeg, 720.0 * kDeg),
                         [](const auto& info) { return std::to_string(std::lround(info.param / kDeg)) + "deg"; });

// A start a whole turn from the goal (|e_Q| = 2 pi, where J_r^-1 of (22) is
// singular) cannot take an omega0 across the turn's axis: e_Q would need an
// unbounded rate. Refused, naming omega0, and the DMP keeps its run; at rest
// it starts there.
TEST(Turns, AnOmega0AcrossTheAxisAtAWholeTurnIsRefused) {
  const Screw demo = screw(360.0 * kDeg);
  OrientationDMP dmp(20);
  dmp.fit(demo.t, demo.q);
  ASSERT_NEAR(dmp.model().e0.norm(), 2.0 * kPi, 1e-12);
  for (int k = 0; k < 100; ++k) dmp.step(1e-3);
  OrientationDMP untouched = dmp;
  OrientationStart start;
  start.omega0 = 0.5 * demo.n.cross(Vec3(1, 0, 0)).normalized();
  try {
    dmp.reset(start);
    ADD_FAILURE() << "an omega0 across the axis at a whole turn was taken";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "omega0") << e.what();
  }
  EXPECT_EQ(dmp.step(1e-3).q, untouched.step(1e-3).q);
  start.omega0 = Vec3::Zero();
  dmp.reset(start);
  EXPECT_EQ(dmp.sample().omega, Vec3::Zero());
}

TEST(Turns, AModelWhoseE0DoesNotTurnGoalIntoQ0IsRefused) {
  const Screw demo = screw(370.0 * kDeg);
  OrientationDMP dmp(20);
  dmp.fit(demo.t, demo.q);
  OrientationModel m = dmp.model();
  m.e0 += 2.0 * kPi * demo.n;  // a rotation of a whole turn: the same rotation, not the same quaternion
  OrientationDMP other(20);
  EXPECT_THROW(other.set_model(m), InvalidArgument);
  m = dmp.model();
  m.formulation = Formulation::Ude;
  EXPECT_THROW(other.set_model(m), InvalidArgument);
}

}  // namespace
}  // namespace qdmp
