// Bindings of the DMPs (position, orientation, Cartesian, and the rhythmic
// position and orientation): one template binds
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
#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_dmp.hpp"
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
// A rhythmic model has no gate (LinearGate::None: the linear part always acts).
const Gains& gains_of(const RhythmicPositionModel& m) { return m.gains; }
const Gains& gains_of(const RhythmicOrientationModel& m) { return m.gains; }
LinearGate gate_of(const RhythmicPositionModel&) { return LinearGate::None; }
LinearGate gate_of(const RhythmicOrientationModel&) { return LinearGate::None; }
int kernels_of(const RhythmicPositionModel& m) { return m.n_kernels; }
int kernels_of(const RhythmicOrientationModel& m) { return m.n_kernels; }
const Gains& gains_of(const RhythmicCartesianModel& m) { return m.position.gains; }
LinearGate gate_of(const RhythmicCartesianModel&) { return LinearGate::None; }
int kernels_of(const RhythmicCartesianModel& m) { return m.position.n_kernels; }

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

// step(dt, inputs) of each kind of input: none converted (noconvert), so a
// wrong type is a TypeError the Python layer turns into a named error.
template <class Dmp>
void bind_position_step(py::class_<Dmp>& c) {
  c.def("step",
        [](Dmp& d, double dt, OptVec y_robot, OptVec z_c, OptVec y_c) {
          PositionInput in{y_robot ? &*y_robot : nullptr, z_c ? &*z_c : nullptr, y_c ? &*y_c : nullptr};
          return d.step(dt, in);
        },
        py::arg("dt").noconvert(), py::arg("y_robot").noconvert() = py::none(), py::arg("z_c").noconvert() = py::none(),
        py::arg("y_c").noconvert() = py::none(), py::return_value_policy::copy);
}

template <class Dmp>
void bind_orientation_step(py::class_<Dmp>& c) {
  c.def("step",
        [](Dmp& d, double dt, OptQuat q_robot, OptVec3 z_c, OptVec3 e_c) {
          OrientationInput in{q_robot ? &*q_robot : nullptr, z_c ? &*z_c : nullptr, e_c ? &*e_c : nullptr};
          return d.step(dt, in);
        },
        py::arg("dt").noconvert(), py::arg("q_robot").noconvert() = py::none(),
        py::arg("z_c").noconvert() = py::none(), py::arg("e_c").noconvert() = py::none(),
        py::return_value_policy::copy);
}

