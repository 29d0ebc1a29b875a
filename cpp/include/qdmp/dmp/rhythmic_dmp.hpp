// Rhythmic DMPs: a periodic motion about an anchor, learned from a recording
// of a few cycles, for position (any number of dimensions) and orientation
// (the quaternion-error formulation), under the runner of dmp.hpp with the
// phase angle phi (kPeriodic).
//
// With tau = period / 2 pi, sigma the speed factor of a period change
// (period_run / period_now) and tau_e = tau / sigma:
//   position:     tau_e dz/dt = alpha_z (beta_z (g - y) - z) + a . f(phi),   tau_e dy/dt = z
//   orientation:  tau_e dz/dt = -alpha_z (beta_z e + z) + a . f(phi),        tau_e de/dt = z
// where e = 2 log(Qa conj(Q)) and Q = exp(-e / 2) Qa: (14) and (15) with the
// anchor Qa as the goal. f is periodic (periodic_basis.hpp), a the amplitude
// per component (1: the demo's cycle), g or Qa the anchor, the cycle's
// centre. The coupling terms of (28), phase stopping (26) and tau adaptation
// (27) act as in the discrete DMPs. Anchor, amplitude and period change at
// once or through one filter of gain alpha_g, as the goal filter (25):
//   dg/dt = alpha_g (g_new - g), da/dt = alpha_g (a_new - a),
//   dsigma/dt = alpha_g (sigma_new - sigma),
// so that position (orientation) and velocity stay continuous. A stop is the
// amplitude filtered to 0: the motion comes to rest at the anchor.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "qdmp/dmp/demo_samples.hpp"
#include "qdmp/dmp/dmp.hpp"
#include "qdmp/dmp/learning.hpp"
#include "qdmp/dmp/modulation.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/dmp/period.hpp"
#include "qdmp/dmp/periodic_basis.hpp"
#include "qdmp/dmp/position_dmp.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/lie/quaternion.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// The default alpha_z of the rhythmic kinds (beta_z = alpha_z / 4): a run
// settles into its cycle within a fraction of a period (rate alpha_z pi /
// period), and at a 1 ms step a period down to 0.63 s needs no substep
// (dt alpha_z 2 pi / period <= kMaxStepRatio).
constexpr double kRhythmicAlphaZ = 10.0;
inline Gains rhythmic_gains() { return Gains::with(kRhythmicAlphaZ); }
// The kernels of a rhythmic DMP's periodic forcing term unless given.
constexpr int kRhythmicKernels = 50;

// The largest amplitude factor: a hundredfold of the demo's cycle.
constexpr double kMaxAmplitude = 100.0;
// An orientation cycle stays within this angle of its anchor (rad): short
// of pi, where the shortest rotation e = 2 log(Qa conj(Q)) from the anchor
// (the cycle's mean) changes its axis at once.
constexpr double kMaxCycleAngle = 0.9 * kPi;

// How a rhythmic model is learned: the period (s) when known, else estimated
// from the first recording (estimate_period); the ridge of the least squares.
struct RhythmicFitOptions {
  std::optional<double> period;
  double ridge = 1e-9;

  void validate() const {
    if (period) require_period(*period, "period");
    require(std::isfinite(ridge) && ridge >= 0.0, "ridge", "must be a finite number >= 0");
  }
};

// What a run may change online, at once or through the filter: the anchor,
// the amplitude per component and the period (s).
template <class AnchorT, class AmplitudeT>
struct RhythmicTarget {
  using Anchor = AnchorT;
  using Amplitude = AmplitudeT;
  Anchor anchor;
  Amplitude amplitude;
  double period = 1.0;
};

