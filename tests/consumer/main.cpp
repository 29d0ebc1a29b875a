// qdmp_consumer KIND MODEL.json: fits a KIND (position, orientation,
// cartesian) DMP to a demonstration made here in C++ and saves it, for the
// Python tests to load (the reverse direction of qdmp-rollout, examples/cpp).
#include <cmath>
#include <cstdio>
#include <string>
#include <variant>

#include "qdmp/io/model_json.hpp"
#include "qdmp/version.hpp"

namespace {

// 2 s at 200 Hz: a reach of 0.2 m while turning 1 rad about a tilted axis,
// with a cosine profile.
struct Recording {
  Eigen::VectorXd t;
  qdmp::RowMatrix y;
  qdmp::QuatStack q;
};

Recording recording() {
  using namespace qdmp;
  const int n = 401;
  Recording r{Eigen::VectorXd::LinSpaced(n, 0.0, 2.0), RowMatrix(n, 3), QuatStack(n, 4)};
  const Vec3 axis = Vec3(0.3, -0.2, 1.0).normalized();
  for (int k = 0; k < n; ++k) {
    const double s = 0.5 - 0.5 * std::cos(kPi * r.t[k] / 2.0);
    r.y.row(k) = Vec3(0.4 + 0.2 * s, -0.1 * s, 0.5 + 0.05 * s).transpose();
    r.q.row(k) = quat::exp(0.5 * s * axis).transpose();
  }
  return r;
}

qdmp::AnyDMP fitted(const std::string& kind) {
  using namespace qdmp;
  const Recording demo = recording();
  Modulation m;
  m.stop = Stop::Phase;
  m.stop_gain = 20.0;
  if (kind == "position") {
    PositionDMP d(30, Gains{40.0, 10.0, kDefaultAlphaX});
    d.fit(demo.t, demo.y);
    d.set_modulation(m);
    return d;
  }
  if (kind == "orientation") {
    OrientationDMP d(30, Gains{}, Formulation::Ude, LinearGate::Phase);
    d.fit(demo.t, demo.q);
    d.set_modulation(m);
    return d;
  }
  if (kind != "cartesian") throw InvalidArgument("KIND", "must be position, orientation or cartesian");
  CartesianDMP d(30, Gains{}, Formulation::Error);
  d.fit(demo.t, demo.y, demo.q);
  m.rotation_weight = 0.3;
  d.set_modulation(m);
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: qdmp_consumer KIND MODEL.json (qdmp %s)\n", qdmp::kVersion);
    return 2;
  }
  try {
    const qdmp::AnyDMP dmp = fitted(argv[1]);
    std::visit([&](const auto& d) { qdmp::save_model(d, argv[2]); }, dmp);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdmp_consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
