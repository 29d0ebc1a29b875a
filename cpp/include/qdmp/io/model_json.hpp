// The model file: a trained DMP (any kind) and its modulation settings as
// versioned JSON, read strictly and written atomically. One format for C++
// and Python (qdmp.save / qdmp.load call these functions).
//
// Version 7 (qdmp 0.4 writes it; docs/model-format.md maps each version to the qdmp that wrote it):
//   {"format": "qdmp-model", "version": 7, "writer": "qdmp 0.4.0", "kind": "position"|"orientation"|"cartesian",
//    "n_kernels", "alpha_z", "beta_z", "alpha_x", "gate": "none"|"phase",
//    "integrator": "rk4"|"euler",
//    "stop": null|"phase"|"tau", "stop_gain", "coupling": null|"spatial", "coupling_gain",
//    "rotation_weight" (cartesian), "formulation": "error"|"ude" (orientation, cartesian),
//    and the trained part(s): {"tau", "y0" | "q0", "goal", "scaled", "weights"} at the top
//    level (position, orientation) or under "position" and "orientation" (cartesian)}
// and the demo's initial velocity, "omega0" (orientation) or "yd0" (position),
// and the orientation's unwrapped start error "e0" (with its whole turns) and
// "path_turn", the demo's rotation summed along its path;
// for the discrete kinds, what of the shaping belongs to the task (shaping.hpp),
// each only when set: "limits": {"max_velocity", "max_angular_velocity",
// "max_acceleration", "max_angular_acceleration"} (a number, or null for no limit) and, orientation and cartesian, "cones":
// [{"tool_axis", "world_axis", "max_angle", "reach", "gain"}, ...]. (The
// obstacles belong to the run, the via-points to a run's goal: not saved.)
// The rhythmic kinds (version 5 on): "kind": "rhythmic_position"|"rhythmic_orientation"|"rhythmic_cartesian",
// the settings without "alpha_x" and "gate" (their phase is an angle, their linear part always acts), and
// "period" and the trained part(s) {"anchor", "y0" | "q0", "weights"} at the top level or under "position"
// and "orientation" (rhythmic_cartesian, with "rotation_weight").
// Version 6 is the same without "path_turn" (then e0); version 5 also without "limits" and "cones"; version 4 also without "writer"; version 3 also without "integrator" (then "rk4", the scheme its
// writers defaulted to); version 2 (qdmp 0.2) also without "e0" (then 2 log(goal conj(q0)));
// version 1 (qdmp 0.1) also without "rotation_weight", "omega0" and "yd0"
// (a demo velocity of zero). Both still load.
#pragma once

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/errors.hpp"
#include "qdmp/limits.hpp"
#include "qdmp/io/safe_file.hpp"
#include "qdmp/version.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/position_dmp.hpp"
#include "qdmp/dmp/rhythmic_cartesian_dmp.hpp"
#include "qdmp/dmp/rhythmic_dmp.hpp"

