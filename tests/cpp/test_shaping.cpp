// Shaping a run online (shaping.hpp, via_points.hpp): obstacles, cones,
// velocity limits and via-points, through the C++ API.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "helpers.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/io/model_json.hpp"
#include "qdmp/io/scene_json.hpp"

using namespace qdmp;

namespace {

Quat rotation(double angle, const Vec3& axis) {
  const Vec3 n = axis.normalized();
  return Quat(std::cos(0.5 * angle), std::sin(0.5 * angle) * n.x(), std::sin(0.5 * angle) * n.y(),
              std::sin(0.5 * angle) * n.z());
}

double min_jerk(double s) { return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s); }

// A 1 s demo from rest to rest: a straight line from `from` to `to` with a
// sideways bump of `bump` (m) along `side`.
struct Line {
  Vec3 from = Vec3::Zero(), to = Vec3(0.5, 0.0, 0.0), side = Vec3::UnitY();
  double bump = 0.0;
};
void line_demo(const Line& line, Eigen::VectorXd& t, RowMatrix& y, int n = 501) {
  t = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  y.resize(n, 3);
  for (int k = 0; k < n; ++k) {
    const double m = min_jerk(t[k]);
    y.row(k) = (line.from + m * (line.to - line.from) + line.bump * std::pow(std::sin(kPi * m), 2) * line.side).transpose();
  }
}

PositionDMP position_dmp(const Line& line) {
  Eigen::VectorXd t;
  RowMatrix y;
  line_demo(line, t, y);
  PositionDMP dmp;
  dmp.fit(t, y);
  return dmp;
}

// The smallest level of the obstacle's inflated volume along the run (> 0: outside).
double closest_level(const PositionTrajectory& run, const Obstacle& o) {
  const ObstacleField field(o, 0);
  double closest = 1e300;
  for (Eigen::Index k = 0; k < run.y.rows(); ++k) closest = std::min(closest, field.level(run.y.row(k).transpose()));
  return closest;
}

double goal_miss(const PositionTrajectory& run, const Vec3& goal) {
  return (Vec3(run.y.bottomRows<1>().transpose()) - goal).norm();
}

// The distance of point p from the polyline through the rows of `path`.
double distance_to_path(const Eigen::VectorXd& p, const RowMatrix& path) {
  double best = 1e300;
  for (Eigen::Index k = 0; k + 1 < path.rows(); ++k) {
    const Eigen::VectorXd a = path.row(k).transpose(), b = path.row(k + 1).transpose();
    const double length2 = (b - a).squaredNorm();
    const double s = length2 > 0.0 ? std::clamp((p - a).dot(b - a) / length2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + s * (b - a) - p).norm());
  }
  return best;
}

}  // namespace

namespace {

// A 1 s orientation demo from rest to rest: the tool's z axis turns from
// world z by `start` to `goal` about x, with a bump of `bump` about y in the
// middle.
void cone_demo(double start, double goal, double bump, Eigen::VectorXd& t, QuatStack& q, int n = 501) {
  t = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  q.resize(n, 4);
  for (int k = 0; k < n; ++k) {
    const double m = min_jerk(t[k]);
    q.row(k) = quat::mul(rotation(bump * std::pow(std::sin(kPi * m), 2), Vec3::UnitY()),
                         rotation(start + m * (goal - start), Vec3::UnitX()))
                   .transpose();
  }
}

// An orientation DMP fitted to cone_demo's 1.5 rad turn about x with a
// 0.6 rad bump about y.
OrientationDMP bumped_turn_dmp(Formulation formulation, Eigen::VectorXd& t, QuatStack& q) {
  cone_demo(0.0, 1.5, 0.6, t, q);
  OrientationDMP dmp(60, Gains{}, formulation);
  dmp.fit(t, q);
  return dmp;
}
OrientationDMP bumped_turn_dmp(Formulation formulation) {
  Eigen::VectorXd t;
  QuatStack q;
  return bumped_turn_dmp(formulation, t, q);
}

double axis_angle_from_z(const Quat& q) {
  const Vec3 a = quat::to_rotation_matrix(q) * Vec3::UnitZ();
  return std::atan2(a.cross(Vec3::UnitZ()).norm(), a.z());
}

double widest(const QuatStack& q) {
  double out = 0.0;
  for (Eigen::Index k = 0; k < q.rows(); ++k) out = std::max(out, axis_angle_from_z(q.row(k).transpose()));
  return out;
}

}  // namespace

// ---- Obstacles -------------------------------------------------------------

namespace {
struct ObstacleCase {
  const char* name;
  Line line;
  Obstacle obstacle;
};
}  // namespace

