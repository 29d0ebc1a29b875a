// The rhythmic Cartesian system: a rhythmic position system and a rhythmic
// orientation system on one phase angle (system_product.hpp), learned with
// one period and one phase for both parts; RhythmicCartesianDMP is it under
// the runner.
#pragma once

#include <optional>
#include <vector>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_dmp.hpp"
#include "qdmp/dmp/system_product.hpp"

namespace qdmp {

struct RhythmicCartesianModel {
  RhythmicPositionModel position;
  RhythmicOrientationModel orientation;

  bool trained() const { return position.trained() && orientation.trained(); }
};

// Where a run starts and how it goes; unset fields take the trained values.
struct RhythmicCartesianStart {
  std::optional<Eigen::VectorXd> y0, yd0, y_anchor, y_amplitude;
  std::optional<Quat> q0, q_anchor;
  std::optional<Vec3> omega0, q_amplitude;
  std::optional<double> period;
};

// Both parts' targets; they share one period.
struct RhythmicCartesianTarget {
  RhythmicPositionTarget position;
  RhythmicOrientationTarget orientation;
};

class RhythmicCartesianSystem
    : public SystemTypes<RhythmicCartesianModel, RhythmicCartesianStart, RhythmicCartesianTarget, CartesianInput,
                         CartesianSample, CartesianTrajectory>,
      public SystemProduct<RhythmicCartesianSystem, RhythmicPositionSystem, RhythmicOrientationSystem> {
 public:
  static constexpr bool kPeriodic = true;

  explicit RhythmicCartesianSystem(int n_kernels = kRhythmicKernels, const Gains& gains = rhythmic_gains())
      : SystemProduct(RhythmicPositionSystem(n_kernels, gains), RhythmicOrientationSystem(n_kernels, gains)) {}

  static const PositionInput& first_input(const CartesianInput& in) { return in.position; }
  static const OrientationInput& second_input(const CartesianInput& in) { return in.orientation; }

  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const QuatStack& q, const RhythmicFitOptions& options = {}) {
    fit(std::vector<CartesianDemo>{CartesianDemo{t, y, q}}, options);
  }

  // One recording or several: each recording's period is the one given, or
  // the estimate from its positions and orientations together (each part
  // scaled to unit spread, so that metres and quaternions count alike); a
  // later recording joins at the phase where both parts of its cycle best
  // match the first's. Both parts are fitted before either is kept.
  void fit(const std::vector<CartesianDemo>& demos, const RhythmicFitOptions& options = {}) {
    options.validate();
    check_demo_count(demos);
    RhythmicPositionModel position = first_.model();
    RhythmicOrientationModel orientation = second_.model();
    std::vector<detail::CycleTargets> positions(demos.size()), orientations(demos.size());
    std::vector<Eigen::MatrixXd> both(demos.size());
    for (size_t i = 0; i < demos.size(); ++i)
      for_demo(i, demos.size(), [&] {
        const CartesianDemo& d = demos[i];
        const PositionDemo p{d.t, d.y, std::nullopt, std::nullopt};
        RhythmicPositionSystem::check_demo(p, i == 0 ? -1 : demos.front().y.cols());
        const QuatStack q = RhythmicOrientationSystem::checked_demo(OrientationDemo{d.t, d.q, std::nullopt, std::nullopt});
        const double period = options.period ? *options.period : estimate_period(d.t, unit_spread(d.y, q), "y");
        require_period(period, "period");
        detail::require_whole_cycle(d.t, period);
        positions[i] = first_.cycle_of(p, period, position, i == 0);
        orientations[i] = second_.cycle_of(d.t, q, period, orientation, i == 0);
        both[i] = unit_spread(positions[i].centred, orientations[i].centred);
      });
    const std::vector<double> offsets = detail::phase_offsets(both);
    first_.fit_cycles(positions, offsets, options.ridge, position);
    second_.fit_cycles(orientations, offsets, options.ridge, orientation);
    set_model(RhythmicCartesianModel{position, orientation});
  }

  void set_model(const RhythmicCartesianModel& m) {
    require(m.position.period == m.orientation.period, "period", "position and orientation models must share one period");
    require(m.position.n_kernels == m.orientation.n_kernels, "n_kernels",
            "position and orientation models must have the same number of kernels");
    set_models(m.position, m.orientation);
  }

  RhythmicCartesianModel model() const { return RhythmicCartesianModel{first_.model(), second_.model()}; }
  const RhythmicPositionSystem& position() const { return first_; }
  const RhythmicOrientationSystem& orientation() const { return second_; }
  Eigen::Index dims() const { return first_.dims(); }

  template <class State>
  double phase_speed(const State& s) const { return first_.phase_speed(first_part(s)); }

  template <class State>
  void start(const RhythmicCartesianStart& s, double tau, State&& state) {
    require_trained();
    // Every field is checked before either part changes: the orientation
    // part checks its own before it starts, the position part's are checked first.
    const RhythmicPositionStart position{s.y0, s.yd0, s.y_anchor, s.y_amplitude, std::nullopt};
    if (position.y0) first_.check_vector(*position.y0, "y0");
    if (position.yd0) first_.check_vector(*position.yd0, "yd0");
    if (position.anchor) first_.check_vector(*position.anchor, "y_anchor");
    if (position.amplitude) detail::check_amplitude(*position.amplitude, dims());
    second_.start(RhythmicOrientationStart{s.q0, s.q_anchor, s.omega0, s.q_amplitude, std::nullopt}, tau,
                  second_part(state));
    first_.start(position, tau, first_part(state));
  }

  template <class State>
  void set_goal(const RhythmicCartesianTarget& target, double filter_gain, State&& s) {
    if (!(target.position.period == target.orientation.period))
      fail("period", "must be one for both parts: position " + number_text(target.position.period) + " s, orientation " +
                         number_text(target.orientation.period) + " s");
    first_.check_vector(target.position.anchor, "y_anchor");
    detail::check_amplitude(target.position.amplitude, dims());
    require_period(target.position.period, "period");
    second_.set_goal(target.orientation, filter_gain, second_part(s));
    first_.set_goal(target.position, filter_gain, first_part(s));
  }

  template <class State>
  RhythmicCartesianTarget goal(const State& s) const {
    return {first_.goal(first_part(s)), second_.goal(second_part(s))};
  }
  RhythmicCartesianTarget target() const { return {first_.target(), second_.target()}; }

 private:
  // Two blocks side by side, each divided by its overall spread (root mean
  // square about its column means; 1 where it does not move).
  static Eigen::MatrixXd unit_spread(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
    Eigen::MatrixXd out(a.rows(), a.cols() + b.cols());
    out << a / spread(a), b / spread(b);
    return out;
  }
  static double spread(const Eigen::MatrixXd& m) {
    const double s = std::sqrt((m.rowwise() - m.colwise().mean()).squaredNorm() / static_cast<double>(m.size()));
    return s > 0.0 ? s : 1.0;
  }
};

using RhythmicCartesianDMP = DMP<RhythmicCartesianSystem>;

}  // namespace qdmp
