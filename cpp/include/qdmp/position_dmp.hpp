// The position transformation system (1), trained with (5), in any number of
// dimensions on one phase; PositionDMP is it under the runner of dmp.hpp.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "qdmp/basis.hpp"
#include "qdmp/demo_samples.hpp"
#include "qdmp/dmp.hpp"
#include "qdmp/forcing_table.hpp"
#include "qdmp/integrator.hpp"
#include "qdmp/learning.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/modulation.hpp"
#include "qdmp/options.hpp"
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
  int n_kernels = 60;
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

class PositionSystem;

struct PositionTrajectory : TimeRows, PositionRows {
  PositionTrajectory() = default;
  inline PositionTrajectory(Eigen::Index n, const PositionSystem& system);
  void store(Eigen::Index k, const PositionSample& s) {
    TimeRows::store(k, s);
    PositionRows::store(k, s);
  }
};

class PositionSystem
    : public SystemTypes<PositionModel, PositionStart, Eigen::VectorXd, PositionInput, PositionSample,
                         PositionTrajectory>,
      public GoalMotionSplit<PositionSystem, PositionInput>,
      public SampleFit<PositionSystem, PositionDemo, RowMatrix, RowMatrix> {
 public:
  using SampleFit::fit;

  explicit PositionSystem(int n_kernels = 60, const Gains& gains = Gains{}, LinearGate gate = LinearGate::None) {
    gains.validate();
    basis_ = GaussianBasis(n_kernels, gains.alpha_x);
    model_.gains = gains;
    model_.gate = gate;
    model_.n_kernels = n_kernels;
  }

  // Learns the forcing term (5) from one demo or several. Each demo: t (N),
  // y (N, D); yd, ydd (N, D), estimated with `gradient` (demo_samples.hpp)
  // when absent. With several demos (different starts, goals, durations) one
  // forcing term is fitted to all, each in its own normalised space
  // (learning.hpp); the model's start, goal, duration and initial velocity
  // are the first demo's.
  void fit(const std::vector<PositionDemo>& demos, const FitOptions& options) {
    options.validate();
    check_demo_count(demos);
    std::vector<ForcingTargets> targets(demos.size());
    Eigen::VectorXd yd0;
    for (size_t i = 0; i < demos.size(); ++i)
      targets[i] = for_demo(i, demos.size(), [&] { return forcing_targets(demos[i], options, i == 0 ? &yd0 : nullptr); });
    const Eigen::Index dims = targets.front().displacement.size();
    for (size_t i = 1; i < demos.size(); ++i)
      if (targets[i].displacement.size() != dims)
        fail("demos", "must all have the same number of columns: demos[0].y has " + std::to_string(dims) +
                          ", demos[" + std::to_string(i) + "].y has " +
                          std::to_string(targets[i].displacement.size()));
    PositionModel m = model_;
    m.weights = learn_forcing(basis_, targets, options, m.scaled);
    require_all_finite(m.weights, "y");
    const PositionDemo& first = demos.front();
    const Eigen::Index n = first.t.size();
    m.tau = first.t[n - 1] - first.t[0];
    m.y0 = first.y.row(0).transpose();
    m.goal = first.y.row(n - 1).transpose();
    m.yd0 = yd0;
    commit(m);
  }

  void set_model(const PositionModel& m) {
    GaussianBasis basis(m.n_kernels, m.gains.alpha_x);
    if (!(m.y0.size() >= 1 && m.y0.size() <= kMaxDimensions))
      fail("y0", "must have 1.." + std::to_string(kMaxDimensions) + " entries");
    check_trained_part(m.gains, m.n_kernels, m.weights, m.y0.size(), m.tau);
    require(m.goal.size() == m.y0.size(), "goal", "must have as many entries as y0");
    require(m.scaled.size() == m.y0.size(), "scaled", "must have as many entries as y0");
    require_all_finite(m.y0, "y0");
    require_all_finite(m.goal, "goal");
    require(m.yd0.size() == 0 || m.yd0.size() == m.y0.size(), "yd0", "must have as many entries as y0");
    require_all_finite(m.yd0, "yd0");
    basis_ = basis;
    commit(m);
  }

  const PositionModel& model() const { return model_; }
  const GaussianBasis& basis() const { return basis_; }
  Eigen::Index dims() const { return model_.dims(); }
  double trained_tau() const { return model_.tau; }
  double alpha_x() const { return model_.gains.alpha_x; }

  void require_trained() const { require(model_.trained(), "dmp", "is not trained: call fit() first"); }

  void check_vector(const Eigen::VectorXd& v, const char* argument) const {
    if (!(v.size() == dims()))
      fail(argument, "must have " + std::to_string(dims()) + " entries, got " + std::to_string(v.size()));
    require_all_finite(v, argument);
  }

  void check(const PositionInput& in) const {
    if (in.y_robot) check_vector(*in.y_robot, "y_robot");
    if (in.z_c) check_vector(*in.z_c, "z_c");
    if (in.y_c) check_vector(*in.y_c, "y_c");
  }

  void check_start(const PositionStart& start) const {
    require_trained();
    if (start.y0) check_vector(*start.y0, "y0");
    if (start.goal) check_vector(*start.goal, "goal");
    if (start.yd0) check_vector(*start.yd0, "yd0");
    require(!(start.yd0 && start.demo_velocity), "yd0", "cannot be given with demo_velocity");
  }

  void start(const PositionStart& start, double tau) {
    check_start(start);
    y_ = start.y0 ? *start.y0 : model_.y0;
    y0_ = y_;
    goal_ = start.goal ? *start.goal : model_.goal;
    goal_target_ = goal_;
    filter_gain_ = 0.0;
    memo_.rewind();
    update_scale();
    if (start.yd0) {
      yd_ = *start.yd0;
    } else if (start.demo_velocity && model_.yd0.size() == dims()) {
      // S_g per component (1 where unscaled), and tau_trained / tau in time.
      for (Eigen::Index k = 0; k < dims(); ++k) {
        const double trained = model_.scaled[k] ? model_.goal[k] - model_.y0[k] : 1.0;
        yd_[k] = model_.yd0[k] * (scale_[k] / trained) * (model_.tau / tau);
      }
    } else {
      yd_.setZero();
    }
    z_ = tau * yd_;
    ydd_.setZero();
    rate_.setZero();
    coupling_y_.setZero();
  }

  void set_goal(const Eigen::VectorXd& goal, double filter_gain) {
    check_vector(goal, "goal");
    goal_target_ = goal;
    filter_gain_ = filter_gain;
    if (filter_gain == 0.0) {
      goal_ = goal;
      update_scale();
    }
  }

  // Semi-implicit Euler (velocity first) with the rate of the last evaluate().
  void integrate(double dt, double tau) {
    z_ += dt * rate_;
    y_ += (dt / tau) * (z_ + coupling_y_);
  }

  // One Runge-Kutta step (order 4) of (1), (28) over dt, inputs held over the
  // step, the phase exact at every stage (x_start to x_end), the forcing term
  // at the stage phases (ForcingMemo::at_stages), the goal
  // held; integrate_rk4 (GoalMotionSplit) composes it with the goal's motion
  // while the goal filter moves the goal.
  void integrate_rk4_held(double dt, double tau, double x_start, double x_end, const Modulation& m,
                          const PositionInput& in) {
    const StagePhases phases(x_start, x_end);
    memo_.at_stages(forcing_, phases.x, stage_f_);
    for (Eigen::VectorXd& f : stage_f_) make_push(f, in);
    const double inv_tau = 1.0 / tau;
    if (model_.gate == LinearGate::None) {
      linear_rk4_held(dt, inv_tau, m, in);
      return;
    }
    double gate[3];
    for (int i = 0; i < 3; ++i) gate[i] = gate_value(model_.gate, phases.x[i]);
    runge_kutta4(y_, z_, dt, stages_,
                 [&](const Eigen::VectorXd& y, const Eigen::VectorXd& z, int k, Eigen::VectorXd& dy,
                     Eigen::VectorXd& dz) QDMP_INLINE_STAGE {
                   derivative(y, z, gate[kStageTime[k]], stage_f_[kStageTime[k]], inv_tau, m, in, dy, dz);
                 });
  }

  // (1), (28) are linear in (y, z) with the gains held: the same Runge-Kutta
  // step as derivative()'s four stages, in closed form. stage_f_ holds the
  // pushes at the stage times; they become the inputs of z's equation, and
  // the goal's alpha_z beta_z g / tau is added to them in place.
  void linear_rk4_held(double dt, double inv_tau, const Modulation& m, const PositionInput& in) {
    const Gains& g = model_.gains;
    const bool spatial = m.coupling == Coupling::Spatial && in.y_robot;
    const double coupling_gain = spatial ? m.coupling_gain : 0.0;
    linear_step_.prepare(transformation_matrix(g.alpha_z, g.beta_z, inv_tau, coupling_gain), dt);
    for (Eigen::VectorXd& f : stage_f_) f = (f + (g.alpha_z * g.beta_z) * goal_) * inv_tau;
    Eigen::VectorXd& held = stages_.p;  // scratch: the input of y's equation
    if (in.y_c)
      held = *in.y_c * inv_tau;
    else
      held.setZero();
    if (spatial) held += (coupling_gain * inv_tau) * *in.y_robot;
    linear_step_.step(y_, z_, held, stage_f_[0], stage_f_[1], stage_f_[2]);
  }

  // integrate_rk4 stage by stage, for a step whose stages take their phase
  // and tau from the distance at each stage's state (OrientationSystem's
  // begin_stages).
  void begin_stages(const Modulation&, const PositionInput&) {}
  void form_stage(int k, double h) { stages_.form(k, y_, z_, h); }
  double stage_distance2(int k, const PositionInput& in, const Modulation&) const {
    return in.y_robot ? (*in.y_robot - (k == 0 ? y_ : stages_.p)).squaredNorm() : 0.0;
  }
  void take_stage(int k, double x, double tau, const Modulation& m, const PositionInput& in) {
    stage_f_[0] = memo_.at(forcing_, x);  // scratch: this stage's push
    make_push(stage_f_[0], in);
    derivative(k == 0 ? y_ : stages_.p, k == 0 ? z_ : stages_.v, gate_value(model_.gate, x), stage_f_[0], 1.0 / tau,
               m, in, stages_.kp[k], stages_.kv[k]);
  }
  void end_stages(double h) { stages_.finish(y_, z_, h); }

  static bool measured(const PositionInput& in) { return in.y_robot != nullptr; }

  bool goal_moves() const { return filter_gain_ > 0.0; }

  // dg/dt = alpha_g (g_new - g), solved exactly over s, y and z held. Within
  // 1e-12 of its target the goal is set to it and the filter ends.
  void move_goal(double s, const Modulation&, const PositionInput&) {
    if (!(filter_gain_ > 0.0)) return;
    if ((goal_ - goal_target_).squaredNorm() < 1e-24) {
      filter_gain_ = 0.0;
      goal_ = goal_target_;
    } else {
      goal_ = goal_target_ + std::exp(-filter_gain_ * s) * (goal_ - goal_target_);
    }
    update_scale();
  }

  // The fastest rate of the system (1/s); the goal filter is solved exactly.
  double fastest_rate(double tau) const { return model_.gains.alpha_z / tau; }

  double distance2(const PositionInput& in, const Modulation&) const { return in.y_robot ? (*in.y_robot - y_).squaredNorm() : 0.0; }

  void evaluate(double x, double tau, const Modulation& m, const PositionInput& in) {
    const Gains& g = model_.gains;
    const double gate = gate_value(model_.gate, x);
    const Eigen::VectorXd& f = memo_.at(forcing_, x);
    rate_ = gate * g.alpha_z * (g.beta_z * (goal_ - y_) - z_) + scale_.cwiseProduct(f);  // (1)
    if (in.z_c) rate_ += *in.z_c;
    rate_ /= tau;
    if (in.y_c) coupling_y_ = *in.y_c; else coupling_y_.setZero();
    if (m.coupling == Coupling::Spatial && in.y_robot) coupling_y_ += m.coupling_gain * (*in.y_robot - y_);
    yd_ = (z_ + coupling_y_) / tau;
    ydd_ = rate_ / tau;
  }

  void write(PositionState& s) const {
    s.y = y_;
    s.yd = yd_;
    s.ydd = ydd_;
  }

  const Eigen::VectorXd& goal() const { return goal_; }
  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& yd() const { return yd_; }
  const Eigen::VectorXd& ydd() const { return ydd_; }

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
    const Eigen::Index d = dims();
    for (Eigen::VectorXd* v : {&y_, &y0_, &goal_, &goal_target_, &scale_, &z_, &rate_, &coupling_y_, &yd_, &ydd_,
                               &stage_f_[0], &stage_f_[1], &stage_f_[2]})
      v->setZero(d);
    stages_.resize(d);
    memo_.resize(d);
    forcing_.build(basis_, model_.weights);
  }
  // The forcing term f at a stage made the push of (1): spatially scaled,
  // with z_c added (in place).
  void make_push(Eigen::VectorXd& f, const PositionInput& in) const {
    f = scale_.cwiseProduct(f);
    if (in.z_c) f += *in.z_c;
  }

  // (1), (28) at a stage (y, z), pushed by `push` (make_push).
  EIGEN_ALWAYS_INLINE void derivative(const Eigen::VectorXd& y, const Eigen::VectorXd& z, double gate,
                                      const Eigen::VectorXd& push, double inv_tau, const Modulation& m,
                                      const PositionInput& in, Eigen::VectorXd& dy, Eigen::VectorXd& dz) const {
    const Gains& g = model_.gains;
    dz = (gate * g.alpha_z * (g.beta_z * (goal_ - y) - z) + push) * inv_tau;  // (1)
    dy = z;
    if (in.y_c) dy += *in.y_c;
    if (m.coupling == Coupling::Spatial && in.y_robot) dy += m.coupling_gain * (*in.y_robot - y);
    dy *= inv_tau;
  }

  void update_scale() {
    for (Eigen::Index k = 0; k < dims(); ++k) scale_[k] = model_.scaled[k] ? goal_[k] - y0_[k] : 1.0;
  }

  PositionModel model_;
  GaussianBasis basis_;
  double filter_gain_ = 0.0;
  Eigen::VectorXd y_, y0_, goal_, goal_target_, scale_, z_, rate_, coupling_y_, yd_, ydd_;
  ForcingTable<RowMatrix> forcing_;  // model_.weights, for the step
  ForcingMemo<Eigen::VectorXd> memo_;
  Eigen::VectorXd stage_f_[3];  // scaled forcing (and z_c) at the Runge-Kutta stage times
  RungeKuttaStages<Eigen::VectorXd> stages_;
  LinearRungeKutta4 linear_step_;  // the step with the gate off
};

inline PositionTrajectory::PositionTrajectory(Eigen::Index n, const PositionSystem& system) {
  TimeRows::resize(n);
  PositionRows::resize(n, system.dims());
}

using PositionDMP = DMP<PositionSystem>;

}  // namespace qdmp
