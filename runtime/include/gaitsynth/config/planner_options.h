#pragma once

#include <string>
#include <vector>

#include "gaitsynth/lip/lip_model.h"
#include "gaitsynth/qcqp/qcqp_options.h"
#include "gaitsynth/qcqp/qcqp_types.h"

namespace gaitsynth::planner {

using qcqp::SupportLeg;

// One step of the footstep plan: length s_x, unsigned width |s_y| (the sign follows the support
// leg: right support => the next foot is to the left, s_y > 0) and duration T.
struct StepSpec {
  double s_x = 0.1;       // Sec. V: default step length 0.1 m
  double s_y_abs = 0.206; // Sec. V: default step width 0.206 m
  double T = 0.7;         // Sec. V: default step duration 0.7 s
};

// The reference gait of eq. (9): a periodic plan of `num_steps` nominal steps, or an explicit
// per-step list (e.g. Table II's non-periodic plan). Beyond the last planned step the plan steps
// in place (s_x = 0) with the last step's |s_y| and T, so the planner never runs out of steps.
struct GaitOptions {
  // Sec. V.A: the push at 2.1 s hits the 4th step during LEFT support and the push at 4.5 s the
  // 7th step during RIGHT support; with T = 0.7 s the 4th step is t in [2.1, 2.8), so odd steps
  // (1st, 3rd, ...; the 1st is t in [0, 0.7)) are RIGHT support.
  SupportLeg first_support_leg = SupportLeg::kRight;
  StepSpec nominal;         // Sec. V
  int num_steps = 20;       // length of the periodic plan (14 s at T = 0.7 s); ignored if `steps` is set
  std::vector<StepSpec> steps;  // explicit plan; empty => num_steps copies of `nominal`
};

// Swing-leg generation with the KMP (Sec. IV-V).
struct SwingOptions {
  double l_h = 0.07;                     // Sec. V: clearance height of the swing foot (m)
  double single_support_fraction = 0.8;  // Sec. V: "the single support phase took up the 80% of one step"
  // The swing is centred in the step: lift-off at (1 - f)/2 T, touchdown at (1 + f)/2 T
  // (0.1 T and 0.9 T), so the via-point at the middle of the step (Sec. V) is mid-swing (phase 0.5).
  double via_phase = 0.5;
  // variances of the desired points, those of kmp/swing_trajectory.h SwingOptions ("pass through ... precisely",
  // Sec. V). Until issue 12 the targets had 1e-8 / 1e-6: against the trained reference's height variance the KMP then
  // met only ~80 % of the via-point's lift (apex 69.3 instead of 70 mm, measured) and a re-plan beside it left two
  // height maxima in Table II's run; the start's 1e-10 allowed a 1e-5 m jump at a re-plan
  double start_position_variance = 1e-12;  // m^2
  double start_velocity_variance = 1e-10;  // (m/s)^2
  double target_position_variance = 1e-10;  // m^2
  double target_velocity_variance = 1e-8;   // (m/s)^2
  // re-adapt the swing when the landing point moves more than this (m) or T more than this (s)
  double replan_position_tolerance = 1e-4;
  double replan_duration_tolerance = 1e-4;
  // the remaining swing time is never shorter than this (s): a solve that asks for a touchdown
  // earlier than now + this delays the touchdown (and, if needed, the step switch) to it
  double min_swing_remaining_s = 0.02;
  // true: the KMP model describes left-foot swings (y > 0 in the support-foot frame), right-foot
  // swings are mirrored y -> -y (the trainer's conventions.swing_convention "left_foot_swings")
  bool model_swings_left_foot = true;
};

// The per-tick loop.
struct LoopOptions {
  double qcqp_period_s = 0.05;            // Sec. V: "the sampling time for QCQP solution (dt) is 0.05s"
  double switch_time_tolerance_s = 1e-6;  // the step switches at the first tick with t_e >= T - this
  double max_tick_interval_s = 0.1;       // a tick later than this after the previous one is rejected
  // measured inputs beyond these (relative to the support foot) are rejected as absurd
  double max_com_offset = 2.0;  // m, |c - d_i| per axis
  double max_com_speed = 10.0;  // m/s per axis
  double max_cop_offset = 1.0;  // m, |p - d_i| per axis
  // Push anticipation (issue 15, beyond the paper; Planner::ObservePush, docs/capture_aware.md): the external
  // acceleration a = f/m is estimated each tick from the CoM velocity's deviation from the LIP prediction (eq. 3)
  // with the measured CoP (two ticks in a row, the smaller of them; zero below push_detection_threshold or 4x the
  // estimate's own noise); when it changes by more than push_detection_threshold the QCQP solves at once (else every qcqp_period_s), always from the state that the
  // force, held for push_anticipation_s more, is equivalent to (lip::HeldForceOffset). 0: off (the paper: the
  // measured state only). Measured choice with the capture mode: 0.1 s (0.2 s over-reacts on the multibody)
  double push_anticipation_s = 0.0;       // s, h
  double push_detection_threshold = 0.5;  // m/s^2 of |a| per axis (35 N on 69 kg; rounding, model error below)
  // Late re-timing (issue 15, beyond the paper; needs qcqp.capture_constraint; planner.h SwingSafetyOptions has its
  // limits): past the swing's apex, when the kept touchdown leaves the touchdown DCM outside the next foot's capture
  // region, the swing may land earlier along a quintic descent within the foot's speed and acceleration limits
  bool retime_on_capture_loss = false;
};

// Robot and planner configuration, the in-memory form of proto/gaitsynth/planner_config.proto
// (artifacts/config/comanplus.pbtxt spells out every default below).
struct PlannerOptions {
  std::string robot_name = "COMAN+";  // Sec. V
  lip::LipParameters robot;           // Sec. V: mass 69 kg, Z_c = 0.89 m, g = 9.81 m/s^2
  GaitOptions gait;
  SwingOptions swing;
  LoopOptions planner;
  // Table IV weights (lip preset), Table V bounds; g and z_c must equal robot.g and robot.z_c.
  qcqp::QcqpOptions qcqp;

  // True if every field is in range; otherwise writes "<field path> = <value> violates <rule>" to
  // *error, the path as in the config file (e.g. "planner.qcqp_period_s", "qcqp.T_max").
  bool Validate(std::string* error) const;
};

}  // namespace gaitsynth::planner
