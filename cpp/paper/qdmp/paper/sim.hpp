// A simulated robot under disturbance, eq. (29), stepped together with an
// orientation DMP: the setting of the paper's figs. 7 and 8.
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "qdmp/errors.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/lie/quaternion.hpp"

namespace qdmp {

// A trapezoid in time, the same in each direction scaled by `amplitude`:
// 0 before `start`, rising linearly over `rise`, flat for `hold`, falling over
// `fall`, 0 after.
struct TrapezoidalDisturbance {
  double start = 0.3;
  double rise = 0.1;
  double hold = 0.4;
  double fall = 0.1;
  Vec3 amplitude = Vec3::Constant(20.0);

  void validate() const {
    require(std::isfinite(start) && start >= 0.0, "start", "must be a finite time >= 0");
    require(std::isfinite(rise) && rise >= 0.0, "rise", "must be a finite duration >= 0");
    require(std::isfinite(hold) && hold >= 0.0, "hold", "must be a finite duration >= 0");
    require(std::isfinite(fall) && fall >= 0.0, "fall", "must be a finite duration >= 0");
    require_all_finite(amplitude, "amplitude");
  }

  double level(double t) const {
    const double s = t - start;
    if (s <= 0.0) return 0.0;
    if (s < rise) return s / rise;
    if (s <= rise + hold) return 1.0;
    if (s < rise + hold + fall) return 1.0 - (s - rise - hold) / fall;
    return 0.0;
  }

  Vec3 operator()(double t) const { return level(t) * amplitude; }
};

// The robot of (29): D (omega_robot - omega_dmp) + K 2 log(Q_robot conj(Q_dmp)) = u,
// a first-order tracker of the DMP's reference with stiffness K and damping D.
struct SimulatedRobot {
  double stiffness = 50.0;             // K
  double damping = 2.0 * std::sqrt(50.0);  // D

  void validate() const {
    require_positive(stiffness, "stiffness");
    require_positive(damping, "damping");
  }

  // omega_robot solved from (29).
  Vec3 omega(const Quat& q_robot, const Quat& q_dmp, const Vec3& omega_dmp, const Vec3& u) const {
    const Vec3 deviation = quat::error(quat::same_hemisphere(q_robot, q_dmp), q_dmp);
    return omega_dmp + (u - stiffness * deviation) / damping;
  }
};

// Steps robot and DMP together from the DMP's current state (call reset()
// first), `n` samples at dt, row 0 the start. Each step: the robot moves
// under the disturbance toward the DMP's current reference, then the DMP
// steps with the robot's new orientation as its input (phase stopping, tau
// adaptation and spatial coupling act through it). Outputs: one row a sample.
inline void simulate(OrientationDMP& dmp, const SimulatedRobot& robot, const TrapezoidalDisturbance& disturbance,
                     double dt, Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<QuatStack> q_dmp,
                     Eigen::Ref<QuatStack> q_robot, Eigen::Ref<Vec3Stack> omega_dmp, Eigen::Ref<Vec3Stack> omega_robot,
                     Eigen::Ref<Eigen::VectorXd> phase, Eigen::Ref<Eigen::VectorXd> tau) {
  require_positive(dt, "dt");
  robot.validate();
  disturbance.validate();
  Quat qr = dmp.sample().q;
  Vec3 wr = Vec3::Zero();
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    if (k > 0) {
      const OrientationSample before = dmp.sample();
      wr = robot.omega(qr, before.q, before.omega, disturbance(before.t));
      qr = quat::integrate(qr, wr, dt);
      qr.normalize();
      OrientationInput in;
      in.q_robot = &qr;
      dmp.step(dt, in);
    }
    const OrientationSample& s = dmp.sample();
    t[k] = s.t;
    q_dmp.row(k) = s.q.transpose();
    q_robot.row(k) = qr.transpose();
    omega_dmp.row(k) = s.omega.transpose();
    omega_robot.row(k) = wr.transpose();
    phase[k] = s.x;
    tau[k] = s.tau;
  }
}

}  // namespace qdmp
