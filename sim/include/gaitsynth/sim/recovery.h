#pragma once

// The recovery verdict shared by the LIP and the whole-body simulators (simulator.h, wholebody_sim.h:
// "Recovery"), their largest-recoverable-scale bisection and their cached un-pushed reference run.
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "gaitsynth/core/error.h"
#include "gaitsynth/core/format.h"
#include "gaitsynth/sim/scenario.h"

namespace gaitsynth::sim {

struct RecoveryVerdict {
  bool recovered = false;
  int from_step = -1;               // first step of the matching tail (0-based), -1 if none
  double max_footstep_error = 0.0;  // m: over the plan (no push) or over the matching tail
  std::string note;
};

// Without pushes: every foothold (landing_x/y) within `tolerance` per axis of the plan (ref_landing_x/y, eq. 9).
template <class Step>
RecoveryVerdict JudgeAgainstPlan(const std::vector<Step>& steps, double tolerance) {
  RecoveryVerdict v;
  for (const Step& s : steps) {
    v.max_footstep_error = std::max(
        {v.max_footstep_error, std::abs(s.landing_x - s.ref_landing_x), std::abs(s.landing_y - s.ref_landing_y)});
  }
  v.recovered = v.max_footstep_error < tolerance && steps.size() >= 2;
  v.from_step = v.recovered ? 0 : -1;
  return v;
}

// With pushes: the longest tail of steps whose footholds lie within `footstep_tolerance` per axis of the un-pushed
// reference run's of the same index and for which `also(a, b)` holds (e.g. the touchdown DCM); recovered if at
// least two steps match, the tail starts at most `within_steps` after `last_push_step` and the run has steps
// beyond that deadline. `what` names the
// reference in the note ("the reference footsteps", "the un-pushed run's footholds").
template <class Step, class Also>
RecoveryVerdict JudgeAgainstReference(const std::vector<Step>& run, const std::vector<Step>& reference,
                                      int last_push_step, int within_steps, double footstep_tolerance,
                                      const std::string& what, Also also) {
  RecoveryVerdict v;
  const int n = static_cast<int>(std::min(run.size(), reference.size()));
  int k0 = n;  // first index of the matching tail
  for (int k = n - 1; k >= 0; --k) {
    const Step& a = run[k];
    const Step& b = reference[k];
    const double fe = std::max(std::abs(a.landing_x - b.landing_x), std::abs(a.landing_y - b.landing_y));
    if (fe >= footstep_tolerance || !also(a, b)) break;
    v.max_footstep_error = std::max(v.max_footstep_error, fe);
    k0 = k;
  }
  const int deadline = last_push_step + within_steps;
  const int compared = n - k0;
  if (compared >= 2 && k0 <= deadline && n > deadline) {
    v.recovered = true;
    v.from_step = k0;
    v.note = "back on " + what + " from step " + std::to_string(k0 + 1) + " (last push in step " +
             std::to_string(last_push_step + 1) + ")";
  } else {
    v.from_step = compared >= 2 ? k0 : -1;
    v.note = compared >= 2 ? "back on " + what + " only from step " + std::to_string(k0 + 1) + ", later than step " +
                                 std::to_string(deadline + 1)
                           : "not back on " + what + " by the end of the run";
  }
  return v;
}

// Writes a verdict into a simulator's result (max_footstep_error, recovered, recovered_from_step, recovery_note);
// `note` replaces the verdict's own if not empty.
template <class Result>
void ApplyVerdict(const RecoveryVerdict& v, Result* run, const std::string& note = "") {
  run->max_footstep_error = v.max_footstep_error;
  run->recovered = v.recovered;
  run->recovered_from_step = v.from_step;
  run->recovery_note = note.empty() ? v.note : note;
}

// Largest scale in [0, max_scale] for which `recovered(scale)` holds, by doubling from 1 and bisecting to
// `tolerance` (recovery assumed monotone in the scale); 0 if the un-pushed run does not recover. Throws
// gaitsynth::Error for a tolerance or max_scale that is not positive and finite.
inline double LargestRecoveredScale(const std::function<bool(double)>& recovered, double tolerance,
                                    double max_scale) {
  if (!(tolerance > 0.0 && tolerance < 1e300)) {
    throw Error("max push scale: tolerance = " + FormatNumber(tolerance) + " violates > 0 and finite");
  }
  if (!(max_scale > 0.0 && max_scale < 1e300)) {
    throw Error("max push scale: max_scale = " + FormatNumber(max_scale) + " violates > 0 and finite");
  }
  if (!recovered(0.0)) return 0.0;
  double lo = 0.0, hi = std::min(1.0, max_scale);
  while (recovered(hi)) {
    lo = hi;
    if (hi >= max_scale) return max_scale;
    hi = std::min(2.0 * hi, max_scale);
  }
  while (hi - lo > tolerance) {
    const double mid = 0.5 * (lo + hi);
    (recovered(mid) ? lo : hi) = mid;
  }
  return lo;
}

// A simulator's own part of its recovery judgement (RecoveryJudge): which runs failed (no verdict), the notes of a
// failed run and of a failed un-pushed reference, how the verdict names the reference and what it compares per
// step beyond the footholds (JudgeAgainstReference's `also`, with the scenario's criteria).
template <class Result>
struct RecoveryRules {
  using Step = typename decltype(Result::steps)::value_type;
  bool (*failed)(const Result& run);
  std::string (*failed_note)(const Result& run);
  std::string (*reference_failed_note)(const Result& reference);
  const char* what;
  bool (*also)(const RecoveryCriteria& criteria, const Step& run, const Step& reference);
};

// The judged runs of a simulator (Simulator, WholeBodySimulator) under its RecoveryRules: `sim.RunOnce(scenario,
// push_scale, record)` gives the raw run; the un-pushed run of the last scenario judged with pushes is cached by the
// scenario's text (ScenarioToText), so bisections and sweeps over one scenario run it once.
template <class Result>
class RecoveryJudge {
 public:
  explicit RecoveryJudge(const RecoveryRules<Result>& rules) : rules_(rules) {}

