// One forcing term learnt from one or several demonstrations, each in its own
// normalised space: its own phase (its duration as tau) and its own
// displacement as the spatial scale (options.hpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "qdmp/dmp/basis.hpp"
#include "qdmp/errors.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/dmp/options.hpp"

namespace qdmp {

// What one demo contributes: the phase at each sample, the forcing term the
// transformation system needs there (not yet divided by the displacement),
// the demo's per-component displacement and the components it would scale.
struct ForcingTargets {
  Eigen::VectorXd x;
  Eigen::MatrixXd forcing;  // one sample a row
  Eigen::VectorXd displacement;
  Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled;
};

// The mean square of what a fit of one demo's normalised targets alone
// leaves unexplained: the demo's noise as the regression sees it.
inline double residual_variance(const GaussianBasis& basis, const Eigen::VectorXd& x, const Eigen::MatrixXd& target,
                                const FitOptions& options) {
  const Eigen::MatrixXd weights = basis.fit(x, target, options.regression, options.ridge);
  Eigen::VectorXd f(target.cols());
  double sum = 0.0;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    basis.forcing(x[k], weights, f);
    sum += (target.row(k).transpose() - f).squaredNorm();
  }
  return sum / static_cast<double>(x.size() * target.cols());
}

// The demos' phases and forcing targets, one sample a row, each demo's
// divided by its own displacement in the components every demo scales
// (`scaled` receives that mask).
inline void normalised_targets(const std::vector<ForcingTargets>& demos, Eigen::Matrix<bool, Eigen::Dynamic, 1>& scaled,
                               Eigen::VectorXd& x, Eigen::MatrixXd& target) {
  scaled = demos.front().scaled;
  Eigen::Index samples = 0;
  for (const ForcingTargets& d : demos) {
    scaled = scaled.array() && d.scaled.array();
    samples += d.x.size();
  }
  x.resize(samples);
  target.resize(samples, scaled.size());
  Eigen::VectorXd scale(scaled.size());
  Eigen::Index row = 0;
  for (const ForcingTargets& d : demos) {
    scaling_factors(d.displacement, d.displacement, scaled, scale);
    for (Eigen::Index k = 0; k < d.x.size(); ++k, ++row) {
      x[row] = d.x[k];
      target.row(row) = d.forcing.row(k).cwiseQuotient(scale.transpose());
    }
  }
}

// Weights fitted to every demo's forcing term at once. A component is scaled
// only where every demo scales it (the degenerate-scaling policy of each
// demo); each demo's forcing is divided by its own displacement there, so the
// demos agree in the normalised space. `scaled` receives that mask.
//
// Several demos are weighted by the inverse of their own residual variance
// (each sample of demo i by 1 / v_i, normalised to a mean of 1): the targets
// are second derivatives times tau^2, so a slow or densely sampled demo's
// noise is far larger in the normalised space, and counted sample by sample
// it would outweigh the others (a demo of 3 s made a fit with one of 0.5 s
// 4.5 times worse than the short demo's alone).
inline Eigen::MatrixXd learn_forcing(const GaussianBasis& basis, const std::vector<ForcingTargets>& demos,
                                     const FitOptions& options, Eigen::Matrix<bool, Eigen::Dynamic, 1>& scaled) {
  Eigen::VectorXd x;
  Eigen::MatrixXd target;
  normalised_targets(demos, scaled, x, target);
  if (demos.size() == 1) return basis.fit(x, target, options.regression, options.ridge);
  const Eigen::Index samples = x.size();
  Eigen::Index row = 0;
  std::vector<double> variance(demos.size());
  for (size_t i = 0; i < demos.size(); ++i) {
    const Eigen::Index n = demos[i].x.size();
    variance[i] = residual_variance(basis, x.segment(row, n), target.middleRows(row, n), options);
    row += n;
  }
  // Relative to the largest residual; a demo the basis fits exactly counts
  // as if its residual were 1e-12 of that, and if none leaves any, all count alike.
  const double largest = *std::max_element(variance.begin(), variance.end());
  Eigen::VectorXd weight(samples);
  row = 0;
  for (size_t i = 0; i < demos.size(); ++i) {
    const Eigen::Index n = demos[i].x.size();
    weight.segment(row, n).setConstant(largest > 0.0 ? largest / std::max(variance[i], 1e-12 * largest) : 1.0);
    row += n;
  }
  weight *= static_cast<double>(samples) / weight.sum();
  return basis.fit(x, target, options.regression, options.ridge, &weight);
}

