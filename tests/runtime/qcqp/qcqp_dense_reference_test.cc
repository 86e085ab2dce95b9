// The exact method against a dense independent reference (qcqp_reference.h: 4001 points in u, golden
// section around EVERY grid-local minimum) on seeded random states with pushes up to 2 m/s, for the
// shipped weights (QcqpOptions() = artifacts/config/comanplus.pbtxt, Table IV lip column; checked by
// tests/runtime/config/planner_config_test) and the WholeBody preset, cold and warm started. It is the
// evidence behind the exact_grid_step comment in qcqp_options.h.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "gaitsynth/qcqp/qcqp_solver.h"
#include "runtime/qcqp/qcqp_reference.h"
#include "runtime/qcqp/qcqp_test_states.h"

namespace gaitsynth::qcqp {
namespace {

constexpr int kReferencePoints = 4001;
constexpr int kStates = 10000;

struct DenseResult {
  int states = 0, misses = 0, max_local_minima = 0, multi_minima_states = 0;
  double worst_excess = -INFINITY;  // max (exact - reference) / max(1, |exact|); < 0: exact better
};

// slack: an absolute allowance on top of the relative 1e-9 (the capture-aware mode's penalty of r's rounding)
// t_e_before_T_min (if > 0): every state's elapsed time is drawn uniformly from [T_min - t_e_before_T_min, T_min - 0.03 s]
DenseResult CompareWithDenseReference(const char* name, const QcqpOptions& o, int n, unsigned seed, double max_push,
                                      bool warm, double slack = 0.0, double t_e_before_T_min = 0.0) {
  QcqpSolver exact(o);
  DenseResult r;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> before(0.03, std::max(0.03, t_e_before_T_min));
  for (QcqpState st : testing::RandomStates(n, seed, max_push)) {
    if (t_e_before_T_min > 0.0) st.t_e = o.T_min - before(rng);
    QcqpSolution x;
    QcqpSummary s;
    exact.ResetWarmStart();
    if (warm) {  // warm start from the solution of the same state 0.05 s earlier (receding horizon)
      QcqpState prev = st;
      prev.t_e = std::max(0.0, st.t_e - 0.05);
      exact.Solve(prev, &x, &s);
    }
    exact.Solve(st, &x, &s);
    EXPECT_TRUE(s.usable);
    EXPECT_EQ(s.termination, QcqpTermination::kConverged);
    int minima = 0;
    const double ref = testing::Reference(exact.problem()).GlobalMin(kReferencePoints, true, 50, &minima);
    const double scale = std::max(1.0, std::fabs(s.cost));
    if (s.cost > ref + 1e-9 * scale + slack) {
      ++r.misses;
      const QcqpProblem& P = exact.problem();
      std::printf("miss: state %d, u in [%.6f, %.6f], exact u %.6f cost %.12g, reference %.12g\n", r.states,
                  P.u_min(), P.u_max(), x.delta_T * P.omega(), s.cost, ref);
    }
    r.worst_excess = std::max(r.worst_excess, (s.cost - ref - slack) / scale);
    r.max_local_minima = std::max(r.max_local_minima, minima);
    r.multi_minima_states += minima > 1;
    ++r.states;
  }
  std::printf("%s, push <= %.1f m/s, %s: %d states, exact worse than the reference (> 1e-9 rel.) %d, "
              "max (exact - ref) / cost %.3g; states with > 1 grid-local minimum %d, at most %d minima\n",
              name, max_push, warm ? "warm" : "cold", r.states, r.misses, r.worst_excess, r.multi_minima_states,
              r.max_local_minima);
  return r;
}

TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceForTheShippedWeightsUnderPushesUpTo2MetersPerSecond) {
  const DenseResult cold = CompareWithDenseReference("defaults", QcqpOptions(), kStates, 201, 2.0, false);
  const DenseResult warm = CompareWithDenseReference("defaults", QcqpOptions(), kStates, 202, 2.0, true);
  // measured: 0 misses on these states (also 0 offline on 3 x 100,000 and, with 16,001 reference points,
  // on 3 x 15,000); max (exact - ref) / cost <= 5.4e-14 over all those runs (rounding: the reference
  // evaluates Objective, the search the Laurent form); 10x
  EXPECT_EQ(cold.misses, 0);
  EXPECT_EQ(warm.misses, 0);
  EXPECT_LT(cold.worst_excess, 5e-13);
  EXPECT_LT(warm.worst_excess, 5e-13);
  EXPECT_GT(cold.multi_minima_states, 0);  // the generator reaches states with several local minima
}

TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceForTheWholeBodyPresetUnderPushesUpTo2MetersPerSecond) {
  QcqpOptions o;
  o.weights = QcqpWeights::WholeBody();
  // state 3536 of this set (u_min = 1.3e-5, t_e just below T_min) was missed by 8.7e-4 relative before
  // every u_min below one grid step got the geometric start points (exact_search.cc)
  const DenseResult cold = CompareWithDenseReference("WholeBody", o, kStates, 203, 2.0, false);
  EXPECT_EQ(cold.misses, 0);
  EXPECT_LT(cold.worst_excess, 5e-13);  // as above
  EXPECT_GT(cold.multi_minima_states, 0);
}

