// The embedded default demonstration: a deterministic, kinesthetic-like
// recording from the paper's case-1 start to its goal (docs/demo.md says why
// each feature is there).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

#include "qdmp/errors.hpp"
#include "qdmp/lie/quaternion.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

struct DemoSpec {
  Quat q0 = Quat(-0.0092, -0.7126, 0.7015, 0.0090);  // the paper's case-1 start
  Quat goal = Quat(0.8104, 0.3364, 0.2141, 0.4293);  // and goal
  double duration = 1.0;                             // s
  int samples = 1001;                                // dt = duration / (samples - 1)
  // Excursion of the error trajectory off the straight (fixed-axis) path, in
  // rad: the rotation axis turns along the way, as in a hand-guided motion.
  double axis_excursion = 1.2;
  // The hand first turns further away from the goal: the error's component
  // along e0 is scaled by 1 + wind_up sin(pi p), so |e_Q| rises above its
  // start (beyond pi, where the classic formulation is least linear) before
  // it falls.
  double wind_up = 0.5;
  // The recording starts this fraction into a minimum-jerk motion, so the
  // first sample is already moving (the end is at rest).
  double start_progress = 0.1;
  double noise = 0.002;          // std of the rotation noise per sample, rad
  double filter_cutoff = 12.0;   // Hz, zero-phase low-pass applied when noise > 0
  std::uint32_t seed = 1;
  Eigen::Vector3d y0 = Eigen::Vector3d(0.45, -0.10, 0.60);    // m
  Eigen::Vector3d y_goal = Eigen::Vector3d(0.55, 0.15, 0.45);  // m

  void validate() const {
    quat::checked_unit(q0, "q0");
    quat::checked_unit(goal, "goal");
    require_positive(duration, "duration");
    require(samples >= 3, "samples", "must be >= 3");
    require(std::isfinite(axis_excursion), "axis_excursion", "must be finite");
    require(std::isfinite(wind_up) && wind_up > -1.0, "wind_up", "must be a finite number > -1");
    require(std::isfinite(start_progress) && start_progress >= 0.0 && start_progress < 1.0, "start_progress",
            "must be in [0, 1)");
    require(std::isfinite(noise) && noise >= 0.0, "noise", "must be a finite number >= 0");
    require_positive(filter_cutoff, "filter_cutoff");
  }
};

struct Demo {
  Eigen::VectorXd t;
  QuatStack q;
  RowMatrix y;
};

namespace detail {
// 10 u^3 - 15 u^4 + 6 u^5 (minimum jerk from 0 to 1).
inline double minimum_jerk(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }

// Gaussian numbers from mt19937-style 32-bit output by Box-Muller, written
// out so that the demo is the same with every standard library.
class Gaussian {
 public:
  explicit Gaussian(std::uint32_t seed) : state_(seed ? seed : 1u) {}
  double operator()() {
    const double u1 = (next() + 1.0) / 4294967297.0, u2 = next() / 4294967296.0;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }

 private:
  double next() {  // xorshift32
    state_ ^= state_ << 13;
    state_ ^= state_ >> 17;
    state_ ^= state_ << 5;
    return static_cast<double>(state_);
  }
  std::uint32_t state_;
};

// Forward-backward first-order low-pass of each column (zero phase).
inline void zero_phase_lowpass(Eigen::Ref<RowMatrix> rows, double dt, double cutoff) {
  const double rc = 1.0 / (2.0 * kPi * cutoff), a = dt / (rc + dt);
  for (Eigen::Index k = 1; k < rows.rows(); ++k) rows.row(k) = rows.row(k - 1) + a * (rows.row(k) - rows.row(k - 1));
  for (Eigen::Index k = rows.rows() - 2; k >= 0; --k)
    rows.row(k) = rows.row(k + 1) + a * (rows.row(k) - rows.row(k + 1));
}
}  // namespace detail

// The demo: error trajectory
// e(t) = e0 (1 - p) (1 + w sin(pi p)) + a sin(pi p) b1 + a/2 sin(2 pi p) b2
// with p(t) the recorded part of a minimum-jerk profile and b1, b2 unit
// vectors orthogonal to e0 = 2 log(Qg conj(Q0)); Q(t) = exp(-e(t)/2) Qg.
// Positions follow p(t) from y0 to y_goal with a small arc.
inline Demo kinesthetic_demo(const DemoSpec& spec = DemoSpec{}) {
  spec.validate();
  const Quat q0 = spec.q0.normalized(), goal = spec.goal.normalized();
  const Vec3 e0 = quat::error(goal, q0);
  Vec3 helper = std::abs(e0.normalized().x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 b1 = e0.cross(helper).normalized(), b2 = e0.normalized().cross(b1);
  const double s0 = detail::minimum_jerk(spec.start_progress);
  const Eigen::Index n = spec.samples;
  Demo demo{Eigen::VectorXd(n), QuatStack(n, 4), RowMatrix(n, 3)};
  const double dt = spec.duration / (n - 1);
  const Eigen::Vector3d arc = (spec.y_goal - spec.y0).cross(Eigen::Vector3d::UnitZ()).normalized() * 0.05;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = k * dt;
    const double u = spec.start_progress + (1.0 - spec.start_progress) * t / spec.duration;
    const double p = (detail::minimum_jerk(u) - s0) / (1.0 - s0);
    const Vec3 e = (1.0 - p) * (1.0 + spec.wind_up * std::sin(kPi * p)) * e0 + spec.axis_excursion * std::sin(kPi * p) * b1 +
                   0.5 * spec.axis_excursion * std::sin(2.0 * kPi * p) * b2;
    demo.t[k] = t;
    demo.q.row(k) = quat::from_error(goal, e).transpose();
    demo.y.row(k) = (spec.y0 + p * (spec.y_goal - spec.y0) + std::sin(kPi * p) * arc).transpose();
  }
  if (spec.noise > 0.0) {
    detail::Gaussian gaussian(spec.seed);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Vec3 rotation(gaussian(), gaussian(), gaussian());
      demo.q.row(k) = quat::mul(quat::exp(0.5 * spec.noise * rotation), demo.q.row(k).transpose()).transpose();
      demo.y.row(k) += 0.1 * spec.noise * Eigen::RowVector3d(gaussian(), gaussian(), gaussian());
    }
    RowMatrix components = demo.q;
    detail::zero_phase_lowpass(components, dt, spec.filter_cutoff);
    for (Eigen::Index k = 0; k < n; ++k) demo.q.row(k) = components.row(k).normalized();
    detail::zero_phase_lowpass(demo.y, dt, spec.filter_cutoff);
  }
  return demo;
}

}  // namespace qdmp