std::vector<ObstacleCase> obstacle_cases() {
  std::vector<ObstacleCase> cases;
  cases.push_back({"sphere head-on", Line{}, Obstacle::sphere(Vec3(0.25, 0.0, 0.0), 0.05)});
  cases.push_back({"sphere off-centre", Line{}, Obstacle::sphere(Vec3(0.3, 0.02, -0.01), 0.08)});
  Line curved;
  curved.bump = 0.1;
  cases.push_back({"sphere on a curved path", curved, Obstacle::sphere(Vec3(0.25, 0.1, 0.0), 0.04, 0.02)});
  // The start 3 mm and 1 mm outside the inflated volume, the path into it.
  cases.push_back({"sphere at the start", Line{}, Obstacle::sphere(Vec3(0.063, 0.0, 0.0), 0.05)});
  cases.push_back({"sphere beside the start", Line{}, Obstacle::sphere(Vec3(0.04, 0.046, 0.0), 0.05)});
  Obstacle box;
  box.center = Vec3(0.25, 0.0, 0.0);
  box.radii = Vec3(0.04, 0.08, 0.03);
  box.exponents = Vec3(8.0, 8.0, 4.0);
  box.orientation = rotation(0.6, Vec3(1.0, 2.0, 0.5));
  cases.push_back({"rotated superquadric", Line{}, box});
  Obstacle ellipsoid = box;
  ellipsoid.center = Vec3(0.25, 0.09, 0.0);
  ellipsoid.exponents = Vec3::Constant(2.0);
  ellipsoid.margin = 0.0;
  cases.push_back({"ellipsoid without margin", curved, ellipsoid});
  Line diagonal;
  diagonal.from = Vec3(0.1, -0.2, 0.3);
  diagonal.to = Vec3(-0.3, 0.3, 0.1);
  cases.push_back({"diagonal line", diagonal, Obstacle::sphere(Vec3(-0.1, 0.05, 0.2), 0.06, 0.01, 0.15, 10.0)});
  return cases;
}

TEST(Obstacles, TheRunStaysOutsideTheInflatedVolumeAndReachesItsGoal) {
  for (const ObstacleCase& c : obstacle_cases()) {
    SCOPED_TRACE(c.name);
    PositionDMP dmp = position_dmp(c.line);
    const PositionTrajectory free = dmp.rollout(0.001, 3.0);
    ASSERT_LT(closest_level(free, c.obstacle), 0.0) << "the demo must pass through the obstacle";
    dmp.set_obstacles({c.obstacle});
    const PositionTrajectory run = dmp.rollout(0.001, 3.0);
    EXPECT_GT(closest_level(run, c.obstacle), 0.0);
    EXPECT_LT(goal_miss(run, c.line.to), 1e-3);
  }
}

TEST(Obstacles, RandomObstaclesOnRandomPaths) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int run_cases = 0;
  // 1000 trials pass too (checked once); 80 here.
  for (int trial = 0; trial < 80; ++trial) {
    SCOPED_TRACE(testing::Message() << "trial " << trial);
    Line line;
    line.from = test::random_vector(rng, 0.3);
    line.to = test::random_vector(rng, 0.3);
    if ((line.to - line.from).norm() < 0.2) continue;
    line.side = test::random_vector(rng, 1.0).normalized();
    line.bump = 0.1 * unit(rng);
    Eigen::VectorXd t;
    RowMatrix y;
    line_demo(line, t, y);
    Obstacle o;
    o.center = y.row(static_cast<Eigen::Index>((0.2 + 0.6 * unit(rng)) * (t.size() - 1))).transpose();
    o.center += test::random_vector(rng, 0.01);
    o.radii = Vec3(0.02 + 0.06 * unit(rng), 0.02 + 0.06 * unit(rng), 0.02 + 0.06 * unit(rng));
    if (trial % 2) o.exponents = Vec3(2.0 + 6.0 * unit(rng), 2.0 + 6.0 * unit(rng), 2.0 + 6.0 * unit(rng));
    o.orientation = quat::exp(0.5 * test::random_vector(rng, 2.0));
    o.margin = 0.02 * unit(rng);
    const ObstacleField field(o, 0);
    if (!(field.level(line.from) > 0.0 && field.level(line.to) > 0.0)) continue;
    PositionDMP dmp;
    dmp.fit(t, y);
    dmp.set_obstacles({o});
    const PositionTrajectory run = dmp.rollout(0.001, 3.0);
    EXPECT_GT(closest_level(run, o), 0.0);
    EXPECT_LT(goal_miss(run, line.to), 1e-3);
    ++run_cases;
  }
  EXPECT_GE(run_cases, 40);
}

TEST(Obstacles, AndConesOnACartesianDmpInBothFormulations) {
  Eigen::VectorXd t;
  RowMatrix y;
  line_demo(Line{}, t, y);
  QuatStack q(t.size(), 4);
  for (Eigen::Index k = 0; k < t.size(); ++k)
    q.row(k) = quat::mul(rotation(0.8 * std::pow(std::sin(kPi * min_jerk(t[k])), 2), Vec3::UnitY()),
                         rotation(0.3 * min_jerk(t[k]), Vec3::UnitX()))
                   .transpose();
  const Obstacle o = Obstacle::sphere(Vec3(0.25, 0.01, 0.0), 0.05);
  OrientationCone c;
  c.max_angle = 0.5;
  c.reach = 0.1;
  for (Formulation formulation : {Formulation::Error, Formulation::Ude}) {
    SCOPED_TRACE(formulation_name(formulation));
    CartesianDMP dmp(60, Gains{}, formulation);
    dmp.fit(t, y, q);
    dmp.set_obstacles({o});
    dmp.set_cones({c});
    const CartesianTrajectory run = dmp.rollout(0.001, 3.0);
    PositionTrajectory position;
    position.y = run.y;
    EXPECT_GT(closest_level(position, o), 0.0);
    EXPECT_LT(widest(run.q), c.max_angle);
    EXPECT_LT((Vec3(run.y.bottomRows<1>().transpose()) - Vec3(0.5, 0.0, 0.0)).norm(), 1e-3);
    EXPECT_LT(quat::error(Quat(q.bottomRows<1>().transpose()), Quat(run.q.bottomRows<1>().transpose())).norm(), 1e-3);
  }
}

