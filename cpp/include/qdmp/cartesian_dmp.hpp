// A Cartesian DMP: a position DMP and an orientation DMP driven by one phase,
// so that position and orientation stay synchronised under every modulation.
#pragma once

#include <optional>

#include "qdmp/orientation_dmp.hpp"
#include "qdmp/position_dmp.hpp"

namespace qdmp {

struct CartesianInput {
  PositionInput position;
  OrientationInput orientation;
};

struct CartesianSample {
  double t = 0.0;
  double x = 1.0;
  double tau = 1.0;
  Eigen::VectorXd y, yd, ydd;
  Quat q = quat::identity();
  Vec3 omega = Vec3::Zero(), domega = Vec3::Zero();
};

struct CartesianStart {
  PositionStart position;        // its tau is ignored: the run's tau is `tau`
  OrientationStart orientation;  // likewise
  std::optional<double> tau;
};

struct CartesianTrajectory {
  Eigen::VectorXd t;
  RowMatrix y, yd, ydd;
  QuatStack q;
  Vec3Stack omega, domega;
};

class CartesianDMP {
 public:
  explicit CartesianDMP(Formulation formulation = Formulation::Error, int n_kernels = 60,
                        const Gains& gains = Gains{}, LinearGate gate = LinearGate::None)
      : position_(n_kernels, gains, gate), orientation_(formulation, n_kernels, gains, gate) {}

  // One demo: t (N), positions y (N, D), quaternions q (N, 4).
  void fit(const Eigen::VectorXd& t, const RowMatrix& y, const QuatStack& q,
           const FitOptions& options = FitOptions{}) {
    position_.fit(t, y, nullptr, nullptr, options);
    orientation_.fit(t, q, nullptr, nullptr, options);
    reset();
  }

  void set_models(const PositionModel& p, const OrientationModel& o) {
    require(p.tau == o.tau, "tau", "position and orientation models must share one tau");
    require(p.gains.alpha_x == o.gains.alpha_x, "alpha_x", "position and orientation models must share one phase");
    position_.set_model(p);
    orientation_.set_model(o);
    reset();
  }
  const PositionModel& position_model() const { return position_.model(); }
  const OrientationModel& orientation_model() const { return orientation_.model(); }

  void set_modulation(const Modulation& m) { m.validate(); modulation_ = m; }
  const Modulation& modulation() const { return modulation_; }

  void reset(const CartesianStart& start = CartesianStart{}) {
    position_.require_trained();
    orientation_.require_trained();
    tau_ = position_.model().tau;
    if (start.tau) { require_positive(*start.tau, "tau"); tau_ = *start.tau; }
    position_.start(start.position, tau_);
    orientation_.start(start.orientation, tau_);
    x_ = 1.0;
    sample_.t = 0.0;
    evaluate(CartesianInput{});
  }

  void set_goal(const Eigen::VectorXd& position_goal, const Quat& orientation_goal, double filter_gain = 0.0,
                bool align = true) {
    position_.check_vector(position_goal, "position_goal");
    Quat g = quat::checked_unit(orientation_goal, "orientation_goal");
    if (align) g = quat::same_hemisphere(g, orientation_.model().goal);
    position_.set_goal(position_goal, filter_gain);
    orientation_.set_goal(g, filter_gain);
    if (filter_gain == 0.0) evaluate(CartesianInput{});
  }

  const CartesianSample& step(double dt, const CartesianInput& in = CartesianInput{}) {
    require_positive(dt, "dt");
    if (in.position.y_robot) position_.check_vector(*in.position.y_robot, "y_robot");
    if (in.position.z_c) position_.check_vector(*in.position.z_c, "z_c");
    if (in.position.y_c) position_.check_vector(*in.position.y_c, "y_c");
    advance_in_substeps(
        dt, std::max(position_.fastest_rate(timing_.tau), orientation_.fastest_rate(timing_.tau)), stepper_, x_,
        timing_,
        [&](double h) {
          position_.integrate(h, timing_.tau);
          orientation_.integrate(h, timing_.tau);
        },
        [&] { evaluate(in); });
    sample_.t += dt;
    evaluate(in);
    return sample_;
  }

  const CartesianSample& sample() const { return sample_; }

  CartesianTrajectory rollout(double dt, std::optional<double> duration = std::nullopt,
                              const CartesianStart& start = CartesianStart{}) {
    reset(start);
    const Eigen::Index n = rollout_samples(dt, duration ? *duration : tau_);
    const Eigen::Index d = position_.dims();
    CartesianTrajectory out{Eigen::VectorXd(n), RowMatrix(n, d), RowMatrix(n, d), RowMatrix(n, d),
                            QuatStack(n, 4),    Vec3Stack(n, 3), Vec3Stack(n, 3)};
    for (Eigen::Index k = 0; k < n; ++k) {
      if (k > 0) step(dt);
      out.t[k] = sample_.t;
      out.y.row(k) = sample_.y.transpose();
      out.yd.row(k) = sample_.yd.transpose();
      out.ydd.row(k) = sample_.ydd.transpose();
      out.q.row(k) = sample_.q.transpose();
      out.omega.row(k) = sample_.omega.transpose();
      out.domega.row(k) = sample_.domega.transpose();
    }
    return out;
  }

  double tau() const { return tau_; }

 private:
  void evaluate(const CartesianInput& in) {
    const double d2 = position_.distance2(in.position) + orientation_.distance2(in.orientation);
    timing_ = modulated_timing(modulation_, position_.model().gains.alpha_x, tau_, d2);
    position_.evaluate(x_, timing_.tau, modulation_, in.position);
    orientation_.evaluate(x_, timing_.tau, modulation_, in.orientation);
    sample_.x = x_;
    sample_.tau = timing_.tau;
    sample_.y = position_.y();
    sample_.yd = position_.yd();
    sample_.ydd = position_.ydd();
    sample_.q = orientation_.q();
    sample_.omega = orientation_.omega();
    sample_.domega = orientation_.domega();
  }

  PositionSystem position_;
  OrientationSystem orientation_;
  Modulation modulation_;
  Timing timing_;
  PhaseStepper stepper_;
  CartesianSample sample_;
  double tau_ = 1.0;
  double x_ = 1.0;
};

}  // namespace qdmp
