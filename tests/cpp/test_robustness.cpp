// Hard but valid input, and a soak run: every case gives a finite, sensible
// trajectory (or a clear error), and a million online steps stay finite and unit.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "helpers.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/paper/sim.hpp"

using namespace qdmp;

namespace {

bool finite(const OrientationTrajectory& tr) {
  return tr.q.allFinite() && tr.omega.allFinite() && tr.domega.allFinite();
}

double final_error(const OrientationTrajectory& tr, const Quat& goal) {
  return quat::error(quat::same_hemisphere(goal, Quat(tr.q.row(tr.q.rows() - 1).transpose())),
                     tr.q.row(tr.q.rows() - 1).transpose())
      .norm();
}

const Formulation kBoth[] = {Formulation::Error, Formulation::Ude};

}  // namespace

TEST(Robustness, TinyAndHugeTauAndCoarseSteps) {
  const Demo demo = kinesthetic_demo();
  for (Formulation f : kBoth) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q);
    const Quat goal = dmp.model().goal;
    // tau = 1 ms at dt = 1 ms: alpha_z dt / tau = 60, split into substeps.
    OrientationStart tiny;
    tiny.tau = 1e-3;
    const OrientationTrajectory a = dmp.rollout(1e-3, 0.01, tiny);
    EXPECT_TRUE(finite(a)) << formulation_name(f);
    EXPECT_LT(final_error(a, goal), 1e-3) << formulation_name(f);
    // A coarse dt equals a fine one at the same instants (to integration accuracy).
    const OrientationTrajectory coarse = dmp.rollout(0.05, 1.0), fine = dmp.rollout(1e-3, 1.0);
    for (Eigen::Index k = 0; k < coarse.t.size(); ++k)
      EXPECT_LT(quat::error(coarse.q.row(k).transpose(), fine.q.row(50 * k).transpose()).norm(), 0.1)
          << formulation_name(f) << " t " << coarse.t[k];
    // A step of more than 1000 substeps is refused, with the dt that would do.
    OrientationStart extreme;
    extreme.tau = 1e-6;
    dmp.reset(extreme);
    EXPECT_THROW(dmp.step(1e-3), InvalidArgument);
    // tau = 1e6 s: barely moves, stays finite.
    OrientationStart huge;
    huge.tau = 1e6;
    const OrientationTrajectory h = dmp.rollout(1.0, 10.0, huge);
    EXPECT_TRUE(finite(h));
    EXPECT_LT(quat::error(h.q.row(h.q.rows() - 1).transpose(), dmp.model().q0).norm(), 1e-3);
  }
}

// Few kernels and a large alpha_x put the kernels far apart in x: between
// two centres the nearest is then not the most active. Each kind still runs
// finite to its goal (it ran NaN from t = 0.05 s with 3 or 4 kernels at
// alpha_x = 15).
TEST(Robustness, FewKernelsFarApartRunFiniteToTheGoal) {
  const Demo demo = kinesthetic_demo();
  for (double alpha_x : {10.0, 15.0, 25.0}) {
    for (int n : {2, 3, 4, 5}) {
      Gains gains;
      gains.alpha_x = alpha_x;
      for (Formulation f : kBoth) {
        OrientationDMP dmp(n, gains, f);
        dmp.fit(demo.t, demo.q, test::ude_unchecked());  // with 2-5 kernels Ude leaves the demo
        const OrientationTrajectory tr = dmp.rollout(1e-3, 2.0);
        EXPECT_TRUE(finite(tr)) << formulation_name(f) << ", alpha_x = " << alpha_x << ", n = " << n;
        EXPECT_LT(final_error(tr, dmp.model().goal), 1e-2) << formulation_name(f) << ", n = " << n;
      }
      PositionDMP p(n, gains);
      p.fit(demo.t, demo.y);
      const PositionTrajectory tr = p.rollout(1e-3, 2.0);
      EXPECT_TRUE(tr.y.allFinite() && tr.yd.allFinite() && tr.ydd.allFinite()) << "alpha_x = " << alpha_x << ", n = " << n;
      EXPECT_LT((tr.y.row(tr.y.rows() - 1) - p.model().goal.transpose()).norm(), 1e-3) << "n = " << n;
    }
  }
}

