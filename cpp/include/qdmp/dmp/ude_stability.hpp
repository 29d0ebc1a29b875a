// How fast Ude's formulation (8) drives a deviation across its own path apart:
// the check that refuses a demo (8) would not follow.
//
// Turn Q sideways from a path point by a small delta, perpendicular to the
// axis n of e_Q = E n: Q = exp(delta / 2) * Q_path. Then
// 2 log(Qg conj(Q)) = e_Q - J_r^-1(e_Q) delta + O(delta^2), and on the plane
// perpendicular to n the right Jacobian's inverse acts as a + b (n x) with
// a = (E / 2) cot(E / 2), b = E / 2. In s = t / tau, (8) with its gate g
// gives delta'' + alpha_z g delta' + alpha_z beta_z g (a + b n x) delta = 0;
// with n x as i, the roots of lambda^2 + alpha_z g lambda + alpha_z beta_z g
// (a + i b) = 0. a falls from 1 at E = 0 to -inf at E = 2 pi, and past an
// onset (2.53 rad with the default gains) a root has a positive real part:
// a deviation across the path grows like exp(integral of it over s). The
// error formulation's state is e_Q itself, and its (14) has no such term.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <complex>

#include "qdmp/types.hpp"

namespace qdmp {

// The largest real part of the roots above, 0 where none is positive: the
// rate (per unit of t / tau) at which (8), linearised at rest where
// |e_Q| = E < 2 pi, amplifies a deviation across the path.
inline double ude_cross_growth_rate(double E, double alpha_z, double beta_z, double gate) {
  const double half = 0.5 * E;
  const double a = half < 1e-4 ? 1.0 - half * half / 3.0 : half / std::tan(half);
  const double c = alpha_z * gate;
  const std::complex<double> k = alpha_z * beta_z * gate * std::complex<double>(a, half);
  const double root = 0.5 * (-c + std::sqrt(c * c - 4.0 * k).real());  // principal sqrt: real part >= 0
  return root > 0.0 ? root : 0.0;
}

// The smallest |e_Q| at which (8) with these gains (gate 1) amplifies a
// deviation across its path (bisection; the rate is 0 below it).
inline double ude_cross_growth_onset(double alpha_z, double beta_z) {
  double stable = 0.0, unstable = 2.0 * kPi - 1e-9;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (stable + unstable);
    (ude_cross_growth_rate(mid, alpha_z, beta_z, 1.0) > 0.0 ? unstable : stable) = mid;
  }
  return unstable;
}

// ln of the factor by which (8) amplifies a deviation across the path along
// the samples of a path: the rate integrated over s = t / tau by the
// trapezoidal rule. error_norm: |e_Q| at each sample; gate: the gate there.
inline double ude_cross_amplification_log(const Eigen::VectorXd& t, const Eigen::VectorXd& error_norm,
                                          const Eigen::VectorXd& gate, double tau, double alpha_z,
                                          double beta_z) {
  double sum = 0.0, previous = 0.0;
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    const double rate = ude_cross_growth_rate(error_norm[k], alpha_z, beta_z, gate[k]);
    if (k > 0) sum += 0.5 * (rate + previous) * (t[k] - t[k - 1]) / tau;
    previous = rate;
  }
  return sum;
}

}  // namespace qdmp
