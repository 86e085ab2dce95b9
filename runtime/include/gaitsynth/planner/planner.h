#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "gaitsynth/artifact/kmp_model.h"
#include "gaitsynth/config/planner_options.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/kmp/swing_trajectory.h"
#include "gaitsynth/planner/descent.h"
#include "gaitsynth/planner/footstep_plan.h"
#include "gaitsynth/qcqp/qcqp_solver.h"
#include "gaitsynth/qcqp/qcqp_types.h"

namespace gaitsynth::planner {

// Outcome of one tick. kOk: the input was used as measured. kFaultCompensated / kDegraded: a sensor fault was
// detected and compensated (PlannerOutput::faults says which, SensorFaultOptions how); the references are computed
// and safe. kRejected*: the tick was not used and the previous output is held.
enum class PlannerStatus {
  kOk,
  kRejectedNonFinite,  // NaN/Inf in the time (with SensorFaultOptions::enabled = false: also in the CoM or CoP)
  kRejectedAbsurd,     // (enabled = false only) CoM or CoP offset from the support foot, or CoM speed, beyond
                       // LoopOptions limits
  kRejectedTime,       // t before the previous tick (or Reset's t0), or more than max_tick_interval_s after it
                       // (with the fault policy: until the gap is confirmed, SensorFaultOptions::gap_confirm_ticks)
  kFaultCompensated,   // a fault in `faults` was compensated; the references are closed-loop on the rest
  kDegraded,           // no valid CoM measurement for more than max_prediction_s: open loop on the LIP prediction
};
const char* ToString(PlannerStatus status) noexcept;

// Sensor faults, bit flags of PlannerOutput::faults. The policy of each is in SensorFaultOptions.
enum SensorFault : std::uint32_t {
  kFaultNonFiniteCom = 1u << 0,       // NaN/Inf CoM position or velocity: the LIP prediction is used
  kFaultImplausibleCom = 1u << 1,     // CoM offset or speed beyond LoopOptions limits: the prediction is used
  kFaultFrozenEstimate = 1u << 2,     // the CoM state repeats while the LIP predicts motion: the prediction is used
  kFaultPredictionExpired = 1u << 3,  // the prediction is older than max_prediction_s: status kDegraded
  kFaultNonFiniteCop = 1u << 4,       // NaN/Inf CoP: the previous tick's CoP reference is used
  kFaultCopOutsidePolygon = 1u << 5,  // CoP outside the support foot's box (Table V; at a step switch outside the
                                      // hull of both feet's boxes): clamped onto the support foot's box
  kFaultTickJitter = 1u << 6,         // tick period off nominal_tick_s by more than the tolerance: timestamps used
  kFaultDuplicateTime = 1u << 7,      // the same timestamp as the previous tick: processed, no time advance
  kFaultTimeBackwards = 1u << 8,      // t before the previous tick: rejected, previous output held
  kFaultTimeGap = 1u << 9,            // t more than max_tick_interval_s after the previous tick: rejected and
                                      // held until confirmed, then processed (re-anchored over the gap)
  kFaultNonFiniteTime = 1u << 10,     // NaN/Inf t: rejected, held
};
inline constexpr int kNumSensorFaults = 11;
// Name of one bit ("non_finite_com", ...), "" for an unknown bit.
const char* SensorFaultName(std::uint32_t bit) noexcept;

// What the planner does with faulty sensor samples (issue 6). Not in the config file (like SwingSafetyOptions):
// on by default, off only to compare with the reject-and-hold behaviour of issue 3.
//  - CoM non-finite or implausible (LoopOptions limits): the sample is replaced by the last CoM estimate
//    propagated by the LIP (eq. 3) with the CoP reference applied since, over the actual time stamps. After
//    max_prediction_s without a valid sample the status is kDegraded (still the prediction: the references stay
//    finite and inside the bounds; the controller decides to stop).
//  - frozen estimate: a CoM state repeated within freeze_repeat_tolerance while time advances is compared with the
//    LIP prediction from its first occurrence; when they differ by more than the freeze thresholds the samples are
//    stale and the prediction from the first occurrence is used (its age counts from there).
//  - CoP non-finite: the previous CoP reference (what the controller applied); outside the support foot's Table V
//    box by more than cop_tolerance: clamped onto the box (a CoP cannot leave the support polygon). On the tick
//    of a step switch the robot is in double support and the measured CoP still lags on the old foot: it is
//    checked against the convex hull of both feet's boxes (outside it: flagged), and the CoP handed to the QCQP
//    is clamped onto the NEW support foot's box, the frame the QCQP solves in (unflagged when inside the hull).
//  - time: every duration uses the actual time stamps (t_e, the QCQP period, the prediction); a period off
//    nominal_tick_s is only reported; a duplicated stamp is processed without advancing time (no frozen-estimate
//    evidence); a stamp going backwards or a non-finite stamp is rejected and the previous output held (the
//    controller keeps applying it; the next valid tick covers the interval).
//  - a gap beyond max_tick_interval_s (LoopOptions): the tick is rejected and the output held, unless it is the
//    gap_confirm_ticks-th consecutive tick beyond the gap with non-decreasing stamps: then the planner re-anchors
//    on it (flagged kFaultTimeGap, processed): the estimate is propagated over the gap with the held CoP
//    reference and replaced by the sample if valid (else the prediction ages and degrades as above), the step
//    clock moves on (a switch if due). A single stamp from the future is thus only rejected, and a real gap
//    (a stalled bus, a controller pause) does not lock the planner out until Reset.
struct SensorFaultOptions {
  bool enabled = true;
  // 1 / omega = 0.30 s is the LIP's time constant (omega = 3.32 1/s, Sec. V: Z_c = 0.89 m): an error of the
  // predicted DCM grows as e^(omega t), x1.94 after 0.2 s; beyond that the open-loop prediction is not trusted
  double max_prediction_s = 0.2;
  double nominal_tick_s = 0.002;  // Sec. V.B: 500 Hz
  // a period off nominal by more than this (s) is reported as jitter (a 2 ms tick of a 500 Hz loop +-25 %)
  double tick_jitter_tolerance_s = 0.0005;
  // "the same state" (m, m/s): a stuck estimator repeats its output bit for bit; a walking CoM changes its
  // velocity by ~1e-3 m/s per tick
  double freeze_repeat_tolerance = 1e-12;
  // a repeated state is frozen once the LIP prediction from its first occurrence has moved by more than these:
  // 2 mm is ~10 ticks at the gait's 0.1-0.3 m/s, 0.02 m/s ~20 ticks at omega^2 |c - p| ~ 0.5 m/s^2; an estimator
  // at half the tick rate (each sample twice, 0.6 mm apart) is not flagged
  double freeze_position_threshold = 0.002;
  double freeze_velocity_threshold = 0.02;
  // a CoP reading outside the box by more than this (m) is flagged and clamped (rounding of the world-frame sum)
  double cop_tolerance = 1e-6;
  // consecutive ticks beyond a time gap before the planner re-anchors on the last of them (>= 1). 2: one stamp
  // corrupted into the future (a 1 s jump would otherwise hold the output for 1 s as "backwards" stamps) is
  // rejected alone; a real gap costs one extra held tick (2 ms)
  int gap_confirm_ticks = 2;

