// Orientation DMPs on unit quaternions, in both formulations:
//  * Ude et al. (8), trained with (12), integrated with the exponential map;
//  * the quaternion-error formulation (14), trained from e_Q, de_Q, d2e_Q of
//    the demo (22) with the corrected (23), output through the corrected (15)
//    and omega through (16)/(21).
// OrientationSystem is the transformation system alone (it takes the phase
// from outside, so a CartesianDMP can share one); OrientationDMP is it under
// the runner of dmp.hpp.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "qdmp/basis.hpp"
#include "qdmp/demo_samples.hpp"
#include "qdmp/forcing_table.hpp"
#include "qdmp/dmp.hpp"
#include "qdmp/integrator.hpp"
#include "qdmp/learning.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/modulation.hpp"
#include "qdmp/options.hpp"
#include "qdmp/phase.hpp"
#include "qdmp/quaternion.hpp"
#include "qdmp/types.hpp"
#include "qdmp/ude_stability.hpp"

namespace qdmp {

enum class Formulation { Ude, Error };

inline const char* formulation_name(Formulation f) { return f == Formulation::Ude ? "ude" : "error"; }

// Within this of |e_Q| = 2 pi k (k >= 1), where (22) is singular, a fit of the
// error formulation takes the rates of e_Q from its samples (rad).
constexpr double kTurnShellBand = 0.1;
// A demo whose |e_Q| comes within this of 2 pi has made a full turn, which
// Ude's formulation cannot follow (rad).
constexpr double kFullTurnTolerance = 1e-6;
// Ude's Runge-Kutta step takes the chart of e_Q while |e_Q| stays below this
// (rad): there J_r^-1(e_Q) grows at most about 3-fold; the chart is singular
// at 2 pi.
constexpr double kUdeChartLimit = 1.5 * kPi;
// Beyond kUdeChartLimit it takes the chart of the error from -Qg instead,
// a = e_Q (1 - 2 pi / |e_Q|), while |a| stays above this (rad): there
// e_Q = a (1 - 2 pi / |a|), whose derivatives grow like 2 pi / |a| toward
// the shell |e_Q| = 2 pi.
constexpr double kUdeAntipodalMargin = 0.25;
// How far exp(-e0 / 2) * goal of a restored model may lie from its q0.
constexpr double kStartErrorTolerance = 1e-6;

// One demonstration: t (N), q (N, 4) [w, x, y, z]; base-frame omega and
// domega (N, 3), estimated from q when absent.
struct OrientationDemo {
  Eigen::VectorXd t;
  QuatStack q;
  std::optional<Vec3Stack> omega, domega;
};

// Everything a trained orientation DMP is: what save/load stores.
struct OrientationModel {
  Formulation formulation = Formulation::Error;
  Gains gains;
  LinearGate gate = LinearGate::None;
  int n_kernels = 60;
  Eigen::MatrixXd weights;  // n_kernels x 3, empty until trained
  double tau = 1.0;         // the demo's duration
  Quat q0 = quat::identity();
  Quat goal = quat::identity();
  Eigen::Matrix<bool, 3, 1> scaled = Eigen::Matrix<bool, 3, 1>::Constant(true);
  Vec3 omega0 = Vec3::Zero();  // the demo's angular velocity at its first sample (base frame)
  // The demo's e_Q at its start, unwrapped: 2 log(goal conj(q0)) plus its
  // whole turns (|e0| may pass 2 pi in the error formulation).
  Vec3 e0 = Vec3::Zero();

  bool trained() const { return weights.rows() == n_kernels && weights.cols() == 3; }
};

// Optional per-step inputs. Null pointers are absent terms: without q_robot
// the robot is taken to be on the DMP (no stopping, no spatial coupling).
struct OrientationInput {
  const Quat* q_robot = nullptr;  // measured robot orientation
  const Vec3* z_c = nullptr;      // added to tau dz/dt (tau d eta/dt for Ude), (28)
  const Vec3* e_c = nullptr;      // added to tau de_Q/dt (to eta for Ude), (28)
};

// Where a run starts and goes; unset fields take the trained values.
// align_goal: move a given goal (here and in set_goal during the run) to the
// trained goal's hemisphere. demo_velocity: start with the demo's own initial
// angular velocity (model.omega0), scaled like the motion: by S_g per error
// component for a new goal and by tau_trained / tau in time (instead of at
// rest; not together with omega0).
struct OrientationStart {
  std::optional<Quat> q0;
  std::optional<Quat> goal;
  std::optional<Vec3> omega0;
  std::optional<double> tau;
  bool align_goal = true;
  bool demo_velocity = false;
};

// The orientation part of a sample: Q [w, x, y, z], base-frame omega and domega.
struct OrientationState {
  Quat q = quat::identity();
  Vec3 omega = Vec3::Zero();
  Vec3 domega = Vec3::Zero();
};

struct OrientationSample : SampleTime, OrientationState {};

// The orientation part of a trajectory: one sample a row.
struct OrientationRows {
  QuatStack q;
  Vec3Stack omega, domega;

