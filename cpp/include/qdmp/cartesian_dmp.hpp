// The Cartesian transformation system: a position system and an orientation
// system driven by one phase, so that position and orientation stay
// synchronised under every modulation; CartesianDMP is it under the runner.
#pragma once

#include <optional>
#include <vector>

#include "qdmp/dmp.hpp"
#include "qdmp/orientation_dmp.hpp"
#include "qdmp/position_dmp.hpp"

namespace qdmp {

// One demonstration: t (N), positions y (N, D), quaternions q (N, 4) [w, x, y, z].
struct CartesianDemo {
  Eigen::VectorXd t;
  RowMatrix y;
  QuatStack q;
};

struct CartesianModel {
  PositionModel position;
  OrientationModel orientation;

  bool trained() const { return position.trained() && orientation.trained(); }
};

// Optional per-step inputs of both parts (see PositionInput, OrientationInput).
struct CartesianInput {
  PositionInput position;
  OrientationInput orientation;

  bool empty() const { return position.empty() && orientation.empty(); }
};

// Where a run starts and goes; unset fields take the trained values.
struct CartesianStart {
  std::optional<Eigen::VectorXd> y0, y_goal, yd0;
  std::optional<Quat> q0, q_goal;
  std::optional<Vec3> omega0;
  std::optional<double> tau;
  bool align_goal = true;
  bool demo_velocity = false;  // both parts start with the demo's velocities (see the single DMPs)
};

// A new goal for either part or both; an unset part keeps its goal.
struct CartesianGoal {
  std::optional<Eigen::VectorXd> y;
  std::optional<Quat> q;
};

struct CartesianSample : SampleTime, PositionState, OrientationState {};


class CartesianSystem;

struct CartesianTrajectory : TimeRows, PositionRows, OrientationRows {
  CartesianTrajectory() = default;
  inline CartesianTrajectory(Eigen::Index n, const CartesianSystem& system);
  void store(Eigen::Index k, const CartesianSample& s) {
    TimeRows::store(k, s);
    PositionRows::store(k, s);
    OrientationRows::store(k, s);
  }
};

class CartesianSystem : public SystemTypes<CartesianModel, CartesianStart, CartesianGoal, CartesianInput,
                                           CartesianSample, CartesianTrajectory> {
 public:
  // The integrated state: the position part's (3 D), then the orientation part's (9).
  static constexpr int kStateSize = Eigen::Dynamic;
  Eigen::Index state_size() const { return position_.state_size() + OrientationSystem::kStateSize; }
  explicit CartesianSystem(int n_kernels = 60, const Gains& gains = Gains{},
                           Formulation formulation = Formulation::Error, LinearGate gate = LinearGate::None)
      : position_(n_kernels, gains, gate), orientation_(n_kernels, gains, formulation, gate) {
    sync_model();
  }

  // One demo: t (N), positions y (N, D), quaternions q (N, 4).
  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const QuatStack& q,
           const FitOptions& options = FitOptions{}) {
    fit(std::vector<CartesianDemo>{CartesianDemo{t, y, q}}, options);
  }

  // One demo or several (see the position and orientation fits); both parts
  // are fitted before either is kept.
  void fit(const std::vector<CartesianDemo>& demos, const FitOptions& options = FitOptions{}) {
    check_demo_count(demos);
    std::vector<PositionDemo> positions;
    std::vector<OrientationDemo> orientations;
    for (const CartesianDemo& d : demos) {
      positions.push_back(PositionDemo{d.t, d.y, std::nullopt, std::nullopt});
      orientations.push_back(OrientationDemo{d.t, d.q, std::nullopt, std::nullopt});
    }
    PositionSystem position = position_;
    OrientationSystem orientation = orientation_;
    position.fit(positions, options);
    orientation.fit(orientations, options);
    position_ = std::move(position);
    orientation_ = std::move(orientation);
    sync_model();
  }

  void set_model(const CartesianModel& m) {
    require(m.position.tau == m.orientation.tau, "tau", "position and orientation models must share one tau");
    require(m.position.gains.alpha_x == m.orientation.gains.alpha_x, "alpha_x",
            "position and orientation models must share one phase");
    require(m.position.n_kernels == m.orientation.n_kernels, "n_kernels",
            "position and orientation models must have the same number of kernels");
    PositionSystem position = position_;
    OrientationSystem orientation = orientation_;
    position.set_model(m.position);
    orientation.set_model(m.orientation);
    position_ = std::move(position);
    orientation_ = std::move(orientation);
    sync_model();
  }

