// The Cartesian transformation system: the product of a position system and
// an orientation system driven by one phase, so that position and orientation
// stay synchronised under every modulation; CartesianDMP is it under the runner.
#pragma once

#include <optional>
#include <vector>

#include "qdmp/dmp/dmp.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/position_dmp.hpp"
#include "qdmp/dmp/system_product.hpp"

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

struct CartesianTrajectory : TimeRows, PositionRows, OrientationRows {
  CartesianTrajectory() = default;
  template <class System>  // a Cartesian system: CartesianSystem, RhythmicCartesianSystem
  CartesianTrajectory(Eigen::Index n, const System& system) {
    TimeRows::resize(n);
    PositionRows::resize(n, system.dims());
    OrientationRows::resize(n);
  }
  void store(Eigen::Index k, const CartesianSample& s) {
    TimeRows::store(k, s);
    PositionRows::store(k, s);
    OrientationRows::store(k, s);
  }
};

// The product of a position system (first) and an orientation system
// (second) on one phase (system_product.hpp), with the model, fit, start
// and goal of the pair (the pose distance is the product's).
class CartesianSystem : public SystemTypes<CartesianModel, CartesianStart, CartesianGoal, CartesianInput,
                                           CartesianSample, CartesianTrajectory>,
                        public SystemProduct<CartesianSystem, PositionSystem, OrientationSystem> {
 public:
  explicit CartesianSystem(int n_kernels = kDefaultKernels, const Gains& gains = Gains{},
                           Formulation formulation = Formulation::Error, LinearGate gate = LinearGate::None)
      : SystemProduct(PositionSystem(n_kernels, gains, gate), OrientationSystem(n_kernels, gains, formulation, gate)) {}

  static const PositionInput& first_input(const CartesianInput& in) { return in.position; }
  static const OrientationInput& second_input(const CartesianInput& in) { return in.orientation; }

  // One demo: t (N), positions y (N, D), quaternions q (N, 4).
  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const QuatStack& q,
           const FitOptions& options = FitOptions{}) {
    fit(std::vector<CartesianDemo>{CartesianDemo{t, y, q}}, options);
  }

  // One demo or several (see the position and orientation fits); both parts
  // are fitted before either is kept. The parts share the phase and the
  // basis, so their weights are learnt together (learn_forcing_pair: from one
  // demo, one set of normal equations for both).
  void fit(const std::vector<CartesianDemo>& demos, const FitOptions& options = FitOptions{}) {
    check_demo_count(demos);
    std::vector<PositionDemo> positions;
    std::vector<OrientationDemo> orientations;
    for (const CartesianDemo& d : demos) {
      positions.push_back(PositionDemo{d.t, d.y, std::nullopt, std::nullopt});
      orientations.push_back(OrientationDemo{d.t, d.q, std::nullopt, std::nullopt});
    }
    PositionSystem position = first_;
    OrientationSystem orientation = second_;
    const PositionSystem::Plan position_plan = position.plan_fit(positions, options);
    const OrientationSystem::Plan orientation_plan = orientation.plan_fit(orientations, options);
    Eigen::MatrixXd position_weights, orientation_weights;
    Eigen::Matrix<bool, Eigen::Dynamic, 1> position_scaled, orientation_scaled;
    learn_forcing_pair(position.basis(), position_plan.targets, orientation_plan.targets, options, position_weights,
                       position_scaled, orientation_weights, orientation_scaled);
    position.finish_fit(positions, position_plan, std::move(position_weights), position_scaled, options);
    orientation.finish_fit(orientations, orientation_plan, std::move(orientation_weights), orientation_scaled, options);
    first_ = std::move(position);
    second_ = std::move(orientation);
    via_points_.clear();
  }

  void set_model(const CartesianModel& m) {
    require(m.position.tau == m.orientation.tau, "tau", "position and orientation models must share one tau");
    require(m.position.gains.alpha_x == m.orientation.gains.alpha_x, "alpha_x",
            "position and orientation models must share one phase");
    require(m.position.n_kernels == m.orientation.n_kernels, "n_kernels",
            "position and orientation models must have the same number of kernels");
    set_models(m.position, m.orientation);
    via_points_.clear();
  }

  // The parts' models (a copy).
  CartesianModel model() const { return CartesianModel{first_.model(), second_.model()}; }
  const PositionSystem& position() const { return first_; }
  const OrientationSystem& orientation() const { return second_; }
  Eigen::Index dims() const { return first_.dims(); }

  template <class State>
  void start(const CartesianStart& s, double tau, State&& state) {
    require_trained();
    // Every field is checked before either part changes.
    const PositionStart position{s.y0, s.y_goal, s.yd0, std::nullopt, s.demo_velocity};
    first_.check_start(position);
    second_.start(OrientationStart{s.q0, s.q_goal, s.omega0, std::nullopt, s.align_goal, s.demo_velocity}, tau,
                  second_part(state));
    first_.start(position, tau, first_part(state));
  }

  template <class State>
  void set_goal(const CartesianGoal& goal, double filter_gain, State&& s) {
    require(goal.y.has_value() || goal.q.has_value(), "goal", "needs a position goal, an orientation goal or both");
    if (goal.y) first_.check_vector(*goal.y, "y_goal");
    if (goal.q) quat::checked_unit(*goal.q, "q_goal");
    if (goal.y) first_.set_goal(*goal.y, filter_gain, first_part(s));
    if (goal.q) second_.set_goal(*goal.q, filter_gain, second_part(s));
  }

  // The obstacles act on the position part, the cones on the orientation part (shaping.hpp).
  template <class State>
  void set_obstacles(const std::vector<Obstacle>& obstacles, const State& s) {
    first_.set_obstacles(obstacles, first_part(s));
  }
  template <class State>
  void set_cones(const std::vector<OrientationCone>& cones, const State& s) {
    second_.set_cones(cones, second_part(s));
  }

  // Via-points of position, orientation or both (via_points.hpp): each part
  // passes the points that give it a target.
  template <class State>
  void set_via_points(const std::vector<ViaPoint>& points, double tau, double x, const State& s) {
    std::vector<ViaPoint> positions, orientations;
    std::vector<size_t> position_index, orientation_index;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!points[i].y && !points[i].q)
        fail(("via_points[" + std::to_string(i) + "]").c_str(), "needs a position y, an orientation q or both");
      if (points[i].y) {
        positions.push_back(ViaPoint{points[i].time, points[i].y, std::nullopt});
        position_index.push_back(i);
      }
      if (points[i].q) {
        orientations.push_back(ViaPoint{points[i].time, std::nullopt, points[i].q});
        orientation_index.push_back(i);
      }
    }
    // Both parts are planned before either keeps its plan.
    first_.check_via_points(positions, position_index);
    const std::vector<ViaPoint> checked = second_.checked_via_points(orientations, orientation_index);
    const Eigen::MatrixXd position_change = first_.via_change(positions, position_index, tau, x, first_part(s));
    const Eigen::MatrixXd orientation_change = second_.via_change(checked, orientation_index, tau, x, second_part(s));
    first_.keep_via_points(positions, position_index, position_change);
    second_.keep_via_points(checked, orientation_index, orientation_change);
    via_points_ = points;
  }
  const std::vector<ViaPoint>& via_points() const { return via_points_; }

  template <class State>
  CartesianGoal goal(const State& s) const {
    return CartesianGoal{first_.goal(first_part(s)), second_.goal(second_part(s))};
  }
 private:
  std::vector<ViaPoint> via_points_;  // as given (each part keeps its own share)
};

using CartesianDMP = DMP<CartesianSystem>;

}  // namespace qdmp
