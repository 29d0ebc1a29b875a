// Shaping a run online: obstacles for the position (convex superquadrics,
// after Ginesi et al.'s volumetric DMP obstacle avoidance), cones for a tool
// axis, and limits on the output's velocity and acceleration. Obstacles and
// cones are repulsive potentials whose forces enter tau dz/dt as coupling
// terms of (28); the limits lengthen tau (modulation.hpp, as (27) does).
//
// The guarantee of a barrier: the work it does against a motion grows
// without bound toward its boundary (the inflated surface of an obstacle, a
// cone's side), while the DMP's own terms do finite work over a run, so the
// motion cannot reach it;
// the step takes substeps from the barrier's stiffness so that its
// integration keeps this. A barrier acts only within `reach` of its boundary
// and, so that the goal stays the DMP's equilibrium, never at the goal: its
// reach is cut to half the goal's clearance (the goal is then reached as
// without it).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "qdmp/errors.hpp"
#include "qdmp/lie/quaternion.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// A convex superquadric {p : sum_i |p_i / a_i|^e_i <= 1}, p = R^T (y - center)
// in the obstacle's axes (R of `orientation`, [w, x, y, z]); a sphere has
// equal radii and exponents 2. The motion never enters the obstacle
// inflated by `margin`: the superquadric with radii a_i + margin (for a
// sphere, every point within margin of it). The repulsion acts within
// `reach` of the inflated surface along the obstacle's axes.
struct Obstacle {
  Vec3 center = Vec3::Zero();
  Vec3 radii = Vec3::Constant(0.05);      // m, > 0
  Vec3 exponents = Vec3::Constant(2.0);   // >= 2 (2: an ellipsoid; larger: boxier); at most kMaxObstacleExponent
  Quat orientation = quat::identity();
  static constexpr double kDefaultMargin = 0.01, kDefaultReach = 0.1, kDefaultGain = 1.0;
  double margin = kDefaultMargin;  // m, >= 0
  double reach = kDefaultReach;    // m, > 0
  double gain = kDefaultGain;      // eta of the potential, > 0 (below)

  // A sphere of `radius` (m) around `center`, the other fields as given or defaulted.
  static Obstacle sphere(const Vec3& center, double radius, double margin = kDefaultMargin,
                         double reach = kDefaultReach, double gain = kDefaultGain) {
    Obstacle o;
    o.center = center;
    o.radii = Vec3::Constant(radius);
    o.margin = margin;
    o.reach = reach;
    o.gain = gain;
    return o;
  }
};

// A superquadric's exponents stay below this: |p / a|^e of a point a few
// radii away must stay a double.
constexpr double kMaxObstacleExponent = 20.0;
// A barrier's gain (relative to the DMP's spring, below): at most this (more
// only makes the barrier stiffer, never safer).
constexpr double kMaxBarrierGain = 1e3;
// The `index` of an obstacle or a cone checked alone (not one of a list):
// its messages name its fields alone ("radii: ...", not "obstacles[0].radii: ...").
constexpr size_t kAlone = size_t(-1);

// The name of a field of the shaping object at `index` of the list `list`
// ("obstacles"), or the field alone for kAlone.
inline std::string shaping_field(const char* list, size_t index, const char* part) {
  return index == kAlone ? std::string(part) : std::string(list) + "[" + std::to_string(index) + "]." + part;
}

// Keeps the tool axis R(Q) tool_axis within max_angle of world_axis (both
// unit after normalisation; world_axis in the base frame). The repulsion acts
// within `reach` (rad) of the cone's side.
struct OrientationCone {
  Vec3 tool_axis = Vec3::UnitZ();
  Vec3 world_axis = Vec3::UnitZ();
  double max_angle = 0.5;  // rad, in (0, pi)
  double reach = 0.15;     // rad, in (0, max_angle)
  double gain = 1.0;       // > 0
};

