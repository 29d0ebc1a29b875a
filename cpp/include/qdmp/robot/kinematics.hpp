// Serial-arm kinematics through KDL: a chain from standard DH rows or a URDF
// file, forward kinematics to position + quaternion [w, x, y, z], and the
// geometric Jacobian (rows [v; omega] at the tip, in the base frame). The
// KUKA LWR4+ (standard DH table in kinematics.cpp) is built in.
#pragma once

#include <Eigen/Core>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <memory>
#include <string>
#include <vector>

#include "qdmp/ownership.hpp"
#include "qdmp/lie/quaternion.hpp"

namespace qdmp::robot {

using JointVector = Eigen::VectorXd;
using Jacobian6 = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

// One row of a standard Denavit-Hartenberg table (revolute joint about z).
struct DHRow {
  double a = 0.0;      // m
  double alpha = 0.0;  // rad
  double d = 0.0;      // m
  double theta = 0.0;  // rad, offset of the joint angle
};

// Joint position and velocity limits, one entry per joint (rad, rad/s).
struct JointLimits {
  JointVector lower, upper, velocity;
};

struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Quat orientation = quat::identity();
};

// A serial chain of revolute joints with its own preallocated KDL workspace:
// forward() and jacobian() allocate nothing. One owner at a time
// (ownership.hpp): a second thread's call while one is in progress, or while
// a control loop holds the chain, throws ConcurrentUse.
class KinematicChain {
 public:
  KinematicChain(const std::vector<DHRow>& rows, const JointLimits& limits);
  KinematicChain(const KDL::Chain& chain, const JointLimits& limits);
  KinematicChain(const KinematicChain& other);
  KinematicChain& operator=(const KinematicChain&) = delete;

  // A chain read from a URDF file with urdfdom (no ROS): the joints from
  // `base_link` to `tip_link`, limits from the file. Throws InvalidArgument.
  static KinematicChain from_urdf(const std::string& path, const std::string& base_link,
                                  const std::string& tip_link);

  int dof() const { return static_cast<int>(chain_.getNrOfJoints()); }
  const JointLimits& limits() const { return limits_; }
  const KDL::Chain& kdl_chain() const { return chain_; }

  // Flange pose at joint angles q.
  void forward(const JointVector& q, Pose& out);
  Pose forward(const JointVector& q) {
    Pose p;
    forward(q, p);
    return p;
  }

  // Geometric Jacobian at q: rows [v; omega] of the tip, base frame (KDL's convention).
  void jacobian(const JointVector& q, Jacobian6& out);
  Jacobian6 jacobian(const JointVector& q) {
    Jacobian6 J(6, dof());
    jacobian(q, J);
    return J;
  }

  void check_joints(const JointVector& q, const char* argument) const;
  // check_joints, and every joint within its position limits (naming the first that is not).
  void check_within_limits(const JointVector& q, const char* argument) const;

  // Held by a control loop for its whole run.
  Owner& owner() { return owner_; }

 private:
  void build_solvers();

  KDL::Chain chain_;
  JointLimits limits_;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk_;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac_solver_;
  KDL::JntArray joints_;
  KDL::Frame frame_;
  KDL::Jacobian jacobian_;
  Owner owner_;
};

// The KUKA LWR4+: standard DH, all a_i = 0,
// alpha = (pi/2, -pi/2, -pi/2, pi/2, pi/2, -pi/2, 0),
// d = (0.3105, 0, 0.400, 0, 0.390, 0, 0.078) m; limits +-170/120/170/120/170/120/170 deg,
// velocity limits 110, 110, 128, 128, 204, 184, 184 deg/s.
std::vector<DHRow> lwr4p_dh();
JointLimits lwr4p_limits();
KinematicChain lwr4p();

}  // namespace qdmp::robot
