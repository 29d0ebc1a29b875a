// The one DMP runner: the phase (4), its modulation (26)/(27), substeps, goal
// switching, reset/step/rollout and the sample, over any transformation system.
//
// A transformation system (PositionSystem, OrientationSystem, CartesianSystem)
// provides the types Model, Start, Goal, Input, Sample, Trajectory, the size
// of its integrated state, a vector (kStateSize, Eigen::Dynamic where it
// depends on the model; state_size()), and:
//   model(), set_model(m), fit(...), require_trained(), trained_tau(), alpha_x()
//   kick(v, h, tau)               semi-implicit Euler: tau dp/dt = v + c, p moves
//                                 with the v reached after h
//   start(start, tau, s)          begin a run in s (all checks before any change)
//   set_goal(goal, filter_gain, s)   at once (0) or through the goal filter (25)
//   check(input)                  throws InvalidArgument on a bad input
//   prepare(input)                once a step, after check: what its stages share of the input
//   derivative(s, x, timing, modulation, input, out)   ds/dt at phase x, the stage's
//                                 tau and phase rate
//   project(s)                    after each step (integrator.hpp)
//   distance2(s, input, modulation)  squared robot-to-DMP distance for (26)/(27)
//   distance2_rate(input, modulation, sample)   its rate at the sample, the robot held
//   add_tau_change(r, sample)     the sample's accelerations less r times its velocities
//   fastest_rate(tau, modulation, input)   1/s, for the substep rule
//   write(s, tangent, sample)     the sample at s from its last derivative
//   finite(sample)                whether every value of the sample is finite
//   goal(s), goal_moves()
//   set_step_path(path)           the fast or the plain path (StepPath)
// The runner integrates the system's state together with log x, the phase,
// whose rate -alpha_x / tau (1 + ...) may depend on the state (phase
// stopping): one flow, one integrator, order 4 with every modulation.
// A rhythmic system (kPeriodic, rhythmic_dmp.hpp) takes the phase angle phi
// instead, which advances at phase_speed(s) / (tau (1 + ...)) (alpha_x = 1,
// tau = period / 2 pi) and is wrapped into [0, 2 pi) after each step; its
// Start gives `period` where a discrete one gives `tau`.
// One thread at a time (ownership.hpp): a call from a second thread while
// one is in progress throws ConcurrentUse. The names are the same in Python: `model` is the trained model (its tau,
// start, goal, weights); tau, goal, phase and sample belong to the current run.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "qdmp/errors.hpp"
#include "qdmp/dmp/inline_exp.hpp"
#include "qdmp/dmp/integrator.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/dmp/modulation.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/ownership.hpp"
#include "qdmp/dmp/phase.hpp"
#include "qdmp/dmp/run_clock.hpp"
#include "qdmp/dmp/shaping.hpp"
#include "qdmp/dmp/via_points.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// The part of every sample the runner writes: time since the start of the run,
// phase x, and the tau of the last step (tau adaptation (27) changes it).
struct SampleTime {
  double t = 0.0;
  double x = 1.0;
  double tau = 1.0;
};

// The time column of a trajectory.
struct TimeRows {
  Eigen::VectorXd t;

  void resize(Eigen::Index n) { t.resize(n); }
  void store(Eigen::Index k, const SampleTime& s) { t[k] = s.t; }
};

// A goal switch at a given time of a rollout: it acts at that time exactly
// (DMP::rollout_into).
template <class Goal>
struct GoalSwitch {
  double time = 0.0;
  Goal goal;
  double filter_gain = 0.0;  // 0: at once; > 0: through the goal filter (25)
};

// How a step evaluates its terms. Fast (the default): the forcing term from
// its piecewise polynomials (forcing_table.hpp) and the error formulation's
// sample from quat::motion_from_error. Plain: the forcing term summed over
// its kernels and the sample from the separate relations (15), (16), (21).
// Both give one result to rounding and the tables' tolerance; Plain is there
// to measure what the fast path buys (make bench) and to test that it
// changes nothing else.
enum class StepPath { Fast, Plain };

