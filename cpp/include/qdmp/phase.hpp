// The canonical system (4): the phase x that replaces time in every DMP.
#pragma once

#include <cmath>

namespace qdmp {

// alpha_x = -ln(0.01), so that x(tau) = 0.01 at the end of the motion.
constexpr double kDefaultAlphaX = 4.605170185988091;

// x(t) = exp(-alpha_x t / tau), the solution of (4) with x(0) = 1.
inline double phase_at(double t, double tau, double alpha_x) { return std::exp(-alpha_x * t / tau); }

// The decay rate r in dx/dt = -r x. Plain (4): r = alpha_x / tau. With phase
// stopping (26) the rate is divided by 1 + alpha_px |e_robot|^2, given here
// as `slowdown` (1 when there is no phase stopping).
inline double phase_rate(double alpha_x, double tau, double slowdown = 1.0) {
  return alpha_x / (tau * slowdown);
}

// The phase never falls below this: long after the motion x would otherwise
// decay into subnormal numbers, which make every step many times slower. At
// this floor the forcing term is 1e-200 of its weights, i.e. exactly nothing
// next to the spring term.
constexpr double kPhaseFloor = 1e-200;

// x(t + dt) = x exp(-rate dt) for a rate held constant over the step (exact,
// x stays > 0), floored at kPhaseFloor, with the factor kept while rate and
// dt repeat, as they do in a fixed-period loop without phase stopping.
class PhaseStepper {
 public:
  double advance(double x, double rate, double dt) {
    if (rate != rate_ || dt != dt_) {
      rate_ = rate;
      dt_ = dt;
      factor_ = std::exp(-rate * dt);
    }
    const double next = x * factor_;
    return next > kPhaseFloor ? next : kPhaseFloor;
  }

 private:
  double rate_ = -1.0, dt_ = -1.0, factor_ = 1.0;
};

}  // namespace qdmp
