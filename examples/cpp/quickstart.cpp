// The README's C++ quick start: fit an orientation DMP to the embedded demo,
// roll it out to a new goal, then run it online, one 1 ms step at a time.
#include <cstdio>

#include "qdmp/kinesthetic_demo.hpp"
#include "qdmp/orientation_dmp.hpp"

int main() {
  using namespace qdmp;
  const Demo demo = kinesthetic_demo();  // t (N), q (N x 4) [w, x, y, z]

  OrientationDMP dmp(/*n_kernels=*/60, Gains{60.0, 15.0, kDefaultAlphaX}, Formulation::Error);
  dmp.fit(demo.t, demo.q);

  OrientationStart start;
  start.goal = Quat(0.3635, 0.6599, -0.5918, 0.2867).normalized();
  const OrientationTrajectory tr = dmp.rollout(/*dt=*/1e-3, std::nullopt, start);
  std::printf("rollout: %ld samples, final error %.2e rad\n", static_cast<long>(tr.t.size()),
              quat::error(*start.goal, tr.q.row(tr.q.rows() - 1).transpose()).norm());

  dmp.reset();  // online use: allocation-free step()
  for (int k = 0; k < 1000; ++k) {
    const OrientationSample& s = dmp.step(1e-3);  // s.q, s.omega (base frame), s.domega
    if (k % 250 == 0) std::printf("t = %.3f  q = [%.4f %.4f %.4f %.4f]\n", s.t, s.q[0], s.q[1], s.q[2], s.q[3]);
  }
  return 0;
}
