// KinematicChain: building KDL chains from DH rows, and the LWR4+ table.
#include "qdmp/robot/kinematics.hpp"

#include <cmath>

#include "qdmp/errors.hpp"

namespace qdmp::robot {

namespace {
KDL::Chain chain_from_dh(const std::vector<DHRow>& rows) {
  require(!rows.empty(), "rows", "a chain needs at least one DH row");
  KDL::Chain chain;
  for (const DHRow& r : rows) {
    require(std::isfinite(r.a) && std::isfinite(r.alpha) && std::isfinite(r.d) && std::isfinite(r.theta), "rows",
            "DH parameters must be finite");
    chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::RotZ), KDL::Frame::DH(r.a, r.alpha, r.d, r.theta)));
  }
  return chain;
}

void check_limits(const JointLimits& limits, unsigned int dof) {
  const Eigen::Index n = dof;
  if (limits.lower.size() != n || limits.upper.size() != n || limits.velocity.size() != n)
    fail("limits", "must have one lower, upper and velocity limit per joint (" + std::to_string(n) + ")");
  require(limits.lower.allFinite() && limits.upper.allFinite() && limits.velocity.allFinite(), "limits",
          "must be finite");
  require((limits.lower.array() < limits.upper.array()).all(), "limits", "need lower < upper for every joint");
  require((limits.velocity.array() > 0.0).all(), "limits", "need velocity limits > 0");
}
}  // namespace

KinematicChain::KinematicChain(const std::vector<DHRow>& rows, const JointLimits& limits)
    : KinematicChain(chain_from_dh(rows), limits) {}

KinematicChain::KinematicChain(const KDL::Chain& chain, const JointLimits& limits) : chain_(chain), limits_(limits) {
  require(chain_.getNrOfJoints() > 0, "chain", "has no joints");
  check_limits(limits_, chain_.getNrOfJoints());
  build_solvers();
}

KinematicChain::KinematicChain(const KinematicChain& other) : chain_(other.chain_), limits_(other.limits_) {
  build_solvers();
}

void KinematicChain::build_solvers() {
  fk_ = std::make_unique<KDL::ChainFkSolverPos_recursive>(chain_);
  jac_solver_ = std::make_unique<KDL::ChainJntToJacSolver>(chain_);
  joints_ = KDL::JntArray(chain_.getNrOfJoints());
  jacobian_ = KDL::Jacobian(chain_.getNrOfJoints());
}

void KinematicChain::check_joints(const JointVector& q, const char* argument) const {
  if (q.size() != dof()) fail(argument, "must have " + std::to_string(dof()) + " joint angles, got " + std::to_string(q.size()));
  require_all_finite(q, argument);
}

void KinematicChain::check_within_limits(const JointVector& q, const char* argument) const {
  check_joints(q, argument);
  for (Eigen::Index i = 0; i < q.size(); ++i)
    if (!(q[i] >= limits_.lower[i] && q[i] <= limits_.upper[i]))
      fail(argument, "joint " + std::to_string(i + 1) + " is at " + std::to_string(q[i]) +
                         " rad, outside its limits [" + std::to_string(limits_.lower[i]) + ", " +
                         std::to_string(limits_.upper[i]) + "]");
}

void KinematicChain::forward(const JointVector& q, Pose& out) {
  const Hold hold(owner_, "chain");
  joints_.data = q;
  fk_->JntToCart(joints_, frame_);
  out.position = Eigen::Vector3d(frame_.p.x(), frame_.p.y(), frame_.p.z());
  Mat3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = frame_.M(r, c);
  out.orientation = quat::from_rotation_matrix(R);
}

void KinematicChain::jacobian(const JointVector& q, Jacobian6& out) {
  const Hold hold(owner_, "chain");
  joints_.data = q;
  jac_solver_->JntToJac(joints_, jacobian_);
  out = jacobian_.data;
}

std::vector<DHRow> lwr4p_dh() {
  const double h = kPi / 2;
  return {{0, h, 0.3105, 0}, {0, -h, 0, 0}, {0, -h, 0.400, 0}, {0, h, 0, 0},
          {0, h, 0.390, 0},  {0, -h, 0, 0}, {0, 0, 0.078, 0}};
}

JointLimits lwr4p_limits() {
  const double deg = kPi / 180.0;
  JointLimits l;
  l.upper = (Eigen::VectorXd(7) << 170, 120, 170, 120, 170, 120, 170).finished() * deg;
  l.lower = -l.upper;
  l.velocity = (Eigen::VectorXd(7) << 110, 110, 128, 128, 204, 184, 184).finished() * deg;
  return l;
}

KinematicChain lwr4p() { return KinematicChain(lwr4p_dh(), lwr4p_limits()); }

}  // namespace qdmp::robot
