// The swing's descent of a re-timing (planner/descent.h): boundary conditions, exact extremes against dense
// sampling, the rest-to-rest profiles against their closed forms, the reachable landings against a brute force over
// end points, the earliest descent against the closed form of a rest-to-rest minimum-jerk profile.
#include "gaitsynth/planner/descent.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace gaitsynth::planner {
namespace {

// the extremes of q by sampling n + 1 instants
SwingDescent::Extremes Sampled(const SwingDescent& q, int n) {
  SwingDescent::Extremes e;
  e.min_velocity.setConstant(INFINITY);
  e.max_velocity.setConstant(-INFINITY);
  e.min_z = INFINITY;
  for (int j = 0; j <= n; ++j) {
    Eigen::Vector3d p, v, a;
    q.Evaluate(q.duration * j / n, &p, &v, &a);
    e.min_velocity = e.min_velocity.cwiseMin(v);
    e.max_velocity = e.max_velocity.cwiseMax(v);
    e.max_abs_acceleration = e.max_abs_acceleration.cwiseMax(a.cwiseAbs());
    e.min_z = std::min(e.min_z, p.z());
  }
  return e;
}

Eigen::Vector3d Random3(std::mt19937_64* rng, double lo, double hi) {
  std::uniform_real_distribution<double> U(lo, hi);
  return {U(*rng), U(*rng), U(*rng)};
}

TEST(SwingDescent, MeetsItsBoundaryConditions) {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p0 = Random3(&rng, -0.3, 0.3), v0 = Random3(&rng, -1.5, 1.5), a0 = Random3(&rng, -20, 20);
    const Eigen::Vector3d p1 = Random3(&rng, -0.3, 0.3);
    const double T = std::uniform_real_distribution<double>(0.02, 0.6)(rng);
    const Eigen::Vector3d flatten = Random3(&rng, 0.0, 1.0);
    const SwingDescent q = SwingDescent::Make(p0, v0, a0, p1, T, flatten);
    Eigen::Vector3d p, v, a;
    q.Evaluate(0.0, &p, &v, &a);
    EXPECT_LT((p - p0).norm(), 1e-15);
    EXPECT_LT((v - v0).norm(), 1e-15);
    EXPECT_LT((a - a0).norm(), 1e-13);
    q.Evaluate(T, &p, &v, &a);
    // at the end: p1 at rest, zero acceleration (rounding grows like |a0| + |v0| / T + |D| / T^2)
    EXPECT_LT((p - p1).norm(), 1e-13) << k;
    EXPECT_LT(v.norm(), 1e-11) << k;
    EXPECT_LT(a.norm(), 1e-8) << k;
    // derivatives consistent with the position (central differences, h = 1e-6 s)
    const double t = 0.37 * T, h = 1e-6;
    Eigen::Vector3d pp, pm, vp, vm, ap;
    q.Evaluate(t + h, &pp, &vp, &ap);
    q.Evaluate(t - h, &pm, &vm, &ap);
    q.Evaluate(t, &p, &v, &a);
    EXPECT_LT((v - (pp - pm) / (2 * h)).norm(), 1e-6 * (1.0 + v.norm()));
    EXPECT_LT((a - (vp - vm) / (2 * h)).norm(), 1e-5 * (1.0 + a.norm()));
  }
  // a zero duration holds the landing
  Eigen::Vector3d p, v, a;
  SwingDescent::Make(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(1, 1, 1), Eigen::Vector3d::Zero(),
                       Eigen::Vector3d(0.1, 0.2, 0.0), 0.0)
      .Evaluate(0.0, &p, &v, &a);
  EXPECT_EQ(p, Eigen::Vector3d(0.1, 0.2, 0.0));
  EXPECT_EQ(v, Eigen::Vector3d::Zero());
}

