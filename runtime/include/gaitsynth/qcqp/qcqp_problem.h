#pragma once

#include <cmath>
#include <cstdint>

#include "gaitsynth/qcqp/box_qp_2d.h"
#include "gaitsynth/qcqp/capture_region.h"
#include "gaitsynth/qcqp/qcqp_options.h"
#include "gaitsynth/qcqp/qcqp_types.h"

namespace gaitsynth::qcqp {

// The QCQP of Sec. III.B for one measured state: data, cost, gradient and constraints, shared by
// both solvers. Plain data, no allocation; Setup() is noexcept.
//
// Cost, per axis gamma in {x, y} (support frame), plus the duration terms of eq. (7)-(8):
//   sigma_s/2 (s - s_ref)^2 + sigma_p/2 p^2 + sigma_c/2 (c(T) - c_ref)^2
//   + sigma_cdot/2 (cdot(T) - cdot_ref)^2 + sigma_b/2 r_b^2 (below)
//   + sigma_t_ch/2 (t_ch - t_ch_ref)^2 + sigma_t_sh/2 (t_sh - t_sh_ref)^2
// with c(T), cdot(T) from eq. (5) and c_ref = s_ref/2 (8). Eq. (8) gives no cdot_ref; we use the
// touchdown velocity of the periodic reference gait (lip/periodic_gait.h): cdot_x_ref =
// omega (s_x_ref/2) coth(omega T_ref/2), cdot_y_ref = omega (s_y_ref/2) tanh(omega T_ref/2).
//
// Stepping coupling (ours; the printed cost never moves s, see issue 3): a soft penalty on the
// divergent component of motion xi = c + cdot/omega. By (5), xi(T) = (xi_e - p) e^{omega dT} + p with
// xi_e = c_e + cdot_e/omega, affine in (s, p) for a fixed dT, so the per-dT problem stays a convex QP.
// (1) What it tracks: the plan's absolute DCM. b_ref is the touchdown offset xi(T) - s of the plan's
// periodic gait for the PLANNED step s_nom (QcqpState::s_x_nom), with the CoP at the foot centre:
//   b_x_ref = (s_x_nom/2)(coth(omega T_ref/2) - 1),  b_y_ref = (s_y_nom/2)(tanh(omega T_ref/2) - 1);
// taking it from eq. (9)'s corrected s_ref instead shifts the target with every footstep error and
// made the pinned-CoP loop oscillate without decay (measured: s_x 0.118, 0.097, 0.070, 0.107, 0.130,
// ... after a 5 N push).
// (2) One-step preview: the residual is the DCM error at the end of the NEXT step, assuming its CoP at
// the next foot centre and duration T_ref, divided by E_n = e^{omega T_ref}:
//   r_b = xi(T) - kappa s - (b_ref + (1 - kappa) s_ref),  kappa = 1 - 1/E_n   (QcqpOptions::dcm_preview)
// (on the plan r_b = 0, since b_ref E_n = s_next + b_next on the periodic gait). With sigma_b >> sigma_s the
// step is placed at s_ref + eps/kappa for a DCM error eps at touchdown, the two-step deadbeat of the step-
// to-step map of the LIP with the CoP at the foot: the next touchdown DCM and the footstep after it are
// back on the plan. Without the preview (kappa = 1) the step corrects at most eps, and the error left,
// (1 - g) eps, grows by E_n during the next step, g = sigma_b/(sigma_s + sigma_b).
// (3) Weight: asking the un-previewed error to at least halve per step up to T_max, (1 - g) e^{omega T_max}
// <= 1/2, gives sigma_b/sigma_s >= 2 e^{omega T_max} - 1 = 106 (Table V); we take sigma_b = 100 sigma_s.
// Measured (max recoverable push scale, Sec. V.A / V.B.2, without (1), (2)): sigma_b = sigma_s 0.31 /
// 0.62, 10 sigma_s 0.61 / 0.67, 100 sigma_s 0.61 / 1.08, 1000 sigma_s 0.61 / 1.18. A hard capture
// constraint instead would be infeasible for the paper's pushes.
// On the reference trajectory every residual is zero, so the reference is a fixed point.
//
// Capture-aware mode (issue 15, QcqpOptions::capture_constraint; beyond the paper). The paper's cost sees one
// step; the capture region of the bounds (capture_region.h) says which touchdown states the later steps can still
// recover from. Per axis the DCM offset at touchdown from the next stance foot,
//   r = xi(T) - s = xi_e E + (1 - E) p - s   (E = e^{omega dT}; on the y axis w = +r on left support, -r on right),
// is affine in (s, p) for a fixed dT: the constraint r in [r_lo, r_hi] (the region shrunk by capture_margin, in the
// support frame) cuts each per-dT box QP by two parallel lines, and the next foot's region does not depend on the
// current dT, so the per-dT problems stay convex 2-variable QPs and the 1-D search over dT survives. It always uses
// the true dynamics of (5) (also with bilinear_form = linearized, whose cost freezes the CoP in the products). It
// enters as the exact L1 penalty sigma_cap dist(r, [r_lo, r_hi]) (sigma_cap = capture_penalty), solved exactly per
// dT by convexity (value_function.h): the box QP's optimum z0 if r(z0) is inside; else, with r(z0) beyond r_b (the
// violated end), the optimum lies on that side of the line r = r_b (the segment from it to z0 crosses the line where
// the cost is no higher), so it is the box QP of cost + sigma_cap (r - r_b) sgn (a shifted linear term) if that
// stays beyond r_b, and otherwise the cost's minimum on the segment of r = r_b inside the box (1-D). Where some
// (s, p) of the box reaches the region and the multiplier of r = r_b stays below sigma_cap this is the hard
// constraint; elsewhere (no admissible choice reaches the region) it minimizes the distance first, the cost after:
// the stated soft fallback, never infeasible. dV/du by the envelope theorem with the multiplier lambda of r
// (sigma_cap sgn off the line, from stationarity on it), d2V/du2 along the active set. On the reference gait r is
// inside (x 0.011, w 0.018 m, region x [-0.042, 0.117], w [-0.050, 0.091] m for Table V), so the plan stays a fixed
// point.
//
// Swing-foot velocity limits (Table V): sdot_min dT <= s - f <= sdot_max dT, f the current
// swing-foot position; linear in s for a fixed dT. Since the reachable interval grows with dT,
// the dT that satisfy it together with the step bounds form [dT_feasible, dT_max]; when that is
// empty the limits are dropped for this solve (summary.swing_velocity_relaxed).
class QcqpProblem {
 public:
  struct Axis {
    double c_e = 0, cdot_e = 0, p_e = 0, xi_e = 0;  // measured state (support frame)
    double s_ref = 0, c_ref = 0, cdot_ref = 0, b_ref = 0;
    double s_min = 0, s_max = 0, p_min = 0, p_max = 0;
    double f = 0, v_min = 0, v_max = 0;  // swing-foot position, velocity limits
    double sigma_s = 0, sigma_p = 0, sigma_c = 0, sigma_cdot = 0, sigma_b = 0;
    // derived in Setup(): the true form has pb = 1, c0 = c_e; the linearized form (Sec. III.B)
    // freezes the CoP in the products of (5) at its measured value: pb = 0, c0 = c_e - p_e
    double pb = 1, c0 = 0, vw = 0;     // vw = cdot_e / omega
    double a_c = 0, c_ref_eff = 0;     // c(T) residual: a_c s + ... - c_ref_eff (eq. 8 or 6)
    double a_b = -1, b_ref_eff = 0;    // DCM residual: a_b s + ... - b_ref_eff (preview: a_b = -kappa)
    double h_ss = 0, inv_h_ss = 0;     // the s-s entry of the per-dT Hessian (constant)
    double v_min_u = 0, v_max_u = 0;   // velocity limits per unit u: v / omega
    // capture-aware mode: the true DCM now (c_e + cdot_e / omega), the interval of r = xi(T) - s (support frame),
    // the penalty per metre outside it (0: mode off)
    double xi_t = 0, cap_lo = -INFINITY, cap_hi = INFINITY, sigma_cap = 0;
  };