TEST(Obstacles, ThreeAtOnceAndEveryIntegratorAndStep) {
  PositionDMP dmp = position_dmp(Line{});
  const std::vector<Obstacle> obstacles = {Obstacle::sphere(Vec3(0.12, 0.0, 0.0), 0.03),
                                           Obstacle::sphere(Vec3(0.25, 0.03, 0.0), 0.03),
                                           Obstacle::sphere(Vec3(0.38, -0.02, 0.01), 0.03)};
  dmp.set_obstacles(obstacles);
  for (Integrator integrator : {Integrator::RungeKutta4, Integrator::SemiImplicitEuler})
    for (double dt : {0.001, 0.004}) {
      SCOPED_TRACE(testing::Message() << integrator_name(integrator) << " dt " << dt);
      dmp.set_integrator(integrator);
      const PositionTrajectory run = dmp.rollout(dt, 3.0);
      for (const Obstacle& o : obstacles) EXPECT_GT(closest_level(run, o), 0.0);
      EXPECT_LT(goal_miss(run, Vec3(0.5, 0.0, 0.0)), 1e-3);
    }
}

TEST(Obstacles, AMovingObstacleUpdatedEveryStep) {
  PositionDMP dmp = position_dmp(Line{});
  // A sphere crossing the path at 0.2 m/s, moved before every step.
  Obstacle o = Obstacle::sphere(Vec3(0.3, -0.15, 0.0), 0.04);
  dmp.set_obstacles({o});
  double closest = 1e300;
  for (int k = 1; k <= 3000; ++k) {
    o.center.y() = -0.15 + 0.2 * 0.001 * k;
    if (o.center.y() > 0.15) o.center.y() = 0.15;
    dmp.set_obstacles({o});
    const PositionSample& s = dmp.step(0.001);
    closest = std::min(closest, ObstacleField(o, 0).level(s.y));
  }
  EXPECT_GT(closest, 0.0);
  EXPECT_LT((dmp.sample().y - Vec3(0.5, 0.0, 0.0)).norm(), 1e-3);
}