  // True if every field is in range; otherwise "faults.<field> = <value> violates <rule>" in *error.
  bool Validate(std::string* error) const;
};

// Where the swing foot is within the step (lift-off at (1 - f)/2 T, touchdown at (1 + f)/2 T, f = 0.8).
enum class SwingState { kBeforeLiftOff, kSwinging, kLanded };
const char* ToString(SwingState state) noexcept;

// Measured state, world frame (x forward, y left).
struct PlannerInput {
  double t = 0.0;  // s, on the clock of Reset(t0)
  Eigen::Vector2d com_position = Eigen::Vector2d::Zero();  // m
  Eigen::Vector2d com_velocity = Eigen::Vector2d::Zero();  // m/s
  Eigen::Vector2d cop = Eigen::Vector2d::Zero();           // m
};

// The current step's parameters, QCQP variables X of eq. (7), support-foot frame.
struct StepParameters {
  double s_x = 0.0, s_y = 0.0;  // step length and signed width (left support => s_y < 0)
  double T = 0.0;               // step duration (s), recovered from t_sh: T = t_e + asinh(t_sh)/omega
  double p_x = 0.0, p_y = 0.0;  // CoP (support frame)
  double t_ch = 1.0, t_sh = 0.0;  // Eq. (4)
};

// Physical safeguards of the swing (not in the paper; see planner.cc UpdateSwing and the report). Kept out of
// the config file's PlannerOptions on purpose: they are on by default and off only for negative controls.
struct SwingSafetyOptions {
  // commit the landing point and the touchdown time when the remaining swing phase is at most this: no more
  // re-adaptation, the QCQP keeps adapting the CoP and T with the step fixed (qcqp QcqpState::step_box), and
  // the step's s_x, s_y stay at the committed landing (the simulator lands the foot at next_footstep).
  // 0.1: the kernel exp(-l ds^2) with the trainer's l = 100 (1/phase^2) bends a trajectory over ~0.1 of phase,
  // so a later end-point change is absorbed in a sharp, overshooting correction (the trained model's foot went
  // 8 cm under the floor); 0.1 of phase is 0.056 s at T = 0.7 s. Before the commit the reachable box below
  // already shrinks the allowed change to ~0 (1.5 m/s * 0.056 s / 2.5 = 3 cm at the commit).
  double commit_phase = 0.1;
  bool commit_landing = true;
  // before the commit the QCQP may move the landing by at most v t_rem / this per axis (v: Table V swing
  // velocity limits, t_rem: remaining swing time). A minimum-jerk correction peaks at 1.875 x its mean speed,
  // but it adds to the foot's own motion: 1.875 let the foot reach 1.65 m/s in x (> 1.5) after the backward
  // push of planner_swing_safety_test, 2.5 keeps it at 1.45 m/s
  double correction_peak_factor = 2.5;
  // ... and by at most max_correction_acceleration t_rem^2 / 5.77 per axis: a minimum-jerk correction of size d in
  // time t peaks at 5.77 d / t^2, on top of the swing's own acceleration (issue 12: <= 40 m/s^2 in the runs; the
  // nominal swing uses ~15 of it). The velocity bound above allows 4 cm 0.07 s before touchdown, i.e. 47 m/s^2
  double max_correction_acceleration = 16;  // m/s^2
  // once the foot is past the via-point's phase (its apex) the swing's touchdown time is kept: re-timing the descent
  // changes the phase rate under the foot's pinned velocity (measured, Sec. V.A backward push at phase 0.86: the foot
  // 2 cm up and descending was driven into the floor and held there for 0.12 s while the landing moved 5 cm back);
  // before it, the rest of the swing never runs faster than the fastest swing of Table V, phase rate
  // <= 1 / (f T_min). Both go to the QCQP as the step's earliest end (QcqpState::T_lo), so T and the swing agree
  bool bound_touchdown = true;
  // ... and before it the swing as a whole never becomes shorter than this fraction of its duration at lift-off:
  // the lift already run at the old rate fills more of a shortened swing, so 20 % of its final duration falls
  // earlier on the lift (issue 12's clearance window). Measured on the Sec. V.A run at its largest scale with the
  // models of subjects 08 and 35 (5 and all swings): 0 left 3.19-3.87 cm of clearance, 0.9 3.50-3.81 cm, 0.95
  // 3.44-3.84 cm with 41 m/s^2 (the QCQP then moves the landing later and faster); the largest recoverable scale
  // 0.5898 for all three, Sec. V.B.2's 1.062 / 1.012 / 1.004
  double min_swing_duration_fraction = 0.9;
  // (issue 12) the affine pre-scaling of the KMP to each swing that stood here is gone: it was a workaround for a
  // KMP that met a new end-point with a local spike; the KMP now re-targets itself (kmp/retargeting_covariance.h),
  // and without the map the runs' swings were smoother (measured: peak
  // acceleration 34.7 vs 40.8 m/s^2, Sec. V.A at its largest scale, subject 08)
  // last resort: the commanded swing foot is kept at z >= 0 (downward velocity zeroed), counted below
  bool ground_clamp = true;
  // Late re-timing (issue 15, beyond the paper; switched on by planner.retime_on_capture_loss of the config, which
  // needs qcqp.capture_constraint; these are its limits; docs/capture_aware.md). Past the apex, when the QCQP finds
  // the touchdown DCM outside the next foot's capture region with the kept touchdown by more than retime_threshold, it
  // is solved once per candidate: touchdown, from the earliest one a descent from the foot's state on the KMP allows
  // (EarliestDescent: z >= 0, |z''| <= retime_max_acceleration) to the kept one, and horizontal profile, each with
  // the landing box that descent can reach (ReachableLandings: |p''| <= retime_max_acceleration and the velocity
  // within Table V's swing velocity limits, qcqp sdot_*, at every instant, not only on average). If the best (least
  // violation, then cost, among those whose descent passes the exact check of those limits) lowers the violation by
  // more than retime_threshold, the swing leaves the KMP for that descent to the landing at rest (descent.h), landing and
  // touchdown committed; later solves adapt the CoP and T >= the touchdown. At most retime_candidates x
  // retime_profiles extra solves in that tick; a failed attempt is repeated only once the violation has grown by
  // retime_threshold; none once the swing descends.
  // m/s^2 per axis: issue 12's swings peak at <= 40 m/s^2 (the nominal one at ~15)
  double retime_max_acceleration = 30.0;
  // horizontal descent profiles tried per candidate touchdown, flatten = j / (retime_profiles - 1) (descent.h
  // SwingDescent: 0 minimum-jerk, 1 the flattest, 36 % farther within the same peak speed, 3x its peak jerk); the
  // vertical one is always minimum-jerk (measured on Fig. 9: 1 profile gives a worst cell of 0.787, 2 0.816, 3 and 5
  // 0.866)
  int retime_profiles = 3;
  // m of capture violation, to trigger (the kept plan loses the region by more) and to accept (the re-timed plan
  // loses less by more than this). A smaller loss the kept swing still recovers by adapting its landing: measured on
  // Fig. 9 (capture + anticipation), 0.001-0.01 m re-timed the 45 deg apex push below what the kept swing tolerated
  // (347 -> 343 N), 0.02 the 90 deg one (280 -> 278 N); 0.03 leaves no cell below it; 0.05 loses the 0 deg gain.
  // Accepting only re-timed plans that keep the region (within this) gives the same Fig. 9 cells, but the LIP soak at
  // 0.8-0.95 of the tolerable forces then falls within 200-290 s (seeds 1, 2; accepting an improvement: 1 h, seeds
  // 1-5); on the multibody it keeps the 90 deg apex push at 245 N (230 N: re-timed to a plan 12.2 cm outside the
  // region the robot fell, the kept plan, 21.8 cm outside, recovers) and loses 60 N at 270 deg (docs)
  double retime_threshold = 0.03;
  // candidate touchdowns, evenly from the earliest descent's to (not including) the kept one: a later one reaches
  // farther (measured on Fig. 9: 6, 8, 12, 16 give the same cells; 3 / 5 a worst cell of 0.813 / 0.833)
  int retime_candidates = 6;
};

struct PlannerOutput {
  PlannerStatus status = PlannerStatus::kOk;
  bool solved = false;           // the QCQP ran this tick
  bool step_switched = false;    // a new step started this tick
  bool input_rejected = false;   // status != kOk: every reference below is the previous tick's
  bool swing_replanned = false;  // the KMP swing was re-adapted (or started) this tick
  bool swing_committed = false;  // the landing point and touchdown are committed (SwingSafetyOptions)
  bool swing_ground_clamped = false;  // the commanded swing foot was lifted to z = 0 this tick
  bool swing_retimed = false;  // this tick's solve re-timed the swing (SwingSafetyOptions::retime_on_capture_loss)
  bool swing_descending = false;  // the swing follows the re-timed descent (descent.h), not the KMP

