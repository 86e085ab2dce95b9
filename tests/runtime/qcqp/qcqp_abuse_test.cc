// Issue 6, "optimizer under abuse": 10^5 seeded random states with extreme velocities, elapsed time past
// T_max, CoP outside the foot, NaN and Inf inputs, absurd values and contradictory step boxes, and solvers
// built (without throwing) from contradictory configs. Every call must return within its evaluation
// budget, with finite outputs inside the bounds and a status that says what happened; no allocation on
// the exact path (testing/allocation_counter.h), none on the rejection paths of SLSQP.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "gaitsynth/core/error.h"
#include "gaitsynth/qcqp/qcqp_solver.h"
#include "runtime/qcqp/qcqp_test_states.h"
#include "testing/allocation_counter.h"

namespace gaitsynth::qcqp {
namespace {

using gaitsynth::testing::AllocationsDuring;

constexpr int kNumStates = 100000;

struct AbuseCase {
  QcqpState state;
  bool valid = true;  // the generator's own verdict: the solver must accept it (false: kInvalidState)
  int kind = 0;
};

// Mutations of seeded random states (qcqp_test_states.h); `valid` follows the documented rules of
// QcqpProblem::Setup (finite; |c| <= 2 m, |cdot| <= 10 m/s, |p| <= 1 m, |swing|, |s_ref|, |s_nom| <= 2 m;
// t_e >= 0; 0 < T_ref <= 10 T_max; a step box with lo <= hi).
std::vector<AbuseCase> AbuseCases(int n, unsigned seed) {
  const std::vector<QcqpState> base = testing::RandomStates(n, seed);
  std::mt19937_64 rng(seed + 1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto sym = [&](double a) { return a * (2.0 * U(rng) - 1.0); };
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), INFINITY, -INFINITY};
  std::vector<AbuseCase> out(n);
  for (int i = 0; i < n; ++i) {
    AbuseCase& c = out[i];
    c.state = base[i];
    QcqpState& s = c.state;
    c.kind = static_cast<int>(U(rng) * 10.0);
    switch (c.kind) {
      case 0: break;  // as generated
      case 1:         // extreme but valid CoM velocities
        s.cdot_x = sym(9.99), s.cdot_y = sym(9.99);
        break;
      case 2:  // elapsed time past T_max, up to 100 s
        s.t_e = 1.2 + 100.0 * U(rng) * U(rng);
        break;
      case 3:  // CoP outside the foot (valid magnitudes)
        s.p_x = sym(0.99), s.p_y = sym(0.99);
        break;
      case 4: {  // NaN or +-Inf in one input
        double* fields[] = {&s.t_e, &s.c_x, &s.c_y, &s.cdot_x, &s.cdot_y, &s.p_x, &s.p_y, &s.swing_x,
                            &s.swing_y, &s.s_x_ref, &s.s_y_ref, &s.T_ref, &s.s_x_nom, &s.s_y_nom};
        const int f = static_cast<int>(U(rng) * 14.0);
        const double v = bad[static_cast<int>(U(rng) * 3.0)];
        *fields[f] = v;
        c.valid = f >= 12 && std::isnan(v);  // NaN nominal step = "none"
        break;
      }
      case 5: {  // absurd values
        const int f = static_cast<int>(U(rng) * 7.0);
        if (f == 0) s.cdot_x = (U(rng) < 0.5 ? -1.0 : 1.0) * (10.0 + 1e6 * U(rng));
        if (f == 1) s.c_y = (U(rng) < 0.5 ? -1.0 : 1.0) * (2.0 + 1e3 * U(rng));
        if (f == 2) s.t_e = -1e-9 - 10.0 * U(rng);
        if (f == 3) s.T_ref = U(rng) < 0.5 ? -U(rng) : 12.0 + 1e300 * U(rng);
        if (f == 4) s.p_x = 1.0 + 1e3 * U(rng);
        if (f == 5) s.swing_y = -2.0 - 1e9 * U(rng);
        if (f == 6) s.s_x_ref = 1e300;
        c.valid = false;
        break;
      }
      case 6: {  // a step box: valid (possibly outside the step bounds) or contradictory
        s.step_box = true;
        s.s_x_lo = sym(0.5), s.s_x_hi = s.s_x_lo + sym(0.3);
        s.s_y_lo = sym(0.5), s.s_y_hi = s.s_y_lo + sym(0.3);
        c.valid = s.s_x_lo <= s.s_x_hi && s.s_y_lo <= s.s_y_hi;
        break;
      }
      case 7:  // the swing foot far away
        s.swing_x = sym(1.99), s.swing_y = sym(1.99);
        break;
      default:  // everything at once, still valid
        s.cdot_x = sym(9.99), s.cdot_y = sym(9.99);
        s.t_e = 2.0 * U(rng);
        s.p_x = sym(0.99), s.p_y = sym(0.99);
        s.c_x = sym(1.99), s.c_y = sym(1.99);
        break;
    }
  }
  return out;
}

// What one call returned, recorded without allocating.
struct Record {
  QcqpSolution x;
  QcqpSummary sum;
};

// Output checks against bounds `o` (the solver's safe_bounds()): finite, inside the static bounds and
// a usable step box, T in [T_min, T_max], delta_T >= 0, eq. (14). Returns the number of failures.
int CheckOutput(const QcqpOptions& o, const QcqpState& st, const Record& r) {
  const QcqpSolution& x = r.x;
  int fail = 0;
  const double tol = 1e-12;
  const double v[] = {x.s_x, x.s_y, x.t_ch, x.t_sh, x.p_x, x.p_y, x.T, x.delta_T};
  for (double e : v) fail += !std::isfinite(e);
  const bool left = st.support_leg == SupportLeg::kLeft;
  double sx_lo = o.s_x_min, sx_hi = o.s_x_max;
  double sy_lo = left ? -o.s_y_abs_max : o.s_y_abs_min, sy_hi = left ? -o.s_y_abs_min : o.s_y_abs_max;
  const bool mirror = !left && o.mirror_p_y_for_right_support;
  const double py_lo = mirror ? -o.p_y_max : o.p_y_min, py_hi = mirror ? -o.p_y_min : o.p_y_max;
  if (st.step_box && st.s_x_lo <= st.s_x_hi && st.s_y_lo <= st.s_y_hi) {
    sx_lo = std::clamp(st.s_x_lo, o.s_x_min, o.s_x_max), sx_hi = std::clamp(st.s_x_hi, o.s_x_min, o.s_x_max);
    const double a = sy_lo, b = sy_hi;
    sy_lo = std::clamp(st.s_y_lo, a, b), sy_hi = std::clamp(st.s_y_hi, a, b);
  }
  fail += !(x.s_x >= sx_lo - tol && x.s_x <= sx_hi + tol);
  fail += !(x.s_y >= sy_lo - tol && x.s_y <= sy_hi + tol);
  fail += !(x.p_x >= o.p_x_min - tol && x.p_x <= o.p_x_max + tol);  // Eq. (15)
  fail += !(x.p_y >= py_lo - tol && x.p_y <= py_hi + tol);
  fail += !(x.T >= o.T_min - tol && x.T <= o.T_max + tol);  // Eq. (13)
  fail += !(x.delta_T >= 0.0 && x.delta_T <= o.T_max + tol);
  fail += !(std::fabs(x.t_ch * x.t_ch - x.t_sh * x.t_sh - 1.0) <= 1e-9);  // Eq. (14)
  return fail;
}

bool IsUsableTermination(QcqpTermination t) {
  return t == QcqpTermination::kConverged || t == QcqpTermination::kMaxIterations ||
         t == QcqpTermination::kTimeLimit;
}

// Runs every case through `solver`, returns the records; *allocations counts the allocations.
std::vector<Record> RunAll(QcqpSolver* solver, const std::vector<AbuseCase>& cases, long* allocations) {
  std::vector<Record> rec(cases.size());
  *allocations = AllocationsDuring([&] {
    for (std::size_t i = 0; i < cases.size(); ++i) solver->Solve(cases[i].state, &rec[i].x, &rec[i].sum);
  });
  return rec;
}

void CheckAll(const QcqpSolver& solver, const std::vector<AbuseCase>& cases, const std::vector<Record>& rec,
              int budget, int* converged, int* fallbacks) {
  int output_failures = 0, status_failures = 0, budget_failures = 0, rejected = 0;
  *converged = *fallbacks = 0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const QcqpSummary& s = rec[i].sum;
    output_failures += CheckOutput(solver.safe_bounds(), cases[i].state, rec[i]);
    budget_failures += s.iterations > budget;
    // the status says what happened: a rejected state is reported as such, an accepted one is solved or
    // falls back with a solver status; usable <=> no fallback <=> a solver termination
    const bool usable_status = IsUsableTermination(s.termination);
    status_failures += s.usable != usable_status;
    status_failures += s.usable != (s.fallback == QcqpFallback::kNone);
    status_failures += std::string(ToString(s.termination)) == "unknown";
    if (!cases[i].valid) {
      status_failures += s.termination != QcqpTermination::kInvalidState;
      ++rejected;
    } else {
      status_failures += s.termination == QcqpTermination::kInvalidState;
      // elapsed time past T_max is reported (and the step lands now)
      status_failures += s.elapsed_time_clamped != (cases[i].state.t_e > solver.options().T_max);
      if (s.usable) {
        ++*converged;
        status_failures += !(s.max_constraint_violation <= solver.options().sqp_feasibility_tolerance);
      } else {
        ++*fallbacks;
      }
    }
  }
  std::printf("%s: %zu calls, %d rejected states, %d solved, %d solver fallbacks\n", ToString(solver.options().solver),
              cases.size(), rejected, *converged, *fallbacks);
  EXPECT_EQ(output_failures, 0);
  EXPECT_EQ(status_failures, 0);
  EXPECT_EQ(budget_failures, 0);
  EXPECT_GT(rejected, static_cast<int>(cases.size() / 10));  // the generator reaches the rejection paths
}

