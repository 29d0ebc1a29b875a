// The settings of a DMP model: gains, the linear-part gate, training options,
// and the spatial-scaling policy for components that barely move.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "qdmp/dmp/basis.hpp"
#include "qdmp/errors.hpp"
#include "qdmp/dmp/phase.hpp"

namespace qdmp {

// The kernels of a discrete DMP's forcing term unless given (the paper's
// simulations use 60).
constexpr int kDefaultKernels = 60;

// beta_z = kCriticalDamping alpha_z damps (1), (8) and (14) critically.
constexpr double kCriticalDamping = 0.25;

// The largest gain (alpha_z, beta_z, the coupling gain, the goal filter's
// gain), in 1/s at tau = 1 s: a step of 1 ms carries rates up to 1e5 in its
// kMaxSubsteps substeps, so 1e4 leaves a factor 10 for tau < 1 s and keeps a
// 1 kHz loop at 100 substeps or fewer.
constexpr double kMaxGain = 1e4;

// The range of alpha_x. Below 1e-3 the phase hardly decays within tau and
// the kernels' centres merge (their widths 1/spacing^2 overflow near 1e-300);
// above 100 the phase at tau is exp(-100), 4e-44, long after the forcing
// term has gone, and near 700 the centres underflow to 0.
constexpr double kMinAlphaX = 1e-3;
constexpr double kMaxAlphaX = 100.0;

// Gains of the transformation systems (1), (8), (14) and the canonical
// system (4). The defaults are the paper's case 1, critically damped.
struct Gains {
  double alpha_z = 60.0;
  double beta_z = kCriticalDamping * 60.0;
  double alpha_x = kDefaultAlphaX;

  // Checked gains; beta_z, when not given, damps critically
  // (kCriticalDamping alpha_z): the one rule of C++ and Python.
  static Gains with(double alpha_z, std::optional<double> beta_z = std::nullopt, double alpha_x = kDefaultAlphaX) {
    const Gains g{alpha_z, beta_z ? *beta_z : kCriticalDamping * alpha_z, alpha_x};
    g.validate();
    return g;
  }

  void validate() const {
    require_gain(alpha_z, kMaxGain, "alpha_z");
    require_gain(beta_z, kMaxGain, "beta_z");
    require(std::isfinite(alpha_x) && alpha_x >= kMinAlphaX && alpha_x <= kMaxAlphaX, "alpha_x",
            "must be a finite number in [0.001, 100]: the phase must decay (x(tau) = exp(-alpha_x)) and the "
            "kernels' centres exp(-alpha_x i / (N - 1)) must stay distinct doubles");
  }

  // The spring-damper's fastest rate times tau: alpha_z, or sqrt(alpha_z
  // beta_z) for an underdamped system (beta_z > alpha_z).
  double stiffest_rate() const { return std::max(alpha_z, std::sqrt(alpha_z * beta_z)); }
};

// A gate multiplying the linear (spring-damper) part of the transformation
// system. `None` is the paper's system. `Phase` multiplies it by (1 - x)^2:
// at the start the spring and damper are off and open smoothly, so the DMP
// starts with the demo's own acceleration instead of the spike of the paper's
// fig. 4 (the damper acting on a start at rest against a demo already moving,
// and the regression error of a huge spring term near x = 1); as x -> 0 the
// full linear system takes over and guarantees convergence. Training uses the
// same gate. The price: while the gate is closed the DMP runs open loop, so a
// start that differs from the demo's (at rest against moving) is corrected
// later and the early deviation from the demo is larger.
enum class LinearGate { None, Phase };

inline double gate_value(LinearGate gate, double x) { return gate == LinearGate::Phase ? (1.0 - x) * (1.0 - x) : 1.0; }

// How `fit` learns the forcing term.
//
// Spatial-scaling policy: the forcing term of component k is multiplied by
// the component's displacement (g - y0 for position, the k-th entry of
// 2 log(Qg conj(Q0)) for orientation), and training divides by the demo's
// displacement. A component whose demo displacement is tiny would be divided
// by ~0 and then blown up by any new goal (the goal-scaling degeneracy). So a
// component with |displacement| <= max(scaling_atol, scaling_rtol * range),
// where range is the component's peak-to-peak excursion in the demo, is
// trained unscaled (scale 1) and replayed at 1 for any motion at least as
// large as the demo's (smaller ones shrink it with their size,
// unscaled_factor): it reproduces the demo's shape, while the other
// components scale.
struct FitOptions {
  Regression regression = Regression::RidgeLeastSquares;
  double ridge = 1e-9;
  double scaling_atol = 1e-3;
  double scaling_rtol = 0.05;
  // Ude's formulation only: a demo along which (8), linearised, would amplify
  // a deviation across its path by more than this factor is refused
  // (ude_stability.hpp); infinity turns the check off. The default accepts
  // the embedded demo (about 45-fold), which Ude leaves by 0.36 rad, and
  // refuses a demo held 190 or 200 degrees from its goal with 1 mrad of noise
  // (122- and 429-fold; Ude left them by 1.3 and 2.0 rad).
  double ude_max_amplification = 50.0;
  // Ude's formulation only: its fit also runs the model from each demo's
  // start to its goal, in the demo's time, and refuses a demo that run leaves
  // by more than this (rad; infinity turns the check off). The run shows
  // what the amplification only predicts: the recording's own noise grown
  // along the path. The default accepts the embedded demo (left by 0.36 rad,
  // the paper's own case) and refuses a demo held 180 degrees from its goal
  // with 1 mrad of noise (amplified 37-fold, left by 0.62 rad).
  double ude_max_deviation = 0.5;