  double t = 0.0;           // time of the tick that produced these references
  int step_index = 0;       // 0-based; the paper's k-th step is step_index k - 1
  SupportLeg support_leg = SupportLeg::kRight;
  double t_e = 0.0;         // elapsed time in the current step (s)
  double step_start_time = 0.0;  // when the current step started (s)
  StepParameters step;

  Eigen::Vector2d cop_reference = Eigen::Vector2d::Zero();           // world: d_i + p
  Eigen::Vector2d com_position_reference = Eigen::Vector2d::Zero();  // world: LIP prediction (eq. 3) from the
  Eigen::Vector2d com_velocity_reference = Eigen::Vector2d::Zero();  //   state of the last solve with CoP p
  Eigen::Vector2d previous_footstep = Eigen::Vector2d::Zero();  // world: d_{i-1}, where the swing started
  Eigen::Vector2d support_foot = Eigen::Vector2d::Zero();       // world: d_i (actual)
  Eigen::Vector2d next_footstep = Eigen::Vector2d::Zero();      // world: d_i + s (planned landing)
  Eigen::Vector2d next_footstep_reference = Eigen::Vector2d::Zero();  // world: d^ref_{i+1}

  SwingState swing_state = SwingState::kBeforeLiftOff;
  double swing_phase = 0.0;  // KMP phase in [0, 1]
  Eigen::Vector3d swing_foot_position = Eigen::Vector3d::Zero();  // world, z up from the ground
  Eigen::Vector3d swing_foot_velocity = Eigen::Vector3d::Zero();  // world, m/s
  KmpStatus swing_status = KmpStatus::kOk;  // of the last Start/Replan/Evaluate

