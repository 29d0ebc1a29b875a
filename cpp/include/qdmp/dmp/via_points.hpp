// Via-points: a run that passes through given positions and orientations at
// given times, by the smallest change of its forcing weights that does it (a
// least-squares change under linear constraints).
//
// In the run's normalised time u = t / tau, position and the error
// formulation obey one linear system in their error e (y - g for position,
// e_Q for orientation) and its rate v = de/du (the state z):
//   de/du = v,  dv/du = -p(u) (beta_z e + v) + S f(x(u)),  p = gate(x) alpha_z,
// (1) and (14) with the goal held; f = sum_k w_k phi_k(x), phi_k = Psi_k x /
// sum_j Psi_j (2). So e(u_v) is linear in the start and in the weights:
//   e(u_v) = a e(0) + b v(0) + S sum_k r_k w_k,
// where (a, b) and r_k come from the adjoint of the system, lambda' = -A^T
// lambda, lambda(u_v) = (1, 0), integrated back to 0: (a, b) = lambda(0), r_k
// = int lambda_2(u) phi_k(x(u)) du. Given V via-points (rows R, V x N), the
// weights W_d of component d change by the least-norm dW_d with
// S_d R dW_d = e_target - e(u_v): dW_d = R^T (R R^T)^-1 (e_target - e(u_v)) / S_d.
// Ude's formulation is not linear in its weights (its state lives on S^3):
// it has no via-points.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "qdmp/dmp/basis.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/errors.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// A point the run passes at `time` (s from its start): a position y, an
// orientation q [w, x, y, z], or both (a Cartesian DMP).
struct ViaPoint {
  double time = 0.0;
  std::optional<Eigen::VectorXd> y;
  std::optional<Quat> q;
};

// The quadrature's nodes per kernel spacing (1 / (N - 1) in u): the kernels'
// width in u is about 0.7 of their spacing, and Simpson's rule on 6 nodes a
// spacing passes a via-point 5 cm and 15 deg off the demo within 1e-6 m and
// 2e-6 rad (8 nodes: 3e-7, 4 nodes: 4e-6, at 2/3 and 1/2 of the cost).
constexpr int kViaNodesPerSpacing = 6;
// The latest via-point in units of tau: past it the forcing term is spent
// (x < exp(-alpha_x 3)) and nothing could move the run.
constexpr double kMaxViaTime = 3.0;

// The linear response of e at the via-points' times (above).
struct ViaResponse {
  Eigen::VectorXd from_error, from_rate;  // a and b, one per via-point
  Eigen::MatrixXd per_weight;             // R, V x N
};

// The response at each of the normalised times `now` + u (each u > 0) to
// the state at `now` and the weights.
inline ViaResponse via_response(const GaussianBasis& basis, const Gains& gains, LinearGate gate, double now,
                                const std::vector<double>& u) {
  const int n = basis.size();
  const Eigen::Index v = static_cast<Eigen::Index>(u.size());
  ViaResponse out;
  out.from_error.resize(v);
  out.from_rate.resize(v);
  out.per_weight = Eigen::MatrixXd::Zero(v, n);
  std::vector<int> index(static_cast<size_t>(n));
  std::vector<double> activation(static_cast<size_t>(n));
  const double spacing = n > 1 ? 1.0 / (n - 1) : 1.0;
  for (Eigen::Index i = 0; i < v; ++i) {
    const double uv = u[static_cast<size_t>(i)];
    int m = static_cast<int>(std::ceil(uv / spacing * kViaNodesPerSpacing));
    m = std::max(16, m + (m % 2));
    const double h = uv / m;
    auto pull = [&](double at) {
      return gate == LinearGate::None ? gains.alpha_z : gate_value(gate, std::exp(-gains.alpha_x * at)) * gains.alpha_z;
    };
    // x at the nodes, from the last one back: x_{j-1} = x_j exp(alpha_x h).
    const double node_ratio = std::exp(gains.alpha_x * h);
    double x = std::exp(-gains.alpha_x * (now + uv));
    // lambda' = [p beta lambda_2, -lambda_1 + p lambda_2], integrated from u_v back to 0 (RK4, step -h).
    auto rate = [&](double at, double l1, double l2, double& d1, double& d2) {
      const double p = pull(at);
      d1 = p * gains.beta_z * l2;
      d2 = p * l2 - l1;
    };
    double l1 = 1.0, l2 = 0.0;
    Eigen::RowVectorXd row = Eigen::RowVectorXd::Zero(n);
    int hint = basis.nearest(x);
    for (int j = m; j >= 0; --j) {
      const double at = now + j * h;
      // Simpson's weights 1, 4, 2, ..., 4, 1 (times h / 3) on lambda_2 phi_k.
      const double simpson = (j == 0 || j == m) ? 1.0 : (j % 2 ? 4.0 : 2.0);
      const double weight = simpson * h / 3.0 * l2;
      if (weight != 0.0) {
        int count = 0;
        double sum = 0.0;
        basis.for_active(x, [&](int k, double psi) {
          index[static_cast<size_t>(count)] = k;
          activation[static_cast<size_t>(count)] = psi;
          ++count;
          sum += psi;
        }, &hint, true);
        for (int c = 0; c < count; ++c)
          row[index[static_cast<size_t>(c)]] += weight * x * activation[static_cast<size_t>(c)] / sum;
      }
      x *= node_ratio;
      if (j == 0) break;
      double a1, a2, b1, b2, c1, c2, d1, d2;
      rate(at, l1, l2, a1, a2);
      rate(at - 0.5 * h, l1 - 0.5 * h * a1, l2 - 0.5 * h * a2, b1, b2);
      rate(at - 0.5 * h, l1 - 0.5 * h * b1, l2 - 0.5 * h * b2, c1, c2);
      rate(at - h, l1 - h * c1, l2 - h * c2, d1, d2);
      l1 -= h / 6.0 * (a1 + 2.0 * b1 + 2.0 * c1 + d1);
      l2 -= h / 6.0 * (a2 + 2.0 * b2 + 2.0 * c2 + d2);
    }
    out.per_weight.row(i) = row;
    out.from_error[i] = l1;
    out.from_rate[i] = l2;
  }
  return out;
}