namespace qdmp {

constexpr const char* kModelFormat = "qdmp-model";
constexpr int kModelFormatVersion = 7;

using AnyDMP = std::variant<PositionDMP, OrientationDMP, CartesianDMP, RhythmicPositionDMP, RhythmicOrientationDMP,
                            RhythmicCartesianDMP>;

inline const char* kind_name(const AnyDMP& dmp) {
  static const char* names[] = {"position",          "orientation",          "cartesian",
                                "rhythmic_position", "rhythmic_orientation", "rhythmic_cartesian"};
  return names[dmp.index()];
}

// The model file's kind of a DMP type.
template <class Dmp>
const char* kind_name() {
  return kind_name(AnyDMP(std::in_place_type<Dmp>));
}

namespace model_json {

using Json = nlohmann::json;

inline const char* gate_name(LinearGate g) { return g == LinearGate::Phase ? "phase" : "none"; }

inline Json stop_name(Stop s) { return s == Stop::None ? Json(nullptr) : Json(s == Stop::Phase ? "phase" : "tau"); }

inline Json coupling_name(Coupling c) { return c == Coupling::None ? Json(nullptr) : Json("spatial"); }

template <class Vector>
Json vector_json(const Vector& v) {
  Json out = Json::array();
  for (Eigen::Index k = 0; k < v.size(); ++k) out.push_back(v[k]);
  return out;
}

inline Json matrix_json(const Eigen::MatrixXd& m) {
  Json out = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) out.push_back(vector_json(m.row(r)));
  return out;
}

inline Json scaled_json(const Eigen::Matrix<bool, Eigen::Dynamic, 1>& scaled) {
  Json out = Json::array();
  for (Eigen::Index k = 0; k < scaled.size(); ++k) out.push_back(static_cast<bool>(scaled[k]));
  return out;
}

// The settings of every kind; a rhythmic kind has no alpha_x and no gate.
inline void write_settings(Json& out, const char* kind, const Gains& gains, std::optional<LinearGate> gate,
                           int n_kernels, const Modulation& m, Integrator integrator) {
  out["format"] = kModelFormat;
  out["version"] = kModelFormatVersion;
  out["writer"] = std::string("qdmp ") + kVersion;
  out["kind"] = kind;
  out["n_kernels"] = n_kernels;
  out["alpha_z"] = gains.alpha_z;
  out["beta_z"] = gains.beta_z;
  if (gate) {
    out["alpha_x"] = gains.alpha_x;
    out["gate"] = gate_name(*gate);
  }
  out["integrator"] = integrator_name(integrator);
  out["stop"] = stop_name(m.stop);
  out["stop_gain"] = m.stop_gain;
  out["coupling"] = coupling_name(m.coupling);
  out["coupling_gain"] = m.coupling_gain;
}

// The task's shaping of a discrete DMP (above): its limits and, where it
// has an orientation, its cones; nothing of what is not set.
template <class Dmp>
void write_shaping(Json& out, const Dmp& dmp) {
  const MotionLimits& l = dmp.limits();
  if (l.any()) {
    const auto limit = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
    out["limits"] = Json{{"max_velocity", limit(l.max_velocity)}, {"max_angular_velocity", limit(l.max_angular_velocity)},
                         {"max_acceleration", limit(l.max_acceleration)},
                         {"max_angular_acceleration", limit(l.max_angular_acceleration)}};
  }
  const ConeSet* cones = nullptr;
  if constexpr (std::is_same_v<Dmp, OrientationDMP>) cones = &dmp.system().cones();
  if constexpr (std::is_same_v<Dmp, CartesianDMP>) cones = &dmp.system().orientation().cones();
  if (cones && !cones->empty()) {
    Json list = Json::array();
    for (const ConeField& f : cones->fields()) {
      const OrientationCone& c = f.source();
      list.push_back(Json{{"tool_axis", vector_json(c.tool_axis)}, {"world_axis", vector_json(c.world_axis)},
                          {"max_angle", c.max_angle}, {"reach", c.reach}, {"gain", c.gain}});
    }
    out["cones"] = list;
  }
}

inline Json part_json(const PositionModel& p) {
  const Eigen::VectorXd yd0 = p.yd0.size() == p.y0.size() ? p.yd0 : Eigen::VectorXd::Zero(p.y0.size());
  return Json{{"tau", p.tau}, {"y0", vector_json(p.y0)}, {"yd0", vector_json(yd0)}, {"goal", vector_json(p.goal)},
              {"scaled", scaled_json(p.scaled)}, {"weights", matrix_json(p.weights)}};
}

inline Json part_json(const OrientationModel& o) {
  Eigen::Matrix<bool, Eigen::Dynamic, 1> scaled = o.scaled;
  return Json{{"tau", o.tau},
              {"q0", vector_json(o.q0)},
              {"omega0", vector_json(o.omega0)},
              {"e0", vector_json(o.e0)},
              {"path_turn", vector_json(o.path_turn)},
              {"goal", vector_json(o.goal)},
              {"scaled", scaled_json(scaled)},
              {"weights", matrix_json(o.weights)}};
}

inline Json part_json(const RhythmicPositionModel& p) {
  return Json{{"anchor", vector_json(p.anchor)}, {"y0", vector_json(p.y0)}, {"weights", matrix_json(p.weights)}};
}

inline Json part_json(const RhythmicOrientationModel& o) {
  return Json{{"anchor", vector_json(o.anchor)}, {"q0", vector_json(o.q0)}, {"weights", matrix_json(o.weights)}};
}

// ---- Reading: every field's presence, type and range, with its path ----

class Reader {
 public:
  Reader(const Json& object, std::string where) : object_(object), where_(std::move(where)) {
    if (!object_.is_object()) fail_here("must be a JSON object");
  }