// The capture-aware mode (issue 15): the same 10,000 states per case, cold and warm, against the reference's
// enumeration of every face of the per-duration problem with the capture penalty (qcqp_reference.h); also with the
// Table IV whole-body column and with a DCM weight as small as the step's (the region's end line is then the
// per-duration optimum far more often). Under 2 m/s most states are outside the basin (the soft fallback), under
// 0.5 m/s most are not. Both sides evaluate the penalty sigma_cap dist(r) in Objective, where r's rounding (~1e-16 m
// of an offset xi_t E ~ 1 m) costs sigma_cap 1e-16: the comparison allows sigma_cap 1e-15 on top of 1e-9 relative.
// (One test per case, so that ctest runs them in parallel: together they take ~110 s in a Release build.)
QcqpOptions CaptureOptions() {
  QcqpOptions o;
  o.capture_constraint = true;
  return o;
}
double CaptureSlack(const QcqpOptions& o) { return o.capture_penalty * 1e-15; }
void ExpectNoMiss(const DenseResult& r) {
  EXPECT_EQ(r.misses, 0);
  // measured <= -2.5e-16 (never above the reference by more than the slack: the search evaluates each capture
  // kink itself, exact_search.cc); the mode-off tests' 5e-13
  EXPECT_LT(r.worst_excess, 5e-13);
}

TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceInTheCaptureAwareModeCold) {
  const QcqpOptions o = CaptureOptions();
  ExpectNoMiss(CompareWithDenseReference("capture", o, kStates, 211, 2.0, false, CaptureSlack(o)));
}

TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceInTheCaptureAwareModeWarm) {
  const QcqpOptions o = CaptureOptions();
  ExpectNoMiss(CompareWithDenseReference("capture", o, kStates, 212, 2.0, true, CaptureSlack(o)));
}

TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceInTheCaptureAwareModeWithTheWholeBodyPreset) {
  QcqpOptions wb = CaptureOptions();
  wb.weights = QcqpWeights::WholeBody();
  ExpectNoMiss(CompareWithDenseReference("capture, WholeBody", wb, kStates, 214, 2.0, false, CaptureSlack(wb)));
}

// The mode keeps the true dynamics in r also with the paper's linearized cost (qcqp_problem.h); there the optimum sits
// on the line r = r_b with s at a bound more often, where c - e1 p rounded an ulp inside the bound once (the line's
// multiplier then came from the wrong free direction, V' flipped sign between neighbouring u and the search closed on
// that fake kink: up to 0.86 % above the reference on 25 of 250,000 states; independent review, 2026-12-20)
TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceInTheCaptureAwareModeWithTheLinearizedForm) {
  QcqpOptions lin = CaptureOptions();
  lin.bilinear_form = BilinearForm::kLinearized;
  ExpectNoMiss(CompareWithDenseReference("capture, linearized", lin, kStates, 216, 2.0, false, CaptureSlack(lin)));
}

TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceInTheCaptureAwareModeWithSeveralLocalMinima) {
  const QcqpOptions o = CaptureOptions();
  const DenseResult mild = CompareWithDenseReference("capture", o, kStates, 213, 0.5, false, CaptureSlack(o));
  QcqpOptions weak = o;
  weak.weights.sigma_b_x = weak.weights.sigma_s_x, weak.weights.sigma_b_y = weak.weights.sigma_s_y;
  const DenseResult weak_dcm =
      CompareWithDenseReference("capture, sigma_b = sigma_s", weak, kStates, 215, 1.0, false, CaptureSlack(weak));
  ExpectNoMiss(mild);
  ExpectNoMiss(weak_dcm);
  // the generator reaches states with several local minima (under 2 m/s the penalty leaves one)
  EXPECT_GT(mild.multi_minima_states + weak_dcm.multi_minima_states, 0);
}