// The normalised times of via-points for a run of this tau, checked: each
// in (0, kMaxViaTime tau]. which[i]: point i's index in the user's list.
inline std::vector<double> via_times(const std::vector<ViaPoint>& points, const std::vector<size_t>& which,
                                     double tau) {
  std::vector<double> u;
  for (size_t i = 0; i < points.size(); ++i) {
    const double t = points[i].time;
    const std::string name = "via_points[" + std::to_string(which[i]) + "].time";
    if (!(std::isfinite(t) && t > 0.0 && t <= kMaxViaTime * tau))
      fail(name.c_str(), "must be a time in (0, " + number_text(kMaxViaTime * tau) +
                             "] s of the run (after its start, while its forcing term acts: 3 tau), got " +
                             number_text(t));
    u.push_back(t / tau);
  }
  return u;
}

// The least-norm change of the weights (N x D, one column a component) after
// which the run's error at each via-point is targets.row(i): `scale` is the
// run's S_g per component, e0 and v0 its error and rate now. which[i]: the
// index of row i's point in the user's list; `part` names the via-points'
// field in messages ("y" or "q"). Kernels the points hardly move (r_k below
// kViaKernelShare of the largest) keep their weights exactly: the change
// then touches the kernels near the points alone, and misses them by at
// most that share of itself.
constexpr double kViaKernelShare = 1e-7;
inline Eigen::MatrixXd via_weight_change(const ViaResponse& response, const Eigen::MatrixXd& weights,
                                         const Eigen::VectorXd& scale, const Eigen::VectorXd& e0,
                                         const Eigen::VectorXd& v0, const Eigen::MatrixXd& targets,
                                         const std::vector<size_t>& which, const char* part) {
  const Eigen::MatrixXd& full = response.per_weight;
  const double largest_r = full.cwiseAbs().maxCoeff();
  const Eigen::MatrixXd r = (full.array().abs() >= kViaKernelShare * largest_r).select(full, 0.0);
  const Eigen::MatrixXd gram = r * r.transpose();
  const Eigen::LDLT<Eigen::MatrixXd> solve(gram);
  const double largest = gram.diagonal().maxCoeff();
  for (Eigen::Index i = 0; i < gram.rows(); ++i)
    if (!(solve.vectorD()[i] > 1e-12 * largest) || !(largest > 0.0))
      fail(("via_points[" + std::to_string(which[static_cast<size_t>(i)]) + "]").c_str(),
           std::string("cannot be met by the forcing term: its time is too close to another via-point's of the same "
                       "part (") + part + ") or to the start, or the forcing term is spent by then");
  Eigen::MatrixXd change(weights.rows(), weights.cols());
  for (Eigen::Index d = 0; d < weights.cols(); ++d) {
    const Eigen::VectorXd predicted = response.from_error * e0[d] + response.from_rate * v0[d] +
                                      scale[d] * (full * weights.col(d));
    const Eigen::VectorXd miss = targets.col(d) - predicted;
    if (miss.isZero(0.0)) {
      change.col(d).setZero();
      continue;
    }
    if (!(std::abs(scale[d]) > 0.0))
      fail("via_points", std::string("ask component ") + std::to_string(d) + " of " + part +
                             " to move, which this run does not scale (its start and goal agree there, S_g = 0)");
    change.col(d) = r.transpose() * solve.solve(miss) / scale[d];
  }
  require_all_finite(change, "via_points");
  return change;
}