TEST(QcqpAbuse, ExactSolverReturnsFiniteBoundedOutputsAndAStatusForEveryAbusiveStateWithoutAllocating) {
  const std::vector<AbuseCase> cases = AbuseCases(kNumStates, 601);
  QcqpSolver solver{QcqpOptions()};
  long allocations = -1;
  const std::vector<Record> rec = RunAll(&solver, cases, &allocations);
  EXPECT_EQ(allocations, 0);
  int converged, fallbacks;
  CheckAll(solver, cases, rec, solver.options().exact_max_evaluations, &converged, &fallbacks);
  // every accepted state is solved to the global optimum by the exact method
  EXPECT_EQ(fallbacks, 0);
  int max_iterations = 0;
  for (const Record& r : rec) max_iterations += r.sum.termination == QcqpTermination::kMaxIterations;
  EXPECT_EQ(max_iterations, 0);
}

TEST(QcqpAbuse, ExactSolverWithATinyBudgetStopsAtTheBudgetAndSaysSo) {
  QcqpOptions o;
  o.exact_max_grid_points = 3;
  o.exact_max_evaluations = 19;  // the smallest allowed: grid + 16
  QcqpSolver solver(o);
  const std::vector<AbuseCase> cases = AbuseCases(20000, 602);
  long allocations = -1;
  const std::vector<Record> rec = RunAll(&solver, cases, &allocations);
  EXPECT_EQ(allocations, 0);
  int converged, fallbacks;
  CheckAll(solver, cases, rec, o.exact_max_evaluations, &converged, &fallbacks);
  int max_iterations = 0;
  for (const Record& r : rec) max_iterations += r.sum.termination == QcqpTermination::kMaxIterations;
  std::printf("budget-limited exact solves: %d\n", max_iterations);
  EXPECT_GT(max_iterations, 0);  // the budget does bind
}

