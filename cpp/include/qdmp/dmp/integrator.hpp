// The one integrator shape of every DMP: a flow gives its state's time
// derivative, and the explicit methods below are written once over that.
// The state is a vector: where a system moves on a manifold (a unit
// quaternion), its state is the chart of the step's start, in which a state
// moves along a tangent vector by vector addition, and `project` re-centres
// the chart after each step. The runner (dmp.hpp) builds the flow of a run
// from its transformation system and the phase; the systems never integrate
// themselves.
//
// A flow provides, for its State (an Eigen column vector):
//   void derivative(const State& s, State& out)   ds/dt at s
//   void project(State& s)        after each step: the charts re-centred
//   void kick(State& v, double h) semi-implicit Euler only: the position-like
//                                 rates take the velocity-like rates' change over h
//                                 (and a chart's rate the step's turn in that chart)
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Core>

#include "qdmp/errors.hpp"

namespace qdmp {

// The explicit integration of a transformation system stays stable and
// accurate while dt times its fastest rate (alpha_z / tau, the spatial
// coupling gain / tau, the goal filter's gain) is at most this; a longer step
// is split into equal substeps, each with the step's inputs.
constexpr double kMaxStepRatio = 0.1;

// At most this many substeps a step (about 0.2 ms of work): a step that would
// need more is an error rather than a silent stall of a control loop.
constexpr int kMaxSubsteps = 1000;

inline int substeps(double dt, double rate) {
  const double r = dt * rate;
  if (!(r > kMaxStepRatio)) return 1;
  if (!(r <= kMaxSubsteps * kMaxStepRatio))
    fail("dt", "is too long for this tau and these gains (it would need more than 1000 substeps): use dt <= " +
                   number_text(kMaxSubsteps * kMaxStepRatio / rate));
  return static_cast<int>(std::ceil(r / kMaxStepRatio));
}

// The scheme of a DMP's step: the classical Runge-Kutta method of order 4 (the
// default), or semi-implicit Euler (order 1: the velocity first, then the
// position with the new velocity), kept for comparison, for the numpy
// reference of tests/python/reference.py and for files of qdmp 0.1.
enum class Integrator { RungeKutta4, SemiImplicitEuler };
constexpr Integrator kDefaultIntegrator = Integrator::RungeKutta4;

inline const char* integrator_name(Integrator i) { return i == Integrator::RungeKutta4 ? "rk4" : "euler"; }

inline Integrator integrator_from_name(const std::string& name, const char* argument = "integrator") {
  if (name == "rk4") return Integrator::RungeKutta4;
  if (name == "euler") return Integrator::SemiImplicitEuler;
  fail(argument, "must be 'rk4' or 'euler', got '" + name + "'");
}

// What a step keeps between its stages, allocated once (a dynamic State is
// sized by resize()).
template <class State>
struct StepWorkspace {
  State k[4], stage;

  void resize(Eigen::Index n) {
    for (State& v : k) v.setZero(n);
    stage.setZero(n);
  }
};

// One classical Runge-Kutta step (order 4) of `flow` over h, in place;
// `first`, where given, is the flow's derivative at s, already known. The
// mean of the four rates is written about the first, so that a rate that
// stays constant over the step (the phase's, without phase stopping) is
// reproduced exactly and the last stage's state equals the step's end.
template <class Flow, class State>
void runge_kutta4(Flow& flow, State& s, double h, StepWorkspace<State>& w, const State* first = nullptr) {
  State* k = w.k;
  if (!first) {
    flow.derivative(s, k[0]);
    first = &k[0];
  }
  const State& k0 = *first;
  w.stage = s + (0.5 * h) * k0;
  flow.derivative(w.stage, k[1]);
  w.stage = s + (0.5 * h) * k[1];
  flow.derivative(w.stage, k[2]);
  w.stage = s + h * k[2];
  flow.derivative(w.stage, k[3]);
  s += h * (k0 + (2.0 * ((k[1] - k0) + (k[2] - k0)) + (k[3] - k0)) * (1.0 / 6.0));
  flow.project(s);
}

// One semi-implicit Euler step of `flow` over h with the rate `rate` at s
// (the runner's last evaluation), in place.
template <class Flow, class State>
void semi_implicit_euler(Flow& flow, State& s, double h, const State& rate, StepWorkspace<State>& w) {
  State& k = w.k[0];
  k = rate;
  flow.kick(k, h);
  s += h * k;
  flow.project(s);
}

}  // namespace qdmp