TEST(Robustness, RotationsNear2PiAndAntipodalGoals) {
  // A demo whose error starts at |e| = 6 rad (a 344 degree turn the long way).
  DemoSpec spec;
  spec.goal = Quat(0.8104, 0.3364, 0.2141, 0.4293).normalized();
  spec.q0 = quat::mul(quat::exp(Vec3(-3.0 * Vec3(0.6, -0.3, 0.74).normalized())), spec.goal);
  spec.noise = 0.0;
  spec.wind_up = 0.0;
  spec.axis_excursion = 0.3;
  const Demo demo = kinesthetic_demo(spec);
  // Ude's fit refuses it ((8) is unstable across the path there,
  // ude_stability.hpp); with that check off its runs stay finite too.
  EXPECT_THROW(OrientationDMP(60, Gains{}, Formulation::Ude).fit(demo.t, demo.q), InvalidArgument);
  FitOptions unchecked;
  unchecked.ude_max_amplification = std::numeric_limits<double>::infinity();
  unchecked.ude_max_deviation = std::numeric_limits<double>::infinity();
  for (Formulation f : kBoth) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q, unchecked);
    EXPECT_GT(quat::error(dmp.model().goal, dmp.model().q0).norm(), 5.9);
    const OrientationTrajectory tr = dmp.rollout(1e-3, 3.0);
    EXPECT_TRUE(finite(tr)) << formulation_name(f);
    EXPECT_LT(final_error(tr, dmp.model().goal), 1e-2) << formulation_name(f);
    // The antipodal goal is the same rotation: aligned, it replays the demo.
    OrientationStart anti;
    anti.goal = Quat(-dmp.model().goal);
    EXPECT_TRUE(test::matrices_near(dmp.rollout(1e-3, 1.0, anti).q, dmp.rollout(1e-3, 1.0).q, 0.0));
    // Kept on the other hemisphere on purpose, it is still a finite run to that goal.
    anti.align_goal = false;
    const OrientationTrajectory other = dmp.rollout(1e-3, 3.0, anti);
    EXPECT_TRUE(finite(other)) << formulation_name(f);
  }
}

TEST(Robustness, GoalEqualToStartOnOneOrAllAxes) {
  // A demo that returns to its start (e_Q0 = 0 on all axes): every component
  // is unscaled and the loop is replayed back to the start.
  const int n = 801;
  Eigen::VectorXd t(n);
  QuatStack q(n, 4);
  const Quat start = Quat(0.8104, 0.3364, 0.2141, 0.4293).normalized();
  for (int k = 0; k < n; ++k) {
    t[k] = k / (n - 1.0);
    const double p = detail::minimum_jerk(t[k]);
    q.row(k) = quat::mul(quat::exp(Vec3(0.6 * std::sin(kPi * p), 0.4 * std::sin(2 * kPi * p), 0)), start).transpose();
  }
  for (Formulation f : kBoth) {
    OrientationDMP loop(60, Gains{}, f);
    loop.fit(t, q);
    EXPECT_FALSE(loop.model().scaled.any());
    const OrientationTrajectory tr = loop.rollout(t[1] - t[0], 2.0);
    EXPECT_TRUE(finite(tr));
    double dev = 0;
    for (Eigen::Index k = 0; k < n; ++k)
      dev = std::max(dev, quat::error(q.row(k).transpose(), tr.q.row(k).transpose()).norm());
    EXPECT_LT(dev, 0.05) << formulation_name(f);
    EXPECT_LT(final_error(tr, start), 1e-3) << formulation_name(f);
  }
  // A trained DMP sent to a goal equal to its start: with the goal kept as
  // given, no motion is asked for (S_g = 0); aligned to the trained goal's
  // hemisphere it is a full turn, still finite and ending at that rotation.
  const Demo demo = kinesthetic_demo();
  for (Formulation f : kBoth) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q);
    OrientationStart same;
    same.goal = dmp.model().q0;
    same.align_goal = false;
    const OrientationTrajectory still = dmp.rollout(1e-3, 2.0, same);
    EXPECT_TRUE(finite(still));
    EXPECT_LT(final_error(still, dmp.model().q0), 1e-6) << formulation_name(f);
    same.align_goal = true;
    const OrientationTrajectory turn = dmp.rollout(1e-3, 3.0, same);
    EXPECT_TRUE(finite(turn)) << formulation_name(f);
    EXPECT_LT(final_error(turn, dmp.model().q0), 1e-2) << formulation_name(f);
    // A goal that differs from the start about one axis only.
    const Vec3 e0 = quat::error(dmp.model().goal, dmp.model().q0);
    OrientationStart one_axis;
    one_axis.goal = quat::mul(quat::exp(0.5 * Vec3(e0.x(), 0, 0)), dmp.model().q0);
    one_axis.align_goal = false;
    const OrientationTrajectory tr = dmp.rollout(1e-3, 3.0, one_axis);
    EXPECT_TRUE(finite(tr));
    EXPECT_LT(final_error(tr, *one_axis.goal), 1e-2) << formulation_name(f);
  }
}

