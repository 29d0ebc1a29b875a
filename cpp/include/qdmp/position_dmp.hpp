// Position DMPs (1)-(5) in any number of dimensions, one transformation system
// per dimension on one phase. PositionSystem is the transformation system
// alone; PositionDMP adds the phase and the modulation of modulation.hpp.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "qdmp/basis.hpp"
#include "qdmp/demo.hpp"
#include "qdmp/modulation.hpp"
#include "qdmp/options.hpp"
#include "qdmp/phase.hpp"

namespace qdmp {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Everything a trained position DMP is: what save/load stores.
struct PositionModel {
  Gains gains;
  LinearGate gate = LinearGate::None;
  int n_kernels = 60;
  Eigen::MatrixXd weights;  // n_kernels x D, empty until trained
  double tau = 1.0;
  Eigen::VectorXd y0, goal;
  Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled;

  Eigen::Index dims() const { return y0.size(); }
  bool trained() const { return weights.rows() == n_kernels && weights.cols() == dims() && dims() > 0; }
};

// Optional per-step inputs (each of size D). Without y_robot the robot is
// taken to be on the DMP.
struct PositionInput {
  const Eigen::VectorXd* y_robot = nullptr;
  const Eigen::VectorXd* z_c = nullptr;  // added to tau dz/dt, (28)
  const Eigen::VectorXd* y_c = nullptr;  // added to tau dy/dt, (28)
};

// Where a run starts and goes; unset fields take the trained values.
struct PositionStart {
  std::optional<Eigen::VectorXd> y0;
  std::optional<Eigen::VectorXd> goal;
  std::optional<double> tau;
  std::optional<Eigen::VectorXd> yd0;
};

class PositionSystem {
 public:
  PositionSystem(int n_kernels, const Gains& gains, LinearGate gate) {
    gains.validate();
    model_.gains = gains;
    model_.gate = gate;
    model_.n_kernels = n_kernels;
    basis_ = GaussianBasis(n_kernels, gains.alpha_x);
  }

  // Learns the forcing term (5) from a demo. t: (N), y: (N, D); yd, ydd:
  // (N, D) or null to estimate them with `gradient` (demo.hpp).
  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const RowMatrix* yd_in, const RowMatrix* ydd_in,
           const FitOptions& options) {
    options.validate();
    check_time(t);
    const Eigen::Index n = t.size();
    require(y.cols() >= 1, "y", "must have at least one column");
    check_samples(y, n, y.cols(), "y");
    const Eigen::VectorXd s = t.array() - t[0];
    RowMatrix yd, ydd;
    if (yd_in) { check_samples(*yd_in, n, y.cols(), "yd"); yd = *yd_in; } else { yd = gradient(s, y); }
    if (ydd_in) { check_samples(*ydd_in, n, y.cols(), "ydd"); ydd = *ydd_in; } else { ydd = gradient(s, yd); }

    const double tau = s[n - 1];
    const Eigen::VectorXd y0 = y.row(0).transpose(), goal = y.row(n - 1).transpose();
    const Eigen::VectorXd displacement = goal - y0;
    const auto scaled = scaled_components(displacement, y, options);
    Eigen::VectorXd scale(y.cols());
    scaling_factors(displacement, scaled, scale);
    const Gains& g = model_.gains;
    Eigen::VectorXd x(n);
    Eigen::MatrixXd target(n, y.cols());
    for (Eigen::Index k = 0; k < n; ++k) {
      x[k] = phase_at(s[k], tau, g.alpha_x);
      const double gate = gate_value(model_.gate, x[k]);
      // (5): f = (tau^2 ydd - alpha_z (beta_z (g - y) - tau yd)) / (g - y0)
      target.row(k) = ((tau * tau * ydd.row(k).transpose() -
                        gate * g.alpha_z * (g.beta_z * (goal - y.row(k).transpose()) - tau * yd.row(k).transpose()))
                           .cwiseQuotient(scale))
                          .transpose();
    }
    model_.weights = basis_.fit(x, target, options.regression, options.ridge);
    model_.tau = tau;
    model_.y0 = y0;
    model_.goal = goal;
    model_.scaled = scaled;
    allocate();
  }

  void set_model(const PositionModel& m) {
    m.gains.validate();
    require(m.n_kernels >= 1, "n_kernels", "must be >= 1");
    require(m.y0.size() >= 1, "y0", "must have at least one entry");
    require(m.goal.size() == m.y0.size(), "goal", "must have as many entries as y0");
    require(m.scaled.size() == m.y0.size(), "scaled", "must have as many entries as y0");
    require(m.weights.rows() == m.n_kernels && m.weights.cols() == m.y0.size(), "weights",
            "must have shape (n_kernels, D)");
    require_all_finite(m.weights, "weights");
    require_all_finite(m.y0, "y0");
    require_all_finite(m.goal, "goal");
    require_positive(m.tau, "tau");
    model_ = m;
    basis_ = GaussianBasis(m.n_kernels, m.gains.alpha_x);
    allocate();
  }