// The weights of two systems on one phase and one basis (a Cartesian DMP's
// parts), each from its own targets. With one demo each, sampled at the same
// phases, one regression takes both parts' columns side by side: its normal
// equations depend on the phases alone, so they are formed and factorised
// once instead of twice, and each column's weights are those of its part's
// own fit. Otherwise (several demos, each part weighting them by its own
// residuals) each part is learnt alone.
inline void learn_forcing_pair(const GaussianBasis& basis, const std::vector<ForcingTargets>& first,
                               const std::vector<ForcingTargets>& second, const FitOptions& options,
                               Eigen::MatrixXd& first_weights, Eigen::Matrix<bool, Eigen::Dynamic, 1>& first_scaled,
                               Eigen::MatrixXd& second_weights, Eigen::Matrix<bool, Eigen::Dynamic, 1>& second_scaled) {
  if (first.size() != 1 || second.size() != 1 || first[0].x.size() != second[0].x.size() || first[0].x != second[0].x) {
    first_weights = learn_forcing(basis, first, options, first_scaled);
    second_weights = learn_forcing(basis, second, options, second_scaled);
    return;
  }
  Eigen::VectorXd x, same_x;
  Eigen::MatrixXd first_target, second_target;
  normalised_targets(first, first_scaled, x, first_target);
  normalised_targets(second, second_scaled, same_x, second_target);
  Eigen::MatrixXd both(x.size(), first_target.cols() + second_target.cols());
  both << first_target, second_target;
  const Eigen::MatrixXd weights = basis.fit(x, both, options.regression, options.ridge);
  first_weights = weights.leftCols(first_target.cols());
  second_weights = weights.rightCols(second_target.cols());
}

// The demos of a fit: at least one, at most kMaxDemos.
template <class Demo>
void check_demo_count(const std::vector<Demo>& demos) {
  if (demos.empty()) fail("demos", "must hold at least one demonstration");
  if (!(demos.size() <= static_cast<size_t>(kMaxDemos)))
    fail("demos", "holds " + std::to_string(demos.size()) + " demonstrations, more than " + std::to_string(kMaxDemos));
}

// Runs prepare() for demo i; with several demos an InvalidArgument names the
// demo too ("demos[2].q: ...").
template <class Prepare>
auto for_demo(size_t i, size_t count, Prepare&& prepare) -> decltype(prepare()) {
  if (count == 1) return prepare();
  try {
    return prepare();
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    const std::string prefix = e.argument() + ": ";
    const std::string rest = what.compare(0, prefix.size(), prefix) == 0 ? what.substr(prefix.size()) : what;
    throw InvalidArgument("demos[" + std::to_string(i) + "]." + e.argument(), rest);
  }
}

// fit() of a system learning one forcing term from one kind of samples, in
// the two halves the system implements (a product learns its parts' weights
// together between them, CartesianSystem::fit): plan_fit(demos, options)
// checks the demos and gives their forcing targets (a Plan); finish_fit(demos,
// plan, weights, scaled, options) makes the model from the weights learnt
// from them. A single demo may be given as (t, samples) or (t, samples, first,
// second), its derivatives estimated where absent. Demo is {t, samples,
// optional first derivative, optional second derivative}.
template <class System, class Demo, class Samples, class Derivatives>
struct SampleFit {
  void fit(const std::vector<Demo>& demos, const FitOptions& options) {
    System& system = static_cast<System&>(*this);
    const typename System::Plan plan = system.plan_fit(demos, options);
    Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled;
    Eigen::MatrixXd weights = learn_forcing(system.basis(), plan.targets, options, scaled);
    system.finish_fit(demos, plan, std::move(weights), scaled, options);
  }
  void fit(const Eigen::VectorXd& t, const Samples& samples, const FitOptions& options = FitOptions{}) {
    fit(std::vector<Demo>{Demo{t, samples, std::nullopt, std::nullopt}}, options);
  }
  void fit(const Eigen::VectorXd& t, const Samples& samples, const Derivatives& first, const Derivatives& second,
           const FitOptions& options = FitOptions{}) {
    fit(std::vector<Demo>{Demo{t, samples, first, second}}, options);
  }
};

}  // namespace qdmp