// The types a transformation system declares for the runner.
template <class ModelT, class StartT, class GoalT, class InputT, class SampleT, class TrajectoryT>
struct SystemTypes {
  static constexpr bool kPeriodic = false;  // a rhythmic system declares it true
  using Model = ModelT;
  using Start = StartT;
  using Goal = GoalT;
  using Input = InputT;
  using Sample = SampleT;
  using Trajectory = TrajectoryT;
};

template <class System>
class DMP {
 public:
  using Model = typename System::Model;
  using Start = typename System::Start;
  using Goal = typename System::Goal;
  using Input = typename System::Input;
  using Sample = typename System::Sample;
  using Trajectory = typename System::Trajectory;
  using Switch = GoalSwitch<Goal>;
  static constexpr bool kPeriodic = System::kPeriodic;  // a rhythmic DMP: the phase is an angle

  // The state the runner integrates, and its tangent: the system's, then log x.
  static constexpr int kStateSize =
      System::kStateSize == Eigen::Dynamic ? Eigen::Dynamic : System::kStateSize + 1;
  using State = Eigen::Matrix<double, kStateSize, 1>;

  // The arguments of the transformation system's constructor (n_kernels,
  // gains, ... in the order of the Python constructors).
  template <class... Args, class = std::enable_if_t<!(sizeof...(Args) == 1 &&
                                                      (std::is_same_v<std::decay_t<Args>, DMP> && ...))>>
  explicit DMP(Args&&... args) : system_(std::forward<Args>(args)...) {}

  // Learns the model from one demo or several (see the system's fit); then reset().
  // All or nothing: a fit that throws leaves the DMP as it was.
  template <class... Args>
  void fit(Args&&... args) {
    const Hold hold(owner_, "dmp");
    System trained = system_;
    trained.fit(std::forward<Args>(args)...);
    system_ = std::move(trained);
    reset();
  }

  // Restores a trained model (as saved); throws on an inconsistent one and
  // then leaves the DMP as it was.
  void set_model(const Model& m) {
    const Hold hold(owner_, "dmp");
    System restored = system_;
    restored.set_model(m);
    system_ = std::move(restored);
    reset();
  }
  decltype(auto) model() const { return system_.model(); }  // a reference, or the parts' models of a product
  bool trained() const { return system_.model().trained(); }
  const System& system() const { return system_; }
  // The system's integrated state of the current run.
  auto state() const { return system_part(state_); }

  // The scheme of step() and rollout(): Runge-Kutta order 4 (the default) or
  // semi-implicit Euler (order 1).
  void set_integrator(Integrator integrator) {
    const Hold hold(owner_, "dmp");
    integrator_ = integrator;
  }
  Integrator integrator() const { return integrator_; }

  // The fast path (the default) or the plain one (StepPath), from the next
  // reset or step on.
  void set_step_path(StepPath path) {
    const Hold hold(owner_, "dmp");
    system_.set_step_path(path);
    rate_held_ = false;
  }

  void set_modulation(const Modulation& m) {
    const Hold hold(owner_, "dmp");
    m.validate();
    modulation_ = m;
    rate_held_ = false;
  }
  const Modulation& modulation() const { return modulation_; }

  // Limits on the output's velocity and acceleration (shaping.hpp), from
  // the next step on: the run slows along its path to keep them.
  void set_limits(const MotionLimits& limits) {
    const Hold hold(owner_, "dmp");
    limits.validate();
    if constexpr (System::kPeriodic)
      require(!limits.accelerations(), std::isfinite(limits.max_acceleration) ? "max_acceleration" : "max_angular_acceleration",
              "is for the discrete DMPs: a rhythmic DMP takes velocity limits");
    limits_ = limits;
    limits_on_ = limits.any();
    rate_held_ = false;
    plan_accelerations();
  }
  const MotionLimits& limits() const { return limits_; }

