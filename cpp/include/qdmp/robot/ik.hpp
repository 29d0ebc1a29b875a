// Differential inverse kinematics: damped least-squares pseudo-inverse,
// joint limits (clamped and reported, never silently), closed-loop
// correction (CLIK), and a position IK built on them.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "qdmp/errors.hpp"
#include "qdmp/lie/quaternion.hpp"
#include "qdmp/robot/kinematics.hpp"

namespace qdmp::robot {

// qdot = J^T (J J^T + lambda^2 I)^-1 twist. With `manipulability_damping`,
// lambda^2 = damping^2 (1 - (w / threshold)^2) when the manipulability
// w = sqrt(det(J J^T)) falls below `threshold`, and a small floor otherwise
// (Nakamura & Hanafusa), so the solution is exact away from singularities
// and bounded near them.
struct DampingOptions {
  double damping = 1e-2;
  bool manipulability_damping = false;
  double threshold = 1e-2;
  static constexpr double kFloor = 1e-10;

  void validate() const {
    require(std::isfinite(damping) && damping >= 0.0, "damping", "must be a finite number >= 0");
    require_positive(threshold, "threshold");
  }
};

// sqrt(det(A)) of A = J J^T, symmetric positive semi-definite: det(A) is the
// product of the pivots of its LDL^T factorisation (a general LU is not needed).
inline double manipulability_of(const Eigen::Matrix<double, 6, 6>& A) {
  return std::sqrt(std::max(0.0, A.ldlt().vectorD().prod()));
}

inline double manipulability(const Jacobian6& J) {
  const Eigen::Matrix<double, 6, 6> A = J * J.transpose();
  return manipulability_of(A);
}

// Writes qdot (size J.cols(), preallocated). Allocates nothing.
inline void damped_pinv_solve(const Jacobian6& J, const Vec6& twist, const DampingOptions& options,
                              JointVector& qdot) {
  Eigen::Matrix<double, 6, 6> A;
  A.noalias() = J * J.transpose();
  double lambda2 = options.damping * options.damping;
  if (options.manipulability_damping) {
    const double w = manipulability_of(A);
    const double ratio = w / options.threshold;
    lambda2 = ratio < 1.0 ? lambda2 * (1.0 - ratio * ratio) : 0.0;
  }
  A.diagonal().array() += lambda2 + DampingOptions::kFloor;
  const Vec6 y = A.ldlt().solve(twist);
  qdot.noalias() = J.transpose() * y;
}

// Redundancy resolution for joint-limit avoidance (Liegeois' gradient
// projection): the joint step s = -gain (q - mid) / half_range^2, the descent
// of H(q) = sum ((q_i - mid_i) / half_range_i)^2 / 2, projected into the null
// space of J by (I - J^+ J) with the damped J^+ = J^T (J J^T + lambda^2 I)^-1,
// is added to qdot: the task (the twist) is unchanged, and the self-motion of
// a redundant arm keeps its joints away from their limits. The projection is
// applied as s - J^T (J J^T + lambda^2 I)^-1 (J s): two products with J and
// one 6x6 solve of a vector, rather than forming J^+ and the dof x dof
// projector. Only the joints of `free` (1 free, 0 held) move: J's columns of
// held joints must be zero. Allocates nothing once allocate(dof) has run.
class LimitAvoidance {
 public:
  void allocate(int dof) { step_.setZero(dof); }

  void add(const Jacobian6& J, const DampingOptions& options, const JointVector& q, const JointLimits& limits,
           double gain, JointVector& qdot) {
    add(J, options, q, limits, gain, JointVector::Ones(q.size()), qdot);
  }

