// libFuzzer target: arbitrary bytes become a demo, gains, options and a run
// of the DMPs (discrete and rhythmic) and the quaternion maths; online inputs (measured poses,
// coupling terms, goals, dt) injected into a run, each rejected one leaving
// the state unchanged; huge and tiny finite values among them; model files,
// valid ones mutated and raw bytes, and paths that are no regular file. Built with ASan and UBSan by
// `make fuzz`; anything but qdmp::InvalidArgument escaping, a memory error
// or undefined behaviour is a crash. Crashes found are kept as regression
// inputs in tests/fuzz/regressions/ and replayed by the gtest suites (test_fuzz_regressions.cpp).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include <cstdlib>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/io/model_json.hpp"
#include "qdmp/lie/quaternion.hpp"

namespace {

class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  size_t left() const { return size_ - pos_; }
  std::string rest() {
    std::string out(reinterpret_cast<const char*>(data_ + pos_), size_ - pos_);
    pos_ = size_;
    return out;
  }
  uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  double number() {
    double v = 0.0;
    if (pos_ + sizeof v <= size_) {
      std::memcpy(&v, data_ + pos_, sizeof v);
      pos_ += sizeof v;
    }
    return v;
  }
  // A number in a useful range most of the time, a huge or tiny finite one
  // (+-10^-308 .. 10^308) or raw bits sometimes.
  double value(double scale) {
    const uint8_t mode = byte();
    if (mode < 200) return scale * (static_cast<double>(static_cast<int8_t>(byte())) / 64.0);
    if (mode < 228) return (mode % 2 ? -1.0 : 1.0) * std::pow(10.0, static_cast<int>(byte() % 255) * 616 / 254 - 308);
    return number();
  }

 private:
  const uint8_t* data_;
  size_t size_;
  size_t pos_ = 0;
};

void run(Bytes& in) {
  using namespace qdmp;
  const int n = 1 + in.byte() % 40;
  const int kernels = in.byte() % 70;  // 0 is invalid on purpose
  const Formulation f = in.byte() % 2 ? Formulation::Ude : Formulation::Error;
  const LinearGate gate = in.byte() % 2 ? LinearGate::Phase : LinearGate::None;
  Gains g{in.value(40.0), in.value(10.0), in.value(3.0)};
  Eigen::VectorXd t(n);
  QuatStack q(n, 4);
  RowMatrix y(n, 3);
  double time = 0.0;
  Quat current = quat::identity();
  for (int k = 0; k < n; ++k) {
    time += in.value(0.05);
    t[k] = time;
    const Vec3 turn(in.value(0.3), in.value(0.3), in.value(0.3));
    current = quat::mul(quat::exp(turn), current);
    q.row(k) = (in.byte() % 16 == 0 ? Quat(in.value(2.0), in.value(2.0), in.value(2.0), in.value(2.0)) : current)
                   .transpose();
    y.row(k) << in.value(1.0), in.value(1.0), in.value(1.0);
  }
  // Quaternion maths on arbitrary values must not crash.
  const Quat a = q.row(0).transpose(), b = q.row(n - 1).transpose();
  (void)quat::error(a, b);
  (void)quat::dlog_dq(a.normalized());
  try {
    OrientationDMP dmp(kernels, g, f, gate);
    dmp.fit(t, q);
    OrientationStart start;
    if (in.byte() % 2) start.goal = Quat(in.value(1.0), in.value(1.0), in.value(1.0), in.value(1.0));
    if (in.byte() % 2) start.tau = in.value(2.0);
    Modulation m;
    if (in.byte() % 2) {
      m.stop = in.byte() % 2 ? Stop::Phase : Stop::Tau;
      m.stop_gain = in.value(50.0);
    }
    dmp.set_modulation(m);
    const double dt = in.value(0.01);
    dmp.reset(start);
    for (int k = 0; k < 60; ++k) {
      const Quat robot = q.row(k % n).transpose();
      OrientationInput input;
      input.q_robot = &robot;
      const OrientationSample& s = dmp.step(dt, input);
      if (!(s.q.allFinite() && s.omega.allFinite() && s.domega.allFinite())) std::abort();  // never a NaN sample
    }
  } catch (const qdmp::InvalidArgument&) {
  } catch (const qdmp::Diverged&) {  // a run that left the doubles says so
  }
  try {
    PositionDMP dmp(kernels, g, gate);
    dmp.fit(t, y);
    const PositionTrajectory tr = dmp.rollout(in.value(0.01), std::min(0.2, std::abs(in.value(1.0))));
    if (!(tr.y.allFinite() && tr.yd.allFinite())) std::abort();
  } catch (const qdmp::InvalidArgument&) {
  } catch (const qdmp::Diverged&) {
  }
  // The rhythmic kinds on the same recording: the period estimated or given,
  // the cycle changed online, never a non-finite sample.
  try {
    RhythmicFitOptions options;
    if (in.byte() % 2) options.period = in.value(0.5);
    RhythmicCartesianDMP dmp(kernels, g);
    dmp.fit(t, y, q, options);
    const double dt = in.value(0.01);
    dmp.reset();
    RhythmicCartesianTarget target = dmp.system().target();
    target.position.amplitude = Eigen::Vector3d(in.value(2.0), in.value(2.0), in.value(2.0));
    target.orientation.amplitude = Vec3(in.value(2.0), in.value(2.0), in.value(2.0));
    target.position.period = target.orientation.period = in.value(1.0);
    for (int k = 0; k < 40; ++k) {
      if (k == 10) dmp.set_goal(target, in.value(20.0));
      const CartesianSample& s = dmp.step(dt);
      if (!(s.q.allFinite() && s.omega.allFinite() && s.y.allFinite() && s.ydd.allFinite())) std::abort();
    }
  } catch (const qdmp::InvalidArgument&) {
  } catch (const qdmp::Diverged&) {
  }
}