TEST(SwingDescent, ExtremesMatchDenseSampling) {
  std::mt19937_64 rng(11);
  double worst = 0.0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p0 = Random3(&rng, 0.0, 0.1), v0 = Random3(&rng, -1.5, 1.5), a0 = Random3(&rng, -30, 30);
    const Eigen::Vector3d p1 = Random3(&rng, -0.2, 0.2);
    const double T = std::uniform_real_distribution<double>(0.03, 0.5)(rng);
    const Eigen::Vector3d flatten(k % 3 == 0 ? 0.0 : 1.0, std::uniform_real_distribution<double>(0.0, 1.0)(rng), 0.0);
    const SwingDescent q = SwingDescent::Make(p0, v0, a0, Eigen::Vector3d(p1.x(), p1.y(), 0.0), T, flatten);
    const SwingDescent::Extremes e = q.ComputeExtremes(), s = Sampled(q, 200000);
    // never inside the sampled range (the sampled one is a subset), and the sampling's residual beyond it: a
    // polynomial moves by at most h^2/8 max|f''| between a sampled point and its extremum (h = T / 2e5; the jerk
    // reaches ~1e3 m/s^3 here: < 1e-9 m/s; measured 1.1e-9, the limit 1e-8)
    for (int i = 0; i < 3; ++i) {
      EXPECT_LE(e.min_velocity[i], s.min_velocity[i] + 1e-12);
      EXPECT_GE(e.max_velocity[i], s.max_velocity[i] - 1e-12);
      EXPECT_GE(e.max_abs_acceleration[i], s.max_abs_acceleration[i] - 1e-9);
      EXPECT_NEAR(e.min_velocity[i], s.min_velocity[i], 1e-8);
      EXPECT_NEAR(e.max_velocity[i], s.max_velocity[i], 1e-8);
      EXPECT_NEAR(e.max_abs_acceleration[i], s.max_abs_acceleration[i], 1e-5);
      worst = std::max(worst, std::fabs(e.max_velocity[i] - s.max_velocity[i]));
    }
    EXPECT_LE(e.min_z, s.min_z + 1e-15);
    EXPECT_NEAR(e.min_z, s.min_z, 1e-11);
  }
  std::printf("largest |exact - sampled| of the peak velocity: %.2e m/s\n", worst);
}

TEST(SwingDescent, RestToRestProfilesHaveTheirClosedFormPeaks) {
  // D = 0.2 m in T = 0.2 s from rest. Minimum-jerk (flatten 0): peak speed 15/8 D/T at mid-swing, peak acceleration
  // 10 sqrt(3)/3 D/T^2. Flattest (flatten 1): m(r) = 30 r^3 - 115 r^4 + 186 r^5 - 140 r^6 + 40 r^7, whose peak
  // speed 1.37755 D/T and peak acceleration 7.517 D/T^2 an independent dense evaluation (NumPy, 2e5 points) gives;
  // monotone (no backward motion) and without overshoot
  const double D = 0.2, T = 0.2;
  const Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), p1(D, D, 0.0);
  const SwingDescent::Extremes q =
      SwingDescent::Make(p0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), p1, T).ComputeExtremes();
  EXPECT_NEAR(q.max_velocity.x(), 15.0 / 8.0 * D / T, 1e-12);
  EXPECT_NEAR(q.max_abs_acceleration.x(), 10.0 * std::sqrt(3.0) / 3.0 * D / (T * T), 1e-10);
  const SwingDescent f = SwingDescent::Make(p0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), p1, T,
                                            Eigen::Vector3d(1.0, 1.0, 0.0));
  const SwingDescent::Extremes e = f.ComputeExtremes();
  EXPECT_NEAR(e.max_velocity.x(), 1.37755 * D / T, 1e-5 * D / T);
  EXPECT_NEAR(e.max_abs_acceleration.x(), 7.517 * D / (T * T), 1e-3 * D / (T * T));
  EXPECT_GE(e.min_velocity.x(), -1e-12);
  for (int k = 0; k <= 100; ++k) {
    Eigen::Vector3d p, v, a;
    f.Evaluate(T * k / 100, &p, &v, &a);
    EXPECT_LE(p.x(), D + 1e-12);
    EXPECT_GE(p.x(), -1e-12);
  }
  // the same peak speed carries the flattest profile 1.875 / 1.37755 = 1.36 x as far
  EXPECT_NEAR(q.max_velocity.x() / e.max_velocity.x(), 1.875 / 1.37755, 1e-4);
}

