// Property tests of the QCQP over thousands of seeded random states: feasibility, eq. (14),
// first-order optimality, and the exact method against SLSQP and a brute-force reference that shares
// no code with the exact method's value function (see ReferenceCost).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gaitsynth/qcqp/qcqp_solver.h"
#include "runtime/qcqp/qcqp_reference.h"
#include "runtime/qcqp/qcqp_test_states.h"

namespace gaitsynth::qcqp {
namespace {

constexpr int kNumStates = 10000;

TEST(QcqpRandomStates, ExactOutputsSatisfyAllConstraintsAndEquation14) {
  QcqpSolver solver{QcqpOptions()};
  double worst_violation = 0.0, worst_14 = 0.0;
  int relaxed = 0, clamped = 0;
  for (const QcqpState& st : testing::RandomStates(kNumStates, 101)) {
    QcqpSolution x;
    QcqpSummary sum;
    solver.Solve(st, &x, &sum);
    ASSERT_TRUE(sum.usable);
    ASSERT_EQ(sum.termination, QcqpTermination::kConverged);
    const QcqpProblem& P = solver.problem();
    worst_violation = std::max(worst_violation, P.MaxViolation(x));
    worst_14 = std::max(worst_14, std::fabs(x.t_ch * x.t_ch - x.t_sh * x.t_sh - 1.0));
    EXPECT_NEAR(x.T, P.t_e() + std::asinh(x.t_sh) / P.omega(), 1e-12);
    relaxed += sum.swing_velocity_relaxed;
    clamped += sum.elapsed_time_clamped;
    // sign of s_y by support leg
    if (st.support_leg == SupportLeg::kLeft) EXPECT_LT(x.s_y, 0.0); else EXPECT_GT(x.s_y, 0.0);
  }
  std::printf("measured max violation %.3g, max |t_ch^2 - t_sh^2 - 1| %.3g; relaxed %d, clamped %d of %d\n",
              worst_violation, worst_14, relaxed, clamped, kNumStates);
  // measured: violation 2.8e-14 (rounding of the swing-velocity bounds), (14) 2.8e-14; 10x
  EXPECT_LE(worst_violation, 3e-13);
  EXPECT_LT(worst_14, 3e-13);
  EXPECT_GT(relaxed, 0);  // the generator reaches these branches
  EXPECT_GT(clamped, 0);
}

TEST(QcqpRandomStates, ExactSatisfiesKktOfTheFixedDurationSubproblemAndIsLocallyOptimalInDuration) {
  QcqpSolver solver{QcqpOptions()};
  double worst_kkt = 0.0, worst_local = 0.0, worst_value_gap = 0.0;
  for (const QcqpState& st : testing::RandomStates(kNumStates, 102)) {
    QcqpSolution x;
    QcqpSummary sum;
    solver.Solve(st, &x, &sum);
    const QcqpProblem& P = solver.problem();
    const double u = x.delta_T * P.omega();
    const double s[2] = {x.s_x, x.s_y}, p[2] = {x.p_x, x.p_y};
    for (int i = 0; i < 2; ++i) {
      BoxQp2d qp;
      P.AxisQp(i, u, std::exp(u), &qp);
      const double g_s = qp.h_ss * s[i] + qp.h_sp * p[i] + qp.q_s;
      const double g_p = qp.h_sp * s[i] + qp.h_pp * p[i] + qp.q_p;
      const double scale = std::fabs(qp.q_s) + std::fabs(qp.q_p) + qp.h_ss + qp.h_pp;
      // active within 1e-12 m (u is recovered from delta_T, which moves the velocity bounds by rounding)
      auto residual = [](double g, double z, double lo, double hi) {
        if (hi - lo <= 1e-12) return 0.0;                // a fixed variable (dT = 0: s = swing foot)
        if (z <= lo + 1e-12) return std::max(0.0, -g);  // at a lower bound the gradient is >= 0
        if (z >= hi - 1e-12) return std::max(0.0, g);
        return std::fabs(g);
      };
      worst_kkt = std::max(worst_kkt, residual(g_s, s[i], qp.s_lo, qp.s_hi) / scale);
      worst_kkt = std::max(worst_kkt, residual(g_p, p[i], qp.p_lo, qp.p_hi) / scale);
    }
    // the value function (QcqpProblem::Value, the baseline-x86-64 build of the lane evaluator the search
    // runs, with AVX2 if GAITSYNTH_AVX2) against the cost on the full X (Objective), at the returned duration
    QcqpProblem::ValueAtU at;
    P.Value(u, std::exp(u), &at);
    worst_value_gap = std::max(worst_value_gap, std::fabs(at.value - sum.cost) / std::max(1.0, sum.cost));
    // 1-D: no better value at nearby feasible durations
    for (double du : {-1e-5, 1e-5, -1e-3, 1e-3}) {
      const double v = u + du;
      if (v < P.u_min() || v > P.u_max()) continue;
      QcqpProblem::ValueAtU val;
      P.Value(v, std::exp(v), &val);
      worst_local = std::max(worst_local, (sum.cost - val.value) / std::max(1.0, sum.cost));
    }
  }
  std::printf("measured KKT residual %.3g (relative), local improvement %.3g (relative), |V(u) - cost| %.3g\n",
              worst_kkt, worst_local, worst_value_gap);
  // measured KKT 3.6e-15, local improvement 0 (rounding, with sigma_b = 100 sigma_s); 10x
  EXPECT_LT(worst_kkt, 4e-14);
  EXPECT_LT(worst_local, 3e-15);
  // measured |V(u) - cost| 2.6e-14 (relative; the two-lane and scalar evaluators and Objective differ only
  // by rounding); 10x
  EXPECT_LT(worst_value_gap, 3e-13);
}

// Independent reference (qcqp_reference.h): 1001-point grid, golden section near the best grid minima;
// qcqp_dense_reference_test uses 4001 points refined around every grid-local minimum.
double ReferenceCost(const QcqpProblem& P) { return testing::Reference(P).GlobalMin(1001); }

void CompareWithSlsqpAndDenseGrid(bool warm, unsigned seed) {
  QcqpOptions eo, so;
  so.solver = QcqpSolverType::kSqp;
  eo.warm_start = so.warm_start = warm;
  QcqpSolver exact(eo), sqp(so);
  int exact_worse = 0, sqp_worse = 0, agree = 0, sqp_unusable = 0;
  double worst_excess = 0.0;
  const std::vector<QcqpState> states = testing::RandomStates(kNumStates, seed);
  for (std::size_t i = 0; i < states.size(); ++i) {
    QcqpState st = states[i];
    if (warm) {
      // warm start from the solution of the same state 0.05 s earlier (receding horizon)
      QcqpState prev = st;
      prev.t_e = std::max(0.0, st.t_e - 0.05);
      QcqpSolution xp;
      QcqpSummary sp;
      exact.ResetWarmStart();
      sqp.ResetWarmStart();
      exact.Solve(prev, &xp, &sp);
      sqp.Solve(prev, &xp, &sp);
    }
    QcqpSolution xe, xs;
    QcqpSummary se, ss;
    exact.Solve(st, &xe, &se);
    sqp.Solve(st, &xs, &ss);
    ASSERT_TRUE(se.usable);
    const double dense = ReferenceCost(exact.problem());
    const double tol = 1e-9 * std::max(1.0, std::fabs(se.cost));
    double ref = dense;
    if (ss.usable) ref = std::min(ref, ss.cost); else ++sqp_unusable;
    if (se.cost > ref + tol) ++exact_worse;
    worst_excess = std::max(worst_excess, (se.cost - ref) / std::max(1.0, se.cost));
    if (ss.usable && ss.cost > se.cost + 1e-6 * std::max(1.0, se.cost)) ++sqp_worse;
    if (ss.usable && std::fabs(ss.cost - se.cost) <= 1e-6 * std::max(1.0, se.cost)) ++agree;
  }
  std::printf("%s: exact worse than min(SLSQP, reference) %d, SLSQP worse by > 1e-6 %d, agree %d, SLSQP unusable %d "
              "of %d; max (exact - ref) / cost %.3g\n",
              warm ? "warm" : "cold", exact_worse, sqp_worse, agree, sqp_unusable, kNumStates, worst_excess);
  EXPECT_EQ(exact_worse, 0);
  EXPECT_GT(agree, kNumStates * 9 / 10);  // the two methods solve the same problem
}

TEST(QcqpRandomStates, ExactIsNeverWorseThanSlsqpOrAnIndependentReferenceCold) { CompareWithSlsqpAndDenseGrid(false, 103); }

TEST(QcqpRandomStates, ExactIsNeverWorseThanSlsqpOrAnIndependentReferenceWarm) { CompareWithSlsqpAndDenseGrid(true, 104); }

TEST(QcqpRandomStates, WholeBodyPresetAndLinearizedFormAlsoMatchTheIndependentReference) {
  for (int variant = 0; variant < 2; ++variant) {
    QcqpOptions o;
    if (variant == 0) o.weights = QcqpWeights::WholeBody();
    if (variant == 1) o.bilinear_form = BilinearForm::kLinearized;
    QcqpSolver exact(o);
    int worse = 0;
    for (const QcqpState& st : testing::RandomStates(1000, 105 + variant)) {
      QcqpSolution x;
      QcqpSummary s;
      exact.Solve(st, &x, &s);
      if (s.cost > ReferenceCost(exact.problem()) + 1e-9 * std::max(1.0, s.cost)) ++worse;
    }
    EXPECT_EQ(worse, 0) << "variant " << variant;
  }
}

}  // namespace
}  // namespace gaitsynth::qcqp