  void validate() const {
    require(std::isfinite(ridge) && ridge >= 0.0, "ridge", "must be a finite number >= 0");
    require(std::isfinite(scaling_atol) && scaling_atol >= 0.0, "scaling_atol", "must be a finite number >= 0");
    require(std::isfinite(scaling_rtol) && scaling_rtol >= 0.0, "scaling_rtol", "must be a finite number >= 0");
    require(ude_max_amplification >= 1.0, "ude_max_amplification", "must be >= 1 (infinity: no check)");
    require(ude_max_deviation > 0.0, "ude_max_deviation", "must be a number of radians > 0 (infinity: no check)");
  }
};

// Which components get spatial scaling (see FitOptions). `displacement` is
// the demo's per-component displacement, `samples` the demo's component
// trajectories, one sample a row.
template <class Displacement, class Samples>
Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled_components(const Displacement& displacement,
                                                         const Samples& samples, const FitOptions& options) {
  Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled(displacement.size());
  for (Eigen::Index k = 0; k < displacement.size(); ++k) {
    const double range = samples.col(k).maxCoeff() - samples.col(k).minCoeff();
    scaled[k] = std::abs(displacement[k]) > std::max(options.scaling_atol, options.scaling_rtol * range);
  }
  return scaled;
}

// The factor of an unscaled component for a run of displacement `run` of a
// model trained on `trained`: 1 for a motion at least as large as the
// trained one, and below that the ratio of their sizes over the scaled
// components, so that a goal at the start (no motion asked for) does not
// replay an unscaled component's excursion either. A model with no scaled
// component (a demo that returns to its start) replays it at 1.
template <class Run, class Trained, class Mask>
double unscaled_factor(const Run& run, const Trained& trained, const Mask& scaled) {
  double run2 = 0.0, trained2 = 0.0;
  for (Eigen::Index k = 0; k < run.size(); ++k)
    if (scaled[k]) {
      run2 += run[k] * run[k];
      trained2 += trained[k] * trained[k];
    }
  return trained2 > 0.0 && run2 < trained2 ? std::sqrt(run2 / trained2) : 1.0;
}

// The per-component factor of the forcing term for a run of displacement
// `displacement` (training: the demo's own, `trained`): the displacement
// where the component is scaled, unscaled_factor where it is not.
template <class Displacement, class Trained, class Mask, class Out>
void scaling_factors(const Displacement& displacement, const Trained& trained, const Mask& scaled, Out& out) {
  const double unscaled = scaled.all() ? 1.0 : unscaled_factor(displacement, trained, scaled);
  for (Eigen::Index k = 0; k < displacement.size(); ++k) out[k] = scaled[k] ? displacement[k] : unscaled;
}

// What every trained model must be: valid gains, a basis of n_kernels
// (1..kMaxKernels, GaussianBasis checks), finite weights of shape
// (n_kernels, components), tau > 0. Throws InvalidArgument naming the field.
inline void check_trained_part(const Gains& gains, int n_kernels, const Eigen::MatrixXd& weights,
                               Eigen::Index components, double tau) {
  gains.validate();
  if (!(weights.rows() == n_kernels && weights.cols() == components))
    fail("weights", "must have shape (n_kernels, " + std::to_string(components) + ") = (" + std::to_string(n_kernels) +
                        ", " + std::to_string(components) + ")");
  require_all_finite(weights, "weights");
  require_positive(tau, "tau");
}

}  // namespace qdmp
