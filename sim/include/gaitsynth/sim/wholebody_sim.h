#pragma once

#include <memory>
#include <string>
#include <vector>

#include "gaitsynth/config/planner_options.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/planner/planner.h"
#include "gaitsynth/sim/recovery.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/wholebody_compliance.h"
#include "gaitsynth/sim/wholebody_sensor_noise.h"
#include "gaitsynth/wholebody/wholebody_controller.h"

namespace gaitsynth::sim {

// The MuJoCo simulation of COMAN+ around the whole-body controller (issue 13).
//
// Physics: the MJCF (sim/robots/comanplus/comanplus.xml) stepped at physics_step (1 kHz), one thread, the
// controller every control_period (2 ms, the torques held in between). The only path from the simulator to the
// controller is SensorReadings built from mjData::sensordata (position and velocity sensors of the current step,
// the accelerometer and F/T of the previous one: MuJoCo computes those after the accelerations); with
// oracle_state the controller also gets the ground-truth CoM and CoP (wholebody::OracleState).
// Start: the robot placed in the controller's stand (WholeBodyController::InitialConfiguration: soles flat on
// the planner's first footsteps, CoM at Z_c over their midpoint), settled for settle_duration, then the gait start
// in double support; the planner's t = 0 is the scenario's t = 0.
// Pushes: each scenario push as a force on the pelvis (the base body's CoM, mjData::xfrc_applied) on every physics
// step that starts in [onset, onset + duration); the impulse actually applied is reported.
// Fall (the run stops): the pelvis below fall_pelvis_height, the pelvis (base body) tilted more than fall_tilt_deg, or a contact
// other than sole-floor. Instability (the run stops, unstable = true): a MuJoCo warning (mjData::warning, e.g.
// bad qacc) or a non-finite state; never a silent NaN.
// Recovery, as the LIP simulator judges it (simulator.h): no fall, and from some step at most
// recovery.within_steps after the step in which the last push ends, every later foothold (the sole's true
// position at the step switch) within recovery.footstep_tolerance per axis of the un-pushed run's of the same
// index (at least two steps compared). Without pushes: no fall and every foothold within the tolerance of the
// plan (eq. 9).
struct WholeBodySimOptions {
  std::string model_path = "sim/robots/comanplus/comanplus.xml";
  double physics_step = 0.001;   // s (the MJCF's 1 ms)
  double control_period = 0.002; // s, Sec. V.B: 500 Hz; a multiple of physics_step
  double settle_duration = 0.5;  // s of standing before the gait start
  double duration = -1.0;        // s of walking; < 0: the scenario's
  bool oracle_state = false;     // the controller's estimator reports the ground truth
  bool record = true;            // per-tick samples
  // fall: pelvis height (m; the stand's is 0.905 m at Z_c = 0.82 m), trunk tilt (deg; BaselineWalkingController's
  // dynamics test asserts <= 30)
  double fall_pelvis_height = 0.65;
  double fall_tilt_deg = 30.0;
  wholebody::WholeBodyOptions controller;
  planner::SwingSafetyOptions swing_safety;
  planner::SensorFaultOptions planner_faults;
  // issue 14: seeded sensor noise and faults on the readings (off by default; wholebody_sensor_noise.h) and the
  // series-elastic joints (off by default; wholebody_compliance.h)
  SensorNoiseOptions noise;
  SeriesElasticOptions compliance;

