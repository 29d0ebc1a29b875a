// Runs `steps` orientation steps of the embedded demo's model (60 kernels,
// 1 ms, reset every 1000 steps): the program that bench/count_instructions.py
// runs under callgrind, whose instruction count, unlike a time, does not
// change with the load of a shared machine. `ude-beyond` is Ude's formulation
// toward the fig. 6 goal, reset every 100 steps, so that every step starts
// at |e_Q| > 3 pi / 2, near the shell 2 pi where its principal log is steepest.
// A fourth argument modulates the run (modulated_steps below).
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"

namespace {
using namespace qdmp;

// The steps of a modulated run, reset every 1000 steps:
//   goal-filter   the goal filter (25) moves the goal (gain 20, set anew at
//                 each reset; the filter runs longer than 1000 steps)
//   phase-stop    phase stopping (26), gain 10, with the robot's orientation
//                 measured (the demo's start, held) at every step
//   tau-coupling  tau adaptation (27), gain 10, and spatial coupling, gain 2,
//                 with the robot measured the same way
// Out of line, as plain_steps: each run's loop is compiled as alone.
__attribute__((noinline)) double modulated_steps(OrientationDMP& dmp, long steps, const char* modulation) {
  const bool goal_filter = std::strcmp(modulation, "goal-filter") == 0;
  const bool phase_stop = std::strcmp(modulation, "phase-stop") == 0;
  const Quat robot = dmp.model().q0;
  OrientationInput in;
  if (!goal_filter) {
    Modulation m;
    m.stop = phase_stop ? Stop::Phase : Stop::Tau;
    m.stop_gain = 10.0;
    if (!phase_stop) {
      m.coupling = Coupling::Spatial;
      m.coupling_gain = 2.0;
    }
    dmp.set_modulation(m);
    in.q_robot = &robot;
  }
  const Quat new_goal = quat::mul(quat::exp(Vec3(0.0, 0.15, 0.0)), dmp.model().goal);
  double sum = 0.0;
  for (long k = 0; k < steps; ++k) {
    if (k % 1000 == 0) {
      dmp.reset();
      if (goal_filter) dmp.set_goal(new_goal, 20.0);
    }
    sum += dmp.step(1e-3, in).q[0];
  }
  return sum;
}

// The steps of a plain run from `start`, reset every `period` steps.
__attribute__((noinline)) double plain_steps(OrientationDMP& dmp, long steps, const OrientationStart& start,
                                             long period) {
  double sum = 0.0;
  for (long k = 0; k < steps; ++k) {
    if (k % period == 0) dmp.reset(start);
    sum += dmp.step(1e-3).q[0];
  }
  return sum;
}
}  // namespace

int main(int argc, char** argv) {
  const char* modulation = argc == 5 ? argv[4] : "";
  const bool modulated = argc == 5;
  if ((argc != 4 && argc != 5) || (modulated && std::strcmp(modulation, "goal-filter") != 0 &&
                                   std::strcmp(modulation, "phase-stop") != 0 &&
                                   std::strcmp(modulation, "tau-coupling") != 0)) {
    std::fprintf(stderr, "usage: %s STEPS error|ude|ude-beyond rk4|euler [goal-filter|phase-stop|tau-coupling]\n",
                 argv[0]);
    return 2;
  }
  const long steps = std::atol(argv[1]);
  const bool beyond = std::strcmp(argv[2], "ude-beyond") == 0;
  const Formulation formulation =
      beyond || std::strcmp(argv[2], "ude") == 0 ? Formulation::Ude : Formulation::Error;
  const Integrator integrator = std::strcmp(argv[3], "euler") == 0 ? Integrator::SemiImplicitEuler
                                                                   : Integrator::RungeKutta4;
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, formulation);
  dmp.fit(demo.t, demo.q);
  dmp.set_integrator(integrator);
  OrientationStart start;
  if (beyond) start.goal = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();  // the fig. 6 goal
  const double sum =
      modulated ? modulated_steps(dmp, steps, modulation) : plain_steps(dmp, steps, start, beyond ? 100 : 1000);
  std::printf("%.17g\n", sum);  // the result is used, so no step is optimised away
  return 0;
}
