// How a DMP step integrates over dt: equal substeps short enough for the
// explicit scheme to stay stable and accurate, each advancing the phase and the
// transformation system with the derivatives of the previous evaluation.
#pragma once

#include <cmath>
#include <string>

#include "qdmp/errors.hpp"

namespace qdmp {

// The explicit integration of a transformation system stays stable and
// accurate while dt * alpha_z / tau (and dt * filter gain) is at most this; a
// longer step is split into equal substeps, each with the step's inputs, so
// a tiny tau or a coarse dt still gives a finite, accurate run.
constexpr double kMaxStepRatio = 0.1;

// At most this many substeps a step (about 0.2 ms of work): a step that would
// need more is an error rather than a silent stall of a control loop.
constexpr int kMaxSubsteps = 1000;

inline int substeps(double dt, double rate) {
  const double r = dt * rate;
  if (!(r > kMaxStepRatio)) return 1;
  if (!(r <= kMaxSubsteps * kMaxStepRatio))
    fail("dt", "is too long for this tau and these gains (it would need more than 1000 substeps): use dt <= " +
                   std::to_string(kMaxSubsteps * kMaxStepRatio / rate));
  return static_cast<int>(std::ceil(r / kMaxStepRatio));
}

// One step over dt: in substeps(dt, fastest_rate) equal substeps h, advance
// the phase at the current timing's rate and integrate the transformation
// system with integrate(h); between substeps evaluate() refreshes the
// derivatives (and `timing`) with the step's inputs.
template <class Stepper, class Timing, class Integrate, class Evaluate>
void advance_in_substeps(double dt, double fastest_rate, Stepper& stepper, double& x, const Timing& timing,
                         Integrate&& integrate, Evaluate&& evaluate) {
  const int n = substeps(dt, fastest_rate);
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    if (i > 0) evaluate();
    x = stepper.advance(x, timing.phase_rate, h);
    integrate(h);
  }
}

}  // namespace qdmp