// Limits on the DMP's output (infinity: none). The run slows, never changes
// its path. Velocities: tau is lengthened to the smallest value at which the
// velocity |dy/dt| and the angular velocity |omega| are within their limits
// (riding a velocity limit adds no acceleration along the path: the speed is
// held, only the path's curvature turns it, by at most the planned
// acceleration). Accelerations: the run as planned (from reset(),
// set_limits() or set_goal(), with the inputs it has then: none) is slowed
// uniformly, by the factor that brings its largest linear and angular
// accelerations to the limits (accelerations scale with (tau / tau')^2, and
// a constant tau adds none of its own). Online inputs change the run after
// it was planned (coupling terms, obstacles, cones): the acceleration limits
// hold for the planned run, the velocity limits for any.
struct MotionLimits {
  double max_velocity = std::numeric_limits<double>::infinity();              // m/s
  double max_angular_velocity = std::numeric_limits<double>::infinity();      // rad/s
  double max_acceleration = std::numeric_limits<double>::infinity();          // m/s^2
  double max_angular_acceleration = std::numeric_limits<double>::infinity();  // rad/s^2

  bool any() const { return velocities() || accelerations(); }
  bool velocities() const { return std::isfinite(max_velocity) || std::isfinite(max_angular_velocity); }
  bool accelerations() const { return std::isfinite(max_acceleration) || std::isfinite(max_angular_acceleration); }
  void validate() const {
    for (const auto& [value, name] : {std::pair{max_velocity, "max_velocity"},
                                      std::pair{max_angular_velocity, "max_angular_velocity"},
                                      std::pair{max_acceleration, "max_acceleration"},
                                      std::pair{max_angular_acceleration, "max_angular_acceleration"}})
      if (!(value > 0.0) || std::isnan(value))
        fail(name, "must be a number > 0 (infinity: no limit), got " + number_text(value));
  }
};

// The planned run of an acceleration limit: this many taus (a DMP has
// settled by then: x = exp(-3 alpha_x)), at kAccelerationPlanSteps steps a tau.
constexpr double kAccelerationPlanTaus = 3.0;
constexpr int kAccelerationPlanSteps = 1000;

// The tau at which a velocity of `speed` at tau is `limit` (a velocity
// scales with 1 / tau).
inline double tau_for_velocity(double speed, double tau, double limit) { return speed * tau / limit; }

// The substeps of a step near a barrier: its rate times the substep at
// most this (RK4 is stable to 2.8 and accurate to (rate h)^6 / 144 a
// substep at 1; a substep covers at most the distance the motion closes in
// on the surface at its start).
constexpr double kBarrierStepRatio = 1.0;

// A barrier's push at distance d from its boundary (`reach` at the edge of
// its action): scale (1 / d - 1 / reach), continuous and 0 at the reach,
// without bound toward the boundary, where the work it does against a
// motion, its integral over d, grows without bound too (as log(1 / d)): no
// finite work of the DMP's own terms carries the motion there. And the
// push's slope, scale / d^2, for the substep rule. Below kBarrierFloor of
// the reach d counts as that: the push is then the largest there is, still outward.
constexpr double kBarrierFloor = 1e-9;
struct BarrierPush {
  double push = 0.0, slope = 0.0;
};
inline BarrierPush barrier(double d, double reach, double scale) {
  const double inv = 1.0 / std::max(d, kBarrierFloor * reach);
  return BarrierPush{scale * (inv - 1.0 / reach), scale * inv * inv};
}