  // Builds the problem for `state`. Returns false (and leaves the problem unusable) for a
  // non-finite or absurd state or t_e < 0; t_e > T_max is clamped to T_max.
  bool Setup(const QcqpOptions& options, const QcqpState& state) noexcept;
  // The capture region of options' bounds (capture_region.h), cached: recomputed only when the bounds differ from the
  // last call's. Setup calls it in the capture-aware mode; QcqpSolver calls it at construction, so that its solves
  // only compare the bounds.
  const CaptureRegion& PrepareCapture(const QcqpOptions& options) noexcept;
  bool capture() const noexcept { return capture_; }

  double omega() const noexcept { return omega_; }
  double t_e() const noexcept { return t_e_; }
  bool elapsed_time_clamped() const noexcept { return t_e_clamped_; }
  bool velocity_relaxed() const noexcept { return velocity_relaxed_; }
  // u = omega dT. Eq. (13): [u_duration_min, u_max]; u_min additionally satisfies the
  // swing-foot velocity limits.
  double u_duration_min() const noexcept { return u_duration_min_; }
  double u_min() const noexcept { return u_min_; }
  double u_max() const noexcept { return u_max_; }
  const Axis& axis(int i) const noexcept { return axis_[i]; }
  // The u in (u_min, u_max) where a swing-velocity bound meets a step bound (sorted): there dV/du
  // jumps up (the velocity limit stops binding); V is C^1 elsewhere.
  int num_kinks() const noexcept { return num_kinks_; }
  double kink(int k) const noexcept { return kinks_[k]; }
  // the bound that meets its step bound at kink k: 2 axis + (0: the lower, f + v_min dT = s_min;
  // 1: the upper, f + v_max dT = s_max)
  int kink_bound(int k) const noexcept { return kink_bound_[k]; }