template <class Dmp>
void bind_cartesian_step(py::class_<Dmp>& c) {
  c.def("step",
        [](Dmp& d, double dt, OptVec y_robot, OptQuat q_robot, OptVec z_c_position, OptVec y_c, OptVec3 z_c_orientation,
           OptVec3 e_c) {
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
        py::arg("e_c").noconvert() = py::none(), py::return_value_policy::copy);
}

// Shaping a run (shaping.hpp, via_points.hpp): what each discrete kind takes.
template <class Dmp>
void bind_limits(py::class_<Dmp>& c) {
  c.def_property("limits", [](const Dmp& d) { return d.limits(); }, &Dmp::set_limits,
                 "The velocity limits of the output (a copy; assign new ones to change them).");
}
const ObstacleSet& obstacle_set(const PositionSystem& s) { return s.obstacles(); }
const ObstacleSet& obstacle_set(const CartesianSystem& s) { return s.position().obstacles(); }
const ConeSet& cone_set(const OrientationSystem& s) { return s.cones(); }
const ConeSet& cone_set(const CartesianSystem& s) { return s.orientation().cones(); }

template <class Dmp>
void bind_obstacles(py::class_<Dmp>& c) {
  c.def("set_obstacles", &Dmp::set_obstacles, py::arg("obstacles"));
  c.def_property_readonly("obstacles", [](const Dmp& d) {
    std::vector<Obstacle> out;
    for (const ObstacleField& f : obstacle_set(d.system()).fields()) out.push_back(f.source());
    return out;
  });
}
template <class Dmp>
void bind_cones(py::class_<Dmp>& c) {
  c.def("set_cones", &Dmp::set_cones, py::arg("cones"));
  c.def_property_readonly("cones", [](const Dmp& d) {
    std::vector<OrientationCone> out;
    for (const ConeField& f : cone_set(d.system()).fields()) out.push_back(f.source());
    return out;
  });
}
template <class Dmp>
void bind_via_points(py::class_<Dmp>& c) {
  c.def("set_via_points", &Dmp::set_via_points, py::arg("points"));
  c.def_property_readonly("via_points", [](const Dmp& d) { return d.system().via_points(); });
}

void bind_shaping(py::module_& m) {
  const Obstacle o;
  py::class_<Obstacle>(m, "Obstacle")
      .def(py::init([](const Vec3& center, const Vec3& radii, const Vec3& exponents, const Quat& orientation,
                       double margin, double reach, double gain) {
             Obstacle out{center, radii, exponents, orientation, margin, reach, gain};
             ObstacleField(out, kAlone);  // checked here
             return out;
           }),
           py::arg("center"), py::arg("radii") = o.radii, py::arg("exponents") = o.exponents,
           py::arg("orientation") = o.orientation, py::arg("margin") = o.margin, py::arg("reach") = o.reach,
           py::arg("gain") = o.gain)
      .def_readonly("center", &Obstacle::center)
      .def_readonly("radii", &Obstacle::radii)
      .def_readonly("exponents", &Obstacle::exponents)
      .def_readonly("orientation", &Obstacle::orientation)
      .def_readonly("margin", &Obstacle::margin)
      .def_readonly("reach", &Obstacle::reach)
      .def_readonly("gain", &Obstacle::gain)
      .def("distance", [](const Obstacle& self, const Vec3& y) { return ObstacleField(self, kAlone).distance(y); },
           py::arg("y"), "The distance of y from the inflated surface along the ray from the centre (< 0 inside).");
  const OrientationCone cone;
  py::class_<OrientationCone>(m, "OrientationCone")
      .def(py::init([](const Vec3& tool_axis, const Vec3& world_axis, double max_angle, double reach, double gain) {
             OrientationCone out{tool_axis, world_axis, max_angle, reach, gain};
             return ConeField(out, kAlone).source();  // checked, the axes normalised
           }),
           py::arg("tool_axis"), py::arg("world_axis"), py::arg("max_angle"), py::arg("reach") = cone.reach,
           py::arg("gain") = cone.gain)
      .def_readonly("tool_axis", &OrientationCone::tool_axis)
      .def_readonly("world_axis", &OrientationCone::world_axis)
      .def_readonly("max_angle", &OrientationCone::max_angle)
      .def_readonly("reach", &OrientationCone::reach)
      .def_readonly("gain", &OrientationCone::gain)
      .def("angle", [](const OrientationCone& self, const Quat& q) { return ConeField(self, kAlone).angle(q); },
           py::arg("q"), "The angle of the tool axis at orientation q from the world axis (rad).");
  const MotionLimits none;
  py::class_<MotionLimits>(m, "MotionLimits")
      .def(py::init([](double max_velocity, double max_angular_velocity, double max_acceleration,
                       double max_angular_acceleration) {
             MotionLimits out{max_velocity, max_angular_velocity, max_acceleration, max_angular_acceleration};
             out.validate();
             return out;
           }),
           py::arg("max_velocity") = none.max_velocity, py::arg("max_angular_velocity") = none.max_angular_velocity,
           py::arg("max_acceleration") = none.max_acceleration,
           py::arg("max_angular_acceleration") = none.max_angular_acceleration)
      .def_readonly("max_velocity", &MotionLimits::max_velocity)
      .def_readonly("max_angular_velocity", &MotionLimits::max_angular_velocity)
      .def_readonly("max_acceleration", &MotionLimits::max_acceleration)
      .def_readonly("max_angular_acceleration", &MotionLimits::max_angular_acceleration);
  py::class_<ViaPoint>(m, "ViaPoint")
      .def(py::init([](double time, OptVec y, OptQuat q) { return ViaPoint{time, y, q}; }), py::arg("time"),
           py::arg("y") = py::none(), py::arg("q") = py::none())
      .def_readonly("time", &ViaPoint::time)
      .def_readonly("y", &ViaPoint::y)
      .def_readonly("q", &ViaPoint::q);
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
                       double ude_max_amplification, double ude_max_deviation) {
             FitOptions out;
             out.regression = regression;
             out.ridge = ridge;
             out.scaling_atol = scaling_atol;
             out.scaling_rtol = scaling_rtol;
             out.ude_max_amplification = ude_max_amplification;
             out.ude_max_deviation = ude_max_deviation;
             out.validate();
             return out;
           }),
           py::arg("regression") = fo.regression, py::arg("ridge") = fo.ridge,
           py::arg("scaling_atol") = fo.scaling_atol, py::arg("scaling_rtol") = fo.scaling_rtol,
           py::arg("ude_max_amplification") = fo.ude_max_amplification,
           py::arg("ude_max_deviation") = fo.ude_max_deviation)
      .def_readonly("regression", &FitOptions::regression)
      .def_readonly("ridge", &FitOptions::ridge)
      .def_readonly("scaling_atol", &FitOptions::scaling_atol)
      .def_readonly("scaling_rtol", &FitOptions::scaling_rtol)
      .def_readonly("ude_max_amplification", &FitOptions::ude_max_amplification)
      .def_readonly("ude_max_deviation", &FitOptions::ude_max_deviation);

  m.attr("DEFAULT_ALPHA_X") = kDefaultAlphaX;
  m.attr("DEFAULT_INTEGRATOR") = kDefaultIntegrator;
  m.attr("CONTROL_PERIOD") = kControlPeriod;
  m.attr("DEFAULT_KERNELS") = kDefaultKernels;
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

  auto position = bind_runner<PositionDMP>(m, "PositionDMP");
  bind_position_step(position);
  bind_limits(position);
  bind_obstacles(position);
  bind_via_points(position);
  position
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
      .def_readonly("path_turn", &OrientationModel::path_turn,
                    "The demo's rotation summed along its path, sum 2 log(q[k+1] conj(q[k])) (base frame): its turns "
                    "as the path makes them.")
      .def_property_readonly("turns_in_path", &OrientationModel::turns_in_path,
                             "Whether the demo's whole turns are in its path but not in e0 (a screw whose axis "
                             "wobbles): then a new start or goal sweeps the goal instead of scaling by S_g.")
      .def("__repr__", [](const py::object& self) {
        return fields_repr(self, "OrientationModel", {"formulation", "n_kernels", "tau", "q0", "goal", "e0"});
      });
  bind_sample<OrientationSample>(m, "OrientationSample", {"q", "omega", "domega"})
      .def_readonly("q", &OrientationSample::q)
      .def_readonly("omega", &OrientationSample::omega)
      .def_readonly("domega", &OrientationSample::domega);

  auto orientation = bind_runner<OrientationDMP>(m, "OrientationDMP");
  bind_orientation_step(orientation);
  bind_limits(orientation);
  bind_cones(orientation);
  bind_via_points(orientation);
  orientation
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

  auto cartesian = bind_runner<CartesianDMP>(m, "CartesianDMP");
  bind_cartesian_step(cartesian);
  bind_limits(cartesian);
  bind_obstacles(cartesian);
  bind_cones(cartesian);
  bind_via_points(cartesian);
  cartesian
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

