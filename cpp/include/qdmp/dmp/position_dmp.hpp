// The position transformation system (1), trained with (5), in any number of
// dimensions on one phase; PositionDMP is it under the runner of dmp.hpp.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "qdmp/dmp/basis.hpp"
#include "qdmp/dmp/demo_samples.hpp"
#include "qdmp/dmp/dmp.hpp"
#include "qdmp/dmp/forcing_table.hpp"
#include "qdmp/dmp/learning.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/dmp/modulation.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/dmp/shaping.hpp"
#include "qdmp/dmp/via_points.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// One demonstration: t (N), y (N, D); yd, ydd (N, D), estimated from y when absent.
struct PositionDemo {
  Eigen::VectorXd t;
  RowMatrix y;
  std::optional<RowMatrix> yd, ydd;
};

// Everything a trained position DMP is: what save/load stores.
struct PositionModel {
  Gains gains;
  LinearGate gate = LinearGate::None;
  int n_kernels = kDefaultKernels;
  Eigen::MatrixXd weights;  // n_kernels x D, empty until trained
  double tau = 1.0;         // the demo's duration
  Eigen::VectorXd y0, goal;
  Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled;
  Eigen::VectorXd yd0;  // the demo's velocity at its first sample (empty: at rest)

  Eigen::Index dims() const { return y0.size(); }
  bool trained() const { return dims() > 0 && weights.rows() == n_kernels && weights.cols() == dims(); }
};

// Optional per-step inputs (each of size D); null pointers are absent terms.
// Without y_robot the robot is taken to be on the DMP.
struct PositionInput {
  const Eigen::VectorXd* y_robot = nullptr;
  const Eigen::VectorXd* z_c = nullptr;  // added to tau dz/dt, (28)
  const Eigen::VectorXd* y_c = nullptr;  // added to tau dy/dt, (28)

  bool empty() const { return !y_robot && !z_c && !y_c; }
};

// Where a run starts and goes; unset fields take the trained values (yd0:
// rest). demo_velocity: start with the demo's own initial velocity
// (model.yd0), scaled by S_g per component and by tau_trained / tau.
struct PositionStart {
  std::optional<Eigen::VectorXd> y0;
  std::optional<Eigen::VectorXd> goal;
  std::optional<Eigen::VectorXd> yd0;
  std::optional<double> tau;
  bool demo_velocity = false;
};

// The position part of a sample: y, dy/dt, d2y/dt2 (D each).
struct PositionState {
  Eigen::VectorXd y, yd, ydd;
};

struct PositionSample : SampleTime, PositionState {};

// The checks and the robot-to-DMP distance of a position input, for every
// position system (this one and the rhythmic one).
inline void check_position_vector(const Eigen::VectorXd& v, Eigen::Index dims, const char* argument) {
  if (!(v.size() == dims)) fail(argument, "must have " + std::to_string(dims) + " entries, got " + std::to_string(v.size()));
  require_all_bounded(v, argument);
}

inline void check_position_input(const PositionInput& in, Eigen::Index dims) {
  if (in.y_robot) check_position_vector(*in.y_robot, dims, "y_robot");
  if (in.z_c) check_position_vector(*in.z_c, dims, "z_c");
  if (in.y_c) check_position_vector(*in.y_c, dims, "y_c");
}

// The coupling terms of (28), where given, added to the derivative `out` =
// [dy/dt, dz/dt, ...] of a position system at y = s.head(d) (the discrete and
// the rhythmic one), rate = the inverse of its tau: z_c to tau dz/dt, y_c
// and the spatial term gain (y_robot - y) to tau dy/dt. Returns the spatial
// term's gain, 0 without it.
template <class State, class Out>
EIGEN_ALWAYS_INLINE double add_position_coupling(const State& s, const PositionInput& in, const Modulation& m,
                                                 double rate, Eigen::Index d, Out& out) {
  if (in.z_c)
    for (Eigen::Index k = 0; k < d; ++k) out[d + k] += (*in.z_c)[k] * rate;
  if (in.y_c)
    for (Eigen::Index k = 0; k < d; ++k) out[k] += (*in.y_c)[k] * rate;
  if (m.coupling != Coupling::Spatial || !in.y_robot) return 0.0;
  for (Eigen::Index k = 0; k < d; ++k) out[k] += m.coupling_gain * ((*in.y_robot)[k] - s[k]) * rate;
  return m.coupling_gain;
}