  // The run of `scenario` with its forces times push_scale, judged.
  template <class Sim>
  Result Run(Sim& sim, const Scenario& scenario, double push_scale, bool record) {
    Result r = sim.RunOnce(scenario, push_scale, record);
    Judge(sim, scenario, &r);
    return r;
  }

  // Largest scale in [0, max_scale] whose judged run (not recorded) recovers (LargestRecoveredScale).
  template <class Sim>
  double MaxPushScale(Sim& sim, const Scenario& scenario, double tolerance, double max_scale) {
    return LargestRecoveredScale([&](double k) { return Run(sim, scenario, k, false).recovered; }, tolerance,
                                 max_scale);
  }

  // The un-pushed run the last judgement with pushes compared with.
  const Result& reference_run() const noexcept { return reference_; }

 private:
  // Writes the verdict into `run` of `scenario` (ApplyVerdict): not recovered if it failed; without pushes (or at
  // scale 0) every foothold on the plan (JudgeAgainstPlan); with pushes against the un-pushed run of the same
  // scenario, not recovered if that failed too.
  template <class Sim>
  void Judge(Sim& sim, const Scenario& scenario, Result* run) {
    const RecoveryCriteria& rc = scenario.recovery;
    bool any_force = false;
    for (const Push& p : scenario.pushes) any_force |= (p.force_x != 0.0 || p.force_y != 0.0);
    any_force &= run->push_scale != 0.0;
    run->recovered = false;
    if (rules_.failed(*run)) {
      run->recovery_note = rules_.failed_note(*run);
      return;
    }
    if (!any_force) {
      // without pushes: every foothold on the plan (eq. 9)
      const RecoveryVerdict v = JudgeAgainstPlan(run->steps, rc.footstep_tolerance);
      ApplyVerdict(v, run,
                   "no push: largest foothold deviation from the plan " + FormatNumber(v.max_footstep_error, 10) +
                       " m");
      return;
    }
    // with pushes: against the un-pushed run of the same scenario (cached)
    Scenario unpushed = scenario;
    unpushed.pushes.clear();
    const std::string key = ScenarioToText(unpushed);
    if (!have_reference_ || key != reference_key_) {
      reference_ = sim.RunOnce(unpushed, 0.0, false);
      reference_key_ = key;
      have_reference_ = true;
    }
    if (rules_.failed(reference_)) {
      run->recovery_note = rules_.reference_failed_note(reference_);
      return;
    }
    using Step = typename RecoveryRules<Result>::Step;
    const RecoveryVerdict v = JudgeAgainstReference(
        run->steps, reference_.steps, run->last_push_step, rc.within_steps, rc.footstep_tolerance, rules_.what,
        [&](const Step& a, const Step& b) { return rules_.also(rc, a, b); });
    ApplyVerdict(v, run);
  }

  RecoveryRules<Result> rules_;
  bool have_reference_ = false;
  std::string reference_key_;
  Result reference_;
};

}  // namespace gaitsynth::sim
