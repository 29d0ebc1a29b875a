// C++ benchmarks of the hot paths (Google Benchmark). `make bench` runs them
// with repetitions and bench/summarize_cpp.py prints medians against the
// targets of bench/README.md and the slopes of the sweeps.
#include <benchmark/benchmark.h>

#include <chrono>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/paper/experiment.hpp"
#include "qdmp/robot/rt_loop.hpp"
#include "wiping.hpp"

using namespace qdmp;

namespace {

const Demo& demo() {
  static const Demo d = kinesthetic_demo();
  return d;
}

Demo demo_with(int samples) {
  DemoSpec spec;
  spec.samples = samples;
  return kinesthetic_demo(spec);
}

const Quat kQ = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();
const Quat kG = Quat(0.8104, 0.3364, 0.2141, 0.4293).normalized();

}  // namespace

static void BM_quat_log(benchmark::State& s) {
  Quat q = kQ;
  for (auto _ : s) {
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(quat::log(q));
  }
}
BENCHMARK(BM_quat_log);

static void BM_quat_exp(benchmark::State& s) {
  Vec3 v(0.3, -0.2, 0.9);
  for (auto _ : s) {
    benchmark::DoNotOptimize(v);
    benchmark::DoNotOptimize(quat::exp(v));
  }
}
BENCHMARK(BM_quat_exp);

static void BM_quat_error(benchmark::State& s) {
  Quat q = kQ, g = kG;
  for (auto _ : s) {
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(quat::error(g, q));
  }
}
BENCHMARK(BM_quat_error);

static void BM_quat_dq_dlog(benchmark::State& s) {
  Quat q = kQ;
  for (auto _ : s) {
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(quat::dq_dlog(q));
  }
}
BENCHMARK(BM_quat_dq_dlog);

static void BM_quat_dlog_dq(benchmark::State& s) {
  Quat q = kQ;
  for (auto _ : s) {
    benchmark::DoNotOptimize(q);
    benchmark::DoNotOptimize(quat::dlog_dq(q));
  }
}
BENCHMARK(BM_quat_dlog_dq);

// One online step; the run is reset every 1000 steps (outside the timing) so
// the phase covers the whole motion. Pausing the timing costs about 6 us, 6 ns
// a step here; a benchmark that must start again more often times its steps
// itself (steps_after_each).
template <class Dmp, class Step>
void step_loop(benchmark::State& s, Dmp& dmp, Step&& step) {
  int k = 0;
  for (auto _ : s) {
    if (++k == 1000) {
      s.PauseTiming();
      dmp.reset();
      k = 0;
      s.ResumeTiming();
    }
    benchmark::DoNotOptimize(step());
  }
}

// `steps` online steps after each restart(), timed by the clock and reported
// per step (UseManualTime), so that the restart, which a benchmark needs every
// 100 steps here, costs nothing and no pause of the timing does either.
template <class Restart, class Step>
void steps_after_each(benchmark::State& s, int steps, Restart&& restart, Step&& step) {
  using Clock = std::chrono::steady_clock;
  for (auto _ : s) {
    restart();
    const Clock::time_point start = Clock::now();
    for (int k = 0; k < steps; ++k) benchmark::DoNotOptimize(step());
    s.SetIterationTime(std::chrono::duration<double>(Clock::now() - start).count() / steps);
  }
}