  qcqp::QcqpSummary qcqp_summary;  // of the last solve

  // push anticipation (LoopOptions::push_anticipation_s > 0; else zero): the external acceleration f/m estimated
  // this tick (world, m/s^2, per axis zero below push_detection_threshold) and the one the last solve anticipated
  Eigen::Vector2d push_acceleration = Eigen::Vector2d::Zero();
  Eigen::Vector2d push_acceleration_at_solve = Eigen::Vector2d::Zero();
  // ... and the detection threshold in use per axis (m/s^2): push_detection_threshold or 4x the estimate's noise
  Eigen::Vector2d push_threshold = Eigen::Vector2d::Zero();

  // sensor faults (SensorFaultOptions): this tick's bits, the bits seen since Reset, the CoM actually used
  std::uint32_t faults = 0;
  std::uint32_t faults_seen = 0;
  bool com_predicted = false;      // the CoM below is the LIP prediction, not the sample
  double prediction_age_s = 0.0;   // time since the last valid CoM sample when predicted, else 0
  Eigen::Vector2d com_position_used = Eigen::Vector2d::Zero();  // world
  Eigen::Vector2d com_velocity_used = Eigen::Vector2d::Zero();
  Eigen::Vector2d cop_used = Eigen::Vector2d::Zero();            // world, after the CoP policy