// A swing 30-150 ms before T_min starts the search at u_min = omega (T_min - t_e) in [0.1, 0.5): no longer a
// degenerate start (exact_search.cc, kDegenerateStart; before, every u_min below one grid step, ~0.47, got the
// geometric start points), with and without the capture-aware mode.
TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceWhenTheSearchStartsShortlyBeforeTMin) {
  const DenseResult plain = CompareWithDenseReference("30-150 ms before T_min", QcqpOptions(), 5000, 217, 2.0, false,
                                                      0.0, 0.15);
  const QcqpOptions o = CaptureOptions();
  const DenseResult capture =
      CompareWithDenseReference("capture, 30-150 ms before T_min", o, 5000, 218, 2.0, false, CaptureSlack(o), 0.15);
  EXPECT_EQ(plain.misses, 0);
  EXPECT_LT(plain.worst_excess, 5e-13);  // as above
  ExpectNoMiss(capture);
}

// A grid finer than one chunk of the search (64 points, exact_search.cc) carries the last point of a chunk over
// to the next and counts the kinks of later chunks against the budget: the same reference on such grids.
TEST(QcqpDenseReference, ExactMatchesTheDenseReferenceWhenTheGridSpansSeveralChunks) {
  QcqpOptions o;
  o.exact_grid_step = 0.01;
  o.exact_max_grid_points = 300;
  o.exact_max_evaluations = 600;
  const DenseResult cold = CompareWithDenseReference("fine grid", o, 2000, 205, 2.0, false);
  const DenseResult warm = CompareWithDenseReference("fine grid", o, 2000, 206, 2.0, true);
  int multi_chunk = 0;
  for (const QcqpState& st : testing::RandomStates(2000, 205, 2.0)) {
    QcqpProblem P;
    ASSERT_TRUE(P.Setup(o, st));
    multi_chunk += (P.u_max() - P.u_min()) / o.exact_grid_step + 1 > 64;
  }
  std::printf("states whose grid spans more than one chunk: %d of 2000\n", multi_chunk);
  EXPECT_GT(multi_chunk, 1000);
  EXPECT_EQ(cold.misses, 0);
  EXPECT_EQ(warm.misses, 0);
  EXPECT_LT(cold.worst_excess, 5e-13);  // as above
  EXPECT_LT(warm.worst_excess, 5e-13);
}

// Much slower swing-velocity limits than Table V and swing feet far off (limits often relaxed): a dip just
// after u_min can fall between two geometric start points at ratio 8 (found by an independent review: state
// 22578 of these, 0.26 % above the reference; SLSQP returns the same point). Denser start points (ratio 4,
// exact_start_ratio_log2 = 2) find it: the option's documented use, checked on the same states.
TEST(QcqpDenseReference, DenserStartPointsFindTheDipAfterUMinUnderSlowSwingVelocityLimits) {
  QcqpOptions o;
  o.sdot_x_min = -0.3, o.sdot_x_max = 0.4, o.sdot_y_min = -0.3, o.sdot_y_max = 0.3;
  std::mt19937_64 rng(304 * 7 + 1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<QcqpState> states = testing::RandomStates(30000, 304, 2.0);
  for (QcqpState& st : states) st.swing_x += 0.8 * (2 * U(rng) - 1), st.swing_y += 0.3 * (2 * U(rng) - 1);
  const auto misses = [&](int ratio_log2, int from, int to) {
    QcqpOptions q = o;
    q.exact_start_ratio_log2 = ratio_log2;
    QcqpSolver exact(q);
    int n = 0;
    for (int i = from; i < to; ++i) {
      QcqpSolution x;
      QcqpSummary s;
      exact.Solve(states[i], &x, &s);
      EXPECT_TRUE(s.usable);
      const double ref = testing::Reference(exact.problem()).GlobalMin(kReferencePoints, true, 50);
      n += s.cost > ref + 1e-9 * std::max(1.0, std::fabs(s.cost));
    }
    return n;
  };
  // the state of the review (index 22578 of these) and 2000 around it
  EXPECT_EQ(misses(3, 22578, 22579), 1);
  EXPECT_EQ(misses(2, 22578, 22579), 0);
  EXPECT_EQ(misses(2, 21000, 23000), 0);
}

}  // namespace
}  // namespace gaitsynth::qcqp