static void BM_step_orientation(benchmark::State& s) {
  const Formulation f = s.range(0) ? Formulation::Ude : Formulation::Error;
  const Integrator integrator = s.range(3) ? Integrator::SemiImplicitEuler : Integrator::RungeKutta4;
  OrientationDMP dmp(static_cast<int>(s.range(1)), Gains{}, f);
  dmp.fit(demo().t, demo().q);
  dmp.set_integrator(integrator);
  // range(2): 1 tau adaptation (27) with spatial coupling, 2 phase stopping (26); the robot measured.
  if (s.range(2)) {
    Modulation m;
    m.stop = s.range(2) == 1 ? Stop::Tau : Stop::Phase;
    m.stop_gain = 10.0;
    if (s.range(2) == 1) {
      m.coupling = Coupling::Spatial;
      m.coupling_gain = 2.0;
    }
    dmp.set_modulation(m);
  }
  dmp.reset();
  const Quat robot = demo().q.row(0).transpose();
  OrientationInput in;
  if (s.range(2)) in.q_robot = &robot;
  step_loop(s, dmp, [&] { return dmp.step(1e-3, in).q[0]; });
  s.SetLabel(std::string(formulation_name(f)) + ", " + integrator_name(integrator) +
             (s.range(2) == 1 ? " +tau stop +spatial coupling" : s.range(2) == 2 ? " +phase stop" : ""));
}
BENCHMARK(BM_step_orientation)->ArgsProduct({{0, 1}, {60}, {0, 1}, {0, 1}});
BENCHMARK(BM_step_orientation)->ArgsProduct({{0, 1}, {60}, {2}, {0}});
BENCHMARK(BM_step_orientation)->ArgsProduct({{0}, {10, 30, 60, 120, 240}, {0}, {0}})->Name("sweep_kernels_step");

// The plain path (StepPath::Plain: every kernel summed, the separate
// relations for the sample) of the steps above, rk4, no modulation: what the
// fast path buys. Position and Cartesian: /2 and /3.
static void BM_step_plain_path(benchmark::State& s) {
  if (s.range(0) == 2) {
    PositionDMP dmp(60);
    dmp.fit(demo().t, demo().y);
    dmp.set_step_path(StepPath::Plain);
    dmp.reset();
    step_loop(s, dmp, [&] { return dmp.step(1e-3).y[0]; });
    s.SetLabel("position, plain path");
    return;
  }
  if (s.range(0) == 3) {
    CartesianDMP dmp(60, Gains{}, Formulation::Error);
    dmp.fit(demo().t, demo().y, demo().q);
    dmp.set_step_path(StepPath::Plain);
    dmp.reset();
    step_loop(s, dmp, [&] { return dmp.step(1e-3).q[0]; });
    s.SetLabel("cartesian, plain path");
    return;
  }
  const Formulation f = s.range(0) ? Formulation::Ude : Formulation::Error;
  OrientationDMP dmp(60, Gains{}, f);
  dmp.fit(demo().t, demo().q);
  dmp.set_step_path(StepPath::Plain);
  dmp.reset();
  step_loop(s, dmp, [&] { return dmp.step(1e-3).q[0]; });
  s.SetLabel(std::string(formulation_name(f)) + ", rk4, plain path");
}
BENCHMARK(BM_step_plain_path)->DenseRange(0, 3);

// A step while the goal filter (25) moves the goal (gain 20; the goal is set
// anew after each reset, every 1000 steps, and the filter runs longer than
// that): the goal is then part of the integrated state, turning with (25)
// at every stage.
static void BM_step_goal_filter(benchmark::State& s) {
  const Formulation f = s.range(0) ? Formulation::Ude : Formulation::Error;
  OrientationDMP dmp(60, Gains{}, f);
  dmp.fit(demo().t, demo().q);
  const Quat goal = quat::mul(quat::exp(Vec3(0.0, 0.15, 0.0)), dmp.model().goal);
  dmp.reset();
  dmp.set_goal(goal, 20.0);
  int k = 0;
  for (auto _ : s) {
    if (++k == 1000) {
      s.PauseTiming();
      dmp.reset();
      dmp.set_goal(goal, 20.0);
      k = 0;
      s.ResumeTiming();
    }
    benchmark::DoNotOptimize(dmp.step(1e-3).q[0]);
  }
  s.SetLabel(std::string(formulation_name(f)) + ", rk4, goal filter moving the goal");
}
BENCHMARK(BM_step_goal_filter)->Arg(0)->Arg(1);