  bool Validate(std::string* error) const;
};

// One control tick (world frame; "true" from MuJoCo, "estimated" from the controller).
struct WholeBodySample {
  double t = 0.0;
  int phase = 0;  // wholebody::ControllerPhase
  int step = 0;
  int support_right = 1;
  double c_x = 0, c_y = 0, c_z = 0, cdot_x = 0, cdot_y = 0;          // true CoM
  double ce_x = 0, ce_y = 0, ce_z = 0, cedot_x = 0, cedot_y = 0;     // estimated CoM
  double c_ref_x = 0, c_ref_y = 0, cdot_ref_x = 0, cdot_ref_y = 0;   // planner (or start) LIP reference
  double c_cmd_x = 0, c_cmd_y = 0;                                   // stabilizer's CoM command
  double p_x = 0, p_y = 0;            // true CoP (contact forces)
  double pm_x = 0, pm_y = 0;          // measured CoP (F/T)
  double p_ref_x = 0, p_ref_y = 0;    // planner CoP reference
  double p_d_x = 0, p_d_y = 0;        // stabilizer's desired CoP
  double support_x = 0, support_y = 0, next_x = 0, next_y = 0;  // planner footsteps
  double s_x = 0, s_y = 0, T = 0;     // current step parameters
  double swing_ref_x = 0, swing_ref_y = 0, swing_ref_z = 0;  // planner swing foot (KMP)
  double swing_x = 0, swing_y = 0, swing_z = 0;              // true sole of the swing-side foot
  int swinging = 0;                   // the swing foot is in the air per the planner
  double trunk = 0;                   // trunk compensation's roll offset (rad)
  double L_x = 0, L_y = 0;             // true centroidal angular momentum (N m s)
  double pelvis_z = 0, tilt_deg = 0;
  double force_x = 0, force_y = 0;    // push
  double a_push_x = 0, a_push_y = 0;  // the planner's estimate of force / mass (planner.push_anticipation_s > 0)
  double max_torque_ratio = 0;
  int ankle_clamped = 0;
  std::vector<double> torque;         // actuator order
  std::vector<double> q, q_ref;       // joint positions and their references, actuator order
  std::vector<double> qpos;           // MuJoCo's qpos (nq: free joint, then the joints), for rendering
};

// One completed step (Table III).
struct WholeBodyStep {
  int index = 0;  // 0-based; the paper's k-th step is index k - 1
  bool right_support = true;
  double start = 0.0, T = 0.0;
  double s_x = 0.0, s_y = 0.0;            // true landing - true stance (s_y signed)
  double foot_x = 0.0, foot_y = 0.0;      // true stance sole
  double landing_x = 0.0, landing_y = 0.0;  // true sole of the landed foot at the switch
  double planned_x = 0.0, planned_y = 0.0;  // the planner's landing point
  double ref_landing_x = 0.0, ref_landing_y = 0.0;  // d^ref_{i+1}
  double planner_s_x = 0.0, planner_s_y = 0.0, planner_T = 0.0;  // the planner's last step parameters
};

struct WholeBodySimResult {
  std::string scenario;
  double push_scale = 1.0;
  bool fell = false;
  double fall_time = -1.0;
  std::string fall_reason;  // "pelvis_height", "tilt", "contact" or ""
  bool unstable = false;    // stopped on a MuJoCo warning or a non-finite state
  std::string message;      // what stopped the run (fall, instability), "" otherwise
  bool recovered = false;
  int recovered_from_step = -1;
  int last_push_step = -1;
  std::string recovery_note;
  double max_footstep_error = 0.0;  // m, over the compared tail (against the plan without pushes)
  double applied_impulse_x = 0.0, applied_impulse_y = 0.0;  // N s, what the pushes actually gave (sum)
  std::vector<double> push_impulse_x, push_impulse_y;         // N s, each push's (scenario order)
  double end_time = 0.0;
  // estimator against ground truth over the walk (horizontal, m and m/s), largest and RMS
  double max_com_position_error = 0.0, rms_com_position_error = 0.0;
  double max_com_velocity_error = 0.0, rms_com_velocity_error = 0.0;
  double max_cop_error = 0.0, rms_cop_error = 0.0;  // measured (F/T) vs contact-force CoP, loaded feet
  // tracking: true CoM vs the planner's LIP reference and vs the stabilizer's command; true sole vs the planner's
  // swing foot (in the air)
  double max_com_tracking_error = 0.0, rms_com_tracking_error = 0.0;
  double max_com_command_error = 0.0;
  double max_swing_error = 0.0, rms_swing_error = 0.0;
  double max_torque_ratio = 0.0;  // |tau| / effort limit, never above 1 (the controller clamps)
  std::string max_torque_joint;   // the joint where it occurred
  int saturated_ticks = 0;        // ticks with a torque clamped at its effort limit
  int ankle_clamped_ticks = 0;    // ticks with a stance ankle at its CoP clamp
  // issue 14: what the noise model injected, and the series-elastic joints' largest spring deflection (rad) and
  // physics steps with a motor torque at its limit
  SensorNoiseCounts noise;
  double max_spring_deflection = 0.0;
  int motor_saturated_steps = 0;
  int warnings = 0;            // MuJoCo warnings counted
  std::string warning_names;   // which
  double wall_time = 0.0;      // s
  double real_time_factor = 0.0;  // simulated / wall time
  double tick_median_us = 0.0, tick_max_us = 0.0;  // controller Tick
  int ticks = 0;
  std::vector<WholeBodyStep> steps;
  std::vector<WholeBodySample> samples;
  std::vector<std::string> joint_names;  // actuator order: the columns of WholeBodySample::torque, q, q_ref
};

// A simulator of one planner configuration: builds the controller (its own model) and the physics model once;
// Run resets both, so bisections reuse them. Deterministic: the same inputs give bitwise the same trajectory.
class WholeBodySimulator {
 public:
  // `options`: final planner options (OptionsForScenario on wholebody::WholeBodyPlannerOptions()). `kmp` must
  // outlive this. Throws gaitsynth::Error on bad options or model files.
  WholeBodySimulator(const planner::PlannerOptions& options, const Kmp& kmp, const WholeBodySimOptions& sim = {});
  ~WholeBodySimulator();
  WholeBodySimulator(const WholeBodySimulator&) = delete;
  WholeBodySimulator& operator=(const WholeBodySimulator&) = delete;