// An obstacle prepared for the step: its axes, inverse inflated radii, and
// a sphere that holds all of its reach (beyond it the step looks no further).
//
// The barrier acts on the distance d to the inflated surface along the ray
// from the centre: for a point p in the obstacle's axes at level
// L = sum_i |p_i / a_i|^e_i (1 on the surface), d = |p| (1 - L^(-1/e_max)),
// the exact distance for a sphere, for any superquadric 0 on the surface and
// growing like |p| away from it. Its push is along the surface's normal
// (the gradient of L), with barrier(d) of scale gain spring reach^2: at half
// the reach it pushes like the DMP's spring stretched by gain reach. (Where
// the goal cuts the reach, the push ends at the cut; its scale stays.)
class ObstacleField {
 public:
  ObstacleField() = default;
  // `index`: the obstacle's place in the list (kAlone: none), for messages
  // (which are built only on failure: preparing obstacles allocates nothing).
  ObstacleField(const Obstacle& o, size_t index) : source_(o) {
    auto field = [index](const char* part) { return shaping_field("obstacles", index, part); };
    if (!(o.center.allFinite() && o.center.cwiseAbs().maxCoeff() <= kMaxMagnitude))
      fail(field("center").c_str(), "must be finite, within +-1e9");
    for (int i = 0; i < 3; ++i) {
      if (!(std::isfinite(o.radii[i]) && o.radii[i] > 0.0 && o.radii[i] <= kMaxMagnitude))
        fail(field("radii").c_str(), "must be finite numbers > 0, got " + number_text(o.radii[i]));
      if (!(o.exponents[i] >= 2.0 && o.exponents[i] <= kMaxObstacleExponent))
        fail(field("exponents").c_str(), "must be numbers in [2, 20] (2: an ellipsoid), got " +
                                             number_text(o.exponents[i]));
    }
    const double norm = o.orientation.norm();
    if (!(o.orientation.allFinite() && std::abs(norm - 1.0) <= kUnitNormTolerance))
      fail(field("orientation").c_str(), "is not a unit quaternion [w, x, y, z] (norm " + number_text(norm) + ")");
    if (!(std::isfinite(o.margin) && o.margin >= 0.0 && o.margin <= kMaxMagnitude))
      fail(field("margin").c_str(), "must be a finite number >= 0 (m), got " + number_text(o.margin));
    if (!(std::isfinite(o.reach) && o.reach > 0.0 && o.reach <= kMaxMagnitude))
      fail(field("reach").c_str(), "must be a finite number > 0 (m), got " + number_text(o.reach));
    if (!(std::isfinite(o.gain) && o.gain > 0.0 && o.gain <= kMaxBarrierGain))
      fail(field("gain").c_str(), "must be a finite number in (0, 1000], got " + number_text(o.gain));
    source_.orientation = o.orientation / norm;
    rotation_ = quat::to_rotation_matrix(source_.orientation);
    ellipsoid_ = (o.exponents.array() == 2.0).all();
    sphere_ = ellipsoid_ && o.radii.x() == o.radii.y() && o.radii.y() == o.radii.z();
    radius_ = o.radii.x() + o.margin;
    diagonal_ = rotation_ * Vec3::Constant(1.0 / std::sqrt(3.0));
    scale_ = o.gain * o.reach * o.reach;
    largest_exponent_ = o.exponents.maxCoeff();
    for (int i = 0; i < 3; ++i) inverse_radii_[i] = 1.0 / (o.radii[i] + o.margin);
    reach_ = o.reach;
    // Beyond r the largest coordinate is at least r / sqrt 3, so L >= (r /
    // (sqrt 3 a_max))^e_min and d >= r (1 - (sqrt 3 a_max / r)^(e_min / e_max)):
    // the first r (doubling) where that passes the reach.
    const double corner = std::sqrt(3.0) * (o.radii.maxCoeff() + o.margin);
    const double ratio = o.exponents.minCoeff() / largest_exponent_;
    double r = corner + o.reach;
    while (r * (1.0 - std::pow(corner / r, ratio)) < o.reach) r *= 2.0;
    bound2_ = r * r;
  }

  const Obstacle& source() const { return source_; }

  // The level of a point: L - 1 (0 on the inflated surface, < 0 inside), and
  // its gradient in the base frame.
  double level(const Vec3& y, Vec3* gradient = nullptr) const { return level_of(local(y), gradient) - 1.0; }