  // counters since Reset
  int num_solves = 0;
  int num_replans = 0;
  int num_rejected = 0;
  int num_discarded_solves = 0;     // QCQP results that were unusable (non-finite, T <= 0): the previous kept
  int num_ground_clamps = 0;        // ticks with swing_ground_clamped (should stay ~0)
  int num_retimes = 0;              // swings re-timed (SwingSafetyOptions::retime_on_capture_loss)
  int num_retime_attempts = 0;      // solves that tried the re-timing's candidates (re-timed or not)
  double max_ground_clamp_depth = 0.0;  // m, the deepest commanded z that was lifted to 0
  std::array<int, kNumSensorFaults> fault_ticks{};  // ticks with bit i of `faults` set
  int num_faulted_ticks = 0;        // ticks with any fault
  int num_degraded_ticks = 0;       // ticks with status kDegraded
  double max_prediction_age_s = 0.0;
};

// The gait planner a 500 Hz controller calls (issue 3, Sec. III-V). Model/workspace split:
// construction validates the options (throws gaitsynth::Error "field = value violates rule") and
// allocates everything (QCQP solver, KMP adaptation workspace, footstep plan); Reset and Tick are
// noexcept, allocation-free and log-free.
//
// Each tick: apply the sensor-fault policy (SensorFaultOptions: predict a bad CoM sample with the LIP, clamp the
// CoP onto the foot, reject an unusable time stamp and hold the previous output); switch the step when
// t_e reaches the optimized T (the swing foot lands at d_i + s, which becomes the support, the
// QCQP warm start is reset); run the QCQP at each step switch and every qcqp_period_s, in the
// support frame with s_ref = d^ref_{i+1} - d_i (eq. 9, d_i the ACTUAL support foot) and T_ref of the
// plan; start, re-adapt (when the landing point or T changed) and evaluate the KMP swing.
// Swing safeguards (SwingSafetyOptions): once the foot swings the QCQP may move the landing only within what
// the foot can reach in its remaining swing time, and not at all after the commit late in the swing;
// next_footstep and step.s_x/s_y are always where the foot is sent; the touchdown is kept past the apex and the
// swing never shortened below SwingSafetyOptions::min_swing_duration_fraction (issue 12);
// the commanded foot never goes under the floor (counted in num_ground_clamps).
// After touchdown (t_e >= (1 + f)/2 T) the step is committed: no re-solve until the switch.
class Planner {
 public:
  // `kmp` must outlive the planner (one immutable model may serve many planners).
  Planner(const PlannerOptions& options, const Kmp& kmp, const SwingSafetyOptions& safety = {},
          const SensorFaultOptions& faults = {});
  // Builds and owns the Kmp; the swing convention comes from model.conventions.swing_convention
  // ("left..." or "right..."; empty keeps options.swing.model_swings_left_foot).
  static std::unique_ptr<Planner> Create(const PlannerOptions& options, const KmpModel& model,
                                         const SwingSafetyOptions& safety = {},
                                         const SensorFaultOptions& faults = {});
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  // Back to step 0 starting at time t0 (the plan's time origin). Also done by the constructor with t0 = 0.
  void Reset(double t0 = 0.0) noexcept;
  // One control cycle. Never throws, allocates or logs; every output is finite.
  void Tick(const PlannerInput& input, PlannerOutput* output) noexcept;

