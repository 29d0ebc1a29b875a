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

// One step over dt: in substeps(dt, fastest_rate) equal substeps h,
// integrate the transformation system with integrate(h, x_start, x_end),
// x_end the phase advanced exactly at the current timing's rate, which
// returns the phase the substep reached (x_end, or the phase integrated with
// the system where the rate depends on its state); between substeps
// evaluate() refreshes the derivatives (and `timing`) with the step's inputs.
template <class Stepper, class Timing, class Integrate, class Evaluate>
EIGEN_ALWAYS_INLINE void advance_in_substeps(double dt, double fastest_rate, Stepper& stepper, double& x,
                                             const Timing& timing, Integrate&& integrate, Evaluate&& evaluate) {
  const int n = substeps(dt, fastest_rate);
  const double h = dt / n;
  for (int i = 0; i < n; ++i) {
    if (i > 0) evaluate();
    const double x_start = x;
    x = integrate(h, x_start, stepper.advance(x, timing.phase_rate, h));
  }
}

// The stages of a classical Runge-Kutta step (order 4) for states of type V,
// kept so that a step allocates nothing: kp[k], kv[k] the derivatives of
// stage k, (p, v) the state of the stage being formed.
template <class V>
struct RungeKuttaStages {
  V kp[4], kv[4], p, v;

  void resize(Eigen::Index n) {
    for (V* s : {&kp[0], &kp[1], &kp[2], &kp[3], &kv[0], &kv[1], &kv[2], &kv[3], &p, &v}) s->setZero(n);
  }

  // The state (p, v) of stage k >= 1: the start (p0, v0) moved over h/2
  // (h for stage 3) along stage k - 1's derivatives.
  EIGEN_ALWAYS_INLINE void form(int k, const V& p0, const V& v0, double h) {
    const double c = k == 3 ? h : 0.5 * h;
    p = p0 + c * kp[k - 1];
    v = v0 + c * kv[k - 1];
  }