TEST(Obstacles, TheGoalOrTheStartInsideIsAClearError) {
  PositionDMP dmp = position_dmp(Line{});
  try {
    dmp.set_obstacles({Obstacle::sphere(Vec3(0.5, 0.0, 0.01), 0.05)});
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("obstacles[0]: holds the goal"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(dmp.system().obstacles().empty()) << "a refused list leaves the old one";
  EXPECT_THROW(dmp.set_obstacles({Obstacle::sphere(Vec3(0.0, 0.0, 0.0), 0.05)}), InvalidArgument);
  dmp.set_obstacles({Obstacle::sphere(Vec3(0.25, 0.0, 0.0), 0.05)});
  PositionStart start;
  start.goal = Eigen::VectorXd(Vec3(0.25, 0.0, 0.03));
  EXPECT_THROW(dmp.reset(start), InvalidArgument);
  EXPECT_THROW(dmp.set_goal(Eigen::VectorXd(Vec3(0.26, 0.0, 0.0))), InvalidArgument);
  Obstacle bad = Obstacle::sphere(Vec3(0.25, 0.0, 0.0), -1.0);
  EXPECT_THROW(dmp.set_obstacles({bad}), InvalidArgument);
  bad = Obstacle::sphere(Vec3(0.25, 0.0, 0.0), 0.05);
  bad.exponents.x() = 1.0;
  EXPECT_THROW(dmp.set_obstacles({bad}), InvalidArgument);
  PositionDMP planar;
  planar.fit(Eigen::VectorXd::LinSpaced(11, 0.0, 1.0), RowMatrix(RowMatrix::Random(11, 2)));
  EXPECT_THROW(planar.set_obstacles({Obstacle::sphere(Vec3(5.0, 5.0, 5.0), 0.05)}), InvalidArgument);
}

TEST(Obstacles, TheNormalMeetsFiniteDifferencesAndTheForceFollowsTheDistance) {
  Obstacle o;
  o.center = Vec3(0.1, -0.2, 0.05);
  o.radii = Vec3(0.05, 0.07, 0.03);
  o.exponents = Vec3(2.0, 4.0, 6.5);
  o.orientation = rotation(0.7, Vec3(0.3, -1.0, 0.4));
  o.gain = 2.0;
  const ObstacleField field(o, 0);
  const double spring = 900.0;
  std::mt19937 rng(3);
  int checked = 0;
  for (int trial = 0; trial < 4000 && checked < 40; ++trial) {
    const Vec3 y = o.center + test::random_vector(rng, 0.15);
    Vec3 gradient, normal;
    field.level(y, &gradient);
    const double d = field.distance(y, &normal);
    if (!(d > 1e-3 && d < 0.9 * o.reach)) continue;
    Vec3 difference;
    const double h = 1e-7;
    for (int i = 0; i < 3; ++i)
      difference[i] = (field.level(y + h * Vec3::Unit(i)) - field.level(y - h * Vec3::Unit(i))) / (2.0 * h);
    EXPECT_MATRIX_NEAR(gradient, difference, 1e-6 * difference.norm());
    EXPECT_MATRIX_NEAR(normal, Vec3(difference.normalized()), 1e-6);
    Vec3 force = Vec3::Zero();
    field.add_force(y, Vec3::Zero(), spring, force);  // at rest: no part along the motion
    const double scale = o.gain * spring * o.reach * o.reach;
    // Out along the normal, and along the surface as the ray from the centre leans.
    const Vec3 radial = (y - o.center).normalized();
    const Vec3 expected = scale * (1.0 / d - 1.0 / o.reach) * (normal + radial - normal.dot(radial) * normal);
    EXPECT_MATRIX_NEAR(force, expected, 1e-9 * force.norm());
    EXPECT_NEAR(force.dot(normal), scale * (1.0 / d - 1.0 / o.reach), 1e-9 * force.norm());
    ++checked;
  }
  EXPECT_GE(checked, 20);
  // For a sphere the distance is exact.
  const ObstacleField sphere(Obstacle::sphere(Vec3(1.0, 2.0, 3.0), 0.2, 0.05), 0);
  EXPECT_NEAR(sphere.distance(Vec3(1.0, 2.0, 3.0) + Vec3(0.3, 0.4, 0.0)), 0.25, 1e-15);
  // Nothing at and beyond the reach, and continuous there: along a ray, at
  // the distance of the reach (found by bisection) and past it.
  for (const ObstacleField* f : {&field, &sphere}) {
    const Vec3 centre = f->source().center, ray = Vec3(0.3, -0.5, 0.8).normalized();
    double inside = 0.0, outside = 10.0;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (inside + outside);
      (f->distance(centre + mid * ray) < f->source().reach ? inside : outside) = mid;
    }
    for (double r : {inside, outside, outside + 0.05}) {
      Vec3 force = Vec3::Zero();
      f->add_force(centre + r * ray, Vec3::Zero(), spring, force);
      EXPECT_LT(force.norm(), 1e-9) << r;
    }
  }
}

// ---- Cones -----------------------------------------------------------------

TEST(Cones, TheToolAxisStaysInsideWithOmegaContinuousAndTheGoalReached) {
  const double degree = kPi / 180.0;
  for (Formulation formulation : {Formulation::Error, Formulation::Ude})
    for (double cone : {20.0, 30.0, 40.0})
      for (double leave : {10.0, 30.0}) {
        SCOPED_TRACE(testing::Message() << formulation_name(formulation) << " cone " << cone << " leave " << leave);
        // The demo starts 5 deg and ends 10 deg inside the cone, and leaves it by `leave`.
        Eigen::VectorXd t;
        QuatStack q;
        const double start = (cone - 5.0) * degree, goal = (cone - 10.0) * degree;
        double bump = 0.0;
        for (double b = 0.0; b < kPi; b += 0.2 * degree) {  // the bump that leaves the cone by `leave`
          cone_demo(start, goal, b, t, q);
          if (widest(q) >= (cone + leave) * degree) {
            bump = b;
            break;
          }
        }
        ASSERT_GT(bump, 0.0);
        OrientationDMP dmp(60, Gains{}, formulation);
        FitOptions options;
        options.ude_max_amplification = std::numeric_limits<double>::infinity();
        options.ude_max_deviation = std::numeric_limits<double>::infinity();
        dmp.fit(t, q, options);
        OrientationCone c;
        c.max_angle = cone * degree;
        c.reach = 0.1;
        dmp.set_cones({c});
        const OrientationTrajectory run = dmp.rollout(0.001, 3.0);
        EXPECT_LT(widest(run.q), cone * degree);
        const Quat end = run.q.bottomRows<1>().transpose();
        EXPECT_LT(quat::error(Quat(q.bottomRows<1>().transpose()), end).norm(), 1e-3);
        // omega continuous: no step larger than domega dt allows.
        for (Eigen::Index k = 1; k < run.omega.rows(); ++k) {
          const double change = (run.omega.row(k) - run.omega.row(k - 1)).norm();
          const double bound = 0.001 * std::max(run.domega.row(k).norm(), run.domega.row(k - 1).norm());
          ASSERT_LT(change, 2.0 * bound + 1e-9) << "at t = " << run.t[k];
        }
      }
}

TEST(Cones, AGoalOutsideOrAStartOutsideIsAClearError) {
  Eigen::VectorXd t;
  QuatStack q;
  cone_demo(0.1, 0.3, 0.0, t, q);
  OrientationDMP dmp;
  dmp.fit(t, q);
  OrientationCone c;
  c.max_angle = 0.25;
  c.reach = 0.05;
  try {
    dmp.set_cones({c});
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("cones[0]: does not hold the goal"), std::string::npos) << e.what();
  }
  c.max_angle = 0.4;
  c.world_axis = -Vec3::UnitZ();
  EXPECT_THROW(dmp.set_cones({c}), InvalidArgument);
  c.world_axis = Vec3::Zero();
  EXPECT_THROW(dmp.set_cones({c}), InvalidArgument);
  c.world_axis = Vec3::UnitZ();
  c.reach = 0.5;
  EXPECT_THROW(dmp.set_cones({c}), InvalidArgument);
  c.reach = 0.05;
  dmp.set_cones({c});
  OrientationStart start;
  start.goal = rotation(0.45, Vec3::UnitX());
  EXPECT_THROW(dmp.reset(start), InvalidArgument);
}