TEST(Robustness, VeryShortAndVeryLongDemos) {
  for (int samples : {5, 12, 100001}) {
    DemoSpec spec;
    spec.samples = samples;
    const Demo demo = kinesthetic_demo(spec);
    for (Formulation f : kBoth) {
      OrientationDMP dmp(60, Gains{}, f);
      dmp.fit(demo.t, demo.q, test::ude_unchecked());  // 5 or 12 samples: Ude leaves the demo
      EXPECT_TRUE(dmp.model().weights.allFinite()) << samples;
      const OrientationTrajectory tr = dmp.rollout(1e-3, 3.0);
      EXPECT_TRUE(finite(tr)) << samples << " " << formulation_name(f);
      EXPECT_LT(final_error(tr, dmp.model().goal), 1e-2) << samples << " " << formulation_name(f);
    }
  }
}

TEST(Robustness, SoakOfAMillionOnlineSteps) {
  const Demo demo = kinesthetic_demo();
  const Quat goals[] = {Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized(),
                        Quat(0.7442, 0.5414, -0.0343, 0.3897).normalized(),
                        Quat(0.8104, 0.3364, 0.2141, 0.4293).normalized()};
  for (Formulation f : kBoth) {
    OrientationDMP dmp(60, Gains{}, f);
    dmp.fit(demo.t, demo.q);
    Modulation m;
    m.stop = Stop::Phase;
    m.stop_gain = 50.0;
    m.coupling = Coupling::Spatial;
    m.coupling_gain = 1.0;
    dmp.set_modulation(m);
    dmp.reset();
    const SimulatedRobot robot;
    TrapezoidalDisturbance disturbance;
    Quat qr = dmp.sample().q;
    double worst_norm_error = 0.0;
    bool all_finite = true;
    for (long k = 1; k <= 1000000; ++k) {
      if (k % 100000 == 0) dmp.set_goal(goals[(k / 100000) % 3], 10.0);
      if (k % 250000 == 0) dmp.reset();
      const OrientationSample& s = dmp.sample();
      const double local_t = std::fmod(static_cast<double>(k) * 1e-3, 5.0);
      qr = quat::integrate(qr, robot.omega(qr, s.q, s.omega, disturbance(local_t)), 1e-3);
      qr.normalize();
      OrientationInput in;
      in.q_robot = &qr;
      const OrientationSample& out = dmp.step(1e-3, in);
      all_finite = all_finite && out.q.allFinite() && out.omega.allFinite() && std::isfinite(out.x);
      worst_norm_error = std::max(worst_norm_error, std::abs(out.q.norm() - 1.0));
    }
    EXPECT_TRUE(all_finite) << formulation_name(f);
    EXPECT_LT(worst_norm_error, 1e-12) << formulation_name(f);
  }
}