  template <class Free>
  void add(const Jacobian6& J, const DampingOptions& options, const JointVector& q, const JointLimits& limits,
           double gain, const Free& free, JointVector& qdot) {
    if (!(gain > 0.0) || free.sum() <= 6.0) return;  // no redundancy to use
    for (Eigen::Index i = 0; i < q.size(); ++i) {
      const double mid = 0.5 * (limits.upper[i] + limits.lower[i]), half = 0.5 * (limits.upper[i] - limits.lower[i]);
      step_[i] = -gain * free[i] * (q[i] - mid) / (half * half);
    }
    Eigen::Matrix<double, 6, 6> A;
    A.noalias() = J * J.transpose();
    A.diagonal().array() += options.damping * options.damping + DampingOptions::kFloor;
    Vec6 task;
    task.noalias() = J * step_;
    ldlt_.compute(A);
    const Vec6 y = ldlt_.solve(task);
    qdot += step_;
    qdot.noalias() -= J.transpose() * y;
  }

 private:
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt_;
  JointVector step_;
};

// What apply_limits changed, for the log.
struct LimitReport {
  bool velocity_scaled = false;
  bool position_clamped = false;
  bool not_finite = false;  // the command (or the joint reading) was not finite: zero was commanded
  unsigned char flags() const {
    return (velocity_scaled ? 1u : 0u) | (position_clamped ? 2u : 0u) | (not_finite ? 4u : 0u);
  }
};

// The velocities joint i may take this period: at most its velocity limit,
// and none that carries it past [lower, upper] from q_i (q_i + qdot dt stays
// within them); a joint outside its range and more than a step away moves
// back at its velocity limit (lo == hi).
inline void joint_bounds(const JointVector& q, const JointLimits& limits, double dt, Eigen::Index i, double& lo,
                         double& hi) {
  const double v = limits.velocity[i];
  lo = std::max(-v, (limits.lower[i] - q[i]) / dt);
  hi = std::min(v, (limits.upper[i] - q[i]) / dt);
  if (lo > hi) lo = hi = q[i] > limits.upper[i] ? -v : v;
}

// The velocities that keep joint i within [lower, upper] this period
// (q_i + qdot dt), where that is tighter than its velocity limit (a bound
// past it is left open: scaling the command down to the velocity limits
// keeps the joint inside); a joint outside its range and more than a step
// away moves back at its velocity limit (lo == hi).
inline void position_bounds(const JointVector& q, const JointLimits& limits, double dt, Eigen::Index i, double& lo,
                            double& hi) {
  const double v = limits.velocity[i];
  lo = (limits.lower[i] - q[i]) / dt;
  hi = (limits.upper[i] - q[i]) / dt;
  if (lo > hi) {
    lo = hi = q[i] > limits.upper[i] ? -v : v;
    return;
  }
  if (lo <= -v) lo = -std::numeric_limits<double>::infinity();
  if (hi >= v) hi = std::numeric_limits<double>::infinity();
}

// Makes qdot respect both limits: first scales it uniformly (keeping its
// direction) so that no joint exceeds its velocity limit, then clamps each
// joint to the velocities that keep q + qdot dt within [lower, upper] without
// exceeding the velocity limit; a joint already outside its range (which the
// loop refuses at the start) is moved back at most at its velocity limit. So
// after this |qdot_i| <= velocity_i always, and the next position is within
// the range whenever one step at the velocity limit can reach it. A command
// or joint reading that is not finite gives zero velocity (not_finite), never
// NaN. Allocates nothing.
inline LimitReport apply_limits(const JointVector& q, JointVector& qdot, const JointLimits& limits, double dt) {
  LimitReport report;
  if (!(qdot.allFinite() && q.allFinite())) {
    qdot.setZero();
    report.not_finite = true;
    return report;
  }
  double scale = 1.0;
  for (Eigen::Index i = 0; i < qdot.size(); ++i) {
    const double v = std::abs(qdot[i]);
    if (v > limits.velocity[i]) scale = std::min(scale, limits.velocity[i] / v);
  }
  if (scale < 1.0) {
    qdot *= scale;
    report.velocity_scaled = true;
  }
  for (Eigen::Index i = 0; i < qdot.size(); ++i) {
    double lo, hi;
    joint_bounds(q, limits, dt, i, lo, hi);
    const double allowed = std::min(std::max(qdot[i], lo), hi);
    if (allowed != qdot[i]) {
      qdot[i] = allowed;
      report.position_clamped = true;
    }
  }
  return report;
}

// Velocity IK with the position limits as constraints (saturation in the
// null space, after Flacco, De Luca and Khatib, 2012): the twist is solved by
// the damped pseudo-inverse, plus LimitAvoidance's null-space step; while a
// joint would pass a position limit this period, the one furthest out
// (relative to its velocity limit) is held at the velocity that reaches the
// limit and the twist is solved again by the other joints for what it
// leaves. So a redundant arm keeps its task while one joint sits at a limit,
// wherever that is feasible inside the limits. apply_limits then has the last
// word: a command past the velocity limits is scaled down as a whole, which
// slows the task but keeps its direction (holding joints at their velocity
// limits instead sent the flange off course: 0.51 m against 0.10 m on a
// recording too fast for the arm), and the limits always win. `at_rest` is where the limits are checked
// (the joints, or where a lagging servo comes to rest); `q` where the
// avoidance step is taken. Allocates nothing once allocate(dof) has run.
class LimitedVelocityIk {
 public:
  void allocate(int dof) {
    free_.setOnes(dof);
    held_.setZero(dof);
    masked_.setZero(6, dof);
    avoidance_.allocate(dof);
  }

