// qdmp._robot, the bindings of qdmp::robot: the LWR4+ (or any DH/URDF chain),
// differential IK, and the control loop, run in C++ with the GIL released. A
// module of its own beside qdmp._core, whose DMP types it takes (pybind11's
// registry is shared): qdmp without its robot part is qdmp without this file.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "qdmp/paper/experiment.hpp"
#include "qdmp/robot/ik.hpp"
#include "qdmp/robot/kinematics.hpp"
#include "qdmp/robot/rt_loop.hpp"

namespace py = pybind11;
using namespace qdmp;
using namespace qdmp::robot;

namespace {

py::dict timing_dict(const TimingStats& s) {
  py::dict d;
  d["cycles"] = s.cycles;
  d["compute_median_s"] = s.compute_median;
  d["compute_p99_s"] = s.compute_p99;
  d["compute_max_s"] = s.compute_max;
  d["lateness_median_s"] = s.lateness_median;
  d["lateness_p99_s"] = s.lateness_p99;
  d["lateness_max_s"] = s.lateness_max;
  d["deadline_misses"] = s.deadline_misses;
  d["realtime"] = s.realtime;
  d["realtime_message"] = s.realtime_message;
  d["summary"] = s.summary();
  d["stopped"] = s.stopped;
  return d;
}

template <class Dmp>
py::tuple run(Dmp& dmp, KinematicChain& chain, const JointVector& q0, const LoopConfig& config,
              double servo_time_constant) {
  chain.check_within_limits(q0, "q_joints0");
  SimulatedArm robot(q0, servo_time_constant);
  LoopConfig lagging = config;  // the limits allow for the simulated servo's lag
  lagging.servo_time_constant = servo_time_constant;
  ControlLoop loop(chain, robot, dmp, lagging);
  TimingStats stats;
  {
    py::gil_scoped_release release;
    stats = loop.run();
  }
  const LoopLog log = loop.log().ordered();
  return py::make_tuple(log.t, log.q, log.qdot, log.position, log.orientation, log.q_dmp, log.omega_dmp,
                        log.y_dmp, log.limit_flags, log.compute, log.lateness, timing_dict(stats));
}

}  // namespace