  [[noreturn]] void fail_here(const std::string& what) const { throw InvalidArgument(where_, what); }
  [[noreturn]] void fail_field(const char* key, const std::string& what) const {
    throw InvalidArgument(where_, "field '" + std::string(key) + "' " + what);
  }

  // Unknown fields are an error: a misspelt option must not be ignored.
  void only(const std::vector<std::string>& keys) const {
    for (auto it = object_.begin(); it != object_.end(); ++it)
      if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) fail_here("unknown field '" + it.key() + "'");
  }

  bool has(const char* key) const { return object_.contains(key); }

  const Json& field(const char* key) const {
    const auto it = object_.find(key);
    if (it == object_.end()) fail_here("missing field '" + std::string(key) + "'");
    return *it;
  }

  double number(const char* key) const { return number_value(field(key), key); }

  double positive(const char* key) const {
    const double v = number(key);
    if (!(v > 0.0)) fail_field(key, "must be > 0, got " + number_text(v));
    return v;
  }

  double nonnegative(const char* key) const {
    const double v = number(key);
    if (!(v >= 0.0)) fail_field(key, "must be >= 0, got " + number_text(v));
    return v;
  }

  long long integer(const char* key, long long lo, long long hi) const {
    const Json& v = field(key);
    if (!v.is_number_integer()) fail_field(key, "must be an integer");
    if (v.is_number_unsigned() && v.get<unsigned long long>() > static_cast<unsigned long long>(hi))
      fail_field(key, "must be in " + std::to_string(lo) + ".." + std::to_string(hi));
    const long long i = v.get<long long>();
    if (i < lo || i > hi) fail_field(key, "must be in " + std::to_string(lo) + ".." + std::to_string(hi));
    return i;
  }

  std::string text(const char* key) const {
    const Json& v = field(key);
    if (!v.is_string()) fail_field(key, "must be a string");
    return v.get<std::string>();
  }

  // A string of `names`, or null where `allow_null`; returns its index (null: -1).
  int choice(const char* key, std::initializer_list<const char*> names, bool allow_null = false) const {
    const Json& v = field(key);
    if (allow_null && v.is_null()) return -1;
    std::string list;
    int i = 0;
    for (const char* n : names) {
      if (v.is_string() && v.get<std::string>() == n) return i;
      list += std::string(i ? ", " : "") + "'" + n + "'";
      ++i;
    }
    fail_field(key, "must be one of " + list + (allow_null ? " or null" : "") + ", got " + v.dump());
  }

  Eigen::VectorXd vector(const char* key, long long size) const {
    const Json& v = field(key);
    if (!v.is_array()) fail_field(key, "must be an array of numbers");
    if (size >= 0 && static_cast<long long>(v.size()) != size)
      fail_field(key, "must have " + std::to_string(size) + " entries, got " + std::to_string(v.size()));
    Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
    for (std::size_t k = 0; k < v.size(); ++k) out[static_cast<Eigen::Index>(k)] = number_value(v[k], key);
    return out;
  }

