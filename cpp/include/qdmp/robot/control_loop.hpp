// The real-time-style control loop over any LoopDmp: each fixed period, read
// the robot, step the DMP, map its velocity to the joints through the damped
// pseudo-inverse (with CLIK), respect the limits and command the robot. No
// heap allocation, no locking and no I/O inside a cycle: the log is
// preallocated and written out after the run. rt_loop.hpp drives qdmp's DMP
// kinds with it; this header leaves the DMPs out, so that the loop's own
// source (cpp/src/robot/rt_loop.cpp) compiles without them.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <csignal>
#include <memory>
#include <string>

#include "qdmp/dmp/run_clock.hpp"
#include "qdmp/ownership.hpp"
#include "qdmp/robot/ik.hpp"
#include "qdmp/robot/kinematics.hpp"
#include "qdmp/io/safe_file.hpp"

namespace qdmp::robot {

// What the loop needs of a robot: measured joint angles, and a joint-velocity
// command for the next period. A real driver (FRI, ...) implements this.
class RobotInterface {
 public:
  virtual ~RobotInterface() = default;
  virtual int dof() const = 0;
  virtual void read(JointVector& q) = 0;
  virtual void write(const JointVector& qdot, double period) = 0;
};

// A simulated arm: the commanded joint velocities integrated over the period,
// optionally through a first-order joint servo with the given time constant.
class SimulatedArm final : public RobotInterface {
 public:
  explicit SimulatedArm(const JointVector& q0, double servo_time_constant = 0.0)
      : q_(q0), v_(JointVector::Zero(q0.size())), time_constant_(servo_time_constant) {
    require(q0.size() > 0 && q0.allFinite(), "q0", "must be finite joint angles");
    require(std::isfinite(servo_time_constant) && servo_time_constant >= 0.0, "servo_time_constant",
            "must be a finite number >= 0 (0: ideal velocity tracking)");
  }
  int dof() const override { return static_cast<int>(q_.size()); }
  void read(JointVector& q) override { q = q_; }
  void write(const JointVector& qdot, double period) override {
    if (time_constant_ == 0.0) {
      q_ += period * qdot;
      return;
    }
    const double a = 1.0 - std::exp(-period / time_constant_);
    v_ += a * (qdot - v_);
    q_ += period * v_;
  }
  const JointVector& joints() const { return q_; }

 private:
  JointVector q_, v_;
  double time_constant_;
};

struct LoopConfig {
  double period = kControlPeriod;  // s
  double duration = 1.0;   // s; the run has floor(duration / period) + 1 cycles
  bool wall_clock = true;  // sleep to absolute deadlines (CLOCK_MONOTONIC); false: run back to back
  bool realtime = true;    // with wall_clock: try mlockall and SCHED_FIFO, fall back with a message
  int priority = 80;
  DampingOptions damping;
  bool clik = true;
  double position_gain = 100.0;     // 1/s
  double orientation_gain = 100.0;  // 1/s
  // Null-space joint-limit avoidance of a redundant arm (ik.hpp, LimitAvoidance):
  // its gain in rad/s at a joint's limit; 0 turns it off. The limits
  // themselves are constraints of the velocity IK either way (LimitedVelocityIk).
  double limit_avoidance_gain = 1.0;
  bool feed_robot_to_dmp = true;    // the measured orientation is the DMP's q_robot (stopping, coupling)
  // The joint servo's first-order time constant (s) the limits allow for: a
  // lagging arm carries on after a command, so the position limits are kept
  // for where it comes to rest if zero is commanded from now on (0: the arm
  // moves at the commanded velocity).
  double servo_time_constant = 0.0;
  long log_capacity = 0;            // rows of the log ring: 0 keeps every cycle, N the last N (<= kMaxLogRows)