TEST(QcqpAbuse, SlsqpReturnsFiniteBoundedOutputsAndAStatusForEveryAbusiveState) {
  // all 10^5 states (measured ~3-10 s on this machine, SLSQP being ~15-30 us a solve); NLopt allocates
  // SLSQP's work array in every nlopt_optimize call (sqp_workspace.h), so only the rejection paths are
  // asserted allocation-free
  QcqpOptions o;
  o.solver = QcqpSolverType::kSqp;
  QcqpSolver solver(o);
  const std::vector<AbuseCase> cases = AbuseCases(kNumStates, 603);
  long allocations = -1;
  const std::vector<Record> rec = RunAll(&solver, cases, &allocations);
  int converged, fallbacks;
  CheckAll(solver, cases, rec, o.sqp_max_evaluations, &converged, &fallbacks);
  std::printf("SLSQP: %ld allocations in %d accepted solves\n", allocations, converged + fallbacks);
  EXPECT_GT(converged, (converged + fallbacks) * 9 / 10);
  std::vector<AbuseCase> rejected;
  for (const AbuseCase& c : cases) {
    if (!c.valid) rejected.push_back(c);
  }
  QcqpSolver fresh(o);
  const std::vector<Record> rec2 = RunAll(&fresh, rejected, &allocations);
  EXPECT_EQ(allocations, 0);
  for (const Record& r : rec2) ASSERT_EQ(r.sum.termination, QcqpTermination::kInvalidState);
}