// A quaternion that is valid most of the time, anything sometimes (NaN, 0, far from unit).
qdmp::Quat quaternion(Bytes& in, const qdmp::Quat& near) {
  using namespace qdmp;
  switch (in.byte() % 8) {
    case 0: return Quat(in.number(), in.number(), in.number(), in.number());
    case 1: return Quat::Zero();
    case 2: return Quat(std::nan(""), 0.0, 0.0, 0.0);
    default: return quat::mul(quat::exp(Vec3(in.value(0.2), in.value(0.2), in.value(0.2))), near);
  }
}

qdmp::Vec3 vector3(Bytes& in) {
  if (in.byte() % 8 == 0) return qdmp::Vec3(in.number(), in.number(), in.number());
  return qdmp::Vec3(in.value(1.0), in.value(1.0), in.value(1.0));
}

bool same(const qdmp::CartesianSample& a, const qdmp::CartesianSample& b) {
  auto eq = [](const auto& x, const auto& y) { return x.size() == y.size() && (x.array() == y.array() || (x.array() != x.array() && y.array() != y.array())).all(); };
  return a.t == b.t && a.x == b.x && a.tau == b.tau && eq(a.y, b.y) && eq(a.yd, b.yd) && eq(a.q, b.q) &&
         eq(a.omega, b.omega) && eq(a.domega, b.domega);
}