namespace detail {

inline void check_amplitude(const Eigen::Ref<const Eigen::VectorXd>& a, Eigen::Index dims) {
  if (!(a.size() == dims))
    fail("amplitude", "must have " + std::to_string(dims) + " entries, got " + std::to_string(a.size()));
  for (Eigen::Index k = 0; k < a.size(); ++k)
    if (!(std::isfinite(a[k]) && a[k] >= 0.0 && a[k] <= kMaxAmplitude))
      fail("amplitude", "entry " + std::to_string(k) + " is " + number_text(a[k]) +
                            ": each factor of the demo's cycle must lie in [0, 100] (0: no cycle, at the anchor)");
}

// What one recording gives the fit: its cycle's forcing term at grid phases,
// and the cycle less its mean there, to align later recordings to the first.
struct CycleTargets {
  Eigen::VectorXd phi;
  Eigen::MatrixXd forcing, centred;
};

// forcing(y, dy, ddy) is the transformation system's forcing term for the
// cycle's value and its rates in phi (tau cancels: tau dy/dt = dy/dphi).
template <class Forcing>
CycleTargets cycle_targets(const FourierCycle& cycle, int grid, Forcing&& forcing) {
  CycleTargets out;
  out.phi.resize(grid);
  out.forcing.resize(grid, cycle.mean.size());
  out.centred.resize(grid, cycle.mean.size());
  Eigen::RowVectorXd y, dy, ddy;
  for (int j = 0; j < grid; ++j) {
    out.phi[j] = 2.0 * kPi * j / grid;
    cycle.at(out.phi[j], y, dy, ddy);
    out.forcing.row(j) = forcing(y, dy, ddy);
    out.centred.row(j) = y - cycle.mean;
  }
  return out;
}

// The harmonics of a recording's series: kHarmonicsPerKernel a kernel, and
// fewer than half the samples of one cycle.
inline int harmonics_for(int n_kernels, const Eigen::VectorXd& t, double period) {
  const double per_cycle = static_cast<double>(t.size() - 1) * period / (t[t.size() - 1] - t[0]);
  const int most = std::max(1, static_cast<int>(per_cycle / 2.0) - 1);
  return std::clamp(static_cast<int>(kHarmonicsPerKernel * n_kernels), 1, most);
}

// The shift (rad) of `other`'s cycle that best matches `first`'s, both at
// the same grid phases: circular cross-correlation, refined between grid
// points by a parabola. other's phase phi is first's phi + shift.
inline double phase_offset(const Eigen::MatrixXd& first, const Eigen::MatrixXd& other) {
  const Eigen::Index n = first.rows();
  Eigen::VectorXd score(n);
  for (Eigen::Index shift = 0; shift < n; ++shift) {
    double s = 0.0;
    for (Eigen::Index b = 0; b < n; ++b) s += first.row((b + shift) % n).dot(other.row(b));
    score[shift] = s;
  }
  Eigen::Index best;
  score.maxCoeff(&best);
  const double a = score[(best + n - 1) % n], b = score[best], c = score[(best + 1) % n];
  const double curvature = a - 2.0 * b + c;
  const double fine = curvature < 0.0 ? 0.5 * (a - c) / curvature : 0.0;
  return 2.0 * kPi * (static_cast<double>(best) + fine) / static_cast<double>(n);
}

// Each recording's shift to the first's phase (the first's: 0), from its
// cycle less its mean at the grid phases (`centred`, one per recording).
inline std::vector<double> phase_offsets(const std::vector<Eigen::MatrixXd>& centred) {
  std::vector<double> out(centred.size(), 0.0);
  for (size_t i = 1; i < centred.size(); ++i) out[i] = phase_offset(centred.front(), centred[i]);
  return out;
}

inline std::vector<double> phase_offsets(const std::vector<CycleTargets>& cycles) {
  std::vector<Eigen::MatrixXd> centred;
  for (const CycleTargets& c : cycles) centred.push_back(c.centred);
  return phase_offsets(centred);
}

// Weights fitted to every recording's cycle at once, each shifted by its offset.
inline Eigen::MatrixXd fit_cycles(const PeriodicBasis& basis, const std::vector<CycleTargets>& cycles,
                                  const std::vector<double>& offsets, double ridge) {
  const Eigen::Index grid = cycles.front().phi.size();
  Eigen::VectorXd phi(grid * static_cast<Eigen::Index>(cycles.size()));
  Eigen::MatrixXd target(phi.size(), cycles.front().forcing.cols());
  for (size_t i = 0; i < cycles.size(); ++i) {
    phi.segment(static_cast<Eigen::Index>(i) * grid, grid) = cycles[i].phi.array() + offsets[i];
    target.middleRows(static_cast<Eigen::Index>(i) * grid, grid) = cycles[i].forcing;
  }
  return basis.fit(phi, target, ridge);
}

// The grid of a fit: as many phases as the step's table has points.
inline int fit_grid(const PeriodicBasis& basis) { return PeriodicForcing::kTablePointsPerKernel * basis.size(); }

// The time weights (half intervals at each side) of a recording's samples
// within its whole cycles from its start, summing to 1: for the mean
// orientation over the cycle.
inline Eigen::VectorXd cycle_weights(const Eigen::VectorXd& t, double period) {
  const double span = t[t.size() - 1] - t[0];
  const double end = t[0] + std::max(1.0, std::floor(span / period)) * period;
  Eigen::VectorXd w = Eigen::VectorXd::Zero(t.size());
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    if (t[k] > end + 1e-12) break;
    const double before = k > 0 ? 0.5 * (t[k] - t[k - 1]) : 0.0;
    const double after = k + 1 < t.size() ? 0.5 * (t[k + 1] - t[k]) : 0.0;
    w[k] = before + after;
  }
  return w / w.sum();
}

// Throws unless the recording at t spans one period at least.
inline void require_whole_cycle(const Eigen::VectorXd& t, double period) {
  const double span = t[t.size() - 1] - t[0];
  if (!(span >= period * (1.0 - 1e-9)))
    fail("t", "spans " + number_text(span) + " s, less than one period (" + number_text(period) +
                  " s): a rhythmic DMP learns from at least one whole cycle");
}

// A recording's period: the one given, or its estimate; at most its span.
inline double checked_period(const Eigen::VectorXd& t, const Eigen::MatrixXd& values, const RhythmicFitOptions& options,
                             const char* argument) {
  const double period = options.period ? *options.period : estimate_period(t, values, argument);
  require_period(period, options.period ? "period" : argument);
  require_whole_cycle(t, period);
  return period;
}

}  // namespace detail

// ---- Position ---------------------------------------------------------------

