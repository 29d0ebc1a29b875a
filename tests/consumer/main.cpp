// qdmp_consumer KIND MODEL.json: fits a KIND (position, orientation,
// cartesian) DMP to the embedded demo in C++ and saves it, for the Python
// tests to load (the reverse direction of qdmp-rollout, examples/cpp).
#include <cstdio>
#include <string>
#include <variant>

#include "qdmp/kinesthetic_demo.hpp"
#include "qdmp/model_json.hpp"
#include "qdmp/version.hpp"

namespace {

qdmp::AnyDMP fitted(const std::string& kind) {
  using namespace qdmp;
  const Demo demo = kinesthetic_demo();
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