// A step at t = 0.5 tau and at t = 1000 tau (long after the motion, where the
// phase would otherwise be subnormal): the cost must not depend on how long
// the DMP has run. The run goes back to the state reached there (a copy,
// untimed) every 100 steps, so the steps timed lie within 0.1 tau after it
// (the demo's tau is 1 s).
static void BM_step_after(benchmark::State& s) {
  const Formulation f = s.range(0) ? Formulation::Ude : Formulation::Error;
  OrientationDMP dmp(60, Gains{}, f);
  dmp.fit(demo().t, demo().q);
  dmp.reset();
  const long steps = s.range(1) == 0 ? 500 : 1000000;  // 0.5 tau or 1000 tau at 1 ms
  for (long k = 0; k < steps; ++k) dmp.step(1e-3);
  const OrientationDMP reached = dmp;
  steps_after_each(s, 100, [&] { dmp = reached; }, [&] { return dmp.step(1e-3).q[0]; });
  s.SetLabel(std::string(formulation_name(f)) + (s.range(1) == 0 ? " at t = 0.5 tau" : " at t = 1000 tau"));
}
BENCHMARK(BM_step_after)->ArgsProduct({{0, 1}, {0, 1}})->UseManualTime();

static void BM_step_position(benchmark::State& s) {
  PositionDMP dmp(60);
  dmp.fit(demo().t, demo().y);
  dmp.reset();
  step_loop(s, dmp, [&] { return dmp.step(1e-3).y[0]; });
}
BENCHMARK(BM_step_position);

static void BM_step_cartesian(benchmark::State& s) {
  CartesianDMP dmp(60, Gains{}, Formulation::Error);
  dmp.fit(demo().t, demo().y, demo().q);
  dmp.reset();
  step_loop(s, dmp, [&] { return dmp.step(1e-3).q[0]; });
}
BENCHMARK(BM_step_cartesian);

// A Cartesian step with three 2 cm spheres centred on the demo's path.
static void BM_step_cartesian_obstacles(benchmark::State& s) {
  CartesianDMP dmp(60, Gains{}, Formulation::Error);
  dmp.fit(demo().t, demo().y, demo().q);
  std::vector<Obstacle> on_path;
  for (double at : {0.3, 0.5, 0.7})
    on_path.push_back(Obstacle::sphere(demo().y.row(static_cast<Eigen::Index>(at * (demo().y.rows() - 1))).transpose(), 0.02));
  dmp.set_obstacles(on_path);
  dmp.reset();
  step_loop(s, dmp, [&] { return dmp.step(1e-3).q[0]; });
}
BENCHMARK(BM_step_cartesian_obstacles);

// One via-point update between two cycles (60 kernels, a point 5 cm and 0.1 rad off the demo at 40 % of
// it, moved by 1 cm each time so that every update changes the plan): 0 position, 1 orientation, 2 Cartesian.
static void BM_via_point_update(benchmark::State& s) {
  const Eigen::Index k = static_cast<Eigen::Index>(0.4 * (demo().t.size() - 1));
  const double at = demo().t[k];
  Eigen::VectorXd y = demo().y.row(k).transpose();
  y[1] += 0.05;
  const Quat q = quat::mul(quat::exp(Vec3(0.0, 0.0, 0.05)), Quat(demo().q.row(k).transpose()));
  std::vector<ViaPoint> points = {ViaPoint{at, s.range(0) == 1 ? std::nullopt : std::optional<Eigen::VectorXd>(y),
                                           s.range(0) == 0 ? std::nullopt : std::optional<Quat>(q)}};
  PositionDMP position(60);
  OrientationDMP orientation(60);
  CartesianDMP cartesian(60);
  if (s.range(0) == 0) position.fit(demo().t, demo().y);
  if (s.range(0) == 1) orientation.fit(demo().t, demo().q);
  if (s.range(0) == 2) cartesian.fit(demo().t, demo().y, demo().q);
  long n = 0;
  for (auto _ : s) {
    points[0].time = at + (n++ % 2 ? 0.01 : -0.01);
    if (s.range(0) == 0) position.set_via_points(points);
    if (s.range(0) == 1) orientation.set_via_points(points);
    if (s.range(0) == 2) cartesian.set_via_points(points);
  }
  s.SetLabel(s.range(0) == 0 ? "position" : s.range(0) == 1 ? "orientation" : "cartesian");
}
BENCHMARK(BM_via_point_update)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