  Eigen::Matrix<bool, Eigen::Dynamic, 1> flags(const char* key, long long size) const {
    const Json& v = field(key);
    if (!v.is_array() || static_cast<long long>(v.size()) != size)
      fail_field(key, "must be an array of " + std::to_string(size) + " booleans");
    Eigen::Matrix<bool, Eigen::Dynamic, 1> out(size);
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (!v[k].is_boolean()) fail_field(key, "must be an array of " + std::to_string(size) + " booleans");
      out[static_cast<Eigen::Index>(k)] = v[k].get<bool>();
    }
    return out;
  }

  // rows x cols numbers, checked before the matrix is allocated.
  Eigen::MatrixXd matrix(const char* key, long long rows, long long cols) const {
    const Json& v = field(key);
    const std::string shape = "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")";
    if (!v.is_array() || static_cast<long long>(v.size()) != rows)
      fail_field(key, "must be an array of shape " + shape);
    for (const Json& row : v)
      if (!row.is_array() || static_cast<long long>(row.size()) != cols)
        fail_field(key, "must be an array of shape " + shape);
    Eigen::MatrixXd out(rows, cols);
    for (long long r = 0; r < rows; ++r)
      for (long long c = 0; c < cols; ++c) out(r, c) = number_value(v[r][c], key);
    return out;
  }

  Reader object(const char* key) const { return Reader(field(key), where_ + "." + key); }
  const std::string& where() const { return where_; }

 private:
  double number_value(const Json& v, const char* key) const {
    if (!v.is_number()) fail_field(key, "must be a number, got " + std::string(v.type_name()));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail_field(key, "must be finite");
    return d;
  }

  const Json& object_;
  std::string where_;
};

// The fields of each part of a file.
inline std::vector<std::string> keys(std::initializer_list<std::initializer_list<const char*>> groups) {
  std::vector<std::string> out;
  for (const auto& group : groups) out.insert(out.end(), group.begin(), group.end());
  return out;
}
const std::initializer_list<const char*> kSettingKeys = {"format", "version", "writer", "kind", "n_kernels", "alpha_z",
                                                         "beta_z", "alpha_x", "gate", "stop", "stop_gain",
                                                         "coupling", "coupling_gain", "integrator"};
const std::initializer_list<const char*> kShapingKeys = {"limits", "cones"};  // the discrete kinds, version 6 on
const std::initializer_list<const char*> kPositionKeys = {"tau", "y0", "yd0", "goal", "scaled", "weights"};
const std::initializer_list<const char*> kOrientationKeys = {"tau",  "q0",     "omega0", "e0",
                                                             "path_turn", "goal", "scaled", "weights"};
const std::initializer_list<const char*> kRhythmicSettingKeys = {"format", "version", "writer", "kind", "n_kernels",
                                                                 "alpha_z", "beta_z", "stop", "stop_gain", "coupling",
                                                                 "coupling_gain", "integrator"};
const std::initializer_list<const char*> kRhythmicPositionKeys = {"anchor", "y0", "weights"};
const std::initializer_list<const char*> kRhythmicOrientationKeys = {"anchor", "q0", "weights"};

struct Settings {
  int version = kModelFormatVersion;
  Gains gains;
  LinearGate gate = LinearGate::None;
  int n_kernels = 0;
  Modulation modulation;
  Formulation formulation = Formulation::Error;
  Integrator integrator = kDefaultIntegrator;
};

