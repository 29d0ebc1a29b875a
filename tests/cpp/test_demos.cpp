// Fits from several demonstrations: one forcing term from demos with
// different starts, goals and durations, each in its normalised space.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "qdmp/dmp/cartesian_dmp.hpp"
#include "qdmp/dmp/orientation_dmp.hpp"
#include "qdmp/dmp/position_dmp.hpp"

namespace qdmp {
namespace {

using test::axis_angle;

// The shape every demo shares: per component, a minimum-jerk approach with a
// bump, from 1 to 0 of the displacement, at phase u in [0, 1].
Vec3 shape(double u) {
  const double approach = 1.0 - u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
  const double bump = std::sin(kPi * u) * std::sin(kPi * u);
  return Vec3(approach + 0.4 * bump, approach - 0.3 * bump * u, approach + 0.2 * std::sin(2 * kPi * u) * bump);
}

// A demo of the shape with displacement e0 (e_Q at the start, or y0 - goal)
// over `duration`, 400 samples a second, with white noise of `noise` on every
// sample (rotation noise for quaternions).
struct Motion {
  Eigen::VectorXd t;
  QuatStack q;
  RowMatrix y;
};

Motion motion(const Quat& goal, const Vec3& e0, const Vec3& y_goal, double duration, double noise, std::mt19937& rng) {
  const int n = static_cast<int>(duration * 400) + 1;
  Motion m;
  m.t = Eigen::VectorXd::LinSpaced(n, 0.0, duration);
  m.q.resize(n, 4);
  m.y.resize(n, 3);
  for (int k = 0; k < n; ++k) {
    const Vec3 s = shape(m.t[k] / duration);
    const Vec3 e = e0.cwiseProduct(s);
    const Quat q = quat::from_error(goal, e);
    m.q.row(k) = quat::mul(quat::exp(0.5 * test::random_vector(rng, noise)), q).transpose();
    m.y.row(k) = (y_goal + e + test::random_vector(rng, noise)).transpose();
  }
  return m;
}

// The largest and the root-mean-square deviation of a rollout (at a step that
// divides the demo's) from a motion, as angles or distances.
struct Deviation {
  double largest = 0.0, rms = 0.0;
};

template <class Distance>
Deviation deviation(const Eigen::VectorXd& t_run, const Eigen::VectorXd& t_truth, Distance&& distance) {
  Deviation d;
  const double dt = t_run[1] - t_run[0];
  for (Eigen::Index k = 0; k < t_truth.size(); ++k) {
    const Eigen::Index i = std::min<Eigen::Index>(t_run.size() - 1, std::lround(t_truth[k] / dt));
    const double e = distance(i, k);
    d.largest = std::max(d.largest, e);
    d.rms += e * e;
  }
  d.rms = std::sqrt(d.rms / t_truth.size());
  return d;
}

Deviation orientation_deviation(const OrientationTrajectory& tr, const Motion& truth) {
  return deviation(tr.t, truth.t, [&](Eigen::Index i, Eigen::Index k) {
    const Quat a = tr.q.row(i).transpose(), b = truth.q.row(k).transpose();
    return quat::error(quat::same_hemisphere(a, b), b).norm();
  });
}

Deviation position_deviation(const PositionTrajectory& tr, const Motion& truth) {
  return deviation(tr.t, truth.t, [&](Eigen::Index i, Eigen::Index k) { return (tr.y.row(i) - truth.y.row(k)).norm(); });
}

// Rollouts at 0.5 ms, a step that divides the demos' 2.5 ms.
constexpr double kDt = 5e-4;

// Five noisy demos of one motion: starts and goals a little apart, 0.8 to
// 1.2 s (or the durations given).
struct Demos {
  Motion truth;
  std::vector<Motion> noisy;
};

const std::vector<double> kCloseDurations = {0.8, 0.9, 1.0, 1.1, 1.2}, kFarDurations = {0.5, 1.0, 1.5, 2.0, 3.0};

Demos noisy_demos(double noise, const std::vector<double>& durations = kCloseDurations, unsigned seed = 5) {
  std::mt19937 rng(seed);
  Demos d;
  const Quat goal = axis_angle(0.5, Vec3(1, -1, 2));
  const Vec3 e0(1.2, -0.8, 0.6), y_goal(0.4, 0.1, 0.3);
  d.truth = motion(goal, e0, y_goal, 1.0, 0.0, rng);
  for (double duration : durations) {
    const Quat g = quat::mul(quat::exp(0.5 * test::random_vector(rng, 0.03)), goal);
    const Vec3 e = e0 + test::random_vector(rng, 0.05);
    d.noisy.push_back(motion(g, e, y_goal + test::random_vector(rng, 0.02), duration, noise, rng));
  }
  return d;
}

class SeveralDemos : public ::testing::TestWithParam<Formulation> {};

// The rms deviation from the truth of a model fitted on all the demos, and
// of each fitted on one alone (sorted).
struct Comparison {
  double combined = 0.0;
  std::vector<double> singles;
};

// Different starts, goals and durations, over six draws of the noise:
// better than the median single-demo model in each. 0.8 to 1.2 s: better
// than the best one in at least four (each demo's goal is its own last,
// noisy sample, an offset no fit removes). 0.5 to 3 s: the demos' noise
// differs far more in the normalised space, and each demo is weighted by the
// inverse of its own residual variance (learning.hpp), so the fit is about
// as close as the best (least noisy) demo's alone: at least 0.9 of it in the
// geometric mean (counted sample by sample, it was 4.5 times worse).
template <class Compare>
void expect_the_combined_fit_beats_the_single_ones(Compare&& compare) {
  for (const std::vector<double>& durations : {kCloseDurations, kFarDurations}) {
    int best = 0;
    double log_ratio = 0.0;
    std::string all;
    for (unsigned seed = 1; seed <= 6; ++seed) {
      const Comparison c = compare(noisy_demos(2e-3, durations, seed));
      EXPECT_LT(c.combined, c.singles[c.singles.size() / 2]) << "seed " << seed << ", demos of " << durations.front()
                                                              << " to " << durations.back() << " s";
      best += c.combined < c.singles.front();
      log_ratio += std::log(c.singles.front() / c.combined) / 6.0;
      all += " " + std::to_string(c.combined) + "/" + std::to_string(c.singles.front());
    }
    if (durations == kCloseDurations)
      EXPECT_GE(best, 4) << "demos of 0.8 to 1.2 s, combined/best:" << all;
    else
      EXPECT_GE(std::exp(log_ratio), 0.9) << "demos of 0.5 to 3 s, combined/best:" << all;
  }
}

TEST_P(SeveralDemos, OrientationLearntFromAllBeatsEveryOneAlone) {
  expect_the_combined_fit_beats_the_single_ones([&](const Demos& d) {
    OrientationStart start;
    start.q0 = d.truth.q.row(0).transpose();
    start.goal = d.truth.q.row(d.truth.t.size() - 1).transpose();
    start.tau = 1.0;
    std::vector<OrientationDemo> all;
    Comparison c;
    for (const Motion& m : d.noisy) {
      all.push_back(OrientationDemo{m.t, m.q, std::nullopt, std::nullopt});
      OrientationDMP one(30, Gains{}, GetParam());
      one.fit(m.t, m.q);
      c.singles.push_back(orientation_deviation(one.rollout(kDt, std::nullopt, start), d.truth).rms);
    }
    std::sort(c.singles.begin(), c.singles.end());
    OrientationDMP many(30, Gains{}, GetParam());
    many.fit(all, FitOptions{});
    c.combined = orientation_deviation(many.rollout(kDt, std::nullopt, start), d.truth).rms;
    // The model's start, goal and duration are the first demo's.
    EXPECT_NEAR(many.model().tau, d.noisy[0].t[d.noisy[0].t.size() - 1], 1e-12);
    EXPECT_MATRIX_NEAR(many.model().q0,
                       quat::same_hemisphere(Quat(d.noisy[0].q.row(0).transpose()), many.model().q0), 1e-9);
    return c;
  });
}

INSTANTIATE_TEST_SUITE_P(BothFormulations, SeveralDemos, ::testing::Values(Formulation::Error, Formulation::Ude),
                         [](const auto& info) { return std::string(formulation_name(info.param)); });

TEST(SeveralDemos, PositionLearntFromAllBeatsEveryOneAlone) {
  expect_the_combined_fit_beats_the_single_ones([](const Demos& d) {
    PositionStart start;
    start.y0 = d.truth.y.row(0).transpose();
    start.goal = d.truth.y.row(d.truth.t.size() - 1).transpose();
    start.tau = 1.0;
    std::vector<PositionDemo> all;
    Comparison c;
    for (const Motion& m : d.noisy) {
      all.push_back(PositionDemo{m.t, m.y, std::nullopt, std::nullopt});
      PositionDMP one(30);
      one.fit(m.t, m.y);
      c.singles.push_back(position_deviation(one.rollout(kDt, std::nullopt, start), d.truth).rms);
    }
    std::sort(c.singles.begin(), c.singles.end());
    PositionDMP many(30);
    many.fit(all, FitOptions{});
    c.combined = position_deviation(many.rollout(kDt, std::nullopt, start), d.truth).rms;
    return c;
  });
}

TEST(SeveralDemos, NoiseFreeDemosOfOneMotionAreEachReproduced) {
  // Exact copies of one shape in the normalised space of the error
  // formulation: the model rolls out to each demo's start, goal and tau.
  const Demos d = noisy_demos(0.0);
  std::vector<OrientationDemo> all;
  for (const Motion& m : d.noisy) all.push_back(OrientationDemo{m.t, m.q, std::nullopt, std::nullopt});
  OrientationDMP dmp(40);
  dmp.fit(all, FitOptions{});
  for (const Motion& m : d.noisy) {
    OrientationStart start;
    start.q0 = m.q.row(0).transpose();
    start.goal = m.q.row(m.t.size() - 1).transpose();
    start.tau = m.t[m.t.size() - 1];
    EXPECT_LT(orientation_deviation(dmp.rollout(kDt, std::nullopt, start), m).largest, 1e-3);
  }
}

TEST(SeveralDemos, OneDemoInAListIsTheSingleDemoFit) {
  const Demos d = noisy_demos(1e-3);
  const Motion& m = d.noisy[1];
  OrientationDMP a(25), b(25);
  a.fit(m.t, m.q);
  b.fit(std::vector<OrientationDemo>{{m.t, m.q, std::nullopt, std::nullopt}}, FitOptions{});
  EXPECT_TRUE((a.model().weights.array() == b.model().weights.array()).all());
  PositionDMP p(25), r(25);
  p.fit(m.t, m.y);
  r.fit(std::vector<PositionDemo>{{m.t, m.y, std::nullopt, std::nullopt}}, FitOptions{});
  EXPECT_TRUE((p.model().weights.array() == r.model().weights.array()).all());
}

TEST(SeveralDemos, CartesianLearnsBothPartsFromAll) {
  const Demos d = noisy_demos(2e-3);
  std::vector<CartesianDemo> all;
  for (const Motion& m : d.noisy) all.push_back(CartesianDemo{m.t, m.y, m.q});
  CartesianDMP c(30);
  c.fit(all);
  std::vector<PositionDemo> positions;
  std::vector<OrientationDemo> orientations;
  for (const Motion& m : d.noisy) {
    positions.push_back({m.t, m.y, std::nullopt, std::nullopt});
    orientations.push_back({m.t, m.q, std::nullopt, std::nullopt});
  }
  PositionDMP p(30);
  OrientationDMP o(30);
  p.fit(positions, FitOptions{});
  o.fit(orientations, FitOptions{});
  EXPECT_TRUE((c.model().position.weights.array() == p.model().weights.array()).all());
  EXPECT_TRUE((c.model().orientation.weights.array() == o.model().weights.array()).all());
}

TEST(SeveralDemos, ABadDemoIsNamedByItsIndexAndNothingIsKept) {
  const Demos d = noisy_demos(1e-3);
  std::vector<OrientationDemo> all;
  for (const Motion& m : d.noisy) all.push_back(OrientationDemo{m.t, m.q, std::nullopt, std::nullopt});
  all[3].q(7, 0) = 5.0;
  OrientationDMP dmp(20);
  try {
    dmp.fit(all, FitOptions{});
    FAIL() << "a bad quaternion was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "demos[3].q");
    EXPECT_EQ(std::string(e.what()).rfind("demos[3].q: row 7 is not a unit quaternion", 0), 0u) << e.what();
  }
  EXPECT_FALSE(dmp.trained());
  EXPECT_THROW(dmp.fit(std::vector<OrientationDemo>{}, FitOptions{}), InvalidArgument);

  std::vector<PositionDemo> positions;
  for (const Motion& m : d.noisy) positions.push_back(PositionDemo{m.t, m.y, std::nullopt, std::nullopt});
  positions[2].y = RowMatrix::Zero(positions[2].y.rows(), 2);
  PositionDMP p(20);
  try {
    p.fit(positions, FitOptions{});
    FAIL() << "demos of different dimensions were accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.argument(), "demos");
  }
}

// Timing: a sample stamped far closer to its neighbour than the others (a
// receive time, a clock jump) is refused naming it, in both systems; the
// jitter and rate changes of real recorders are not.
TEST(DemoTiming, AMisStampedSampleIsRefusedNamingItAndRealJitterIsNot) {
  const int n = 200;
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 1.99);
  QuatStack q(n, 4);
  RowMatrix y(n, 3);
  for (int k = 0; k < n; ++k) {
    q.row(k) = axis_angle(0.4 * t[k], Vec3::UnitZ()).transpose();
    y.row(k) << t[k], 0.5 * t[k] * t[k], 0.0;
  }
  for (const double gap : {1e-6, 5e-5, 9e-5}) {
    Eigen::VectorXd bad = t;
    bad[117] = bad[116] + gap;
    for (int system = 0; system < 2; ++system) {
      try {
        if (system == 0) OrientationDMP(10).fit(bad, q);
        else PositionDMP(10).fit(bad, y);
        FAIL() << "a sample " << gap << " s after its neighbour was accepted";
      } catch (const InvalidArgument& e) {
        EXPECT_EQ(e.argument(), "t");
        EXPECT_NE(std::string(e.what()).find("sample 117 (t = "), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("after sample 116, under 1/100 of the median interval 0.01"), std::string::npos) << e.what();
      }
    }
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> jitter(0.6, 1.4);
  Eigen::VectorXd jittered(n), two_rates(n);
  jittered[0] = two_rates[0] = 0.0;
  for (int k = 1; k < n; ++k) {
    jittered[k] = jittered[k - 1] + 0.01 * jitter(rng);
    two_rates[k] = two_rates[k - 1] + (k < n / 3 ? 0.001 : 0.02);  // a recorder that changed its rate
  }
  EXPECT_NO_THROW(OrientationDMP(10).fit(jittered, q));
  EXPECT_NO_THROW(PositionDMP(10).fit(two_rates, y));
  // Times in another unit than seconds: refused naming t, not q or y, and the
  // unit the stamps are likely in where one brings them into range.
  const std::vector<std::pair<double, std::string>> units = {
      {1e300, ""}, {1e-300, ""}, {1e-9, ""}, {1e8, ""}, {1e3, "milliseconds (ms)"}, {1e5, "microseconds (us)"},
      {1e9, "nanoseconds (ns)"}};
  for (const auto& [unit, named] : units) {
    try {
      OrientationDMP(10).fit(t * unit, q);
      FAIL() << "a demo of " << t[n - 1] * unit << " s was accepted";
    } catch (const InvalidArgument& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("t: samples are ", 0), 0u) << what;
      if (!named.empty()) {
        EXPECT_NE(what.find("these look like " + named), std::string::npos) << what;
      }
    }
  }
  // A few samples close together but plausibly apart: the span is what is wrong.
  try {
    OrientationDMP(10).fit(Eigen::Vector3d(0.0, 2e-5, 4e-5), q.topRows(3));
    FAIL() << "a demo of 40 us was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("t: spans 4e-05 s", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace qdmp
