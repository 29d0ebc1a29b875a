// One forcing term learnt from one or several demonstrations, each in its own
// normalised space: its own phase (its duration as tau) and its own
// displacement as the spatial scale (options.hpp).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "qdmp/basis.hpp"
#include "qdmp/errors.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/options.hpp"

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

// Weights fitted to every demo's forcing term at once. A component is scaled
// only where every demo scales it (the degenerate-scaling policy of each
// demo); each demo's forcing is divided by its own displacement there, so the
// demos agree in the normalised space. `scaled` receives that mask.
inline Eigen::MatrixXd learn_forcing(const GaussianBasis& basis, const std::vector<ForcingTargets>& demos,
                                     const FitOptions& options, Eigen::Matrix<bool, Eigen::Dynamic, 1>& scaled) {
  scaled = demos.front().scaled;
  Eigen::Index samples = 0;
  for (const ForcingTargets& d : demos) {
    scaled = scaled.array() && d.scaled.array();
    samples += d.x.size();
  }
  Eigen::VectorXd x(samples);
  Eigen::MatrixXd target(samples, scaled.size());
  Eigen::VectorXd scale(scaled.size());
  Eigen::Index row = 0;
  for (const ForcingTargets& d : demos) {
    scaling_factors(d.displacement, scaled, scale);
    for (Eigen::Index k = 0; k < d.x.size(); ++k, ++row) {
      x[row] = d.x[k];
      target.row(row) = d.forcing.row(k).cwiseQuotient(scale.transpose());
    }
  }
  return basis.fit(x, target, options.regression, options.ridge);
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

}  // namespace qdmp
