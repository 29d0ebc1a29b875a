// qdmp-rollout MODEL.json [--dt DT] [--out FILE.csv]: rolls out a saved model
// of any kind (position, orientation, Cartesian) from its trained start to its
// trained goal at step DT (default 0.001 s) and writes the samples as CSV with
// a header, to FILE.csv or to standard output: t, then y and yd (position),
// q [w, x, y, z] and omega (base frame), every number with 17 significant digits.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <variant>

#include "qdmp/io/model_json.hpp"
#include "qdmp/version.hpp"

namespace {

void header(std::FILE* f, const qdmp::PositionTrajectory& tr) {
  std::fputs("t", f);
  for (Eigen::Index c = 0; c < tr.y.cols(); ++c) std::fprintf(f, ",y%ld", static_cast<long>(c));
  for (Eigen::Index c = 0; c < tr.yd.cols(); ++c) std::fprintf(f, ",yd%ld", static_cast<long>(c));
  std::fputc('\n', f);
}
void header(std::FILE* f, const qdmp::OrientationTrajectory&) { std::fputs("t,qw,qx,qy,qz,wx,wy,wz\n", f); }
void header(std::FILE* f, const qdmp::CartesianTrajectory&) {
  std::fputs("t,x,y,z,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz\n", f);
}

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

void rows(std::FILE* f, const qdmp::PositionTrajectory& tr) { write_rows(f, tr.t, tr.y, tr.yd); }
void rows(std::FILE* f, const qdmp::OrientationTrajectory& tr) { write_rows(f, tr.t, tr.q, tr.omega); }
void rows(std::FILE* f, const qdmp::CartesianTrajectory& tr) { write_rows(f, tr.t, tr.y, tr.yd, tr.q, tr.omega); }

int usage() {
  std::fprintf(stderr, "usage: qdmp-rollout MODEL.json [--dt DT] [--out FILE.csv]   (qdmp %s)\n", qdmp::kVersion);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") return usage();
  double dt = 1e-3;
  std::string out;
  for (int k = 2; k < argc; ++k) {
    const std::string flag = argv[k];
    if (k + 1 >= argc) return usage();
    if (flag == "--dt") {
      char* end = nullptr;
      dt = std::strtod(argv[++k], &end);
      if (*end != '\0' || !(dt > 0.0)) {
        std::fprintf(stderr, "qdmp-rollout: --dt: must be a positive number of seconds, got '%s'\n", argv[k]);
        return 2;
      }
    } else if (flag == "--out") {
      out = argv[++k];
    } else {
      return usage();
    }
  }
  try {
    qdmp::AnyDMP dmp = qdmp::load_model(argv[1]);
    std::FILE* f = out.empty() ? stdout : std::fopen(out.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "qdmp-rollout: --out: cannot write %s\n", out.c_str());
      return 1;
    }
    std::visit([&](auto& d) {
      const auto tr = d.rollout(dt);
      header(f, tr);
      rows(f, tr);
    }, dmp);
    if (f != stdout) std::fclose(f);
    if (!out.empty()) std::printf("%s model of %s: rolled out at dt = %g into %s\n", qdmp::kind_name(dmp), argv[1], dt, out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "qdmp-rollout: %s\n", e.what());
    return 1;
  }
  return 0;
}