// ---- Velocity limits -------------------------------------------------------

namespace {

// The position at phase x of a run, by linear interpolation between its samples.
Eigen::VectorXd at_phase(const std::vector<double>& x, const RowMatrix& y, double phase) {
  for (size_t k = 0; k + 1 < x.size(); ++k)
    if (x[k + 1] <= phase) {
      const double s = (x[k] - phase) / (x[k] - x[k + 1]);
      return ((1.0 - s) * y.row(k) + s * y.row(k + 1)).transpose();
    }
  return y.bottomRows<1>().transpose();
}

}  // namespace

TEST(Limits, TheSpeedStaysWithinTheLimitOnTheSamePathToTheGoal) {
  Line curved;
  curved.bump = 0.15;
  for (double share : {0.3, 0.6, 0.9}) {
    SCOPED_TRACE(testing::Message() << "limit " << share << " of the peak speed");
    PositionDMP dmp = position_dmp(curved);
    const PositionTrajectory free = dmp.rollout(0.0005, 2.0);
    const double peak = free.yd.rowwise().norm().maxCoeff();
    dmp.set_limits(MotionLimits{share * peak, std::numeric_limits<double>::infinity()});
    const PositionTrajectory run = dmp.rollout(0.001, 2.0 / share + 1.0);
    EXPECT_LT(run.yd.rowwise().norm().maxCoeff(), 1.01 * share * peak);
    EXPECT_LT(goal_miss(run, curved.to), 1e-3);
    for (Eigen::Index k = 0; k < run.y.rows(); k += 7)
      ASSERT_LT(distance_to_path(run.y.row(k).transpose(), free.y), 1e-3) << "at t = " << run.t[k];
  }
}

TEST(Limits, TheAngularSpeedStaysWithinTheLimitInBothFormulations) {
  Eigen::VectorXd t;
  QuatStack q;
  for (Formulation formulation : {Formulation::Error, Formulation::Ude}) {
    SCOPED_TRACE(formulation_name(formulation));
    OrientationDMP dmp = bumped_turn_dmp(formulation, t, q);
    dmp.reset();
    std::vector<double> free_x;
    RowMatrix free_q(4001, 4);
    double peak = 0.0;
    for (int k = 0; k <= 4000; ++k) {
      const OrientationSample& s = k == 0 ? dmp.sample() : dmp.step(0.0005);
      free_x.push_back(s.x);
      free_q.row(k) = s.q.transpose();
      peak = std::max(peak, s.omega.norm());
    }
    dmp.set_limits(MotionLimits{std::numeric_limits<double>::infinity(), 0.5 * peak});
    const OrientationTrajectory run = dmp.rollout(0.001, 5.0);
    EXPECT_LT(run.omega.rowwise().norm().maxCoeff(), 1.01 * 0.5 * peak);
    EXPECT_LT(quat::error(Quat(q.bottomRows<1>().transpose()), Quat(run.q.bottomRows<1>().transpose())).norm(), 1e-3);
    dmp.reset();
    for (int k = 0; k < 3000; ++k) {
      const OrientationSample& s = dmp.step(0.001);
      Quat on_free = at_phase(free_x, free_q, s.x);
      ASSERT_LT(quat::error(on_free.normalized(), s.q).norm(), 0.01) << "at t = " << s.t;
    }
  }
}

TEST(Limits, UnderPhaseStoppingTheSampleIsTheDerivativeOfItsRun) {
  // The limits lengthen tau at every stage; with phase stopping and the robot
  // held off the run, the sample's domega (with the limits' d tau / dt) is the
  // central difference of its omega at dt = 0.01 ms, to the difference's own
  // error, but at the few samples where the limit engages or lets go (tau's kinks).
  for (Formulation formulation : {Formulation::Error, Formulation::Ude}) {
    SCOPED_TRACE(formulation_name(formulation));
    OrientationDMP dmp = bumped_turn_dmp(formulation);
    const double peak = dmp.rollout(0.001).omega.rowwise().norm().maxCoeff();
    Modulation m;
    m.stop = Stop::Phase;
    m.stop_gain = 20.0;
    dmp.set_modulation(m);
    dmp.set_limits(MotionLimits{std::numeric_limits<double>::infinity(), 0.2 * peak});
    dmp.reset();
    const Quat q_robot = quat::mul(quat::exp(Vec3(0.05, 0.0, 0.0)), dmp.model().q0);
    OrientationInput in;
    in.q_robot = &q_robot;
    const double dt = 1e-5;
    const int n = 150000;
    Vec3Stack omega(n, 3), domega(n, 3);
    int limited = 0;
    for (int k = 0; k < n; ++k) {
      const OrientationSample& s = k == 0 ? dmp.sample() : dmp.step(dt, in);
      omega.row(k) = s.omega.transpose();
      domega.row(k) = s.domega.transpose();
      limited += s.tau > dmp.tau();
    }
    const double largest = domega.rowwise().norm().maxCoeff();
    int off = 0;
    for (int k = 2; k + 1 < n; ++k)
      off += ((omega.row(k + 1) - omega.row(k - 1)) / (2 * dt) - domega.row(k)).norm() > 1e-5 * largest;
    std::printf("%s: limited at %d of %d samples, domega off its difference at %d\n", formulation_name(formulation),
                limited, n, off);
    EXPECT_GT(limited, n / 4);
    EXPECT_LE(off, 10);
  }
}

