// Runs `steps` orientation steps of the embedded demo's model (60 kernels,
// 1 ms, reset every 1000 steps): the program that bench/count_instructions.py
// runs under callgrind, whose instruction count, unlike a time, does not
// change with the load of a shared machine. `ude-beyond` is Ude's formulation
// toward the fig. 6 goal, reset every 100 steps, so that every step starts
// at |e_Q| > 3 pi / 2, near the shell 2 pi where its principal log is steepest.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"

int main(int argc, char** argv) {
  using namespace qdmp;
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s STEPS error|ude|ude-beyond rk4|euler\n", argv[0]);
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
  const long period = beyond ? 100 : 1000;
  double sum = 0.0;
  for (long k = 0; k < steps; ++k) {
    if (k % period == 0) dmp.reset(start);
    sum += dmp.step(1e-3).q[0];
  }
  std::printf("%.17g\n", sum);  // the result is used, so no step is optimised away
  return 0;
}
