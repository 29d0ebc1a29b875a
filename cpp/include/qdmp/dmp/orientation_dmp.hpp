// Orientation DMPs on unit quaternions, in both formulations:
//  * Ude et al. (8), trained with (12), integrated with the exponential map;
//  * the quaternion-error formulation (14), trained from e_Q, de_Q, d2e_Q of
//    the demo (22) with the corrected (23), output through the corrected (15)
//    and omega through (16)/(21).
// OrientationSystem is the transformation system alone (it takes the phase
// from the runner, so a CartesianDMP can share one): the shared part (model,
// fit, start, goal) over two small types that write the equations, UdeEquations
// and ErrorEquations. OrientationDMP is it under the runner of dmp.hpp.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "qdmp/dmp/basis.hpp"
#include "qdmp/dmp/demo_samples.hpp"
#include "qdmp/dmp/forcing_table.hpp"
#include "qdmp/dmp/goal_sweep.hpp"
#include "qdmp/dmp/dmp.hpp"
#include "qdmp/dmp/learning.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/dmp/modulation.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/dmp/shaping.hpp"
#include "qdmp/dmp/via_points.hpp"
#include "qdmp/lie/quaternion.hpp"
#include "qdmp/types.hpp"
#include "qdmp/dmp/ude_stability.hpp"

namespace qdmp {

enum class Formulation { Ude, Error };

inline const char* formulation_name(Formulation f) { return f == Formulation::Ude ? "ude" : "error"; }

// Within this of |e_Q| = 2 pi k (k >= 1), where (22) is singular, a fit of the
// error formulation takes the rates of e_Q from its samples (rad).
constexpr double kTurnShellBand = 0.1;
// A demo whose |e_Q| comes within this of 2 pi has made a full turn, which
// Ude's formulation cannot follow (rad).
constexpr double kFullTurnTolerance = 1e-6;
// How far exp(-e0 / 2) * goal of a restored model may lie from its q0.
constexpr double kStartErrorTolerance = 1e-6;
// The largest angle between a demo's e0 and the turn summed along its path
// for e0 to hold the path's turns (with as many whole turns): a screw about
// a fixed axis that sways 0.3 rad is 3-10 degrees off (the sum of the
// intervals' rotations is not the log of their product); one whose axis
// wobbles by degrees, 90 degrees or whole turns.
constexpr double kPathTurnAngle = 0.25 * kPi;
// A sweep of the goal through less than this is none: the goal is where it
// is asked to be (rad).
constexpr double kSweepTolerance = 1e-12;
// The most steps of the run Ude's fit checks its demo with.
constexpr double kUdeRunSteps = 1e5;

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
  int n_kernels = kDefaultKernels;
  Eigen::MatrixXd weights;  // n_kernels x 3, empty until trained
  double tau = 1.0;         // the demo's duration
  Quat q0 = quat::identity();
  Quat goal = quat::identity();
  Eigen::Matrix<bool, 3, 1> scaled = Eigen::Matrix<bool, 3, 1>::Constant(true);
  Vec3 omega0 = Vec3::Zero();  // the demo's angular velocity at its first sample (base frame)
  // The demo's e_Q at its start, unwrapped: 2 log(goal conj(q0)) plus its
  // whole turns (|e0| may pass 2 pi in the error formulation).
  Vec3 e0 = Vec3::Zero();
  // The demo's rotation summed along its path (demo_samples.hpp path_turn):
  // its turns as the path makes them.
  Vec3 path_turn = Vec3::Zero();

  bool trained() const { return weights.rows() == n_kernels && weights.cols() == 3; }
  // Whether the demo's whole turns are in its path but not in e0: a screw
  // recorded by hand, whose axis wobbles, passes near -Qg off the turn
  // shell, and its e_Q, unwrapped sample by sample, turns back there. Such an
  // e_Q path is not a copy of e0 that S_g could scale: a new start or goal
  // sweeps the goal instead (OrientationSystem::start).
  bool turns_in_path() const {
    const double turns = quat::whole_turns(path_turn.norm());
    if (formulation != Formulation::Error || turns == 0.0) return false;
    return quat::whole_turns(e0.norm()) != turns || e0.dot(path_turn) < std::cos(kPathTurnAngle) * e0.norm() * path_turn.norm();
  }
};

// Optional per-step inputs. Null pointers are absent terms: without q_robot
// the robot is taken to be on the DMP (no stopping, no spatial coupling).
struct OrientationInput {
  const Quat* q_robot = nullptr;  // measured robot orientation
  const Vec3* z_c = nullptr;      // added to tau dz/dt (tau d eta/dt for Ude), (28)
  const Vec3* e_c = nullptr;      // added to tau de_Q/dt (to eta for Ude), (28)