  const CartesianModel& model() const { return model_; }
  const PositionSystem& position() const { return position_; }
  const OrientationSystem& orientation() const { return orientation_; }
  Eigen::Index dims() const { return position_.dims(); }
  double trained_tau() const { return position_.trained_tau(); }
  double alpha_x() const { return position_.alpha_x(); }

  void require_trained() const {
    position_.require_trained();
    orientation_.require_trained();
  }

  void check(const CartesianInput& in) const {
    position_.check(in.position);
    orientation_.check(in.orientation);
  }

  template <class State>
  void start(const CartesianStart& s, double tau, State&& state) {
    require_trained();
    // Every field is checked before either part changes.
    const PositionStart position{s.y0, s.y_goal, s.yd0, std::nullopt, s.demo_velocity};
    position_.check_start(position);
    orientation_.start(OrientationStart{s.q0, s.q_goal, s.omega0, std::nullopt, s.align_goal, s.demo_velocity}, tau,
                       orientation_part(state));
    position_.start(position, tau, position_part(state));
  }

  template <class State>
  void set_goal(const CartesianGoal& goal, double filter_gain, State&& s) {
    require(goal.y.has_value() || goal.q.has_value(), "goal", "needs a position goal, an orientation goal or both");
    if (goal.y) position_.check_vector(*goal.y, "y_goal");
    if (goal.q) quat::checked_unit(*goal.q, "q_goal");
    if (goal.y) position_.set_goal(*goal.y, filter_gain, position_part(s));
    if (goal.q) orientation_.set_goal(*goal.q, filter_gain, orientation_part(s));
  }

  // The parts' flows side by side on one phase and one tau.
  template <class State, class Out>
  void derivative(const State& s, double x, double tau, const Modulation& m, const CartesianInput& in, Out&& out) {
    position_.derivative(position_part(s), x, tau, m, in.position, position_part(out));
    orientation_.derivative(orientation_part(s), x, tau, m, in.orientation, orientation_part(out));
  }
  template <class State>
  void project(State&& s) {
    position_.project(position_part(s));
    orientation_.project(orientation_part(s));
  }
  template <class Tangent>
  void kick(Tangent&& v, double h, double tau) const {
    position_.kick(position_part(v), h, tau);
    OrientationSystem::kick(orientation_part(v), h, tau);
  }
  template <class State, class Tangent>
  void write(const State& s, const Tangent& k, CartesianSample& out) {
    position_.write(position_part(s), position_part(k), out);
    orientation_.write(orientation_part(s), orientation_part(k), out);
  }

  static bool finite(const CartesianSample& s) { return PositionSystem::finite(s) && OrientationSystem::finite(s); }

  bool goal_moves() const { return position_.goal_moves() || orientation_.goal_moves(); }

  double fastest_rate(double tau, const Modulation& m, const CartesianInput& in) const {
    return std::max(position_.fastest_rate(tau, m, in.position), orientation_.fastest_rate(tau, m, in.orientation));
  }

  // The pose distance of modulation.hpp: |dy|^2 + (rotation_weight |d theta|)^2.
  template <class State>
  double distance2(const State& s, const CartesianInput& in, const Modulation& m) const {
    return position_.distance2(position_part(s), in.position, m) +
           m.rotation_weight * m.rotation_weight * orientation_.distance2(orientation_part(s), in.orientation, m);
  }

  template <class State>
  CartesianGoal goal(const State& s) const {
    return CartesianGoal{position_.goal(position_part(s)), orientation_.goal(orientation_part(s))};
  }

 private:
  // The parts of a state or tangent: the position's first, the orientation's last.
  template <class V>
  auto position_part(V&& v) const {
    return v.head(position_.state_size());
  }
  template <class V>
  static auto orientation_part(V&& v) {
    return v.template tail<OrientationSystem::kStateSize>();
  }

  void sync_model() { model_ = CartesianModel{position_.model(), orientation_.model()}; }

  PositionSystem position_;
  OrientationSystem orientation_;
  CartesianModel model_;
};

inline CartesianTrajectory::CartesianTrajectory(Eigen::Index n, const CartesianSystem& system) {
  TimeRows::resize(n);
  PositionRows::resize(n, system.dims());
  OrientationRows::resize(n);
}

using CartesianDMP = DMP<CartesianSystem>;

}  // namespace qdmp