  // Obstacles for the position, cones for the orientation (shaping.hpp),
  // from the next step on, for the systems that have them; the DMP's current
  // pose and its goal must lie clear of them. An empty list removes them.
  void set_obstacles(const std::vector<Obstacle>& obstacles) {
    const Hold hold(owner_, "dmp");
    system_.set_obstacles(obstacles, system_part(state_));
    evaluate(Input{});
  }
  void set_cones(const std::vector<OrientationCone>& cones) {
    const Hold hold(owner_, "dmp");
    system_.set_cones(cones, system_part(state_));
    evaluate(Input{});
  }

  // Via-points (via_points.hpp), for the systems that have them: the current
  // run passes them from its current state, and every later run from its
  // start, by the least change of the forcing weights; an empty list
  // restores the trained forcing term. Not for a rhythmic DMP.
  void set_via_points(const std::vector<ViaPoint>& points) {
    const Hold hold(owner_, "dmp");
    system_.require_trained();
    system_.set_via_points(points, tau_, phase_of(state_[state_.size() - 1]), system_part(state_));
    evaluate(Input{});
  }

  // Back to the start of a run; unset fields of `start` take the trained
  // values. The derivatives at the start are evaluated here, so step() is ready.
  void reset(const Start& start = Start{}) {
    const Hold hold(owner_, "dmp");
    system_.require_trained();
    double tau = system_.trained_tau();
    if constexpr (System::kPeriodic) {
      if (start.period) {
        require_period(*start.period, "period");
        tau = *start.period / (2.0 * kPi);
      }
    } else if (start.tau) {
      require_positive(*start.tau, "tau");
      tau = *start.tau;
    }
    const Eigen::Index n = system_.state_size() + 1;
    if (state_.size() != n) state_.setZero(n);
    // The system checks the start before it writes its part of the state: a
    // start it refuses leaves the current run as it was.
    system_.start(start, tau, system_part(state_));
    state_[n - 1] = 0.0;  // log x = 0 (x = 1), or the phase angle 0
    tau_ = tau;
    plain_timing_ = modulated_timing(Modulation{}, system_.alpha_x(), tau_, 0.0);
    clock_.reset();
    diverged_ = false;
    rate_.setZero(n);
    work_.resize(n);
    probe_state_.setZero(n);
    probe_rate_.setZero(n);
    planned_tau_ = 0.0;
    evaluate(Input{});
    plan_accelerations();
  }

  // Switches the goal during a run, at once (filter_gain = 0) or through the
  // goal filter (25). An immediate switch re-evaluates the derivatives
  // without robot inputs; the next step() takes its own inputs as usual.
  void set_goal(const Goal& goal, double filter_gain = 0.0) {
    const Hold hold(owner_, "dmp");
    system_.require_trained();
    check_filter_gain(filter_gain);
    system_.set_goal(goal, filter_gain, system_part(state_));
    evaluate(Input{});
    plan_accelerations();
  }

  // Advances the run by dt and returns the new sample. Allocates nothing. The
  // step integrates the run's flow (the system with its phase and goal) by
  // the chosen scheme, with this step's inputs held over it, and then
  // evaluates the derivatives at the new state for the sample.
  const Sample& step(double dt, const Input& in = Input{}) {
    const Hold hold(owner_, "dmp");
    system_.require_trained();
    require_positive(dt, "dt");
    system_.check(in);
    system_.prepare(in);
    if (diverged_) diverged();
    integrate_over(dt, in);
    clock_.advance(dt);
    evaluate(in);
    if (!system_.finite(sample_)) diverged();
    return sample_;
  }

  const Sample& sample() const { return sample_; }