  // The distance d along the ray from the centre to the inflated surface
  // (above; < 0 inside) and the surface's outward normal there.
  double distance(const Vec3& y, Vec3* normal = nullptr) const {
    const Vec3 p = local(y);
    Vec3 gradient;
    const double l = level_of(p, normal ? &gradient : nullptr);
    if (normal) *normal = gradient.normalized();
    const double shrink = ellipsoid_ ? 1.0 / std::sqrt(l) : std::pow(l, -1.0 / largest_exponent_);
    return p.norm() * (1.0 - shrink);
  }

  // Adds the barrier's force at y moving with velocity v (z = tau dy/dt)
  // to `force` (in tau dz/dt, where the DMP's spring is `spring` = alpha_z
  // beta_z), nothing beyond the reach, and returns the rate (times tau) the
  // substep rule must follow near it: the barrier's own, sqrt of its slope,
  // and the rate at which the motion closes in on the surface, v_n / d,
  // so that a fast approach takes short substeps before it meets the stiff
  // part. The push is along the normal and, while the motion approaches the
  // surface, across it too, along v's part tangent to the surface (and a
  // little along the obstacle's fixed diagonal), up to half as strong for a
  // head-on approach: a motion heading straight at the obstacle slides
  // around it instead of stopping in front of it for ever, and one that
  // moves along the surface is not pushed along it.
  // Inlined into the set's loop: a call per obstacle and stage saved and restored most registers.
  EIGEN_ALWAYS_INLINE double add_force(const Vec3& y, const Vec3& v, double spring, Vec3& force) const {
    const Vec3 offset = y - source_.center;
    const double r2 = offset.squaredNorm();
    if (r2 >= bound2_) return 0.0;
    Vec3 n;
    double d;
    if (sphere_) {  // the exact distance, the normal along the ray
      if (!(r2 > 0.0)) return 0.0;  // at the centre: inside, refused where it could enter
      const double r = std::sqrt(r2);
      d = r - radius_;
      n = offset * (1.0 / r);
    } else {
      d = distance(y, &n);
      if (!n.allFinite()) return 0.0;
    }
    const double approach = std::max(0.0, -n.dot(v));
    const double closing = approach / std::max(d, kBarrierFloor * active_reach_);
    if (!(d < active_reach_)) return closing;
    const BarrierPush b = barrier(d, active_reach_, scale_ * spring);
    Vec3 direction = n;
    if (approach > 0.0) {
      const double speed2 = v.squaredNorm();
      const Vec3 tangent = v + approach * n + (0.1 * std::sqrt(speed2)) * (diagonal_ - n.dot(diagonal_) * n);
      direction += (0.5 * approach / speed2) * tangent;
    }
    if (!sphere_) {
      const Vec3 radial = offset / std::sqrt(r2);
      direction += radial - n.dot(radial) * n;
    }
    force += b.push * direction;
    return std::max(closing, std::sqrt(1.5 * b.slope));
  }

  // The reach: at most the obstacle's, at most half the goal's distance.
  void aim(const Vec3& goal) { active_reach_ = std::min(reach_, 0.5 * distance(goal)); }

  // For BarrierSet: what a set holds, where a point must not be.
  using Source = Obstacle;
  using Point = Vec3;
  static constexpr const char* kCurrent = "position";
  static constexpr const char* kStart = "y0";
  void require_clear(const Vec3& point, size_t index, const char* what) const {
    if (level(point) > 0.0) return;
    const bool goal = std::string(what) == "goal";
    fail(("obstacles[" + std::to_string(index) + "]").c_str(),
         std::string("holds the ") + what + (goal ? "" : " of the run") +
             " within its inflated volume (radii + margin): a motion cannot " +
             (goal ? "reach a goal inside it" : "start inside it") + "; move it or lower its margin");
  }

