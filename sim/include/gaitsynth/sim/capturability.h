#pragma once

#include <string>
#include <vector>

#include "gaitsynth/qcqp/qcqp_options.h"
#include "gaitsynth/sim/scenario.h"

namespace gaitsynth::sim {

// Capturability of the LIP (eq. 1) under the Table V bounds, in terms of the divergent component of motion
// (DCM, capture point) xi = c + cdot / omega. With the CoP p constant over a step of duration T and E = e^{omega T},
// xi' = omega (xi - p) gives xi(T) = p + (xi(0) - p) E. Offsets d are taken from the stance-foot centre at the
// start of a step; at touchdown the next foot becomes the stance, so per axis (step map):
//   sagittal x:  d' = p + (d - p) E - s_x                   (x forward)
//   lateral  w:  d' = |s_y| - p_w - (d - p_w) E              (w toward the swing side, i.e. inward:
//                                                             w = -y on left support, w = +y on right support)
// The lateral map flips sign because "inward" of the new stance foot points the other way. The minimum width
// |s_y| >= 0.11 m forbids crossover steps, which is what makes outward (toward the stance foot's outer edge)
// offsets so hard to recover.
//
// Regions, all intervals of d (each step's (p, s, T) chosen freely within the bounds):
//  - viability kernel: offsets from which some infinite step sequence keeps d bounded (walking on, never standing
//    still: the planner always steps within T_max). The largest fixed point of V = Pre(V) (interval iteration).
//  - N-step capture region C_N (Koolen et al.): offsets from which the DCM can be brought into the stance foot's
//    CoP box within N steps (then the robot can stop over that foot); C_0 is the CoP box, C_N = C_{N-1} u Pre(C_{N-1}).
//    C_inf (the capture basin) is their limit.
//  - recoverable region: kernel u C_inf, the states from which no fall is forced.
// Pre is exact: for a fixed target interval the preimage bounds are bilinear in (p, s, 1/E), so their extremes are
// attained at the corners of the (p, s, T) box (evaluated, no case analysis).
// Closed forms (E_min = e^{omega T_min}): forward d*_x = p_max + s_max / (E_min - 1) = 0.117 m, backward
// p_min + s_min / (E_min - 1) = -0.042 m; lateral see LateralKernelClosedForm(): [-0.049, +0.091] m.

// Table V bounds used by the analysis.
struct CapturabilityBounds {
  double g = 9.81;            // m/s^2
  double z_c = 0.89;          // Sec. V: Z_c = 0.89 m
  double s_x_min = -0.05;     // Table V
  double s_x_max = 0.2;       // Table V
  double s_y_abs_min = 0.11;  // Table V
  double s_y_abs_max = 0.26;  // Table V
  double T_min = 0.5;         // Table V
  double T_max = 1.2;         // Table V
  double p_x_min = -0.03;     // Table V
  double p_x_max = 0.07;      // Table V
  // left foot's CoP box in y (outer edge +0.05), mirrored for the right foot: in w (inward) [-p_y_max, -p_y_min]
  double p_y_min = -0.04;     // Table V
  double p_y_max = 0.05;      // Table V

  // The bounds of a QCQP configuration; throws gaitsynth::Error if its CoP box is not mirrored for the right foot.
  static CapturabilityBounds FromQcqp(const qcqp::QcqpOptions& options);
  bool Validate(std::string* error) const;
};

struct Interval {
  double lo = 0.0;
  double hi = 0.0;
  bool Contains(double v) const noexcept { return v >= lo && v <= hi; }
  bool Contains(double v, double margin) const noexcept { return v >= lo - margin && v <= hi + margin; }
  double width() const noexcept { return hi - lo; }
  bool Intersects(const Interval& o) const noexcept { return o.lo <= hi && o.hi >= lo; }
};

enum class DcmAxis { kSagittal, kLateral };

class CapturabilityAnalysis {
 public:
  // Validates the bounds (throws gaitsynth::Error) and computes the regions.
  explicit CapturabilityAnalysis(const CapturabilityBounds& bounds);

