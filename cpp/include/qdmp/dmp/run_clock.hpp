// A run's time: the samples of a rollout of a duration at a step, and the
// clock of a run, which counts its steps rather than summing dt.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "qdmp/errors.hpp"
#include "qdmp/limits.hpp"

namespace qdmp {

// The period of a 1 kHz control loop (s): the loop's unless given, and the
// step of a rollout unless given (the Python layer's rollouts).
constexpr double kControlPeriod = 1e-3;

// Number of samples of a rollout of `duration` at step dt, both ends included.
inline Eigen::Index rollout_samples(double dt, double duration) {
  require_positive(dt, "dt");
  require(std::isfinite(duration) && duration >= 0.0, "duration", "must be a finite number >= 0");
  const double steps = std::floor(duration / dt + 1e-9);
  if (!(steps < static_cast<double>(kMaxRolloutSamples)))
    fail("duration", "gives more than " + std::to_string(kMaxRolloutSamples) + " samples at this dt");
  return static_cast<Eigen::Index>(steps) + 1;
}

// Time since the start of a run, without the drift of summing dt: while dt
// repeats, t = origin + n dt.
class RunClock {
 public:
  void reset() { origin_ = 0.0, dt_ = 0.0, steps_ = 0, t_ = 0.0; }
  double peek(double dt) const { return dt == dt_ ? origin_ + static_cast<double>(steps_ + 1) * dt : t_ + dt; }
  double advance(double dt) {
    if (dt != dt_) origin_ = t_, dt_ = dt, steps_ = 0;
    ++steps_;
    return t_ = origin_ + static_cast<double>(steps_) * dt;
  }
  double now() const { return t_; }

 private:
  double origin_ = 0.0, dt_ = 0.0, t_ = 0.0;
  long long steps_ = 0;
};

}  // namespace qdmp
