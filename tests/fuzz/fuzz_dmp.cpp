// libFuzzer target: arbitrary bytes become a demo, gains, options and a run
// of the DMPs and the quaternion maths. Built with ASan and UBSan by
// `make fuzz`; anything but qdmp::InvalidArgument escaping, a memory error
// or undefined behaviour is a crash. Crashes found are kept as regression
// inputs in tests/fuzz/regressions/ and replayed by `make test-sanitize`.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "qdmp/cartesian_dmp.hpp"
#include "qdmp/quaternion.hpp"

namespace {

class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t byte() { return pos_ < size_ ? data_[pos_++] : 0; }
  double number() {
    double v = 0.0;
    if (pos_ + sizeof v <= size_) {
      std::memcpy(&v, data_ + pos_, sizeof v);
      pos_ += sizeof v;
    }
    return v;
  }
  // A number in a useful range most of the time, raw bits sometimes.
  double value(double scale) {
    const uint8_t mode = byte();
    if (mode < 200) return scale * (static_cast<double>(static_cast<int8_t>(byte())) / 64.0);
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
      dmp.step(dt, input);
    }
  } catch (const qdmp::InvalidArgument&) {
  }
  try {
    PositionDMP dmp(kernels, g, gate);
    dmp.fit(t, y);
    dmp.rollout(in.value(0.01), std::min(0.2, std::abs(in.value(1.0))));
  } catch (const qdmp::InvalidArgument&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  Bytes in(data, size);
  run(in);
  return 0;
}
