#include "gaitsynth/qcqp/qcqp_problem.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "runtime/qcqp/qcqp_test_states.h"

namespace gaitsynth::qcqp {
namespace {

struct FormCase {
  BilinearForm form;
  FinalComReference com;
};

class QcqpProblemForms : public ::testing::TestWithParam<FormCase> {
 protected:
  QcqpOptions Options() const {
    QcqpOptions o;
    o.bilinear_form = GetParam().form;
    o.final_com_reference = GetParam().com;
    return o;
  }
};

TEST_P(QcqpProblemForms, AnalyticGradientMatchesCentralDifferences) {
  const QcqpOptions o = Options();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  double worst = 0.0;
  for (const QcqpState& st : testing::RandomStates(300, 21)) {
    QcqpProblem P;
    ASSERT_TRUE(P.Setup(o, st));
    const double u = 0.2 + 2.0 * (0.5 + 0.5 * U(rng));
    double X[6] = {0.1 + 0.1 * U(rng), st.s_y_ref + 0.05 * U(rng), std::cosh(u) + 0.1 * U(rng),
                   std::sinh(u) + 0.1 * U(rng), 0.03 * U(rng), 0.03 * U(rng)};
    double g[6];
    const double f = P.Objective(X, g);
    EXPECT_DOUBLE_EQ(f, P.Objective(X, nullptr));
    for (int j = 0; j < 6; ++j) {
      const double h = 1e-5;
      double Xp[6], Xm[6];
      std::copy(X, X + 6, Xp);
      std::copy(X, X + 6, Xm);
      Xp[j] += h;
      Xm[j] -= h;
      const double fd = (P.Objective(Xp, nullptr) - P.Objective(Xm, nullptr)) / (2 * h);
      worst = std::max(worst, std::fabs(fd - g[j]) / (std::fabs(g[j]) + 1e3));
    }
  }
  std::printf("measured gradient relative error %.3g\n", worst);
  // measured <= 2.5e-7 (central differences at h = 1e-5 on costs ~1e8, relative to |g| + 1e3); 10x
  EXPECT_LT(worst, 3e-6);
}

TEST_P(QcqpProblemForms, ObjectiveEqualsValueFunctionAtThePerDurationOptimum) {
  const QcqpOptions o = Options();
  double worst = 0.0;
  for (const QcqpState& st : testing::RandomStates(300, 22)) {
    QcqpProblem P;
    ASSERT_TRUE(P.Setup(o, st));
    for (int k = 0; k <= 8; ++k) {
      const double u = P.u_min() + (P.u_max() - P.u_min()) * k / 8.0;
      QcqpProblem::ValueAtU v;
      P.Value(u, std::exp(u), &v);
      const QcqpSolution x = P.MakeSolution(u, v.s, v.p);
      worst = std::max(worst, std::fabs(P.Cost(x) - v.value) / std::max(1.0, std::fabs(v.value)));
      double d;
      EXPECT_DOUBLE_EQ(P.ValueAndSlope(u, std::exp(u), &d), v.value);
      EXPECT_DOUBLE_EQ(d, v.dvalue);
    }
  }
  std::printf("measured objective vs value relative error %.3g\n", worst);
  // measured <= 4.1e-14 relative (the QP's quadratic form vs the residual form of the same cost:
  // cancellation between k and the linear term; 2.4e-12 seen on other seeds); 10x the latter
  EXPECT_LT(worst, 3e-11);
}

TEST_P(QcqpProblemForms, ValueSlopeMatchesCentralDifferencesAwayFromKinks) {
  const QcqpOptions o = Options();
  double worst = 0.0;
  for (const QcqpState& st : testing::RandomStates(300, 23)) {
    QcqpProblem P;
    ASSERT_TRUE(P.Setup(o, st));
    for (int k = 1; k < 20; ++k) {
      const double u = P.u_min() + (P.u_max() - P.u_min()) * k / 20.0, h = 1e-5;
      if (u - h < P.u_min() || u + h > P.u_max()) continue;
      bool near_kink = false;
      for (int j = 0; j < P.num_kinks(); ++j) near_kink |= std::fabs(P.kink(j) - u) < 2 * h;
      if (near_kink) continue;
      QcqpProblem::ValueAtU v0, vp, vm;
      P.Value(u, std::exp(u), &v0);
      P.Value(u + h, std::exp(u + h), &vp);
      P.Value(u - h, std::exp(u - h), &vm);
      // skip points where the active set changes inside [u - h, u + h] (V'' jumps there)
      bool same = true;
      for (int i = 0; i < 2; ++i) {
        same &= vp.s_active[i] == vm.s_active[i] && vp.p_active[i] == vm.p_active[i];
      }
      if (!same) continue;
      const double fd = (vp.value - vm.value) / (2 * h);
      worst = std::max(worst, std::fabs(fd - v0.dvalue) / (std::fabs(v0.dvalue) + 1e4));
    }
  }
  std::printf("measured dV/du relative error %.3g\n", worst);
  // measured <= 3.6e-7 (central differences, h = 1e-5, relative to |V'| + 1e4); 10x
  EXPECT_LT(worst, 4e-6);
}

// At a kink of V' (a swing-velocity bound meets its step bound, QcqpProblem::kink) the slope is the one from
// the right, where the step bound holds s fixed: checked against a second-order forward difference, and
// counted where the one-sided slopes differ (s sits on that bound). A rounding of f + v u to just inside the
// bound once gave the left slope there, and the search crept onto the kink from the right (up to 24 steps).
TEST_P(QcqpProblemForms, ValueSlopeAtAKinkIsTheSlopeFromTheRight) {
  const QcqpOptions o = Options();
  double worst = 0.0;
  int tested = 0, jumps = 0;
  for (const QcqpState& st : testing::RandomStates(3000, 31, 2.0)) {
    QcqpProblem P;
    ASSERT_TRUE(P.Setup(o, st));
    for (int j = 0; j < P.num_kinks(); ++j) {
      const double u = P.kink(j), h = 1e-6;
      if (u - 2 * h < P.u_min() || u + 2 * h > P.u_max()) continue;
      QcqpProblem::ValueAtU v0, vp, vpp, vm, vmm;
      P.Value(u, std::exp(u), &v0);
      P.Value(u + h, std::exp(u + h), &vp);
      P.Value(u + 2 * h, std::exp(u + 2 * h), &vpp);
      P.Value(u - h, std::exp(u - h), &vm);
      P.Value(u - 2 * h, std::exp(u - 2 * h), &vmm);
      // one active set on each side (another change within 2 h would spoil the differences)
      bool same = true;
      for (int i = 0; i < 2; ++i) {
        same &= vp.s_active[i] == vpp.s_active[i] && vp.p_active[i] == vpp.p_active[i];
        same &= vm.s_active[i] == vmm.s_active[i] && vm.p_active[i] == vmm.p_active[i];
      }
      if (!same) continue;
      const double fd_right = (-3.0 * v0.value + 4.0 * vp.value - vpp.value) / (2 * h);
      const double fd_left = (3.0 * v0.value - 4.0 * vm.value + vmm.value) / (2 * h);
      const double scale = std::fabs(fd_right) + 1e4;
      worst = std::max(worst, std::fabs(fd_right - v0.dvalue) / scale);
      jumps += std::fabs(fd_right - fd_left) > 1e-3 * scale;
      ++tested;
    }
  }
  std::printf("measured slope at kinks vs forward differences: relative error %.3g over %d kinks (%d with a jump)\n",
              worst, tested, jumps);
  EXPECT_GT(jumps, 20);
  // measured <= 2.6e-7 (second-order forward differences, h = 1e-6, relative to |V'| + 1e4); 10x
  EXPECT_LT(worst, 3e-6);
}

// The analytic d2V/du2 (the exact search's Newton steps) against central differences of the analytic
// dV/du, inside an active set; also where s rides a swing-velocity bound (s = f + v dT), counted.
TEST_P(QcqpProblemForms, ValueCurvatureMatchesCentralDifferencesOfTheSlopeInsideAnActiveSet) {
  const QcqpOptions o = Options();
  double worst = 0.0;
  int tested = 0, on_velocity_bound = 0;
  for (const QcqpState& st : testing::RandomStates(300, 29)) {
    QcqpProblem P;
    ASSERT_TRUE(P.Setup(o, st));
    for (int k = 1; k < 20; ++k) {
      const double u = P.u_min() + (P.u_max() - P.u_min()) * k / 20.0, h = 1e-5;
      if (u - h < P.u_min() || u + h > P.u_max()) continue;
      bool near_kink = false;
      for (int j = 0; j < P.num_kinks(); ++j) near_kink |= std::fabs(P.kink(j) - u) < 2 * h;
      if (near_kink) continue;
      QcqpProblem::ValueAtU v0, vp, vm;
      P.Value(u, std::exp(u), &v0);
      P.Value(u + h, std::exp(u + h), &vp);
      P.Value(u - h, std::exp(u - h), &vm);
      bool same = true;
      for (int i = 0; i < 2; ++i) {
        same &= vp.s_active[i] == vm.s_active[i] && vp.p_active[i] == vm.p_active[i];
        same &= v0.s_active[i] == vm.s_active[i] && v0.p_active[i] == vm.p_active[i];
      }
      if (!same) continue;
      for (int i = 0; i < 2; ++i) {
        const QcqpProblem::Axis& a = P.axis(i);
        const double dT = u / P.omega();
        const bool lo_v = a.f + a.v_min * dT > a.s_min, hi_v = a.f + a.v_max * dT < a.s_max;
        on_velocity_bound += !P.velocity_relaxed() && ((v0.s_active[i] < 0 && lo_v) || (v0.s_active[i] > 0 && hi_v));
      }
      const double fd = (vp.dvalue - vm.dvalue) / (2 * h);
      worst = std::max(worst, std::fabs(fd - v0.d2value) / (std::fabs(v0.d2value) + 1e5));
      ++tested;
    }
  }
  std::printf("measured d2V/du2 relative error %.3g over %d points (%d axis-points on a velocity bound)\n", worst,
              tested, on_velocity_bound);
  EXPECT_GT(tested, 2000);
  EXPECT_GT(on_velocity_bound, 50);
  // measured 1.24e-6 (true form; linearized 1.5e-9), central differences h = 1e-5, relative to |V''| + 1e5; 10x
  EXPECT_LT(worst, 1.3e-5);
}

INSTANTIATE_TEST_SUITE_P(AllForms, QcqpProblemForms,
                         ::testing::Values(FormCase{BilinearForm::kTrue, FinalComReference::kReferenceStep},
                                           FormCase{BilinearForm::kLinearized, FinalComReference::kReferenceStep},
                                           FormCase{BilinearForm::kTrue, FinalComReference::kChosenStep}));

TEST(QcqpProblem, VelocityJacobianMatchesCentralDifferences) {
  const QcqpOptions o;
  const QcqpState st = testing::RandomStates(1, 3)[0];
  QcqpProblem P;
  ASSERT_TRUE(P.Setup(o, st));
  ASSERT_FALSE(P.velocity_relaxed());
  const double X[6] = {0.12, st.s_y_ref, std::cosh(1.1), std::sinh(1.1), 0.01, -0.01};
  double g[4], J[24];
  P.VelocityConstraints(X, g, J);
  for (int j = 0; j < 6; ++j) {
    double Xp[6], Xm[6], gp[4], gm[4];
    std::copy(X, X + 6, Xp);
    std::copy(X, X + 6, Xm);
    Xp[j] += 1e-7;
    Xm[j] -= 1e-7;
    P.VelocityConstraints(Xp, gp, nullptr);
    P.VelocityConstraints(Xm, gm, nullptr);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR((gp[i] - gm[i]) / 2e-7, J[i * 6 + j], 1e-7);
  }
}

TEST(QcqpProblem, LinearizedAndTrueFormsAgreeWhenTheCopEqualsTheMeasuredOne) {
  QcqpOptions lin;
  lin.bilinear_form = BilinearForm::kLinearized;
  const QcqpOptions tru;
  for (const QcqpState& st : testing::RandomStates(50, 24)) {
    QcqpProblem a, b;
    ASSERT_TRUE(a.Setup(tru, st));
    ASSERT_TRUE(b.Setup(lin, st));
    const double X[6] = {0.1, st.s_y_ref, std::cosh(1.3), std::sinh(1.3), st.p_x, st.p_y};
    EXPECT_NEAR(a.Objective(X, nullptr), b.Objective(X, nullptr), 1e-9 * a.Objective(X, nullptr));
  }
}

TEST(QcqpProblem, RejectsNonFiniteAndAbsurdStates) {
  const QcqpOptions o;
  QcqpProblem P;
  QcqpState st = testing::RandomStates(1, 4)[0];
  ASSERT_TRUE(P.Setup(o, st));
  QcqpState bad = st;
  bad.cdot_x = NAN;
  EXPECT_FALSE(P.Setup(o, bad));
  bad = st;
  bad.c_y = INFINITY;
  EXPECT_FALSE(P.Setup(o, bad));
  bad = st;
  bad.c_x = 2.5;  // |c| > 2 m
  EXPECT_FALSE(P.Setup(o, bad));
  bad = st;
  bad.cdot_y = -11.0;  // |cdot| > 10 m/s
  EXPECT_FALSE(P.Setup(o, bad));
  bad = st;
  bad.t_e = -0.01;
  EXPECT_FALSE(P.Setup(o, bad));
  bad = st;
  bad.T_ref = 0.0;
  EXPECT_FALSE(P.Setup(o, bad));
}

TEST(QcqpProblem, ElapsedTimePastTmaxClampsToZeroRemainingTime) {
  const QcqpOptions o;
  QcqpState st = testing::RandomStates(1, 5)[0];
  st.t_e = 1.5;
  QcqpProblem P;
  ASSERT_TRUE(P.Setup(o, st));
  EXPECT_TRUE(P.elapsed_time_clamped());
  EXPECT_EQ(P.t_e(), o.T_max);
  EXPECT_EQ(P.u_min(), 0.0);
  EXPECT_EQ(P.u_max(), 0.0);
}

TEST(QcqpProblem, CopBoundsMirrorForRightSupport) {
  const QcqpOptions o;
  QcqpState st;
  QcqpProblem P;
  st.support_leg = SupportLeg::kLeft;
  st.s_y_ref = -0.206;
  ASSERT_TRUE(P.Setup(o, st));
  EXPECT_EQ(P.axis(1).p_min, -0.04);
  EXPECT_EQ(P.axis(1).p_max, 0.05);
  EXPECT_EQ(P.axis(1).s_min, -0.26);
  EXPECT_EQ(P.axis(1).s_max, -0.11);
  st.support_leg = SupportLeg::kRight;
  st.s_y_ref = 0.206;
  st.swing_y = 0.206;
  ASSERT_TRUE(P.Setup(o, st));
  EXPECT_EQ(P.axis(1).p_min, -0.05);
  EXPECT_EQ(P.axis(1).p_max, 0.04);
  EXPECT_EQ(P.axis(1).s_min, 0.11);
  EXPECT_EQ(P.axis(1).s_max, 0.26);
}

}  // namespace
}  // namespace gaitsynth::qcqp