  // The scenario with its forces times push_scale, judged against a cached un-pushed run.
  WholeBodySimResult Run(const Scenario& scenario, double push_scale = 1.0);
  // The raw run without the recovery judgement.
  WholeBodySimResult RunOnce(const Scenario& scenario, double push_scale, bool record);
  // Largest scale in [0, max_scale] that recovers (bisection to `tolerance`; assumes recovery monotone in the
  // scale, checked at the bracket ends). 0 if the un-pushed run does not recover.
  double MaxPushScale(const Scenario& scenario, double tolerance = 0.01, double max_scale = 4.0);

  const wholebody::WholeBodyController& controller() const noexcept { return *controller_; }
  const WholeBodySimResult& reference_run() const noexcept { return recovery_.reference_run(); }

 private:
  struct Physics;

  planner::PlannerOptions options_;
  WholeBodySimOptions sim_;
  std::unique_ptr<wholebody::WholeBodyController> controller_;
  std::unique_ptr<Physics> physics_;
  RecoveryJudge<WholeBodySimResult> recovery_;  // Run, MaxPushScale and the cached un-pushed run
};

// The sensor readings of a MuJoCo state (mjData::sensordata of `model`'s sensors, by RobotModel's addresses) at
// controller time t: the only path from a simulator to the controller. Allocation-free (`readings` sized).
void ReadSensors(const wholebody::RobotModel& model, const mjData_* data, double t,
                 wholebody::SensorReadings* readings) noexcept;

// Per-step table like the paper's Table III (index 1-based, support, s_x, s_y, |s_y|, T, landing error).
std::string WholeBodyStepTable(const WholeBodySimResult& result);
// JSON summary of a run (no samples).
std::string WholeBodySummaryJson(const WholeBodySimResult& result);
// CSV of the samples (one header line) and of the steps.
std::string WholeBodySamplesCsv(const WholeBodySimResult& result);
std::string WholeBodyStepsCsv(const WholeBodySimResult& result);

}  // namespace gaitsynth::sim