TEST(Robustness, EveryKindRefusesToStepUntrained) {
  PositionDMP p;
  OrientationDMP o;
  CartesianDMP c;
  EXPECT_THROW(p.step(1e-3), InvalidArgument);
  EXPECT_THROW(o.step(1e-3), InvalidArgument);
  EXPECT_THROW(c.step(1e-3), InvalidArgument);
  EXPECT_THROW(o.rollout(1e-3), InvalidArgument);
  EXPECT_THROW(c.set_goal(CartesianGoal{std::nullopt, quat::identity()}), InvalidArgument);
}

TEST(Robustness, LongAfterTheMotionThePhaseStaysNormalAndTimeDoesNotDrift) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(20);
  dmp.fit(demo.t, demo.q);
  for (long k = 0; k < 1000000; ++k) dmp.step(1e-3);  // 1000 tau
  EXPECT_GE(dmp.phase(), kPhaseFloor);
  EXPECT_TRUE(std::isnormal(dmp.phase()));
  EXPECT_EQ(dmp.sample().t, 1000000 * 1e-3);
  EXPECT_TRUE(dmp.sample().q.allFinite() && dmp.sample().omega.allFinite());
  EXPECT_LT(quat::error(dmp.model().goal, dmp.sample().q).norm(), 1e-9);
}

TEST(Robustness, ARejectedOnlineInputLeavesTheStateUnchanged) {
  const Demo demo = kinesthetic_demo();
  OrientationDMP clean(20), dirty(20);
  Modulation m;
  m.stop = Stop::Tau;
  m.stop_gain = 20.0;
  for (OrientationDMP* d : {&clean, &dirty}) {
    d->fit(demo.t, demo.q);
    d->set_modulation(m);
  }
  const Quat robot = demo.q.row(0).transpose();
  const Quat nan_q(std::nan(""), 0, 0, 0), zero_q = Quat::Zero(), long_q(2, 0, 0, 0);
  const Vec3 inf_v(0, INFINITY, 0), huge_v(0, 0, 2.0 * kMaxMagnitude);
  for (int k = 0; k < 300; ++k) {
    if (k % 3 == 0) {
      for (const Quat* bad : {&nan_q, &zero_q, &long_q}) {
        OrientationInput in;
        in.q_robot = bad;
        EXPECT_THROW(dirty.step(1e-3, in), InvalidArgument);
      }
      OrientationInput in;
      in.q_robot = &robot;
      in.z_c = &inf_v;
      EXPECT_THROW(dirty.step(1e-3, in), InvalidArgument);
      in.z_c = &huge_v;  // finite, but past what any robot gives (kMaxMagnitude)
      EXPECT_THROW(dirty.step(1e-3, in), InvalidArgument);
      in.z_c = nullptr;
      in.e_c = &huge_v;
      EXPECT_THROW(dirty.step(1e-3, in), InvalidArgument);
      EXPECT_THROW(dirty.step(std::nan(""), OrientationInput{&robot}), InvalidArgument);
      EXPECT_THROW(dirty.set_goal(zero_q), InvalidArgument);
    }
    const OrientationInput in{&robot};
    const OrientationSample &a = clean.step(1e-3, in), &b = dirty.step(1e-3, in);
    ASSERT_EQ(a.t, b.t);
    ASSERT_TRUE((a.q.array() == b.q.array()).all() && a.tau == b.tau);
  }
}

// One rule for the default damping, read by Python too (_core.Gains).
TEST(Gains, BetaZDampsCriticallyUnlessGiven) {
  EXPECT_EQ(Gains{}.beta_z, kCriticalDamping * Gains{}.alpha_z);
  EXPECT_EQ(Gains::with(100.0).beta_z, 25.0);
  EXPECT_EQ(Gains::with(100.0, 10.0).beta_z, 10.0);
  EXPECT_EQ(Gains::with(100.0, std::nullopt, 2.0).alpha_x, 2.0);
  try {
    Gains::with(-1.0);
    FAIL() << "alpha_z = -1 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("alpha_z"), std::string::npos) << e.what();
  }
  EXPECT_THROW(Gains::with(60.0, 0.0), InvalidArgument);
}

