// qdmp_consumer MODEL.json DT OUT.csv: loads a saved model of any kind, rolls
// it out from its trained start to its trained goal at step DT and writes one
// row a sample: t, then the position columns (y, yd) and/or the orientation
// columns (q, omega), every number with 17 significant digits.
// qdmp_consumer --fit KIND MODEL.json DT OUT.csv: the reverse direction: fits
// a KIND (position, orientation, cartesian) DMP to the embedded demo in C++,
// saves it and writes its rollout the same way.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <variant>

#include "qdmp/kinesthetic_demo.hpp"
#include "qdmp/model_json.hpp"
#include "qdmp/version.hpp"

namespace {

template <class Row>
void put(std::FILE* f, const Row& row) {
  for (Eigen::Index c = 0; c < row.size(); ++c) std::fprintf(f, ",%.17g", row[c]);
}

// One row a sample: t, then the row of each block.
template <class... Blocks>
void write_rows(std::FILE* f, const Eigen::VectorXd& t, const Blocks&... blocks) {
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    std::fprintf(f, "%.17g", t[k]);
    (put(f, blocks.row(k)), ...);
    std::fputc('\n', f);
  }
}

void write(std::FILE* f, const qdmp::PositionTrajectory& tr) { write_rows(f, tr.t, tr.y, tr.yd); }
void write(std::FILE* f, const qdmp::OrientationTrajectory& tr) { write_rows(f, tr.t, tr.q, tr.omega); }
void write(std::FILE* f, const qdmp::CartesianTrajectory& tr) { write_rows(f, tr.t, tr.y, tr.yd, tr.q, tr.omega); }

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
  if (argc == 6 && std::string(argv[1]) == "--fit") {
    try {
      qdmp::AnyDMP dmp = fitted(argv[2]);
      std::visit([&](const auto& d) { qdmp::save_model(d, argv[3]); }, dmp);
      std::FILE* f = std::fopen(argv[5], "w");
      if (!f) return 1;
      std::visit([&](auto& d) { write(f, d.rollout(std::strtod(argv[4], nullptr))); }, dmp);
      std::fclose(f);
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "qdmp_consumer: %s\n", e.what());
      return 1;
    }
  }
  if (argc != 4) {
    std::fprintf(stderr, "usage: qdmp_consumer MODEL.json DT OUT.csv | --fit KIND MODEL.json DT OUT.csv (qdmp %s)\n", qdmp::kVersion);
    return 2;
  }
  try {
    qdmp::AnyDMP dmp = qdmp::load_model(argv[1]);
    const double dt = std::strtod(argv[2], nullptr);
    std::FILE* f = std::fopen(argv[3], "w");
    if (!f) {
      std::fprintf(stderr, "qdmp_consumer: cannot write %s\n", argv[3]);
      return 1;
    }
    std::visit([&](auto& d) { write(f, d.rollout(dt)); }, dmp);
    std::fclose(f);
    std::printf("%s model of %s: rolled out at dt = %g\n", qdmp::kind_name(dmp), argv[1], dt);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdmp_consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