  // Reference LIP state at time t of the planner's clock (plan time t - t0): where a simulator
  // starts so that it is ON the reference trajectory.
  ReferenceState ReferenceStateAt(double t) const noexcept;

  const PlannerOptions& options() const noexcept { return options_; }
  const SwingSafetyOptions& safety() const noexcept { return safety_; }
  const SensorFaultOptions& fault_options() const noexcept { return faults_; }
  const FootstepPlan& plan() const noexcept { return plan_; }
  const PlannerOutput& last_output() const noexcept { return out_; }
  double omega() const noexcept { return omega_; }

 private:
  Planner(const PlannerOptions& options, std::unique_ptr<Kmp> kmp, const SwingSafetyOptions& safety,
          const SensorFaultOptions& faults);
  bool CheckInput(const PlannerInput& in, PlannerStatus* status) const noexcept;
  // SensorFaultOptions policy: false if the tick is rejected; else *used is the input to plan from
  bool FilterInput(const PlannerInput& in, PlannerInput* used, PlannerStatus* status) noexcept;
  void CountFaults() noexcept;  // this tick's faults into the counters
  // push anticipation (LoopOptions::push_anticipation_s): the external acceleration from this tick's sample
  void ObservePush(const PlannerInput& in, bool sample_valid) noexcept;
  void SwitchStep(double t) noexcept;
  bool SwitchDue(double t) const noexcept;  // a tick at t switches the step
  void Solve(const PlannerInput& in, double t_e) noexcept;
  void UpdateSwing(double t_e) noexcept;
  void FillOutput(double t, double t_e) noexcept;
  void MakeTargets(SwingTargets* targets) const noexcept;
  Eigen::Vector3d ToKmp(const Eigen::Vector3d& p_W) const noexcept;   // world -> KMP frame
  Eigen::Vector3d FromKmp(const Eigen::Vector3d& p_K) const noexcept; // KMP frame -> world
  Eigen::Vector3d VelocityFromKmp(const Eigen::Vector3d& v_K) const noexcept;
  Eigen::Vector3d VelocityToKmp(const Eigen::Vector3d& v_W) const noexcept;
  void ClampToGround() noexcept;
  void Commit(double t_e) noexcept;
  // the earliest end of the step the swing allows at t_e (SwingSafetyOptions::bound_touchdown), 0 if none
  double EarliestStepEnd(double t_e) const noexcept;
  bool PastApex(double t_e) const noexcept;  // the swing foot is past the via-point's phase
  // SwingSafetyOptions::retime_on_capture_loss after a usable solve of `s` at t_e
  void RetimeOnCaptureLoss(qcqp::QcqpState s, double t_e) noexcept;
  // the landing box of the QCQP state once the foot swings, for t_rem of swing left (SwingSafetyOptions)
  void SetLandingBox(double t_rem, qcqp::QcqpState* s) const noexcept;
  Eigen::Vector2d Landing() const noexcept;  // where the swing foot lands: the committed/adapted point once it swings