// The rhythmic kinds: a target's unset fields keep the run's current target.
template <class System, class Anchor, class Amplitude>
typename System::Goal rhythmic_target(const System& system, const std::optional<Anchor>& anchor,
                                      const std::optional<Amplitude>& amplitude, OptDouble period) {
  typename System::Goal target = system.target();
  if (anchor) target.anchor = *anchor;
  if (amplitude) target.amplitude = *amplitude;
  if (period) target.period = *period;
  return target;
}

// A rollout's change: unset fields take the run's start values, else the trained ones.
template <class System, class Anchor, class Amplitude>
std::optional<typename System::Goal> rhythmic_change(const System& system, OptDouble time,
                                                     const typename System::Start& start,
                                                     const std::optional<Anchor>& anchor,
                                                     const std::optional<Amplitude>& amplitude, OptDouble period) {
  if (!time) return std::nullopt;
  system.require_trained();
  const auto& model = system.model();
  const Amplitude ones = Amplitude::Ones(system.dims());
  return typename System::Goal{anchor ? *anchor : start.anchor ? *start.anchor : model.anchor,
                            amplitude ? *amplitude : start.amplitude ? *start.amplitude : ones,
                            period ? *period : start.period ? *start.period : model.period};
}

template <class Model, class Start>
void bind_rhythmic_model(py::module_& m, const char* name, const char* start_name, Start Model::*start) {
  py::class_<Model>(m, name)
      .def_readonly("gains", &Model::gains)
      .def_readonly("n_kernels", &Model::n_kernels)
      .def_readonly("weights", &Model::weights)
      .def_readonly("period", &Model::period)
      .def_readonly("anchor", &Model::anchor)
      .def_readonly(start_name, start)
      .def("__repr__", [name, start_name](const py::object& self) {
        return fields_repr(self, name, {"n_kernels", "period", "anchor", start_name});
      });
}

