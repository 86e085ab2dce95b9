#pragma once

#include <memory>
#include <string>
#include <vector>

#include "gaitsynth/config/planner_options.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/kmp/swing_quality.h"
#include "gaitsynth/planner/planner.h"
#include "gaitsynth/sim/capturability.h"
#include "gaitsynth/sim/recovery.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sensor_faults.h"

namespace gaitsynth::sim {

// LIP push-recovery simulator closed around the planner (issue 4).
//
// Physics: c'' = omega^2 (c - p) + F / m (eq. 1 with an external force; mass and Z_c from the config), integrated
// exactly (lip::PropagatePiecewise) between the 500 Hz planner ticks: the CoP is held over a tick, the force is
// piecewise constant and a tick is split at push onsets and ends. The state moves only by these dynamics; the
// optimizer's prediction never enters it.
// Loop, as a controller uses the planner: each tick the planner gets the measured state (true state, optionally
// delayed by whole ticks and with seeded Gaussian noise), its CoP reference is applied after clamping to the
// actual support foot's CoP box (Table V, mirrored for the right foot; the planner's reference is already inside
// it, so a clamp only happens with noise, and is counted), the swing foot lands where and when the planner
// switches the step (the planner's new support foot = its previous planned landing point).
//
// Fall (first tick at which either holds; the run stops there):
//  - "dcm": the DCM offset from the stance foot leaves the recoverable region of the Table V bounds at the
//    current elapsed time (CapturabilityAnalysis::RecoverableAt, per axis) by more than fall.dcm_margin. Outside
//    it no controller within those bounds can avoid divergence: a fall is certain, only later. The region uses
//    the physical (config) bounds even when a strategy restricts the planner's own bounds.
//  - "com_cop": the horizontal CoM-to-CoP distance exceeds fall.max_com_cop_distance (0.5 m: a 29 degree lean at
//    Z_c = 0.89 m, beyond which the LIP model itself is meaningless). A backstop; the DCM test fires first.
// Recovery: no fall, and from some step at most recovery.within_steps after the step in which the last push ends,
// every later foothold is within recovery.footstep_tolerance (per axis) of the un-pushed run's foothold of the
// same index and every touchdown DCM offset within recovery.dcm_tolerance of the un-pushed run's; at least two
// steps must be compared. Without pushes: no fall and every foothold within the tolerance of the plan (eq. 9).
struct SimulatorOptions {
  double tick = 0.002;  // s, Sec. V.B: the balance controller runs at 500 Hz
  bool record = true;   // keep the per-tick time series (off in bisections and sweeps)
  // sensor faults injected into the planner's input (issue 6; off by default) and the planner's policy for them
  SensorFaultModel faults;
  planner::SensorFaultOptions planner_faults;
  // the planner's swing safeguards (on by default; off only for comparisons and negative controls)
  planner::SwingSafetyOptions swing_safety;
};

// One recorded tick (world frame, x forward, y left; support-frame quantities say so).
struct SimSample {
  double t = 0.0;
  double c_x = 0, c_y = 0, cdot_x = 0, cdot_y = 0;  // true CoM
  double xi_x = 0, xi_y = 0;                        // DCM c + cdot / omega
  double p_x = 0, p_y = 0;                          // applied CoP over [t, t + tick)
  double p_ref_x = 0, p_ref_y = 0;                  // planner CoP reference
  double force_x = 0, force_y = 0;                  // external force at t
  int step = 0;                                     // 0-based step index
  int support_right = 1;                            // 1: right support
  double t_e = 0;                                   // elapsed time in the step
  double support_x = 0, support_y = 0;              // stance foot
  double next_x = 0, next_y = 0;                    // planned landing
  double s_x = 0, s_y = 0, T = 0;                   // current step parameters (s_y signed)
  double sp_x = 0, sp_y = 0;                        // CoP in the support frame (planner)
  double swing_x = 0, swing_y = 0, swing_z = 0;     // swing foot (planner, KMP)
  double swing_vx = 0, swing_vy = 0, swing_vz = 0;
  double swing_phase = 0;
  double swing_std_x = 0, swing_std_y = 0, swing_std_z = 0;  // KMP reference std at the swing phase
  double d_x = 0, d_w = 0;                          // DCM offset from the stance foot (w inward)
  double limit_x_lo = 0, limit_x_hi = 0, limit_w_lo = 0, limit_w_hi = 0;  // recoverable region now
};

// One completed step (like Tables I and III).
struct SimStep {
  int index = 0;               // 0-based; the paper's k-th step is index k - 1
  bool right_support = true;
  double start = 0.0, T = 0.0; // actual start and duration
  double s_x = 0.0, s_y = 0.0; // actual step: landing - stance (s_y signed)
  double foot_x = 0.0, foot_y = 0.0;        // stance foot of this step
  double landing_x = 0.0, landing_y = 0.0;  // where the swing foot landed
  double ref_landing_x = 0.0, ref_landing_y = 0.0;  // d^ref_{i+1} (eq. 9)
  double dcm_x = 0.0, dcm_w = 0.0;  // touchdown DCM offset from the landing foot (its frame, w inward)
};

struct SimResult {
  std::string scenario;
  double push_scale = 1.0;
  double tick = 0.002;
  bool fell = false;
  double fall_time = -1.0;       // s, < 0 without a fall
  std::string fall_reason;       // "dcm", "com_cop" or ""
  bool recovered = false;
  int recovered_from_step = -1;  // first step index of the matching tail, -1 if none
  int last_push_step = -1;       // step index in which the last push ends
  std::string recovery_note;     // why not recovered, or what was compared
  double max_footstep_error = 0.0;  // over the compared tail (or the whole run without pushes)
  int cop_clamped_ticks = 0;
  int rejected_ticks = 0;        // ticks the planner rejected (input_rejected: previous output held)
  int fault_ticks = 0;           // ticks the planner reported a sensor fault on (PlannerOutput::faults != 0)
  int degraded_ticks = 0;        // ticks with status kDegraded
  std::uint32_t faults_seen = 0; // OR of the planner's fault bits
  InjectedFaults injected;       // what SimulatorOptions::faults injected
  double end_time = 0.0;
  std::vector<SimSample> samples;
  std::vector<SimStep> steps;
};

// Builds the planner options for a scenario on top of a base configuration: the scenario's weight preset
// (Table IV) replaces the config's weights, its footstep plan (expanded to cover the duration) the config's gait.
planner::PlannerOptions OptionsForScenario(const planner::PlannerOptions& base, const Scenario& scenario);

// The simulator of one scenario and one planner configuration. Builds its planner once (allocation); Run() resets
// it, so many runs (bisection, sweeps) reuse it. Not thread-safe; use one per thread (the Kmp may be shared).
class Simulator {
 public:
  // `options` are final planner options (see OptionsForScenario); `physical` is the configuration whose bounds
  // define a fall (normally the same options before any strategy restriction). `kmp` must outlive this.
  // model_swings_left_foot follows `swing_convention` if it starts with "left" or "right".
  Simulator(const planner::PlannerOptions& options, const planner::PlannerOptions& physical, const Kmp& kmp,
            const std::string& swing_convention, const SimulatorOptions& sim_options = {});
  ~Simulator();

