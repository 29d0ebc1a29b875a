// The README's C++ quick start: fit an orientation DMP to a demonstration,
// roll it out to a new goal, then run it online, one 1 ms step at a time.
#include <cstdio>

#include "qdmp/dmp/orientation_dmp.hpp"

int main() {
  using namespace qdmp;
  // The demonstration (your recording goes here): 1 s at 1 kHz, turning from
  // q0 to the goal along a minimum-jerk profile; t (N), q (N x 4) [w, x, y, z].
  const int n = 1001;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 1.0);
  const Quat q0 = Quat(-0.0092, -0.7126, 0.7015, 0.0090).normalized();
  const Quat goal = Quat(0.8104, 0.3364, 0.2141, 0.4293).normalized();
  const Vec3 e0 = quat::error(goal, q0);  // e_Q = 2 log(goal conj(q0)), eq. (9)
  QuatStack q(n, 4);
  for (int k = 0; k < n; ++k) {
    const double s = t[k] * t[k] * t[k] * (10.0 - 15.0 * t[k] + 6.0 * t[k] * t[k]);
    q.row(k) = quat::from_error(goal, (1.0 - s) * e0).transpose();
  }

  OrientationDMP dmp(/*n_kernels=*/60, Gains{60.0, 15.0, kDefaultAlphaX}, Formulation::Error);
  dmp.fit(t, q);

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
