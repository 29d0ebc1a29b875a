// Runs `steps` steps of a rhythmic DMP (50 kernels, alpha_z 10, 1 ms, reset
// every 1000 steps) learned from the wiping recording of wiping.hpp, for bench/count_instructions.py, as bench/step_instructions.cpp
// does for the discrete orientation DMP (a program of its own for the same
// reason as bench/step_instructions_cartesian.cpp).
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "wiping.hpp"

int main(int argc, char** argv) {
  using namespace qdmp;
  const char* kinds[] = {"position", "orientation", "cartesian"};
  int kind = -1;
  for (int k = 0; k < 3 && argc == 4; ++k)
    if (std::strcmp(argv[2], kinds[k]) == 0) kind = k;
  if (kind < 0 || !(std::strcmp(argv[3], "rk4") == 0 || std::strcmp(argv[3], "euler") == 0)) {
    std::fprintf(stderr, "usage: %s STEPS position|orientation|cartesian rk4|euler\n", argv[0]);
    return 2;
  }
  const long steps = std::atol(argv[1]);
  const Integrator integrator = std::strcmp(argv[3], "euler") == 0 ? Integrator::SemiImplicitEuler
                                                                   : Integrator::RungeKutta4;
  const bench::Wiping w;
  const Eigen::VectorXd& t = w.t;
  const RowMatrix& y = w.y;
  const QuatStack& q = w.q;
  double sum = 0.0;  // printed, so that no step is optimised away
  const auto run = [&](auto& dmp, auto value) {
    dmp.set_integrator(integrator);
    for (long k = 0; k < steps; ++k) {
      if (k % 1000 == 0) dmp.reset();
      sum += value(dmp.step(1e-3));
    }
  };
  if (kind == 0) {
    RhythmicPositionDMP dmp;
    dmp.fit(t, y);
    run(dmp, [](const PositionSample& s) { return s.y[0]; });
  } else if (kind == 1) {
    RhythmicOrientationDMP dmp;
    dmp.fit(t, q);
    run(dmp, [](const OrientationSample& s) { return s.q[0]; });
  } else {
    RhythmicCartesianDMP dmp;
    dmp.fit(t, y, q);
    run(dmp, [](const CartesianSample& s) { return s.q[0] + s.y[0]; });
  }
  std::printf("%.17g\n", sum);
  return 0;
}
