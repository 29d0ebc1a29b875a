// The one DMP runner: the phase (4), its modulation (26)/(27), substeps, goal
// switching, reset/step/rollout and the sample, over any transformation system.
//
// A transformation system (PositionSystem, OrientationSystem, CartesianSystem)
// provides the types Model, Start, Goal, Input, Sample, Trajectory and:
//   model(), set_model(m), require_trained(), trained_tau(), alpha_x()
//   start(start, tau)             begin a run (all checks before any change)
//   set_goal(goal, filter_gain)   at once (0) or through the goal filter (25)
//   check(input)                  throws InvalidArgument on a bad input
//   distance2(input, modulation)  squared robot-to-DMP distance for (26)/(27)
//   fastest_rate(tau)             1/s, for the substep rule (integrator.hpp)
//   integrate(h, tau)             one semi-implicit Euler substep with the last evaluation
//   integrate_rk4(h, tau, x0, x1, modulation, input)   one Runge-Kutta (order 4) substep, composed
//                                 with the goal's motion while the goal filter moves it
//   begin_stages, form_stage, stage_distance2, take_stage, end_stages   the same stage by stage,
//                                 each stage at a phase and tau the runner gives (phase stopping)
//   measured(input)               whether the input carries a robot state (a distance to measure)
//   goal_moves()                  whether the goal filter is moving the goal
//   move_goal(s, modulation, input)   the goal filter's exact motion over s (s < 0 too), the
//                                 state held; it ends the filter once the goal is at its target
//   evaluate(x, tau, modulation, input)   derivatives at the current state
//   write(sample)                 the current state into a sample
//   goal()                        the current goal
// One thread at a time (ownership.hpp): a call from a second thread while
// one is in progress throws ConcurrentUse. The names are the same in Python: `model` is the trained model (its tau,
// start, goal, weights); tau, goal, phase and sample belong to the current run.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "qdmp/errors.hpp"
#include "qdmp/integrator.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/modulation.hpp"
#include "qdmp/options.hpp"
#include "qdmp/ownership.hpp"
#include "qdmp/phase.hpp"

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

// The types a transformation system declares for the runner.
template <class ModelT, class StartT, class GoalT, class InputT, class SampleT, class TrajectoryT>
struct SystemTypes {
  using Model = ModelT;
  using Start = StartT;
  using Goal = GoalT;
  using Input = InputT;
  using Sample = SampleT;
  using Trajectory = TrajectoryT;
};

// fit() of a system learning from one kind of samples: the system implements
// fit(const std::vector<Demo>&, options) for one or several demos; a single
// demo may be given as (t, samples) or (t, samples, first, second), where the
// derivatives, when absent, are estimated. Demo is {t, samples,
// optional first derivative, optional second derivative}.
template <class System, class Demo, class Samples, class Derivatives>
struct SampleFit {
  void fit(const Eigen::VectorXd& t, const Samples& samples, const FitOptions& options = FitOptions{}) {
    static_cast<System&>(*this).fit(std::vector<Demo>{Demo{t, samples, std::nullopt, std::nullopt}}, options);
  }
  void fit(const Eigen::VectorXd& t, const Samples& samples, const Derivatives& first, const Derivatives& second,
           const FitOptions& options = FitOptions{}) {
    static_cast<System&>(*this).fit(std::vector<Demo>{Demo{t, samples, first, second}}, options);
  }
};

// integrate_rk4 of a transformation system (the runner's interface) from
// its integrate_rk4_held, the step with the goal held: while the goal filter
// moves the goal (goal_moves()), composed with the goal's exact motion
// (move_goal) by split_goal_motion, which keeps the order 4.
template <class System, class Input>
struct GoalMotionSplit {
  void integrate_rk4(double dt, double tau, double x_start, double x_end, const Modulation& m, const Input& in) {
    System& system = static_cast<System&>(*this);
    if (system.goal_moves())
      integrate_rk4_moving_goal(dt, tau, x_start, x_end, m, in);
    else
      system.integrate_rk4_held(dt, tau, x_start, x_end, m, in);
  }

