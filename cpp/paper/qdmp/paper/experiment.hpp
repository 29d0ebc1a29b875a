// The paper's experiment (section 5) on the LWR4+: its demo, and the joint
// start that reaches its start orientation. One place for qdmp-rt, the
// tests, the benchmarks and the Python bindings.
#pragma once

#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/robot/ik.hpp"
#include "qdmp/robot/kinematics.hpp"

namespace qdmp::robot {

// The embedded demo generator from the experiment's Q0 to Qg, over 5 s: a
// hand-guided pace that stays within the arm's joint-velocity limits.
inline DemoSpec experiment_demo_spec() {
  DemoSpec spec;
  spec.q0 = Quat(0.6659, 0.5281, 0.4669, -0.2443);
  spec.goal = Quat(0.146, 0.5587, 0.5857, 0.5688);
  spec.duration = 5.0;
  spec.samples = 5001;
  return spec;
}

// IK seed for the experiment's start, found by a search: its solution keeps
// every joint at least 26% of its range from its limits over the whole run.
inline JointVector experiment_seed() {
  JointVector seed(7);
  seed << -1.4, 1.0, 0.5, 1.1, -0.4, -1.0, 0.7;
  return seed;
}

// Joint angles with the flange at the seed's position and orientation q0.
inline JointVector experiment_start(KinematicChain& arm, const Quat& q0) {
  const JointVector seed = experiment_seed();
  return inverse_kinematics(arm, Pose{arm.forward(seed).position, q0}, seed);
}

}  // namespace qdmp::robot