// A rhythmic step (50 kernels, alpha_z 10, 1 ms) of the wiping recording of
// wiping.hpp: 0 position (3-D), 1 orientation, 2 Cartesian.
static void BM_step_rhythmic(benchmark::State& s) {
  const bench::Wiping w;
  const Eigen::VectorXd& t = w.t;
  const RowMatrix& y = w.y;
  const QuatStack& q = w.q;
  if (s.range(0) == 0) {
    RhythmicPositionDMP dmp;
    dmp.fit(t, y);
    dmp.reset();
    step_loop(s, dmp, [&] { return dmp.step(1e-3).y[0]; });
  } else if (s.range(0) == 1) {
    RhythmicOrientationDMP dmp;
    dmp.fit(t, q);
    dmp.reset();
    step_loop(s, dmp, [&] { return dmp.step(1e-3).q[0]; });
  } else {
    RhythmicCartesianDMP dmp;
    dmp.fit(t, y, q);
    dmp.reset();
    step_loop(s, dmp, [&] { return dmp.step(1e-3).q[0]; });
  }
  s.SetLabel(s.range(0) == 0 ? "rhythmic position, 3-D" : s.range(0) == 1 ? "rhythmic orientation" : "rhythmic Cartesian");
}
BENCHMARK(BM_step_rhythmic)->DenseRange(0, 2);

static void BM_rollout_1000(benchmark::State& s) {
  OrientationDMP dmp(60, Gains{}, s.range(0) ? Formulation::Ude : Formulation::Error);
  dmp.fit(demo().t, demo().q);
  OrientationTrajectory out(1001, dmp.system());
  for (auto _ : s) {
    dmp.reset();
    dmp.rollout_into(1e-3, 1001, [&](Eigen::Index k, const OrientationSample& sample) { out.store(k, sample); });
    benchmark::DoNotOptimize(out.q.data());
  }
  s.SetLabel(s.range(0) ? "ude" : "error");
}
BENCHMARK(BM_rollout_1000)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

static void BM_fit(benchmark::State& s) {
  const Demo d = s.range(1) == 1000 ? demo() : demo_with(static_cast<int>(s.range(1)) + 1);
  OrientationDMP dmp(static_cast<int>(s.range(0)), Gains{}, Formulation::Error);
  for (auto _ : s) {
    dmp.fit(d.t, d.q);
    benchmark::DoNotOptimize(dmp.model().weights.data());
  }
}
BENCHMARK(BM_fit)->Args({60, 1000})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_fit)->ArgsProduct({{10, 30, 60, 120, 240}, {1000}})->Name("sweep_kernels_fit")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_fit)->ArgsProduct({{60}, {1000, 10000, 100000}})->Name("sweep_samples_fit")->Unit(benchmark::kMicrosecond);

static void BM_loop_cycle(benchmark::State& s) {
  using namespace qdmp::robot;
  DemoSpec spec = experiment_demo_spec();
  const Demo d = kinesthetic_demo(spec);
  KinematicChain arm = lwr4p();
  OrientationDMP dmp(60, Gains{}, Formulation::Error);
  dmp.fit(d.t, d.q);
  const JointVector q0 = experiment_start(arm, dmp.model().q0);
  LoopConfig config;
  config.wall_clock = false;
  config.duration = 5.0;
  SimulatedArm robot(q0);
  dmp.reset();
  ControlLoop loop(arm, robot, dmp, config);
  loop.prepare();
  Eigen::Index k = 0;
  for (auto _ : s) {
    loop.cycle(k);
    if (++k == loop.cycles()) {
      s.PauseTiming();
      dmp.reset();
      robot = SimulatedArm(q0);
      k = 0;
      s.ResumeTiming();
    }
  }
  s.SetLabel("DMP step + FK + Jacobian + damped pinv + limits");
}
BENCHMARK(BM_loop_cycle);

BENCHMARK_MAIN();