inline Settings read_settings(const Reader& r, bool with_formulation, bool with_rotation_weight, bool rhythmic = false) {
  Settings s;
  s.version = static_cast<int>(r.field("version").get<long long>());
  s.n_kernels = static_cast<int>(r.integer("n_kernels", 1, kMaxKernels));
  s.gains = Gains{r.positive("alpha_z"), r.positive("beta_z"), rhythmic ? kDefaultAlphaX : r.positive("alpha_x")};
  if (!rhythmic) s.gate = r.choice("gate", {"none", "phase"}) == 1 ? LinearGate::Phase : LinearGate::None;
  const int stop = r.choice("stop", {"phase", "tau"}, true);
  s.modulation.stop = stop < 0 ? Stop::None : stop == 0 ? Stop::Phase : Stop::Tau;
  s.modulation.stop_gain = r.nonnegative("stop_gain");
  s.modulation.coupling = r.choice("coupling", {"spatial"}, true) < 0 ? Coupling::None : Coupling::Spatial;
  s.modulation.coupling_gain = r.nonnegative("coupling_gain");
  if (with_rotation_weight)
    s.modulation.rotation_weight = r.nonnegative("rotation_weight");
  else if (r.has("rotation_weight"))
    r.fail_field("rotation_weight", s.version < 2 ? "is not a field of format version 1"
                                                  : "is a field of Cartesian models only");
  if (with_formulation) s.formulation = r.choice("formulation", {"error", "ude"}) == 1 ? Formulation::Ude : Formulation::Error;
  if (s.version >= 5) {
    const Json& writer = r.field("writer");
    if (!(writer.is_string() && !writer.get_ref<const std::string&>().empty()))
      r.fail_field("writer", "must name the program that wrote the file, such as \"qdmp 0.4.0\"");
  } else if (r.has("writer")) {
    r.fail_field("writer", "is not a field of format version " + std::to_string(s.version));
  }
  if (s.version >= 4)
    s.integrator = r.choice("integrator", {"rk4", "euler"}) == 1 ? Integrator::SemiImplicitEuler : Integrator::RungeKutta4;
  else if (r.has("integrator"))
    r.fail_field("integrator", "is not a field of format version " + std::to_string(s.version));
  try {
    s.modulation.validate();
  } catch (const InvalidArgument& e) {
    r.fail_here(e.what());
  }
  return s;
}

// The fields every trained part has: the settings and tau.
template <class Model>
Model part_with_settings(const Reader& r, const Settings& s) {
  Model m;
  m.gains = s.gains;
  m.gate = s.gate;
  m.n_kernels = s.n_kernels;
  m.tau = r.positive("tau");
  return m;
}

// The trained part: at the top level of a single model, nested (and then
// checked for unknown fields here) in a Cartesian one.
inline PositionModel read_position(const Reader& r, const Settings& s, bool nested) {
  if (nested) r.only(keys({kPositionKeys}));
  PositionModel m = part_with_settings<PositionModel>(r, s);
  const Json& y0 = r.field("y0");
  if (!y0.is_array() || y0.empty() || static_cast<long long>(y0.size()) > kMaxDimensions)
    r.fail_field("y0", "must be an array of 1.." + std::to_string(kMaxDimensions) + " numbers");
  const long long dims = static_cast<long long>(y0.size());
  m.y0 = r.vector("y0", dims);
  m.yd0 = s.version >= 2 ? r.vector("yd0", dims) : Eigen::VectorXd::Zero(dims);  // version 1: at rest
  m.goal = r.vector("goal", dims);
  m.scaled = r.flags("scaled", dims);
  m.weights = r.matrix("weights", s.n_kernels, dims);
  return m;
}

inline OrientationModel read_orientation(const Reader& r, const Settings& s, bool nested) {
  if (nested) r.only(keys({kOrientationKeys}));
  OrientationModel m = part_with_settings<OrientationModel>(r, s);
  m.formulation = s.formulation;
  m.q0 = r.vector("q0", 4);
  m.omega0 = s.version >= 2 ? Vec3(r.vector("omega0", 3)) : Vec3::Zero();  // version 1: at rest
  m.goal = r.vector("goal", 4);
  if (s.version >= 3) {
    m.e0 = r.vector("e0", 3);
  } else {
    if (r.has("e0")) r.fail_field("e0", "is not a field of format version " + std::to_string(s.version));
    m.e0 = quat::error(m.goal, m.q0);  // versions 1 and 2: less than a full turn
  }
  if (s.version >= 7) {
    m.path_turn = r.vector("path_turn", 3);
  } else {
    if (r.has("path_turn")) r.fail_field("path_turn", "is not a field of format version " + std::to_string(s.version));
    m.path_turn = m.e0;  // versions 1 to 6: the turns e0 holds
  }
  m.scaled = r.flags("scaled", 3);
  m.weights = r.matrix("weights", s.n_kernels, 3);
  return m;
}