// Everything a trained rhythmic position DMP is.
struct RhythmicPositionModel {
  Gains gains;              // alpha_z, beta_z (alpha_x plays no part: the phase is an angle)
  int n_kernels = kRhythmicKernels;
  Eigen::MatrixXd weights;  // n_kernels x D, empty until trained
  double period = 1.0;      // s
  Eigen::VectorXd anchor;   // the cycle's centre: the recording's mean over its whole cycles
  Eigen::VectorXd y0;       // the recording's first sample, at phase 0

  Eigen::Index dims() const { return anchor.size(); }
  bool trained() const { return dims() > 0 && weights.rows() == n_kernels && weights.cols() == dims(); }
};

// Where a run starts and how it goes; unset fields take the trained values
// (yd0: rest; amplitude: 1, the demo's cycle).
struct RhythmicPositionStart {
  std::optional<Eigen::VectorXd> y0, yd0, anchor, amplitude;
  std::optional<double> period;
};

using RhythmicPositionTarget = RhythmicTarget<Eigen::VectorXd, Eigen::VectorXd>;

class RhythmicPositionSystem
    : public SystemTypes<RhythmicPositionModel, RhythmicPositionStart, RhythmicPositionTarget, PositionInput,
                         PositionSample, PositionTrajectory>,
      public PositionDistance<RhythmicPositionSystem> {
 public:
  static constexpr bool kPeriodic = true;
  // The integrated state: [y, z = tau_e dy/dt, g, a] (D each) and sigma.
  static constexpr int kStateSize = Eigen::Dynamic;
  Eigen::Index state_size() const { return 4 * dims() + 1; }

  explicit RhythmicPositionSystem(int n_kernels = kRhythmicKernels, const Gains& gains = rhythmic_gains()) {
    gains.validate();
    basis_ = PeriodicBasis(n_kernels);
    model_.gains = gains;
    model_.n_kernels = n_kernels;
  }

  // Learns from one recording (t (N), y (N, D)) or several of one task. Each
  // recording's period is the one given, or else its own estimate; its cycle
  // is the Fourier series fitted to all its samples (detail::FourierCycle)
  // and its anchor that series' mean. The model's period, anchor and start
  // are the first recording's; a later one joins at the phase where its
  // cycle matches the first's.
  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const RhythmicFitOptions& options = {}) {
    fit(std::vector<PositionDemo>{PositionDemo{t, y, std::nullopt, std::nullopt}}, options);
  }
  void fit(const std::vector<PositionDemo>& demos, const RhythmicFitOptions& options) {
    options.validate();
    check_demo_count(demos);
    RhythmicPositionModel m = model_;
    std::vector<detail::CycleTargets> cycles(demos.size());
    for (size_t i = 0; i < demos.size(); ++i)
      for_demo(i, demos.size(), [&] {
        check_demo(demos[i], i == 0 ? -1 : demos.front().y.cols());
        cycles[i] = cycle_of(demos[i], detail::checked_period(demos[i].t, demos[i].y, options, "y"), m, i == 0);
      });
    fit_cycles(cycles, detail::phase_offsets(cycles), options.ridge, m);
    commit(m);
  }

  // The steps of fit(), for a product that shares the periods and offsets
  // of both its parts: the checks of one recording (`dims` its columns
  // must have, -1: any), its cycle at a period (the model's period, anchor
  // and start from the first), and the weights of all cycles.
  static void check_demo(const PositionDemo& d, Eigen::Index dims) {
    check_time(d.t);
    require(d.y.cols() >= 1, "y", "must have at least one column");
    if (!(d.y.cols() <= kMaxDimensions)) fail("y", "has more than " + std::to_string(kMaxDimensions) + " columns");
    check_samples(d.y, d.t.size(), d.y.cols(), "y");
    if (dims >= 0 && d.y.cols() != dims)
      fail("y", "must have as many columns as demos[0].y (" + std::to_string(dims) + ")");
  }

  detail::CycleTargets cycle_of(const PositionDemo& d, double period, RhythmicPositionModel& m, bool first) const {
    const Eigen::VectorXd phi = (d.t.array() - d.t[0]) * (2.0 * kPi / period);
    const detail::FourierCycle cycle(phi, d.y, detail::harmonics_for(m.n_kernels, d.t, period));
    const Gains& g = m.gains;
    if (first) {
      m.period = period;
      m.anchor = cycle.mean.transpose();
      m.y0 = d.y.row(0).transpose();
    }
    return detail::cycle_targets(cycle, detail::fit_grid(basis_), [&](const auto& y, const auto& dy, const auto& ddy) {
      return Eigen::RowVectorXd(ddy - g.alpha_z * (g.beta_z * (cycle.mean - y) - dy));  // (1) in phi
    });
  }

  void fit_cycles(const std::vector<detail::CycleTargets>& cycles, const std::vector<double>& offsets, double ridge,
                  RhythmicPositionModel& m) const {
    m.weights = detail::fit_cycles(basis_, cycles, offsets, ridge);
    require_all_finite(m.weights, "y");
  }

  void set_model(const RhythmicPositionModel& m) {
    m.gains.validate();
    PeriodicBasis basis(m.n_kernels);
    if (!(m.anchor.size() >= 1 && m.anchor.size() <= kMaxDimensions))
      fail("anchor", "must have 1.." + std::to_string(kMaxDimensions) + " entries");
    require(m.y0.size() == m.anchor.size(), "y0", "must have as many entries as anchor");
    require(m.weights.rows() == m.n_kernels && m.weights.cols() == m.anchor.size(), "weights",
            "must have n_kernels rows and a column per component");
    require_all_finite(m.weights, "weights");
    require_period(m.period, "period");
    require_all_bounded(m.anchor, "anchor");
    require_all_bounded(m.y0, "y0");
    basis_ = basis;
    commit(m);
  }

  const RhythmicPositionModel& model() const { return model_; }
  const PeriodicBasis& basis() const { return basis_; }
  Eigen::Index dims() const { return model_.dims(); }
  double trained_tau() const { return model_.period / (2.0 * kPi); }
  static double alpha_x() { return 1.0; }
  void set_step_path(StepPath path) { forcing_.use_table(path == StepPath::Fast); }
  void require_trained() const { require(model_.trained(), "dmp", "is not trained: call fit() first"); }

  void check_vector(const Eigen::VectorXd& v, const char* argument) const { check_position_vector(v, dims(), argument); }
  void check(const PositionInput& in) const { check_position_input(in, dims()); }
  void prepare(const PositionInput&) {}

  template <class State>
  void start(const RhythmicPositionStart& start, double tau, State&& s) {
    require_trained();
    const Eigen::Index d = dims();
    if (start.y0) check_vector(*start.y0, "y0");
    if (start.yd0) check_vector(*start.yd0, "yd0");
    if (start.anchor) check_vector(*start.anchor, "anchor");
    if (start.amplitude) detail::check_amplitude(*start.amplitude, d);
    run_period_ = 2.0 * kPi * tau;
    target_.anchor = start.anchor ? *start.anchor : model_.anchor;
    target_.amplitude = start.amplitude ? *start.amplitude : Eigen::VectorXd::Ones(d);
    target_.period = run_period_;
    filter_gain_ = 0.0;
    speed_now_ = 1.0;
    s.head(d) = start.y0 ? *start.y0 : model_.y0;
    s.segment(d, d) = start.yd0 ? Eigen::VectorXd(tau * *start.yd0) : Eigen::VectorXd::Zero(d);
    s.segment(2 * d, d) = target_.anchor;
    s.segment(3 * d, d) = target_.amplitude;
    s[4 * d] = 1.0;
  }

  // A new anchor, amplitude and period: at once (filter_gain 0; a new period
  // then changes the velocity at once) or through the filter.
  template <class State>
  void set_goal(const RhythmicPositionTarget& target, double filter_gain, State&& s) {
    const Eigen::Index d = dims();
    check_vector(target.anchor, "anchor");
    detail::check_amplitude(target.amplitude, d);
    require_period(target.period, "period");
    target_ = target;
    filter_gain_ = filter_gain;
    if (filter_gain == 0.0) reach_target(s);
  }

  template <class State, class Out>
  EIGEN_ALWAYS_INLINE void derivative(const State& s, double phi, const Timing& timing, const Modulation& m, const PositionInput& in, Out&& out) {
    const double tau = timing.tau;
    const Eigen::Index d = dims();
    const Gains& g = model_.gains;
    const double speed = s[4 * d], inv = speed / tau;
    const Eigen::VectorXd& f = forcing_.at(phi);
    for (Eigen::Index k = 0; k < d; ++k) {
      const double y = s[k], z = s[d + k], anchor = s[2 * d + k], a = s[3 * d + k];
      out[d + k] = (g.alpha_z * (g.beta_z * (anchor - y) - z) + a * f[k]) * inv;
      out[k] = z * inv;
      out[2 * d + k] = filter_gain_ * (target_.anchor[k] - anchor);
      out[3 * d + k] = filter_gain_ * (target_.amplitude[k] - a);
    }
    out[4 * d] = filter_gain_ * (run_period_ / target_.period - speed);
    coupling_gain_ = add_position_coupling(s, in, m, inv, d, out);
    inv_tau_ = inv;
    speed_change_ = out[4 * d] / speed;
  }

  template <class State>
  double phase_speed(const State& s) const { return s[4 * dims()]; }

  // Semi-implicit Euler's kick: tau_e dy/dt = z + c with the last derivative's tau_e.
  template <class Tangent>
  void kick(Tangent&& v, double h, double) const {
    v.head(dims()) += (h * inv_tau_) * v.segment(dims(), dims());
  }

  // Within 1e-12 of its targets the filter sets them and ends.
  template <class State>
  void project(State&& s) {
    if (goal_moves() && distance_to_target2(s) < 1e-24) {
      filter_gain_ = 0.0;
      reach_target(s);
    }
  }

  // yd = (z + c) sigma / tau; ydd = dz/dt sigma / tau - k yd sigma / tau
  // (spatial coupling, the robot held) + yd dsigma/dt / sigma.
  template <class State, class Tangent>
  void write(const State& s, const Tangent& k, PositionState& out) const {
    const Eigen::Index d = dims();
    out.y = s.head(d);
    out.yd = k.head(d);
    out.ydd = k.segment(d, d) * inv_tau_ + speed_change_ * out.yd;
    if (coupling_gain_ != 0.0) out.ydd -= (coupling_gain_ * inv_tau_) * out.yd;
  }

  static bool finite(const PositionState& s) { return std::isfinite(s.y.sum() + s.yd.sum() + s.ydd.sum()); }
  bool goal_moves() const { return filter_gain_ > 0.0; }

  template <class State, class Tangent>
  double limited_tau(const State&, const Tangent& k, double tau, const MotionLimits& limits) const {
    return position_limited_tau(k, dims(), tau, limits);
  }
  double fastest_rate(double tau, const Modulation& m, const PositionInput& in) const {
    const double coupling = m.coupling == Coupling::Spatial && in.y_robot ? m.coupling_gain : 0.0;
    const double speed = std::max(speed_now_, run_period_ / target_.period);
    return std::max(std::max(model_.gains.stiffest_rate(), coupling) * speed / tau, filter_gain_);
  }

  // The current anchor, amplitude and period (they move under the filter).
  template <class State>
  RhythmicPositionTarget goal(const State& s) const {
    const Eigen::Index d = dims();
    return {s.segment(2 * d, d), s.segment(3 * d, d), run_period_ / s[4 * d]};
  }
  const RhythmicPositionTarget& target() const { return target_; }

 private:
  template <class State>
  void reach_target(State&& s) {
    const Eigen::Index d = dims();
    s.segment(2 * d, d) = target_.anchor;
    s.segment(3 * d, d) = target_.amplitude;
    s[4 * d] = run_period_ / target_.period;
    speed_now_ = s[4 * d];
  }

  template <class State>
  double distance_to_target2(const State& s) {
    const Eigen::Index d = dims();
    speed_now_ = s[4 * d];
    const double ds = s[4 * d] - run_period_ / target_.period;
    return (s.segment(2 * d, d) - target_.anchor).squaredNorm() + (s.segment(3 * d, d) - target_.amplitude).squaredNorm() +
           ds * ds;
  }

  void commit(const RhythmicPositionModel& m) {
    model_ = m;
    forcing_.build(basis_, m.weights);
    target_ = {m.anchor, Eigen::VectorXd::Ones(m.dims()), m.period};
  }

  RhythmicPositionModel model_;
  PeriodicBasis basis_;
  PeriodicForcing forcing_;
  RhythmicPositionTarget target_;
  double run_period_ = 1.0;     // the run's nominal period (reset's, or the trained one)
  double filter_gain_ = 0.0;
  double speed_now_ = 1.0;      // sigma after the last step
  // Of the last derivative(): sigma / tau, dsigma/dt / sigma and the spatial coupling's gain (else 0).
  double inv_tau_ = 1.0, speed_change_ = 0.0, coupling_gain_ = 0.0;
};