TEST(ReachableLandings, IsTheSetOfEndPointsWithinTheLimitsUpToItsMargin) {
  std::mt19937_64 rng(5);
  const Eigen::Vector2d v_lo(-0.75, -1.0), v_hi(1.5, 1.0);  // Table V
  const double a_max = 30.0;
  int checked = 0;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Vector3d p0(0.0, 0.0, 0.06);
    const Eigen::Vector3d v0(std::uniform_real_distribution<double>(-0.5, 1.2)(rng),
                             std::uniform_real_distribution<double>(-0.6, 0.6)(rng), 0.0);
    const Eigen::Vector3d a0 = Random3(&rng, -10, 10);
    const double T = std::uniform_real_distribution<double>(0.08, 0.4)(rng);
    const Eigen::Vector3d flatten(k % 2, std::uniform_real_distribution<double>(0.0, 1.0)(rng), 0.0);
    Eigen::Vector2d lo, hi;
    if (!ReachableLandings(p0, v0, a0, T, flatten.head<2>(), v_lo, v_hi, a_max, &lo, &hi)) continue;
    ++checked;
    // brute force: every end point on a 0.5 mm grid, judged by the exact extremes
    for (int i = 0; i < 2; ++i) {
      double f_lo = INFINITY, f_hi = -INFINITY;
      for (double d = -0.6; d <= 0.6; d += 5e-4) {
        Eigen::Vector3d p1(0.0, 0.0, 0.0);
        p1[i] = d;
        p1[1 - i] = 0.5 * (lo[1 - i] + hi[1 - i]);
        const SwingDescent::Extremes e = SwingDescent::Make(p0, v0, a0, p1, T, flatten).ComputeExtremes();
        const bool ok = e.min_velocity[i] >= v_lo[i] && e.max_velocity[i] <= v_hi[i] &&
                        e.max_abs_acceleration[i] <= a_max;
        if (ok) f_lo = std::min(f_lo, d), f_hi = std::max(f_hi, d);
      }
      ASSERT_TRUE(std::isfinite(f_lo)) << k;
      // inside the feasible interval, and covering it but for the 1 % margins (and the grid)
      EXPECT_GE(lo[i], f_lo - 5e-4) << k << " axis " << i;
      EXPECT_LE(hi[i], f_hi + 5e-4) << k << " axis " << i;
      const double width = f_hi - f_lo;
      EXPECT_LE(lo[i], f_lo + 0.011 * width + 5e-4) << k << " axis " << i;
      EXPECT_GE(hi[i], f_hi - 0.011 * width - 5e-4) << k << " axis " << i;
      // the ends themselves are within the limits by the exact check
      for (double d : {lo[i], hi[i]}) {
        Eigen::Vector3d p1(0.0, 0.0, 0.0);
        p1[i] = d;
        const SwingDescent::Extremes e = SwingDescent::Make(p0, v0, a0, p1, T, flatten).ComputeExtremes();
        EXPECT_GE(e.min_velocity[i], v_lo[i]);
        EXPECT_LE(e.max_velocity[i], v_hi[i]);
        EXPECT_LE(e.max_abs_acceleration[i], a_max);
      }
    }
  }
  EXPECT_GT(checked, 40);
  // a start faster than the limit reaches nothing
  Eigen::Vector2d lo, hi;
  EXPECT_FALSE(ReachableLandings(Eigen::Vector3d::Zero(), Eigen::Vector3d(1.6, 0.0, 0.0), Eigen::Vector3d::Zero(),
                                 0.2, Eigen::Vector2d::Zero(), v_lo, v_hi, a_max, &lo, &hi));
}

TEST(EarliestDescent, RestToRestMatchesTheMinimumJerkClosedForm) {
  // from rest at height h: the minimum-jerk profile's peak acceleration is 10 sqrt(3) / 3 h / tau^2, so the earliest
  // tau is sqrt(5.7735 h / a_max), rounded up to the 1 ms grid from tau_lo
  for (double h : {0.02, 0.05, 0.07, 0.1}) {
    for (double a_max : {15.0, 30.0, 40.0}) {
      const double exact = std::sqrt(10.0 * std::sqrt(3.0) / 3.0 * h / a_max);
      const double tau = EarliestDescent(h, 0.0, 0.0, a_max, 0.02, 0.6);
      EXPECT_GE(tau, exact - 1e-12) << h << " " << a_max;
      EXPECT_LT(tau, exact + 1e-3 + 1e-12) << h << " " << a_max;
    }
  }
  // already on the ground at rest: at once; nothing feasible: the upper end
  EXPECT_DOUBLE_EQ(EarliestDescent(0.0, 0.0, 0.0, 30.0, 0.02, 0.6), 0.02);
  EXPECT_DOUBLE_EQ(EarliestDescent(0.07, 0.0, 0.0, 30.0, 0.02, 0.05), 0.05);
}

TEST(EarliestDescent, IsTheFirstFeasibleDurationOnItsGrids) {
  std::mt19937_64 rng(3);
  for (int k = 0; k < 100; ++k) {
    const double z0 = std::uniform_real_distribution<double>(0.0, 0.1)(rng);
    const double vz0 = std::uniform_real_distribution<double>(-0.6, 0.4)(rng);
    const double az0 = std::uniform_real_distribution<double>(-15, 15)(rng);
    const double tau = EarliestDescent(z0, vz0, az0, 30.0, 0.02, 0.4);
    auto feasible = [&](double t) {
      const SwingDescent::Extremes e =
          SwingDescent::Make(Eigen::Vector3d(0, 0, z0), Eigen::Vector3d(0, 0, vz0), Eigen::Vector3d(0, 0, az0),
                               Eigen::Vector3d::Zero(), t)
              .ComputeExtremes();
      return e.min_z >= -1e-9 && e.max_abs_acceleration.z() <= 30.0;
    };
    if (tau < 0.4) {
      EXPECT_TRUE(feasible(tau)) << k;
    }
    // no earlier point of the 4 ms grid is feasible, nor the 1 ms point before it
    for (double t = 0.02; t < tau - 1e-12; t += 4e-3) EXPECT_FALSE(feasible(t)) << k << " at " << t;
    if (tau > 0.02 + 1e-12 && tau < 0.4) {
      EXPECT_FALSE(feasible(tau - 1e-3)) << k;
    }
  }
}

}  // namespace
}  // namespace gaitsynth::planner
