// Bindings of the DMPs (position, orientation, Cartesian): one template binds
// what the runner has once; each kind adds its constructor, fit, start, goal
// and step inputs. Rollouts run in C++ with the GIL released and their arrays
// are moved, not copied, into numpy. Samples and models are returned as copies.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/paper/kinesthetic_demo.hpp"
#include "qdmp/io/model_json.hpp"
#include "qdmp/version.hpp"

namespace py = pybind11;
using namespace qdmp;

namespace {

using OptQuat = std::optional<Quat>;
using OptVec3 = std::optional<Vec3>;
using OptVec = std::optional<Eigen::VectorXd>;
using OptDouble = std::optional<double>;

// Entry i of an optional list of per-demo arrays (none when the list is absent or short).
template <class T>
std::optional<T> demo_entry(const std::optional<std::vector<T>>& list, size_t i) {
  if (!list || i >= list->size()) return std::nullopt;
  return (*list)[i];
}

const Gains& gains_of(const PositionModel& m) { return m.gains; }
const Gains& gains_of(const OrientationModel& m) { return m.gains; }
const Gains& gains_of(const CartesianModel& m) { return m.position.gains; }
LinearGate gate_of(const PositionModel& m) { return m.gate; }
LinearGate gate_of(const OrientationModel& m) { return m.gate; }
LinearGate gate_of(const CartesianModel& m) { return m.position.gate; }
int kernels_of(const PositionModel& m) { return m.n_kernels; }
int kernels_of(const OrientationModel& m) { return m.n_kernels; }
int kernels_of(const CartesianModel& m) { return m.position.n_kernels; }

py::tuple as_tuple(PositionTrajectory&& tr) {
  return py::make_tuple(std::move(tr.t), std::move(tr.y), std::move(tr.yd), std::move(tr.ydd));
}
py::tuple as_tuple(OrientationTrajectory&& tr) {
  return py::make_tuple(std::move(tr.t), std::move(tr.q), std::move(tr.omega), std::move(tr.domega));
}
py::tuple as_tuple(CartesianTrajectory&& tr) {
  return py::make_tuple(std::move(tr.t), std::move(tr.y), std::move(tr.yd), std::move(tr.ydd), std::move(tr.q),
                        std::move(tr.omega), std::move(tr.domega));
}

// A rollout with the GIL released; a switch needs a time, a goal and a gain.
template <class Dmp>
py::tuple rollout(Dmp& dmp, double dt, OptDouble duration, const typename Dmp::Start& start, OptDouble switch_time,
                  const std::optional<typename Dmp::Goal>& switch_goal, double filter_gain) {
  std::optional<typename Dmp::Switch> sw;
  if (switch_time) {
    if (!switch_goal) fail("goal_change", "needs a goal");
    sw = typename Dmp::Switch{*switch_time, *switch_goal, filter_gain};
  }
  typename Dmp::Trajectory tr;
  {
    py::gil_scoped_release release;
    tr = dmp.rollout(dt, duration, start, sw);
  }
  return as_tuple(std::move(tr));
}

// What every DMP kind has, bound once.
template <class Dmp>
py::class_<Dmp> bind_runner(py::module_& m, const char* name) {
  py::class_<Dmp> c(m, name);
  c.def_property_readonly("trained", &Dmp::trained)
      .def_property_readonly("model", [](const Dmp& d) { return d.model(); }, "The trained model (a copy).")
      .def_property_readonly("n_kernels", [](const Dmp& d) { return kernels_of(d.model()); })
      .def_property_readonly("gains", [](const Dmp& d) { return gains_of(d.model()); })
      .def_property_readonly("gate", [](const Dmp& d) { return gate_of(d.model()); })
      .def_property("integrator", &Dmp::integrator, &Dmp::set_integrator,
                    "The scheme of step() and rollout(): RUNGE_KUTTA4 (default) or SEMI_IMPLICIT_EULER.")
      .def_property("modulation", [](const Dmp& d) { return d.modulation(); }, &Dmp::set_modulation,
                    "The modulation settings (a copy; assign a new one to change them).")
      .def_property_readonly("tau", &Dmp::tau, "The current run's nominal tau.")
      .def_property_readonly("phase", &Dmp::phase, "The current run's phase x.")
      .def_property_readonly("sample", [](const Dmp& d) { return d.sample(); }, "The current sample (a copy).")
      .def("set_model", &Dmp::set_model, py::arg("model"))
      .def("__copy__", [](const Dmp& d) { return Dmp(d); })
      .def("__deepcopy__", [](const Dmp& d, py::dict) { return Dmp(d); }, py::arg("memo"));
  return c;
}

template <class Model>
void bind_model_common(py::class_<Model>& c) {
  c.def_readonly("gains", &Model::gains)
      .def_readonly("gate", &Model::gate)
      .def_readonly("n_kernels", &Model::n_kernels)
      .def_readonly("weights", &Model::weights)
      .def_readonly("tau", &Model::tau)
      .def_readonly("goal", &Model::goal)
      .def_readonly("scaled", &Model::scaled);
}

// "Name(t=..., x=..., tau=..., q=[...], ...)": the fields of a sample or a
// model, vectors printed by numpy (6 digits), so that either reads at a glance.
std::string fields_repr(const py::object& self, const char* name, const std::vector<const char*>& fields) {
  const py::module_ numpy = py::module_::import("numpy");
  const py::object to_text = numpy.attr("array2string");
  std::string out = std::string(name) + "(";
  for (size_t k = 0; k < fields.size(); ++k) {
    const py::object value = self.attr(fields[k]);
    const py::object text = py::isinstance<py::float_>(value) ? py::object(py::str("{:.6g}").format(value))
                            : py::isinstance(value, numpy.attr("ndarray"))
                                ? to_text(value, py::arg("precision") = 6, py::arg("separator") = ", ")
                                : py::object(py::str(value));
    out += (k ? ", " : "") + std::string(fields[k]) + "=" + py::cast<std::string>(py::str(text));
  }
  return out + ")";
}

template <class Sample>
py::class_<Sample> bind_sample(py::module_& m, const char* name, std::vector<const char*> vectors) {
  py::class_<Sample> c(m, name);
  c.def_readonly("t", &Sample::t).def_readonly("x", &Sample::x).def_readonly("tau", &Sample::tau);
  std::vector<const char*> fields{"t", "x", "tau"};
  fields.insert(fields.end(), vectors.begin(), vectors.end());
  c.def("__repr__", [name, fields](const py::object& self) { return fields_repr(self, name, fields); });
  return c;
}

void bind_options(py::module_& m) {
  py::enum_<Formulation>(m, "Formulation").value("UDE", Formulation::Ude).value("ERROR", Formulation::Error);
  py::enum_<LinearGate>(m, "LinearGate").value("NONE", LinearGate::None).value("PHASE", LinearGate::Phase);
  py::enum_<Regression>(m, "Regression")
      .value("LOCALLY_WEIGHTED", Regression::LocallyWeighted)
      .value("RIDGE", Regression::RidgeLeastSquares);
  py::enum_<Integrator>(m, "Integrator")
      .value("RUNGE_KUTTA4", Integrator::RungeKutta4)
      .value("SEMI_IMPLICIT_EULER", Integrator::SemiImplicitEuler);
  py::enum_<Stop>(m, "Stop").value("NONE", Stop::None).value("PHASE", Stop::Phase).value("TAU", Stop::Tau);
  py::enum_<Coupling>(m, "Coupling").value("NONE", Coupling::None).value("SPATIAL", Coupling::Spatial);

  const Gains g;
  py::class_<Gains>(m, "Gains")
      .def(py::init(&Gains::with), py::arg("alpha_z") = g.alpha_z, py::arg("beta_z") = py::none(),
           py::arg("alpha_x") = g.alpha_x,
           "Checked gains; beta_z, when None, damps critically (alpha_z / 4).")
      .def_readonly("alpha_z", &Gains::alpha_z)
      .def_readonly("beta_z", &Gains::beta_z)
      .def_readonly("alpha_x", &Gains::alpha_x);

  const Modulation mod;
  py::class_<Modulation>(m, "Modulation")
      .def(py::init([](Stop stop, double stop_gain, Coupling coupling, double coupling_gain, double rotation_weight) {
             Modulation out{stop, stop_gain, coupling, coupling_gain, rotation_weight};
             out.validate();
             return out;
           }),
           py::arg("stop") = mod.stop, py::arg("stop_gain") = mod.stop_gain, py::arg("coupling") = mod.coupling,
           py::arg("coupling_gain") = mod.coupling_gain, py::arg("rotation_weight") = mod.rotation_weight)
      .def_readonly("stop", &Modulation::stop)
      .def_readonly("stop_gain", &Modulation::stop_gain)
      .def_readonly("coupling", &Modulation::coupling)
      .def_readonly("coupling_gain", &Modulation::coupling_gain)
      .def_readonly("rotation_weight", &Modulation::rotation_weight);

  // The defaults of fit live here, in the C++ struct; Python reads them.
  const FitOptions fo;
  py::class_<FitOptions>(m, "FitOptions")
      .def(py::init([](Regression regression, double ridge, double scaling_atol, double scaling_rtol,
                       double ude_max_amplification) {
             FitOptions out;
             out.regression = regression;
             out.ridge = ridge;
             out.scaling_atol = scaling_atol;
             out.scaling_rtol = scaling_rtol;
             out.ude_max_amplification = ude_max_amplification;
             out.validate();
             return out;
           }),
           py::arg("regression") = fo.regression, py::arg("ridge") = fo.ridge,
           py::arg("scaling_atol") = fo.scaling_atol, py::arg("scaling_rtol") = fo.scaling_rtol,
           py::arg("ude_max_amplification") = fo.ude_max_amplification)
      .def_readonly("regression", &FitOptions::regression)
      .def_readonly("ridge", &FitOptions::ridge)
      .def_readonly("scaling_atol", &FitOptions::scaling_atol)
      .def_readonly("scaling_rtol", &FitOptions::scaling_rtol)
      .def_readonly("ude_max_amplification", &FitOptions::ude_max_amplification);

  m.attr("DEFAULT_ALPHA_X") = kDefaultAlphaX;
  m.attr("MIN_DEMO_SAMPLES") = kMinDemoSamples;
  m.attr("MAX_KERNELS") = kMaxKernels;
  m.attr("MAX_DIMENSIONS") = kMaxDimensions;
  m.attr("MAX_DEMOS") = kMaxDemos;
  m.attr("MAX_ROLLOUT_SAMPLES") = kMaxRolloutSamples;
  m.attr("MAX_MODEL_FILE_BYTES") = kMaxModelFileBytes;
  m.attr("MODEL_FORMAT") = kModelFormat;
  m.attr("MODEL_FORMAT_VERSION") = kModelFormatVersion;
  m.def("rollout_samples", &rollout_samples, py::arg("dt"), py::arg("duration"));
}

void bind_position(py::module_& m) {
  py::class_<PositionModel> model(m, "PositionModel");
  bind_model_common(model);
  model.def_readonly("y0", &PositionModel::y0).def_readonly("yd0", &PositionModel::yd0);
  model.def("__repr__", [](const py::object& self) {
    return fields_repr(self, "PositionModel", {"n_kernels", "tau", "y0", "goal"});
  });
  bind_sample<PositionSample>(m, "PositionSample", {"y", "yd", "ydd"})
      .def_readonly("y", &PositionSample::y)
      .def_readonly("yd", &PositionSample::yd)
      .def_readonly("ydd", &PositionSample::ydd);

  bind_runner<PositionDMP>(m, "PositionDMP")
      .def(py::init<int, const Gains&, LinearGate>(), py::arg("n_kernels"), py::arg("gains"), py::arg("gate"))
      .def("goal_scale", [](const PositionDMP& d, const Eigen::VectorXd& goal) { return d.system().goal_scale(goal); },
           py::arg("goal"))
      .def("fit",
           [](PositionDMP& d, const std::vector<Eigen::VectorXd>& t, const std::vector<RowMatrix>& y,
              const std::optional<std::vector<RowMatrix>>& yd, const std::optional<std::vector<RowMatrix>>& ydd,
              const FitOptions& options) {
             std::vector<PositionDemo> demos;
             for (size_t i = 0; i < t.size(); ++i)
               demos.push_back(PositionDemo{t[i], y.at(i), demo_entry(yd, i), demo_entry(ydd, i)});
             py::gil_scoped_release release;  // a large fit takes seconds: other threads run meanwhile
             d.fit(demos, options);
           },
           py::arg("t"), py::arg("y"), py::arg("yd"), py::arg("ydd"), py::arg("options"),
           "One demo or several: lists with one array per demo (derivatives: lists too, or None).")
      .def_property_readonly("dims", [](const PositionDMP& d) { return d.system().dims(); })
      .def_property_readonly("goal", &PositionDMP::goal, "The current run's goal.")
      .def("reset",
           [](PositionDMP& d, OptVec y0, OptVec goal, OptVec yd0, OptDouble tau, bool demo_velocity) {
             d.reset(PositionStart{y0, goal, yd0, tau, demo_velocity});
           },
           py::arg("y0") = py::none(), py::arg("goal") = py::none(), py::arg("yd0") = py::none(),
           py::arg("tau") = py::none(), py::arg("demo_velocity") = false)
      .def("set_goal", &PositionDMP::set_goal, py::arg("goal"), py::arg("filter_gain") = 0.0)
      .def("step",
           [](PositionDMP& d, double dt, OptVec y_robot, OptVec z_c, OptVec y_c) {
             PositionInput in{y_robot ? &*y_robot : nullptr, z_c ? &*z_c : nullptr, y_c ? &*y_c : nullptr};
             return d.step(dt, in);
           },
           py::arg("dt").noconvert(), py::arg("y_robot").noconvert() = py::none(),
           py::arg("z_c").noconvert() = py::none(), py::arg("y_c").noconvert() = py::none(),
           py::return_value_policy::copy)
      .def("rollout",
           [](PositionDMP& d, double dt, OptDouble duration, OptVec y0, OptVec goal, OptVec yd0, OptDouble tau,
              bool demo_velocity, OptDouble switch_time, OptVec switch_goal, double filter_gain) {
             return rollout(d, dt, duration, PositionStart{y0, goal, yd0, tau, demo_velocity}, switch_time, switch_goal,
                            filter_gain);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("y0") = py::none(), py::arg("goal") = py::none(),
           py::arg("yd0") = py::none(), py::arg("tau") = py::none(), py::arg("demo_velocity") = false,
           py::arg("switch_time") = py::none(),
           py::arg("switch_goal") = py::none(), py::arg("filter_gain") = 0.0);
}

void bind_orientation(py::module_& m) {
  py::class_<OrientationModel> model(m, "OrientationModel");
  bind_model_common(model);
  model.def_readonly("formulation", &OrientationModel::formulation)
      .def_readonly("q0", &OrientationModel::q0)
      .def_readonly("omega0", &OrientationModel::omega0)
      .def_readonly("e0", &OrientationModel::e0, "The demo's start error 2 log(goal conj(q0)) with its whole turns.")
      .def("__repr__", [](const py::object& self) {
        return fields_repr(self, "OrientationModel", {"formulation", "n_kernels", "tau", "q0", "goal", "e0"});
      });
  bind_sample<OrientationSample>(m, "OrientationSample", {"q", "omega", "domega"})
      .def_readonly("q", &OrientationSample::q)
      .def_readonly("omega", &OrientationSample::omega)
      .def_readonly("domega", &OrientationSample::domega);

  bind_runner<OrientationDMP>(m, "OrientationDMP")
      .def(py::init<int, const Gains&, Formulation, LinearGate>(), py::arg("n_kernels"), py::arg("gains"),
           py::arg("formulation"), py::arg("gate"))
      .def("fit",
           [](OrientationDMP& d, const std::vector<Eigen::VectorXd>& t, const std::vector<QuatStack>& q,
              const std::optional<std::vector<Vec3Stack>>& omega, const std::optional<std::vector<Vec3Stack>>& domega,
              const FitOptions& options) {
             std::vector<OrientationDemo> demos;
             for (size_t i = 0; i < t.size(); ++i)
               demos.push_back(OrientationDemo{t[i], q.at(i), demo_entry(omega, i), demo_entry(domega, i)});
             py::gil_scoped_release release;  // a large fit takes seconds: other threads run meanwhile
             d.fit(demos, options);
           },
           py::arg("t"), py::arg("q"), py::arg("omega"), py::arg("domega"), py::arg("options"),
           "One demo or several: lists with one array per demo (derivatives: lists too, or None).")
      .def_property_readonly("formulation", [](const OrientationDMP& d) { return d.model().formulation; })
      .def_property_readonly("goal", &OrientationDMP::goal, "The current run's goal.")
      .def("reset",
           [](OrientationDMP& d, OptQuat q0, OptQuat goal, OptVec3 omega0, OptDouble tau, bool align_goal,
              bool demo_velocity) { d.reset(OrientationStart{q0, goal, omega0, tau, align_goal, demo_velocity}); },
           py::arg("q0") = py::none(), py::arg("goal") = py::none(), py::arg("omega0") = py::none(),
           py::arg("tau") = py::none(), py::arg("align_goal") = true, py::arg("demo_velocity") = false)
      .def("set_goal", &OrientationDMP::set_goal, py::arg("goal"), py::arg("filter_gain") = 0.0)
      .def("step",
           [](OrientationDMP& d, double dt, OptQuat q_robot, OptVec3 z_c, OptVec3 e_c) {
             OrientationInput in{q_robot ? &*q_robot : nullptr, z_c ? &*z_c : nullptr, e_c ? &*e_c : nullptr};
             return d.step(dt, in);
           },
           py::arg("dt").noconvert(), py::arg("q_robot").noconvert() = py::none(),
           py::arg("z_c").noconvert() = py::none(), py::arg("e_c").noconvert() = py::none(),
           py::return_value_policy::copy)
      .def("rollout",
           [](OrientationDMP& d, double dt, OptDouble duration, OptQuat q0, OptQuat goal, OptVec3 omega0, OptDouble tau,
              bool align_goal, bool demo_velocity, OptDouble switch_time, OptQuat switch_goal, double filter_gain) {
             return rollout(d, dt, duration, OrientationStart{q0, goal, omega0, tau, align_goal, demo_velocity},
                            switch_time, switch_goal, filter_gain);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("q0") = py::none(), py::arg("goal") = py::none(),
           py::arg("omega0") = py::none(), py::arg("tau") = py::none(), py::arg("align_goal") = true,
           py::arg("demo_velocity") = false,
           py::arg("switch_time") = py::none(), py::arg("switch_goal") = py::none(), py::arg("filter_gain") = 0.0)
      .def("goal_scale", [](const OrientationDMP& d, const Quat& goal) { return d.system().goal_scale(goal); },
           py::arg("goal"))
      .def("forcing",
           [](const OrientationDMP& d, double x) {
             d.system().require_trained();
             Vec3 f;
             d.system().basis().forcing(x, d.model().weights, f);
             return f;
           },
           py::arg("x"));
}

void bind_cartesian(py::module_& m) {
  py::class_<CartesianModel>(m, "CartesianModel")
      .def_readonly("position", &CartesianModel::position)
      .def_readonly("orientation", &CartesianModel::orientation)
      .def("__repr__", [](const py::object& self) {
        return fields_repr(self, "CartesianModel", {"position", "orientation"});
      });
  bind_sample<CartesianSample>(m, "CartesianSample", {"y", "yd", "ydd", "q", "omega", "domega"})
      .def_readonly("y", &CartesianSample::y)
      .def_readonly("yd", &CartesianSample::yd)
      .def_readonly("ydd", &CartesianSample::ydd)
      .def_readonly("q", &CartesianSample::q)
      .def_readonly("omega", &CartesianSample::omega)
      .def_readonly("domega", &CartesianSample::domega);

  bind_runner<CartesianDMP>(m, "CartesianDMP")
      .def(py::init<int, const Gains&, Formulation, LinearGate>(), py::arg("n_kernels"), py::arg("gains"),
           py::arg("formulation"), py::arg("gate"))
      .def("goal_scale",
           [](const CartesianDMP& d, const Eigen::VectorXd& y_goal, const Quat& q_goal) {
             return py::make_tuple(d.system().position().goal_scale(y_goal),
                                   d.system().orientation().goal_scale(q_goal));
           },
           py::arg("y_goal"), py::arg("q_goal"))
      .def("fit",
           [](CartesianDMP& d, const std::vector<Eigen::VectorXd>& t, const std::vector<RowMatrix>& y,
              const std::vector<QuatStack>& q, const FitOptions& options) {
             std::vector<CartesianDemo> demos;
             for (size_t i = 0; i < t.size(); ++i) demos.push_back(CartesianDemo{t[i], y.at(i), q.at(i)});
             py::gil_scoped_release release;  // a large fit takes seconds: other threads run meanwhile
             d.fit(demos, options);
           },
           py::arg("t"), py::arg("y"), py::arg("q"), py::arg("options"),
           "One demo or several: lists with one array per demo.")
      .def_property_readonly("formulation", [](const CartesianDMP& d) { return d.model().orientation.formulation; })
      .def_property_readonly("dims", [](const CartesianDMP& d) { return d.system().dims(); })
      .def_property_readonly("y_goal", [](const CartesianDMP& d) { return *d.goal().y; }, "The current position goal.")
      .def_property_readonly("q_goal", [](const CartesianDMP& d) { return *d.goal().q; },
                             "The current orientation goal.")
      .def("reset",
           [](CartesianDMP& d, OptVec y0, OptVec y_goal, OptVec yd0, OptQuat q0, OptQuat q_goal, OptVec3 omega0,
              OptDouble tau, bool align_goal, bool demo_velocity) {
             d.reset(CartesianStart{y0, y_goal, yd0, q0, q_goal, omega0, tau, align_goal, demo_velocity});
           },
           py::arg("y0") = py::none(), py::arg("y_goal") = py::none(), py::arg("yd0") = py::none(),
           py::arg("q0") = py::none(), py::arg("q_goal") = py::none(), py::arg("omega0") = py::none(),
           py::arg("tau") = py::none(), py::arg("align_goal") = true, py::arg("demo_velocity") = false)
      .def("set_goal",
           [](CartesianDMP& d, OptVec y_goal, OptQuat q_goal, double filter_gain) {
             d.set_goal(CartesianGoal{y_goal, q_goal}, filter_gain);
           },
           py::arg("y_goal") = py::none(), py::arg("q_goal") = py::none(), py::arg("filter_gain") = 0.0)
      .def("step",
           [](CartesianDMP& d, double dt, OptVec y_robot, OptQuat q_robot, OptVec z_c_position, OptVec y_c,
              OptVec3 z_c_orientation, OptVec3 e_c) {
             CartesianInput in;
             in.position = PositionInput{y_robot ? &*y_robot : nullptr, z_c_position ? &*z_c_position : nullptr,
                                         y_c ? &*y_c : nullptr};
             in.orientation = OrientationInput{q_robot ? &*q_robot : nullptr,
                                               z_c_orientation ? &*z_c_orientation : nullptr, e_c ? &*e_c : nullptr};
             return d.step(dt, in);
           },
           py::arg("dt").noconvert(), py::arg("y_robot").noconvert() = py::none(),
           py::arg("q_robot").noconvert() = py::none(), py::arg("z_c_position").noconvert() = py::none(),
           py::arg("y_c").noconvert() = py::none(), py::arg("z_c_orientation").noconvert() = py::none(),
           py::arg("e_c").noconvert() = py::none(), py::return_value_policy::copy)
      .def("rollout",
           [](CartesianDMP& d, double dt, OptDouble duration, OptVec y0, OptVec y_goal, OptVec yd0, OptQuat q0,
              OptQuat q_goal, OptVec3 omega0, OptDouble tau, bool align_goal, bool demo_velocity,
              OptDouble switch_time, OptVec switch_y_goal, OptQuat switch_q_goal, double filter_gain) {
             std::optional<CartesianGoal> switch_goal;
             if (switch_y_goal || switch_q_goal) switch_goal = CartesianGoal{switch_y_goal, switch_q_goal};
             return rollout(d, dt, duration,
                            CartesianStart{y0, y_goal, yd0, q0, q_goal, omega0, tau, align_goal, demo_velocity},
                            switch_time, switch_goal, filter_gain);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("y0") = py::none(), py::arg("y_goal") = py::none(),
           py::arg("yd0") = py::none(), py::arg("q0") = py::none(), py::arg("q_goal") = py::none(),
           py::arg("omega0") = py::none(), py::arg("tau") = py::none(), py::arg("align_goal") = true,
           py::arg("demo_velocity") = false, py::arg("switch_time") = py::none(), py::arg("switch_y_goal") = py::none(),
           py::arg("switch_q_goal") = py::none(), py::arg("filter_gain") = 0.0);
}

void bind_model_files(py::module_& m) {
  py::register_exception<FileError>(m, "FileError", PyExc_OSError);
  m.def("read_model_file", [](const std::string& path) { return py::bytes(read_model_file(path)); },
        py::arg("path"),
        "The bytes of a model file: a regular file of at most MAX_MODEL_FILE_BYTES (ValueError beyond), "
        "anything else refused without blocking (OSError).");
  m.def("write_file", [](const std::string& path, const py::bytes& data) { write_file_safely(path, data); },
        py::arg("path"), py::arg("data"),
        "Writes data to path: a regular or new file replaced atomically, a terminal or pipe written in place, "
        "anything else refused (OSError).");
  m.def("to_json", [](const PositionDMP& d) { return to_json(d); }, py::arg("dmp"));
  m.def("to_json", [](const OrientationDMP& d) { return to_json(d); }, py::arg("dmp"));
  m.def("to_json", [](const CartesianDMP& d) { return to_json(d); }, py::arg("dmp"));
  m.def("from_json", &dmp_from_json, py::arg("text"), py::arg("where") = "model",
        "The DMP of a model file's text; ValueError naming `where` for anything else.");
  m.def("save_model", [](const PositionDMP& d, const std::string& path) { save_model(d, path); }, py::arg("dmp"),
        py::arg("path"));
  m.def("save_model", [](const OrientationDMP& d, const std::string& path) { save_model(d, path); }, py::arg("dmp"),
        py::arg("path"));
  m.def("save_model", [](const CartesianDMP& d, const std::string& path) { save_model(d, path); }, py::arg("dmp"),
        py::arg("path"));
}

void bind_demo(py::module_& m) {
  m.def("check_time", [](const Eigen::VectorXd& t, const std::string& argument) { check_time(t, argument.c_str()); },
        py::arg("t"), py::arg("argument") = "t",
        "Raises ValueError naming `argument` unless t is a demonstration's time vector in seconds "
        "(strictly increasing, a plausible span and sampling interval).");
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
  const DemoSpec spec;
  m.def("kinesthetic_demo",
        [](double duration, int samples, double axis_excursion, double wind_up, double start_progress, double noise,
           double filter_cutoff, std::uint32_t seed, OptQuat q0, OptQuat goal) {
          DemoSpec s;
          s.duration = duration;
          s.samples = samples;
          s.axis_excursion = axis_excursion;
          s.wind_up = wind_up;
          s.start_progress = start_progress;
          s.noise = noise;
          s.filter_cutoff = filter_cutoff;
          s.seed = seed;
          if (q0) s.q0 = *q0;
          if (goal) s.goal = *goal;
          const Demo d = kinesthetic_demo(s);
          return py::make_tuple(d.t, d.q, d.y);
        },
        py::arg("duration") = spec.duration, py::arg("samples") = spec.samples,
        py::arg("axis_excursion") = spec.axis_excursion, py::arg("wind_up") = spec.wind_up,
        py::arg("start_progress") = spec.start_progress, py::arg("noise") = spec.noise,
        py::arg("filter_cutoff") = spec.filter_cutoff, py::arg("seed") = spec.seed, py::arg("q0") = py::none(),
        py::arg("goal") = py::none());
}

}  // namespace

void bind_dmp(py::module_& m) {
  m.attr("__version__") = kVersion;
  bind_options(m);
  bind_position(m);
  bind_orientation(m);
  bind_cartesian(m);
  bind_model_files(m);
  bind_demo(m);
}