  LimitReport solve(const Jacobian6& J, const Vec6& twist, const DampingOptions& options, const JointVector& q,
                    const JointVector& at_rest, const JointLimits& limits, double dt, double avoidance_gain,
                    JointVector& qdot) {
    LimitReport report;
    free_.setOnes();
    held_.setZero();
    for (Eigen::Index round = 0; round <= q.size(); ++round) {
      masked_.noalias() = J * free_.asDiagonal();
      Vec6 left;
      left.noalias() = twist - J * held_;
      damped_pinv_solve(masked_, left, options, qdot);
      qdot += held_;
      avoidance_.add(masked_, options, q, limits, avoidance_gain, free_, qdot);
      Eigen::Index worst = -1;
      double worst_excess = 0.0, worst_bound = 0.0;
      for (Eigen::Index i = 0; i < q.size(); ++i) {
        if (free_[i] == 0.0) continue;
        double lo, hi;
        position_bounds(at_rest, limits, dt, i, lo, hi);
        const double excess = std::max(lo - qdot[i], qdot[i] - hi) / limits.velocity[i];
        if (excess > worst_excess) {
          worst = i;
          worst_excess = excess;
          worst_bound = qdot[i] < lo ? lo : hi;
        }
      }
      if (worst < 0 || !(worst_excess > kNegligibleExcess)) break;
      report.position_clamped = true;
      free_[worst] = 0.0;
      held_[worst] = worst_bound;
    }
    const LimitReport last = apply_limits(at_rest, qdot, limits, dt);
    report.velocity_scaled = report.velocity_scaled || last.velocity_scaled;
    report.position_clamped = report.position_clamped || last.position_clamped;
    report.not_finite = last.not_finite;
    return report;
  }