// Contradictory or broken configs: the non-throwing constructor builds a solver that reports
// kInvalidOptions on every call, with finite outputs inside the sanitized bounds.
std::vector<QcqpOptions> BrokenOptions() {
  std::vector<QcqpOptions> out;
  for (int k = 0; k < 12; ++k) {
    QcqpOptions o;
    if (k == 0) o.s_x_min = 0.3;  // > s_x_max
    if (k == 1) o.s_y_abs_min = 0.3, o.s_y_abs_max = 0.1;
    if (k == 2) o.T_min = 1.5;  // > T_max
    if (k == 3) o.p_x_min = 0.1, o.p_x_max = -0.1;
    if (k == 4) o.p_y_max = NAN;
    if (k == 5) o.weights.sigma_p_x = -1.0;
    if (k == 6) o.z_c = 0.0;
    if (k == 7) o.g = INFINITY, o.T_max = -1.0;
    if (k == 8) o.exact_grid_step = 0.0;
    if (k == 9) o.sdot_x_max = -0.5;
    if (k == 10) o.exact_max_evaluations = 10;  // below the grid
    if (k == 11) o.exact_start_ratio_log2 = 0;  // no geometric start points
    out.push_back(o);
  }
  return out;
}

TEST(QcqpAbuse, ContradictoryConfigsGiveInvalidOptionsAndSafeOutputsWithoutThrowing) {
  const std::vector<AbuseCase> cases = AbuseCases(2000, 604);
  const std::vector<QcqpOptions> broken = BrokenOptions();
  for (std::size_t k = 0; k < broken.size(); ++k) {
    for (QcqpSolverType type : {QcqpSolverType::kExact, QcqpSolverType::kSqp}) {
      QcqpOptions o = broken[k];
      o.solver = type;
      EXPECT_THROW(QcqpSolver{o}, Error) << k;  // the throwing constructor is unchanged
      QcqpSolver solver(o, std::nothrow);
      EXPECT_FALSE(solver.options_valid()) << k;
      EXPECT_NE(solver.options_error().find("QcqpOptions."), std::string::npos) << solver.options_error();
      const QcqpOptions& b = solver.safe_bounds();  // every bound pair ordered and finite
      EXPECT_TRUE(b.s_x_min < b.s_x_max && b.s_y_abs_min < b.s_y_abs_max && b.T_min < b.T_max &&
                  b.p_x_min < b.p_x_max && b.p_y_min < b.p_y_max && std::isfinite(b.Omega()))
          << k;
      long allocations = -1;
      const std::vector<Record> rec = RunAll(&solver, cases, &allocations);
      EXPECT_EQ(allocations, 0) << k;
      int output_failures = 0, status_failures = 0;
      for (std::size_t i = 0; i < cases.size(); ++i) {
        output_failures += CheckOutput(solver.safe_bounds(), cases[i].state, rec[i]);
        status_failures += rec[i].sum.termination != QcqpTermination::kInvalidOptions || rec[i].sum.usable ||
                           rec[i].sum.fallback != QcqpFallback::kReference;
      }
      EXPECT_EQ(output_failures, 0) << k;
      EXPECT_EQ(status_failures, 0) << k;
    }
  }
}

TEST(QcqpAbuse, SanitizedBoundsKeepTheValidPairsAndReplaceTheContradictoryOnes) {
  QcqpOptions o;
  o.s_x_min = 0.3;     // contradictory: replaced by Table V
  o.p_x_max = 0.05;    // valid: kept
  o.T_max = 1.0;       // valid: kept
  QcqpSolver solver(o, std::nothrow);
  ASSERT_FALSE(solver.options_valid());
  EXPECT_EQ(solver.safe_bounds().s_x_min, QcqpOptions().s_x_min);
  EXPECT_EQ(solver.safe_bounds().s_x_max, QcqpOptions().s_x_max);
  EXPECT_EQ(solver.safe_bounds().p_x_max, 0.05);
  EXPECT_EQ(solver.safe_bounds().T_max, 1.0);
  // valid options: the safe bounds are the options themselves, and the solver works
  QcqpSolver good(QcqpOptions(), std::nothrow);
  EXPECT_TRUE(good.options_valid());
  EXPECT_TRUE(good.options_error().empty());
  QcqpSolution x;
  QcqpSummary s;
  good.Solve(testing::RandomStates(1, 605)[0], &x, &s);
  EXPECT_TRUE(s.usable);
  EXPECT_EQ(ToString(QcqpTermination::kInvalidOptions), std::string("invalid_options"));
}

}  // namespace
}  // namespace gaitsynth::qcqp