  // Runs the scenario with its forces times push_scale; judges recovery against a cached un-pushed run.
  SimResult Run(const Scenario& scenario, double push_scale = 1.0);
  // The raw run without recovery judgement.
  SimResult RunOnce(const Scenario& scenario, double push_scale, bool record);
  // Largest scale in [0, max_scale] that recovers (bisection to `tolerance`, assuming recovery is monotone in the
  // scale: checked at the bracket ends only). Returns 0 if even the un-pushed run does not recover.
  double MaxPushScale(const Scenario& scenario, double tolerance = 0.005, double max_scale = 8.0);

  const CapturabilityAnalysis& capturability() const noexcept { return capturability_; }
  // The un-pushed run the last recovery judgement compared with.
  const SimResult& reference_run() const noexcept { return recovery_.reference_run(); }
  const planner::PlannerOptions& options() const noexcept { return options_; }

 private:
  planner::PlannerOptions options_;
  SimulatorOptions sim_options_;
  CapturabilityAnalysis capturability_;
  qcqp::QcqpOptions physical_qcqp_;  // bounds of the robot (CoP clamp), before any strategy restriction
  const Kmp& kmp_;
  std::unique_ptr<planner::Planner> planner_;
  double omega_ = 1.0;
  RecoveryJudge<SimResult> recovery_;  // Run, MaxPushScale and the cached un-pushed run
};

// Per-step table like the paper's Tables I and III (index 1-based, support leg, s_x, s_y, |s_y|, T).
std::string StepTable(const SimResult& result);
// JSON array of the names of the planner's fault bits, e.g. ["non_finite_com", "tick_jitter"].
std::string FaultNamesJson(std::uint32_t bits);
// JSON summary: recovered, fall_time (number or null), fall_reason, steps [{index, support, s_x, s_y, T}], ...
std::string SummaryJson(const SimResult& result);
// CSV of the time series (one header line, one row per sample) and of the steps.
std::string SamplesCsv(const SimResult& result);
std::string StepsCsv(const SimResult& result);

// One commanded swing of a run (issue 12): the planner's swing foot from the last tick before lift-off to the
// first tick on the ground, with its figures (AnalyzeSwing on the 2 ms ticks).
struct SimSwing {
  int step = 0;            // 0-based index of the step the swing belongs to
  double lift_off = 0.0;   // s, the last tick before the foot moved
  double touchdown = 0.0;  // s, the first tick with the foot landed
  SwingQuality quality;
};
// The complete swings of a run (one cut by the run's end is left out).
std::vector<SimSwing> Swings(const SimResult& result);
// CSV, one row per swing: step (1-based), lift-off, touchdown, duration, maxima, apex, window clearance, lowest
// height before touchdown, peak acceleration and jerk per axis.
std::string SwingsCsv(const std::vector<SimSwing>& swings);
// JSON {"swings": n, "max_height_maxima", "min_height_maxima", "min_window_clearance", "min_lowest_before_touchdown",
// "max_peak_acceleration": [x, y, z], "max_peak_jerk": [...], "per_swing": [...]}
std::string SwingsJson(const std::vector<SimSwing>& swings);

}  // namespace gaitsynth::sim
