// The control loop (control_loop.hpp) for qdmp's DMPs: an orientation kind
// (OrientationDMP, RhythmicOrientationDMP) or a Cartesian one (CartesianDMP,
// RhythmicCartesianDMP, 3-D positions), stepped with the measured orientation.
#pragma once

#include <memory>
#include <type_traits>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_dmp.hpp"
#include "qdmp/robot/control_loop.hpp"

namespace qdmp::robot {

template <class Dmp>
class LoopDmpOf final : public LoopDmp {
 public:
  static constexpr bool kCartesian = std::is_same_v<typename Dmp::Sample, CartesianSample>;
  static_assert(kCartesian || std::is_same_v<typename Dmp::Sample, OrientationSample>,
                "the control loop drives an orientation or a Cartesian DMP");

  explicit LoopDmpOf(Dmp& dmp) : dmp_(dmp) {
    if constexpr (kCartesian)
      require(dmp.system().dims() == 3, "dmp", "a Cartesian DMP driving the arm needs 3-D positions");
  }
  bool reference(double& t, Pose& pose, Eigen::Vector3d& velocity, Vec3& omega) const override {
    const auto& s = dmp_.sample();
    t = s.t;
    pose.orientation = s.q;
    omega = s.omega;
    if constexpr (kCartesian) {
      pose.position = s.y.template head<3>();
      velocity = s.yd.template head<3>();
    }
    return kCartesian;
  }
  void step(double period, const Quat* q_robot) override {
    if constexpr (kCartesian) {
      CartesianInput in;
      in.orientation.q_robot = q_robot;
      dmp_.step(period, in);
    } else {
      OrientationInput in;
      in.q_robot = q_robot;
      dmp_.step(period, in);
    }
  }
  Owner& owner() override { return dmp_.owner(); }

 private:
  Dmp& dmp_;
};

template <class Dmp>
std::unique_ptr<LoopDmp> loop_dmp_of(Dmp& dmp) {
  return std::make_unique<LoopDmpOf<Dmp>>(dmp);
}

}  // namespace qdmp::robot
