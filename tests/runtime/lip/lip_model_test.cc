#include "gaitsynth/lip/lip_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "gaitsynth/lip/periodic_gait.h"

namespace gaitsynth::lip {
namespace {

// c'' = omega^2 (c - p) + a by classical RK4 with a fixed step.
LipAxisState Rk4(LipAxisState s, double p, double a, double omega, double t, double h) {
  const int n = static_cast<int>(std::ceil(t / h));
  h = t / n;
  auto f = [&](const LipAxisState& x) { return LipAxisState{x.cdot, omega * omega * (x.c - p) + a}; };
  for (int i = 0; i < n; ++i) {
    const LipAxisState k1 = f(s);
    const LipAxisState k2 = f({s.c + 0.5 * h * k1.c, s.cdot + 0.5 * h * k1.cdot});
    const LipAxisState k3 = f({s.c + 0.5 * h * k2.c, s.cdot + 0.5 * h * k2.cdot});
    const LipAxisState k4 = f({s.c + h * k3.c, s.cdot + h * k3.cdot});
    s.c += h / 6.0 * (k1.c + 2 * k2.c + 2 * k3.c + k4.c);
    s.cdot += h / 6.0 * (k1.cdot + 2 * k2.cdot + 2 * k3.cdot + k4.cdot);
  }
  return s;
}

TEST(LipModel, OmegaIsSqrtGOverZc) {
  EXPECT_DOUBLE_EQ(Omega(9.81, 0.89), std::sqrt(9.81 / 0.89));  // Eq. (1)
}

TEST(LipModel, ClosedFormMatchesRk4WithConstantCopAndForce) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double omega = Omega(9.81, 0.89);
  double worst = 0.0;
  for (int i = 0; i < 200; ++i) {
    const LipAxisState s0{0.2 * U(rng), 1.0 * U(rng)};
    const double p = 0.05 * U(rng), a = 5.0 * U(rng), t = 0.6 + 0.6 * U(rng);
    const LipAxisState exact = PropagateAxisWithForce(s0, p, a, omega, t);
    const LipAxisState num = Rk4(s0, p, a, omega, t, 1e-4);
    worst = std::max({worst, std::fabs(exact.c - num.c), std::fabs(exact.cdot - num.cdot)});
  }
  // measured worst deviation 2.0e-13 (m or m/s; RK4 at h = 1e-4 s plus rounding); 10x margin
  EXPECT_LT(worst, 2e-12);
}

TEST(LipModel, ZeroForceEqualsEquation3) {
  const double omega = Omega(9.81, 0.89);
  const LipAxisState s0{-0.03, 0.4};
  const LipAxisState a = PropagateAxisWithForce(s0, 0.02, 0.0, omega, 0.5);
  const LipAxisState b = PropagateAxis(s0, 0.02, omega, 0.5);
  EXPECT_DOUBLE_EQ(a.c, b.c);
  EXPECT_DOUBLE_EQ(a.cdot, b.cdot);
  // Eq. (3) written out
  const double ch = std::cosh(omega * 0.5), sh = std::sinh(omega * 0.5);
  EXPECT_NEAR(b.c, (s0.c - 0.02) * ch + s0.cdot / omega * sh + 0.02, 1e-15);
  EXPECT_NEAR(b.cdot, (s0.c - 0.02) * omega * sh + s0.cdot * ch, 1e-15);
}

TEST(LipModel, PiecewisePropagationMatchesRk4AcrossSegments) {
  const double omega = Omega(9.81, 0.89), mass = 69.0;
  const LipSegment segs[3] = {{0.1, 0.01, -0.02, 300.0, 225.0}, {0.25, 0.07, 0.05, 0.0, 0.0}, {0.3, -0.03, 0.0, -50.0, 10.0}};
  const LipState s0{{-0.05, 0.2}, {-0.09, 0.15}};
  const LipState exact = PropagatePiecewise(s0, segs, 3, omega, mass);
  LipAxisState x = s0.x, y = s0.y;
  for (const LipSegment& g : segs) {
    x = Rk4(x, g.p_x, g.force_x / mass, omega, g.duration, 1e-4);
    y = Rk4(y, g.p_y, g.force_y / mass, omega, g.duration, 1e-4);
  }
  // within RK4's O(h^4) + rounding error, which measured 2e-13 above
  EXPECT_NEAR(exact.x.c, x.c, 2e-12);
  EXPECT_NEAR(exact.x.cdot, x.cdot, 2e-12);
  EXPECT_NEAR(exact.y.c, y.c, 2e-12);
  EXPECT_NEAR(exact.y.cdot, y.cdot, 2e-12);
}

// Issue 15's push anticipation: a force held for h, then none, lands on the free trajectory of the offset state,
// checked against RK4 of the forced system (an independent integrator) over random states, forces, h and later times.
TEST(LipModel, HeldForceOffsetStartsTheFreeTrajectoryTheForceLeadsTo) {
  const double omega = Omega(9.81, 0.89);
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  double worst = 0.0;
  for (int k = 0; k < 50; ++k) {
    const LipAxisState s0{0.1 * u(rng), 0.5 * u(rng)};
    const double p = 0.05 * u(rng), a = 6.0 * u(rng), h = 0.3 * pos(rng), tau = 0.5 * pos(rng);
    const LipAxisState forced = Rk4(Rk4(s0, p, a, omega, h, 1e-4), p, 0.0, omega, tau, 1e-4);
    const LipAxisState o = HeldForceOffset(a, omega, h);
    const LipAxisState free = PropagateAxis({s0.c + o.c, s0.cdot + o.cdot}, p, omega, h + tau);
    worst = std::max({worst, std::abs(free.c - forced.c), std::abs(free.cdot - forced.cdot)});
    // the DCM offset in closed form
    EXPECT_NEAR(o.c + o.cdot / omega, a / (omega * omega) * (1.0 - std::exp(-omega * h)), 1e-15);
  }
  // RK4 at 1e-4 s: measured 1.6e-14
  EXPECT_LT(worst, 1e-12);
  // nothing held, nothing moved
  EXPECT_EQ(HeldForceOffset(3.0, omega, 0.0).c, 0.0);
  EXPECT_EQ(HeldForceOffset(3.0, omega, 0.0).cdot, 0.0);
}

TEST(LipModel, DcmIsPositionPlusVelocityOverOmega) {
  EXPECT_DOUBLE_EQ(Dcm({0.1, 0.6}, 3.0), 0.1 + 0.2);
}

TEST(PeriodicGait, OneStepMapsStartToEndAndIntoTheNextStep) {
  const double omega = Omega(9.81, 0.89), T = 0.7, s_x = 0.1, s_y = -0.206;
  const PeriodicGaitAxis gx = PeriodicGaitX(s_x, T, omega);
  const PeriodicGaitAxis gy = PeriodicGaitY(s_y, T, omega);
  const LipAxisState ex = PropagateAxis(gx.start, 0.0, omega, T);
  const LipAxisState ey = PropagateAxis(gy.start, 0.0, omega, T);
  EXPECT_NEAR(ex.c, s_x / 2, 1e-15);  // Eq. (8)
  EXPECT_NEAR(ey.c, s_y / 2, 1e-15);
  EXPECT_NEAR(ex.cdot, gx.end.cdot, 1e-15);
  EXPECT_NEAR(ey.cdot, gy.end.cdot, 1e-15);
  // in the next support frame (origin at the landed foot, next width -s_y) the state repeats
  const PeriodicGaitAxis ny = PeriodicGaitY(-s_y, T, omega);
  EXPECT_NEAR(ex.c - s_x, gx.start.c, 1e-15);
  EXPECT_NEAR(ex.cdot, gx.start.cdot, 1e-15);
  EXPECT_NEAR(ey.c - s_y, ny.start.c, 1e-15);
  EXPECT_NEAR(ey.cdot, ny.start.cdot, 1e-15);
  // DCM offsets at touchdown
  EXPECT_NEAR(gx.b, Dcm(ex, omega) - s_x, 1e-15);
  EXPECT_NEAR(gy.b, Dcm(ey, omega) - s_y, 1e-15);
  EXPECT_NEAR(gx.b, 0.5 * s_x * ((1 + std::cosh(omega * T)) / std::sinh(omega * T) - 1), 1e-15);
}

}  // namespace
}  // namespace gaitsynth::lip