  // Steps from the current state `n` samples at dt (sample 0: the current
  // one), calling write(k, sample) for each. A goal switch, if given, acts at
  // its time exactly, whatever dt: the step across it is integrated up to
  // it, the goal switches, and the step goes on (a switch at a sample's time
  // acts right after that sample, one at or before the start before the
  // first step).
  template <class Write>
  void rollout_into(double dt, Eigen::Index n, Write&& write, const std::optional<Switch>& goal_switch = std::nullopt) {
    const Hold hold(owner_, "dmp");
    require_positive(dt, "dt");
    bool switched = !goal_switch.has_value();
    for (Eigen::Index k = 0; k < n; ++k) {
      if (k > 0) {
        if (!switched && clock_.peek(dt) > goal_switch->time + 1e-9 * dt) {
          switched = true;
          step_across_switch(dt, *goal_switch);
        } else {
          step(dt);
        }
      }
      write(k, sample_);
    }
  }

  // reset(start), then a rollout of `duration` (default: the run's tau; a
  // rhythmic run's kRhythmicRolloutCycles periods).
  Trajectory rollout(double dt, std::optional<double> duration = std::nullopt, const Start& start = Start{},
                     const std::optional<Switch>& goal_switch = std::nullopt) {
    const Hold hold(owner_, "dmp");
    require_positive(dt, "dt");
    if (goal_switch) {
      require_finite(goal_switch->time, System::kPeriodic ? "change" : "goal_change");  // the Python arguments' names
      check_filter_gain(goal_switch->filter_gain);
    }
    reset(start);
    const double whole = System::kPeriodic ? kRhythmicRolloutCycles * 2.0 * kPi * tau_ : tau_;
    const Eigen::Index n = rollout_samples(dt, duration ? *duration : whole);
    Trajectory out(n, system_);
    rollout_into(dt, n, [&](Eigen::Index k, const Sample& s) { out.store(k, s); }, goal_switch);
    return out;
  }

  // Held by a control loop for its whole run (Hold(dmp.owner(), "dmp")), so
  // that another thread's call fails.
  Owner& owner() { return owner_; }

  double tau() const { return tau_; }  // the run's nominal tau (reset's, or the trained one)
  double phase() const { return sample_.x; }
  Goal goal() const { return system_.goal(system_part(state_)); }  // the current goal (it moves under the goal filter)

 private:
  // The uniform slowing that keeps the accelerations of the run as planned
  // now within the limits (shaping.hpp): a copy of this DMP without limits
  // runs the rest of it (kAccelerationPlanTaus taus in kAccelerationPlanSteps
  // steps a tau, no inputs), and its largest accelerations set planned_tau_
  // = tau sqrt(peak / limit) where that is longer than tau.
  void plan_accelerations() {
    planned_tau_ = 0.0;
    if constexpr (!System::kPeriodic) {
      if (!limits_.accelerations() || !system_.model().trained()) return;
      DMP nominal(*this);
      nominal.limits_ = MotionLimits{};
      const double h = tau_ / kAccelerationPlanSteps;
      double linear = System::linear_acceleration(sample_), angular = System::angular_acceleration(sample_);
      for (int k = 0; k < kAccelerationPlanTaus * kAccelerationPlanSteps; ++k) {
        const Sample& s = nominal.step(h);
        linear = std::max(linear, System::linear_acceleration(s));
        angular = std::max(angular, System::angular_acceleration(s));
      }
      const double factor = std::max(std::sqrt(linear / limits_.max_acceleration),
                                     std::sqrt(angular / limits_.max_angular_acceleration));
      if (factor > 1.0) planned_tau_ = tau_ * factor;
      evaluate(Input{});  // the sample and the rate at the planned tau
    }
  }

  // Out of line: the step's common path stays small.
  [[noreturn]] EIGEN_DONT_INLINE void diverged() {
    diverged_ = true;
    char text[200];
    std::snprintf(text, sizeof text,
                  "dmp: the step's output at t = %.6g s is not finite: the run diverged (gains or inputs past what "
                  "the integrator carries at this dt); call reset()",
                  clock_.now());
    throw Diverged(text);
  }

  // The flow of a run with one step's inputs, for the integrators.
  struct Flow {
    DMP& dmp;
    const Input& in;

