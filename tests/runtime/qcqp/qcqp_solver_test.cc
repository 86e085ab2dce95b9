#include "gaitsynth/qcqp/qcqp_solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "gaitsynth/lip/lip_model.h"
#include "runtime/qcqp/qcqp_test_states.h"

namespace gaitsynth::qcqp {
namespace {

const double kOmega = lip::Omega(9.81, 0.89);
constexpr double kMass = 69.0;  // Sec. V

// The default gait (Sec. V: 0.1 m / 0.206 m / 0.7 s) pushed by (F_x, F_y) for 0.1 s from t_push,
// integrated exactly with the measured CoP at the foot centre; the state 0.1 s later.
QcqpState Pushed(SupportLeg leg, double t_push, double F_x, double F_y) {
  QcqpState st = testing::ReferenceState(leg, 0.1, 0.206, 0.7, t_push, kOmega);
  lip::LipState s{{st.c_x, st.cdot_x}, {st.c_y, st.cdot_y}};
  const lip::LipSegment push{0.1, 0.0, 0.0, F_x, F_y};
  s = lip::PropagatePiecewise(s, &push, 1, kOmega, kMass);
  const QcqpState later = testing::ReferenceState(leg, 0.1, 0.206, 0.7, t_push + 0.1, kOmega);
  st.t_e = later.t_e;
  st.swing_x = later.swing_x, st.swing_y = later.swing_y;
  st.c_x = s.x.c, st.cdot_x = s.x.cdot, st.c_y = s.y.c, st.cdot_y = s.y.cdot;
  return st;
}

QcqpSolution SolveWith(const QcqpOptions& o, const QcqpState& st, QcqpSummary* summary = nullptr) {
  QcqpSolver solver(o);
  QcqpSolution x;
  QcqpSummary s;
  solver.Solve(st, &x, &s);
  EXPECT_TRUE(s.usable) << ToString(s.termination);
  if (summary != nullptr) *summary = s;
  return x;
}

QcqpOptions Sqp() {
  QcqpOptions o;
  o.solver = QcqpSolverType::kSqp;
  return o;
}

TEST(QcqpSolver, ReferenceGaitIsAFixedPoint) {
  double worst_s = 0.0, worst_T = 0.0, worst_p = 0.0;
  for (const QcqpOptions& base : {QcqpOptions(), Sqp()}) {
    for (BilinearForm form : {BilinearForm::kTrue, BilinearForm::kLinearized}) {
      for (SupportLeg leg : {SupportLeg::kLeft, SupportLeg::kRight}) {
        for (double t_e : {0.0, 0.1, 0.25, 0.4, 0.55, 0.65}) {
          QcqpOptions o = base;
          o.bilinear_form = form;
          const QcqpState st = testing::ReferenceState(leg, 0.1, 0.206, 0.7, t_e, kOmega);
          QcqpSummary sum;
          const QcqpSolution x = SolveWith(o, st, &sum);
          worst_s = std::max({worst_s, std::fabs(x.s_x - 0.1), std::fabs(x.s_y - st.s_y_ref)});
          worst_T = std::max(worst_T, std::fabs(x.T - 0.7));
          worst_p = std::max({worst_p, std::fabs(x.p_x), std::fabs(x.p_y)});
          EXPECT_EQ(sum.active_constraints, 0u);
        }
      }
    }
  }
  std::printf("measured fixed-point deviation: s %.3g m, T %.3g s, p %.3g m\n", worst_s, worst_T, worst_p);
  // measured s 3.8e-14 m, T 3.5e-13 s, p 8.3e-13 m over both solvers and forms (sigma_b = 100
  // sigma_s scales the cost by ~1e2, and with it the rounding); 10x margins
  EXPECT_LT(worst_s, 4e-13);
  EXPECT_LT(worst_T, 4e-12);
  EXPECT_LT(worst_p, 9e-12);
}

TEST(QcqpSolver, StepDoesNotEngageWithThePrintedCostAlone) {
  // issue 3: with Table IV's weights and no coupling term the step stays at its reference
  QcqpOptions o;
  o.weights.sigma_b_x = 0.0;
  o.weights.sigma_b_y = 0.0;
  const QcqpSolution x = SolveWith(o, Pushed(SupportLeg::kLeft, 0.0, 300.0, 225.0));
  EXPECT_NEAR(x.s_x, 0.1, 1e-6);
  EXPECT_NEAR(x.s_y, -0.206, 1e-6);
}

TEST(QcqpSolver, QcqpLengthensStepAfterForwardPush) {
  // Sec. V.A: 300 N forward + 225 N leftward for 0.1 s at the start of a left-support step
  for (const QcqpOptions& o : {QcqpOptions(), Sqp()}) {
    QcqpSummary sum;
    const QcqpSolution x = SolveWith(o, Pushed(SupportLeg::kLeft, 0.0, 300.0, 225.0), &sum);
    EXPECT_NEAR(x.s_x, 0.2, 1e-9);              // paper: 0.1 -> 0.2 m
    EXPECT_TRUE(sum.active_constraints & kStepXMax);
    EXPECT_NEAR(x.s_y, -0.11, 1e-9);            // paper: 0.206 -> 0.11 m (left support)
    EXPECT_TRUE(sum.active_constraints & kStepYInner);
    EXPECT_LT(x.T, 0.7 - 0.05);                 // paper: 0.674 s
    EXPECT_NEAR(x.p_x, 0.07, 1e-9);             // CoP to the front edge ...
    EXPECT_NEAR(x.p_y, 0.05, 1e-9);             // ... and to the left: toward the push
  }
}

TEST(QcqpSolver, QcqpShortensStepAfterBackwardPush) {
  // Sec. V.A: 300 N backward + 225 N rightward for 0.1 s at 0.3 s of a right-support step
  const QcqpSolution x = SolveWith(QcqpOptions(), Pushed(SupportLeg::kRight, 0.3, -300.0, -225.0));
  EXPECT_LT(x.s_x, 0.1 - 0.05);  // paper: 0.065 m
  EXPECT_LT(x.s_y, 0.206);       // paper: 0.156 m (push toward the right support foot)
  EXPECT_LT(x.p_x, 0.0);         // CoP toward the push
  EXPECT_LT(x.p_y, 0.0);
  const QcqpSolution pure = SolveWith(QcqpOptions(), Pushed(SupportLeg::kLeft, 0.0, -300.0, 0.0));
  EXPECT_LT(pure.s_x, 0.05);
  EXPECT_NEAR(pure.p_x, -0.03, 1e-9);
}

TEST(QcqpSolver, QcqpNarrowsWidthAfterLateralPushTowardSupportFoot) {
  const QcqpSolution l = SolveWith(QcqpOptions(), Pushed(SupportLeg::kLeft, 0.0, 0.0, 225.0));
  EXPECT_GT(l.s_y, -0.206 + 0.05);  // |s_y| smaller
  EXPECT_GT(l.p_y, 0.0);
  const QcqpSolution r = SolveWith(QcqpOptions(), Pushed(SupportLeg::kRight, 0.0, 0.0, -225.0));
  EXPECT_LT(r.s_y, 0.206 - 0.05);
  EXPECT_LT(r.p_y, 0.0);
}

TEST(QcqpSolver, QcqpWidensWidthAfterLateralPushTowardSwingSide) {
  const QcqpSolution l = SolveWith(QcqpOptions(), Pushed(SupportLeg::kLeft, 0.0, 0.0, -225.0));
  EXPECT_LT(l.s_y, -0.206 - 0.03);  // |s_y| larger
  EXPECT_LT(l.p_y, 0.0);
  const QcqpSolution r = SolveWith(QcqpOptions(), Pushed(SupportLeg::kRight, 0.0, 0.0, 225.0));
  EXPECT_GT(r.s_y, 0.206 + 0.03);
  EXPECT_GT(r.p_y, 0.0);
}

TEST(QcqpSolver, QcqpShortensDurationUnderLargePushes) {
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * M_PI * k / 8.0;
    const double F = 0.5 * kMass / 0.1;  // 0.5 m/s
    const QcqpSolution x = SolveWith(QcqpOptions(), Pushed(SupportLeg::kLeft, 0.0, F * std::cos(a), F * std::sin(a)));
    EXPECT_LT(x.T, 0.7 - 0.02) << "push direction " << k;
  }
}

TEST(QcqpSolver, StepLengthGrowsMonotonicallyWithForwardPush) {
  double last = -1.0;
  for (double F = 0.0; F <= 400.0; F += 25.0) {
    const QcqpSolution x = SolveWith(QcqpOptions(), Pushed(SupportLeg::kLeft, 0.0, F, 0.0));
    EXPECT_GE(x.s_x, last - 1e-12) << "F = " << F;
    last = x.s_x;
  }
  EXPECT_NEAR(last, 0.2, 1e-12);
}

TEST(QcqpSolver, LinearizedFormPutsTheCopBehindAfterAForwardPushTheTrueFormInFront) {
  // issue 3: on the paper's weights one linearized solve gives p_x = -0.03, the true form +0.07
  for (double sigma_b_scale : {0.0, 1.0}) {
    QcqpOptions tru;
    tru.weights.sigma_b_x *= sigma_b_scale;
    tru.weights.sigma_b_y *= sigma_b_scale;
    QcqpOptions lin = tru;
    lin.bilinear_form = BilinearForm::kLinearized;
    const QcqpState st = Pushed(SupportLeg::kLeft, 0.0, 300.0, 225.0);
    EXPECT_NEAR(SolveWith(tru, st).p_x, 0.07, 1e-9);
    EXPECT_NEAR(SolveWith(lin, st).p_x, -0.03, 1e-9);
  }
}

TEST(QcqpSolver, NonFiniteStateGetsStatusAndReferenceFallback) {
  QcqpSolver solver{QcqpOptions()};
  QcqpState st = Pushed(SupportLeg::kLeft, 0.0, 300.0, 0.0);
  st.cdot_x = NAN;
  QcqpSolution x;
  QcqpSummary sum;
  solver.Solve(st, &x, &sum);
  EXPECT_EQ(sum.termination, QcqpTermination::kInvalidState);
  EXPECT_FALSE(sum.usable);
  EXPECT_EQ(sum.fallback, QcqpFallback::kReference);
  EXPECT_EQ(x.s_x, 0.1);
  EXPECT_EQ(x.s_y, -0.206);
  EXPECT_EQ(x.p_x, 0.0);
  EXPECT_EQ(x.T, 0.7);
  EXPECT_NEAR(x.t_ch * x.t_ch - x.t_sh * x.t_sh, 1.0, 1e-12);  // Eq. (14)
}

TEST(QcqpSolver, InvalidStateAfterAGoodSolveFallsBackToThePreviousSolution) {
  QcqpSolver solver{QcqpOptions()};
  QcqpState st = Pushed(SupportLeg::kLeft, 0.0, 300.0, 225.0);
  QcqpSolution good, x;
  QcqpSummary sum;
  solver.Solve(st, &good, &sum);
  ASSERT_TRUE(sum.usable);
  st.t_e += 0.05;
  st.c_x = INFINITY;
  solver.Solve(st, &x, &sum);
  EXPECT_EQ(sum.termination, QcqpTermination::kInvalidState);
  EXPECT_EQ(sum.fallback, QcqpFallback::kPrevious);
  EXPECT_EQ(x.s_x, good.s_x);
  EXPECT_EQ(x.s_y, good.s_y);
  EXPECT_EQ(x.T, good.T);
  // and the absurd-state rules
  for (int k = 0; k < 3; ++k) {
    QcqpState bad = Pushed(SupportLeg::kLeft, 0.0, 0.0, 0.0);
    if (k == 0) bad.c_y = 2.5;
    if (k == 1) bad.cdot_x = 12.0;
    if (k == 2) bad.t_e = -0.1;
    solver.Solve(bad, &x, &sum);
    EXPECT_EQ(sum.termination, QcqpTermination::kInvalidState) << k;
    EXPECT_TRUE(std::isfinite(x.s_x + x.s_y + x.p_x + x.p_y + x.T + x.t_ch + x.t_sh));
  }
}

TEST(QcqpSolver, ElapsedTimePastTmaxClampsAndLandsNow) {
  QcqpState st = testing::ReferenceState(SupportLeg::kLeft, 0.1, 0.206, 0.7, 1.4, kOmega);
  st.swing_x = 0.12;
  st.swing_y = -0.2;
  QcqpSummary sum;
  const QcqpSolution x = SolveWith(QcqpOptions(), st, &sum);
  EXPECT_TRUE(sum.elapsed_time_clamped);
  EXPECT_EQ(x.T, 1.2);
  EXPECT_EQ(x.delta_T, 0.0);
  EXPECT_EQ(x.t_ch, 1.0);
  EXPECT_EQ(x.t_sh, 0.0);
  EXPECT_NEAR(x.s_x, 0.12, 1e-15);  // no time left: the foot lands where it is
  EXPECT_NEAR(x.s_y, -0.2, 1e-15);
}

TEST(QcqpSolver, SwingVelocityLimitsAreRelaxedOnlyWhenNoDurationSatisfiesThem) {
  // swing foot 1 m behind with at most 0.3 s left: at 1.5 m/s it cannot reach s_x >= -0.05
  QcqpState st = testing::ReferenceState(SupportLeg::kLeft, 0.1, 0.206, 0.7, 0.9, kOmega);
  st.swing_x = -1.0;
  QcqpSummary sum;
  const QcqpSolution x = SolveWith(QcqpOptions(), st, &sum);
  EXPECT_TRUE(sum.swing_velocity_relaxed);
  EXPECT_GE(x.s_x, -0.05);
  // 0.3 m behind: reachable, so the limits hold
  st.swing_x = -0.3;
  const QcqpSolution y = SolveWith(QcqpOptions(), st, &sum);
  EXPECT_FALSE(sum.swing_velocity_relaxed);
  EXPECT_LE(y.s_x - st.swing_x, 1.5 * y.delta_T + 1e-12);
}

TEST(QcqpSolver, BudgetLimitedSqpStillReturnsAFeasibleOutput) {
  QcqpOptions o = Sqp();
  o.sqp_max_evaluations = 2;
  QcqpSolver solver(o);
  QcqpSolution x;
  QcqpSummary sum;
  solver.Solve(Pushed(SupportLeg::kLeft, 0.0, 300.0, 225.0), &x, &sum);
  EXPECT_TRUE(sum.termination == QcqpTermination::kMaxIterations || !sum.usable) << ToString(sum.termination);
  EXPECT_LE(sum.max_constraint_violation, o.sqp_feasibility_tolerance);
  EXPECT_LE(sum.iterations, 2);
}

// A budget reached exactly, with the search done, is not reported as exhausted; one evaluation less is.
// exact_max_grid_points = 3 (a coarser grid than the default step's 9 points) allows budgets down to 19.
TEST(QcqpSolver, ExactBudgetReachedExactlyIsConvergedAndOneLessIsMaxIterations) {
  QcqpOptions base;
  // the coarsest grid allowed, so that the smallest budget allowed (grid + 16) is reached by enough states
  base.exact_max_grid_points = 3;
  base.warm_start = false;
  const int min_budget = base.exact_max_grid_points + 16;
  int exact_hits = 0, cuts = 0;
  for (const QcqpState& st : testing::RandomStates(240000, 111, 2.0)) {
    QcqpSolution x;
    QcqpSummary s;
    QcqpSolver free_solver(base);
    free_solver.Solve(st, &x, &s);
    ASSERT_EQ(s.termination, QcqpTermination::kConverged);
    const int n = s.iterations;  // evaluations of V the unconstrained search used
    if (n < min_budget) continue;
    QcqpOptions o = base;
    o.exact_max_evaluations = n;
    QcqpSolver exact_budget(o);
    QcqpSolution y;
    QcqpSummary t;
    exact_budget.Solve(st, &y, &t);
    EXPECT_EQ(t.termination, QcqpTermination::kConverged);
    EXPECT_EQ(t.iterations, n);
    EXPECT_EQ(t.cost, s.cost);  // the same search, evaluation for evaluation
    ++exact_hits;
    if (n - 1 < min_budget) continue;
    o.exact_max_evaluations = n - 1;
    QcqpSolver short_budget(o);
    short_budget.Solve(st, &y, &t);
    EXPECT_EQ(t.termination, QcqpTermination::kMaxIterations);
    EXPECT_LE(t.iterations, n - 1);
    ++cuts;
  }
  std::printf("budget = evaluations used: %d states, budget one less: %d\n", exact_hits, cuts);
  // the generator reaches budgets >= 19 often enough to test both ways (240,000 states: 83 and 36; 80,000 gave 103
  // and 61 before a refined minimum stopped counting as the end of a new bracket, 31 and 14 after; with a grid of
  // 9 points no state needs the 25 evaluations that budget would allow since the Newton refinement takes Newton
  // steps after a bisection and kinks carry their one-sided slopes)
  EXPECT_GT(exact_hits, 30);
  EXPECT_GT(cuts, 30);
}

TEST(QcqpSolver, SummaryNamesTheActiveConstraints) {
  QcqpSummary sum;
  SolveWith(QcqpOptions(), Pushed(SupportLeg::kLeft, 0.0, 300.0, 225.0), &sum);
  // the push needs the longest, narrowest, quickest step with the CoP in the front outer corner
  EXPECT_EQ(sum.active_constraints, kStepXMax | kStepYInner | kDurationMin | kCopXMax | kCopYMax);
  EXPECT_STREQ(QcqpConstraintName(kStepXMax), "step_x_max");
  EXPECT_STREQ(QcqpConstraintName(kCopYMax), "cop_y_max");
  EXPECT_STREQ(ToString(sum.termination), "converged");
}

}  // namespace
}  // namespace gaitsynth::qcqp