// The robot-to-DMP distance of (26), (27) and the change of tau under (27),
// for a position system (the discrete and the rhythmic one, System) whose
// state starts with y.
template <class System>
struct PositionDistance {
  // |y_robot - y|^2 at s; 0 without a robot position.
  template <class State>
  double distance2(const State& s, const PositionInput& in, const Modulation&) const {
    return in.y_robot ? (*in.y_robot - s.head(static_cast<const System&>(*this).dims())).squaredNorm() : 0.0;
  }
  // Its rate at a sample, the robot held.
  double distance2_rate(const PositionInput& in, const Modulation&, const PositionState& sample) const {
    return in.y_robot ? -2.0 * (*in.y_robot - sample.y).dot(sample.yd) : 0.0;
  }
  // yd = (z + c) / tau, so ydd loses rate yd (rate = tau' / tau).
  static void add_tau_change(double rate, PositionState& sample) { sample.ydd -= rate * sample.yd; }
};

// The tau at which a position system's output keeps the limits, from its
// derivative k = [dy/dt, ...] at tau (shaping.hpp): the velocity scales
// with tau / tau'.
template <class Tangent>
double position_limited_tau(const Tangent& k, Eigen::Index dims, double tau, const MotionLimits& limits) {
  return tau_for_velocity(k.head(dims).norm(), tau, limits.max_velocity);
}

// The position part of a trajectory: one sample a row.
struct PositionRows {
  RowMatrix y, yd, ydd;

  void resize(Eigen::Index n, Eigen::Index dims) {
    for (RowMatrix* m : {&y, &yd, &ydd}) m->resize(n, dims);
  }
  void store(Eigen::Index k, const PositionState& s) {
    y.row(k) = s.y.transpose();
    yd.row(k) = s.yd.transpose();
    ydd.row(k) = s.ydd.transpose();
  }
};

struct PositionTrajectory : TimeRows, PositionRows {
  PositionTrajectory() = default;
  template <class System>  // a position system: PositionSystem, RhythmicPositionSystem
  PositionTrajectory(Eigen::Index n, const System& system) {
    TimeRows::resize(n);
    PositionRows::resize(n, system.dims());
  }
  void store(Eigen::Index k, const PositionSample& s) {
    TimeRows::store(k, s);
    PositionRows::store(k, s);
  }
};