// The rhythmic kinds' trained part, at the top level or nested (then
// checked for unknown fields here) in a Cartesian one.
inline RhythmicPositionModel read_rhythmic_position(const Reader& r, const Settings& s, double period, bool nested) {
  if (nested) r.only(keys({kRhythmicPositionKeys}));
  RhythmicPositionModel m;
  m.gains = s.gains;
  m.n_kernels = s.n_kernels;
  m.period = period;
  const Json& anchor = r.field("anchor");
  if (!anchor.is_array() || anchor.empty() || static_cast<long long>(anchor.size()) > kMaxDimensions)
    r.fail_field("anchor", "must be an array of 1.." + std::to_string(kMaxDimensions) + " numbers");
  const long long dims = static_cast<long long>(anchor.size());
  m.anchor = r.vector("anchor", dims);
  m.y0 = r.vector("y0", dims);
  m.weights = r.matrix("weights", s.n_kernels, dims);
  return m;
}

inline RhythmicOrientationModel read_rhythmic_orientation(const Reader& r, const Settings& s, double period,
                                                          bool nested) {
  if (nested) r.only(keys({kRhythmicOrientationKeys}));
  RhythmicOrientationModel m;
  m.gains = s.gains;
  m.n_kernels = s.n_kernels;
  m.period = period;
  m.anchor = r.vector("anchor", 4);
  m.q0 = r.vector("q0", 4);
  m.weights = r.matrix("weights", s.n_kernels, 3);
  return m;
}

// The nesting depth of a JSON text (arrays and objects), strings skipped;
// checked before parsing so that no input can exhaust the stack.
inline int nesting_depth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

// The limits and cones of a file (version 6 on), into the restored DMP.
template <class Dmp>
void read_shaping(const Reader& r, int version, Dmp& dmp) {
  for (const char* key : {"limits", "cones"})
    if (r.has(key) && version < 6) r.fail_field(key, "is not a field of format version " + std::to_string(version));
  if (r.has("limits")) {
    const Reader l = r.object("limits");
    l.only({"max_velocity", "max_angular_velocity", "max_acceleration", "max_angular_acceleration"});
    const auto limit = [&](const char* key) {
      return !l.has(key) || l.field(key).is_null() ? std::numeric_limits<double>::infinity() : l.positive(key);
    };
    dmp.set_limits(MotionLimits{limit("max_velocity"), limit("max_angular_velocity"), limit("max_acceleration"),
                                limit("max_angular_acceleration")});
  }
  if (!r.has("cones")) return;
  if constexpr (std::is_same_v<Dmp, PositionDMP>) {
    r.fail_field("cones", "is a field of orientation and Cartesian models only");
  } else {
    const Json& list = r.field("cones");
    if (!list.is_array() || list.size() > 64) r.fail_field("cones", "must be an array of at most 64 cones");
    std::vector<OrientationCone> cones;
    for (size_t i = 0; i < list.size(); ++i) {
      const Reader c(list[i], r.where() + ".cones[" + std::to_string(i) + "]");
      c.only({"tool_axis", "world_axis", "max_angle", "reach", "gain"});
      cones.push_back(OrientationCone{c.vector("tool_axis", 3), c.vector("world_axis", 3), c.positive("max_angle"),
                                      c.positive("reach"), c.positive("gain")});
    }
    dmp.set_cones(cones);
  }
}

// A file's text within the size and nesting a file of qdmp may have
// (checked before parsing, so that no input can exhaust memory or the stack).
inline void check_json_text(const std::string& text, const std::string& where, const char* what) {
  if (!(static_cast<std::int64_t>(text.size()) <= kMaxModelFileBytes))
    throw InvalidArgument(where, "is larger than " + std::to_string(kMaxModelFileBytes) + " bytes");
  if (nesting_depth(text) > kMaxModelNesting)
    throw InvalidArgument(where, std::string("is nested deeper than ") + what + " can be (" +
                                     std::to_string(kMaxModelNesting) + ")");
}