    void derivative(const State& s, State& out) { dmp.derivative(s, in, out); }
    void project(State& s) const {
      dmp.system_.project(system_part(s));
      if constexpr (System::kPeriodic) {
        double& phase = s[s.size() - 1];
        phase -= 2.0 * kPi * std::floor(phase / (2.0 * kPi));
      }
    }
    void kick(State& v, double h) const { dmp.system_.kick(system_part(v), h, dmp.timing_.tau); }
  };

  // The system's part of a state or tangent (fixed-size where the system's is).
  template <class V>
  static auto system_part(V& v) {
    if constexpr (System::kStateSize == Eigen::Dynamic)
      return v.head(v.size() - 1);
    else
      return v.template head<System::kStateSize>();
  }

  // The flow's derivative at s with the inputs `in`: the stage's timing from
  // the robot-to-DMP distance at s under phase stopping or tau adaptation,
  // then the system's derivative at the stage's phase and d log x / dt.
  // kForSample: at a step's end, for its sample (evaluate).
  template <bool kForSample = false>
  void derivative(const State& s, const Input& in, State& out) {
    timing_ = modulation_.stop == Stop::None || (kForSample && !phase_rate_read())
                  ? plain_timing_
                  : modulated_timing(modulation_, system_.alpha_x(), tau_, system_.distance2(system_part(s), in, modulation_));
    const double x = phase_of(s[s.size() - 1]);
    system_.derivative(system_part(s), x, timing_, modulation_, in, system_part(out));
    limited_ = false;
    if (limits_on_) limit(s, x, in, out);
    if constexpr (System::kPeriodic)
      out[out.size() - 1] = timing_.phase_rate * system_.phase_speed(system_part(s));
    else
      out[out.size() - 1] = -timing_.phase_rate;
  }

  // The limits lengthen tau where the output at this tau would pass one:
  // the same path, slower (shaping.hpp); the acceleration limits' tau is
  // planned. Out of line: a step without limits keeps its small common path.
  EIGEN_DONT_INLINE void limit(const State& s, double x, const Input& in, State& out) {
    double tau = planned_tau_;
    if (limits_.velocities())
      tau = std::max(tau, system_.limited_tau(system_part(s), system_part(out), timing_.tau, limits_));
    if (!(tau > timing_.tau)) return;
    timing_.phase_rate *= timing_.tau / tau;
    timing_.tau = tau;
    limited_ = true;
    system_.derivative(system_part(s), x, timing_, modulation_, in, system_part(out));
  }

  // d tau / dt of the limits along the flow, from a probe a little along it;
  // then the derivative at the state again, for the sample. Out of line, as limit().
  EIGEN_DONT_INLINE double limits_tau_change(const Input& in) {
    const double tau = timing_.tau, h = kLimitProbe * tau;
    probe_state_ = state_ + h * rate_;
    derivative(probe_state_, in, probe_rate_);
    const double change = (timing_.tau - tau) / h;
    derivative(state_, in, rate_);
    return change;
  }

  // x = exp(log x) floored at kPhaseFloor, kept for the next call: the
  // stages of a step ask for the same phase twice, and the step's end is the
  // next step's start (at the floor every stage asks for the floor). A
  // rhythmic system's phase is the angle itself.
  double phase_of(double log_x) {
    if constexpr (System::kPeriodic) return log_x;
    if (log_x != phase_log_) {
      phase_log_ = log_x;
      phase_ = inline_exp(log_x > kLogPhaseFloor ? log_x : kLogPhaseFloor);
    }
    return phase_;
  }

  // The step of a rollout (no robot inputs) in which its goal switch acts:
  // up to the switch's time, the switch, the rest of dt; one sample at the end.
  void step_across_switch(double dt, const Switch& goal_switch) {
    system_.require_trained();
    const double before = goal_switch.time - clock_.now();
    const bool within = before > 1e-9 * dt;
    if (within) {
      integrate_over(before, Input{});
      evaluate(Input{});
    }
    set_goal(goal_switch.goal, goal_switch.filter_gain);
    integrate_over(within ? dt - before : dt, Input{});
    clock_.advance(dt);
    evaluate(Input{});
  }