 private:
  // A joint this little past its bound (as a fraction of its velocity limit)
  // is rounding: apply_limits' final clamp takes it, without another solve.
  static constexpr double kNegligibleExcess = 1e-12;
  JointVector free_, held_;  // 1 for a free joint, 0 for a held one; held joints' velocities
  Jacobian6 masked_;         // J with the held joints' columns zero
  LimitAvoidance avoidance_;
};

// The CLIK twist: the reference velocity plus gains times the pose error,
// [v_ref + Kp (p_ref - p); omega_ref + Ko 2 log(Q_ref conj(Q))], base frame.
inline Vec6 clik_twist(const Pose& reference, const Eigen::Vector3d& v_ref, const Vec3& omega_ref, const Pose& measured,
                       double position_gain, double orientation_gain) {
  Vec6 twist;
  twist.head<3>() = v_ref + position_gain * (reference.position - measured.position);
  const Quat q_ref = quat::same_hemisphere(reference.orientation, measured.orientation);
  twist.tail<3>() = omega_ref + orientation_gain * quat::error(q_ref, measured.orientation);
  return twist;
}

namespace detail {

// Damped Newton steps on the CLIK error from q (limits respected); whether
// they reached `target` to `tolerance` (m and rad) within `max_iterations`.
inline bool newton_ik(KinematicChain& chain, const Pose& target, JointVector& q, double tolerance, int max_iterations) {
  JointVector dq(chain.dof());
  Jacobian6 J(6, chain.dof());
  Pose p;
  DampingOptions options;
  options.damping = 1e-3;
  const JointLimits limits{chain.limits().lower, chain.limits().upper, JointVector::Constant(chain.dof(), 1e9)};
  for (int it = 0; it < max_iterations; ++it) {
    chain.forward(q, p);
    const Vec6 err = clik_twist(target, Eigen::Vector3d::Zero(), Vec3::Zero(), p, 1.0, 1.0);
    if (err.norm() < tolerance) return true;
    chain.jacobian(q, J);
    damped_pinv_solve(J, err, options, dq);
    apply_limits(q, dq, limits, 1.0);
    q += dq;
  }
  return false;
}

}  // namespace detail

// The most Newton steps (and restarts) of one inverse kinematics call: a
// bound on its work.
constexpr int kMaxIkIterations = 1000000;
// The defaults of inverse_kinematics: the error it stops at (m and rad), the
// Newton steps from each start and the starts beyond the seed.
constexpr double kIkTolerance = 1e-10;
constexpr int kIkMaxIterations = 500, kIkRestarts = 64;

// Joint angles within the limits reaching `target`: damped Newton steps on
// the CLIK error from `q_init`, and where they do not converge (Newton finds the solution near its
// start, and a far pose may have none there), from `restarts` more starts spread
// over the joint ranges by a fixed pseudo-random sequence, so the answer is
// the same every run. Throws InvalidArgument when no start converges to
// `tolerance` (m and rad) within `max_iterations`. Not for the control loop.
inline JointVector inverse_kinematics(KinematicChain& chain, const Pose& target, const JointVector& q_init,
                                      double tolerance = kIkTolerance, int max_iterations = kIkMaxIterations,
                                      int restarts = kIkRestarts) {
  chain.check_joints(q_init, "q_init");
  require_positive(tolerance, "tolerance");
  require_in_range(max_iterations, 1, kMaxIkIterations, "max_iterations");
  require_in_range(restarts, 0, kMaxIkIterations, "restarts");
  const JointVector& lower = chain.limits().lower;
  const JointVector& upper = chain.limits().upper;
  // A seed outside the limits starts from the nearest joints inside them: the
  // steps keep q inside, so the answer always is (even where the seed itself
  // already reaches the pose).
  JointVector q = q_init.cwiseMax(lower).cwiseMin(upper);
  if (detail::newton_ik(chain, target, q, tolerance, max_iterations)) return q;
  std::mt19937 rng(20260);
  std::uniform_real_distribution<double> unit(0.05, 0.95);  // inside the ranges, off the limits
  for (int start = 0; start < restarts; ++start) {
    for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = lower[i] + unit(rng) * (upper[i] - lower[i]);
    if (detail::newton_ik(chain, target, q, tolerance, max_iterations)) return q;
  }
  fail("target", "inverse kinematics did not converge from the seed nor from " + std::to_string(restarts) +
                     " other starts (unreachable pose or a joint limit in the way)");
}

}  // namespace qdmp::robot