  // The per-dT subproblem of axis i (0 = x, 1 = y) at u = omega dT, E = e^u.
  void AxisQp(int i, double u, double E, BoxQp2d* qp) const noexcept;
  // The duration terms of (7) at t_ch, t_sh and their derivative along u (t_ch' = t_sh, t_sh' = t_ch).
  double TimeCost(double t_ch, double t_sh, double* d_du) const noexcept {
    const double rc = t_ch - t_ch_ref_, rs = t_sh - t_sh_ref_;
    *d_du = sigma_t_ch_ * rc * t_sh + sigma_t_sh_ * rs * t_ch;
    return 0.5 * (sigma_t_ch_ * rc * rc + sigma_t_sh_ * rs * rs);
  }
  // ... and its second derivative along u
  double TimeCostCurvature(double t_ch, double t_sh) const noexcept {
    return sigma_t_ch_ * (t_sh * t_sh + (t_ch - t_ch_ref_) * t_ch) + sigma_t_sh_ * (t_ch * t_ch + (t_sh - t_sh_ref_) * t_sh);
  }

  // Value function V(u) = min over (s, p) of the cost at fixed u, its derivative dV/du (envelope
  // theorem, including the motion of active swing-velocity bounds), its second derivative inside the
  // active set at u (Value only; the exact search's Newton steps), and the minimizers.
  struct ValueAtU {
    double u = 0, value = 0, dvalue = 0, d2value = 0;
    double s[2] = {0, 0}, p[2] = {0, 0};
    int s_active[2] = {0, 0}, p_active[2] = {0, 0};
    // capture-aware mode per axis: 0 inside the region, +-1 beyond cap_hi / cap_lo (penalized), +-2 on that end
    int capture_active[2] = {0, 0};
  };
  void Value(double u, double E, ValueAtU* out) const noexcept;
  // The same V(u) and dV/du without the minimizers.
  double ValueAndSlope(double u, double E, double* dvalue) const noexcept;