  std::unique_ptr<Kmp> owned_kmp_;
  PlannerOptions options_;
  SwingSafetyOptions safety_;
  double omega_;
  FootstepPlan plan_;
  qcqp::QcqpSolver solver_;
  SwingTrajectory swing_;

  // timeline
  double t0_ = 0.0;
  double t_last_ = 0.0;
  bool started_ = false;
  int step_ = 0;
  double step_start_ = 0.0;
  double t_last_solve_ = 0.0;
  // actual footsteps (world)
  Eigen::Vector2d d_prev_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d d_ = Eigen::Vector2d::Zero();
  // current solution and the state it was computed from (support frame)
  qcqp::QcqpSolution solution_;
  lip::LipState state_at_solve_;
  double t_e_at_solve_ = 0.0;
  // swing
  double lift_off_ = 0.0;       // t_e of the lift-off of this step
  double touchdown_ = 0.0;      // t_e of the planned touchdown (swing time frame: touchdown_ - lift_off_)
  double swing_duration_at_lift_off_ = 0.0;  // touchdown_ - lift_off_ when the swing started
  bool swing_started_ = false;
  bool swing_valid_ = false;    // the KMP holds an adapted trajectory for this swing
  Eigen::Vector2d planned_landing_ = Eigen::Vector2d::Zero();  // world, of the current adaptation
  double planned_T_ = 0.0;
  Eigen::Vector3d swing_p_W_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d swing_v_W_ = Eigen::Vector3d::Zero();
  bool committed_ = false;  // landing point and touchdown committed (SwingSafetyOptions::commit_phase)
  double blend_start_ = 0.0;  // t_e of the commit
  Eigen::Vector3d landing_correction_ = Eigen::Vector3d::Zero();  // world, blended in after the commit
  bool descending_ = false;   // the swing follows descent_ from t_e = descent_start_ (retime_on_capture_loss)
  // the capture violation of this swing's last attempt that did not re-time (-inf: none; set by Reset, SwitchStep)
  double retime_tried_at_ = 0.0;
  SwingDescent descent_;
  double descent_start_ = 0.0;

  // sensor faults (SensorFaultOptions, FilterInput): the CoM estimate used at t_last_ (world), the CoP applied
  // since (the last reference), the last finite sample and the LIP prediction from its first repetition
  SensorFaultOptions faults_;
  lip::LipState estimate_;
  Eigen::Vector2d cop_applied_ = Eigen::Vector2d::Zero();
  double last_valid_t_ = 0.0;  // time of the last valid CoM sample
  bool have_sample_ = false;
  Eigen::Vector2d sample_c_ = Eigen::Vector2d::Zero(), sample_cdot_ = Eigen::Vector2d::Zero();
  double sample_t_ = 0.0;      // when sample_ was first seen
  int repeats_ = 0;            // consecutive ticks (with time advancing) that repeated sample_
  // the LIP prediction from the first occurrence of sample_, advanced on every accepted tick since (with the
  // CoP applied over each interval, so across a step switch too)
  lip::LipState repeat_prediction_;
  bool frozen_ = false;
  int gap_ticks_ = 0;          // consecutive ticks beyond a time gap (gap_confirm_ticks)
  double gap_t_ = 0.0;         // stamp of the last of them

  // push anticipation (ObservePush): the last valid CoM sample (world) and its time
  lip::LipState push_sample_;
  double push_sample_t_ = 0.0;
  bool have_push_sample_ = false;
  Eigen::Vector2d push_raw_prev_ = Eigen::Vector2d::Zero();  // the previous tick's estimate before the filter
  bool push_raw_prev_valid_ = false;
  Eigen::Vector2d push_noise_var_ = Eigen::Vector2d::Zero();  // variance of the estimate's noise (per axis)
  int push_noise_count_ = 0;                                  // changes averaged into it (capped)

  PlannerOutput out_;
};

}  // namespace gaitsynth::planner