// A model restored into a DMP; a model the DMP rejects names the file.
template <class Dmp, class Model>
Dmp restored(Dmp dmp, const Model& model, const Settings& settings, const std::string& where,
             const Reader* shaping = nullptr) {
  try {
    dmp.set_model(model);
    dmp.set_modulation(settings.modulation);
    dmp.set_integrator(settings.integrator);
    if constexpr (!Dmp::kPeriodic)
      if (shaping) read_shaping(*shaping, settings.version, dmp);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(where, e.what());
  }
  return dmp;
}

}  // namespace model_json

// The model file's text for a trained DMP of any kind.
template <class System>
std::string to_json(const DMP<System>& dmp) {
  using namespace model_json;
  dmp.system().require_trained();
  const auto& m = dmp.model();
  Json out;
  if constexpr (std::is_same_v<System, RhythmicCartesianSystem>) {
    write_settings(out, "rhythmic_cartesian", m.position.gains, std::nullopt, m.position.n_kernels, dmp.modulation(),
                   dmp.integrator());
    out["rotation_weight"] = dmp.modulation().rotation_weight;
    out["period"] = m.position.period;
    out["position"] = part_json(m.position);
    out["orientation"] = part_json(m.orientation);
  } else if constexpr (System::kPeriodic) {
    constexpr bool orientation = std::is_same_v<System, RhythmicOrientationSystem>;
    write_settings(out, orientation ? "rhythmic_orientation" : "rhythmic_position", m.gains, std::nullopt,
                   m.n_kernels, dmp.modulation(), dmp.integrator());
    out["period"] = m.period;
    out.update(part_json(m));
  } else if constexpr (std::is_same_v<System, CartesianSystem>) {
    write_settings(out, "cartesian", m.position.gains, m.position.gate, m.position.n_kernels, dmp.modulation(),
                   dmp.integrator());
    out["rotation_weight"] = dmp.modulation().rotation_weight;
    out["formulation"] = formulation_name(m.orientation.formulation);
    out["position"] = part_json(m.position);
    out["orientation"] = part_json(m.orientation);
    write_shaping(out, dmp);
  } else {
    constexpr bool orientation = std::is_same_v<System, OrientationSystem>;
    write_settings(out, orientation ? "orientation" : "position", m.gains, m.gate, m.n_kernels, dmp.modulation(),
                   dmp.integrator());
    if constexpr (orientation) out["formulation"] = formulation_name(m.formulation);
    out.update(part_json(m));
    write_shaping(out, dmp);
  }
  return out.dump(1);
}

inline std::string to_json(const AnyDMP& dmp) {
  return std::visit([](const auto& d) { return to_json(d); }, dmp);
}