// Online inputs injected into a Cartesian run: a rejected call must leave the
// sample exactly as it was.
void run_online(Bytes& in) {
  using namespace qdmp;
  static const Demo demo = kinesthetic_demo(DemoSpec{});
  CartesianDMP dmp(20, Gains{}, in.byte() % 2 ? Formulation::Ude : Formulation::Error);
  dmp.fit(demo.t, demo.y, demo.q);
  if (in.byte() % 4 == 0) {
    // A model whose turns are in its path (a whole turn or more along it, not
    // in e0): a new goal sweeps the goal, and the online inputs act on that.
    CartesianModel swept = dmp.model();
    swept.orientation.path_turn = Vec3(in.value(8.0), in.value(8.0), 7.0 + std::abs(in.value(20.0)));
    CartesianStart start;
    start.q_goal = quaternion(in, demo.q.row(demo.q.rows() - 1).transpose());
    try {
      dmp.set_model(swept);
      dmp.reset(start);
    } catch (const InvalidArgument&) {
      return;
    }
  }
  Modulation m;
  m.stop = static_cast<Stop>(in.byte() % 3);
  m.stop_gain = 1.0 + std::abs(in.value(50.0));
  m.coupling = in.byte() % 2 ? Coupling::Spatial : Coupling::None;
  m.coupling_gain = 1.0 + std::abs(in.value(5.0));
  try {
    dmp.set_modulation(m);
  } catch (const InvalidArgument&) {  // raw bits: a NaN gain, rejected
    return;
  }
  for (int k = 0; k < 200 && in.left() > 0; ++k) {
    const CartesianSample before = dmp.sample();
    const Quat q_robot = quaternion(in, before.q);
    const Eigen::VectorXd y_robot = before.y + Eigen::Vector3d(in.value(0.1), in.value(0.1), in.value(0.1));
    const Eigen::VectorXd y_nan = Eigen::Vector3d(in.number(), 0.0, 0.0);
    const Vec3 z_c = vector3(in), e_c = vector3(in);
    CartesianInput input;
    const uint8_t which = in.byte();
    if (which & 1) input.orientation.q_robot = &q_robot;
    if (which & 2) input.position.y_robot = (which & 64) ? &y_nan : &y_robot;
    if (which & 4) input.orientation.z_c = &z_c;
    if (which & 8) input.orientation.e_c = &e_c;
    const double dt = (which & 16) ? in.number() : 1e-3;
    try {
      if (which & 32) {
        dmp.set_goal(CartesianGoal{std::nullopt, quaternion(in, demo.q.row(demo.q.rows() - 1).transpose())},
                     in.byte() % 2 ? 0.0 : in.value(30.0));
      } else {
        dmp.step(dt, input);
      }
    } catch (const InvalidArgument&) {
      if (!same(dmp.sample(), before)) std::abort();  // a rejected input changed the state
    } catch (const Diverged&) {
      return;  // every later step raises the same until reset()
    }
  }
}

// Model files: a valid one with bytes changed, or raw bytes.
void run_loader(Bytes& in) {
  using namespace qdmp;
  static const std::string discrete = [] {
    const Demo demo = kinesthetic_demo(DemoSpec{});
    CartesianDMP dmp(4);
    dmp.fit(demo.t, demo.y, demo.q);
    return to_json(dmp);
  }();
  static const std::string rhythmic = [] {
    const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(201, 0.0, 2.0);
    RowMatrix y(201, 3);
    QuatStack q(201, 4);
    for (Eigen::Index k = 0; k < 201; ++k) {
      y.row(k) << std::sin(2.0 * kPi * t[k]), 0.0, 0.0;
      q.row(k) = quat::exp(Vec3(0.2 * std::cos(2.0 * kPi * t[k]), 0.0, 0.0)).transpose();
    }
    RhythmicCartesianDMP dmp(4);
    dmp.fit(t, y, q);
    return to_json(dmp);
  }();
  std::string text = in.byte() % 2 ? rhythmic : discrete;
  if (in.byte() % 4 == 0) {
    text = in.rest();
  } else {
    for (int k = 0; k < 8 && in.left() > 1; ++k) {
      const size_t at = (static_cast<size_t>(in.byte()) << 8 | in.byte()) % text.size();
      text[at] = static_cast<char>(in.byte());
    }
  }
  try {
    AnyDMP dmp = dmp_from_json(text, "fuzz.json");
    std::visit([](auto& d) { d.rollout(0.01, 0.05); }, dmp);
  } catch (const InvalidArgument&) {
  } catch (const Diverged&) {  // weights of 1e308, say: refused at the step, never a NaN sample
  }
}

// Model files that are not regular files (a device, a directory, a FIFO
// nobody writes to, a missing path): refused at once, never read or blocked on.
void run_files(Bytes& in) {
  using namespace qdmp;
  static const std::string fifo = [] {
    std::string path = "/tmp/qdmp-fuzz-fifo-" + std::to_string(::getpid());
    ::mkfifo(path.c_str(), 0600);
    return path;
  }();
  const std::string paths[] = {"/dev/null", "/dev/zero", "/", fifo, "/nonexistent/model.json"};
  const std::string& path = paths[in.byte() % 5];
  try {
    (void)read_model_file(path);
    std::abort();  // none of them is a model file
  } catch (const InvalidArgument&) {
  } catch (const FileError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  switch (in.byte() % 4) {
    case 0: run(in); break;
    case 1: run_online(in); break;
    case 2: run_loader(in); break;
    default: run_files(in); break;
  }
  return 0;
}