  // Out of line, so that the common step stays small enough to inline.
  EIGEN_DONT_INLINE void integrate_rk4_moving_goal(double dt, double tau, double x_start, double x_end,
                                                   const Modulation& m, const Input& in) {
    System& system = static_cast<System&>(*this);
    const auto move = [&](double s) { system.move_goal(s, m, in); };
    split_goal_motion(dt, x_start, x_end, move, [&](double s, double x0, double x1) {
      system.integrate_rk4_held(s, tau, x0, x1, m, in);
      return x1;
    });
  }
};

// Number of samples of a rollout of `duration` at step dt, both ends included.
inline Eigen::Index rollout_samples(double dt, double duration) {
  require_positive(dt, "dt");
  require(std::isfinite(duration) && duration >= 0.0, "duration", "must be a finite number >= 0");
  const double steps = std::floor(duration / dt + 1e-9);
  if (!(steps < static_cast<double>(kMaxRolloutSamples)))
    fail("duration", "gives more than " + std::to_string(kMaxRolloutSamples) + " samples at this dt");
  return static_cast<Eigen::Index>(steps) + 1;
}

// Time since the start of a run, without the drift of summing dt: while dt
// repeats, t = origin + n dt.
class RunClock {
 public:
  void reset() { origin_ = 0.0, dt_ = 0.0, steps_ = 0, t_ = 0.0; }
  double peek(double dt) const { return dt == dt_ ? origin_ + static_cast<double>(steps_ + 1) * dt : t_ + dt; }
  double advance(double dt) {
    if (dt != dt_) origin_ = t_, dt_ = dt, steps_ = 0;
    ++steps_;
    return t_ = origin_ + static_cast<double>(steps_) * dt;
  }
  double now() const { return t_; }

 private:
  double origin_ = 0.0, dt_ = 0.0, t_ = 0.0;
  long long steps_ = 0;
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
  const Model& model() const { return system_.model(); }
  bool trained() const { return system_.model().trained(); }
  const System& system() const { return system_; }

  // The scheme of step() and rollout(): Runge-Kutta order 4 (the default) or
  // semi-implicit Euler (order 1).
  void set_integrator(Integrator integrator) {
    const Hold hold(owner_, "dmp");
    integrator_ = integrator;
  }
  Integrator integrator() const { return integrator_; }

  void set_modulation(const Modulation& m) {
    const Hold hold(owner_, "dmp");
    m.validate();
    modulation_ = m;
  }
  const Modulation& modulation() const { return modulation_; }

  // Back to the start of a run; unset fields of `start` take the trained
  // values. The derivatives at the start are evaluated here, so step() is ready.
  void reset(const Start& start = Start{}) {
    const Hold hold(owner_, "dmp");
    system_.require_trained();
    double tau = system_.trained_tau();
    if (start.tau) {
      require_positive(*start.tau, "tau");
      tau = *start.tau;
    }
    system_.start(start, tau);
    tau_ = tau;
    x_ = 1.0;
    clock_.reset();
    evaluate(Input{});
  }

  // Switches the goal during a run, at once (filter_gain = 0) or through the
  // goal filter (25). An immediate switch re-evaluates the derivatives
  // without robot inputs; the next step() takes its own inputs as usual.
  void set_goal(const Goal& goal, double filter_gain = 0.0) {
    const Hold hold(owner_, "dmp");
    system_.require_trained();
    check_filter_gain(filter_gain);
    system_.set_goal(goal, filter_gain);
    if (filter_gain == 0.0) evaluate(Input{});
  }

