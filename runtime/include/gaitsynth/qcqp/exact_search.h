#pragma once

#include "gaitsynth/qcqp/qcqp_options.h"
#include "gaitsynth/qcqp/qcqp_problem.h"

namespace gaitsynth::qcqp {

// The exact method: with (14) eliminated by t_ch = cosh(u), t_sh = sinh(u), u = omega dT, the
// problem is min over u in [u_min, u_max] of V(u), V the value of two exact 2-variable box QPs.
// V is evaluated with dV/du on a uniform grid of at most options.exact_grid_step (plus geometric
// points after a degenerate start, u_min < min(0.1, one grid step) or set by the swing-velocity limits, and
// the kinks of dV/du where s is at the kink's bound at a neighbouring grid point), two values of u
// per vector pass; every sign change of dV/du from - to + brackets a local minimum, refined by a
// safeguarded Newton iteration on dV/du with the analytic d2V/du2 (false position / bisection when
// Newton leaves the bracket); a cell without a sign change whose cubic Hermite model (values and
// slopes at both ends) has an interior minimum is split there (a dip between two grid points), and
// a split point that is the best so far is followed by Newton steps on dV/du until they bracket the
// minimum beside it. In the capture-aware mode (QcqpOptions::capture_constraint) a bracket whose ends differ in
// which axis is penalized holds a kink of V where the region becomes reachable (V' jumps by the penalty); the
// refinement steps onto it (QcqpProblem::CaptureKink) instead of approaching it linearly. The best of all
// evaluations wins. This is a search, not a certificate: no bound
// proves that no minimum was missed; qcqp_random_states_test and qcqp_dense_reference_test count the
// states where an independent brute-force reference is better (none; the tested sets are listed at
// QcqpOptions::exact_grid_step).
// warm_u (NaN for none): a previous optimum; the refinement of the bracket containing it starts there.
// At most options.exact_max_evaluations evaluations of V (the grid always completes, since
// Validate() asks the budget to exceed the grid; refinement stops when it is spent).
struct ExactSearchResult {
  QcqpProblem::ValueAtU best;  // the best point found: u, value, dvalue, s, p (active flags unset)
  int evaluations = 0;
  bool budget_exhausted = false;  // refinement needed an evaluation beyond exact_max_evaluations (a budget
                                  // used up exactly by a search that was done is not exhausted)
};
void ExactSearch(const QcqpProblem& problem, const QcqpOptions& options, double warm_u,
                 ExactSearchResult* result) noexcept;

}  // namespace gaitsynth::qcqp