class PositionSystem
    : public SystemTypes<PositionModel, PositionStart, Eigen::VectorXd, PositionInput, PositionSample,
                         PositionTrajectory>,
      public SampleFit<PositionSystem, PositionDemo, RowMatrix, RowMatrix>,
      public PositionDistance<PositionSystem> {
 public:
  // The integrated state: [y, z = tau dy/dt, g], D each; the goal g moves
  // under the goal filter.
  static constexpr int kStateSize = Eigen::Dynamic;
  Eigen::Index state_size() const { return 3 * dims(); }

  explicit PositionSystem(int n_kernels = kDefaultKernels, const Gains& gains = Gains{}, LinearGate gate = LinearGate::None) {
    gains.validate();
    basis_ = GaussianBasis(n_kernels, gains.alpha_x);
    model_.gains = gains;
    model_.gate = gate;
    model_.n_kernels = n_kernels;
  }

  // fit() (SampleFit, learning.hpp) learns the forcing term (5) from one
  // demo or several. Each demo: t (N), y (N, D); yd, ydd (N, D), estimated
  // with `gradient` (demo_samples.hpp) when absent. With several demos
  // (different starts, goals, durations) one forcing term is fitted to all,
  // each in its own normalised space (learning.hpp); the model's start, goal,
  // duration and initial velocity are the first demo's. Its two halves: the
  // demos checked and their forcing targets; then the model from the weights
  // learnt from them.
  struct Plan {
    std::vector<ForcingTargets> targets;
    Eigen::VectorXd yd0;  // the first demo's first velocity
  };
  Plan plan_fit(const std::vector<PositionDemo>& demos, const FitOptions& options) const {
    options.validate();
    check_demo_count(demos);
    Plan plan;
    plan.targets.resize(demos.size());
    for (size_t i = 0; i < demos.size(); ++i)
      plan.targets[i] =
          for_demo(i, demos.size(), [&] { return forcing_targets(demos[i], options, i == 0 ? &plan.yd0 : nullptr); });
    const Eigen::Index dims = plan.targets.front().displacement.size();
    for (size_t i = 1; i < demos.size(); ++i)
      if (plan.targets[i].displacement.size() != dims)
        fail("demos", "must all have the same number of columns: demos[0].y has " + std::to_string(dims) +
                          ", demos[" + std::to_string(i) + "].y has " +
                          std::to_string(plan.targets[i].displacement.size()));
    return plan;
  }
  void finish_fit(const std::vector<PositionDemo>& demos, const Plan& plan, Eigen::MatrixXd weights,
                  const Eigen::Matrix<bool, Eigen::Dynamic, 1>& scaled, const FitOptions&) {
    PositionModel m = model_;
    m.weights = std::move(weights);
    m.scaled = scaled;
    require_all_finite(m.weights, "y");
    const PositionDemo& first = demos.front();
    const Eigen::Index n = first.t.size();
    m.tau = first.t[n - 1] - first.t[0];
    m.y0 = first.y.row(0).transpose();
    m.goal = first.y.row(n - 1).transpose();
    m.yd0 = plan.yd0;
    commit(m);
  }

  void set_model(const PositionModel& m) {
    GaussianBasis basis(m.n_kernels, m.gains.alpha_x);
    if (!(m.y0.size() >= 1 && m.y0.size() <= kMaxDimensions))
      fail("y0", "must have 1.." + std::to_string(kMaxDimensions) + " entries");
    check_trained_part(m.gains, m.n_kernels, m.weights, m.y0.size(), m.tau);
    require(m.goal.size() == m.y0.size(), "goal", "must have as many entries as y0");
    require(m.scaled.size() == m.y0.size(), "scaled", "must have as many entries as y0");
    require_all_bounded(m.y0, "y0");
    require_all_bounded(m.goal, "goal");
    require(m.yd0.size() == 0 || m.yd0.size() == m.y0.size(), "yd0", "must have as many entries as y0");
    require_all_bounded(m.yd0, "yd0");
    basis_ = basis;
    commit(m);
  }

  const PositionModel& model() const { return model_; }
  const GaussianBasis& basis() const { return basis_; }

  void set_step_path(StepPath path) {
    forcing_.use_table(path == StepPath::Fast);
    memo_.resize(dims());
  }
  Eigen::Index dims() const { return model_.dims(); }
  double trained_tau() const { return model_.tau; }
  double alpha_x() const { return model_.gains.alpha_x; }

  void require_trained() const { require(model_.trained(), "dmp", "is not trained: call fit() first"); }

  void check_vector(const Eigen::VectorXd& v, const char* argument) const { check_position_vector(v, dims(), argument); }

  // S_g for a run from the trained start to `goal`: per component
  // (g'_k - y0_k) / (g_k - y0_k), and unscaled_factor for a component the
  // degenerate-scaling policy leaves unscaled (options.hpp).
  Eigen::VectorXd goal_scale(const Eigen::VectorXd& goal) const {
    require_trained();
    check_vector(goal, "goal");
    const Eigen::VectorXd trained_displacement = model_.goal - model_.y0;
    const Eigen::VectorXd displacement = goal - model_.y0;
    Eigen::VectorXd trained(dims()), scaled(dims());
    scaling_factors(trained_displacement, trained_displacement, model_.scaled, trained);
    scaling_factors(displacement, trained_displacement, model_.scaled, scaled);
    return scaled.cwiseQuotient(trained);
  }

  void check(const PositionInput& in) const { check_position_input(in, dims()); }
  void prepare(const PositionInput&) {}

  void check_start(const PositionStart& start) const {
    require_trained();
    if (start.y0) check_vector(*start.y0, "y0");
    if (start.goal) check_vector(*start.goal, "goal");
    if (start.yd0) check_vector(*start.yd0, "yd0");
    require(!(start.yd0 && start.demo_velocity), "yd0", "cannot be given with demo_velocity");
    if (!obstacles_.empty()) {
      obstacles_.check_start(start.y0 ? *start.y0 : model_.y0);
      obstacles_.check_goal(start.goal ? *start.goal : model_.goal);
    }
  }

  template <class State>
  void start(const PositionStart& start, double tau, State&& s) {
    check_start(start);
    y0_ = start.y0 ? *start.y0 : model_.y0;
    goal_target_ = start.goal ? *start.goal : model_.goal;
    if (!obstacles_.empty()) obstacles_.aim(goal_target_);  // obstacles are 3-D: a planar goal is no Vec3
    filter_gain_ = 0.0;
    memo_.rewind();
    hold_goal_scale();
    Eigen::VectorXd yd = Eigen::VectorXd::Zero(dims());
    if (start.yd0) {
      yd = *start.yd0;
    } else if (start.demo_velocity && model_.yd0.size() == dims()) {
      // S_g per component, and tau_trained / tau in time.
      for (Eigen::Index k = 0; k < dims(); ++k) {
        const double trained = model_.scaled[k] ? model_.goal[k] - model_.y0[k] : 1.0;
        yd[k] = model_.yd0[k] * (goal_scale_[k] / trained) * (model_.tau / tau);
      }
    }
    const Eigen::Index d = dims();
    s.head(d) = y0_;
    s.segment(d, d) = tau * yd;
    s.tail(d) = goal_target_;
    via_.apply(via_change(via_.points(), via_.index(), tau, 1.0, s), basis_, model_.weights, forcing_);
    memo_.rewind();
  }

  // Via-points (via_points.hpp), of any dimension: the current run passes
  // them from its current state (phase x), and every later run from its
  // start; an empty list restores the trained forcing term. A point's time
  // is that of the run not slowed (its phase exp(-alpha_x t / tau)).
  template <class State>
  void set_via_points(const std::vector<ViaPoint>& points, double tau, double x, const State& s) {
    const std::vector<size_t> index = whole_list(points.size());
    check_via_points(points, index);
    keep_via_points(points, index, via_change(points, index, tau, x, s));
  }
  const std::vector<ViaPoint>& via_points() const { return via_.points(); }

  // The parts of set_via_points, for a product that plans both of its parts
  // before either keeps its plan. index[i]: point i's index in the user's list.
  void check_via_points(const std::vector<ViaPoint>& points, const std::vector<size_t>& index) const {
    require_trained();
    for (size_t i = 0; i < points.size(); ++i) {
      const std::string name = "via_points[" + std::to_string(index[i]) + "]";
      if (!points[i].y) fail((name + ".y").c_str(), "is needed: a position DMP passes positions");
      if (points[i].q) fail((name + ".q").c_str(), "must be absent: a position DMP has no orientation");
      check_vector(*points[i].y, (name + ".y").c_str());
    }
  }
  // The change of the trained weights that passes the points from state s
  // at phase x, the goal held (via_points.hpp); empty when none is ahead.
  template <class State>
  Eigen::MatrixXd via_change(const std::vector<ViaPoint>& points, const std::vector<size_t>& index, double tau,
                             double x, const State& s) const {
    if (points.empty()) return {};
    require(!goal_moves(), "via_points",
            "cannot be planned while the goal filter moves the goal: set them once it has arrived");
    const Eigen::Index d = dims();
    const Eigen::VectorXd goal = s.tail(d);  // the goal target: it does not move (above)
    return plan_via_points(points, index, tau, x, basis_, model_.gains, model_.gate, model_.weights, goal_scale_,
                           s.head(d) - goal, s.segment(d, d), "y",
                           [&](size_t i, const Eigen::VectorXd&) { return Eigen::VectorXd(*points[i].y - goal); });
  }
  void keep_via_points(const std::vector<ViaPoint>& points, const std::vector<size_t>& index,
                       const Eigen::MatrixXd& change) {
    via_.keep(points, index);
    via_.apply(change, basis_, model_.weights, forcing_);
    memo_.rewind();
  }

  template <class State>
  void set_goal(const Eigen::VectorXd& goal, double filter_gain, State&& s) {
    check_vector(goal, "goal");
    if (!obstacles_.empty()) obstacles_.check_goal(goal);
    goal_target_ = goal;
    if (!obstacles_.empty()) obstacles_.aim(goal_target_);
    filter_gain_ = filter_gain;
    if (filter_gain == 0.0) {
      s.tail(dims()) = goal;
      hold_goal_scale();
    }
  }

  // ds/dt at s, phase x, this stage's tau: (1) with the coupling terms of
  // (28) and S_g = g - y0 of the stage's goal; the goal filter's
  // dg/dt = alpha_g (g_new - g). Coefficient-wise: allocates nothing.
  template <class State, class Out>
  EIGEN_ALWAYS_INLINE void derivative(const State& s, double x, const Timing& timing, const Modulation& m, const PositionInput& in, Out&& out) {
    const double tau = timing.tau;
    const Eigen::Index d = dims();
    const Gains& g = model_.gains;
    const double gate = gate_value(model_.gate, x), inv_tau = 1.0 / tau;
    const Eigen::VectorXd& f = memo_.at(forcing_, x);
    const double pull = gate * g.alpha_z;
    const bool moving = goal_moves();
    const double unscaled = moving ? unscaled_toward(s.tail(d)) : 0.0;
    for (Eigen::Index k = 0; k < d; ++k) {
      const double y = s[k], z = s[d + k], goal = s[2 * d + k];
      const double scale_g = moving ? scale(goal, k, unscaled) : goal_scale_[k];
      out[d + k] = (pull * (g.beta_z * (goal - y) - z) + scale_g * f[k]) * inv_tau;  // (1)
      out[k] = z * inv_tau;
      out[2 * d + k] = filter_gain_ * (goal_target_[k] - goal);
    }
    coupling_gain_ = add_position_coupling(s, in, m, inv_tau, d, out);
    if (!obstacles_.empty()) {  // the obstacles' repulsion, a coupling term of tau dz/dt (shaping.hpp)
      Vec3 force = Vec3::Zero();
      obstacle_rate_ = obstacles_.add_force(s.template head<3>(), s.template segment<3>(3), force);
      out.template segment<3>(3) += force * inv_tau;
    }
    tau_ = tau;
  }

  // Semi-implicit Euler's kick (integrator.hpp): tau dy/dt = z + c, so y
  // moves with the z reached after h.
  template <class Tangent>
  void kick(Tangent&& v, double h, double tau) const {
    v.head(dims()) += (h / tau) * v.segment(dims(), dims());
  }

  // Within 1e-12 of its target the goal is set to it and the filter ends.
  template <class State>
  void project(State&& s) {
    if (goal_moves() && (s.tail(dims()) - goal_target_).squaredNorm() < 1e-24) {
      filter_gain_ = 0.0;
      s.tail(dims()) = goal_target_;
      hold_goal_scale();
    }
  }

  template <class State, class Tangent>
  void write(const State& s, const Tangent& k, PositionState& out) const {
    const Eigen::Index d = dims();
    out.y.resize(d), out.yd.resize(d), out.ydd.resize(d);  // no-ops once sized
    // Element by element: a few components, where Eigen's dynamic loops would
    // spend more on their set-up than on the copies.
    for (Eigen::Index i = 0; i < d; ++i) {
      out.y[i] = s[i];
      out.yd[i] = k[i];
      out.ydd[i] = k[d + i] / tau_;
    }
    // Under spatial coupling its term's own rate, the robot held (as over a step).
    if (coupling_gain_ != 0.0)
      for (Eigen::Index i = 0; i < d; ++i) out.ydd[i] -= (coupling_gain_ / tau_) * k[i];
  }

  // The accelerations an acceleration limit bounds (shaping.hpp), of a sample.
  static double linear_acceleration(const PositionState& s) { return s.ydd.norm(); }
  static double angular_acceleration(const PositionState&) { return 0.0; }

  // Every value finite (OrientationSystem::finite).
  static bool finite(const PositionState& s) {
    double sum = 0.0;
    for (Eigen::Index i = 0; i < s.y.size(); ++i) sum += s.y[i] + s.yd[i] + s.ydd[i];
    return std::isfinite(sum);
  }

  bool goal_moves() const { return filter_gain_ > 0.0; }

  // The fastest rate of the system (1/s), for the substep rule.
  double fastest_rate(double tau, const Modulation& m, const PositionInput& in) const {
    const double coupling = m.coupling == Coupling::Spatial && in.y_robot ? m.coupling_gain : 0.0;
    // An obstacle's rate at the last derivative, in units of the accuracy
    // rule's step ratio: a barrier needs its substeps short enough to be
    // stable and to meet it gradually (kBarrierStepRatio), not as short as
    // the DMP's own terms ask for accuracy.
    const double obstacle = obstacle_rate_ * (kMaxStepRatio / kBarrierStepRatio);
    return std::max(std::max({model_.gains.stiffest_rate(), coupling, obstacle}) / tau, filter_gain_);
  }

  // The obstacles of the run (shaping.hpp), for a 3-D position: replaced at
  // once; the current position and the goal must lie outside every one.
  template <class State>
  void set_obstacles(const std::vector<Obstacle>& obstacles, const State& s) {
    require_trained();
    if (!obstacles.empty() && dims() != 3)
      fail("obstacles", "need a 3-D position DMP, this one has " + std::to_string(dims()) + " dimensions");
    if (obstacles.empty()) {
      obstacles_ = ObstacleSet{};
      obstacle_rate_ = 0.0;
      return;
    }
    obstacles_.set(obstacles, s.template head<3>(), goal_target_, model_.gains.alpha_z * model_.gains.beta_z);
  }
  const ObstacleSet& obstacles() const { return obstacles_; }

  // The tau at which the output keeps the limits, from the derivative `k`
  // at tau (shaping.hpp): its velocity scales with tau / tau', its nominal
  // acceleration with (tau / tau')^2.
  template <class State, class Tangent>
  double limited_tau(const State&, const Tangent& k, double tau, const MotionLimits& limits) const {
    return position_limited_tau(k, dims(), tau, limits);
  }

  template <class State>
  Eigen::VectorXd goal(const State& s) const { return s.tail(dims()); }
  const Eigen::VectorXd& goal_target() const { return goal_target_; }

 private:
  // The forcing term (5) one demo asks for at each of its samples; its first
  // velocity goes to `yd0` when given.
  ForcingTargets forcing_targets(const PositionDemo& demo, const FitOptions& options, Eigen::VectorXd* yd0) const {
    const Eigen::VectorXd& t = demo.t;
    check_time(t);
    const Eigen::Index n = t.size();
    const RowMatrix& y = demo.y;
    require(y.cols() >= 1, "y", "must have at least one column");
    if (!(y.cols() <= kMaxDimensions)) fail("y", "has more than " + std::to_string(kMaxDimensions) + " columns");
    check_samples(y, n, y.cols(), "y");
    const Eigen::VectorXd s = t.array() - t[0];
    RowMatrix yd, ydd;
    if (demo.yd) { check_samples(*demo.yd, n, y.cols(), "yd"); yd = *demo.yd; } else { yd = gradient(s, y); }
    if (demo.ydd) { check_samples(*demo.ydd, n, y.cols(), "ydd"); ydd = *demo.ydd; } else { ydd = gradient(s, yd); }
    const double tau = s[n - 1];
    const Eigen::VectorXd y0 = y.row(0).transpose(), goal = y.row(n - 1).transpose();
    const Gains& g = model_.gains;
    ForcingTargets out;
    out.x.resize(n);
    out.forcing.resize(n, y.cols());
    for (Eigen::Index k = 0; k < n; ++k) {
      out.x[k] = phase_at(s[k], tau, g.alpha_x);
      const double gate = gate_value(model_.gate, out.x[k]);
      // (5): f = (tau^2 ydd - alpha_z (beta_z (g - y) - tau yd)) / (g - y0)
      out.forcing.row(k) = (tau * tau * ydd.row(k).transpose() -
                            gate * g.alpha_z * (g.beta_z * (goal - y.row(k).transpose()) - tau * yd.row(k).transpose()))
                               .transpose();
    }
    out.displacement = goal - y0;
    out.scaled = scaled_components(out.displacement, y, options);
    if (yd0) *yd0 = yd.row(0).transpose();
    return out;
  }

  void commit(const PositionModel& m) {
    model_ = m;
    via_.clear();
    if (dims() != 3) obstacles_ = ObstacleSet{};
    mixed_scaling_ = m.scaled.any() && !m.scaled.all();
    y0_.setZero(dims());
    goal_target_.setZero(dims());
    memo_.resize(dims());
    forcing_.build(basis_, model_.weights);
  }

  // S_g of component k toward the goal's component g_k: g_k - y0_k where the
  // component is scaled, `unscaled` (unscaled_factor) where not.
  double scale(double goal, Eigen::Index k, double unscaled) const { return model_.scaled[k] ? goal - y0_[k] : unscaled; }
  // scale()'s `unscaled` toward a goal, as derivative() takes it.
  template <class Goal>
  double unscaled_toward(const Goal& goal) const {
    return mixed_scaling_ ? unscaled_factor(goal - y0_, model_.goal - model_.y0, model_.scaled) : 1.0;
  }
  // S_g toward the goal target, for the steps while the goal stays there.
  void hold_goal_scale() {
    const double unscaled = unscaled_toward(goal_target_);
    goal_scale_.resize(dims());
    for (Eigen::Index k = 0; k < dims(); ++k) goal_scale_[k] = scale(goal_target_[k], k, unscaled);
  }

  PositionModel model_;
  GaussianBasis basis_;
  ForcingTable<RowMatrix> forcing_;  // model_.weights, for the step
  ForcingMemo<Eigen::VectorXd> memo_;
  // The run's constants: its start, the goal filter's target and gain.
  Eigen::VectorXd y0_, goal_target_;
  Eigen::VectorXd goal_scale_;  // S_g toward goal_target_ (hold_goal_scale), while the goal does not move
  double filter_gain_ = 0.0;
  bool mixed_scaling_ = false;  // some components scaled, some not: unscaled_factor is needed
  double tau_ = 1.0;            // of the last derivative()
  double coupling_gain_ = 0.0;  // of the last derivative(): the spatial coupling's, else 0
  ObstacleSet obstacles_;
  double obstacle_rate_ = 0.0;
  ViaPoints<RowMatrix> via_;
};

using PositionDMP = DMP<PositionSystem>;

}  // namespace qdmp