 private:
  Vec3 local(const Vec3& y) const { return rotation_.transpose() * (y - source_.center); }
  // L at p in the obstacle's axes, and its gradient in the base frame.
  double level_of(const Vec3& p, Vec3* gradient) const {
    Vec3 g;
    double sum = 0.0;
    if (ellipsoid_) {
      const Vec3 u = p.cwiseProduct(inverse_radii_);
      sum = u.squaredNorm();
      g = 2.0 * u.cwiseProduct(inverse_radii_);
    } else {
      for (int i = 0; i < 3; ++i) {
        const double u = std::abs(p[i]) * inverse_radii_[i], e = source_.exponents[i];
        const double power = std::pow(u, e - 1.0);
        sum += power * u;
        g[i] = std::copysign(e * power * inverse_radii_[i], p[i]);
      }
    }
    if (gradient) *gradient = rotation_ * g;
    return sum;
  }

  Obstacle source_;
  Mat3 rotation_ = Mat3::Identity();
  Vec3 inverse_radii_ = Vec3::Ones();
  bool ellipsoid_ = true, sphere_ = true;
  double radius_ = 0.06;  // a sphere's inflated radius
  Vec3 diagonal_ = Vec3::Constant(1.0 / std::sqrt(3.0));  // the obstacle's fixed diagonal in the base frame
  double scale_ = 0.01;  // gain reach^2: the push's scale per unit of the DMP's spring
  double largest_exponent_ = 2.0, reach_ = 0.1, active_reach_ = 0.1, bound2_ = 0.0;
};

// A cone prepared for the step.
class ConeField {
 public:
  ConeField() = default;
  ConeField(const OrientationCone& c, size_t index) : source_(c) {
    auto field = [index](const char* part) { return shaping_field("cones", index, part); };
    for (const auto& [axis, part] : {std::pair{&c.tool_axis, "tool_axis"}, std::pair{&c.world_axis, "world_axis"}})
      if (!(axis->allFinite() && axis->norm() > 1e-9 && axis->cwiseAbs().maxCoeff() <= kMaxMagnitude))
        fail(field(part).c_str(), "must be a finite, nonzero vector");
    if (!(c.max_angle > 0.0 && c.max_angle < kPi))
      fail(field("max_angle").c_str(), "must be an angle in (0, pi) rad, got " + number_text(c.max_angle));
    if (!(c.reach > 0.0 && c.reach < c.max_angle))
      fail(field("reach").c_str(), "must be an angle in (0, max_angle) rad, got " + number_text(c.reach));
    if (!(std::isfinite(c.gain) && c.gain > 0.0 && c.gain <= kMaxBarrierGain))
      fail(field("gain").c_str(), "must be a finite number in (0, 1000], got " + number_text(c.gain));
    source_.tool_axis = c.tool_axis.normalized();
    source_.world_axis = c.world_axis.normalized();
    reach_ = c.reach;
  }

  const OrientationCone& source() const { return source_; }

  // The angle of the tool axis from the world axis at orientation q.
  double angle(const Quat& q, Vec3* axis = nullptr) const {
    const Vec3 a = quat::to_rotation_matrix(q) * source_.tool_axis;
    if (axis) *axis = a;
    return std::atan2(a.cross(source_.world_axis).norm(), a.dot(source_.world_axis));
  }

  // Adds the barrier's torque at q (base frame, in tau^2 domega/dt, where
  // the DMP's spring is `spring` = alpha_z beta_z) to `torque` and returns
  // its stiffness (per tau^2): about the axis that turns the tool axis
  // toward the world axis, barrier(margin to the side) of scale gain
  // spring reach^2 (at half the reach from the side it pushes like the
  // spring stretched by gain reach), 0 beyond the reach.
  double add_torque(const Quat& q, double spring, Vec3& torque) const {
    Vec3 a;
    const double psi = angle(q, &a);
    const double margin = source_.max_angle - psi;
    if (!(margin < reach_)) return 0.0;
    const Vec3 axis = a.cross(source_.world_axis);
    const double s = axis.norm();
    if (!(s > 0.0)) return 0.0;
    const BarrierPush b = barrier(margin, reach_, source_.gain * spring * source_.reach * source_.reach);
    torque += b.push * axis / s;
    return 2.0 * b.slope;
  }

