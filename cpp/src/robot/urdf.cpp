// KinematicChain::from_urdf: a URDF file read with urdfdom (no ROS), its
// joints from a base link to a tip link converted to a KDL chain in our code.
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "qdmp/errors.hpp"
#include "qdmp/robot/kinematics.hpp"

namespace qdmp::robot {

namespace {
KDL::Frame to_kdl(const urdf::Pose& pose) {
  double x, y, z, w;
  pose.rotation.getQuaternion(x, y, z, w);
  return KDL::Frame(KDL::Rotation::Quaternion(x, y, z, w), KDL::Vector(pose.position.x, pose.position.y, pose.position.z));
}
}  // namespace

KinematicChain KinematicChain::from_urdf(const std::string& path, const std::string& base_link,
                                         const std::string& tip_link) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(path);
  if (!model) fail("path", path + " is not a readable URDF file");
  if (!model->getLink(base_link)) fail("base_link", "no link named '" + base_link + "' in " + path);
  urdf::LinkConstSharedPtr link = model->getLink(tip_link);
  if (!link) fail("tip_link", "no link named '" + tip_link + "' in " + path);

  // Walk from the tip up to the base, then build the chain base first.
  std::vector<urdf::LinkConstSharedPtr> links;
  while (link && link->name != base_link) {
    links.push_back(link);
    link = link->getParent();
  }
  if (!link) fail("base_link", "'" + base_link + "' is not an ancestor of '" + tip_link + "'");
  std::reverse(links.begin(), links.end());

  KDL::Chain chain;
  std::vector<double> lower, upper, velocity;
  for (const auto& child : links) {
    const urdf::JointConstSharedPtr joint = child->parent_joint;
    const KDL::Frame origin = to_kdl(joint->parent_to_joint_origin_transform);
    switch (joint->type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: {
        const KDL::Vector axis(joint->axis.x, joint->axis.y, joint->axis.z);
        const double axis_length = axis.Norm();
        if (!(std::isfinite(axis_length) && axis_length > 1e-9))
          fail("path", path + ": joint '" + joint->name + "' has no rotation axis (axis " + std::to_string(joint->axis.x) +
                           " " + std::to_string(joint->axis.y) + " " + std::to_string(joint->axis.z) + ")");
        // A velocity limit is what keeps the loop's command safe: it must be given and > 0.
        const double v = joint->limits ? joint->limits->velocity : 0.0;
        if (!(std::isfinite(v) && v > 0.0))
          fail("path", path + ": joint '" + joint->name + "' needs a velocity limit > 0 (<limit velocity=\"...\"/>), got " +
                           (joint->limits ? std::to_string(v) : std::string("none")));
        chain.addSegment(KDL::Segment(child->name, KDL::Joint(joint->name, origin.p, origin.M * (axis / axis_length), KDL::Joint::RotAxis),
                                      origin));
        const bool bounded = joint->type == urdf::Joint::REVOLUTE && joint->limits;
        lower.push_back(bounded ? joint->limits->lower : -1e9);
        upper.push_back(bounded ? joint->limits->upper : 1e9);
        velocity.push_back(v);
        break;
      }
      case urdf::Joint::FIXED:
        chain.addSegment(KDL::Segment(child->name, KDL::Joint(joint->name, KDL::Joint::None), origin));
        break;
      default:
        fail("path", "joint '" + joint->name + "' is neither revolute, continuous nor fixed: not supported");
    }
  }
  JointLimits limits;
  limits.lower = Eigen::Map<const Eigen::VectorXd>(lower.data(), static_cast<Eigen::Index>(lower.size()));
  limits.upper = Eigen::Map<const Eigen::VectorXd>(upper.data(), static_cast<Eigen::Index>(upper.size()));
  limits.velocity = Eigen::Map<const Eigen::VectorXd>(velocity.data(), static_cast<Eigen::Index>(velocity.size()));
  return KinematicChain(chain, limits);
}

}  // namespace qdmp::robot
