// Demonstrations: checking their samples and estimating the derivatives a fit
// needs when the user gives only positions or quaternions.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "qdmp/errors.hpp"
#include "qdmp/lie/quaternion.hpp"

namespace qdmp {

// Fewest samples a demonstration may have: three, so that a second
// derivative can be estimated at all.
constexpr int kMinDemoSamples = 3;

// The shortest sampling interval a demonstration may have, as a fraction of
// its median interval. A sample stamped far closer to its neighbour than the
// others are to theirs is a timing fault (a receive time, a clock jump, a
// duplicated message), not motion: the finite differences across it are
// hundreds of times the demo's speed, and the fit would learn them silently.
// Real recorders jitter by tens of percent, well inside this.
constexpr double kMinIntervalFraction = 0.01;

// The range of a demonstration's duration, in seconds: from a tenth of a
// millisecond (a few samples of a fast recorder) to 10^7 s (116 days). Times
// outside it are in another unit, or not times: derivatives over 1e-300 s
// overflow, and a fit over 1e300 s underflows, so either would end in a
// message about q or y instead of t.
constexpr double kMinDemoSpan = 1e-4;
constexpr double kMaxDemoSpan = 1e7;

// The range of a demonstration's median sampling interval, in seconds: robots
// and trackers record at 2 Hz to 100 kHz. Outside it the times are almost
// surely in another unit (a 1 kHz recording stamped in ms is 1 "s" apart) or
// sample indices, and a fit in the wrong unit learns a motion a thousand times
// too slow or too fast.
constexpr double kMinSampleInterval = 1e-5;
constexpr double kMaxSampleInterval = 0.5;

// The message for a median interval outside kMinSampleInterval..kMaxSampleInterval:
// the unit the times are likely in, by the factor that brings the interval into range.
inline std::string implausible_interval(double median) {
  std::string text = "samples are " + number_text(median) + " s apart (the median interval: " +
                     number_text(1.0 / median) + " Hz), outside what robots record at (2 Hz..100 kHz, " +
                     "intervals 1e-05..0.5 s): times are seconds";
  const char* units[] = {"milliseconds (ms)", "microseconds (us)", "nanoseconds (ns)"};
  double factor = 1e-3;
  for (const char* unit : units) {
    const double h = median * factor;
    if (h >= kMinSampleInterval && h <= kMaxSampleInterval) {
      text += "; these look like " + std::string(unit) + ": give the unit (Python time_unit=, the CLI's --time-unit) "
              "or divide them by " + number_text(1.0 / factor);
      break;
    }
    factor *= 1e-3;
  }
  if (median > kMaxSampleInterval && median == std::floor(median)) text += " (sample indices need the sampling rate)";
  if (median < kMinSampleInterval) text += "; if they are already seconds, the recording is not a robot's (or the unit given is too large)";
  return text;
}

// Throws unless t is finite, strictly increasing, has at least
// kMinDemoSamples entries, spans kMinDemoSpan..kMaxDemoSpan seconds, has a
// median interval within kMinSampleInterval..kMaxSampleInterval and no
// interval shorter than kMinIntervalFraction of the median one.
inline void check_time(const Eigen::VectorXd& t, const char* argument = "t") {
  if (!(t.size() >= kMinDemoSamples)) fail(argument, "needs at least " + std::to_string(kMinDemoSamples) + " samples, got " + std::to_string(t.size()));
  require_all_finite(t, argument);
  for (Eigen::Index k = 1; k < t.size(); ++k)
    if (!(t[k] > t[k - 1])) fail(argument, "must be strictly increasing, but t[" + std::to_string(k) + "] = " + number_text(t[k]) + " <= t[" + std::to_string(k - 1) + "] = " + number_text(t[k - 1]));
  std::vector<double> intervals(static_cast<std::size_t>(t.size() - 1));
  for (Eigen::Index k = 1; k < t.size(); ++k) intervals[static_cast<std::size_t>(k - 1)] = t[k] - t[k - 1];
  auto middle = intervals.begin() + static_cast<std::ptrdiff_t>(intervals.size() / 2);
  std::nth_element(intervals.begin(), middle, intervals.end());
  const double median = *middle;
  if (!(median >= kMinSampleInterval && median <= kMaxSampleInterval)) fail(argument, implausible_interval(median));
  // (After the interval, which names the likely unit: only a few fast samples remain to refuse here.)
  const double span = t[t.size() - 1] - t[0];
  if (!(span >= kMinDemoSpan && span <= kMaxDemoSpan))
    fail(argument, "spans " + number_text(span) + " s, outside 0.0001..1e+07 s: times are seconds (convert ms, us or ns "
                   "stamps; sample indices need the sampling rate)");
  for (Eigen::Index k = 1; k < t.size(); ++k) {
    const double h = t[k] - t[k - 1];
    if (h < kMinIntervalFraction * median)
      fail(argument, "sample " + std::to_string(k) + " (t = " + number_text(t[k]) + ") is only " + number_text(h) +
                         " after sample " + std::to_string(k - 1) + ", under 1/100 of the median interval " +
                         number_text(median) + ": its timing is implausible (a receive time or a clock jump?); "
                         "fix or drop that sample (in a ROS bag, the header stamps are the sample times)");
  }
}

// Throws unless `values` has one row per sample of t and `cols` columns.
template <class Matrix>
void check_samples(const Matrix& values, Eigen::Index rows, Eigen::Index cols, const char* argument) {
  if (!(values.rows() == rows && values.cols() == cols)) fail(argument, "must have shape (" + std::to_string(rows) + ", " + std::to_string(cols) + "), got (" + std::to_string(values.rows()) + ", " + std::to_string(values.cols()) + ")");
  require_all_bounded(values, argument);
}

// Derivative of sampled rows along t: second-order central differences on the
// non-uniform grid inside, one-sided first-order at the two ends (as
// numpy.gradient with edge_order=1). Applied to the forward differences
// d_k = (y_{k+1} - y_k) / h_k it is the weighted mean
// (h_{k-1} d_k + h_k d_{k-1}) / (h_{k-1} + h_k).
template <class Rows>
Rows gradient(const Eigen::VectorXd& t, const Rows& y) {
  const Eigen::Index n = t.size();
  Rows out(y.rows(), y.cols());
  out.row(0) = (y.row(1) - y.row(0)) / (t[1] - t[0]);
  out.row(n - 1) = (y.row(n - 1) - y.row(n - 2)) / (t[n - 1] - t[n - 2]);
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    const double hp = t[k + 1] - t[k], hm = t[k] - t[k - 1];
    out.row(k) = (hm * (y.row(k + 1) - y.row(k)) / hp + hp * (y.row(k) - y.row(k - 1)) / hm) / (hm + hp);
  }
  return out;
}

