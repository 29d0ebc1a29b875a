// How a DMP step integrates over dt: equal substeps short enough for the
// explicit scheme to stay stable and accurate, each advancing the phase
// exactly and the transformation system by the chosen scheme: the classical
// Runge-Kutta method of order 4 (the default), or semi-implicit Euler with the
// derivatives of the previous evaluation (order 1, kept for comparison and for
// the numpy reference of tests/python/reference.py).
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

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

enum class Integrator { RungeKutta4, SemiImplicitEuler };

inline const char* integrator_name(Integrator i) { return i == Integrator::RungeKutta4 ? "rk4" : "euler"; }

// One step over dt: in substeps(dt, fastest_rate) equal substeps h, advance
// the phase at the current timing's rate and integrate the transformation
// system with integrate(h, x_start, x_end); between substeps evaluate()
// refreshes the derivatives (and `timing`) with the step's inputs.
template <class Stepper, class Timing, class Integrate, class Evaluate>
void advance_in_substeps(double dt, double fastest_rate, Stepper& stepper, double& x, const Timing& timing,
                         Integrate&& integrate, Evaluate&& evaluate) {
  const int n = substeps(dt, fastest_rate);
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    if (i > 0) evaluate();
    const double x_start = x;
    x = stepper.advance(x, timing.phase_rate, h);
    integrate(h, x_start, x);
  }
}

// The stages of runge_kutta4 for states of type V, kept so that a step
// allocates nothing.
template <class V>
struct RungeKuttaStages {
  V kp[4], kv[4], p, v;

  void resize(Eigen::Index n) {
    for (V* s : {&kp[0], &kp[1], &kp[2], &kp[3], &kv[0], &kv[1], &kv[2], &kv[3], &p, &v}) s->setZero(n);
  }
};

// The phase at the stages of a Runge-Kutta step, exact for the step's rate:
// x(t), x(t + h/2) = sqrt(x(t) x(t + h)), x(t + h).
struct StagePhases {
  double x[3];
  StagePhases(double x_start, double x_end) : x{x_start, std::sqrt(x_start * x_end), x_end} {}
};

// The stage (0: start, 1: middle, 2: end of the step) of Runge-Kutta stage k.
constexpr int kStageTime[4] = {0, 1, 1, 2};

// One classical Runge-Kutta step (order 4) of the pair (p, v) over h, the
// inputs held over the step: derivative(p, v, stage, dp, dv) writes dp/dt and
// dv/dt at the state (p, v) and the stage time kStageTime[stage].
template <class V, class Derivative>
void runge_kutta4(V& p, V& v, double h, RungeKuttaStages<V>& s, Derivative&& derivative) {
  derivative(p, v, 0, s.kp[0], s.kv[0]);
  s.p = p + (0.5 * h) * s.kp[0];
  s.v = v + (0.5 * h) * s.kv[0];
  derivative(s.p, s.v, 1, s.kp[1], s.kv[1]);
  s.p = p + (0.5 * h) * s.kp[1];
  s.v = v + (0.5 * h) * s.kv[1];
  derivative(s.p, s.v, 2, s.kp[2], s.kv[2]);
  s.p = p + h * s.kp[2];
  s.v = v + h * s.kv[2];
  derivative(s.p, s.v, 3, s.kp[3], s.kv[3]);
  p += (h / 6.0) * (s.kp[0] + 2.0 * s.kp[1] + 2.0 * s.kp[2] + s.kp[3]);
  v += (h / 6.0) * (s.kv[0] + 2.0 * s.kv[1] + 2.0 * s.kv[2] + s.kv[3]);
}

}  // namespace qdmp