TEST(Limits, AccelerationLimitsHoldOnTheSamePathToTheGoal) {
  const double inf = std::numeric_limits<double>::infinity();
  Line curved;
  curved.bump = 0.15;
  Eigen::VectorXd t;
  RowMatrix y;
  line_demo(curved, t, y);
  QuatStack q;
  cone_demo(0.0, 1.2, 0.5, t, q);
  for (Formulation formulation : {Formulation::Error, Formulation::Ude}) {
    CartesianDMP dmp(60, Gains{}, formulation);
    dmp.fit(t, y, q);
    const CartesianTrajectory free = dmp.rollout(0.0005, 3.0);
    const double linear = free.ydd.rowwise().norm().maxCoeff(), angular = free.domega.rowwise().norm().maxCoeff();
    for (const MotionLimits& limits : {MotionLimits{inf, inf, 0.4 * linear, inf}, MotionLimits{inf, inf, inf, 0.3 * angular},
                                       MotionLimits{0.5 * free.yd.rowwise().norm().maxCoeff(), inf, 0.5 * linear, 0.5 * angular}}) {
      SCOPED_TRACE(testing::Message() << formulation_name(formulation) << " limits " << limits.max_velocity << " "
                                      << limits.max_acceleration << " " << limits.max_angular_acceleration);
      dmp.set_limits(limits);
      const CartesianTrajectory run = dmp.rollout(0.001, 10.0);
      // The start's sample is the planned run's too.
      EXPECT_LT(run.ydd.row(0).norm(), 1.01 * limits.max_acceleration);
      // The accelerations of the samples, and by differences of the velocities (the sample's own include tau's change).
      EXPECT_LT(run.ydd.rowwise().norm().maxCoeff(), 1.01 * limits.max_acceleration);
      EXPECT_LT(run.domega.rowwise().norm().maxCoeff(), 1.01 * limits.max_angular_acceleration);
      double by_difference = 0.0;
      for (Eigen::Index k = 1; k + 1 < run.yd.rows(); ++k)
        by_difference = std::max(by_difference, (run.yd.row(k + 1) - run.yd.row(k - 1)).norm() / 0.002);
      EXPECT_LT(by_difference, 1.01 * limits.max_acceleration);
      EXPECT_LT(run.yd.rowwise().norm().maxCoeff(), 1.01 * limits.max_velocity);
      EXPECT_LT((Vec3(run.y.bottomRows<1>().transpose()) - curved.to).norm(), 1e-3);
      for (Eigen::Index k = 0; k < run.y.rows(); k += 11)
        ASSERT_LT(distance_to_path(run.y.row(k).transpose(), free.y), 1e-3) << "at t = " << run.t[k];
    }
  }
}

TEST(Limits, BadLimitsAreRefused) {
  PositionDMP dmp = position_dmp(Line{});
  EXPECT_THROW(dmp.set_limits(MotionLimits{0.0, 1.0}), InvalidArgument);
  EXPECT_THROW(dmp.set_limits(MotionLimits{-1.0, 1.0}), InvalidArgument);
  EXPECT_THROW(dmp.set_limits(MotionLimits{std::nan(""), 1.0}), InvalidArgument);
  EXPECT_THROW(dmp.set_limits(MotionLimits{1.0, 0.0}), InvalidArgument);
  EXPECT_THROW(dmp.set_limits(MotionLimits{1.0, 1.0, -2.0}), InvalidArgument);
  EXPECT_THROW(dmp.set_limits(MotionLimits{1.0, 1.0, 1.0, 0.0}), InvalidArgument);
}

// ---- Via-points ------------------------------------------------------------

namespace {

CartesianDMP cartesian_dmp(Formulation formulation = Formulation::Error) {
  Eigen::VectorXd t;
  RowMatrix y;
  Line curved;
  curved.bump = 0.1;
  line_demo(curved, t, y);
  QuatStack q;
  cone_demo(0.0, 1.0, 0.4, t, q);
  CartesianDMP dmp(60, Gains{}, formulation);
  dmp.fit(t, y, q);
  return dmp;
}

}  // namespace