// The change of the weights after which a run now at phase x, in error e
// and rate v (state z), passes the points still ahead of it (all of them
// from its start); empty when none is. target(i, predicted) gives point
// i's error target (`predicted`: the unchanged run's error there).
template <class Target>
Eigen::MatrixXd plan_via_points(const std::vector<ViaPoint>& points, const std::vector<size_t>& which, double tau,
                                double x, const GaussianBasis& basis, const Gains& gains, LinearGate gate,
                                const Eigen::MatrixXd& weights, const Eigen::VectorXd& scale,
                                const Eigen::VectorXd& e, const Eigen::VectorXd& v, const char* part,
                                Target&& target) {
  if (points.empty()) return {};
  const std::vector<double> times = via_times(points, which, tau);
  const double now = -std::log(x) / gains.alpha_x;
  std::vector<double> u;
  std::vector<size_t> ahead, names;
  for (size_t i = 0; i < times.size(); ++i)
    if (times[i] > now) {
      u.push_back(times[i] - now);
      ahead.push_back(i);
      names.push_back(which[i]);
    }
  if (ahead.empty()) return {};
  // The last response, kept: a Cartesian DMP's two parts ask for the same one.
  struct Kept {
    int kernels = 0;
    double alpha_x = 0.0, alpha_z = 0.0, beta_z = 0.0, now = 0.0;
    LinearGate gate = LinearGate::None;
    std::vector<double> u;
    ViaResponse response;
  };
  thread_local Kept kept;
  if (!(kept.kernels == basis.size() && kept.alpha_x == gains.alpha_x && kept.alpha_z == gains.alpha_z &&
        kept.beta_z == gains.beta_z && kept.now == now && kept.gate == gate && kept.u == u))
    kept = Kept{basis.size(), gains.alpha_x, gains.alpha_z, gains.beta_z, now, gate, u,
                via_response(basis, gains, gate, now, u)};
  const ViaResponse& response = kept.response;
  const Eigen::MatrixXd predicted = response.from_error * e.transpose() + response.from_rate * v.transpose() +
                                    (response.per_weight * weights) * scale.asDiagonal();
  Eigen::MatrixXd targets(static_cast<Eigen::Index>(ahead.size()), e.size());
  for (size_t i = 0; i < ahead.size(); ++i) {
    const Eigen::Index row = static_cast<Eigen::Index>(i);
    targets.row(row) = target(ahead[i], Eigen::VectorXd(predicted.row(row).transpose())).transpose();
  }
  return via_weight_change(response, weights, scale, e, v, targets, names, part);
}

// A system's via-points and the change of its forcing weights they ask of
// the current run, applied to the step's forcing table (only the pieces
// where the change differs from the last one are touched).
template <class Weights>
class ViaPoints {
 public:
  const std::vector<ViaPoint>& points() const { return points_; }
  const std::vector<size_t>& index() const { return index_; }

  void keep(std::vector<ViaPoint> points, std::vector<size_t> index) {
    points_ = std::move(points);
    index_ = std::move(index);
  }
  // A new model: no via-points, and `table` is the model's.
  void clear() {
    points_.clear();
    index_.clear();
    change_.resize(0, Eigen::NoChange);
  }

  // Makes `table` the forcing term of `trained` + `change` (empty: the trained one).
  template <class Table>
  void apply(const Eigen::MatrixXd& change, const GaussianBasis& basis, const Eigen::MatrixXd& trained, Table& table) {
    if (change.size() == 0) {
      if (change_.size() != 0) table.build(basis, trained);
      change_.resize(0, Eigen::NoChange);
      return;
    }
    const Weights difference = change_.size() == 0 ? Weights(change) : Weights(change - change_);
    Eigen::Index first = 0, last = difference.rows() - 1;
    while (first <= last && difference.row(first).isZero(0.0)) ++first;
    while (last >= first && difference.row(last).isZero(0.0)) --last;
    if (first <= last) table.add(difference, static_cast<int>(first), static_cast<int>(last));
    change_ = change;
  }

 private:
  std::vector<ViaPoint> points_;
  std::vector<size_t> index_;  // each point's index in the list the user gave (for messages)
  Weights change_;             // of the current run; empty: none
};

// 0, 1, ..., n - 1: the indices of a list given whole.
inline std::vector<size_t> whole_list(size_t n) {
  std::vector<size_t> out(n);
  for (size_t i = 0; i < n; ++i) out[i] = i;
  return out;
}

}  // namespace qdmp
