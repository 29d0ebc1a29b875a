// The benchmarks' rhythmic recording: four cycles of a wiping motion of
// period 1.3 s at 200 Hz, a figure eight in the plane and a rocking tool.
#pragma once

#include <cmath>

#include "qdmp/lie/quaternion.hpp"
#include "qdmp/types.hpp"

namespace qdmp::bench {

struct Wiping {
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(1041, 0.0, 5.2);
  RowMatrix y;
  QuatStack q;

  Wiping() : y(t.size(), 3), q(t.size(), 4) {
    for (Eigen::Index k = 0; k < t.size(); ++k) {
      const double a = 2.0 * kPi * t[k] / 1.3;
      y.row(k) << 0.5 + 0.12 * std::sin(a), 0.05 * std::sin(2.0 * a), 0.3;
      q.row(k) = quat::exp(Vec3(0.2 * std::sin(a), 0.12 * std::sin(2.0 * a + 0.5), 0.08 * std::cos(a))).transpose();
    }
  }
};

}  // namespace qdmp::bench