TEST(ViaPoints, PassedAtTheirTimesWithTheStartGoalAndShapeElsewhereKept) {
  CartesianDMP dmp = cartesian_dmp();
  const CartesianTrajectory free = dmp.rollout(0.001, 2.0);
  for (double at : {0.15, 0.4, 0.75}) {
    SCOPED_TRACE(testing::Message() << "via-point at " << at << " s");
    const Eigen::Index k = static_cast<Eigen::Index>(std::lround(at / 0.001));
    const Eigen::VectorXd y = free.y.row(k).transpose() + Eigen::VectorXd(Vec3(0.0, 0.05, 0.0));
    const Quat q = quat::mul(rotation(15.0 * kPi / 180.0, Vec3(0.0, 0.3, 1.0)), Quat(free.q.row(k).transpose()));
    dmp.set_via_points({ViaPoint{at, y, q}});
    const CartesianTrajectory run = dmp.rollout(0.001, 2.0);
    EXPECT_LT((run.y.row(k).transpose() - y).norm(), 1e-4);
    EXPECT_LT(quat::error(q, Quat(run.q.row(k).transpose())).norm(), 1e-3);
    EXPECT_LT((run.y.row(0) - free.y.row(0)).norm(), 1e-12);
    EXPECT_LT((run.y.bottomRows<1>() - free.y.bottomRows<1>()).norm(), 1e-4);
    // Away from the via-point the run keeps the demo's shape.
    for (Eigen::Index j = 0; j < run.y.rows(); ++j)
      if (std::abs(run.t[j] - at) > 0.35) {
        ASSERT_LT((run.y.row(j) - free.y.row(j)).norm(), 5e-3) << run.t[j];
      }
  }
  dmp.set_via_points({});
  const CartesianTrajectory back = dmp.rollout(0.001, 2.0);
  EXPECT_EQ((back.y - free.y).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((back.q - free.q).cwiseAbs().maxCoeff(), 0.0);
}

TEST(ViaPoints, SeveralAtOnceANewGoalAndATimeScale) {
  CartesianDMP dmp = cartesian_dmp();
  CartesianStart start;
  start.y_goal = Eigen::VectorXd(Vec3(0.6, 0.1, -0.1));
  start.tau = 1.7;
  const std::vector<ViaPoint> points = {
      ViaPoint{0.3, Eigen::VectorXd(Vec3(0.05, 0.1, 0.02)), std::nullopt},
      ViaPoint{0.8, std::nullopt, rotation(0.5, Vec3(1.0, 0.2, 0.0))},
      ViaPoint{1.2, Eigen::VectorXd(Vec3(0.45, 0.12, -0.05)), rotation(0.9, Vec3(1.0, 0.0, 0.1))}};
  dmp.set_via_points(points);
  const CartesianTrajectory run = dmp.rollout(0.001, 3.0, start);
  for (const ViaPoint& p : points) {
    const Eigen::Index k = static_cast<Eigen::Index>(std::lround(p.time / 0.001));
    if (p.y) {
      EXPECT_LT((run.y.row(k).transpose() - *p.y).norm(), 1e-4) << p.time;
    }
    if (p.q) {
      EXPECT_LT(quat::error(*p.q, Quat(run.q.row(k).transpose())).norm(), 1e-3) << p.time;
    }
  }
  EXPECT_LT((run.y.bottomRows<1>().transpose() - *start.y_goal).norm(), 1e-3);
}

TEST(ViaPoints, ChangedDuringARunFromItsCurrentState) {
  PositionDMP dmp = position_dmp(Line{});
  dmp.reset();
  for (int k = 0; k < 200; ++k) dmp.step(0.001);
  const Eigen::VectorXd target = Vec3(0.3, 0.05, 0.0);
  dmp.set_via_points({ViaPoint{0.6, target, std::nullopt}});
  for (int k = 200; k < 600; ++k) dmp.step(0.001);
  EXPECT_LT((dmp.sample().y - target).norm(), 1e-4);
}

// The sample right after the change is evaluated with the changed forcing
// term: its acceleration moves at once, its pose and velocity do not. (The
// forcing term kept for the last phase once outlived the change there.)
TEST(ViaPoints, TheSampleAfterAChangeTakesTheChangedForcingTerm) {
  CartesianDMP dmp = cartesian_dmp();
  dmp.reset();
  for (int k = 0; k < 300; ++k) dmp.step(0.001);
  const CartesianSample before = dmp.sample();
  dmp.set_via_points({ViaPoint{0.45, Eigen::VectorXd(before.y + Vec3(0.0, 0.05, 0.0)),
                               quat::mul(rotation(0.3, Vec3(0.0, 0.3, 1.0)), before.q)}});
  const CartesianSample after = dmp.sample();
  EXPECT_EQ((after.y - before.y).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((after.yd - before.yd).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((after.q - before.q).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((after.omega - before.omega).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT((after.ydd - before.ydd).norm(), 1e-3) << "the position's acceleration kept the old forcing term";
  EXPECT_GT((after.domega - before.domega).norm(), 1e-3) << "the angular acceleration kept the old forcing term";
}

TEST(ViaPoints, BadPointsAreClearErrors) {
  CartesianDMP dmp = cartesian_dmp();
  EXPECT_THROW(dmp.set_via_points({ViaPoint{0.5, std::nullopt, std::nullopt}}), InvalidArgument);
  EXPECT_THROW(dmp.set_via_points({ViaPoint{-0.1, Eigen::VectorXd(Vec3::Zero()), std::nullopt}}), InvalidArgument);
  EXPECT_THROW(dmp.set_via_points({ViaPoint{10.0, Eigen::VectorXd(Vec3::Zero()), std::nullopt}}), InvalidArgument);
  EXPECT_THROW(dmp.set_via_points({ViaPoint{0.5, Eigen::VectorXd(Eigen::Vector2d::Zero()), std::nullopt}}),
               InvalidArgument);
  EXPECT_THROW(dmp.set_via_points({ViaPoint{0.5, std::nullopt, Quat(2.0, 0.0, 0.0, 0.0)}}), InvalidArgument);
  try {
    dmp.set_via_points({ViaPoint{0.5, Eigen::VectorXd(Vec3::Zero()), std::nullopt},
                        ViaPoint{0.5, Eigen::VectorXd(Vec3::Ones()), std::nullopt}});
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("via_points["), std::string::npos) << e.what();
  }
  CartesianDMP ude = cartesian_dmp(Formulation::Ude);
  EXPECT_THROW(ude.set_via_points({ViaPoint{0.5, std::nullopt, quat::identity()}}), InvalidArgument);
  ude.set_via_points({ViaPoint{0.5, Eigen::VectorXd(Vec3(0.2, 0.1, 0.0)), std::nullopt}});  // position only: fine
}

// ---- Files -----------------------------------------------------------------

TEST(ShapingFiles, LimitsAndConesAreSavedWithTheModelObstaclesAreNot) {
  Eigen::VectorXd t;
  QuatStack q;
  cone_demo(0.1, 0.3, 0.2, t, q);
  OrientationDMP dmp;
  dmp.fit(t, q);
  OrientationCone c;
  c.max_angle = 0.6;
  c.reach = 0.1;
  dmp.set_cones({c});
  dmp.set_limits(MotionLimits{std::numeric_limits<double>::infinity(), 0.7});
  const std::string text = to_json(dmp);
  EXPECT_NE(text.find("\"version\": 7"), std::string::npos);
  const OrientationDMP back = std::get<OrientationDMP>(dmp_from_json(text));
  EXPECT_EQ(back.limits().max_angular_velocity, 0.7);
  EXPECT_FALSE(std::isfinite(back.limits().max_velocity));
  ASSERT_EQ(back.system().cones().fields().size(), 1u);
  EXPECT_EQ(back.system().cones().fields()[0].source().max_angle, 0.6);
  OrientationDMP a = back, b = dmp;
  EXPECT_EQ((a.rollout(0.001).q - b.rollout(0.001).q).cwiseAbs().maxCoeff(), 0.0);
  // Version 5 knew neither field.
  std::string old = text;
  old.replace(old.find("\"version\": 7"), 12, "\"version\": 5");
  EXPECT_THROW(dmp_from_json(old), InvalidArgument);
  // A position model has no cones; a cone the file's goal lies outside of is refused, named.
  PositionDMP position = position_dmp(Line{});
  position.set_limits(MotionLimits{0.3, std::numeric_limits<double>::infinity()});
  position.set_obstacles({Obstacle::sphere(Vec3(0.25, 0.2, 0.0), 0.02)});
  const std::string position_text = to_json(position);
  EXPECT_EQ(position_text.find("obstacles"), std::string::npos);
  EXPECT_EQ(std::get<PositionDMP>(dmp_from_json(position_text)).limits().max_velocity, 0.3);
  std::string narrow = text;
  narrow.replace(narrow.find("\"max_angle\": 0.6"), 16, "\"max_angle\": 0.2");
  try {
    dmp_from_json(narrow, "narrow.json");
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("narrow.json: cones[0]"), std::string::npos) << e.what();
  }
}

TEST(ShapingFiles, SceneFilesAreReadStrictly) {
  const Scene scene = scene_from_json(
      R"({"obstacles": [{"center": [0.4, 0.0, 0.5], "radius": 0.04, "margin": 0.02},
                        {"center": [0.5, 0.1, 0.5], "radii": [0.03, 0.05, 0.02], "exponents": [6, 6, 4],
                         "orientation": [1, 0, 0, 0], "reach": 0.05, "gain": 2}],
          "cones": [{"tool_axis": [0, 0, 1], "world_axis": [0, 0, -1], "max_angle": 1.2}],
          "limits": {"max_velocity": 0.2, "max_angular_velocity": null}})");
  ASSERT_EQ(scene.obstacles.size(), 2u);
  EXPECT_EQ(scene.obstacles[0].radii, Vec3::Constant(0.04));
  EXPECT_EQ(scene.obstacles[0].margin, 0.02);
  EXPECT_EQ(scene.obstacles[1].exponents, Vec3(6.0, 6.0, 4.0));
  EXPECT_EQ(scene.obstacles[1].gain, 2.0);
  ASSERT_EQ(scene.cones.size(), 1u);
  EXPECT_EQ(scene.cones[0].reach, OrientationCone{}.reach);
  ASSERT_TRUE(scene.limits.has_value());
  EXPECT_EQ(scene.limits->max_velocity, 0.2);
  EXPECT_FALSE(std::isfinite(scene.limits->max_angular_velocity));
  for (const char* bad : {R"({"obstacle": []})", R"({"obstacles": [{"center": [0, 0, 0], "radius": 0.1, "colour": 1}]})",
                          R"({"obstacles": [{"center": [0, 0, 0], "radii": [0.1, 0.1, 0.1], "exponents": [1, 2, 2]}]})",
                          R"({"cones": [{"tool_axis": [0, 0, 0], "world_axis": [0, 0, 1], "max_angle": 1}]})",
                          R"({"limits": {"max_velocity": -1}})", "not json"})
    EXPECT_THROW(scene_from_json(bad, "scene.json"), InvalidArgument) << bad;
}