  // The reach: at most the cone's, at most half the goal's margin to the side.
  void aim(const Quat& goal) { reach_ = std::min(source_.reach, 0.5 * (source_.max_angle - angle(goal))); }

  // For BarrierSet: what a set holds, where a point must not be.
  using Source = OrientationCone;
  using Point = Quat;
  static constexpr const char* kCurrent = "orientation";
  static constexpr const char* kStart = "q0";
  void require_clear(const Quat& q, size_t index, const char* what) const {
    const double psi = angle(q);
    if (psi < source_.max_angle) return;
    fail(("cones[" + std::to_string(index) + "]").c_str(),
         std::string("does not hold the ") + what + ": its tool axis is " + number_text(psi) +
             " rad from world_axis, max_angle is " + number_text(source_.max_angle));
  }

 private:
  OrientationCone source_;
  double reach_ = 0.15;
};

// The barriers of one kind a system keeps (obstacles for a position, cones
// for an orientation): replaced all or none (no more of them than before:
// without allocating), each checked against the points that must stay clear
// of it (the goal, where the DMP is), their reaches cut for the goal.
template <class Field>
class BarrierSet {
 public:
  using Source = typename Field::Source;
  using Point = typename Field::Point;

  bool empty() const { return fields_.empty(); }
  size_t size() const { return fields_.size(); }
  const std::vector<Field>& fields() const { return fields_; }

  // `current`: where the DMP is now, `goal` where it goes; `spring` = alpha_z beta_z.
  void set(const std::vector<Source>& sources, const Point& current, const Point& goal, double spring) {
    staging_.resize(sources.size());
    for (size_t i = 0; i < sources.size(); ++i) staging_[i] = Field(sources[i], i);
    check(staging_, goal, "goal");
    check(staging_, current, Field::kCurrent);
    fields_.swap(staging_);
    staging_.reserve(fields_.size());  // the next list of as many: no allocation
    spring_ = spring;
    aim(goal);
  }

  // A new goal or start must lie clear of every barrier; aim() cuts the reaches for the goal.
  void check_goal(const Point& goal) const { check(fields_, goal, "goal"); }
  void check_start(const Point& start) const { check(fields_, start, Field::kStart); }
  void aim(const Point& goal) {
    for (Field& f : fields_) f.aim(goal);
  }

 protected:
  static void check(const std::vector<Field>& fields, const Point& point, const char* what) {
    for (size_t i = 0; i < fields.size(); ++i) fields[i].require_clear(point, i, what);
  }
  std::vector<Field> fields_, staging_;  // staging_: the next list, checked before it replaces fields_
  double spring_ = 1.0;
};

// Obstacles kept by a position system.
class ObstacleSet : public BarrierSet<ObstacleField> {
 public:
  // The obstacles' force at y moving with v, added to `force`; returns the
  // fastest rate (times tau) of ObstacleField::add_force.
  double add_force(const Vec3& y, const Vec3& v, Vec3& force) const {
    double rate = 0.0;
    for (const ObstacleField& f : fields_) rate = std::max(rate, f.add_force(y, v, spring_, force));
    return rate;
  }
};

// Cones kept by an orientation system.
class ConeSet : public BarrierSet<ConeField> {
 public:
  // The cones' torque at q, added to `torque`; returns the largest stiffness.
  double add_torque(const Quat& q, Vec3& torque) const {
    double stiffness = 0.0;
    for (const ConeField& f : fields_) stiffness = std::max(stiffness, f.add_torque(q, spring_, torque));
    return stiffness;
  }
};

}  // namespace qdmp