  void validate() const;
};

// Timing of a run, in seconds: medians and p99 over the kept cycles, maxima
// and deadline misses over all. Reported, never asserted.
struct TimingStats {
  long cycles = 0;
  double compute_median = 0, compute_p99 = 0, compute_max = 0;
  double lateness_median = 0, lateness_p99 = 0, lateness_max = 0;
  long deadline_misses = 0;
  bool realtime = false;
  std::string realtime_message;
  // Why the run stopped before its end (empty: it ran to its end). The loop
  // stops, with zero joint velocity commanded, when the DMP's output or the
  // joint command is not finite or the DMP's step fails; the log keeps every
  // cycle up to the stop.
  std::string stopped;
  std::string summary() const;
};

// At most this many cycles are kept in a loop's log (log_capacity); the
// loop's memory does not grow with its duration beyond it.
constexpr long kMaxLogRows = 1000000;

// The preallocated log: a ring of `capacity` rows, one a cycle (the last
// `capacity` cycles are kept), with each kept cycle's compute time and wake-up
// lateness. Rows come out in time order from ordered().
struct LoopLog {
  Eigen::VectorXd t;
  RowMatrix q, qdot, position;
  QuatStack orientation, q_dmp;
  Vec3Stack omega_dmp;
  RowMatrix y_dmp;
  Eigen::VectorXd compute, lateness;
  // bit 0: velocity scaled, bit 1: position clamped, bit 2: stopped (zero commanded)
  Eigen::Matrix<unsigned char, Eigen::Dynamic, 1> limit_flags;

  Eigen::Index written = 0;  // cycles logged so far

  void allocate(Eigen::Index capacity, int dof);
  Eigen::Index capacity() const { return t.size(); }
  Eigen::Index rows() const { return std::min(written, capacity()); }
  Eigen::Index slot(Eigen::Index cycle) const { return cycle % capacity(); }
  // The ring rotated so that row 0 is the oldest kept cycle (allocates; after the run).
  LoopLog ordered() const;
  void write_csv(const std::string& path) const;  // throws FileError (safe_file.hpp)
};

// What the loop needs of a DMP: the reference of its current sample, a step
// with the measured orientation, and its owner. An orientation kind
// (OrientationDMP, RhythmicOrientationDMP) gives no position: the loop holds
// the flange where it starts; a Cartesian kind (CartesianDMP,
// RhythmicCartesianDMP, 3-D positions) gives both.
class LoopDmp {
 public:
  virtual ~LoopDmp() = default;
  // t, orientation and omega of the current sample, and position and
  // velocity where the DMP has them (then true).
  virtual bool reference(double& t, Pose& pose, Eigen::Vector3d& velocity, Vec3& omega) const = 0;
  virtual void step(double period, const Quat* q_robot) = 0;
  virtual Owner& owner() = 0;
};

// The LoopDmp of one of qdmp's DMPs (rt_loop.hpp).
template <class Dmp>
std::unique_ptr<LoopDmp> loop_dmp_of(Dmp& dmp);

class ControlLoop {
 public:
  // The pose from the DMP (LoopDmp: an orientation kind holds the flange
  // position where it starts; a Cartesian kind needs 3-D positions).
  template <class Dmp>
  ControlLoop(KinematicChain& chain, RobotInterface& robot, Dmp& dmp, const LoopConfig& config)
      : chain_(chain), robot_(robot), dmp_(loop_dmp_of(dmp)) {
    init(config);
  }

  Eigen::Index cycles() const { return cycles_; }
  // Allocates the log and reads the start pose; run() calls it.
  void prepare();
  // One cycle at index k (k < cycles()): read, FK, Jacobian, IK, limits,
  // command, log, DMP step. Allocates nothing. False when the run must stop
  // (stop_reason()): the cycle then commanded zero velocity; a DMP step that
  // fails stops the run at the next cycle, which commands zero.
  bool cycle(Eigen::Index k);
  const std::string& stop_reason() const { return stop_reason_; }
  // A flag the run watches (set by a signal handler, say): once it is
  // nonzero the next cycle commands zero velocity and the run stops.
  void watch(const volatile std::sig_atomic_t* stop_request) { stop_request_ = stop_request; }
  // prepare(), then every cycle at its deadline; the DMP should be reset().
  TimingStats run();
  const LoopLog& log() const { return log_; }

 private:
  void init(const LoopConfig& config);

  KinematicChain& chain_;
  RobotInterface& robot_;
  std::unique_ptr<LoopDmp> dmp_;
  LoopConfig config_;
  Eigen::Index cycles_ = 0;
  LoopLog log_;
  JointVector q_, qdot_;
  JointVector q_previous_, at_rest_;  // the last reading; where the joints stop if zero is commanded now
  double coast_ = 0.0;                // periods a servo carries a velocity on after zero is commanded
  Jacobian6 jacobian_;
  LimitedVelocityIk ik_;
  Pose measured_, reference_;
  Eigen::Vector3d hold_position_ = Eigen::Vector3d::Zero();
  std::string stop_reason_;  // empty while the run goes on
  const volatile std::sig_atomic_t* stop_request_ = nullptr;
};

}  // namespace qdmp::robot
