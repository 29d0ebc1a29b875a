// step() allocates nothing: every heap allocation in this test binary is counted.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <limits>
#include <vector>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#ifdef QDMP_WITH_ROBOT
#include "qdmp/paper/experiment.hpp"
#include "qdmp/robot/ik.hpp"
#include "qdmp/robot/rt_loop.hpp"
#endif
#include "qdmp/paper/sim.hpp"

// Every heap allocation of this binary goes through malloc, calloc or realloc
// (operator new and Eigen's aligned_malloc call malloc), so counting them here
// counts them all.
namespace {
std::atomic<long> g_allocations{0};
}

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t size) {
  ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  ++g_allocations;
  return __libc_realloc(p, size);
}
}

using namespace qdmp;

namespace {

// Counts the allocations made by `body`.
template <class Body>
long allocations_in(Body&& body) {
  const long before = g_allocations.load();
  body();
  return g_allocations.load() - before;
}

Modulation everything_on(Stop stop) {
  Modulation m;
  m.stop = stop;
  m.stop_gain = 10.0;
  m.coupling = Coupling::Spatial;
  m.coupling_gain = 2.0;
  return m;
}

}  // namespace

TEST(Allocation, CounterSeesAllocations) {
  EXPECT_GT(allocations_in([] {
    Eigen::VectorXd v(100);
    v.setZero();
  }),
            0);
  static std::vector<double>* volatile escape = nullptr;  // keeps the allocation from being elided
  EXPECT_GT(allocations_in([] { escape = new std::vector<double>(100, 1.0); }), 0);
  delete escape;
}

TEST(Allocation, OrientationStepAllocatesNothing) {
  const Demo demo = kinesthetic_demo();
  FitOptions unchecked;  // gated, Ude leaves this demo by 0.9 rad: its checks would refuse it
  unchecked.ude_max_amplification = unchecked.ude_max_deviation = std::numeric_limits<double>::infinity();
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    for (Stop stop : {Stop::None, Stop::Phase, Stop::Tau}) {
      for (LinearGate gate : {LinearGate::None, LinearGate::Phase}) {
        OrientationDMP dmp(60, Gains{}, f, gate);
        dmp.fit(demo.t, demo.q, unchecked);
        dmp.set_modulation(everything_on(stop));
        dmp.reset();
        dmp.set_goal(Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized(), 20.0);
        const Quat robot = quat::exp(Vec3(0.1, 0.2, 0.3));
        const Vec3 zc(0.1, 0, 0), ec(0, 0.1, 0);
        OrientationInput in{&robot, &zc, &ec};
        const long n = allocations_in([&] {
          for (int k = 0; k < 2000; ++k) dmp.step(1e-3, in);
          for (int k = 0; k < 100; ++k) dmp.step(1e-3);
        });
        EXPECT_EQ(n, 0) << formulation_name(f) << " stop " << int(stop) << " gate " << int(gate);
      }
    }
  }
}

TEST(Allocation, PositionAndCartesianStepAllocateNothing) {
  const Demo demo = kinesthetic_demo();
  PositionDMP pos(60);
  pos.fit(demo.t, demo.y);
  pos.set_modulation(everything_on(Stop::Tau));
  const Eigen::VectorXd robot = Eigen::Vector3d(0.5, 0.0, 0.5), zc = Eigen::Vector3d(0.1, 0, 0),
                        yc = Eigen::Vector3d(0, 0.1, 0);
  Eigen::VectorXd new_goal = Eigen::Vector3d(0.6, 0.2, 0.4);
  pos.set_goal(new_goal, 10.0);
  PositionInput pin{&robot, &zc, &yc};
  EXPECT_EQ(allocations_in([&] { for (int k = 0; k < 2000; ++k) pos.step(1e-3, pin); }), 0);

  CartesianDMP cart(60, Gains{}, Formulation::Error);
  cart.fit(demo.t, demo.y, demo.q);
  cart.set_modulation(everything_on(Stop::Phase));
  const Quat qr = quat::exp(Vec3(0.1, 0.2, 0.3));
  CartesianInput cin;
  cin.position.y_robot = &robot;
  cin.orientation.q_robot = &qr;
  EXPECT_EQ(allocations_in([&] { for (int k = 0; k < 2000; ++k) cart.step(1e-3, cin); }), 0);
}

