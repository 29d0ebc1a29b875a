// A rhythmic Cartesian DMP in C++: four cycles of a wiping motion recorded
// with a little noise, its period estimated, then a run at 1 kHz that turns
// faster and wider through the filter and comes to rest at the anchor.
#include <cmath>
#include <cstdio>
#include <random>

#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"

int main() {
  using namespace qdmp;
  // The recording: 250 Hz, a figure eight and a rocking tool, period 1.4 s.
  const Eigen::Index n = 1401;
  Eigen::VectorXd t(n);
  RowMatrix y(n, 3);
  QuatStack q(n, 4);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1e-4);
  for (Eigen::Index k = 0; k < n; ++k) {
    t[k] = 0.004 * static_cast<double>(k);
    const double a = 2.0 * kPi * t[k] / 1.4 + 2.0;
    y.row(k) << 0.5 + 0.12 * std::sin(a) + noise(rng), 0.05 * std::sin(2.0 * a) + noise(rng), 0.3 + noise(rng);
    q.row(k) = quat::exp(Vec3(0.1 * std::sin(a), 0.05 * std::cos(a), 0.0)).transpose();
  }
  RhythmicCartesianDMP dmp;  // 50 kernels, alpha_z = 10
  dmp.fit(t, y, q);          // the period estimated (RhythmicFitOptions{period} gives it)
  std::printf("period estimated: %.4f s\n", dmp.model().position.period);

  dmp.reset();
  for (int k = 0; k < 7000; ++k) {
    if (k == 2000) {  // faster and wider, smoothly
      RhythmicCartesianTarget target = dmp.system().target();
      target.position.period = target.orientation.period = 1.0;
      target.position.amplitude *= 1.5;
      dmp.set_goal(target, 8.0);
    }
    if (k == 4000) {  // to rest at the anchor in about two periods
      RhythmicCartesianTarget target = dmp.system().target();
      target.position.amplitude.setZero();
      target.orientation.amplitude.setZero();
      dmp.set_goal(target, std::log(1000.0) / 2.0);
    }
    dmp.step(1e-3);
  }
  const CartesianSample& s = dmp.sample();
  std::printf("after %.1f s: %.2g m from the anchor, at %.2g m/s\n", s.t, (s.y - dmp.goal().position.anchor).norm(),
              s.yd.norm());
  return 0;
}