template <class Dmp>
void bind_rhythmic_common(py::class_<Dmp>& c) {
  c.def("modulate",
        [](Dmp& d, const std::optional<typename Dmp::Goal::Anchor>& anchor,
           const std::optional<typename Dmp::Goal::Amplitude>& amplitude, OptDouble period, double filter_gain) {
          d.system().require_trained();
          d.set_goal(rhythmic_target(d.system(), anchor, amplitude, period), filter_gain);
        },
        py::arg("anchor") = py::none(), py::arg("amplitude") = py::none(), py::arg("period") = py::none(),
        py::arg("filter_gain") = 0.0)
      .def_property_readonly("anchor", [](const Dmp& d) { return d.goal().anchor; }, "The current anchor.")
      .def_property_readonly("amplitude", [](const Dmp& d) { return d.goal().amplitude; }, "The current amplitude.")
      .def_property_readonly("period", [](const Dmp& d) { return d.goal().period; }, "The current period (s).")
      .def_property_readonly("target", [](const Dmp& d) {
        const auto& t = d.system().target();
        return py::make_tuple(t.anchor, t.amplitude, t.period);
      }, "(anchor, amplitude, period) the run is going to.")
      .def("forcing",
           [](const Dmp& d, double phi) {
             d.system().require_trained();
             Eigen::VectorXd f;
             d.system().basis().forcing(phi, d.model().weights, f);
             return f;
           },
           py::arg("phi"));
}