// A Cartesian step with obstacles (moved before every step), a cone and
// velocity limits, in both formulations.
TEST(Allocation, ShapedCartesianStepAllocatesNothing) {
  const Demo demo = kinesthetic_demo();
  for (Formulation formulation : {Formulation::Error, Formulation::Ude}) {
    CartesianDMP cart(60, Gains{}, formulation);
    cart.fit(demo.t, demo.y, demo.q);
    const Eigen::Index n = demo.y.rows();
    const Eigen::Vector3d middle = demo.y.row(n / 2).transpose(), end = demo.y.row(n - 1).transpose();
    std::vector<Obstacle> obstacles = {Obstacle::sphere(middle, 0.02), Obstacle::sphere(middle + Eigen::Vector3d(0.3, 0.3, 0.3), 0.02),
                                       Obstacle::sphere(end + Eigen::Vector3d(0.0, 0.0, 0.5), 0.02)};
    obstacles[1].exponents = Eigen::Vector3d(4.0, 4.0, 6.0);
    cart.set_obstacles(obstacles);
    OrientationCone cone;
    cone.tool_axis = Vec3::UnitZ();
    cone.world_axis = quat::to_rotation_matrix(Quat(demo.q.row(n - 1).transpose())) * Vec3::UnitZ();
    cone.max_angle = 3.0;
    cone.reach = 0.5;
    cart.set_cones({cone});
    cart.set_limits(MotionLimits{0.05, 0.3});
    cart.reset();
    EXPECT_EQ(allocations_in([&] {
                for (int k = 0; k < 2000; ++k) {
                  obstacles[0].center.x() += 1e-6;
                  cart.set_obstacles(obstacles);
                  cart.step(1e-3);
                }
              }),
              0);
  }
}

// Rhythmic steps with every modulation on and the filter moving anchor,
// amplitude and period.
TEST(Allocation, RhythmicStepsAllocateNothing) {
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(801, 0.0, 4.0);
  RowMatrix y(801, 3);
  QuatStack q(801, 4);
  for (Eigen::Index k = 0; k < 801; ++k) {
    const double a = 2.0 * kPi * t[k];
    y.row(k) << 0.1 * std::sin(a), 0.05 * std::sin(2.0 * a), 0.02 * std::cos(a);
    q.row(k) = quat::exp(Vec3(0.2 * std::sin(a), 0.1 * std::cos(a), 0.05)).transpose();
  }
  for (Stop stop : {Stop::None, Stop::Phase, Stop::Tau}) {
    RhythmicPositionDMP position;
    position.fit(t, y);
    position.set_modulation(everything_on(stop));
    position.reset();
    position.set_goal({Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d(1.5, 1.0, 0.5), 0.8}, 5.0);
    const Eigen::VectorXd robot = Eigen::Vector3d(0.05, 0.0, 0.0), zc = Eigen::Vector3d(0.1, 0, 0),
                          yc = Eigen::Vector3d(0, 0.1, 0);
    PositionInput pin{&robot, &zc, &yc};
    EXPECT_EQ(allocations_in([&] { for (int k = 0; k < 2000; ++k) position.step(1e-3, pin); }), 0) << int(stop);

    RhythmicOrientationDMP orientation;
    orientation.fit(t, q);
    orientation.set_modulation(everything_on(stop));
    orientation.reset();
    orientation.set_goal({quat::exp(Vec3(0.0, 0.0, 0.2)), Vec3(1.5, 1.0, 0.5), 0.8}, 5.0);
    const Quat qr = quat::exp(Vec3(0.1, 0.2, 0.3));
    const Vec3 ozc(0.1, 0, 0), oec(0, 0.1, 0);
    OrientationInput oin{&qr, &ozc, &oec};
    EXPECT_EQ(allocations_in([&] { for (int k = 0; k < 2000; ++k) orientation.step(1e-3, oin); }), 0) << int(stop);
  }
}

TEST(Allocation, SimulatedRobotLoopAllocatesNothing) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, Formulation::Error);
  dmp.fit(demo.t, demo.q);
  dmp.set_modulation(everything_on(Stop::Tau));
  dmp.reset();
  const Eigen::Index n = 3000;
  Eigen::VectorXd t(n), x(n), tau(n);
  QuatStack qd(n, 4), qr(n, 4);
  Vec3Stack wd(n, 3), wr(n, 3);
  EXPECT_EQ(allocations_in([&] { simulate(dmp, SimulatedRobot{}, TrapezoidalDisturbance{}, 1e-3, t, qd, qr, wd, wr, x, tau); }), 0);
}