using RhythmicPositionDMP = DMP<RhythmicPositionSystem>;

// ---- Orientation (the quaternion-error formulation) -------------------------

// Everything a trained rhythmic orientation DMP is.
struct RhythmicOrientationModel {
  Gains gains;              // alpha_z, beta_z (alpha_x plays no part)
  int n_kernels = kRhythmicKernels;
  Eigen::MatrixXd weights;  // n_kernels x 3, empty until trained
  double period = 1.0;      // s
  Quat anchor = quat::identity();  // the cycle's centre: the recording's mean orientation over its whole cycles
  Quat q0 = quat::identity();      // the recording's first sample, at phase 0 (the anchor's hemisphere)

  bool trained() const { return weights.rows() == n_kernels && weights.cols() == 3; }
};

// Where a run starts and how it goes; unset fields take the trained values
// (omega0: rest; amplitude: 1 in each error component).
struct RhythmicOrientationStart {
  std::optional<Quat> q0, anchor;
  std::optional<Vec3> omega0, amplitude;
  std::optional<double> period;
};

using RhythmicOrientationTarget = RhythmicTarget<Quat, Vec3>;

class RhythmicOrientationSystem
    : public SystemTypes<RhythmicOrientationModel, RhythmicOrientationStart, RhythmicOrientationTarget,
                         OrientationInput, OrientationSample, OrientationTrajectory>,
      public OrientationDistanceRate {
 public:
  static constexpr bool kPeriodic = true;
  // The integrated state: [e, z = tau_e de/dt, u_a, a, sigma], u_a the
  // anchor's chart: Qa = exp(u_a / 2) * anchor_base (it moves under the filter).
  static constexpr int kStateSize = 13;
  static Eigen::Index state_size() { return kStateSize; }

  explicit RhythmicOrientationSystem(int n_kernels = kRhythmicKernels, const Gains& gains = rhythmic_gains()) {
    gains.validate();
    basis_ = PeriodicBasis(n_kernels);
    model_.gains = gains;
    model_.n_kernels = n_kernels;
  }

  // Learns from one recording (t (N), q (N, 4) unit quaternions [w, x, y, z],
  // made sign-continuous) or several of one task, as the position system
  // does; the anchor is the mean orientation over the whole cycles (the
  // rotation about which the errors average to 0), and the cycle must stay
  // within kMaxCycleAngle of it.
  void fit(const Eigen::VectorXd& t, const QuatStack& q, const RhythmicFitOptions& options = {}) {
    fit(std::vector<OrientationDemo>{OrientationDemo{t, q, std::nullopt, std::nullopt}}, options);
  }
  void fit(const std::vector<OrientationDemo>& demos, const RhythmicFitOptions& options) {
    options.validate();
    check_demo_count(demos);
    RhythmicOrientationModel m = model_;
    std::vector<detail::CycleTargets> cycles(demos.size());
    for (size_t i = 0; i < demos.size(); ++i)
      for_demo(i, demos.size(), [&] {
        const QuatStack q = checked_demo(demos[i]);
        cycles[i] = cycle_of(demos[i].t, q, detail::checked_period(demos[i].t, Eigen::MatrixXd(q), options, "q"), m,
                             i == 0);
      });
    fit_cycles(cycles, detail::phase_offsets(cycles), options.ridge, m);
    commit(m);
  }

  // The steps of fit() (see RhythmicPositionSystem): a recording's checked,
  // normalised and sign-continuous quaternions, its cycle at a period, and
  // the weights of all cycles.
  static QuatStack checked_demo(const OrientationDemo& d) {
    check_time(d.t);
    return checked_quaternions(d.q, d.t.size(), "q");
  }

  detail::CycleTargets cycle_of(const Eigen::VectorXd& t, const QuatStack& q, double period, RhythmicOrientationModel& m,
                                bool first) const {
    const Eigen::Index n = t.size();
    const Quat anchor = mean_orientation(q, detail::cycle_weights(t, period));
    Eigen::MatrixXd e(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) {
      e.row(k) = quat::error(anchor, quat::same_hemisphere(q.row(k).transpose(), anchor)).transpose();
      if (!(e.row(k).norm() <= kMaxCycleAngle))
        fail("q", "turns " + number_text(e.row(k).norm()) + " rad from the cycle's mean orientation at row " +
                      std::to_string(k) + ", beyond " + number_text(kMaxCycleAngle) +
                      " rad (0.9 pi): a rhythmic orientation cycle stays within that of its anchor");
    }
    const Eigen::VectorXd phi = (t.array() - t[0]) * (2.0 * kPi / period);
    const detail::FourierCycle cycle(phi, e, detail::harmonics_for(m.n_kernels, t, period));
    const Gains& g = m.gains;
    if (first) {
      m.period = period;
      m.anchor = anchor;
      m.q0 = quat::same_hemisphere(q.row(0).transpose(), anchor);
    }
    return detail::cycle_targets(cycle, detail::fit_grid(basis_), [&](const auto& y, const auto& dy, const auto& ddy) {
      return Eigen::RowVectorXd(ddy + g.alpha_z * (g.beta_z * y + dy));  // corrected (23) in phi, the anchor as goal
    });
  }

  void fit_cycles(const std::vector<detail::CycleTargets>& cycles, const std::vector<double>& offsets, double ridge,
                  RhythmicOrientationModel& m) const {
    m.weights = detail::fit_cycles(basis_, cycles, offsets, ridge);
    require_all_finite(m.weights, "q");
  }

  void set_model(const RhythmicOrientationModel& m) {
    m.gains.validate();
    PeriodicBasis basis(m.n_kernels);
    require(m.weights.rows() == m.n_kernels && m.weights.cols() == 3, "weights", "must have n_kernels rows and 3 columns");
    require_all_finite(m.weights, "weights");
    require_period(m.period, "period");
    RhythmicOrientationModel checked = m;
    checked.anchor = quat::checked_unit(m.anchor, "anchor");
    checked.q0 = quat::same_hemisphere(quat::checked_unit(m.q0, "q0"), checked.anchor);
    basis_ = basis;
    commit(checked);
  }

  // The mean orientation of samples q (sign-continuous) with weights w
  // (summing to 1): the Q about which the weighted errors 2 log(q_k conj(Q))
  // average to 0, by fixed-point iteration from the normalised weighted sum.
  static Quat mean_orientation(const QuatStack& q, const Eigen::VectorXd& w) {
    Quat mean = (q.transpose() * w).normalized();
    for (int iteration = 0; iteration < 50; ++iteration) {
      Vec3 step = Vec3::Zero();
      for (Eigen::Index k = 0; k < q.rows(); ++k)
        if (w[k] > 0.0) step += w[k] * quat::error(quat::same_hemisphere(q.row(k).transpose(), mean), mean);
      mean = quat::renormalized(quat::mul(quat::exp(0.5 * step), mean));
      if (step.norm() < 1e-14) break;
    }
    return mean;
  }

  const RhythmicOrientationModel& model() const { return model_; }
  const PeriodicBasis& basis() const { return basis_; }
  static Eigen::Index dims() { return 3; }
  double trained_tau() const { return model_.period / (2.0 * kPi); }
  static double alpha_x() { return 1.0; }
  void set_step_path(StepPath path) {
    forcing_.use_table(path == StepPath::Fast);
    plain_ = path == StepPath::Plain;
  }
  void require_trained() const { require(model_.trained(), "dmp", "is not trained: call fit() first"); }

  void check(const OrientationInput& in) const { check_orientation_input(in); }
  void prepare(const OrientationInput&) {}

  template <class State>
  void start(const RhythmicOrientationStart& start, double tau, State&& s) {
    require_trained();
    const Quat anchor = start.anchor ? quat::checked_unit(*start.anchor, "anchor") : model_.anchor;
    const Quat q0 = start.q0 ? quat::same_hemisphere(quat::checked_unit(*start.q0, "q0"), anchor)
                             : quat::same_hemisphere(model_.q0, anchor);
    if (start.amplitude) detail::check_amplitude(*start.amplitude, 3);
    Vec3 omega0 = Vec3::Zero();
    if (start.omega0) {
      require_all_bounded(*start.omega0, "omega0");
      omega0 = *start.omega0;
    }
    // q0 in the anchor's hemisphere: |e0| <= pi, far from the shell 2 pi where (22) is singular.
    const Vec3 e0 = quat::error(anchor, q0);
    const Vec3 z = tau * quat::edot_at(e0, omega0);
    run_period_ = 2.0 * kPi * tau;
    target_ = {anchor, start.amplitude ? *start.amplitude : Vec3::Ones(), run_period_};
    filter_gain_ = 0.0;
    speed_now_ = 1.0;
    anchor_base_ = anchor;
    inv_tau_ = 1.0 / tau;
    velocity_ = z * inv_tau_;
    s.setZero();
    s.template head<3>() = e0;
    s.template segment<3>(3) = z;
    s.template segment<3>(9) = target_.amplitude;
    s[12] = 1.0;
  }

  // A new anchor, amplitude and period: at once (filter_gain 0: Q and omega
  // held, e and z re-expressed toward the new anchor; a new period changes
  // omega at once) or through the filter (the anchor turns about a fixed
  // axis and e follows it at the held Q, as the goal filter of the error
  // formulation).
  template <class State>
  void set_goal(const RhythmicOrientationTarget& target, double filter_gain, State&& s) {
    // In the current anchor's hemisphere: the anchor turns by its shortest rotation and Q keeps its sign.
    const Quat anchor = quat::same_hemisphere(quat::checked_unit(target.anchor, "anchor"), anchor_of(s));
    detail::check_amplitude(target.amplitude, 3);
    require_period(target.period, "period");
    target_ = {anchor, target.amplitude, target.period};
    filter_gain_ = filter_gain;
    if (filter_gain == 0.0)
      reach_target(s);
    else
      anchor_offset_ = quat::error(anchor, anchor_base_);
  }

  template <class State, class Out>
  EIGEN_ALWAYS_INLINE void derivative(const State& s, double phi, const Timing& timing, const Modulation& m, const OrientationInput& in, Out&& out) {
    const double tau = timing.tau;
    const bool moving = goal_moves();
    const Quat anchor = moving ? anchor_of(s) : anchor_base_;
    const double speed = s[12];
    OrientationTerms t;
    t.pull = model_.gains.alpha_z;
    t.beta_z = model_.gains.beta_z;
    t.inv_tau = speed / tau;
    t.goal = &anchor;
    t.push = Vec3(s.template segment<3>(9)).cwiseProduct(forcing_.at(phi));
    if (in.z_c) t.push += *in.z_c;
    t.e_c = in.e_c;
    if (m.coupling == Coupling::Spatial && in.q_robot) {
      t.q_robot = in.q_robot;
      t.coupling_gain = m.coupling_gain;
    }
    const Vec3 e = s.template head<3>(), z = s.template segment<3>(3);
    ErrorEquations::derivative(e, z, t, out, velocity_);
    inv_tau_ = t.inv_tau;
    coupling_gain_ = t.coupling_gain;
    if (!moving) {
      out.template tail<7>().setZero();
      speed_change_ = 0.0;
      return;
    }
    const Vec3 anchor_rate = filter_gain_ * (anchor_offset_ - s.template segment<3>(6));
    out.template segment<3>(6) = anchor_rate;
    ErrorEquations::follow_goal(e, anchor_rate, out);
    out.template segment<3>(9) = filter_gain_ * (target_.amplitude - s.template segment<3>(9));
    out[12] = filter_gain_ * (run_period_ / target_.period - speed);
    speed_change_ = out[12] / speed;
  }

  template <class State>
  double phase_speed(const State& s) const { return s[12]; }

  // Semi-implicit Euler's kick: tau_e de/dt = z + c with the last derivative's tau_e.
  template <class Tangent>
  void kick(Tangent&& v, double h, double) const {
    v.template head<3>() += (h * inv_tau_) * v.template segment<3>(3);
  }

  // After a step under the filter: the anchor's chart re-centred; within
  // 1e-12 of every target the filter sets them and ends.
  template <class State>
  void project(State&& s) {
    if (!goal_moves()) return;
    anchor_base_ = quat::renormalized(anchor_of(s));
    // The anchor turns about the offset's fixed axis: what is left of the turn.
    anchor_offset_ -= s.template segment<3>(6);
    s.template segment<3>(6).setZero();
    speed_now_ = s[12];
    const double ds = s[12] - run_period_ / target_.period;
    if (anchor_offset_.squaredNorm() + (Vec3(s.template segment<3>(9)) - target_.amplitude).squaredNorm() + ds * ds < 1e-24) {
      filter_gain_ = 0.0;
      settle(s);  // within 1e-12 of the targets: no state to re-express
    }
  }

  // The sample from the last derivative(): de/dt with the anchor held and
  // its rate d/dt (z sigma / tau) = dz/dt sigma / tau + de/dt dsigma/dt / sigma,
  // through (15), (16), (21) (write_error_sample), with the moving anchor's
  // term under the filter.
  template <class State, class Tangent>
  void write(const State& s, const Tangent& k, OrientationState& out) {
    Vec3 rate = k.template segment<3>(3) * inv_tau_ + speed_change_ * velocity_;
    if (coupling_gain_ != 0.0) rate -= (coupling_gain_ * inv_tau_) * velocity_;
    const Quat anchor = anchor_of(s);
    const Vec3 e = s.template head<3>();
    write_error_sample(anchor, e, velocity_, k.template head<3>(), rate, goal_moves(), plain_, out);
  }

  static bool finite(const OrientationState& s) { return std::isfinite(s.q.sum() + s.omega.sum() + s.domega.sum()); }
  bool goal_moves() const { return filter_gain_ > 0.0; }

  // |omega| of the last derivative at tau against its limit (shaping.hpp).
  template <class State, class Tangent>
  double limited_tau(const State& s, const Tangent&, double tau, const MotionLimits& limits) const {
    if (!std::isfinite(limits.max_angular_velocity)) return 0.0;
    return tau_for_velocity(quat::omega_from_edot(s.template head<3>(), velocity_).norm(), tau,
                            limits.max_angular_velocity);
  }
  double fastest_rate(double tau, const Modulation& m, const OrientationInput& in) const {
    const double coupling = m.coupling == Coupling::Spatial && in.q_robot ? m.coupling_gain : 0.0;
    const double speed = std::max(speed_now_, run_period_ / target_.period);
    return std::max(std::max(model_.gains.stiffest_rate(), coupling) * speed / tau, filter_gain_);
  }

  template <class State>
  double distance2(const State& s, const OrientationInput& in, const Modulation&) const {
    if (!in.q_robot) return 0.0;
    return robot_distance2(*in.q_robot, quat::from_error(anchor_of(s), s.template head<3>()));
  }

  // The current anchor, amplitude and period (they move under the filter).
  template <class State>
  RhythmicOrientationTarget goal(const State& s) const {
    return {anchor_of(s), s.template segment<3>(9), run_period_ / s[12]};
  }
  const RhythmicOrientationTarget& target() const { return target_; }

 private:
  template <class State>
  Quat anchor_of(const State& s) const { return quat::chart_point(anchor_base_, s.template segment<3>(6)); }

  // The targets at once: Q and omega held across an anchor change.
  template <class State>
  void reach_target(State&& s) {
    const Vec3 e = s.template head<3>(), z = s.template segment<3>(3);
    const Quat q = quat::from_error(anchor_of(s), e);
    const Vec3 omega = quat::omega_from_edot(e, velocity_);
    const Vec3 coupling = velocity_ / inv_tau_ - z;  // the e_C of the last derivative()
    anchor_base_ = target_.anchor;
    s.template segment<3>(6).setZero();
    const Quat held = quat::same_hemisphere(q, anchor_base_);
    const Vec3 e_new = quat::error(anchor_base_, held);
    s.template head<3>() = e_new;
    if (!omega.isZero(0.0)) s.template segment<3>(3) = quat::edot_at(e_new, omega) / inv_tau_ - coupling;  // |e_new| <= pi
    settle(s);
    velocity_ = (Vec3(s.template segment<3>(3)) + coupling) * inv_tau_;
  }

  // The anchor, amplitude and speed set to their targets.
  template <class State>
  void settle(State&& s) {
    anchor_base_ = target_.anchor;
    s.template segment<3>(6).setZero();
    s.template segment<3>(9) = target_.amplitude;
    s[12] = run_period_ / target_.period;
    speed_now_ = s[12];
  }

  void commit(const RhythmicOrientationModel& m) {
    model_ = m;
    forcing_.build(basis_, m.weights);
    target_ = {m.anchor, Vec3::Ones(), m.period};
  }

  RhythmicOrientationModel model_;
  PeriodicBasis basis_;
  PeriodicForcing forcing_;
  RhythmicOrientationTarget target_{quat::identity(), Vec3::Ones(), 1.0};
  Quat anchor_base_ = quat::identity();  // the anchor's chart base, re-centred after each step under the filter
  Vec3 anchor_offset_ = Vec3::Zero();    // the filter's turn left: 2 log(Qa_new conj(anchor_base))
  double run_period_ = 1.0, filter_gain_ = 0.0, speed_now_ = 1.0;
  // Of the last derivative(): sigma / tau, dsigma/dt / sigma, the spatial
  // coupling's gain (else 0) and de/dt with the anchor held.
  double inv_tau_ = 1.0, speed_change_ = 0.0, coupling_gain_ = 0.0;
  Vec3 velocity_ = Vec3::Zero();
  bool plain_ = false;
};

using RhythmicOrientationDMP = DMP<RhythmicOrientationSystem>;

}  // namespace qdmp