  bool empty() const { return !q_robot && !z_c && !e_c; }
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

// The integrated state of an orientation run is a vector [p, v, g]: the
// transformation system's (p, v), and the goal's part g. The error
// formulation: p = e_Q, v = z. Ude's: p = u, Q in the Cayley chart of the
// step's start, Q = quat::cayley_point(base, u), v = eta = tau omega. While
// a run sweeps its goal, g = u_g, the goal's chart: the goal is exp(u_g / 2)
// * goal_base. While the goal filter (25) moves it, g = [t, 0, 0], the time
// since the step's start (rate 1, which either scheme carries exactly), and
// the goal is (25)'s closed form at t. Else g = 0 and the goal is goal_base.
// The bases are the system's, re-centred after each step (OrientationSystem::project).

// What the equations of a formulation see at one evaluation: the run's
// gains and the per-step inputs, with the goal and the scaled forcing term
// of the stage.
struct OrientationTerms {
  double pull = 0.0;  // gate alpha_z, the gate at the stage's phase
  double beta_z = 0.0;
  double inv_tau = 1.0;
  const Quat* goal = nullptr;     // the stage's goal
  Vec3 push;                      // S_g f(x) + z_c, the forcing of (8) and (14)
  const Vec3* e_c = nullptr;      // the input e_c of (28)
  const Quat* q_robot = nullptr;  // with spatial coupling only
  double coupling_gain = 0.0;
  const Quat* base = nullptr;     // Ude's: the base of Q's chart
  Quat goal_in_base;              // Ude's: goal conj(base)
};

// 2 log(Q_robot conj(Q)) with the robot's sign matched to Q: the robot's
// rotation from the DMP, for spatial coupling and the distance of (26), (27).
inline Vec3 robot_error(const Quat& q_robot, const Quat& q) {
  return quat::error(quat::same_hemisphere(q_robot, q), q);
}

// |robot_error(q_robot, q)|^2: the squared distance of (26), (27).
inline double robot_distance2(const Quat& q_robot, const Quat& q) {
  const double angle = quat::rotation_angle(q_robot, q);
  return angle * angle;
}

// A measured orientation finite and unit within kUnitNormTolerance, coupling
// terms bounded: the checks of an orientation input, for every orientation
// system (this one and the rhythmic one).
inline void check_orientation_input(const OrientationInput& in) {
  if (in.q_robot) quat::checked_unit(*in.q_robot, "q_robot");
  if (in.z_c) require_all_bounded(*in.z_c, "z_c");
  if (in.e_c) require_all_bounded(*in.e_c, "e_c");
}

// The sample of an error state toward `goal` (a rhythmic system's anchor):
// Q, omega and domega from e_Q, its rate edot with the goal held and eddot,
// (15), (16), (21). While the goal moves, `following`, e_Q's whole rate
// erate also follows the goal, and domega has that term's part. The fast
// path in one pass (motion_from_error), the plain one through the separate
// relations: the error formulation's and the rhythmic orientation's sample.
// (erate: any expression of it, taken only where the goal moves.)
template <class Rate>
EIGEN_ALWAYS_INLINE void write_error_sample(const Quat& goal, const Vec3& e, const Vec3& edot, const Rate& erate,
                                            const Vec3& eddot, bool following, bool plain, OrientationState& out) {
  if (plain) {
    out.q = quat::from_error(goal, e);                // (15)
    out.omega = quat::omega_from_edot(e, edot);       // (16), (21)
    out.domega = quat::domega_from_eddot(e, edot, eddot);
    if (following) out.domega += quat::domega_of_goal_follow(e, edot, Vec3(erate - edot));
  } else if (following) {
    quat::motion_from_error_following_goal(goal, e, edot, Vec3(erate), eddot, out);
  } else {
    quat::motion_from_error(goal, e, edot, eddot, out);
  }
}

// The rate of the robot-to-DMP distance of (26), (27) and the change of tau
// under (27), for an orientation system (the discrete and the rhythmic one).
struct OrientationDistanceRate {
  // d/dt |2 log(Q_robot conj(Q))|^2 at the sample, Q_robot held: -2 e_robot .
  // omega (J_r^-T(e) e = e); 0 without a robot orientation.
  double distance2_rate(const OrientationInput& in, const Modulation&, const OrientationState& sample) const {
    return in.q_robot ? -2.0 * robot_error(*in.q_robot, sample.q).dot(sample.omega) : 0.0;
  }
  // omega = (...) / tau in both formulations, so domega loses rate omega
  // (rate = tau' / tau).
  static void add_tau_change(double rate, OrientationState& sample) { sample.domega -= rate * sample.omega; }
};

// Ude's formulation (8): tau d eta/dt = alpha_z (beta_z 2 log(Qg conj(Q)) - eta) + push,
// omega = (eta + e_c) / tau, Q = c(u) * base in the Cayley chart of the step's
// start. Qg conj(Q) = goal_in_base conj(c(u)), goal_in_base = Qg conj(base),
// where log takes [1, -u / 2] for conj(c(u)): it depends on its argument's
// direction only.
struct UdeEquations {
  // At u = 0 (a chart just re-centred: the sample, Euler's every stage) Q is the base.
  static Quat orientation(const Vec3& u, const Quat& base) { return quat::is_zero(u) ? base : quat::cayley_point(base, u); }
  // Writes du/dt, d eta/dt and omega.
  template <class Out>
  EIGEN_ALWAYS_INLINE static void derivative(const Vec3& u, const Vec3& eta, const OrientationTerms& t, Out& out, Vec3& omega) {
    const Quat& d = t.goal_in_base;
    const Vec3 e = 2.0 * quat::log(quat::is_zero(u) ? d : Quat(quat::mul(d, Quat(1.0, -0.5 * u[0], -0.5 * u[1], -0.5 * u[2]))));
    out.template segment<3>(3) = (t.pull * (t.beta_z * e - eta) + t.push) * t.inv_tau;  // (8)
    omega = eta;
    if (t.e_c) omega += *t.e_c;
    if (t.q_robot) {
      const Quat q = orientation(u, *t.base);
      omega += t.coupling_gain * robot_error(*t.q_robot, q);
    }
    omega *= t.inv_tau;
    out.template head<3>() = quat::is_zero(u) ? omega : quat::cayley_rate(u, omega);
  }
  // How u follows a goal turning with omega_g: not at all (Q is integrated itself).
  template <class Out>
  static void follow_goal(const Vec3&, const Vec3&, Out&) {}
};

// The error formulation (14), (28): tau dz/dt = -alpha_z (beta_z e_Q + z) + push,
// tau de_Q/dt = z + e_C, e_C = e_c (+ k (e_Q,robot - e_Q) under spatial coupling).
struct ErrorEquations {
  static Quat orientation(const Vec3& e, const Quat& goal) { return quat::from_error(goal, e); }
  // Writes de_Q/dt, dz/dt, and edot = de_Q/dt with the goal held.
  template <class Out>
  EIGEN_ALWAYS_INLINE static void derivative(const Vec3& e, const Vec3& z, const OrientationTerms& t, Out& out, Vec3& edot) {
    out.template segment<3>(3) = (-t.pull * (t.beta_z * e + z) + t.push) * t.inv_tau;  // (14), (28)
    edot = z;
    if (t.e_c) edot += *t.e_c;
    if (t.q_robot) {
      const Vec3 e_robot = quat::error_near(*t.goal, quat::same_hemisphere(*t.q_robot, orientation(e, *t.goal)), e);
      edot += t.coupling_gain * (e_robot - e);
    }
    edot *= t.inv_tau;
    out.template head<3>() = edot;
  }
  // How e_Q follows a goal turning with omega_g, Q held (the rate of the left chart).
  template <class Out>
  static void follow_goal(const Vec3& e, const Vec3& goal_rate, Out& out) {
    out.template head<3>() += quat::left_jacobian_inverse(e, goal_rate);
  }
};

class OrientationSystem
    : public SystemTypes<OrientationModel, OrientationStart, Quat, OrientationInput, OrientationSample,
                         OrientationTrajectory>,
      public SampleFit<OrientationSystem, OrientationDemo, QuatStack, Vec3Stack>,
      public OrientationDistanceRate {
 public:
  // The integrated state [p, v, g] (above).
  static constexpr int kStateSize = 9;
  static Eigen::Index state_size() { return kStateSize; }

  explicit OrientationSystem(int n_kernels = kDefaultKernels, const Gains& gains = Gains{},
                             Formulation formulation = Formulation::Error, LinearGate gate = LinearGate::None) {
    gains.validate();
    basis_ = GaussianBasis(n_kernels, gains.alpha_x);
    model_.formulation = formulation;
    model_.gains = gains;
    model_.gate = gate;
    model_.n_kernels = n_kernels;
  }

  // fit() (SampleFit, learning.hpp) learns the forcing term from one demo or
  // several. Each demo: t (N), q (N, 4) unit quaternions [w, x, y, z]
  // (normalised and made sign-continuous here); omega, domega base-frame
  // (N, 3), or absent to estimate them (demo_samples.hpp: angular_velocity,
  // then gradient for domega). With several demos (different starts, goals,
  // durations) one forcing term is fitted to all, each in its own normalised
  // space (learning.hpp); the model's start, goal, duration and initial
  // velocity are the first demo's.
  //
  // The error formulation follows motions that turn more than once relative
  // to the goal: e_Q is unwrapped past 2 pi along the demo (backwards from
  // its goal, where e_Q = 0), and model.e0 keeps the start's turns. Where
  // |e_Q| nears 2 pi k, (22) is singular and the rates of e_Q are taken from
  // its samples instead (kTurnShellBand). Ude's (8) acts on the principal
  // 2 log(Qg conj(Q)), which jumps at |e_Q| = 2 pi: a demo that reaches a full
  // turn is refused.
  //
  // Its two halves: the demos checked and their forcing targets; then the
  // model from the weights learnt from them (and Ude's check of its own run).

  // Where a demo starts and ends (the model of a single-demo fit).
  struct DemoStart {
    double tau = 1.0;
    Quat q0, goal;
    Vec3 e0, path_turn, omega0;
  };
  struct Plan {
    std::vector<ForcingTargets> targets;
    std::vector<DemoStart> starts;
  };
  Plan plan_fit(const std::vector<OrientationDemo>& demos, const FitOptions& options) const {
    options.validate();
    check_demo_count(demos);
    Plan plan;
    plan.targets.resize(demos.size());
    plan.starts.resize(demos.size());
    for (size_t i = 0; i < demos.size(); ++i)
      plan.targets[i] = for_demo(i, demos.size(), [&] { return forcing_targets(demos[i], options, plan.starts[i]); });
    return plan;
  }
  void finish_fit(const std::vector<OrientationDemo>& demos, const Plan& plan, Eigen::MatrixXd weights,
                  const Eigen::Matrix<bool, Eigen::Dynamic, 1>& scaled, const FitOptions& options) {
    const std::vector<DemoStart>& starts = plan.starts;
    OrientationModel m = model_;
    m.weights = std::move(weights);
    require_all_finite(m.weights, "q");
    m.scaled = scaled;
    const DemoStart& first = starts.front();
    m.tau = first.tau;
    m.q0 = first.q0;
    m.goal = first.goal;
    m.e0 = first.e0;
    m.path_turn = first.path_turn;
    m.omega0 = first.omega0;
    commit(m);
    if (ude() && std::isfinite(options.ude_max_deviation))
      for (size_t i = 0; i < demos.size(); ++i)
        for_demo(i, demos.size(), [&] { return check_ude_run(demos[i], starts[i], options.ude_max_deviation); });
  }

  // Restores a trained model (as saved); throws on an inconsistent one.
  void set_model(const OrientationModel& m) {
    GaussianBasis basis(m.n_kernels, m.gains.alpha_x);
    check_trained_part(m.gains, m.n_kernels, m.weights, 3, m.tau);
    OrientationModel checked = m;
    checked.q0 = quat::checked_unit(m.q0, "q0");
    checked.goal = quat::checked_unit(m.goal, "goal");
    require_all_bounded(m.omega0, "omega0");
    require_all_finite(m.e0, "e0");
    require_all_bounded(m.path_turn, "path_turn");
    if (!((quat::from_error(checked.goal, m.e0) - checked.q0).norm() <= kStartErrorTolerance))
      fail("e0", "does not turn goal into q0 (exp(-e0 / 2) * goal must equal q0)");
    if (m.formulation == Formulation::Ude && !(m.e0.norm() < 2.0 * kPi - kFullTurnTolerance))
      fail("e0", "is a full turn or more, which the classic formulation (8) cannot follow");
    basis_ = basis;
    commit(checked);
  }

  const OrientationModel& model() const { return model_; }
  const GaussianBasis& basis() const { return basis_; }

  void set_step_path(StepPath path) {
    forcing_.use_table(path == StepPath::Fast);
    memo_.resize(3);
    plain_ = path == StepPath::Plain;
  }
  double trained_tau() const { return model_.tau; }
  double alpha_x() const { return model_.gains.alpha_x; }
  bool ude() const { return model_.formulation == Formulation::Ude; }

  void require_trained() const {
    require(model_.trained(), "dmp", "is not trained: call fit() first");
  }

  // Starts a run in `s`: unset fields take the trained values, a given q0 is
  // moved to the trained start's hemisphere. A new start or goal is reached
  // by the turn quat::lift_toward_goal picks (the demo's whole turns and the
  // goal's rotation, never an extra turn); with align_goal false, by the lift
  // of the goal as given nearest the demo's turns. A demo whose turns are in
  // its path (OrientationModel::turns_in_path) runs its own e_Q path instead,
  // from its goal carried to the new start, exp(e0 / 2) q0, which sweeps to
  // the new goal (sweep_toward) with the run's progress. Every check comes
  // before any change.
  template <class State>
  void start(const OrientationStart& start, double tau, State&& s) {
    require_trained();
    const Quat q0 = start.q0 ? quat::same_hemisphere(quat::checked_unit(*start.q0, "q0"), model_.q0) : model_.q0;
    Quat goal = start.goal ? quat::checked_unit(*start.goal, "goal") : model_.goal;
    Vec3 e0 = model_.e0;
    Quat goal_base = goal;
    Vec3 sweep = Vec3::Zero();
    if ((start.goal || start.q0) && turns_in_path_) {
      goal_base = (q0.array() == model_.q0.array()).all() ? model_.goal : Quat(quat::mul(quat::exp(0.5 * e0), q0));
      sweep = sweep_toward(goal, goal_base, model_.path_turn, start.align_goal);
      goal = quat::same_hemisphere(goal, quat::mul(quat::exp(0.5 * sweep), goal_base));
      require(sweep.isZero(0.0) || via_.points().empty(), "via_points",
              "cannot be planned for a run that sweeps its goal (a demo whose turns are in its path, to a new start "
              "or goal): set_via_points([]) first, or run from the trained start to the trained goal");
    } else if (start.goal || start.q0) {
      if (start.align_goal) {
        const quat::GoalLift lift = lifted(goal, q0);
        goal = lift.goal;
        e0 = lift.error;
      } else {
        e0 = start_error(goal, q0);
      }
      goal_base = goal;
    }
    Vec3 omega0 = Vec3::Zero();
    if (start.omega0) {
      require(!start.demo_velocity, "omega0", "cannot be given with demo_velocity");
      require_all_bounded(*start.omega0, "omega0");
      omega0 = *start.omega0;
    }
    if (start.demo_velocity) omega0 = scaled_demo_velocity(e0, tau);
    if (!cones_.empty()) {
      cones_.check_start(q0);
      cones_.check_goal(goal);
    }
    Vec3 z = Vec3::Zero();
    if (!ude() && !omega0.isZero(0.0)) {
      // At rest z = 0 exactly, also where (22) is singular (|e_Q| = 2 pi k):
      // there J_r^-1 is unbounded across the turn's axis, and z with it.
      z = tau * quat::edot_at(e0, omega0);
      require(all_bounded(z), "omega0",
              "cannot be expressed at this start: |e_Q| is a whole number of turns (to rounding), where e_Q "
              "would need an unbounded rate for an omega across the turn's axis");
    }
    align_goal_ = start.align_goal;
    q0_ = q0;
    goal_target_ = goal;
    cones_.aim(goal);
    filter_gain_ = 0.0;
    filter_stage_.t = 0.0;
    sweep_ = GoalSweep{sweep};
    sweeping_ = sweep.norm() > kSweepTolerance;
    if (!sweeping_) goal_base = goal;
    sweep_velocity_.setZero();
    e0_ = e0;
    scale_ = scale_toward(e0_);
    memo_.rewind();
    velocity_ = ude() ? omega0 : Vec3(z / tau);
    base_ = q0;
    goal_base_ = goal_base;
    robot_product_on_ = false;  // of the last run's goal, until the next step's prepare()
    rebase();
    s.setZero();
    if (ude()) {
      s.template segment<3>(3) = tau * omega0;
    } else {
      s.template head<3>() = e0;
      s.template segment<3>(3) = z;
    }
    via_.apply(via_change(via_.points(), via_.index(), tau, 1.0, s), basis_, model_.weights, forcing_);
    memo_.rewind();
  }

  // Via-points (via_points.hpp) of the error formulation: the current run
  // passes their orientations from its current state (phase x), and every
  // later run from its start; an empty list restores the trained forcing
  // term. A point's time is that of the run not slowed. Each target's e_Q is
  // the lift nearest the run's own e_Q there (its turns are kept).
  template <class State>
  void set_via_points(const std::vector<ViaPoint>& points, double tau, double x, const State& s) {
    const std::vector<size_t> index = whole_list(points.size());
    const std::vector<ViaPoint> checked = checked_via_points(points, index);
    keep_via_points(checked, index, via_change(checked, index, tau, x, s));
  }
  const std::vector<ViaPoint>& via_points() const { return via_.points(); }

  // The parts of set_via_points (PositionSystem's). The points checked,
  // their orientations normalised.
  std::vector<ViaPoint> checked_via_points(const std::vector<ViaPoint>& points, const std::vector<size_t>& index) const {
    require_trained();
    if (!points.empty() && ude())
      fail("via_points", "need formulation='error': the classic formulation (8) is not linear in its weights (its "
                         "state lives on S^3), so no least change of them passes a via-point");
    std::vector<ViaPoint> checked = points;
    for (size_t i = 0; i < points.size(); ++i) {
      const std::string name = "via_points[" + std::to_string(index[i]) + "]";
      if (!points[i].q) fail((name + ".q").c_str(), "is needed: an orientation DMP passes orientations");
      if (points[i].y) fail((name + ".y").c_str(), "must be absent: an orientation DMP has no position");
      checked[i].q = quat::checked_unit(*points[i].q, (name + ".q").c_str());
    }
    return checked;
  }
  template <class State>
  Eigen::MatrixXd via_change(const std::vector<ViaPoint>& points, const std::vector<size_t>& index, double tau,
                             double x, const State& s) const {
    if (points.empty()) return {};
    require(!sweeping_, "via_points",
            "cannot be planned while the run sweeps its goal (a demo whose turns are in its path, to a new start "
            "or goal): set them once it has arrived");
    require(!goal_moves(), "via_points",
            "cannot be planned while the goal filter moves the goal: set them once it has arrived");
    return plan_via_points(points, index, tau, x, basis_, model_.gains, model_.gate, model_.weights,
                           Eigen::VectorXd(scale_), Eigen::VectorXd(s.template head<3>()),
                           Eigen::VectorXd(s.template segment<3>(3)), "q",
                           [&](size_t i, const Eigen::VectorXd& predicted) {
                             return Eigen::VectorXd(quat::error_near(goal_base_, *points[i].q, Vec3(predicted)));
                           });
  }
  void keep_via_points(const std::vector<ViaPoint>& points, const std::vector<size_t>& index,
                       const Eigen::MatrixXd& change) {
    via_.keep(points, index);
    via_.apply(change, basis_, model_.weights, forcing_);
    memo_.rewind();
  }

  // S_g of section 2 for a run from the trained start to `goal` (reached as
  // start() reaches it): per component e'_0,k / e_0,k, and unscaled_factor
  // for a component the degenerate-scaling policy leaves unscaled (options.hpp);
  // 1 for a demo whose turns are in its path (its runs sweep the goal instead).
  Vec3 goal_scale(const Quat& goal_in) const {
    require_trained();
    const Quat goal = quat::checked_unit(goal_in, "goal");
    return scale_toward(lifted(goal, model_.q0).error).cwiseQuotient(scale_toward(model_.e0));
  }

  // The demo's initial angular velocity for a run with start error e0 and
  // this tau: in error coordinates de_Q/dt scales by S_g (per
  // component, unscaled_factor where unscaled) and by tau_trained / tau, then back to
  // omega at the run's start.
  Vec3 scaled_demo_velocity(const Vec3& e0, double tau) const {
    if (model_.omega0.isZero(0.0)) return Vec3::Zero();
    const Vec3 edot_demo = quat::edot_at(model_.e0, model_.omega0);
    const Vec3 edot = scale_toward(e0).cwiseQuotient(scale_toward(model_.e0)).cwiseProduct(edot_demo) * (model_.tau / tau);
    const Vec3 omega = quat::omega_from_edot(e0, edot);
    return omega.allFinite() ? omega : Vec3::Zero();
  }

  void check(const OrientationInput& in) const { check_orientation_input(in); }
  // Once a step, after check(in): in the error formulation, a step that
  // starts with its goal still keeps it still, and the distance of (26), (27)
  // takes Q_robot conj(Qg) at each of its stages (distance2).
  void prepare(const OrientationInput& in) {
    if (!in.q_robot) return;  // distance2 is 0
    robot_product_on_ = !ude() && !goal_moves();
    if (robot_product_on_) robot_from_goal_ = quat::left_product_matrix(quat::mul(*in.q_robot, quat::conj(goal_base_)));
  }

  // A new goal: at once (filter_gain == 0), or through the goal filter (25);
  // moved to the hemisphere of the run's goal unless the run's align_goal is
  // off, so that the goal moves by its shortest rotation and the run keeps
  // its turns.
  // At once, Q and omega stay as they are: the error formulation re-expresses
  // e_Q and z = tau de_Q/dt - e_C in the new goal (Ude's eta = tau omega is
  // kept as it is). A sweep in progress ends where it is (end_sweep). A
  // demo whose turns are in its path sweeps its goal through the filter's
  // change instead (GoalSweep::Law::Settling): the goal filter (25) holds Q
  // while e_Q follows the goal, which near the turn shells swings e_Q fast.
  // (Not once the run's phase nears its floor, where the sweep's progress
  // would stop: there the run is at its goal, far from the shells.)
  template <class State>
  void set_goal(const Quat& goal_in, double filter_gain, State&& s) {
    Quat goal = quat::checked_unit(goal_in, "goal");
    if (align_goal_) goal = quat::same_hemisphere(goal, goal_base_);
    if (!cones_.empty()) cones_.check_goal(goal);
    if (sweeping_) end_sweep(s);
    robot_product_on_ = false;  // of the old goal, until the next step's prepare()
    goal_target_ = goal;
    cones_.aim(goal);
    const double progress = progress_of(last_x_);
    if (turns_in_path_ && filter_gain > 0.0 && progress + GoalSweep::kSettled / (filter_gain * tau_) < progress_of(kPhaseFloor)) {
      // The filter's pace, from rest, carrying Q (GoalSweep::Law::Settling).
      const Vec3 turn = quat::error(goal, goal_base_);
      sweep_ = GoalSweep{turn, GoalSweep::Law::Settling, progress, filter_gain * tau_};
      sweeping_ = turn.norm() > kSweepTolerance;
      if (!sweeping_) goal_target_ = goal_base_;
      return;
    }
    filter_gain_ = filter_gain;
    if (filter_gain == 0.0)
      move_goal_to(goal, s);
    else
      goal_offset_ = quat::error(goal, goal_base_);
    filter_stage_.t = 0.0;  // of the old turn
  }

  // ds/dt at s, phase x, this stage's tau and phase rate: [dp/dt, dv/dt,
  // dg/dt]. While the goal filter moves the goal, the goal turns with (25),
  // omega_g = alpha_g 2 log(Qg_new conj(Qg)) (FilterStage), S_g follows it,
  // and the error formulation's e_Q follows the goal at the held Q
  // (left_jacobian_inverse), so that omega stays continuous. While a run
  // sweeps its goal (start()), the goal turns with sweep_rate() and carries
  // Q: e_Q keeps the demo's path.
  //
  // A stage whose goal holds still, without cones or spatial coupling (a
  // plain run's), is derivative_of compiled without those terms; a stage
  // with them runs it out of line with every term: their calls (the cones',
  // the moving goal's) made every stage keep its values in memory across
  // them, about a tenth of a plain step (docs/performance.md).
  template <class State, class Out>
  EIGEN_ALWAYS_INLINE void derivative(const State& s, double x, const Timing& timing, const Modulation& m, const OrientationInput& in, Out&& out) {
    if (goal_moves() || !cones_.empty() || (m.coupling == Coupling::Spatial && in.q_robot))
      derivative_with_every_term(s, x, timing, m, in, out);
    else if (ude())
      derivative_of<UdeEquations, false>(s, x, timing, m, in, out);
    else
      derivative_of<ErrorEquations, false>(s, x, timing, m, in, out);
  }

  // Semi-implicit Euler's kick (integrator.hpp): tau dp/dt = v + c, so p
  // moves with the v reached after h. Ude's step from u = 0 then turns Q by
  // exp(h omega / 2), the paper's (33): u takes that turn's Cayley coordinates.
  template <class Tangent>
  void kick(Tangent&& v, double h, double tau) const {
    v.template head<3>() += (h / tau) * v.template segment<3>(3);
    if (ude()) v.template head<3>() *= quat::cayley_ratio(h * h * v.template head<3>().squaredNorm());
  }

  // After a step: the charts re-centred; the goal filter's S_g and start
  // error follow the goal, and within 1e-12 rad of its target the goal is
  // set to it and the filter ends; a sweep ends once its progress is whole.
  template <class State>
  void project(State&& s) {
    if (sweeping_)
      sweep_on(s);
    else if (goal_moves())
      follow_goal(s);
    if (ude()) {
      base_ = quat::renormalized(quat::cayley_point(base_, s.template head<3>()));
      s.template head<3>().setZero();
      rebase();
    }
  }

  // The sample at s from the tangent `k` of its last derivative(), its
  // inputs held (as over a step): under spatial coupling the coupling term's
  // own rate is part of the acceleration.
  template <class State, class Tangent>
  void write(const State& s, const Tangent& k, OrientationState& out) {
    Vec3 rate = k.template segment<3>(3) / tau_;
    if (ude()) {
      // A sample's state is re-centred (project, start): u = 0 and Q is the base.
      eigen_assert(quat::is_zero(s.template head<3>()));
      out.q = base_;
      out.omega = velocity_;
      out.domega = rate;
      if (coupling_gain_ != 0.0) {  // d/dt 2 log(Q_robot conj(Q)) = -J_r^-1 omega, Q_robot held
        const Vec3 e_robot = robot_error(q_robot_, out.q);
        out.domega -= (coupling_gain_ / tau_) * quat::left_jacobian_inverse(-e_robot, velocity_);
      }
    } else {
      if (coupling_gain_ != 0.0) rate -= (coupling_gain_ / tau_) * velocity_;  // e_Q,robot held
      const bool moving = goal_moves();
      const Quat goal = goal_of(s);
      const Vec3 e = s.template head<3>();
      // e_Q follows the filter's goal at k's head.
      write_error_sample(goal, e, velocity_, k.template head<3>(), rate, moving && !sweeping_, plain_, out);
      if (sweeping_) add_sweep(k.template tail<3>(), goal, out);
    }
  }

  // The accelerations an acceleration limit bounds (shaping.hpp), of a sample.
  static double linear_acceleration(const OrientationState&) { return 0.0; }
  static double angular_acceleration(const OrientationState& s) { return s.domega.norm(); }

  // Every value finite: their sum is (a NaN or an infinity carries through
  // it; only values near 1e308, diverged anyway, overflow it).
  static bool finite(const OrientationState& s) {
    return std::isfinite(s.q.sum() + s.omega.sum() + s.domega.sum());
  }

  bool goal_moves() const { return filter_gain_ > 0.0 || sweeping_; }

  // The fastest rate of the system (1/s), for the substep rule.
  double fastest_rate(double tau, const Modulation& m, const OrientationInput& in) const {
    const double coupling = m.coupling == Coupling::Spatial && in.q_robot ? m.coupling_gain : 0.0;
    // A cone's rate at the last derivative, in units of the accuracy rule's
    // step ratio (as an obstacle's, PositionSystem::fastest_rate).
    const double cone = cone_rate_ * (kMaxStepRatio / kBarrierStepRatio);
    const double sweep = sweeping_ ? sweep_.rate(sweep_pace_) : 0.0;
    return std::max({std::max({model_.gains.stiffest_rate(), coupling, cone}) / tau, filter_gain_, sweep});
  }

  // The cones of the run (shaping.hpp): replaced at once; the current
  // orientation and the goal must lie inside every one.
  template <class State>
  void set_cones(const std::vector<OrientationCone>& cones, const State& s) {
    require_trained();
    if (cones.empty()) {
      cones_ = ConeSet{};
      cone_rate_ = 0.0;
      return;
    }
    cones_.set(cones, orientation(s), goal_target_, model_.gains.alpha_z * model_.gains.beta_z);
  }
  const ConeSet& cones() const { return cones_; }

  // The tau at which |omega| keeps its limit, from the last derivative at
  // tau (shaping.hpp; omega scales with tau / tau').
  template <class State, class Tangent>
  double limited_tau(const State& s, const Tangent& k, double tau, const MotionLimits& limits) const {
    if (!std::isfinite(limits.max_angular_velocity)) return 0.0;
    const Vec3 e = s.template head<3>();
    Vec3 omega = ude() ? velocity_ : quat::omega_from_edot(e, velocity_);
    if (sweeping_) omega += quat::to_rotation_matrix(quat::exp(-0.5 * e)) * Vec3(k.template tail<3>());
    return tau_for_velocity(omega.norm(), tau, limits.max_angular_velocity);
  }

  // |2 log(Q_robot conj(Q))|^2 at s, 0 without a robot orientation; within
  // a step that prepare() found with its goal still, from that step's
  // Q_robot conj(Qg).
  template <class State>
  EIGEN_ALWAYS_INLINE double distance2(const State& s, const OrientationInput& in, const Modulation&) const {
    if (!in.q_robot) return 0.0;
    if (robot_product_on_) return distance2_from_goal(s.template head<3>());
    return robot_distance2(*in.q_robot, orientation(s));
  }
  // Q_robot conj(Q) = Q_robot conj(Qg) exp(e_Q / 2) by (15): one product a
  // stage. Out of line, as the stage's other calls.
  EIGEN_DONT_INLINE double distance2_from_goal(const Vec3& e) const {
    const double angle = quat::rotation_angle(Quat(robot_from_goal_ * quat::exp(0.5 * e)));
    return angle * angle;
  }

  template <class State>
  Quat orientation(const State& s) const {
    return ude() ? UdeEquations::orientation(s.template head<3>(), base_)
                 : ErrorEquations::orientation(s.template head<3>(), goal_of(s));
  }
  template <class State>
  Quat goal(const State& s) const { return goal_of(s); }
  const Quat& goal_target() const { return goal_target_; }
  const Quat& q0() const { return q0_; }
  // e_Q = 2 log(Qg conj(Q)) at s, for either formulation (unwrapped in the error formulation's).
  template <class State>
  Vec3 error(const State& s) const {
    return ude() ? quat::error(goal_of(s), orientation(s)) : Vec3(s.template head<3>());
  }

 private:

  // derivative() with the goal filter's, the sweep's, the cones' and spatial
  // coupling's terms (the blocks are taken by value: views of the state).
  template <class State, class Out>
  EIGEN_DONT_INLINE void derivative_with_every_term(State s, double x, const Timing& timing, const Modulation& m, const OrientationInput& in, Out out) {
    if (ude())
      derivative_of<UdeEquations, true>(s, x, timing, m, in, out);
    else
      derivative_of<ErrorEquations, true>(s, x, timing, m, in, out);
  }

  // derivative() in one formulation; without kEveryTerm, for a stage whose
  // goal holds still, without cones and spatial coupling.
  template <class Equations, bool kEveryTerm, class State, class Out>
  EIGEN_ALWAYS_INLINE void derivative_of(const State& s, double x, const Timing& timing, const Modulation& m, const OrientationInput& in, Out& out) {
    const double tau = timing.tau;
    const bool moving = kEveryTerm && goal_moves();
    // The goal filter's stage at this stage's time; none at t = 0, where the goal is its base.
    const FilterStage* stage = moving && !sweeping_ && step_time(s) != 0.0 ? &filter_stage_at(step_time(s)) : nullptr;
    const Quat goal = stage ? stage->goal : moving ? goal_of(s) : goal_base_;
    last_x_ = x;
    OrientationTerms t;
    t.pull = gate_value(model_.gate, x) * model_.gains.alpha_z;
    t.beta_z = model_.gains.beta_z;
    t.inv_tau = 1.0 / tau;
    t.goal = &goal;
    const Vec3& f = memo_.at(forcing_, x);
    // At the goal's base its S_g is scale_ (set with goal_base_).
    t.push = (stage ? stage->scale : scale_).cwiseProduct(f);
    if (in.z_c) t.push += *in.z_c;
    if (kEveryTerm && !cones_.empty()) add_cones<Equations>(s, goal, t.push);
    t.e_c = in.e_c;
    if (kEveryTerm && m.coupling == Coupling::Spatial && in.q_robot) {
      t.q_robot = in.q_robot;
      t.coupling_gain = m.coupling_gain;
    }
    if constexpr (std::is_same_v<Equations, UdeEquations>) {
      t.base = &base_;
      t.goal_in_base = moving ? Quat(quat::mul(goal, quat::conj(base_))) : goal_in_base_;
    }
    const Vec3 p = s.template head<3>(), v = s.template segment<3>(3);
    Vec3 velocity;  // a local: a member would be reloaded after every store to `out`
    Equations::derivative(p, v, t, out, velocity);
    velocity_ = velocity;
    tau_ = tau;
    coupling_gain_ = t.coupling_gain;
    if (t.q_robot) q_robot_ = *t.q_robot;
    if (!moving) {
      out.template tail<3>().setZero();
      return;
    }
    if (sweeping_) {
      out.template tail<3>() = sweep_rate(x, timing);
      return;
    }
    out.template tail<3>() = Vec3::UnitX();  // the step's clock
    // (25) at t = 0: omega_g = alpha_g d.
    Equations::follow_goal(p, stage ? stage->goal_rate : Vec3(filter_gain_ * goal_offset_), out);
  }


  // The cones' torque (shaping.hpp) at the stage's orientation, in tau^2
  // domega/dt (Ude's push) or its e_Q (the error formulation's push:
  // tau^2 d2e_Q/dt^2 = the torque's de_Q/dt, (22), as e_Q's rate of omega).
  template <class Equations, class State>
  void add_cones(const State& s, const Quat& goal, Vec3& push) {
    const Vec3 p = s.template head<3>();
    const Quat q = std::is_same_v<Equations, UdeEquations> ? UdeEquations::orientation(p, base_)
                                                            : ErrorEquations::orientation(p, goal);
    Vec3 torque = Vec3::Zero();
    cone_rate_ = std::sqrt(cones_.add_torque(q, torque));
    if (quat::is_zero(torque)) return;
    if constexpr (std::is_same_v<Equations, UdeEquations>)
      push += torque;
    else
      push += quat::edot_at(p, torque);
  }

  // The goal filter (25) at time t of a step, in closed form: the goal turns
  // about the fixed axis of the turn d left at the step's start (goal_offset_),
  // 2 log(Qg_new conj(Qg(t))) = exp(-alpha_g t) d, so Qg(t) = exp((1 -
  // exp(-alpha_g t)) d / 2) goal_base and omega_g(t) = alpha_g exp(-alpha_g t)
  // d; with the run's start error toward Qg(t) and its S_g. Kept for the
  // next stage at the same t (Runge-Kutta's two middle stages, its last
  // stage and the step's end); t = 0 is the goal's base, never kept.
  struct FilterStage {
    double t = 0.0;
    double decay = 1.0;  // exp(-alpha_g t)
    Quat goal;
    Vec3 e0, scale, goal_rate;
  };
  const FilterStage& filter_stage_at(double t) const {
    if (t != filter_stage_.t) {
      const double turned = -std::expm1(-filter_gain_ * t);  // 1 - exp(-alpha_g t), exact for small t
      filter_stage_.t = t;
      filter_stage_.decay = 1.0 - turned;
      filter_stage_.goal = quat::chart_point(goal_base_, turned * goal_offset_);
      filter_stage_.e0 = start_error_near(filter_stage_.goal);
      filter_stage_.scale = scale_toward(filter_stage_.e0);
      filter_stage_.goal_rate = (filter_gain_ * filter_stage_.decay) * goal_offset_;
    }
    return filter_stage_;
  }
  // The time since the step's start, while the goal filter runs (above).
  template <class State>
  static double step_time(const State& s) { return s[kStateSize - 3]; }

  // The goal filter's goal re-centred after a step (project): the step's end
  // is the stage at its whole time.
  template <class State>
  void follow_goal(State&& s) {
    const FilterStage end = filter_stage_at(step_time(s));
    filter_stage_.t = 0.0;  // of this base
    goal_base_ = quat::renormalized(end.goal);
    goal_offset_ *= end.decay;  // the turn left
    s.template tail<3>().setZero();
    if (goal_offset_.squaredNorm() < 1e-24) {
      filter_gain_ = 0.0;
      move_goal_to(goal_target_, s);
      return;
    }
    e0_ = end.e0;
    scale_ = end.scale;
  }

  // The run's progress p = ln(1/x) / alpha_x at phase x (GoalSweep).
  double progress_of(double x) const { return std::log(1.0 / x) / model_.gains.alpha_x; }

  // The goal's rate while the run sweeps it: sigma'(p) dp/dt times the turn
  // (GoalSweep), dp/dt = the phase's rate / alpha_x.
  Vec3 sweep_rate(double x, const Timing& timing) {
    sweep_progress_ = progress_of(x);
    sweep_pace_ = timing.phase_rate / model_.gains.alpha_x;
    sweep_velocity_ = (sweep_.pace(sweep_progress_).first * sweep_pace_) * sweep_.turn;
    return sweep_velocity_;
  }

  // The sample of a sweeping run, Q = A G with A = exp(-e_Q / 2) and the goal
  // G turning with omega_g (base frame): omega = omega_A + R_A omega_g and
  // domega = domega_A + R_A domega_g + omega_A x R_A omega_g, domega_g =
  // sigma''(p) (dp/dt)^2 times the sweep. Under phase stopping (26) the
  // change of dp/dt itself is left out (it moves with the robot's lag).
  void add_sweep(const Vec3& goal_rate, const Quat& goal, OrientationState& out) const {
    const Mat3 carry = quat::to_rotation_matrix(quat::mul(out.q, quat::conj(goal)));
    const Vec3 carried = carry * goal_rate;
    const double bend = sweep_.pace(sweep_progress_).second * sweep_pace_ * sweep_pace_;
    out.domega += carry * Vec3(bend * sweep_.turn) + out.omega.cross(carried);
    out.omega += carried;
  }

  // The swept goal re-centred after a step (project); the sweep ends at the
  // target once its progress is whole.
  template <class State>
  void sweep_on(State&& s) {
    goal_base_ = quat::renormalized(goal_of(s));
    s.template tail<3>().setZero();
    if (!sweep_.done(sweep_progress_)) return;
    goal_base_ = goal_target_;
    sweeping_ = false;
  }

  // Ends a sweep where it is (set_goal): the goal stays where it has turned
  // to and z takes over its turning, so that omega is kept.
  template <class State>
  void end_sweep(State&& s) {
    const Quat goal = quat::renormalized(goal_of(s));
    const Vec3 e = s.template head<3>();
    const Quat q = ErrorEquations::orientation(e, goal);
    const Vec3 omega = quat::omega_from_edot(e, velocity_) +
                       quat::to_rotation_matrix(quat::mul(q, quat::conj(goal))) * sweep_velocity_;
    goal_base_ = goal;
    s.template tail<3>().setZero();
    sweeping_ = false;
    keep_omega(omega, s);
  }

  // Ude's goal_in_base_ after a change of either base.
  void rebase() { goal_in_base_ = quat::mul(goal_base_, quat::conj(base_)); }

  // The goal at s (the state's goal part g, above).
  template <class State>
  Quat goal_of(const State& s) const {
    if (sweeping_) return quat::chart_point(goal_base_, s.template tail<3>());
    return filter_gain_ > 0.0 && step_time(s) != 0.0 ? filter_stage_at(step_time(s)).goal : goal_base_;
  }

  // Moves the goal at once, Q and omega held (set_goal).
  template <class State>
  void move_goal_to(const Quat& goal, State&& s) {
    if (ude()) {
      goal_base_ = goal;
      s.template tail<3>().setZero();
      e0_ = quat::error(goal, q0_);
      scale_ = scale_toward(e0_);
      rebase();
      return;
    }
    const Vec3 e = s.template head<3>();
    const Quat q = ErrorEquations::orientation(e, goal_of(s));
    const Vec3 omega = quat::omega_from_edot(e, velocity_);
    goal_base_ = goal;
    s.template tail<3>().setZero();
    // The lifts nearest the old ones: whole turns are kept across the switch.
    e0_ = quat::error_near(goal, q0_, e0_);
    scale_ = scale_toward(e0_);
    s.template head<3>() = quat::error_near(goal, q, e);
    keep_omega(omega, s);
  }

  // z re-expressed after a change of the goal's base (move_goal_to,
  // end_sweep), so that the run at Q keeps omega: z = tau de_Q/dt - e_C, the
  // e_C of the last derivative() kept.
  template <class State>
  void keep_omega(const Vec3& omega, State&& s) {
    if (omega.isZero(0.0)) return;
    const Vec3 coupling = tau_ * velocity_ - Vec3(s.template segment<3>(3));
    const Vec3 z_new = tau_ * quat::edot_at(s.template head<3>(), omega) - coupling;
    if (all_bounded(z_new)) s.template segment<3>(3) = z_new;  // on a shell |e_Q| = 2 pi k, where (22) is singular, z is kept
    velocity_ = (Vec3(s.template segment<3>(3)) + coupling) / tau_;
  }

  // The e_Q of a run's start: with the demo's whole turns (model.e0) in the
  // error formulation; principal for Ude.
  Vec3 start_error(const Quat& goal, const Quat& q0) const {
    return ude() ? quat::error(goal, q0) : quat::error_with_turns(goal, q0, model_.e0);
  }
  // The run's start error toward a goal that moved a little (the goal filter).
  Vec3 start_error_near(const Quat& goal) const {
    return ude() ? quat::error(goal, q0_) : quat::error_near(goal, q0_, e0_);
  }

  // A run's goal (with the sign for its turn) and start error from q0 to a
  // goal given as a rotation: quat::lift_toward_goal, and for the trained
  // pair the model's own e0 exactly, not recomputed. start() and goal_scale()
  // both take it from here.
  quat::GoalLift lifted(const Quat& goal, const Quat& q0) const {
    const quat::GoalLift lift = quat::lift_toward_goal(goal, q0, model_.e0, ude());
    const bool trained = (lift.goal.array() == model_.goal.array()).all() && (q0.array() == model_.q0.array()).all();
    return trained ? quat::GoalLift{model_.goal, model_.e0} : lift;
  }

  // The forcing's factors for a run of start error e0: S_g; the trained ones
  // for a demo whose turns are in its path, whatever the run.
  Vec3 scale_toward(const Vec3& e0) const {
    Vec3 scale;
    scaling_factors(turns_in_path_ ? model_.e0 : e0, model_.e0, model_.scaled, scale);
    return scale;
  }

  void commit(const OrientationModel& m) {
    model_ = m;
    turns_in_path_ = model_.turns_in_path();
    via_.clear();
    forcing_.build(basis_, model_.weights);
    memo_.resize(3);
  }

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

  // Refuses a demo that the classic formulation's own run leaves by more
  // than `limit` rad (FitOptions::ude_max_deviation): the trained model run
  // from the demo's start (at rest, as a rollout starts) to its goal in its
  // time (Runge-Kutta
  // at 1 ms or the demo's sampling, if finer, in at most kUdeRunSteps steps),
  // compared at each sample.
  // Returns the largest deviation.
  double check_ude_run(const OrientationDemo& demo, const DemoStart& where, double limit) const {
    DMP<OrientationSystem> run(model_.n_kernels, model_.gains, model_.formulation, model_.gate);
    run.set_model(model_);
    OrientationStart start;
    start.q0 = where.q0;
    start.goal = where.goal;
    start.tau = where.tau;
    const Eigen::Index n = demo.t.size();
    const double dt = std::max(std::min(1e-3, where.tau / static_cast<double>(n - 1)), where.tau / kUdeRunSteps);
    const OrientationTrajectory tr = run.rollout(dt, where.tau, start);
    const QuatStack q = checked_quaternions(demo.q, n, "q");
    double worst = 0.0, when = 0.0;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double s = demo.t[k] - demo.t[0];
      const Eigen::Index i = std::min<Eigen::Index>(tr.t.size() - 1, std::lround(s / dt));
      const Quat a = tr.q.row(i).transpose(), b = q.row(k).transpose();
      const double deviation = quat::error(quat::same_hemisphere(a, b), b).norm();
      if (deviation > worst) worst = deviation, when = s;
    }
    if (worst <= limit) return worst;
    char text[400];
    std::snprintf(text, sizeof text,
                  "the classic formulation (8) leaves this demo by %.3g rad at t = %.3g s (ude_max_deviation = %.3g "
                  "rad): run from the demo's start to its goal, (8) does not follow it (the recording's deviations "
                  "grow across its path where |e_Q| is large); formulation='error' follows it",
                  worst, when, limit);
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
    const Vec3 turned = path_turn(q);
    if (model_.formulation == Formulation::Ude) {
      const Eigen::VectorXd norm = e.rowwise().norm();
      const double turn = std::max(norm.maxCoeff(), turned.norm());
      if (!(turn < 2.0 * kPi - kFullTurnTolerance))
        fail("q", "turns " + number_text(turn) +
                      " rad relative to its goal or along its path: the classic formulation (8) follows less than a "
                      "full turn, |e_Q| < 2 pi (its 2 log(Qg conj(Q)) jumps there); formulation='error' follows "
                      "several turns");
      check_ude_follows(s, norm, tau, options.ude_max_amplification);
    }
    // The error formulation's rates of e_Q, (22) and its derivative; near a
    // shell |e_Q| = 2 pi k, where (22) is singular, from its samples.
    Vec3Stack de(n, 3), dde(n, 3);
    std::vector<Eigen::Index> near_shell;
    for (Eigen::Index k = 0; k < n && model_.formulation == Formulation::Error; ++k) {
      const Vec3 ek = e.row(k).transpose();
      if (quat::turn_shell_distance(ek) < kTurnShellBand) {
        near_shell.push_back(k);
        continue;
      }
      Vec3 edot, eddot;
      quat::error_rates(ek, omega.row(k).transpose(), domega.row(k).transpose(), edot, eddot);
      de.row(k) = edot.transpose();
      dde.row(k) = eddot.transpose();
    }
    if (!near_shell.empty()) {
      const Vec3Stack de_sampled = gradient(s, e);
      for (const Eigen::Index k : near_shell) de.row(k) = de_sampled.row(k);
      const Vec3Stack dde_sampled = gradient(s, de);
      for (const Eigen::Index k : near_shell) dde.row(k) = dde_sampled.row(k);
    }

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
        const Vec3 dek = de.row(k).transpose(), ddek = dde.row(k).transpose();
        f = tau * tau * ddek + gate * g.alpha_z * (g.beta_z * ek + tau * dek);
      }
      out.forcing.row(k) = f.transpose();
    }
    out.displacement = e.row(0).transpose();
    out.scaled = scaled_components(out.displacement, e, options);
    where.tau = tau;
    where.q0 = q.row(0).transpose();
    where.goal = goal;
    where.e0 = out.displacement;
    where.path_turn = turned;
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

  OrientationModel model_;
  GaussianBasis basis_;
  ForcingTable<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> forcing_;  // model_.weights, for the step
  ForcingMemo<Vec3> memo_;
  // The run's constants: its start, the goal filter's target and gain, the
  // start error toward the current goal and its S_g.
  bool align_goal_ = true;
  Quat q0_ = quat::identity(), goal_target_ = quat::identity();
  // The bases of the state's charts (Ude's Q, and the goal), re-centred after each step.
  Quat base_ = quat::identity(), goal_base_ = quat::identity();
  Quat goal_in_base_ = quat::identity();  // Ude's goal_base conj(base) (UdeEquations)
  // L(Q_robot conj(goal_base)) of the step, if robot_product_on_ (prepare).
  Eigen::Matrix4d robot_from_goal_ = Eigen::Matrix4d::Identity();
  bool robot_product_on_ = false;
  double filter_gain_ = 0.0;
  Vec3 goal_offset_ = Vec3::Zero();  // the goal filter's turn left from goal_base: 2 log(Qg_new conj(goal_base))
  // Of the last filter_stage_at(), t = 0: none. Kept from const calls too
  // (goal_of: the distance of (26), (27) asks for the stage's goal first).
  mutable FilterStage filter_stage_;
  // The sweep of the run's goal (start(), set_goal()), whether it is in
  // progress, and of the last derivative() its progress p, dp/dt and the
  // goal's rate; the phase of the last derivative().
  bool turns_in_path_ = false;  // model_.turns_in_path()
  GoalSweep sweep_;
  bool sweeping_ = false;
  double sweep_progress_ = 0.0, sweep_pace_ = 0.0;
  Vec3 sweep_velocity_ = Vec3::Zero();
  double last_x_ = 1.0;
  Vec3 e0_ = Vec3::Zero(), scale_ = Vec3::Ones();
  // Of the last derivative(): its tau, and omega (Ude) or de_Q/dt with the
  // goal held (error formulation), for write() and a goal switch.
  double tau_ = 1.0;
  Vec3 velocity_ = Vec3::Zero();
  // Of the last derivative() under spatial coupling (else a gain of 0): the
  // gain and the robot's orientation.
  double coupling_gain_ = 0.0;
  Quat q_robot_ = quat::identity();
  bool plain_ = false;  // StepPath::Plain
  ConeSet cones_;
  double cone_rate_ = 0.0;
  ViaPoints<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> via_;
};

using OrientationDMP = DMP<OrientationSystem>;

}  // namespace qdmp