  // The cost on the full X = [s_x, s_y, t_ch, t_sh, p_x, p_y] (any t_ch, t_sh; E = t_ch + t_sh),
  // with the analytic gradient if grad != nullptr. Equal to V(u) at the per-dT optimum.
  // In the capture-aware mode the L1 penalty is included (its gradient a subgradient) unless with_capture = false.
  double Objective(const double X[6], double grad[6], bool with_capture = true) const noexcept;
  // The touchdown DCM offset r = xi(T) - s of axis i at X (true dynamics) and its distance outside [cap_lo, cap_hi].
  double CaptureOffset(int i, const double X[6]) const noexcept {
    const Axis& a = axis_[i];
    const double E = X[2] + X[3];                     // t_ch + t_sh = e^{omega dT}
    return a.xi_t * E + (1.0 - E) * X[4 + i] - X[i];  // xi(T) - s, eq. (5)'s true dynamics
  }
  double CaptureDistance(int i, const double X[6]) const noexcept {
    const double r = CaptureOffset(i, X);
    const double above = r - axis_[i].cap_hi, below = axis_[i].cap_lo - r;
    return above > 0.0 ? above : (below > 0.0 ? below : 0.0);
  }
  // The u in [a, b] where the touchdown DCM offset of axis bit / 2 reaches the region from below (bit even: the
  // largest offset over the box, at s's lower bound at u and p_min, meets cap_lo) or from above (bit odd: the
  // smallest, at s's upper bound and p_max, meets cap_hi): where the penalty of the per-dT optimum starts or stops,
  // a kink of V. NaN if that offset does not cross the end on [a, b]. Safeguarded Newton (bisection when a step
  // leaves the bracket), to the rounding of u (at most 60 iterations, no allocation).
  double CaptureKink(int bit, double a, double b) const noexcept;
  // max over both axes of CaptureDistance at the solution (m); 0 when the mode is off
  double CaptureViolation(const QcqpSolution& x) const noexcept;
  // A solution whose touchdown DCM sits on an end of the region is there only up to the rounding of r (~1e-16 m),
  // which the penalty would count: moves s by that excess (at most 1e-12 m, within s's bounds at the solution's dT)
  // so that r lies in the closed region. Larger distances (the soft fallback) are left alone.
  void SnapToCaptureRegion(QcqpSolution* x) const noexcept;
  // Swing-velocity constraints g(X) <= 0 with dT = asinh(t_sh)/omega:
  // [s_x - f_x - v_x_max dT, f_x + v_x_min dT - s_x, same for y]; all -1 when relaxed.
  // jac (row-major 4 x 6) may be null.
  void VelocityConstraints(const double X[6], double g[4], double jac[24]) const noexcept;
  // Box bounds of X: step bounds, (13) on t_ch and t_sh, (15).
  void Bounds(double lb[6], double ub[6]) const noexcept;

  // Solution at u with (s, p); t_ch, t_sh from u so that (14) holds.
  QcqpSolution MakeSolution(double u, const double s[2], const double p[2]) const noexcept;
  // The nearest feasible output to (s_x, s_y, p_x, p_y, T): T clamped to the feasible durations,
  // then s and p clamped to their boxes at that dT.
  QcqpSolution Project(double s_x, double s_y, double p_x, double p_y, double T) const noexcept;
  // Largest violation of the bounds, (13), (14), (15) and the swing-velocity limits at the
  // solution's delta_T (and of T = t_e + delta_T, t_sh = sinh(omega delta_T)), each in its own unit.
  double MaxViolation(const QcqpSolution& x) const noexcept;
  std::uint32_t ActiveConstraints(const QcqpSolution& x, double tolerance) const noexcept;
  double Cost(const QcqpSolution& x) const noexcept;

 private:
  void SBounds(int i, double u, double* lo, double* hi) const noexcept;

  Axis axis_[2];
  double omega_ = 1.0;
  double t_e_ = 0.0;
  double t_ch_ref_ = 1.0, t_sh_ref_ = 0.0;
  double sigma_t_ch_ = 0.0, sigma_t_sh_ = 0.0;
  double u_duration_min_ = 0.0, u_min_ = 0.0, u_max_ = 0.0;
  double kinks_[4] = {0, 0, 0, 0};
  int kink_bound_[4] = {0, 0, 0, 0};
  int num_kinks_ = 0;
  bool linearized_ = false;
  bool chosen_step_com_ = false;
  bool t_e_clamped_ = false;
  bool velocity_relaxed_ = false;
  bool capture_ = false;
  // PrepareCapture's cache: the bounds it was computed for, the region
  double capture_key_[12] = {NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN};
  CaptureRegion capture_region_;
};

}  // namespace gaitsynth::qcqp