  const PositionModel& model() const { return model_; }
  const GaussianBasis& basis() const { return basis_; }
  Eigen::Index dims() const { return model_.dims(); }

  void require_trained() const { require(model_.trained(), "dmp", "is not trained: call fit() first"); }

  void check_vector(const Eigen::VectorXd& v, const char* argument) const {
    if (!(v.size() == dims())) fail(argument, "must have " + std::to_string(dims()) + " entries, got " + std::to_string(v.size()));
    require_all_finite(v, argument);
  }

  void start(const PositionStart& start, double tau) {
    require_trained();
    if (start.y0) check_vector(*start.y0, "y0");
    if (start.goal) check_vector(*start.goal, "goal");
    if (start.yd0) check_vector(*start.yd0, "yd0");
    reset(start.y0 ? *start.y0 : model_.y0, start.goal ? *start.goal : model_.goal,
          start.yd0 ? *start.yd0 : Eigen::VectorXd::Zero(dims()), tau);
  }

  void reset(const Eigen::VectorXd& y0, const Eigen::VectorXd& goal, const Eigen::VectorXd& yd0, double tau) {
    y_ = y0;
    y0_ = y0;
    kernel_hint_ = 0;
    goal_ = goal;
    goal_target_ = goal;
    filter_gain_ = 0.0;
    update_scale();
    z_ = tau * yd0;
    yd_ = yd0;
    ydd_.setZero();
    rate_.setZero();
    coupling_y_.setZero();
  }

  void set_goal(const Eigen::VectorXd& goal, double filter_gain) {
    check_filter_gain(filter_gain);
    goal_target_ = goal;
    filter_gain_ = filter_gain;
    if (filter_gain == 0.0) { goal_ = goal; update_scale(); }
  }

  void integrate(double dt, double tau) {
    z_ += dt * rate_;
    y_ += (dt / tau) * (z_ + coupling_y_);
    if (filter_gain_ > 0.0) {
      // dg/dt = alpha_g (g_new - g), solved exactly over the step.
      goal_ = goal_target_ + std::exp(-filter_gain_ * dt) * (goal_ - goal_target_);
      update_scale();
    }
  }

  // The fastest rate of the system (1/s); the goal filter is solved exactly.
  double fastest_rate(double tau) const { return model_.gains.alpha_z / tau; }

  double distance2(const PositionInput& in) const {
    return in.y_robot ? (*in.y_robot - y_).squaredNorm() : 0.0;
  }

  void evaluate(double x, double tau, const Modulation& m, const PositionInput& in) {
    const Gains& g = model_.gains;
    const double gate = gate_value(model_.gate, x);
    basis_.forcing(x, model_.weights, f_, &kernel_hint_);
    rate_ = gate * g.alpha_z * (g.beta_z * (goal_ - y_) - z_) + scale_.cwiseProduct(f_);  // (1)
    if (in.z_c) rate_ += *in.z_c;
    rate_ /= tau;
    if (in.y_c) coupling_y_ = *in.y_c; else coupling_y_.setZero();
    if (m.coupling == Coupling::Spatial && in.y_robot) coupling_y_ += m.coupling_gain * (*in.y_robot - y_);
    yd_ = (z_ + coupling_y_) / tau;
    ydd_ = rate_ / tau;
  }

  const Eigen::VectorXd& y() const { return y_; }
  const Eigen::VectorXd& yd() const { return yd_; }
  const Eigen::VectorXd& ydd() const { return ydd_; }
  const Eigen::VectorXd& goal() const { return goal_; }
  const Eigen::VectorXd& y0() const { return y0_; }

 private:
  void allocate() {
    const Eigen::Index d = dims();
    for (Eigen::VectorXd* v : {&y_, &y0_, &goal_, &goal_target_, &scale_, &z_, &rate_, &coupling_y_, &yd_, &ydd_, &f_})
      v->setZero(d);
  }
  void update_scale() {
    for (Eigen::Index k = 0; k < dims(); ++k) scale_[k] = model_.scaled[k] ? goal_[k] - y0_[k] : 1.0;
  }

  PositionModel model_;
  GaussianBasis basis_;
  double filter_gain_ = 0.0;
  int kernel_hint_ = 0;
  Eigen::VectorXd y_, y0_, goal_, goal_target_, scale_, z_, rate_, coupling_y_, yd_, ydd_, f_;
};

struct PositionSample {
  double t = 0.0;
  double x = 1.0;
  double tau = 1.0;
  Eigen::VectorXd y, yd, ydd;
};