  // Advances the run by dt and returns the new sample. Allocates nothing. The
  // step integrates with the derivatives evaluated at the previous sample and
  // then evaluates them at the new one with this step's inputs. While the
  // goal filter moves the goal, the Runge-Kutta step composes the system's
  // motion and the goal's to order 4 (split_goal_motion; the system does so
  // itself unless its stages are measured); semi-implicit Euler moves the
  // goal after the step (order 1 either way).
  const Sample& step(double dt, const Input& in = Input{}) {
    const Hold hold(owner_, "dmp");
    system_.require_trained();
    require_positive(dt, "dt");
    system_.check(in);
    integrate_over(dt, in);
    clock_.advance(dt);
    evaluate(in);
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

  // reset(start), then a rollout of `duration` (default: the run's tau).
  Trajectory rollout(double dt, std::optional<double> duration = std::nullopt, const Start& start = Start{},
                     const std::optional<Switch>& goal_switch = std::nullopt) {
    const Hold hold(owner_, "dmp");
    require_positive(dt, "dt");
    if (goal_switch) {
      require_finite(goal_switch->time, "goal_change");
      check_filter_gain(goal_switch->filter_gain);
    }
    reset(start);
    const Eigen::Index n = rollout_samples(dt, duration ? *duration : tau_);
    Trajectory out(n, system_);
    rollout_into(dt, n, [&](Eigen::Index k, const Sample& s) { out.store(k, s); }, goal_switch);
    return out;
  }

  // Held by a control loop for its whole run (Hold(dmp.owner(), "dmp")), so
  // that another thread's call fails.
  Owner& owner() { return owner_; }

  double tau() const { return tau_; }  // the run's nominal tau (reset's, or the trained one)
  double phase() const { return x_; }
  Goal goal() const { return system_.goal(); }  // the current goal (it moves under the goal filter)

 private:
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

  // Integrates the run over dt from the current state and the derivatives
  // of the last evaluate() (the clock and the sample are the caller's).
  void integrate_over(double dt, const Input& in) {
    advance_in_substeps(
        dt, system_.fastest_rate(timing_.tau), stepper_, x_, timing_,
        [&](double h, double x_start, double x_end) {
          const auto move_goal = [&](double s) { system_.move_goal(s, modulation_, in); };
          if (integrator_ == Integrator::SemiImplicitEuler) {
            system_.integrate(h, timing_.tau);
            if (system_.goal_moves()) move_goal(h);
            return x_end;
          }
          if (modulation_.stop != Stop::None && system_.measured(in)) {
            const auto stages = [&](double s, double x0, double) { return integrate_measured_stages(s, x0, in); };
            return system_.goal_moves() ? split_goal_motion(h, x_start, x_end, move_goal, stages)
                                        : stages(h, x_start, x_end);
          }
          system_.integrate_rk4(h, timing_.tau, x_start, x_end, modulation_, in);
          return x_end;
        },
        [&] { evaluate(in); });
  }

  void evaluate(const Input& in) {
    timing_ = modulated_timing(modulation_, system_.alpha_x(), tau_, system_.distance2(in, modulation_));
    system_.evaluate(x_, timing_.tau, modulation_, in);
    system_.write(sample_);
    sample_.t = clock_.now();
    sample_.x = x_;
    sample_.tau = timing_.tau;
  }

  // A Runge-Kutta step (order 4) over h from phase x0 under phase stopping
  // (26) or tau adaptation (27) with a measured robot: each stage takes its
  // tau and phase rate from the robot-to-DMP distance at its own state, and
  // the phase is integrated with the system, in log x (d log x / dt = -r(d^2)),
  // so that it stays > 0 and a rate that does not change over the step gives
  // x0 exp(-r h) exactly, as PhaseStepper does (the robot's measurement held
  // over the step). Returns the phase reached.
  // Out of line: the common step stays small enough to inline.
  EIGEN_DONT_INLINE double integrate_measured_stages(double h, double x0, const Input& in) {
    system_.begin_stages(modulation_, in);
    double rate[4];
    double x = x0;
    for (int k = 0; k < 4; ++k) {
      if (k > 0) {
        system_.form_stage(k, h);
        x = x0 * std::exp(-(k == 3 ? h : 0.5 * h) * rate[k - 1]);
      }
      const Timing t =
          modulated_timing(modulation_, system_.alpha_x(), tau_, system_.stage_distance2(k, in, modulation_));
      rate[k] = t.phase_rate;
      system_.take_stage(k, x, t.tau, modulation_, in);
    }
    system_.end_stages(h);
    const bool constant = rate[0] == rate[1] && rate[1] == rate[2] && rate[2] == rate[3];
    const double mean = constant ? rate[0] : (rate[0] + 2.0 * rate[1] + 2.0 * rate[2] + rate[3]) / 6.0;
    return std::max(x0 * std::exp(-mean * h), kPhaseFloor);
  }

  System system_;
  Owner owner_;
  Integrator integrator_ = Integrator::RungeKutta4;
  Modulation modulation_;
  Timing timing_;
  PhaseStepper stepper_;
  RunClock clock_;
  Sample sample_;
  double tau_ = 1.0;
  double x_ = 1.0;
};

}  // namespace qdmp