namespace gaitsynth::qcqp {
namespace {

// The one-step DCM preview (qcqp_problem.h): with the CoP pinned at the foot centre and the duration fixed,
// the chosen step must bring the DCM back onto the plan by the end of the NEXT step. Checked independently
// by propagating the LIP over this step and the next one (CoP at the new foot, duration T_ref).
TEST(QcqpSolver, DcmPreviewPlacesTheStepSoThatTheNextTouchdownIsBackOnThePlan) {
  const double omega = lip::Omega(9.81, 0.89);
  for (const bool preview : {true, false}) {
    QcqpOptions o;
    o.dcm_preview = preview;
    o.p_x_min = -1e-9, o.p_x_max = 1e-9;  // stepping only
    o.T_min = 0.7 - 1e-9, o.T_max = 0.7 + 1e-9;  // duration fixed at T_ref
    o.s_x_min = -1.0, o.s_x_max = 1.0;  // no step bound active
    o.sdot_x_min = -100.0, o.sdot_x_max = 100.0;
    QcqpSolver solver(o);
    // on the reference at t_e = 0.2 s of a left-support step, pushed forward by 0.05 m/s
    QcqpState st = testing::ReferenceState(SupportLeg::kLeft, 0.1, 0.206, 0.7, 0.2, omega);
    st.cdot_x += 0.05;
    QcqpSolution x;
    QcqpSummary sum;
    solver.Solve(st, &x, &sum);
    ASSERT_TRUE(sum.usable);
    // this step to touchdown, then the next step with the CoP at the new foot (x = s_x)
    const lip::LipAxisState touchdown = lip::PropagateAxis({st.c_x, st.cdot_x}, x.p_x, omega, x.T - st.t_e);
    const lip::LipAxisState next = lip::PropagateAxis(touchdown, x.s_x, omega, 0.7);
    // the plan: feet at 0, 0.1, 0.2 with the periodic gait's DCM offset b = s/(e^{omega T} - 1) at touchdown
    const double b = 0.1 / (std::exp(omega * 0.7) - 1.0);
    const double err_next = lip::Dcm(next, omega) - (0.2 + b);
    const double err_now = lip::Dcm(touchdown, omega) - (0.1 + b);
    std::printf("preview %d: s_x %.4f, DCM error at touchdown %.4f m, at the next touchdown %.4f m\n", preview,
                x.s_x, err_now, err_next);
    EXPECT_GT(err_now, 0.01);  // the push does matter
    if (preview) {
      // closed form: the step leaves delta = sigma_s / (sigma_s + sigma_b kappa^2) of the deadbeat correction
      // undone, which grows by E = e^{omega T} during the next step: err_next = delta E err_now (12.4 % here,
      // against 109 % without the preview); measured 0.00982 m against 0.00982 m predicted
      const double E = std::exp(omega * 0.7), kappa = 1.0 - 1.0 / E;
      const double delta = o.weights.sigma_s_x / (o.weights.sigma_s_x + o.weights.sigma_b_x * kappa * kappa);
      EXPECT_NEAR(err_next, delta * E * err_now, 1e-2 * delta * E * err_now);
      EXPECT_LT(std::abs(err_next), 0.2 * err_now);
    } else {
      // without the preview the step only cancels the touchdown offset error and the rest grows by e^{omega T}
      EXPECT_GT(std::abs(err_next), 0.1 * err_now);
    }
  }
}

}  // namespace
}  // namespace gaitsynth::qcqp
