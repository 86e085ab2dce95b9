#pragma once

#include <memory>
#include <new>
#include <string>

#include "gaitsynth/qcqp/qcqp_options.h"
#include "gaitsynth/qcqp/qcqp_problem.h"
#include "gaitsynth/qcqp/qcqp_types.h"

namespace gaitsynth::qcqp {

class SqpWorkspace;

// The QCQP of Sec. III.B behind one interface; options.solver picks the exact method (default)
// or NLopt SLSQP. Construction validates the options (throws gaitsynth::Error naming field,
// value and rule) and allocates everything, including the NLopt object. Solve() never throws;
// the exact solver never allocates (SLSQP does, inside nlopt_optimize: see sqp_workspace.h).
// The solution written is always finite, within the bounds and satisfies (14): a failed solve
// or a rejected state yields a fallback output, reported in the summary.
// Every Solve() is bounded: exact at most options.exact_max_evaluations evaluations of V(u), SLSQP
// at most options.sqp_max_evaluations objective evaluations and options.sqp_max_time.
class QcqpSolver {
 public:
  explicit QcqpSolver(const QcqpOptions& options);
  // Never throws: with invalid options (or if NLopt cannot be set up) the solver is built anyway and
  // every Solve() returns QcqpTermination::kInvalidOptions with a fallback output inside
  // safe_bounds(); options_error() says why.
  QcqpSolver(const QcqpOptions& options, std::nothrow_t) noexcept;
  ~QcqpSolver();
  QcqpSolver(const QcqpSolver&) = delete;
  QcqpSolver& operator=(const QcqpSolver&) = delete;

  void Solve(const QcqpState& state, QcqpSolution* solution, QcqpSummary* summary) noexcept;

  // Forget the previous solution (call at a step switch; also done automatically when the support
  // leg changes or t_e decreases).
  void ResetWarmStart() noexcept;
  // Use `previous` (a solution of the current step) as the warm start of the next solve.
  void SetWarmStart(const QcqpSolution& previous, SupportLeg leg, double t_e) noexcept;

  const QcqpOptions& options() const noexcept { return options_; }
  bool options_valid() const noexcept { return options_valid_; }
  const std::string& options_error() const noexcept { return options_error_; }
  // The bounds every output lies in: the options' own if they are valid; otherwise each
  // contradictory or non-finite pair (s_x, |s_y|, T, p_x, p_y; g and z_c for omega) replaced by
  // the Table V default (QcqpOptions()).
  const QcqpOptions& safe_bounds() const noexcept { return safe_bounds_; }
  // The problem of the last Solve() (valid if that state was accepted).
  const QcqpProblem& problem() const noexcept { return problem_; }

 private:
  QcqpSolution StaticSafeOutput(const QcqpState& state) const noexcept;
  void Fallback(const QcqpState& state, bool problem_valid, QcqpTermination why, QcqpSolution* solution,
                QcqpSummary* summary) const noexcept;

  QcqpOptions options_;
  QcqpOptions safe_bounds_;
  bool options_valid_ = true;
  std::string options_error_;
  QcqpProblem problem_;
  std::unique_ptr<SqpWorkspace> sqp_;
  bool has_previous_ = false;
  QcqpSolution previous_;
  SupportLeg previous_leg_ = SupportLeg::kLeft;
  double previous_t_e_ = 0.0;
};

}  // namespace gaitsynth::qcqp