// Reads a model file's text; `where` (a path) starts every error message.
// Throws InvalidArgument for anything but a valid model of a known version.
inline AnyDMP dmp_from_json(const std::string& text, const std::string& where = "model") {
  using namespace model_json;
  check_json_text(text, where, "a model file");
  Json doc;
  // A key given twice in one object: JSON leaves it to the reader, and the
  // last one would silently win.
  std::vector<std::vector<std::string>> object_keys;
  std::string twice;
  const auto refuse_twice = [&](int, Json::parse_event_t event, Json& parsed) {
    if (event == Json::parse_event_t::object_start) object_keys.emplace_back();
    if (event == Json::parse_event_t::object_end) object_keys.pop_back();
    if (event == Json::parse_event_t::key && twice.empty()) {
      std::vector<std::string>& seen = object_keys.back();
      const std::string key = parsed.get<std::string>();
      if (std::find(seen.begin(), seen.end(), key) != seen.end()) twice = key;
      seen.push_back(key);
    }
    return true;
  };
  try {
    doc = Json::parse(text, refuse_twice);
  } catch (const Json::exception& e) {
    throw InvalidArgument(where, std::string("is not valid JSON (") + e.what() + ")");
  }
  if (!twice.empty()) throw InvalidArgument(where, "has the field '" + twice + "' twice");
  const Reader r(doc, where);
  if (!(r.has("format") && r.field("format").is_string() && r.field("format").get<std::string>() == kModelFormat))
    r.fail_here(std::string("is not a qdmp model (no \"format\": \"") + kModelFormat + "\")");
  const Json& v = r.field("version");
  if (!(v.is_number_integer() && v.get<long long>() >= 1 && v.get<long long>() <= kModelFormatVersion))
    r.fail_here("unknown format version " + v.dump() + " (this qdmp reads versions 1 to " +
                std::to_string(kModelFormatVersion) + ")");
  const int version = static_cast<int>(v.get<long long>());
  const int kind = r.choice("kind", {"position", "orientation", "cartesian", "rhythmic_position", "rhythmic_orientation",
                                     "rhythmic_cartesian"});
  if (kind >= 3 && version < 5) r.fail_field("kind", "is a rhythmic kind, which format version 5 introduced");
  if (kind >= 3) r.integer("n_kernels", 2, kMaxKernels);  // a periodic basis has at least two kernels
  if (kind == 3) {
    r.only(keys({kRhythmicSettingKeys, {"period"}, kRhythmicPositionKeys}));
    const Settings s = read_settings(r, false, false, true);
    return restored(RhythmicPositionDMP(s.n_kernels, s.gains), read_rhythmic_position(r, s, r.positive("period"), false),
                    s, where);
  }
  if (kind == 4) {
    r.only(keys({kRhythmicSettingKeys, {"period"}, kRhythmicOrientationKeys}));
    const Settings s = read_settings(r, false, false, true);
    return restored(RhythmicOrientationDMP(s.n_kernels, s.gains),
                    read_rhythmic_orientation(r, s, r.positive("period"), false), s, where);
  }
  if (kind == 5) {
    r.only(keys({kRhythmicSettingKeys, {"period", "rotation_weight", "position", "orientation"}}));
    const Settings s = read_settings(r, false, true, true);
    const double period = r.positive("period");
    const RhythmicCartesianModel m{read_rhythmic_position(r.object("position"), s, period, true),
                                   read_rhythmic_orientation(r.object("orientation"), s, period, true)};
    return restored(RhythmicCartesianDMP(s.n_kernels, s.gains), m, s, where);
  }
  if (kind == 0) {
    r.only(keys({kSettingKeys, kShapingKeys, kPositionKeys}));
    const Settings s = read_settings(r, false, false);
    return restored(PositionDMP(s.n_kernels, s.gains, s.gate), read_position(r, s, false), s, where, &r);
  }
  if (kind == 1) {
    r.only(keys({kSettingKeys, kShapingKeys, {"formulation"}, kOrientationKeys}));
    const Settings s = read_settings(r, true, false);
    return restored(OrientationDMP(s.n_kernels, s.gains, s.formulation, s.gate), read_orientation(r, s, false), s,
                    where, &r);
  }
  r.only(keys({kSettingKeys, kShapingKeys, {"rotation_weight", "formulation", "position", "orientation"}}));
  const Settings s = read_settings(r, true, version >= 2);
  CartesianModel m{read_position(r.object("position"), s, true), read_orientation(r.object("orientation"), s, true)};
  return restored(CartesianDMP(s.n_kernels, s.gains, s.formulation, s.gate), m, s, where, &r);
}

// ---- Files ----

// The text of a model file: a regular file of at most kMaxModelFileBytes.
inline std::string read_model_file(const std::string& path) {
  return read_regular_file(path, kMaxModelFileBytes, "a model file");
}

inline AnyDMP load_model(const std::string& path) { return dmp_from_json(read_model_file(path), path); }

// The model of a given kind (PositionDMP, OrientationDMP or CartesianDMP).
template <class Dmp>
Dmp load_model_as(const std::string& path) {
  AnyDMP any = load_model(path);
  if (Dmp* d = std::get_if<Dmp>(&any)) return std::move(*d);
  throw InvalidArgument(path, std::string("holds a model of kind ") + kind_name(any) + ", not of the kind asked for, " +
                                  kind_name<Dmp>() + " (load_model reads any kind)");
}

// Writes a trained DMP's model file (safe_file.hpp: only a regular or a new
// file is replaced).
template <class Dmp>
void save_model(const Dmp& dmp, const std::string& path) {
  write_file_safely(path, to_json(dmp));
}

}  // namespace qdmp