  // The end of the step, from the start (p0, v0) and the four derivatives.
  EIGEN_ALWAYS_INLINE void finish(V& p0, V& v0, double h) const {
    p0 += (h / 6.0) * (kp[0] + 2.0 * kp[1] + 2.0 * kp[2] + kp[3]);
    v0 += (h / 6.0) * (kv[0] + 2.0 * kv[1] + 2.0 * kv[2] + kv[3]);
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

// Put after a stage derivative lambda's parameters: GCC would otherwise call
// it out of line from the four stages of runge_kutta4 (70 instructions a step
// more, measured with callgrind).
#if defined(__GNUC__)
#define QDMP_INLINE_STAGE __attribute__((always_inline))
#else
#define QDMP_INLINE_STAGE
#endif

// One classical Runge-Kutta step (order 4) of the pair (p, v) over h, the
// inputs held over the step: derivative(p, v, stage, dp, dv) writes dp/dt and
// dv/dt at the state (p, v) and the stage time kStageTime[stage].
template <class V, class Derivative>
void runge_kutta4(V& p, V& v, double h, RungeKuttaStages<V>& s, Derivative&& derivative) {
  // Written out, so that `stage` is a constant in each inlined derivative.
  derivative(p, v, 0, s.kp[0], s.kv[0]);
  s.form(1, p, v, h);
  derivative(s.p, s.v, 1, s.kp[1], s.kv[1]);
  s.form(2, p, v, h);
  derivative(s.p, s.v, 2, s.kp[2], s.kv[2]);
  s.form(3, p, v, h);
  derivative(s.p, s.v, 3, s.kp[3], s.kv[3]);
  s.finish(p, v, h);
}

// The classical Runge-Kutta step (order 4) of a linear system whose
// components i all follow one 2x2 matrix A:
//   p_i' = A00 p_i + A01 v_i + bp_i,  v_i' = A10 p_i + A11 v_i + bv_i(t),
// bp held over the step and bv taken at the stage times (start, middle, end),
// as the transformation systems (1) and (14) are with the gains, tau and the
// coupling gain held. runge_kutta4's four stages then sum to a matrix
// polynomial of Z = h A: s+ = M s + N0 b(0) + N1 b(h/2) + (h/6) b(h), with
//   M = I + Z + Z^2/2 + Z^3/6 + Z^4/24,
//   N0 = h/6 (I + Z + Z^2/2 + Z^3/4),  N1 = h/6 (4 I + 2 Z + Z^2/2),
// the same step to rounding at a fifth of the work. prepare() forms the
// matrices for (A, h) and keeps them while A and h stay the same.
class LinearRungeKutta4 {
 public:
  void prepare(const Eigen::Matrix2d& a, double h) {
    if (h == h_ && a == a_) return;
    a_ = a;
    h_ = h;
    const Eigen::Matrix2d i = Eigen::Matrix2d::Identity(), z = h * a, z2 = z * z, z3 = z2 * z;
    m_ = i + z + 0.5 * z2 + (1.0 / 6.0) * z3 + (1.0 / 24.0) * (z2 * z2);
    n0_ = (h / 6.0) * (i + z + 0.5 * z2 + 0.25 * z3);
    n1_ = (h / 6.0) * (4.0 * i + 2.0 * z + 0.5 * z2);
    held_ = n0_.col(0) + n1_.col(0);
    held_[0] += h / 6.0;
  }

  // One step of every component of (p, v); bv0, bv_mid, bv_end are bv at the
  // stage times. Coefficient-wise, so a dynamic V allocates nothing.
  template <class V>
  void step(V& p, V& v, const V& bp, const V& bv0, const V& bv_mid, const V& bv_end) const {
    const double e = h_ / 6.0;
    for (Eigen::Index i = 0; i < p.size(); ++i) {
      const double p0 = p[i], v0 = v[i];
      p[i] = m_(0, 0) * p0 + m_(0, 1) * v0 + held_[0] * bp[i] + n0_(0, 1) * bv0[i] + n1_(0, 1) * bv_mid[i];
      v[i] = m_(1, 0) * p0 + m_(1, 1) * v0 + held_[1] * bp[i] + n0_(1, 1) * bv0[i] + n1_(1, 1) * bv_mid[i] +
             e * bv_end[i];
    }
  }

 private:
  Eigen::Matrix2d a_ = Eigen::Matrix2d::Zero(), m_, n0_, n1_;
  Eigen::Vector2d held_;  // the response to bp, held over the stages: column 0 of N0 + N1 + h/6 I
  double h_ = -1.0;       // no step prepared
};

// The matrix A of LinearRungeKutta4 for the transformation systems (1) and
// (14) in (p, v) = (y, z) or (e_Q, z), gate off: tau v' = -alpha_z (beta_z p +
// v) + ..., tau p' = v - k_c p + ... with k_c the spatial coupling gain (0
// without spatial coupling).
inline Eigen::Matrix2d transformation_matrix(double alpha_z, double beta_z, double inv_tau, double coupling_gain) {
  Eigen::Matrix2d a;
  a << -coupling_gain * inv_tau, inv_tau, -alpha_z * beta_z * inv_tau, -alpha_z * inv_tau;
  return a;
}

// The weights of Yoshida's triple jump (1990): three steps of a symmetric
// method of order 2 over w1 h, w0 h, w1 h make one of order 4 over h.
inline const double kTripleJumpOuter = 1.0 / (2.0 - std::cbrt(2.0));
inline const double kTripleJumpInner = 1.0 - 2.0 * kTripleJumpOuter;  // < 0: a step back in time

// One step over h, to order 4, of a system whose goal moves by a flow of its
// own while the goal filter (25) is on: integrate(h', x_a, x_b) is the
// Runge-Kutta step of the transformation system with the goal held (phase
// x_a to x_b, returning the phase reached, as in advance_in_substeps),
// move_goal(s) the goal's exact motion over s with the system's
// state (Q, omega; y, dy/dt) held. Their sum is the continuous system. Half a
// goal move, a step, half a goal move (Strang splitting) is symmetric and of
// order 2; the triple jump raises it to 4, with the phase exact at each
// substep (x_start (x_end / x_start)^(t / h) for the step's constant rate).
template <class MoveGoal, class Integrate>
double split_goal_motion(double h, double x_start, double x_end, MoveGoal&& move_goal, Integrate&& integrate) {
  const double w[3] = {kTripleJumpOuter, kTripleJumpInner, kTripleJumpOuter};
  const double phase_ratio = x_end / x_start;
  double reached = 0.0, x = x_start;
  move_goal(0.5 * w[0] * h);
  for (int i = 0; i < 3; ++i) {
    reached += w[i];
    x = integrate(w[i] * h, x, i == 2 ? x_end : x_start * std::pow(phase_ratio, reached));
    move_goal(0.5 * (w[i] + (i == 2 ? 0.0 : w[i + 1])) * h);
  }
  return x;
}

}  // namespace qdmp
