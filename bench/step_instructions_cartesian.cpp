// Runs `steps` steps of the embedded demo's 3-D position model or of its
// Cartesian model (error formulation; 60 kernels, 1 ms, reset every 1000
// steps), plain or with three spheres on its path ("obstacles"), for
// bench/count_instructions.py, as bench/step_instructions.cpp does
// for orientation. A program of its own: the compiler inlines a step
// differently when other DMP kinds share its binary (the orientation step
// counts about 10 % more beside these two), and the counts compare the code
// across sessions only if the program around a step stays the same.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"

int main(int argc, char** argv) {
  using namespace qdmp;
  const bool position = argc == 4 && std::strcmp(argv[2], "position") == 0;
  const bool obstacles = argc == 4 && std::strcmp(argv[2], "obstacles") == 0;
  if (argc != 4 || !(position || obstacles || std::strcmp(argv[2], "cartesian") == 0) ||
      !(std::strcmp(argv[3], "rk4") == 0 || std::strcmp(argv[3], "euler") == 0)) {
    std::fprintf(stderr, "usage: %s STEPS position|cartesian|obstacles rk4|euler\n", argv[0]);
    return 2;
  }
  const long steps = std::atol(argv[1]);
  const Integrator integrator = std::strcmp(argv[3], "euler") == 0 ? Integrator::SemiImplicitEuler
                                                                   : Integrator::RungeKutta4;
  const Demo demo = kinesthetic_demo();
  double sum = 0.0;  // printed, so that no step is optimised away
  if (position) {
    PositionDMP dmp(60);
    dmp.fit(demo.t, demo.y);
    dmp.set_integrator(integrator);
    for (long k = 0; k < steps; ++k) {
      if (k % 1000 == 0) dmp.reset();
      sum += dmp.step(1e-3).y[0];
    }
  } else {
    CartesianDMP dmp(60, Gains{}, Formulation::Error);
    dmp.fit(demo.t, demo.y, demo.q);
    dmp.set_integrator(integrator);
    if (obstacles) {  // 2 cm spheres centred on the demo's path at 30, 50 and 70 % of it
      std::vector<Obstacle> on_path;
      for (double at : {0.3, 0.5, 0.7})
        on_path.push_back(Obstacle::sphere(demo.y.row(static_cast<Eigen::Index>(at * (demo.y.rows() - 1))).transpose(), 0.02));
      dmp.set_obstacles(on_path);
    }
    for (long k = 0; k < steps; ++k) {
      if (k % 1000 == 0) dmp.reset();
      sum += dmp.step(1e-3).q[0];
    }
  }
  std::printf("%.17g\n", sum);
  return 0;
}
