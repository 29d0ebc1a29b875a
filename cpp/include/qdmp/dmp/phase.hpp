// The canonical system (4): the phase x that replaces time in every DMP;
// and a rhythmic DMP's phase angle phi, d phi / dt = 2 pi / period.
#pragma once

#include <cmath>

#include "qdmp/errors.hpp"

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
// next to the spring term. The runner integrates log x and takes x as the
// exp of log x floored at kLogPhaseFloor, ln(kPhaseFloor) rounded up.
constexpr double kPhaseFloor = 1e-200;
constexpr double kLogPhaseFloor = -460.5170185988091;  // exp of it is >= kPhaseFloor

// A rhythmic DMP's period (s): 1 ms (a cycle per control period) to about
// eleven days.
constexpr double kMinPeriod = 1e-3;
constexpr double kMaxPeriod = 1e6;

inline void require_period(double period, const char* argument) {
  if (!(std::isfinite(period) && period >= kMinPeriod && period <= kMaxPeriod))
    fail(argument, "must be a period in seconds within [0.001, 1e+06], got " + number_text(period));
}

// A rhythmic rollout without a duration lasts this many periods: the start
// from rest has settled into the cycle after about two.
constexpr double kRhythmicRolloutCycles = 5.0;

}  // namespace qdmp