void bind_rhythmic(py::module_& m) {
  const RhythmicFitOptions fo;
  py::class_<RhythmicFitOptions>(m, "RhythmicFitOptions")
      .def(py::init([](OptDouble period, double ridge) {
             RhythmicFitOptions out;
             out.period = period;
             out.ridge = ridge;
             out.validate();
             return out;
           }),
           py::arg("period") = py::none(), py::arg("ridge") = fo.ridge)
      .def_readonly("period", &RhythmicFitOptions::period)
      .def_readonly("ridge", &RhythmicFitOptions::ridge);
  m.attr("RHYTHMIC_ALPHA_Z") = kRhythmicAlphaZ;
  m.attr("RHYTHMIC_KERNELS") = kRhythmicKernels;
  m.attr("MAX_AMPLITUDE") = kMaxAmplitude;
  m.attr("MIN_PERIOD") = kMinPeriod;
  m.attr("MAX_PERIOD") = kMaxPeriod;
  m.attr("RHYTHMIC_ROLLOUT_CYCLES") = kRhythmicRolloutCycles;
  m.def("estimate_period",
        [](const Eigen::VectorXd& t, const Eigen::MatrixXd& values, const std::string& argument) {
          check_time(t);
          check_samples(values, t.size(), values.cols(), argument.c_str());
          return estimate_period(t, values, argument.c_str());
        },
        py::arg("t"), py::arg("values"), py::arg("argument") = "values",
        "The period (s) of a recording of a few cycles (ValueError when it shows no repeating cycle).");

  bind_rhythmic_model(m, "RhythmicPositionModel", "y0", &RhythmicPositionModel::y0);
  auto position = bind_runner<RhythmicPositionDMP>(m, "RhythmicPositionDMP");
  bind_position_step(position);
  position.def(py::init<int, const Gains&>(), py::arg("n_kernels"), py::arg("gains"))
      .def("fit",
           [](RhythmicPositionDMP& d, const std::vector<Eigen::VectorXd>& t, const std::vector<RowMatrix>& y,
              const RhythmicFitOptions& options) {
             std::vector<PositionDemo> demos;
             for (size_t i = 0; i < t.size(); ++i) demos.push_back(PositionDemo{t[i], y.at(i), std::nullopt, std::nullopt});
             py::gil_scoped_release release;
             d.fit(demos, options);
           },
           py::arg("t"), py::arg("y"), py::arg("options"), "One recording or several: lists with one array each.")
      .def_property_readonly("dims", [](const RhythmicPositionDMP& d) { return d.system().dims(); })
      .def("reset",
           [](RhythmicPositionDMP& d, OptVec y0, OptVec yd0, OptVec anchor, OptVec amplitude, OptDouble period) {
             d.reset(RhythmicPositionStart{y0, yd0, anchor, amplitude, period});
           },
           py::arg("y0") = py::none(), py::arg("yd0") = py::none(), py::arg("anchor") = py::none(),
           py::arg("amplitude") = py::none(), py::arg("period") = py::none())
      .def("rollout",
           [](RhythmicPositionDMP& d, double dt, OptDouble duration, OptVec y0, OptVec yd0, OptVec anchor,
              OptVec amplitude, OptDouble period, OptDouble switch_time, OptVec switch_anchor, OptVec switch_amplitude,
              OptDouble switch_period, double filter_gain) {
             const RhythmicPositionStart start{y0, yd0, anchor, amplitude, period};
             return rollout(d, dt, duration, start, switch_time,
                            rhythmic_change(d.system(), switch_time, start, switch_anchor, switch_amplitude,
                                            switch_period),
                            filter_gain);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("y0") = py::none(), py::arg("yd0") = py::none(),
           py::arg("anchor") = py::none(), py::arg("amplitude") = py::none(), py::arg("period") = py::none(),
           py::arg("switch_time") = py::none(), py::arg("switch_anchor") = py::none(),
           py::arg("switch_amplitude") = py::none(), py::arg("switch_period") = py::none(),
           py::arg("filter_gain") = 0.0);
  bind_rhythmic_common(position);

  bind_rhythmic_model(m, "RhythmicOrientationModel", "q0", &RhythmicOrientationModel::q0);
  auto orientation = bind_runner<RhythmicOrientationDMP>(m, "RhythmicOrientationDMP");
  bind_orientation_step(orientation);
  orientation.def(py::init<int, const Gains&>(), py::arg("n_kernels"), py::arg("gains"))
      .def("fit",
           [](RhythmicOrientationDMP& d, const std::vector<Eigen::VectorXd>& t, const std::vector<QuatStack>& q,
              const RhythmicFitOptions& options) {
             std::vector<OrientationDemo> demos;
             for (size_t i = 0; i < t.size(); ++i)
               demos.push_back(OrientationDemo{t[i], q.at(i), std::nullopt, std::nullopt});
             py::gil_scoped_release release;
             d.fit(demos, options);
           },
           py::arg("t"), py::arg("q"), py::arg("options"), "One recording or several: lists with one array each.")
      .def("reset",
           [](RhythmicOrientationDMP& d, OptQuat q0, OptVec3 omega0, OptQuat anchor, OptVec3 amplitude,
              OptDouble period) { d.reset(RhythmicOrientationStart{q0, anchor, omega0, amplitude, period}); },
           py::arg("q0") = py::none(), py::arg("omega0") = py::none(), py::arg("anchor") = py::none(),
           py::arg("amplitude") = py::none(), py::arg("period") = py::none())
      .def("rollout",
           [](RhythmicOrientationDMP& d, double dt, OptDouble duration, OptQuat q0, OptVec3 omega0, OptQuat anchor,
              OptVec3 amplitude, OptDouble period, OptDouble switch_time, OptQuat switch_anchor,
              OptVec3 switch_amplitude, OptDouble switch_period, double filter_gain) {
             const RhythmicOrientationStart start{q0, anchor, omega0, amplitude, period};
             return rollout(d, dt, duration, start, switch_time,
                            rhythmic_change(d.system(), switch_time, start, switch_anchor, switch_amplitude,
                                            switch_period),
                            filter_gain);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("q0") = py::none(),
           py::arg("omega0") = py::none(), py::arg("anchor") = py::none(), py::arg("amplitude") = py::none(),
           py::arg("period") = py::none(), py::arg("switch_time") = py::none(), py::arg("switch_anchor") = py::none(),
           py::arg("switch_amplitude") = py::none(), py::arg("switch_period") = py::none(),
           py::arg("filter_gain") = 0.0);
  bind_rhythmic_common(orientation);

  py::class_<RhythmicCartesianModel>(m, "RhythmicCartesianModel")
      .def_readonly("position", &RhythmicCartesianModel::position)
      .def_readonly("orientation", &RhythmicCartesianModel::orientation)
      .def_property_readonly("period", [](const RhythmicCartesianModel& c) { return c.position.period; })
      .def("__repr__", [](const py::object& self) {
        return fields_repr(self, "RhythmicCartesianModel", {"period", "position", "orientation"});
      });
  auto cartesian = bind_runner<RhythmicCartesianDMP>(m, "RhythmicCartesianDMP");
  bind_cartesian_step(cartesian);
  cartesian
      .def(py::init<int, const Gains&>(), py::arg("n_kernels"), py::arg("gains"))
      .def("fit",
           [](RhythmicCartesianDMP& d, const std::vector<Eigen::VectorXd>& t, const std::vector<RowMatrix>& y,
              const std::vector<QuatStack>& q, const RhythmicFitOptions& options) {
             std::vector<CartesianDemo> demos;
             for (size_t i = 0; i < t.size(); ++i) demos.push_back(CartesianDemo{t[i], y.at(i), q.at(i)});
             py::gil_scoped_release release;
             d.fit(demos, options);
           },
           py::arg("t"), py::arg("y"), py::arg("q"), py::arg("options"),
           "One recording or several: lists with one array each.")
      .def_property_readonly("dims", [](const RhythmicCartesianDMP& d) { return d.system().dims(); })
      .def_property_readonly("y_anchor", [](const RhythmicCartesianDMP& d) { return d.goal().position.anchor; })
      .def_property_readonly("q_anchor", [](const RhythmicCartesianDMP& d) { return d.goal().orientation.anchor; })
      .def_property_readonly("y_amplitude", [](const RhythmicCartesianDMP& d) { return d.goal().position.amplitude; })
      .def_property_readonly("q_amplitude",
                             [](const RhythmicCartesianDMP& d) { return d.goal().orientation.amplitude; })
      .def_property_readonly("period", [](const RhythmicCartesianDMP& d) { return d.goal().position.period; })
      .def("modulate",
           [](RhythmicCartesianDMP& d, OptVec y_anchor, OptQuat q_anchor, OptVec y_amplitude, OptVec3 q_amplitude,
              OptDouble period, double filter_gain) {
             d.system().require_trained();
             RhythmicCartesianTarget target = d.system().target();
             target.position = rhythmic_target(d.system().position(), y_anchor, y_amplitude, period);
             target.orientation = rhythmic_target(d.system().orientation(), q_anchor, q_amplitude, period);
             d.set_goal(target, filter_gain);
           },
           py::arg("y_anchor") = py::none(), py::arg("q_anchor") = py::none(), py::arg("y_amplitude") = py::none(),
           py::arg("q_amplitude") = py::none(), py::arg("period") = py::none(), py::arg("filter_gain") = 0.0)
      .def("reset",
           [](RhythmicCartesianDMP& d, OptVec y0, OptVec yd0, OptVec y_anchor, OptVec y_amplitude, OptQuat q0,
              OptVec3 omega0, OptQuat q_anchor, OptVec3 q_amplitude, OptDouble period) {
             d.reset(RhythmicCartesianStart{y0, yd0, y_anchor, y_amplitude, q0, q_anchor, omega0, q_amplitude, period});
           },
           py::arg("y0") = py::none(), py::arg("yd0") = py::none(), py::arg("y_anchor") = py::none(),
           py::arg("y_amplitude") = py::none(), py::arg("q0") = py::none(), py::arg("omega0") = py::none(),
           py::arg("q_anchor") = py::none(), py::arg("q_amplitude") = py::none(), py::arg("period") = py::none())
      .def("rollout",
           [](RhythmicCartesianDMP& d, double dt, OptDouble duration, OptVec y0, OptVec yd0, OptVec y_anchor,
              OptVec y_amplitude, OptQuat q0, OptVec3 omega0, OptQuat q_anchor, OptVec3 q_amplitude, OptDouble period,
              OptDouble switch_time, OptVec switch_y_anchor, OptQuat switch_q_anchor, OptVec switch_y_amplitude,
              OptVec3 switch_q_amplitude, OptDouble switch_period, double filter_gain) {
             const RhythmicCartesianStart start{y0, yd0, y_anchor, y_amplitude, q0, q_anchor, omega0, q_amplitude, period};
             std::optional<RhythmicCartesianTarget> change;
             if (switch_time) {
               const auto position = rhythmic_change(d.system().position(), switch_time,
                                                     RhythmicPositionStart{y0, yd0, y_anchor, y_amplitude, period},
                                                     switch_y_anchor, switch_y_amplitude, switch_period);
               const auto orientation = rhythmic_change(
                   d.system().orientation(), switch_time, RhythmicOrientationStart{q0, q_anchor, omega0, q_amplitude, period},
                   switch_q_anchor, switch_q_amplitude, switch_period);
               change = RhythmicCartesianTarget{*position, *orientation};
             }
             return rollout(d, dt, duration, start, switch_time, change, filter_gain);
           },
           py::arg("dt"), py::arg("duration") = py::none(), py::arg("y0") = py::none(), py::arg("yd0") = py::none(),
           py::arg("y_anchor") = py::none(), py::arg("y_amplitude") = py::none(), py::arg("q0") = py::none(),
           py::arg("omega0") = py::none(), py::arg("q_anchor") = py::none(), py::arg("q_amplitude") = py::none(),
           py::arg("period") = py::none(), py::arg("switch_time") = py::none(),
           py::arg("switch_y_anchor") = py::none(), py::arg("switch_q_anchor") = py::none(),
           py::arg("switch_y_amplitude") = py::none(), py::arg("switch_q_amplitude") = py::none(),
           py::arg("switch_period") = py::none(), py::arg("filter_gain") = 0.0);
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
  m.def("to_json", [](const RhythmicPositionDMP& d) { return to_json(d); }, py::arg("dmp"));
  m.def("to_json", [](const RhythmicOrientationDMP& d) { return to_json(d); }, py::arg("dmp"));
  m.def("to_json", [](const RhythmicCartesianDMP& d) { return to_json(d); }, py::arg("dmp"));
  m.def("from_json", &dmp_from_json, py::arg("text"), py::arg("where") = "model",
        "The DMP of a model file's text; ValueError naming `where` for anything else.");
  m.def("save_model", [](const PositionDMP& d, const std::string& path) { save_model(d, path); }, py::arg("dmp"),
        py::arg("path"));
  m.def("save_model", [](const OrientationDMP& d, const std::string& path) { save_model(d, path); }, py::arg("dmp"),
        py::arg("path"));
  m.def("save_model", [](const CartesianDMP& d, const std::string& path) { save_model(d, path); }, py::arg("dmp"),
        py::arg("path"));
  m.def("save_model", [](const RhythmicPositionDMP& d, const std::string& path) { save_model(d, path); },
        py::arg("dmp"), py::arg("path"));
  m.def("save_model", [](const RhythmicOrientationDMP& d, const std::string& path) { save_model(d, path); },
        py::arg("dmp"), py::arg("path"));
  m.def("save_model", [](const RhythmicCartesianDMP& d, const std::string& path) { save_model(d, path); },
        py::arg("dmp"), py::arg("path"));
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
  bind_shaping(m);
  bind_position(m);
  bind_orientation(m);
  bind_cartesian(m);
  bind_rhythmic(m);
  bind_model_files(m);
  bind_demo(m);
}
