// The scene file of a run (qdmp-rt --scene): obstacles, cones and limits
// (shaping.hpp) as JSON, read strictly like the model file:
//   {"obstacles": [{"center": [x, y, z], "radius": r} |
//                  {"center", "radii": [a, b, c], "exponents": [e1, e2, e3], "orientation": [w, x, y, z]},
//                  each with optional "margin", "reach", "gain"],
//    "cones": [{"tool_axis", "world_axis", "max_angle", optional "reach", "gain"}],
//    "limits": {"max_velocity", "max_angular_velocity", "max_acceleration", "max_angular_acceleration":
//               each a number or null (no limit), each optional}}
// Every part is optional; an unknown field is an error.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "qdmp/dmp/shaping.hpp"
#include "qdmp/io/model_json.hpp"

namespace qdmp {

struct Scene {
  std::vector<Obstacle> obstacles;
  std::vector<OrientationCone> cones;
  std::optional<MotionLimits> limits;
};

// A scene from its text; `where` (a path) starts every error message.
inline Scene scene_from_json(const std::string& text, const std::string& where = "scene") {
  using namespace model_json;
  check_json_text(text, where, "a scene file");
  Json doc;
  try {
    doc = Json::parse(text);
  } catch (const Json::exception& e) {
    throw InvalidArgument(where, std::string("is not valid JSON (") + e.what() + ")");
  }
  const Reader r(doc, where);
  r.only({"obstacles", "cones", "limits"});
  Scene scene;
  const auto list = [&](const char* key) -> const Json& {
    const Json& l = r.field(key);
    if (!l.is_array() || l.size() > 64) r.fail_field(key, "must be an array of at most 64 entries");
    return l;
  };
  if (r.has("obstacles")) {
    const Json& obstacles = list("obstacles");
    for (size_t i = 0; i < obstacles.size(); ++i) {
      const Reader o(obstacles[i], where + ".obstacles[" + std::to_string(i) + "]");
      Obstacle out;
      out.center = o.vector("center", 3);
      if (o.has("radius")) {
        o.only({"center", "radius", "margin", "reach", "gain"});
        out.radii = Vec3::Constant(o.positive("radius"));
      } else {
        o.only({"center", "radii", "exponents", "orientation", "margin", "reach", "gain"});
        out.radii = o.vector("radii", 3);
        if (o.has("exponents")) out.exponents = o.vector("exponents", 3);
        if (o.has("orientation")) out.orientation = o.vector("orientation", 4);
      }
      if (o.has("margin")) out.margin = o.nonnegative("margin");
      if (o.has("reach")) out.reach = o.positive("reach");
      if (o.has("gain")) out.gain = o.positive("gain");
      try {
        ObstacleField(out, i);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(where, e.what());
      }
      scene.obstacles.push_back(out);
    }
  }
  if (r.has("cones")) {
    const Json& cones = list("cones");
    for (size_t i = 0; i < cones.size(); ++i) {
      const Reader c(cones[i], where + ".cones[" + std::to_string(i) + "]");
      c.only({"tool_axis", "world_axis", "max_angle", "reach", "gain"});
      OrientationCone out;
      out.tool_axis = c.vector("tool_axis", 3);
      out.world_axis = c.vector("world_axis", 3);
      out.max_angle = c.positive("max_angle");
      if (c.has("reach")) out.reach = c.positive("reach");
      if (c.has("gain")) out.gain = c.positive("gain");
      try {
        ConeField(out, i);
      } catch (const InvalidArgument& e) {
        throw InvalidArgument(where, e.what());
      }
      scene.cones.push_back(out);
    }
  }
  if (r.has("limits")) {
    const Reader l = r.object("limits");
    l.only({"max_velocity", "max_angular_velocity", "max_acceleration", "max_angular_acceleration"});
    const auto limit = [&](const char* key) {
      return !l.has(key) || l.field(key).is_null() ? std::numeric_limits<double>::infinity() : l.positive(key);
    };
    scene.limits = MotionLimits{limit("max_velocity"), limit("max_angular_velocity"), limit("max_acceleration"),
                                limit("max_angular_acceleration")};
  }
  return scene;
}

inline Scene load_scene(const std::string& path) {
  return scene_from_json(read_regular_file(path, kMaxModelFileBytes, "a scene file"), path);
}

}  // namespace qdmp