  const CapturabilityBounds& bounds() const noexcept { return bounds_; }
  double omega() const noexcept { return omega_; }

  // CoP box along an axis (lateral: in w).
  Interval CopBox(DcmAxis axis) const noexcept;
  // Step-length bounds along an axis (lateral: |s_y|).
  Interval StepBox(DcmAxis axis) const noexcept;

  // One step: the offsets d at the current time from which some (p, s, dT) with dT in [dT_lo, dT_hi] maps into
  // `target` at the next step's start. Empty target => {lo > hi}.
  Interval Preimage(DcmAxis axis, const Interval& target, double dT_lo, double dT_hi) const noexcept;

  // Regions at the start of a step (dT in [T_min, T_max] for the first step too).
  Interval ViabilityKernel(DcmAxis axis) const noexcept { return kernel_[Index(axis)]; }
  Interval CaptureRegion(DcmAxis axis, int n) const noexcept;  // n >= 0; n > kMaxSteps: the basin
  Interval CaptureBasin(DcmAxis axis) const noexcept { return basin_[Index(axis)]; }

  // Regions at elapsed time t_e of the current step: the current step can still last dT in
  // [max(T_min - t_e, 0), max(T_max - t_e, 0)]; a state already in the CoP box is 0-step capturable.
  Interval ViableAt(DcmAxis axis, double t_e) const noexcept;
  Interval CapturableAt(DcmAxis axis, double t_e, int n) const noexcept;  // n < 0: basin
  // kernel u basin at t_e: outside it a fall is certain whatever the controller does.
  Interval RecoverableAt(DcmAxis axis, double t_e) const noexcept;
  // Both axes with one shared duration of the current step (a necessary condition: later steps are treated per
  // axis). Checks dT on a grid of `samples` points plus the ends.
  bool JointlyRecoverableAt(double d_x, double d_w, double t_e, int samples = 2001) const noexcept;
  // The same restricted (issue 15's diagnostic): captured within n steps, the current one included (n >= 1: the
  // next stance must start in C_{n-1} per axis, or both axes are in the CoP box now; n < 0: JointlyRecoverableAt),
  // with the current step lasting until at least T_lo (s since its start; T_min when smaller).
  bool JointlyCapturableAt(double d_x, double d_w, double t_e, int n, double T_lo = 0.0,
                           int samples = 2001) const noexcept;
  // ... for a DCM offset that can be anywhere in d_x x d_w (what a controller reaches with the CoP it chooses)
  bool JointlyCapturableAt(const Interval& d_x, const Interval& d_w, double t_e, int n, double T_lo = 0.0,
                           int samples = 2001) const noexcept;

  // Closed forms of the kernel (tests cross-check them against the iteration and a brute-force search).
  double SagittalKernelForwardClosedForm() const noexcept;   // p_max + s_max / (E_min - 1)
  double SagittalKernelBackwardClosedForm() const noexcept;  // p_min + s_min / (E_min - 1)
  // The lateral kernel: w_hi = (A - w_lo) / E_min with A = S_max + p_w,max (E_min - 1) (inward corner at T_min),
  // w_lo = (B - w_hi) / E_max with B = S_min + p_w,min (E_max - 1) (outward corner at T_max), solved jointly.
  Interval LateralKernelClosedForm() const noexcept;

  static constexpr int kMaxSteps = 64;

 private:
  static int Index(DcmAxis axis) noexcept { return axis == DcmAxis::kSagittal ? 0 : 1; }