// Base-frame angular velocity of sampled unit quaternions (sign-continuous).
// Between samples k and k+1 the rotation 2 log(q_{k+1} conj(q_k)) / h_k is
// exact for a constant omega; these interval rates are combined at each sample
// with the same weights as `gradient`, so the estimate is second-order inside.
inline Vec3Stack angular_velocity(const Eigen::VectorXd& t, const QuatStack& q) {
  const Eigen::Index n = t.size();
  Vec3Stack interval(n - 1, 3);
  for (Eigen::Index k = 0; k + 1 < n; ++k)
    interval.row(k) = (quat::error(q.row(k + 1).transpose(), q.row(k).transpose()) / (t[k + 1] - t[k])).transpose();
  Vec3Stack omega(n, 3);
  omega.row(0) = interval.row(0);
  omega.row(n - 1) = interval.row(n - 2);
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    const double hp = t[k + 1] - t[k], hm = t[k] - t[k - 1];
    omega.row(k) = (hm * interval.row(k) + hp * interval.row(k - 1)) / (hm + hp);
  }
  return omega;
}

// The rotation of sampled unit quaternions (sign-continuous) summed along
// their path, base frame: sum of 2 log(q_{k+1} conj(q_k)). For a screw it is
// n 2 pi about the axis after n turns, also where the axis wobbles and e_Q,
// read from the start and goal alone, keeps fewer turns.
inline Vec3 path_turn(const QuatStack& q) {
  Vec3 sum = Vec3::Zero();
  for (Eigen::Index k = 0; k + 1 < q.rows(); ++k) sum += quat::error(q.row(k + 1).transpose(), q.row(k).transpose());
  return sum;
}

// Normalised, sign-continuous copy of demo quaternions; throws on a row that
// is not finite or whose norm is farther than kUnitNormTolerance from 1.
inline QuatStack checked_quaternions(const QuatStack& q, Eigen::Index rows, const char* argument) {
  check_samples(q, rows, 4, argument);
  QuatStack out(q.rows(), 4);
  for (Eigen::Index k = 0; k < q.rows(); ++k) {
    const double n = q.row(k).norm();
    if (!(std::abs(n - 1.0) <= kUnitNormTolerance)) fail(argument, "row " + std::to_string(k) + " is not a unit quaternion [w, x, y, z] (norm " + std::to_string(n) + ")");
    out.row(k) = q.row(k) / n;
  }
  quat::make_continuous(out);
  return out;
}

}  // namespace qdmp