PYBIND11_MODULE(_robot, r) {
  r.doc() = "qdmp's robot part: KDL kinematics, differential IK and the control loop. Use qdmp.robot.";
  py::module_::import("qdmp._core");  // the DMP types run() takes
  py::class_<KinematicChain>(r, "KinematicChain")
      .def(py::init([](const Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>& dh, const JointVector& lower,
                       const JointVector& upper, const JointVector& velocity) {
             std::vector<DHRow> rows;
             for (Eigen::Index i = 0; i < dh.rows(); ++i) rows.push_back({dh(i, 0), dh(i, 1), dh(i, 2), dh(i, 3)});
             return KinematicChain(rows, JointLimits{lower, upper, velocity});
           }),
           py::arg("dh"), py::arg("lower"), py::arg("upper"), py::arg("velocity"))
      .def_static("from_urdf", &KinematicChain::from_urdf, py::arg("path"), py::arg("base_link"), py::arg("tip_link"))
      .def_static("lwr4p", &lwr4p)
      .def_property_readonly("dof", &KinematicChain::dof)
      .def_property_readonly("lower", [](const KinematicChain& c) { return c.limits().lower; })
      .def_property_readonly("upper", [](const KinematicChain& c) { return c.limits().upper; })
      .def_property_readonly("velocity_limits", [](const KinematicChain& c) { return c.limits().velocity; })
      .def("fk", [](KinematicChain& c, const JointVector& q) {
        c.check_joints(q, "q");
        const Pose p = c.forward(q);
        return py::make_tuple(p.position, p.orientation);
      }, py::arg("q"))
      .def("jacobian", [](KinematicChain& c, const JointVector& q) {
        c.check_joints(q, "q");
        return Eigen::MatrixXd(c.jacobian(q));
      }, py::arg("q"))
      .def("ik_velocity",
           [](KinematicChain& c, const JointVector& q, const Eigen::Vector3d& v, const Vec3& omega, double damping,
              bool manipulability_damping, double threshold) {
             c.check_joints(q, "q");
             DampingOptions d;
             d.damping = damping;
             d.manipulability_damping = manipulability_damping;
             d.threshold = threshold;
             d.validate();
             Vec6 twist;
             twist << v, omega;
             JointVector qdot(c.dof());
             damped_pinv_solve(c.jacobian(q), twist, d, qdot);
             return qdot;
           },
           py::arg("q"), py::arg("v"), py::arg("omega"), py::arg("damping"), py::arg("manipulability_damping"),
           py::arg("threshold"))
      .def("inverse_kinematics",
           [](KinematicChain& c, const Eigen::Vector3d& position, const Quat& orientation, const JointVector& q_init,
              double tolerance, int max_iterations) {
             return inverse_kinematics(c, Pose{position, quat::checked_unit(orientation, "orientation")}, q_init,
                                       tolerance, max_iterations);
           },
           py::arg("position"), py::arg("orientation"), py::arg("q_init"), py::arg("tolerance"),
           py::arg("max_iterations"))
      .def("apply_limits", [](const KinematicChain& c, const JointVector& q, JointVector qdot, double dt) {
        c.check_joints(q, "q");
        c.check_joints(qdot, "qdot");
        require_positive(dt, "dt");
        const LimitReport rep = apply_limits(q, qdot, c.limits(), dt);
        return py::make_tuple(qdot, rep.velocity_scaled, rep.position_clamped);
      }, py::arg("q"), py::arg("qdot"), py::arg("dt"));

  const LoopConfig loop;
  py::class_<LoopConfig>(r, "LoopConfig")
      .def(py::init([](double period, double duration, bool wall_clock, bool realtime, double damping,
                       bool manipulability_damping, bool clik, double position_gain, double orientation_gain,
                       bool feed_robot_to_dmp, long log_capacity, double limit_avoidance_gain) {
             LoopConfig c;
             c.period = period;
             c.duration = duration;
             c.wall_clock = wall_clock;
             c.realtime = realtime;
             c.damping.damping = damping;
             c.damping.manipulability_damping = manipulability_damping;
             c.clik = clik;
             c.position_gain = position_gain;
             c.orientation_gain = orientation_gain;
             c.feed_robot_to_dmp = feed_robot_to_dmp;
             c.log_capacity = log_capacity;
             c.limit_avoidance_gain = limit_avoidance_gain;
             c.validate();
             return c;
           }),
           py::arg("period") = loop.period, py::arg("duration") = loop.duration, py::arg("wall_clock") = loop.wall_clock,
           py::arg("realtime") = loop.realtime, py::arg("damping") = loop.damping.damping,
           py::arg("manipulability_damping") = loop.damping.manipulability_damping, py::arg("clik") = loop.clik,
           py::arg("position_gain") = loop.position_gain, py::arg("orientation_gain") = loop.orientation_gain,
           py::arg("feed_robot_to_dmp") = loop.feed_robot_to_dmp, py::arg("log_capacity") = loop.log_capacity,
           py::arg("limit_avoidance_gain") = loop.limit_avoidance_gain)
      .def_readonly("period", &LoopConfig::period)
      .def_readonly("duration", &LoopConfig::duration)
      .def_readonly("wall_clock", &LoopConfig::wall_clock)
      .def_readonly("realtime", &LoopConfig::realtime)
      .def_property_readonly("damping", [](const LoopConfig& c) { return c.damping.damping; })
      .def_property_readonly("manipulability_damping",
                             [](const LoopConfig& c) { return c.damping.manipulability_damping; })
      .def_property_readonly("threshold", [](const LoopConfig& c) { return c.damping.threshold; })
      .def_readonly("clik", &LoopConfig::clik)
      .def_readonly("position_gain", &LoopConfig::position_gain)
      .def_readonly("orientation_gain", &LoopConfig::orientation_gain)
      .def_readonly("feed_robot_to_dmp", &LoopConfig::feed_robot_to_dmp)
      .def_readonly("servo_time_constant", &LoopConfig::servo_time_constant)
      .def_readonly("log_capacity", &LoopConfig::log_capacity)
      .def_readonly("limit_avoidance_gain", &LoopConfig::limit_avoidance_gain);
  r.attr("IK_TOLERANCE") = kIkTolerance;
  r.attr("IK_MAX_ITERATIONS") = kIkMaxIterations;

  // The paper's experiment setting, defined once in robot/experiment.hpp.
  r.attr("EXPERIMENT_SEED") = experiment_seed();
  r.def("experiment_demo", [] {
    const Demo d = kinesthetic_demo(experiment_demo_spec());
    return py::make_tuple(d.t, d.q, d.y);
  });
  r.def("experiment_start", &experiment_start, py::arg("chain"), py::arg("q0"),
        "Joint angles with the flange at the experiment seed's position and orientation q0.");
  // One loop for every kind that gives an orientation (ControlLoop's LoopDmp).
  r.def("run", &run<OrientationDMP>, py::arg("dmp"), py::arg("chain"), py::arg("q_joints0"), py::arg("config"),
        py::arg("servo_time_constant"));
  r.def("run", &run<CartesianDMP>, py::arg("dmp"), py::arg("chain"), py::arg("q_joints0"), py::arg("config"),
        py::arg("servo_time_constant"));
  r.def("run", &run<RhythmicOrientationDMP>, py::arg("dmp"), py::arg("chain"), py::arg("q_joints0"),
        py::arg("config"), py::arg("servo_time_constant"));
  r.def("run", &run<RhythmicCartesianDMP>, py::arg("dmp"), py::arg("chain"), py::arg("q_joints0"),
        py::arg("config"), py::arg("servo_time_constant"));
}