  // Integrates the run over dt from the current state in substeps(dt,
  // fastest rate) equal substeps; semi-implicit Euler starts from the rate
  // of the last evaluate(), and so does Runge-Kutta where that rate is the
  // one this step's inputs give (neither has inputs) (the clock and the
  // sample are the caller's).
  void integrate_over(double dt, const Input& in) {
    const int n = substeps(dt, system_.fastest_rate(timing_.tau, modulation_, in));
    const double h = dt / n;
    Flow flow{*this, in};
    for (int i = 0; i < n; ++i) {
      if (integrator_ == Integrator::SemiImplicitEuler) {
        if (i > 0) derivative(state_, in, rate_);
        semi_implicit_euler(flow, state_, h, rate_, work_);
      } else {
        runge_kutta4(flow, state_, h, work_, i == 0 && rate_held_ && in.empty() ? &rate_ : nullptr);
      }
    }
  }

  // Whether the phase's rate at the sample is read: under phase stopping (26)
  // the distance sets only that rate, which no sample shows, but semi-implicit
  // Euler's next step starts from it, the limits' probe moves along it
  // (limits_tau_change), and a moving goal may take its pace from it (a
  // sweep); Runge-Kutta's next step starts from its own inputs (rate_held_).
  // (Euler chosen in the middle of a run starts, as after reset(), from the
  // phase's rate without the robot.)
  bool phase_rate_read() const {
    return modulation_.stop != Stop::Phase || integrator_ == Integrator::SemiImplicitEuler || limits_on_ ||
           system_.goal_moves();
  }

  void evaluate(const Input& in) {
    derivative<true>(state_, in, rate_);
    double tau_change = 0.0;
    // Under the limits the velocities (...) / tau lose tau' / tau of themselves (as under (27)).
    if (limited_) tau_change = limits_tau_change(in);
    rate_held_ = in.empty();
    system_.write(system_part(state_), system_part(rate_), sample_);
    if (limited_) {
      system_.add_tau_change(tau_change / timing_.tau, sample_);
    } else if (modulation_.stop == Stop::Tau) {
      // Under (27) every velocity is (...) / tau with a tau that changes:
      // d/dt v = (...)' / tau - v tau' / tau.
      const double rate = tau_rate(modulation_, tau_, system_.distance2_rate(in, modulation_, sample_));
      system_.add_tau_change(rate / timing_.tau, sample_);
    }
    sample_.t = clock_.now();
    sample_.x = phase_of(state_[state_.size() - 1]);
    sample_.tau = timing_.tau;
  }

  System system_;
  Owner owner_;
  Integrator integrator_ = kDefaultIntegrator;
  Modulation modulation_;
  Timing timing_;  // of the last derivative
  RunClock clock_;
  Sample sample_;
  double tau_ = 1.0;
  State state_;  // [the system's state, log x]
  State rate_;   // the flow's derivative at state_, from the last evaluate()
  bool rate_held_ = false;  // rate_ was evaluated without inputs
  bool diverged_ = false;   // a step's output was not finite: the run needs reset()
  Timing plain_timing_;     // the timing without phase stopping or tau adaptation
  StepWorkspace<State> work_;
  double phase_log_ = 0.0, phase_ = 1.0;
  MotionLimits limits_;
  bool limits_on_ = false;  // limits_.any()
  bool limited_ = false;    // the last derivative lengthened tau for the limits
  double planned_tau_ = 0.0;  // the tau of the acceleration limits (plan_accelerations), 0: none
  // The state a little along the flow and its derivative: for d tau / dt under the limits.
  State probe_state_, probe_rate_;
  // That little, in units of tau: 1e-7 tau s.
  static constexpr double kLimitProbe = 1e-7;
};

}  // namespace qdmp
