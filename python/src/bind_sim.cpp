// Bindings of sim.hpp: the simulated robot (29) stepped with an orientation DMP in C++.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "qdmp/paper/sim.hpp"

namespace py = pybind11;
using namespace qdmp;

void bind_sim(py::module_& m) {
  py::module_ s = m.def_submodule("sim", "Simulated robot under disturbance, eq. (29)");
  // The defaults, defined once in sim.hpp.
  const TrapezoidalDisturbance d;
  const SimulatedRobot robot;
  s.attr("DEFAULT_DISTURBANCE") = py::make_tuple(d.start, d.rise, d.hold, d.fall, d.amplitude);
  s.attr("DEFAULT_STIFFNESS") = robot.stiffness;
  s.attr("DEFAULT_DAMPING") = robot.damping;
  s.def("trapezoid",
        [](const Eigen::VectorXd& t, double start, double rise, double hold, double fall, const Vec3& amplitude) {
          TrapezoidalDisturbance d{start, rise, hold, fall, amplitude};
          d.validate();
          Vec3Stack out(t.size(), 3);
          for (Eigen::Index k = 0; k < t.size(); ++k) out.row(k) = d(t[k]).transpose();
          return out;
        },
        py::arg("t"), py::arg("start"), py::arg("rise"), py::arg("hold"), py::arg("fall"), py::arg("amplitude"));
  s.def("run",
        [](OrientationDMP& dmp, double dt, Eigen::Index n, double stiffness, double damping, double start, double rise,
           double hold, double fall, const Vec3& amplitude) {
          require(n >= 1, "duration", "gives no samples");
          const SimulatedRobot robot{stiffness, damping};
          const TrapezoidalDisturbance disturbance{start, rise, hold, fall, amplitude};
          Eigen::VectorXd t(n), x(n), tau(n);
          QuatStack qd(n, 4), qr(n, 4);
          Vec3Stack wd(n, 3), wr(n, 3);
          {
            py::gil_scoped_release release;
            simulate(dmp, robot, disturbance, dt, t, qd, qr, wd, wr, x, tau);
          }
          return py::make_tuple(t, qd, qr, wd, wr, x, tau);
        },
        py::arg("dmp"), py::arg("dt"), py::arg("n"), py::arg("stiffness"), py::arg("damping"), py::arg("start"),
        py::arg("rise"), py::arg("hold"), py::arg("fall"), py::arg("amplitude"));
}