// Every gain has a range from what the integrator carries, checked where it
// enters, with the argument named and the range printed.
TEST(Ranges, AGainOutOfItsRangeIsRefusedNamingIt) {
  const auto refused = [](auto&& call, const std::string& start) {
    try {
      call();
      ADD_FAILURE() << "accepted: " << start;
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(start, 0), 0u) << e.what();
    }
  };
  refused([] { Gains::with(1e300); }, "alpha_z: must be a finite number in (0, 10000], got 1e+300");
  refused([] { Gains::with(60.0, 1e5); }, "beta_z: must be a finite number in (0, 10000], got 100000");
  for (const double alpha_x : {1e-300, 5e-4, 101.0, 700.0})
    refused([&] { Gains::with(60.0, std::nullopt, alpha_x); }, "alpha_x: must be a finite number in [0.001, 100]");
  EXPECT_NO_THROW(Gains::with(kMaxGain, kMaxGain, kMaxAlphaX));
  EXPECT_NO_THROW(Gains::with(60.0, std::nullopt, kMinAlphaX));
  Modulation m;
  m.stop = Stop::Tau;
  m.stop_gain = 1e308;
  refused([&] { m.validate(); }, "stop_gain: must be a finite number in (0, 1e+06], got 1e+308");
  m = Modulation{};
  m.coupling = Coupling::Spatial;
  m.coupling_gain = 20000.0;
  refused([&] { m.validate(); }, "coupling_gain: must be a finite number in (0, 10000], got 20000");
  refused([] { check_filter_gain(1e6); }, "filter_gain: must be a finite number in [0, 1e4]");
  EXPECT_NO_THROW(check_filter_gain(kMaxGain));
}

// The fastest gains of their ranges run finite at 1 kHz: alpha_z = 10^4, an
// underdamped beta_z >> alpha_z / 4 (its sqrt(alpha_z beta_z) sets the
// substeps), the largest coupling gain pulling toward a robot held away.
// (Ude's fit refuses such gains on this 191 deg demo: its (8) would amplify
// deviations 1e274-fold, ude_stability.hpp.)
TEST(Ranges, TheFastestGainsOfTheirRangesRunFiniteAt1kHz) {
  const Demo demo = kinesthetic_demo();
  for (const Gains& g : {Gains::with(kMaxGain), Gains::with(60.0, kMaxGain), Gains::with(kMaxGain, kMaxGain)}) {
    OrientationDMP dmp(30, g, Formulation::Error);
    dmp.fit(demo.t, demo.q);
    const OrientationTrajectory tr = dmp.rollout(1e-3, 1.5);
    EXPECT_TRUE(finite(tr)) << " alpha_z " << g.alpha_z << " beta_z " << g.beta_z;
    EXPECT_LT(final_error(tr, dmp.model().goal), 1e-2) << " alpha_z " << g.alpha_z << " beta_z " << g.beta_z;
  }
  for (Formulation f : kBoth) {
    OrientationDMP coupled(30, Gains{}, f);
    coupled.fit(demo.t, demo.q);
    Modulation m;
    m.coupling = Coupling::Spatial;
    m.coupling_gain = kMaxGain;
    coupled.set_modulation(m);
    coupled.reset();
    const Quat robot = quat::mul(quat::exp(Vec3(0.0, 0.3, 0.0)), demo.q.row(0).transpose());
    for (int k = 0; k < 1500; ++k) {
      const OrientationSample& s = coupled.step(1e-3, OrientationInput{&robot});
      ASSERT_TRUE(s.q.allFinite() && s.omega.allFinite() && s.omega.norm() < 1e3) << formulation_name(f) << " t " << s.t;
    }
  }
}
