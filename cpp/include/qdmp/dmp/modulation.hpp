// Online modulation shared by every DMP: phase stopping (26), temporal-scaling
// adaptation (27), the spatial coupling of (28) and the goal filter (25).
#pragma once

#include <string>

#include "qdmp/errors.hpp"
#include "qdmp/dmp/options.hpp"
#include "qdmp/dmp/phase.hpp"

namespace qdmp {

// How the DMP reacts to the distance between robot and DMP.
//  * Phase (26): the phase slows, tau dx/dt = -alpha_x x / (1 + gain d^2).
//  * Tau (27): tau itself grows, tau = tau_nominal (1 + gain d^2), slowing the
//    phase and the transformation system together (Karlsson et al.).
// d is the robot-to-DMP distance: |2 log(Q_robot conj(Q_dmp))| for
// orientation, |y_robot - y_dmp| for position, and for a Cartesian DMP the
// pose distance d^2 = |y_robot - y_dmp|^2 + (rotation_weight |2 log(Q_robot
// conj(Q_dmp))|)^2, rotation_weight in length units per radian (default 1:
// 1 rad counts as 1 m).
enum class Stop { None, Phase, Tau };

// A built-in coupling term of (28).
//  * Spatial: the DMP is pulled toward the robot. Position and the error
//    formulation: y_C = gain (y_robot - y) in the DMP's own coordinates
//    (for the error formulation y = e_Q, so e_C = gain (e_Q,robot - e_Q)).
//    Ude's formulation: the base-frame term gain 2 log(Q_robot conj(Q)) added
//    to eta. The paper prints e_C = gain 2 log(Q_robot conj(Q)) for the error
//    formulation, which pushes e_Q away from the robot's error (see
//    docs/errata.md); qdmp uses the attracting sign.
enum class Coupling { None, Spatial };

// The largest stop gain of (26) and (27), per squared distance (1/m^2 or
// 1/rad^2): at 1 mm or 1 mrad of lag it already slows the phase 2-fold, and
// with distances up to kMaxMagnitude the factor 1 + gain d^2 stays finite.
constexpr double kMaxStopGain = 1e6;

struct Modulation {
  Stop stop = Stop::None;
  double stop_gain = 0.0;          // alpha_px of (26) or alpha_ptau of (27)
  Coupling coupling = Coupling::None;
  double coupling_gain = 0.0;      // alpha_pe of (28)
  double rotation_weight = 1.0;    // Cartesian pose distance: length per radian

  void validate() const {
    require(std::isfinite(rotation_weight) && rotation_weight >= 0.0, "rotation_weight",
            "must be a finite number >= 0");
    if (stop != Stop::None) require_gain(stop_gain, kMaxStopGain, "stop_gain");
    else require_finite(stop_gain, "stop_gain");
    if (coupling != Coupling::None) require_gain(coupling_gain, kMaxGain, "coupling_gain");
    else require_finite(coupling_gain, "coupling_gain");
  }
};

// The time constants of one step, given the squared robot-to-DMP distance.
struct Timing {
  double tau = 1.0;         // tau used by the transformation system this step
  double phase_rate = 0.0;  // r in dx/dt = -r x
};

inline Timing modulated_timing(const Modulation& m, double alpha_x, double tau_nominal, double distance2) {
  Timing out;
  const double factor = 1.0 + m.stop_gain * distance2;
  out.tau = m.stop == Stop::Tau ? tau_nominal * factor : tau_nominal;
  out.phase_rate = phase_rate(alpha_x, out.tau, m.stop == Stop::Phase ? factor : 1.0);
  return out;
}

// d tau / dt under tau adaptation (27), tau = tau_0 (1 + k d^2), from the
// rate of d^2; 0 otherwise.
inline double tau_rate(const Modulation& m, double tau_nominal, double distance2_rate) {
  return m.stop == Stop::Tau ? tau_nominal * m.stop_gain * distance2_rate : 0.0;
}

// The gain alpha_g of the goal filter (25), the same in C++ and Python:
// 0 switches the goal at once, > 0 moves it toward the new goal at that rate.
// Its range is that of every gain (kMaxGain): a time constant under 0.1 ms
// is below any control period, where switching at once is the same motion.
inline void check_filter_gain(double gain) {
  require(std::isfinite(gain) && gain >= 0.0 && gain <= kMaxGain, "filter_gain",
          "must be a finite number in [0, 1e4] (0: switch at once)");
}

}  // namespace qdmp
