// Runs `steps` orientation steps of the embedded demo's model (60 kernels,
// 1 ms, reset every 1000 steps): the program that bench/count_instructions.py
// runs under callgrind, whose instruction count, unlike a time, does not
// change with the load of a shared machine.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "qdmp/kinesthetic_demo.hpp"
#include "qdmp/orientation_dmp.hpp"

int main(int argc, char** argv) {
  using namespace qdmp;
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s STEPS error|ude rk4|euler\n", argv[0]);
    return 2;
  }
  const long steps = std::atol(argv[1]);
  const Formulation formulation = std::strcmp(argv[2], "ude") == 0 ? Formulation::Ude : Formulation::Error;
  const Integrator integrator = std::strcmp(argv[3], "euler") == 0 ? Integrator::SemiImplicitEuler
                                                                   : Integrator::RungeKutta4;
  const Demo demo = kinesthetic_demo();
  OrientationDMP dmp(60, Gains{}, formulation);
  dmp.fit(demo.t, demo.q);
  dmp.set_integrator(integrator);
  dmp.reset();
  double sum = 0.0;
  for (long k = 0; k < steps; ++k) {
    if (k % 1000 == 0) dmp.reset();
    sum += dmp.step(1e-3).q[0];
  }
  std::printf("%.17g\n", sum);  // the result is used, so no step is optimised away
  return 0;
}