  void resize(Eigen::Index n) {
    q.resize(n, 4);
    omega.resize(n, 3);
    domega.resize(n, 3);
  }
  void store(Eigen::Index k, const OrientationState& s) {
    q.row(k) = s.q.transpose();
    omega.row(k) = s.omega.transpose();
    domega.row(k) = s.domega.transpose();
  }
};

struct OrientationTrajectory : TimeRows, OrientationRows {
  OrientationTrajectory() = default;
  template <class System>
  OrientationTrajectory(Eigen::Index n, const System&) {
    TimeRows::resize(n);
    OrientationRows::resize(n);
  }
  void store(Eigen::Index k, const OrientationSample& s) {
    TimeRows::store(k, s);
    OrientationRows::store(k, s);
  }
};

class OrientationSystem
    : public SystemTypes<OrientationModel, OrientationStart, Quat, OrientationInput, OrientationSample,
                         OrientationTrajectory>,
      public GoalMotionSplit<OrientationSystem, OrientationInput>,
      public SampleFit<OrientationSystem, OrientationDemo, QuatStack, Vec3Stack> {
 public:
  using SampleFit::fit;

  explicit OrientationSystem(int n_kernels = 60, const Gains& gains = Gains{},
                             Formulation formulation = Formulation::Error, LinearGate gate = LinearGate::None) {
    gains.validate();
    basis_ = GaussianBasis(n_kernels, gains.alpha_x);
    model_.formulation = formulation;
    model_.gains = gains;
    model_.gate = gate;
    model_.n_kernels = n_kernels;
  }

  // Learns the forcing term from one demo or several. Each demo: t (N), q
  // (N, 4) unit quaternions [w, x, y, z] (normalised and made sign-continuous
  // here); omega, domega base-frame (N, 3), or absent to estimate them
  // (demo_samples.hpp: angular_velocity, then gradient for domega). With
  // several demos (different starts, goals, durations) one forcing term is
  // fitted to all, each in its own normalised space (learning.hpp); the
  // model's start, goal, duration and initial velocity are the first demo's.
  //
  // The error formulation follows motions that turn more than once relative
  // to the goal: e_Q is unwrapped past 2 pi along the demo (backwards from
  // its goal, where e_Q = 0), and model.e0 keeps the start's turns. Where
  // |e_Q| nears 2 pi k, (22) is singular and the rates of e_Q are taken from
  // its samples instead (kTurnShellBand). Ude's (8) acts on the principal
  // 2 log(Qg conj(Q)), which jumps at |e_Q| = 2 pi: a demo that reaches a full
  // turn is refused.
  void fit(const std::vector<OrientationDemo>& demos, const FitOptions& options) {
    options.validate();
    check_demo_count(demos);
    std::vector<ForcingTargets> targets(demos.size());
    std::vector<DemoStart> starts(demos.size());
    for (size_t i = 0; i < demos.size(); ++i)
      targets[i] = for_demo(i, demos.size(), [&] { return forcing_targets(demos[i], options, starts[i]); });
    OrientationModel m = model_;
    Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled;
    m.weights = learn_forcing(basis_, targets, options, scaled);
    require_all_finite(m.weights, "q");
    m.scaled = scaled;
    const DemoStart& first = starts.front();
    m.tau = first.tau;
    m.q0 = first.q0;
    m.goal = first.goal;
    m.e0 = first.e0;
    m.omega0 = first.omega0;
    model_ = m;
    forcing_.build(basis_, model_.weights);
    memo_.clear();
    error_at_q_ = false;
  }

  // Restores a trained model (as saved); throws on an inconsistent one.
  void set_model(const OrientationModel& m) {
    GaussianBasis basis(m.n_kernels, m.gains.alpha_x);
    check_trained_part(m.gains, m.n_kernels, m.weights, 3, m.tau);
    OrientationModel checked = m;
    checked.q0 = quat::checked_unit(m.q0, "q0");
    checked.goal = quat::checked_unit(m.goal, "goal");
    require_all_finite(m.omega0, "omega0");
    require_all_finite(m.e0, "e0");
    if (!((quat::from_error(checked.goal, m.e0) - checked.q0).norm() <= kStartErrorTolerance))
      fail("e0", "does not turn goal into q0 (exp(-e0 / 2) * goal must equal q0)");
    if (m.formulation == Formulation::Ude && !(m.e0.norm() < 2.0 * kPi - kFullTurnTolerance))
      fail("e0", "is a full turn or more, which the classic formulation (8) cannot follow");
    basis_ = basis;
    model_ = checked;
    forcing_.build(basis_, model_.weights);
    memo_.clear();
    error_at_q_ = false;
  }

  const OrientationModel& model() const { return model_; }
  const GaussianBasis& basis() const { return basis_; }
  double trained_tau() const { return model_.tau; }
  double alpha_x() const { return model_.gains.alpha_x; }

  void require_trained() const {
    require(model_.trained(), "dmp", "is not trained: call fit() first");
  }

  // Starts a run: unset fields take the trained values, a given q0 is moved to
  // the trained start's hemisphere, a given goal to the trained goal's one
  // (unless align_goal is false). Every check comes before any change.
  void start(const OrientationStart& start, double tau) {
    require_trained();
    const Quat q0 = start.q0 ? quat::same_hemisphere(quat::checked_unit(*start.q0, "q0"), model_.q0) : model_.q0;
    Quat goal = model_.goal;
    if (start.goal) {
      goal = quat::checked_unit(*start.goal, "goal");
      if (start.align_goal) goal = quat::same_hemisphere(goal, model_.goal);
    }
    Vec3 omega0 = Vec3::Zero();
    if (start.omega0) {
      require(!start.demo_velocity, "omega0", "cannot be given with demo_velocity");
      require_all_finite(*start.omega0, "omega0");
      omega0 = *start.omega0;
    }
    if (start.demo_velocity) omega0 = scaled_demo_velocity(q0, goal, tau);
    align_goal_ = start.align_goal;
    tau_ = tau;
    q_ = q0;
    q0_ = q0;
    memo_.rewind();
    goal_ = goal;
    goal_target_ = goal;
    filter_gain_ = 0.0;
    e0_ = start_error(goal_, q0_);
    update_scale();
    error_at_q_ = false;
    if (model_.formulation == Formulation::Ude) {
      eta_ = tau * omega0;
    } else {
      e_ = e0_;
      // At rest z = 0 exactly, also where (22) is singular (|e_Q| = 2 pi k).
      const Vec3 z = omega0.isZero(0.0) ? Vec3::Zero() : Vec3(tau * quat::edot_at(e_, goal_, q_, omega0));
      require(z.allFinite(), "omega0", "cannot be expressed at this start: |e_Q| is a whole number of turns");
      z_ = z;
    }
    omega_ = omega0;
    domega_.setZero();
    rate_.setZero();
    coupling_e_.setZero();
  }

  // S_g of section 2 for a run from the trained start to `goal` (moved to the
  // trained goal's hemisphere): per component e'_0,k / e_0,k, and 1 for a
  // component the degenerate-scaling policy leaves unscaled (options.hpp).
  Vec3 goal_scale(const Quat& goal_in) const {
    require_trained();
    const Quat goal = quat::same_hemisphere(quat::checked_unit(goal_in, "goal"), model_.goal);
    Vec3 trained, scaled;
    scaling_factors(model_.e0, model_.scaled, trained);
    scaling_factors(start_error(goal, model_.q0), model_.scaled, scaled);
    return scaled.cwiseQuotient(trained);
  }

  // The demo's initial angular velocity for a run from q0 to goal with this
  // tau: in error coordinates de_Q/dt scales by S_g (per component, 1 where
  // unscaled) and by tau_trained / tau, then back to omega at the run's start.
  Vec3 scaled_demo_velocity(const Quat& q0, const Quat& goal, double tau) const {
    if (model_.omega0.isZero(0.0)) return Vec3::Zero();
    const Vec3 edot_demo = quat::edot_at(model_.e0, model_.goal, model_.q0, model_.omega0);
    const Vec3 e0 = start_error(goal, q0);
    Vec3 trained, scaled;
    scaling_factors(model_.e0, model_.scaled, trained);
    scaling_factors(e0, model_.scaled, scaled);
    const Vec3 edot = scaled.cwiseQuotient(trained).cwiseProduct(edot_demo) * (model_.tau / tau);
    const Vec3 omega = quat::omega_from_edot(e0, edot);
    return omega.allFinite() ? omega : Vec3::Zero();
  }

  // A measured orientation: finite and unit within kUnitNormTolerance.
  void check(const OrientationInput& in) const {
    if (in.q_robot) quat::checked_unit(*in.q_robot, "q_robot");
    if (in.z_c) require_all_finite(*in.z_c, "z_c");
    if (in.e_c) require_all_finite(*in.e_c, "e_c");
  }

  // A new goal: at once (filter_gain == 0), or through the goal filter (25);
  // moved to the trained goal's hemisphere unless the run's align_goal is off.
  void set_goal(const Quat& goal_in, double filter_gain) {
    Quat goal = quat::checked_unit(goal_in, "goal");
    if (align_goal_) goal = quat::same_hemisphere(goal, model_.goal);
    goal_target_ = goal;
    filter_gain_ = filter_gain;
    if (filter_gain == 0.0) move_goal_to(goal);
  }

  // One explicit step of the transformation system with the rate of the last
  // evaluate(): semi-implicit Euler (velocity first), exponential map for Q
  // (33). Ude's error at the new Q is found from the old one's angle
  // (move_ude_to) where that is known, as at the end of a Runge-Kutta step.
  void integrate(double dt, double tau) {
    if (model_.formulation == Formulation::Ude) {
      eta_ += dt * rate_;
      const Quat moved = quat::integrate(q_, (eta_ + coupling_e_) / tau, dt);
      if (error_at_q_ && angled_at_q_) {
        move_ude_to(moved, goal_angled_);
      } else {
        q_ = quat::renormalized(moved);
        error_at_q_ = false;
      }
    } else {
      z_ += dt * rate_;
      e_ += (dt / tau) * (z_ + coupling_e_);
    }
  }

  // One Runge-Kutta step (order 4) over dt, inputs held over the step, the
  // phase exact at every stage (x_start to x_end), the forcing term at the
  // stage phases (ForcingMemo::at_stages). The error formulation
  // integrates (14)/(28) in e_Q, whose space is Euclidean; Ude's (8) is
  // integrated in the chart of its own e_Q while |e_Q| < kUdeChartLimit and
  // without spatial coupling (ude_chart_step), and otherwise on the group
  // (Munthe-Kaas): Q = exp(phi / 2) * Q_start with the base-frame rotation
  // vector phi, dphi/dt = dexp^-1_phi(omega) to the order the method needs.
  // Either way |Q| = 1 by construction. The goal is held;
  // integrate_rk4 (GoalMotionSplit) composes the step with the goal's motion
  // while the goal filter moves the goal.
  void integrate_rk4_held(double dt, double tau, double x_start, double x_end, const Modulation& m,
                          const OrientationInput& in) {
    const StagePhases phases(x_start, x_end);
    Vec3 push[3];
    memo_.at_stages(forcing_, phases.x, push);
    for (Vec3& p : push) p = pushed(p, in);
    const double inv_tau = 1.0 / tau;
    StepConstants c = step_constants(m, in);
    if (model_.formulation == Formulation::Error && model_.gate == LinearGate::None) {
      // (14), (28) are linear in (e_Q, z) with the gains held: the same
      // Runge-Kutta step as error_stage's four stages, in closed form.
      const double coupling_gain = c.spatial ? c.coupling_gain : 0.0;
      const Gains& g = model_.gains;
      linear_step_.prepare(transformation_matrix(g.alpha_z, g.beta_z, inv_tau, coupling_gain), dt);
      const Vec3 held = (c.e_c + coupling_gain * c.e_robot) * inv_tau;
      linear_step_.step(e_, z_, held, Vec3(push[0] * inv_tau), Vec3(push[1] * inv_tau), Vec3(push[2] * inv_tau));
      return;
    }
    double gate[3];
    for (int i = 0; i < 3; ++i) gate[i] = gate_value(model_.gate, phases.x[i]);
    if (model_.formulation == Formulation::Ude) {
      if (!c.spatial && ude_chart_step(dt, c, gate, push, inv_tau)) return;
      const GroupConstants group = group_constants(c, in);
      Vec3 phi = Vec3::Zero();
      const auto stage = [&](const Vec3& p, const Vec3& eta, int k, Vec3& dphi, Vec3& deta) QDMP_INLINE_STAGE {
        ude_stage(c, group, p, eta, k, gate[kStageTime[k]], push[kStageTime[k]], inv_tau, dphi, deta);
      };
      runge_kutta4(phi, eta_, dt, stages_, stage);
      end_ude_step(c, group, phi);
    } else {
      const auto stage = [&](const Vec3& e, const Vec3& z, int k, Vec3& de, Vec3& dz) QDMP_INLINE_STAGE {
        error_stage(c, e, z, gate[kStageTime[k]], push[kStageTime[k]], inv_tau, de, dz);
      };
      runge_kutta4(e_, z_, dt, stages_, stage);
    }
  }

  // integrate_rk4 stage by stage, for a step whose stages take their phase
  // and tau from the distance at each stage's state (phase stopping (26),
  // tau adaptation (27)): begin_stages, then for k = 0..3 form_stage(k)
  // (k >= 1), stage_distance2(k), take_stage(k, x, tau); then end_stages.
  void begin_stages(const Modulation& m, const OrientationInput& in) {
    stage_constants_ = step_constants(m, in);
    if (model_.formulation == Formulation::Ude) stage_group_ = group_constants(stage_constants_, in);
    stage_phi_.setZero();
  }
  void form_stage(int k, double h) {
    stages_.form(k, model_.formulation == Formulation::Ude ? stage_phi_ : e_,
                 model_.formulation == Formulation::Ude ? eta_ : z_, h);
  }
  double stage_distance2(int k, const OrientationInput& in, const Modulation&) const {
    if (!in.q_robot) return 0.0;
    if (k == 0) return distance2_to(current_q(), in);
    return distance2_to(model_.formulation == Formulation::Ude
                            ? quat::mul(quat::exp(0.5 * stages_.p), stage_constants_.q_start)
                            : quat::from_error(goal_, stages_.p),
                        in);
  }
  void take_stage(int k, double x, double tau, const Modulation&, const OrientationInput& in) {
    const Vec3 push = pushed(memo_.at(forcing_, x), in);
    const double gate = gate_value(model_.gate, x), inv_tau = 1.0 / tau;
    const StepConstants& c = stage_constants_;
    if (model_.formulation == Formulation::Ude)
      ude_stage(c, stage_group_, k == 0 ? stage_phi_ : stages_.p, k == 0 ? eta_ : stages_.v, k, gate, push, inv_tau,
                stages_.kp[k], stages_.kv[k]);
    else
      error_stage(c, k == 0 ? e_ : stages_.p, k == 0 ? z_ : stages_.v, gate, push, inv_tau, stages_.kp[k],
                  stages_.kv[k]);
  }
  void end_stages(double h) {
    if (model_.formulation == Formulation::Ude) {
      stages_.finish(stage_phi_, eta_, h);
      end_ude_step(stage_constants_, stage_group_, stage_phi_);
    } else {
      stages_.finish(e_, z_, h);
    }
  }

  static bool measured(const OrientationInput& in) { return in.q_robot != nullptr; }

  bool goal_moves() const { return filter_gain_ > 0.0; }

  // (25), omega_g = alpha_g 2 log(Qg_new conj(Qg)), solved exactly over s: for
  // a fixed Qg_new the goal turns about the fixed axis of r = 2 log(Qg_new
  // conj(Qg)), Qg(t + s) = exp(1/2 (1 - e^(-alpha_g s)) r) * Qg(t). Q and omega
  // are held: the error formulation re-expresses e_Q and z in the moved goal
  // (move_goal_to) with the coupling term at the current state. Within 1e-12
  // rad of its target the goal is set to it and the filter ends.
  void move_goal(double s, const Modulation& m, const OrientationInput& in) {
    if (!(filter_gain_ > 0.0)) return;
    if (model_.formulation == Formulation::Error) coupling_e_ = error_coupling(m, in);
    const Vec3 to_target = quat::error(goal_target_, goal_);
    if (to_target.squaredNorm() < 1e-24) {
      filter_gain_ = 0.0;
      move_goal_to(goal_target_);
    } else {
      const double turned = -std::expm1(-filter_gain_ * s);
      move_goal_to(quat::renormalized(quat::mul(quat::exp((0.5 * turned) * to_target), goal_)));
    }
    if (model_.formulation != Formulation::Error) return;
    // z + e_C keeps omega: where e_C moved with the goal (spatial coupling), z takes the difference.
    const Vec3 coupling = error_coupling(m, in);
    z_ += coupling_e_ - coupling;
    coupling_e_ = coupling;
  }

  // The fastest rate of the system (1/s): alpha_z / tau or the goal filter's gain.
  double fastest_rate(double tau) const { return std::max(model_.gains.alpha_z / tau, filter_gain_); }

  // |2 log(Q_robot conj(Q))|^2, 0 without a robot orientation.
  double distance2(const OrientationInput& in, const Modulation&) const {
    return in.q_robot ? distance2_to(current_q(), in) : 0.0;
  }

  // The derivatives at the current state, for phase x and this step's tau.
  void evaluate(double x, double tau, const Modulation& m, const OrientationInput& in) {
    const Gains& g = model_.gains;
    const double gate = gate_value(model_.gate, x);
    const Vec3& f = memo_.at(forcing_, x);
    const Vec3 push = pushed(f, in);
    const double inv_tau = 1.0 / tau;
    if (model_.formulation == Formulation::Ude) {
      know_ude_error();
      const Vec3& e = ude_error_;
      coupling_e_ = in.e_c ? *in.e_c : Vec3::Zero();
      if (m.coupling == Coupling::Spatial && in.q_robot)
        coupling_e_ += m.coupling_gain * quat::error(quat::same_hemisphere(*in.q_robot, q_), q_);
      rate_ = (gate * g.alpha_z * (g.beta_z * e - eta_) + push) * inv_tau;  // (8)
      omega_ = (eta_ + coupling_e_) * inv_tau;
      domega_ = rate_ * inv_tau;
    } else {
      coupling_e_ = error_coupling(m, in);
      tau_ = tau;
      rate_ = (-gate * g.alpha_z * (g.beta_z * e_ + z_) + push) * inv_tau;  // (14), (28)
      quat::motion_from_error(goal_, e_, (z_ + coupling_e_) * inv_tau, rate_ * inv_tau, motion_);
      q_ = motion_.q;
      omega_ = motion_.omega;
      domega_ = motion_.domega;
    }
  }

  void write(OrientationState& s) const {
    s.q = q_;
    s.omega = omega_;
    s.domega = domega_;
  }

  const Quat& q() const { return q_; }
  const Vec3& omega() const { return omega_; }
  const Vec3& domega() const { return domega_; }
  const Quat& goal() const { return goal_; }
  const Quat& goal_target() const { return goal_target_; }
  const Quat& q0() const { return q0_; }
  // e_Q = 2 log(Qg conj(Q)) of the current state, for either formulation.
  Vec3 error() const { return model_.formulation == Formulation::Error ? e_ : quat::error(goal_, q_); }

 private:
  // Where a demo starts and ends (the model of a single-demo fit).
  struct DemoStart {
    double tau = 1.0;
    Quat q0, goal;
    Vec3 e0, omega0;
  };

  // Refuses a demo along which (8) would amplify a deviation across its path
  // more than `limit`-fold (ude_stability.hpp): its rollout would leave the
  // demo, by up to half a turn, where the error formulation follows it.
  // norm: |e_Q| at each sample s.
  void check_ude_follows(const Eigen::VectorXd& s, const Eigen::VectorXd& norm, double tau, double limit) const {
    if (!std::isfinite(limit)) return;
    const Gains& g = model_.gains;
    Eigen::VectorXd gate(s.size());
    for (Eigen::Index k = 0; k < s.size(); ++k) gate[k] = gate_value(model_.gate, phase_at(s[k], tau, g.alpha_x));
    const double growth = ude_cross_amplification_log(s, norm, gate, tau, g.alpha_z, g.beta_z);
    if (growth <= std::log(limit)) return;
    char text[400];
    std::snprintf(text, sizeof text,
                  "along this demo the classic formulation (8) would amplify a deviation across its path %.3g-fold "
                  "(ude_max_amplification = %.3g): it is unstable across the path where |e_Q| exceeds %.2f rad "
                  "with these gains, and this demo's |e_Q| reaches %.2f rad; formulation='error' follows it",
                  std::exp(growth), limit, ude_cross_growth_onset(g.alpha_z, g.beta_z), norm.maxCoeff());
    fail("q", text);
  }

  // The forcing term one demo asks for at each of its samples: (12) for Ude,
  // the corrected (23) for the error formulation, on e_Q unwrapped along the
  // demo.
  ForcingTargets forcing_targets(const OrientationDemo& demo, const FitOptions& options, DemoStart& where) const {
    const Eigen::VectorXd& t = demo.t;
    check_time(t);
    const Eigen::Index n = t.size();
    const QuatStack q = checked_quaternions(demo.q, n, "q");
    const Eigen::VectorXd s = t.array() - t[0];
    Vec3Stack omega, domega;
    if (demo.omega) {
      check_samples(*demo.omega, n, 3, "omega");
      omega = *demo.omega;
    } else {
      omega = angular_velocity(s, q);
    }
    if (demo.domega) {
      check_samples(*demo.domega, n, 3, "domega");
      domega = *demo.domega;
    } else {
      domega = gradient(s, omega);
    }
    const double tau = s[n - 1];
    const Quat goal = q.row(n - 1).transpose();
    const Gains& g = model_.gains;
    const Vec3Stack e = unwrapped_errors(goal, q);
    if (model_.formulation == Formulation::Ude) {
      const Eigen::VectorXd norm = e.rowwise().norm();
      const double turn = norm.maxCoeff();
      if (!(turn < 2.0 * kPi - kFullTurnTolerance))
        fail("q", "turns " + std::to_string(turn) +
                      " rad relative to its goal: the classic formulation (8) follows less than a full turn, "
                      "|e_Q| < 2 pi (its 2 log(Qg conj(Q)) jumps there); formulation='error' follows several turns");
      check_ude_follows(s, norm, tau, options.ude_max_amplification);
    }
    // Near a shell |e_Q| = 2 pi k the rates of e_Q come from its samples.
    Vec3Stack de_sampled, dde_sampled;
    bool near_shell = false;
    for (Eigen::Index k = 0; k < n; ++k) near_shell |= quat::turn_shell_distance(e.row(k).transpose()) < kTurnShellBand;
    if (near_shell) de_sampled = gradient(s, e);
    Vec3Stack de(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) {
      const Vec3 ek = e.row(k).transpose();
      de.row(k) = quat::turn_shell_distance(ek) < kTurnShellBand
                      ? Vec3(de_sampled.row(k).transpose()).transpose()
                      : quat::edot_at(ek, goal, q.row(k).transpose(), omega.row(k).transpose()).transpose();
    }
    if (near_shell) dde_sampled = gradient(s, de);

    ForcingTargets out;
    out.x.resize(n);
    out.forcing.resize(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) {
      out.x[k] = phase_at(s[k], tau, g.alpha_x);
      const double gate = gate_value(model_.gate, out.x[k]);
      const Vec3 ek = e.row(k).transpose(), wk = omega.row(k).transpose(), dwk = domega.row(k).transpose();
      Vec3 f;
      if (model_.formulation == Formulation::Ude) {
        // (12): F = diag(e0)^-1 (tau^2 domega - alpha_z (beta_z e_Q - tau omega))
        f = tau * tau * dwk - gate * g.alpha_z * (g.beta_z * ek - tau * wk);
      } else {
        // corrected (23): F = diag(e0)^-1 (tau^2 d2e + alpha_z (beta_z e + tau de))
        const Vec3 dek = de.row(k).transpose();
        const Vec3 dde = quat::turn_shell_distance(ek) < kTurnShellBand ? Vec3(dde_sampled.row(k).transpose())
                                                                        : quat::eddot_from_domega(ek, dek, dwk);
        f = tau * tau * dde + gate * g.alpha_z * (g.beta_z * ek + tau * dek);
      }
      out.forcing.row(k) = f.transpose();
    }
    out.displacement = e.row(0).transpose();
    out.scaled = scaled_components(out.displacement, e, options);
    where.tau = tau;
    where.q0 = q.row(0).transpose();
    where.goal = goal;
    where.e0 = out.displacement;
    where.omega0 = omega.row(0).transpose();
    return out;
  }

  // e_Q = 2 log(Qg conj(Q_k)) of each sample, unwrapped past 2 pi: from the
  // goal backwards, each the lift nearest to the next one (quat::error_near).
  static Vec3Stack unwrapped_errors(const Quat& goal, const QuatStack& q) {
    const Eigen::Index n = q.rows();
    Vec3Stack e(n, 3);
    e.row(n - 1) = quat::error(goal, q.row(n - 1).transpose()).transpose();
    for (Eigen::Index k = n - 2; k >= 0; --k)
      e.row(k) = quat::error_near(goal, q.row(k).transpose(), e.row(k + 1).transpose()).transpose();
    return e;
  }

  // The orientation of the current state: the error formulation's q_ is only
  // refreshed in evaluate(), so between integrate() and evaluate() it is
  // recomputed from e_Q.
  Quat current_q() const { return model_.formulation == Formulation::Error ? quat::from_error(goal_, e_) : q_; }

  // The error formulation's e_C of (28) at the current state: e_c plus, with
  // spatial coupling and a robot orientation, k (e_robot - e_Q), e_robot the
  // robot's error lift nearest to e_Q.
  EIGEN_ALWAYS_INLINE Vec3 error_coupling(const Modulation& m, const OrientationInput& in) const {
    Vec3 coupling = in.e_c ? *in.e_c : Vec3::Zero();
    if (m.coupling == Coupling::Spatial && in.q_robot) {
      const Vec3 e_robot = quat::error_near(goal_, quat::same_hemisphere(*in.q_robot, current_q()), e_);
      coupling += m.coupling_gain * (e_robot - e_);
    }
    return coupling;
  }

  // |2 log(Q_robot conj(q))|^2 for the robot orientation of `in`.
  static double distance2_to(const Quat& q, const OrientationInput& in) {
    return quat::error(quat::same_hemisphere(in.q_robot->normalized(), q), q).squaredNorm();
  }

  // The forcing term f at a stage, spatially scaled, with z_c added: the push of (8) and (14).
  Vec3 pushed(const Vec3& f, const OrientationInput& in) const {
    return scale_.cwiseProduct(f) + (in.z_c ? *in.z_c : Vec3::Zero());
  }

  // What a Runge-Kutta step holds fixed. Ude: Q_start and e_Q at it. The
  // error formulation: the robot's e_Q for spatial coupling.
  struct StepConstants {
    Vec3 e_c = Vec3::Zero();
    bool spatial = false;
    double coupling_gain = 0.0;
    Quat q_start = quat::identity();
    Vec3 e_start = Vec3::Zero(), e_robot = Vec3::Zero();
  };

  // What Ude's step on the group holds fixed besides, with
  // Q = exp(phi / 2) * Q_start and 2 log(Qg conj(Q)) =
  // 2 log(Qg conj(Q_start) exp(-phi / 2)): the constant products are formed
  // once, a stage needs one exp, and the angle of each stage's log is found
  // from the start's (quat::angled_near), which the last step left. The chart
  // step needs none of it.
  struct GroupConstants {
    quat::Angled to_goal;  // Qg conj(Q_start) with its angle
    Quat to_robot = quat::identity();
    Vec3 e_robot_start = Vec3::Zero();  // spatial coupling: 2 log(to_robot), the robot's error at Q_start
  };

  StepConstants step_constants(const Modulation& m, const OrientationInput& in) {
    StepConstants c;
    c.e_c = in.e_c ? *in.e_c : Vec3::Zero();
    c.spatial = m.coupling == Coupling::Spatial && in.q_robot;
    c.coupling_gain = m.coupling_gain;
    if (model_.formulation == Formulation::Ude) {
      c.q_start = q_;
      know_ude_error();
      c.e_start = ude_error_;
    } else if (c.spatial) {
      c.e_robot = quat::error_near(goal_, quat::same_hemisphere(in.q_robot->normalized(), current_q()), e_);
    }
    return c;
  }

  GroupConstants group_constants(const StepConstants& c, const OrientationInput& in) const {
    GroupConstants group;
    group.to_goal = error_at_q_ && angled_at_q_ ? goal_angled_ : quat::angled(quat::mul(goal_, quat::conj(q_)));
    group.to_robot = c.spatial ? quat::mul(quat::same_hemisphere(in.q_robot->normalized(), q_), quat::conj(q_))
                               : group.to_goal.q;
    if (c.spatial) group.e_robot_start = 2.0 * quat::log(group.to_robot);
    return group;
  }

  // Ude's (8) at stage k, on the group: dphi/dt = dexp^-1_phi(omega) (omega
  // itself at phi = 0, stage 0, which is at Q_start). Written so that little
  // waits on the stage's log, which waits on the previous stage: (8) as
  // pull beta_z e_Q - (pull eta - push / tau) with pull = gate alpha_z / tau,
  // e_Q's factor 2 folded into pull beta_z, and
  // phi x (phi x omega) = phi (phi . omega) - |phi|^2 omega.
  EIGEN_ALWAYS_INLINE void ude_stage(const StepConstants& c, const GroupConstants& group, const Vec3& p,
                                     const Vec3& eta, int k, double gate, const Vec3& push, double inv_tau,
                                     Vec3& dphi, Vec3& deta) const {
    const Gains& g = model_.gains;
    const double pull = gate * g.alpha_z * inv_tau;
    const Vec3 held = pull * eta - inv_tau * push;
    Vec3 coupling = c.e_c;
    if (k == 0) {
      deta = (pull * g.beta_z) * c.e_start - held;  // (8)
      if (c.spatial) coupling += c.coupling_gain * group.e_robot_start;
      dphi = (eta + coupling) * inv_tau;
      return;
    }
    const Quat back = quat::exp(-0.5 * p);
    const quat::Angled to_goal = quat::angled_near(quat::mul(group.to_goal.q, back), group.to_goal);
    deta = (2.0 * pull * g.beta_z) * quat::log(to_goal) - held;  // (8)
    if (c.spatial) coupling += c.coupling_gain * 2.0 * quat::log(quat::mul(group.to_robot, back));
    const Vec3 omega = (eta + coupling) * inv_tau;
    dphi = (1.0 - p.squaredNorm() * (1.0 / 12.0)) * omega - 0.5 * p.cross(omega) + (p.dot(omega) * (1.0 / 12.0)) * p;
  }

  // Ude's step in the chart of e_Q itself, Q = exp(-e_Q / 2) * Qg (the
  // corrected (15)), where (8) reads tau d eta/dt = alpha_z (beta_z e_Q - eta)
  // + f and de_Q/dt = -J_r^-1(e_Q) omega (the inverse of (16)): both smooth
  // in e_Q while |e_Q| < 2 pi, so a stage needs no exp or log, and |Q| = 1 by
  // construction. The chart is singular on the shell |e_Q| = 2 pi, where (8)'s
  // principal log jumps, so beyond kUdeChartLimit (3 pi / 2) the step takes
  // the chart of the error from -Qg: Q = exp(-a / 2) * (-Qg) with
  // a = e_Q (1 - 2 pi / |e_Q|), |a| = 2 pi - |e_Q| (the same Q, as
  // -exp(v) = exp(v - pi v / |v|)), where da/dt = -J_r^-1(a) omega and
  // e_Q = a (1 - 2 pi / |a|) at each stage. A step that starts or ends
  // outside its chart's region (|e_Q| < 3 pi / 2, or 3 pi / 2 < |e_Q| <
  // 2 pi - kUdeAntipodalMargin), or that is not finite, is not taken (false),
  // and the step on the group about Q_start takes it instead. The charts have
  // no cheap form of the robot's error at a stage, so spatial coupling takes
  // the group step too.
  bool ude_chart_step(double dt, const StepConstants& c, const double (&gate)[3], const Vec3 (&push)[3],
                      double inv_tau) {
    constexpr double kLimit2 = kUdeChartLimit * kUdeChartLimit;
    const double u = c.e_start.squaredNorm();
    if (u < kLimit2) return ude_step_in_chart<false>(dt, c.e_start, u, c.e_c, gate, push, inv_tau);
    constexpr double kFar = 2.0 * kPi - kUdeAntipodalMargin;
    if (!(u < kFar * kFar)) return false;
    const Vec3 a = antipodal_scale(u) * c.e_start;
    return ude_step_in_chart<true>(dt, a, a.squaredNorm(), c.e_c, gate, push, inv_tau);
  }

  // The factor 1 - 2 pi / |x| (u = |x|^2) that takes e_Q to a and a back to
  // e_Q (the map is its own inverse where |x| < 2 pi).
  static double antipodal_scale(double u) { return 1.0 - 2.0 * kPi / std::sqrt(u); }

  // ude_chart_step in the chart of e_Q (kAntipodal false) or of a
  // (kAntipodal true), from that chart's coordinates at Q_start and their
  // squared norm.
  template <bool kAntipodal>
  bool ude_step_in_chart(double dt, const Vec3& start, double start_u, const Vec3& e_c, const double (&gate)[3],
                         const Vec3 (&push)[3], double inv_tau) {
    constexpr double kTwoPi = 2.0 * kPi;
    Vec3 p = start, eta = eta_;
    // (8) at the stage times as pull (beta_z e_Q - eta) + drive, in locals
    // that the stages' stores cannot alias, so they stay in registers.
    double pull[3], pull_beta[3];
    Vec3 drive[3];
    for (int i = 0; i < 3; ++i) {
      pull[i] = gate[i] * model_.gains.alpha_z * inv_tau;
      pull_beta[i] = pull[i] * model_.gains.beta_z;
      drive[i] = inv_tau * push[i];
    }
    const quat::OmegaMapGainNear gain(start_u);
    const auto stage = [&](const Vec3& p_k, const Vec3& eta_k, int k, Vec3& dp, Vec3& deta) QDMP_INLINE_STAGE {
      const int i = kStageTime[k];
      double to_error = 1.0;  // e_Q = to_error p
      if constexpr (kAntipodal) to_error = antipodal_scale(p_k.squaredNorm());
      deta = (pull_beta[i] * to_error) * p_k - pull[i] * eta_k + drive[i];  // (8)
      dp = quat::omega_map_solve(p_k, (eta_k + e_c) * inv_tau, gain);
    };
    runge_kutta4(p, eta, dt, stages_, stage);
    const double u = p.squaredNorm();
    constexpr double kLimit2 = kUdeChartLimit * kUdeChartLimit;
    constexpr double kNear = kTwoPi - kUdeChartLimit;  // |a| at |e_Q| = kUdeChartLimit
    const bool inside = kAntipodal ? u > kUdeAntipodalMargin * kUdeAntipodalMargin && u < kNear * kNear
                                   : u < kLimit2;
    if (!(inside && eta.allFinite())) return false;
    eta_ = eta;
    if constexpr (kAntipodal) {
      q_ = -quat::from_error(goal_, p);
      ude_error_ = antipodal_scale(u) * p;
    } else {
      q_ = quat::from_error(goal_, p);
      ude_error_ = p;
    }
    error_at_q_ = true;
    angled_at_q_ = false;
    return true;
  }

  void end_ude_step(const StepConstants& c, const GroupConstants& group, const Vec3& phi) {
    move_ude_to(quat::mul(quat::exp(0.5 * phi), c.q_start), group.to_goal);
  }

  // Ude: the new Q of a step from the start's Q (a product of unit
  // quaternions), and the error at it for the next evaluate() and step, its
  // angle found from the start's (quat::angled_near) and taken from the
  // product before it is renormalised (the log does not depend on the norm),
  // so that the next step need not wait for that.
  void move_ude_to(const Quat& moved, const quat::Angled& to_goal_at_start) {
    keep_ude_error(quat::angled_near(quat::mul(goal_, quat::conj(moved)), to_goal_at_start));
    q_ = quat::renormalized(moved);
  }

  // (14), (28) of the error formulation at a stage (e_Q, z).
  EIGEN_ALWAYS_INLINE void error_stage(const StepConstants& c, const Vec3& e, const Vec3& z, double gate,
                                       const Vec3& push, double inv_tau, Vec3& de, Vec3& dz) const {
    const Gains& g = model_.gains;
    dz = (-gate * g.alpha_z * (g.beta_z * e + z) + push) * inv_tau;  // (14), (28)
    de = z + c.e_c;
    if (c.spatial) de += c.coupling_gain * (c.e_robot - e);
    de *= inv_tau;
  }

  // The e_Q of a run's start: with the demo's whole turns (model.e0) in the
  // error formulation; principal for Ude.
  Vec3 start_error(const Quat& goal, const Quat& q0) const {
    return model_.formulation == Formulation::Error ? quat::error_with_turns(goal, q0, model_.e0)
                                                    : quat::error(goal, q0);
  }

  void update_scale() { scaling_factors(e0_, model_.scaled, scale_); }

  // Ude: keeps Qg conj(Q) of the current Q, with its angle, and e_Q = 2 log of it.
  void keep_ude_error(const quat::Angled& to_goal) {
    goal_angled_ = to_goal;
    ude_error_ = 2.0 * quat::log(to_goal);
    error_at_q_ = true;
    angled_at_q_ = true;
  }
  // Ude: e_Q at the current Q in ude_error_, taken once after a reset, a
  // goal switch or an Euler step and kept with its angle for the group step.
  void know_ude_error() {
    if (!error_at_q_) keep_ude_error(quat::angled(quat::mul(goal_, quat::conj(q_))));
  }

  // Moves the current goal; the error formulation re-expresses its state in
  // the new goal so that Q stays continuous.
  // The error formulation's state (e_Q, z) is in the goal's coordinates: Q is
  // kept (e_Q re-expressed) and so is omega, by re-expressing z = tau de_Q/dt
  // too, so that an immediate switch moves neither Q nor omega, only the
  // acceleration (Ude's state eta = tau omega is kept as it is).
  void move_goal_to(const Quat& goal) {
    if (model_.formulation != Formulation::Error) {
      goal_ = goal;
      error_at_q_ = false;
      e0_ = quat::error(goal_, q0_);
      update_scale();
      return;
    }
    const Quat q = quat::from_error(goal_, e_);
    const Vec3 omega = quat::omega_from_edot(e_, (z_ + coupling_e_) / tau_);
    goal_ = goal;
    // The lifts nearest the old ones: whole turns are kept across the switch.
    e0_ = quat::error_near(goal_, q0_, e0_);
    update_scale();
    e_ = quat::error_near(goal_, q, e_);
    if (omega.isZero(0.0)) return;
    const Vec3 z = tau_ * quat::edot_at(e_, goal_, q, omega) - coupling_e_;
    if (z.allFinite()) z_ = z;  // on a shell |e_Q| = 2 pi k, where (22) is singular, z is kept
  }


  OrientationModel model_;
  GaussianBasis basis_;
  ForcingTable<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> forcing_;  // model_.weights, for the step
  bool align_goal_ = true;
  double tau_ = 1.0;  // the tau of the last evaluate()
  Quat q_ = quat::identity(), q0_ = quat::identity();
  Quat goal_ = quat::identity(), goal_target_ = quat::identity();
  double filter_gain_ = 0.0;
  Vec3 scale_ = Vec3::Ones();
  Vec3 e0_ = Vec3::Zero();  // the run's start error toward the current goal
  // Ude: e_Q = 2 log(Qg conj(Q)) at the current Q, valid while error_at_q_,
  // and Qg conj(Q) with its angle, valid while angled_at_q_ (the chart's
  // step leaves the error only).
  quat::Angled goal_angled_;
  Vec3 ude_error_ = Vec3::Zero();
  bool error_at_q_ = false, angled_at_q_ = false;
  Vec3 e_ = Vec3::Zero(), z_ = Vec3::Zero(), eta_ = Vec3::Zero();
  Vec3 rate_ = Vec3::Zero();        // dz/dt (error) or d eta/dt (Ude)
  Vec3 coupling_e_ = Vec3::Zero();  // the e_C of the last evaluate()
  Vec3 omega_ = Vec3::Zero(), domega_ = Vec3::Zero();
  quat::ErrorMotion motion_;
  RungeKuttaStages<Vec3> stages_;
  LinearRungeKutta4 linear_step_;  // the error formulation's step, gate off
  StepConstants stage_constants_;  // of the step that begin_stages began
  GroupConstants stage_group_;     // of that step, Ude
  Vec3 stage_phi_ = Vec3::Zero();  // Ude's phi of that step
  ForcingMemo<Vec3> memo_;
};

using OrientationDMP = DMP<OrientationSystem>;

}  // namespace qdmp