  CapturabilityBounds bounds_;
  double omega_ = 1.0;
  Interval kernel_[2];
  Interval basin_[2];
  std::vector<Interval> capture_[2];  // C_0 .. C_kMaxSteps
};

// What a push bound assumes beyond the Table V bounds (issue 15's diagnostic; each restriction gives the bound of
// a more limited controller, so the gap between a controller and the bound can be attributed).
struct PushBoundOptions {
  // captured within this many steps, the step of the push included (the N-step capture regions, no walking on
  // forever); < 0: no limit (the recoverable region, kernel u basin)
  int max_steps = -1;
  // the CoP stays at the reference's (the foot centre of the periodic gait) for the first this many seconds of the
  // push, then moves to the edge opposing it: what a QCQP re-solved every 0.05 s does when the push starts just
  // after a solve (it holds the CoP of the un-pushed state)
  double cop_frozen_s = 0.0;
  // the step of the push lasts at least this long (s since its start; <= T_min: no further bound), e.g. the
  // planner's swing-duration floor (planner.h SwingSafetyOptions, QcqpState::T_lo)
  double T_lo = 0.0;
};

// The effect of one scenario push on the reference trajectory (periodic gait of its step, CoP at the foot
// centre), integrated exactly: the DCM change at the push end is (a / omega^2) (e^{omega tau} - 1), a = F / m,
// whatever the CoP does; it is compared with the recoverable region at the push end's elapsed time.
struct PushAnalysis {
  std::string label;
  double onset = 0.0, end = 0.0;
  int step_index = 0;          // 0-based reference step containing the push end
  bool right_support = true;
  double t_e_end = 0.0;        // elapsed time of that step at the push end
  double delta_x = 0.0, delta_w = 0.0;  // DCM change (support frame; w inward)
  double d_x = 0.0, d_w = 0.0;          // DCM offset from the stance foot at the push end
  double ref_d_x = 0.0, ref_d_w = 0.0;  // the same without the push, CoP at the edge opposing the push
  Interval limit_x, limit_w;            // RecoverableAt(t_e_end)
  bool within_x = false, within_w = false, within_joint = false;
  // largest force scale k >= 0 with ref + k delta inside the limits (per axis; joint: shared duration)
  double max_scale_x = 0.0, max_scale_w = 0.0, max_scale_joint = 0.0;
  // the diagnostic of issue 15 (joint, PushBoundScale): captured within N = 1, 2, 3 steps; the CoP frozen for the
  // first kDiagnosticCopFrozen s of the push (any N, and within N = 1, 2, 3 steps)
  static constexpr double kDiagnosticCopFrozen = 0.05;  // s, Sec. V: the QCQP's sampling time dt
  double max_scale_steps[3] = {0.0, 0.0, 0.0};
  double max_scale_cop_frozen = 0.0;
  double max_scale_cop_frozen_steps[3] = {0.0, 0.0, 0.0};
};

// The largest force scale k >= 0 of `push` (of `scenario`) whose DCM offset at the push end, from the reference
// state with the best CoP during the push (after options.cop_frozen_s), is jointly capturable under `options`
// (bisection to 1e-12 relative; the set of such k is assumed to be an interval containing 0, as for
// max_scale_joint). 1e9 when the push moves nothing.
double PushScaleBound(const Scenario& scenario, const Push& push, const CapturabilityAnalysis& analysis, double mass,
                      const PushBoundOptions& options);

// Each push of `scenario` for a robot of mass `mass`, assuming the robot is on the reference when it comes and
// the best CoP during the push (upper bounds on what any controller within the bounds can recover from).
std::vector<PushAnalysis> AnalyzePushes(const Scenario& scenario, const CapturabilityAnalysis& analysis,
                                        double mass);

// Text report: kernel, capture regions N = 0..5, basin, regions vs elapsed time, and the pushes.
std::string CapturabilityReport(const CapturabilityAnalysis& analysis, const std::vector<PushAnalysis>& pushes);
// The same as JSON (an object).
std::string CapturabilityJson(const CapturabilityAnalysis& analysis, const std::vector<PushAnalysis>& pushes);

}  // namespace gaitsynth::sim
