// The sweep of a run's goal, for a demo whose turns are in its path
// (OrientationModel::turns_in_path): the goal turns through a fixed rotation
// and carries Q with it, so that e_Q keeps the demo's own path.
#pragma once

#include <algorithm>
#include <cmath>

#include "qdmp/lie/quaternion.hpp"
#include "qdmp/types.hpp"

namespace qdmp {

// The rotation a run's goal sweeps through from `from` to `goal` given as a
// rotation (either sign): the shortest, 2 log(goal conj(from)) with |.| <=
// pi, or the lift the other way round, (a - 2 pi) n, where that puts the
// run's turn about the path's axis nearer the window's centre
// (quat::turn_window_centre): the demo's whole turns and the goal's
// rotation, never an extra turn, and only a goal well behind reached by
// turning back. align_goal false: the goal's sign as given.
inline Vec3 sweep_toward(const Quat& goal, const Quat& from, const Vec3& path_turn, bool align_goal) {
  if (!align_goal) return quat::error(goal, from);
  const Vec3 shortest = quat::error(quat::same_hemisphere(goal, from), from);
  const double a = shortest.norm(), turn = path_turn.norm();
  if (a == 0.0 || turn == 0.0) return shortest;
  const double centre = quat::turn_window_centre(turn), along = shortest.dot(path_turn) / (a * turn);
  const double miss = std::abs(turn + a * along - centre);
  const double miss_back = std::abs(turn + (a - 2.0 * kPi) * along - centre);
  return miss_back < miss ? Vec3((a - 2.0 * kPi) / a * shortest) : shortest;
}

// A sweep: the goal G(p) = exp(sigma(p) turn / 2) G_start, its progress
// sigma a function of the run's progress p = ln(1/x) / alpha_x (t / tau while
// the phase runs freely; held with it under (26)). Both laws start and end
// at rest, so omega stays continuous:
//  * MinimumJerk (a run's new start or goal): sigma = 10 u^3 - 15 u^4 + 6 u^5,
//    u = p - start, over the run's tau;
//  * Settling (a goal change through the goal filter): the critically damped
//    response 1 - (1 + v) exp(-v), v = gain (p - start), gain = alpha_g tau:
//    (25)'s pace, from rest.
struct GoalSweep {
  enum class Law { MinimumJerk, Settling };
  Vec3 turn = Vec3::Zero();
  Law law = Law::MinimumJerk;
  double start = 0.0;
  double gain = 1.0;

  // sigma'(p) and sigma''(p); zero once the sweep is whole.
  struct Pace {
    double first = 0.0, second = 0.0;
  };
  Pace pace(double p) const {
    Pace out;
    if (law == Law::MinimumJerk) {
      const double u = p - start;
      if (u <= 0.0 || u >= 1.0) return out;
      out.first = 30.0 * u * u * (1.0 - u) * (1.0 - u);
      out.second = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u);
      return out;
    }
    const double v = gain * (p - start);
    if (v <= 0.0 || done(p)) return out;
    const double decay = std::exp(-v);
    out.first = gain * v * decay;
    out.second = gain * gain * (1.0 - v) * decay;
    return out;
  }
  // Where a settling sweep is whole: (1 + v) exp(-v) < 1e-12 of the turn left.
  static constexpr double kSettled = 32.0;
  // Whole: minimum jerk at u = 1; settling at v = kSettled.
  bool done(double p) const { return law == Law::MinimumJerk ? p - start >= 1.0 : gain * (p - start) >= kSettled; }
  // The goal's rate scale (1/s) at p's pace dp/dt, for the substep rule.
  double rate(double p_rate) const { return law == Law::Settling ? gain * p_rate : 0.0; }
};

}  // namespace qdmp
