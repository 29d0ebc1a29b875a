// Bindings of the DMPs (position, orientation, Cartesian), their options and
// the embedded demo. Rollouts run in C++ with the GIL released and write
// straight into the numpy arrays they return.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>

#include "qdmp/cartesian_dmp.hpp"
#include "qdmp/example_demo.hpp"

namespace py = pybind11;
using namespace qdmp;

namespace {

using OptQuat = std::optional<Quat>;
using OptVec3 = std::optional<Vec3>;
using OptVec = std::optional<Eigen::VectorXd>;
using OptDouble = std::optional<double>;
using OptRows = std::optional<RowMatrix>;

py::array_t<double> rows(Eigen::Index n, Eigen::Index cols) {
  return py::array_t<double>({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(cols)});
}

template <class Matrix>
Eigen::Map<Matrix> map_rows(py::array_t<double>& a, Eigen::Index n, Eigen::Index cols) {
  return Eigen::Map<Matrix>(a.mutable_data(), n, cols);
}

FitOptions fit_options(Regression regression, double ridge, double scaling_atol, double scaling_rtol) {
  FitOptions o;
  o.regression = regression;
  o.ridge = ridge;
  o.scaling_atol = scaling_atol;
  o.scaling_rtol = scaling_rtol;
  return o;
}

#define QDMP_FIT_ARGS                                                                                   \
  py::arg("regression") = Regression::LocallyWeighted, py::arg("ridge") = 1e-9, py::arg("scaling_atol") = 1e-3, \
  py::arg("scaling_rtol") = 0.05

void bind_options(py::module_& m) {
  py::enum_<Formulation>(m, "Formulation").value("UDE", Formulation::Ude).value("ERROR", Formulation::Error);
  py::enum_<LinearGate>(m, "LinearGate").value("NONE", LinearGate::None).value("PHASE", LinearGate::Phase);
  py::enum_<Regression>(m, "Regression")
      .value("LOCALLY_WEIGHTED", Regression::LocallyWeighted)
      .value("RIDGE", Regression::RidgeLeastSquares);
  py::enum_<Stop>(m, "Stop").value("NONE", Stop::None).value("PHASE", Stop::Phase).value("TAU", Stop::Tau);
  py::enum_<Coupling>(m, "Coupling").value("NONE", Coupling::None).value("SPATIAL", Coupling::Spatial);

  py::class_<Gains>(m, "Gains")
      .def(py::init([](double alpha_z, double beta_z, double alpha_x) {
             Gains g{alpha_z, beta_z, alpha_x};
             g.validate();
             return g;
           }),
           py::arg("alpha_z") = 60.0, py::arg("beta_z") = 15.0, py::arg("alpha_x") = kDefaultAlphaX)
      .def_readonly("alpha_z", &Gains::alpha_z)
      .def_readonly("beta_z", &Gains::beta_z)
      .def_readonly("alpha_x", &Gains::alpha_x);

  py::class_<Modulation>(m, "Modulation")
      .def(py::init([](Stop stop, double stop_gain, Coupling coupling, double coupling_gain) {
             Modulation mod{stop, stop_gain, coupling, coupling_gain};
             mod.validate();
             return mod;
           }),
           py::arg("stop") = Stop::None, py::arg("stop_gain") = 0.0, py::arg("coupling") = Coupling::None,
           py::arg("coupling_gain") = 0.0)
      .def_readonly("stop", &Modulation::stop)
      .def_readonly("stop_gain", &Modulation::stop_gain)
      .def_readonly("coupling", &Modulation::coupling)
      .def_readonly("coupling_gain", &Modulation::coupling_gain);

  m.attr("DEFAULT_ALPHA_X") = kDefaultAlphaX;
  m.attr("MIN_DEMO_SAMPLES") = kMinDemoSamples;
  m.def("rollout_samples", &rollout_samples, py::arg("dt"), py::arg("duration"));
}

void bind_orientation(py::module_& m) {
  py::class_<OrientationModel>(m, "OrientationModel")
      .def(py::init<>())
      .def_readwrite("formulation", &OrientationModel::formulation)
      .def_readwrite("gains", &OrientationModel::gains)
      .def_readwrite("gate", &OrientationModel::gate)
      .def_readwrite("n_kernels", &OrientationModel::n_kernels)
      .def_readwrite("weights", &OrientationModel::weights)
      .def_readwrite("tau", &OrientationModel::tau)
      .def_readwrite("q0", &OrientationModel::q0)
      .def_readwrite("goal", &OrientationModel::goal)
      .def_readwrite("scaled", &OrientationModel::scaled);

  py::class_<OrientationSample>(m, "OrientationSample")
      .def_readonly("t", &OrientationSample::t)
      .def_readonly("x", &OrientationSample::x)
      .def_readonly("tau", &OrientationSample::tau)
      .def_readonly("q", &OrientationSample::q)
      .def_readonly("omega", &OrientationSample::omega)
      .def_readonly("domega", &OrientationSample::domega);

  py::class_<OrientationDMP>(m, "OrientationDMP")
      .def(py::init<Formulation, int, const Gains&, LinearGate>(), py::arg("formulation"), py::arg("n_kernels"),
           py::arg("gains"), py::arg("gate"))
      .def("fit",
           [](OrientationDMP& d, const Eigen::VectorXd& t, const QuatStack& q, const std::optional<Vec3Stack>& omega,
              const std::optional<Vec3Stack>& domega, Regression regression, double ridge, double atol, double rtol) {
             const FitOptions o = fit_options(regression, ridge, atol, rtol);
             if (omega.has_value() != domega.has_value()) fail("omega", "give omega and domega together, or neither");
             if (omega) d.fit(t, q, *omega, *domega, o);
             else d.fit(t, q, o);
           },
           py::arg("t"), py::arg("q"), py::arg("omega") = py::none(), py::arg("domega") = py::none(), QDMP_FIT_ARGS)
      .def_property("model", &OrientationDMP::model, &OrientationDMP::set_model)
      .def_property("modulation", &OrientationDMP::modulation, &OrientationDMP::set_modulation)
      .def_property_readonly("tau", &OrientationDMP::tau)
      .def_property_readonly("phase", &OrientationDMP::phase)
      .def_property_readonly("sample", &OrientationDMP::sample)
      .def_property_readonly("goal", [](const OrientationDMP& d) { return d.system().goal(); })
      .def_property_readonly("q0", [](const OrientationDMP& d) { return d.system().q0(); })
      .def("reset",
           [](OrientationDMP& d, OptQuat q0, OptQuat goal, OptDouble tau, OptVec3 omega0, bool align_goal) {
             d.reset(OrientationStart{q0, goal, tau, omega0, align_goal});
           },
           py::arg("q0") = py::none(), py::arg("goal") = py::none(), py::arg("tau") = py::none(),
           py::arg("omega0") = py::none(), py::arg("align_goal") = true)
      .def("set_goal", &OrientationDMP::set_goal, py::arg("goal"), py::arg("filter_gain") = 0.0,
           py::arg("align") = true)
      .def("step",
           [](OrientationDMP& d, double dt, OptQuat q_robot, OptVec3 z_c, OptVec3 e_c) {
             OrientationInput in{q_robot ? &*q_robot : nullptr, z_c ? &*z_c : nullptr, e_c ? &*e_c : nullptr};
             return d.step(dt, in);
           },
           py::arg("dt"), py::arg("q_robot") = py::none(), py::arg("z_c") = py::none(), py::arg("e_c") = py::none(),
           py::return_value_policy::copy)
      .def("rollout",
           [](OrientationDMP& d, double dt, OptDouble duration, OptQuat q0, OptQuat goal, OptDouble tau,
              OptVec3 omega0, bool align_goal, OptDouble switch_time, OptQuat switch_goal, double filter_gain) {
             require_positive(dt, "dt");
             d.reset(OrientationStart{q0, goal, tau, omega0, align_goal});
             std::optional<GoalSwitch> sw;
             if (switch_time) {
               require_finite(*switch_time, "goal_change");
               if (!switch_goal) fail("goal_change", "needs a goal");
               check_filter_gain(filter_gain);
               sw = GoalSwitch{*switch_time, *switch_goal, filter_gain};
             }
             const Eigen::Index n = rollout_samples(dt, duration ? *duration : d.tau());
             py::array_t<double> t(static_cast<py::ssize_t>(n));
             py::array_t<double> q = rows(n, 4), w = rows(n, 3), dw = rows(n, 3);
             Eigen::Map<Eigen::VectorXd> tm(t.mutable_data(), n);
             auto qm = map_rows<QuatStack>(q, n, 4);
             auto wm = map_rows<Vec3Stack>(w, n, 3);
             auto dwm = map_rows<Vec3Stack>(dw, n, 3);
             {
               py::gil_scoped_release release;
               d.rollout_into(dt, tm, qm, wm, dwm, sw);
             }
             return py::make_tuple(t, q, w, dw);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("q0") = py::none(), py::arg("goal") = py::none(),
           py::arg("tau") = py::none(), py::arg("omega0") = py::none(), py::arg("align_goal") = true,
           py::arg("switch_time") = py::none(), py::arg("switch_goal") = py::none(), py::arg("filter_gain") = 0.0)
      .def("forcing", [](const OrientationDMP& d, double x) {
        Vec3 f;
        d.basis().forcing(x, d.model().weights, f);
        return f;
      }, py::arg("x"));
}

void bind_position(py::module_& m) {
  py::class_<PositionModel>(m, "PositionModel")
      .def(py::init<>())
      .def_readwrite("gains", &PositionModel::gains)
      .def_readwrite("gate", &PositionModel::gate)
      .def_readwrite("n_kernels", &PositionModel::n_kernels)
      .def_readwrite("weights", &PositionModel::weights)
      .def_readwrite("tau", &PositionModel::tau)
      .def_readwrite("y0", &PositionModel::y0)
      .def_readwrite("goal", &PositionModel::goal)
      .def_readwrite("scaled", &PositionModel::scaled);

  py::class_<PositionSample>(m, "PositionSample")
      .def_readonly("t", &PositionSample::t)
      .def_readonly("x", &PositionSample::x)
      .def_readonly("tau", &PositionSample::tau)
      .def_readonly("y", &PositionSample::y)
      .def_readonly("yd", &PositionSample::yd)
      .def_readonly("ydd", &PositionSample::ydd);

  py::class_<PositionDMP>(m, "PositionDMP")
      .def(py::init<int, const Gains&, LinearGate>(), py::arg("n_kernels"), py::arg("gains"), py::arg("gate"))
      .def("fit",
           [](PositionDMP& d, const Eigen::VectorXd& t, const RowMatrix& y, const OptRows& yd, const OptRows& ydd,
              Regression regression, double ridge, double atol, double rtol) {
             const FitOptions o = fit_options(regression, ridge, atol, rtol);
             if (yd.has_value() != ydd.has_value()) fail("yd", "give yd and ydd together, or neither");
             if (yd) d.fit(t, y, *yd, *ydd, o);
             else d.fit(t, y, o);
           },
           py::arg("t"), py::arg("y"), py::arg("yd") = py::none(), py::arg("ydd") = py::none(), QDMP_FIT_ARGS)
      .def_property("model", &PositionDMP::model, &PositionDMP::set_model)
      .def_property("modulation", &PositionDMP::modulation, &PositionDMP::set_modulation)
      .def_property_readonly("tau", &PositionDMP::tau)
      .def_property_readonly("phase", &PositionDMP::phase)
      .def_property_readonly("dims", &PositionDMP::dims)
      .def_property_readonly("sample", &PositionDMP::sample)
      .def("reset",
           [](PositionDMP& d, OptVec y0, OptVec goal, OptDouble tau, OptVec yd0) {
             d.reset(PositionStart{y0, goal, tau, yd0});
           },
           py::arg("y0") = py::none(), py::arg("goal") = py::none(), py::arg("tau") = py::none(),
           py::arg("yd0") = py::none())
      .def("set_goal", &PositionDMP::set_goal, py::arg("goal"), py::arg("filter_gain") = 0.0)
      .def("step",
           [](PositionDMP& d, double dt, OptVec y_robot, OptVec z_c, OptVec y_c) {
             PositionInput in{y_robot ? &*y_robot : nullptr, z_c ? &*z_c : nullptr, y_c ? &*y_c : nullptr};
             return d.step(dt, in);
           },
           py::arg("dt"), py::arg("y_robot") = py::none(), py::arg("z_c") = py::none(), py::arg("y_c") = py::none(),
           py::return_value_policy::copy)
      .def("rollout",
           [](PositionDMP& d, double dt, OptDouble duration, OptVec y0, OptVec goal, OptDouble tau, OptVec yd0,
              OptDouble switch_time, OptVec switch_goal, double filter_gain) {
             require_positive(dt, "dt");
             d.reset(PositionStart{y0, goal, tau, yd0});
             std::optional<PositionGoalSwitch> sw;
             if (switch_time) {
               require_finite(*switch_time, "goal_change");
               if (!switch_goal) fail("goal_change", "needs a goal");
               check_filter_gain(filter_gain);
               sw = PositionGoalSwitch{*switch_time, *switch_goal, filter_gain};
             }
             const Eigen::Index n = rollout_samples(dt, duration ? *duration : d.tau()), dims = d.dims();
             py::array_t<double> t(static_cast<py::ssize_t>(n));
             py::array_t<double> y = rows(n, dims), yd = rows(n, dims), ydd = rows(n, dims);
             Eigen::Map<Eigen::VectorXd> tm(t.mutable_data(), n);
             auto ym = map_rows<RowMatrix>(y, n, dims);
             auto ydm = map_rows<RowMatrix>(yd, n, dims);
             auto yddm = map_rows<RowMatrix>(ydd, n, dims);
             {
               py::gil_scoped_release release;
               d.rollout_into(dt, tm, ym, ydm, yddm, sw);
             }
             return py::make_tuple(t, y, yd, ydd);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("y0") = py::none(), py::arg("goal") = py::none(),
           py::arg("tau") = py::none(), py::arg("yd0") = py::none(), py::arg("switch_time") = py::none(),
           py::arg("switch_goal") = py::none(), py::arg("filter_gain") = 0.0);
}

void bind_cartesian(py::module_& m) {
  py::class_<CartesianSample>(m, "CartesianSample")
      .def_readonly("t", &CartesianSample::t)
      .def_readonly("x", &CartesianSample::x)
      .def_readonly("tau", &CartesianSample::tau)
      .def_readonly("y", &CartesianSample::y)
      .def_readonly("yd", &CartesianSample::yd)
      .def_readonly("ydd", &CartesianSample::ydd)
      .def_readonly("q", &CartesianSample::q)
      .def_readonly("omega", &CartesianSample::omega)
      .def_readonly("domega", &CartesianSample::domega);

  py::class_<CartesianDMP>(m, "CartesianDMP")
      .def(py::init<Formulation, int, const Gains&, LinearGate>(), py::arg("formulation"), py::arg("n_kernels"),
           py::arg("gains"), py::arg("gate"))
      .def("fit",
           [](CartesianDMP& d, const Eigen::VectorXd& t, const RowMatrix& y, const QuatStack& q, Regression regression,
              double ridge, double atol, double rtol) { d.fit(t, y, q, fit_options(regression, ridge, atol, rtol)); },
           py::arg("t"), py::arg("y"), py::arg("q"), QDMP_FIT_ARGS)
      .def_property_readonly("position_model", &CartesianDMP::position_model)
      .def_property_readonly("orientation_model", &CartesianDMP::orientation_model)
      .def("set_models", &CartesianDMP::set_models, py::arg("position"), py::arg("orientation"))
      .def_property("modulation", &CartesianDMP::modulation, &CartesianDMP::set_modulation)
      .def_property_readonly("tau", &CartesianDMP::tau)
      .def_property_readonly("sample", &CartesianDMP::sample)
      .def("reset",
           [](CartesianDMP& d, OptVec y0, OptVec y_goal, OptQuat q0, OptQuat q_goal, OptDouble tau, bool align_goal) {
             CartesianStart s;
             s.position = PositionStart{y0, y_goal, std::nullopt, std::nullopt};
             s.orientation = OrientationStart{q0, q_goal, std::nullopt, std::nullopt, align_goal};
             s.tau = tau;
             d.reset(s);
           },
           py::arg("y0") = py::none(), py::arg("y_goal") = py::none(), py::arg("q0") = py::none(),
           py::arg("q_goal") = py::none(), py::arg("tau") = py::none(), py::arg("align_goal") = true)
      .def("set_goal", &CartesianDMP::set_goal, py::arg("y_goal"), py::arg("q_goal"), py::arg("filter_gain") = 0.0,
           py::arg("align") = true)
      .def("step",
           [](CartesianDMP& d, double dt, OptVec y_robot, OptQuat q_robot) {
             CartesianInput in;
             in.position.y_robot = y_robot ? &*y_robot : nullptr;
             in.orientation.q_robot = q_robot ? &*q_robot : nullptr;
             return d.step(dt, in);
           },
           py::arg("dt"), py::arg("y_robot") = py::none(), py::arg("q_robot") = py::none(),
           py::return_value_policy::copy)
      .def("rollout",
           [](CartesianDMP& d, double dt, OptDouble duration, OptVec y0, OptVec y_goal, OptQuat q0, OptQuat q_goal,
              OptDouble tau, bool align_goal) {
             CartesianStart s;
             s.position = PositionStart{y0, y_goal, std::nullopt, std::nullopt};
             s.orientation = OrientationStart{q0, q_goal, std::nullopt, std::nullopt, align_goal};
             s.tau = tau;
             CartesianTrajectory tr;
             {
               py::gil_scoped_release release;
               tr = d.rollout(dt, duration, s);
             }
             return py::make_tuple(tr.t, tr.y, tr.yd, tr.ydd, tr.q, tr.omega, tr.domega);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("y0") = py::none(), py::arg("y_goal") = py::none(),
           py::arg("q0") = py::none(), py::arg("q_goal") = py::none(), py::arg("tau") = py::none(),
           py::arg("align_goal") = true);
}

void bind_demo(py::module_& m) {
  m.def("angular_velocity",
        [](const Eigen::VectorXd& t, const QuatStack& q) {
          check_time(t);
          return angular_velocity(t, checked_quaternions(q, t.size(), "q"));
        },
        py::arg("t"), py::arg("q"));
  m.def("gradient",
        [](const Eigen::VectorXd& t, const RowMatrix& y) {
          check_time(t);
          check_samples(y, t.size(), y.cols(), "y");
          return gradient(t, y);
        },
        py::arg("t"), py::arg("y"));
  m.def("kinesthetic_demo",
        [](double duration, int samples, double axis_excursion, double wind_up, double start_progress, double noise,
           double filter_cutoff, std::uint32_t seed, OptQuat q0, OptQuat goal) {
          DemoSpec spec;
          spec.duration = duration;
          spec.samples = samples;
          spec.axis_excursion = axis_excursion;
          spec.wind_up = wind_up;
          spec.start_progress = start_progress;
          spec.noise = noise;
          spec.filter_cutoff = filter_cutoff;
          spec.seed = seed;
          if (q0) spec.q0 = *q0;
          if (goal) spec.goal = *goal;
          const Demo d = kinesthetic_demo(spec);
          return py::make_tuple(d.t, d.q, d.y);
        },
        py::arg("duration") = DemoSpec{}.duration, py::arg("samples") = DemoSpec{}.samples,
        py::arg("axis_excursion") = DemoSpec{}.axis_excursion, py::arg("wind_up") = DemoSpec{}.wind_up,
        py::arg("start_progress") = DemoSpec{}.start_progress,
        py::arg("noise") = DemoSpec{}.noise, py::arg("filter_cutoff") = DemoSpec{}.filter_cutoff,
        py::arg("seed") = DemoSpec{}.seed, py::arg("q0") = py::none(), py::arg("goal") = py::none());
}

}  // namespace

void bind_dmp(py::module_& m) {
  bind_options(m);
  bind_orientation(m);
  bind_position(m);
  bind_cartesian(m);
  bind_demo(m);
}