struct PositionGoalSwitch {
  double time = 0.0;
  Eigen::VectorXd goal;
  double filter_gain = 0.0;
};

struct PositionTrajectory {
  Eigen::VectorXd t;
  RowMatrix y, yd, ydd;
};

class PositionDMP {
 public:
  explicit PositionDMP(int n_kernels = 60, const Gains& gains = Gains{}, LinearGate gate = LinearGate::None)
      : system_(n_kernels, gains, gate) {}

  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const FitOptions& options = FitOptions{}) {
    system_.fit(t, y, nullptr, nullptr, options);
    reset();
  }
  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const RowMatrix& yd, const RowMatrix& ydd,
           const FitOptions& options = FitOptions{}) {
    system_.fit(t, y, &yd, &ydd, options);
    reset();
  }
  void set_model(const PositionModel& m) { system_.set_model(m); reset(); }
  const PositionModel& model() const { return system_.model(); }
  const GaussianBasis& basis() const { return system_.basis(); }
  Eigen::Index dims() const { return system_.dims(); }

  void set_modulation(const Modulation& m) { m.validate(); modulation_ = m; }
  const Modulation& modulation() const { return modulation_; }

  void reset(const PositionStart& start = PositionStart{}) {
    system_.require_trained();
    tau_ = system_.model().tau;
    if (start.tau) { require_positive(*start.tau, "tau"); tau_ = *start.tau; }
    system_.start(start, tau_);
    x_ = 1.0;
    sample_.t = 0.0;
    evaluate(PositionInput{});
  }

  void set_goal(const Eigen::VectorXd& goal, double filter_gain = 0.0) {
    system_.require_trained();
    system_.check_vector(goal, "goal");
    system_.set_goal(goal, filter_gain);
    if (filter_gain == 0.0) evaluate(PositionInput{});
  }

  const PositionSample& step(double dt, const PositionInput& in = PositionInput{}) {
    require_positive(dt, "dt");
    if (in.y_robot) system_.check_vector(*in.y_robot, "y_robot");
    if (in.z_c) system_.check_vector(*in.z_c, "z_c");
    if (in.y_c) system_.check_vector(*in.y_c, "y_c");
    advance_in_substeps(
        dt, system_.fastest_rate(timing_.tau), stepper_, x_, timing_,
        [&](double h) { system_.integrate(h, timing_.tau); }, [&] { evaluate(in); });
    sample_.t += dt;
    evaluate(in);
    return sample_;
  }

  const PositionSample& sample() const { return sample_; }

  void rollout_into(double dt, Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<RowMatrix> y, Eigen::Ref<RowMatrix> yd,
                    Eigen::Ref<RowMatrix> ydd, const std::optional<PositionGoalSwitch>& goal_switch = std::nullopt) {
    require_positive(dt, "dt");
    bool switched = !goal_switch.has_value();
    for (Eigen::Index k = 0; k < t.size(); ++k) {
      if (k > 0) {
        if (!switched && sample_.t + dt >= goal_switch->time - 1e-12) {
          set_goal(goal_switch->goal, goal_switch->filter_gain);
          switched = true;
        }
        step(dt);
      }
      t[k] = sample_.t;
      y.row(k) = sample_.y.transpose();
      yd.row(k) = sample_.yd.transpose();
      ydd.row(k) = sample_.ydd.transpose();
    }
  }

  PositionTrajectory rollout(double dt, std::optional<double> duration = std::nullopt,
                             const PositionStart& start = PositionStart{},
                             const std::optional<PositionGoalSwitch>& goal_switch = std::nullopt) {
    reset(start);
    const Eigen::Index n = rollout_samples(dt, duration ? *duration : tau_);
    const Eigen::Index d = dims();
    PositionTrajectory out{Eigen::VectorXd(n), RowMatrix(n, d), RowMatrix(n, d), RowMatrix(n, d)};
    rollout_into(dt, out.t, out.y, out.yd, out.ydd, goal_switch);
    return out;
  }

  double tau() const { return tau_; }
  double phase() const { return x_; }

 private:
  void evaluate(const PositionInput& in) {
    timing_ = modulated_timing(modulation_, system_.model().gains.alpha_x, tau_, system_.distance2(in));
    system_.evaluate(x_, timing_.tau, modulation_, in);
    sample_.x = x_;
    sample_.tau = timing_.tau;
    sample_.y = system_.y();
    sample_.yd = system_.yd();
    sample_.ydd = system_.ydd();
  }

  PositionSystem system_;
  Modulation modulation_;
  Timing timing_;
  PhaseStepper stepper_;
  PositionSample sample_;
  double tau_ = 1.0;
  double x_ = 1.0;
};

}  // namespace qdmp