#ifdef QDMP_WITH_ROBOT
TEST(Allocation, ControlLoopCycleAllocatesNothing) {
  using namespace qdmp::robot;
  DemoSpec spec = experiment_demo_spec();
  KinematicChain arm = lwr4p();
  const JointVector nominal = experiment_seed();
  spec.y0 = arm.forward(nominal).position;
  spec.y_goal = spec.y0 + Eigen::Vector3d(0.03, 0.02, -0.03);
  const Demo demo = kinesthetic_demo(spec);
  for (Formulation f : {Formulation::Error, Formulation::Ude}) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q);
    dmp.set_modulation(everything_on(Stop::Tau));
    dmp.reset();
    SimulatedArm robot(inverse_kinematics(arm, Pose{arm.forward(nominal).position, dmp.model().q0}, nominal), 0.01);
    LoopConfig config;
    config.wall_clock = false;
    config.damping.manipulability_damping = true;
    ControlLoop loop(arm, robot, dmp, config);
    loop.prepare();
    EXPECT_EQ(allocations_in([&] {
                for (Eigen::Index k = 0; k < loop.cycles(); ++k) loop.cycle(k);
              }),
              0)
        << formulation_name(f);
  }
  CartesianDMP cart(60, Gains{}, Formulation::Error);
  cart.fit(demo.t, demo.y, demo.q);
  cart.reset();
  SimulatedArm robot(inverse_kinematics(arm, Pose{spec.y0, cart.model().orientation.q0}, nominal));
  LoopConfig config;
  config.wall_clock = false;
  ControlLoop loop(arm, robot, cart, config);
  loop.prepare();
  EXPECT_EQ(allocations_in([&] {
              for (Eigen::Index k = 0; k < loop.cycles(); ++k) loop.cycle(k);
            }),
            0);

  // A rhythmic Cartesian DMP: a small figure eight with a rocking tool about the seed's pose.
  const Pose seed = arm.forward(nominal);
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(1201, 0.0, 4.8);
  RowMatrix y(t.size(), 3);
  QuatStack q(t.size(), 4);
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    const double a = 2.0 * kPi * t[k] / 1.2;
    y.row(k) = (seed.position + Eigen::Vector3d(0.03 * std::sin(a), 0.02 * std::sin(2.0 * a), 0.0)).transpose();
    q.row(k) = quat::mul(quat::exp(Vec3(0.05 * std::sin(a), 0.04 * std::cos(a), 0.0)), seed.orientation).transpose();
  }
  RhythmicCartesianDMP rhythmic;
  rhythmic.fit(t, y, q);
  rhythmic.reset();
  const RhythmicCartesianModel m = rhythmic.model();
  SimulatedArm rhythmic_robot(inverse_kinematics(arm, Pose{m.position.y0, m.orientation.q0}, nominal));
  config.duration = 2.0;
  ControlLoop rhythmic_loop(arm, rhythmic_robot, rhythmic, config);
  rhythmic_loop.prepare();
  EXPECT_EQ(allocations_in([&] {
              for (Eigen::Index k = 0; k < rhythmic_loop.cycles(); ++k) rhythmic_loop.cycle(k);
            }),
            0);
}

#endif  // QDMP_WITH_ROBOT

TEST(Allocation, LongOnlineRunWithGoalSwitchesAndResetsAllocatesNothing) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, Formulation::Error);
  dmp.fit(demo.t, demo.q);
  dmp.set_modulation(everything_on(Stop::Phase));
  dmp.reset();
  const Quat goal = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();
  const Quat robot = demo.q.row(0).transpose();
  OrientationInput in;
  in.q_robot = &robot;
  EXPECT_EQ(allocations_in([&] {
              for (int k = 1; k <= 200000; ++k) {
                if (k % 20000 == 0) dmp.set_goal(goal, 10.0);
                if (k % 50000 == 0) dmp.reset();
                dmp.step(1e-3, in);
              }
            }),
            0);
}
