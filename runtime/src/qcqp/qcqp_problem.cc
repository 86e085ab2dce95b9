#include "gaitsynth/qcqp/qcqp_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gaitsynth/lip/periodic_gait.h"
#include "gaitsynth/qcqp/value_function.h"

namespace gaitsynth::qcqp {
namespace {

inline double Clamp(double v, double lo, double hi) noexcept { return v < lo ? lo : (v > hi ? hi : v); }

}  // namespace

bool QcqpProblem::Setup(const QcqpOptions& o, const QcqpState& st) noexcept {
  // reject non-finite and absurd measured states
  const double v[] = {st.t_e, st.c_x, st.c_y, st.cdot_x, st.cdot_y, st.p_x, st.p_y,
                      st.swing_x, st.swing_y, st.s_x_ref, st.s_y_ref, st.T_ref, st.T_lo};
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  if (st.t_e < 0.0 || !(st.T_ref > 0.0)) return false;
  if (std::fabs(st.c_x) > o.max_abs_com_position || std::fabs(st.c_y) > o.max_abs_com_position) return false;
  if (std::fabs(st.cdot_x) > o.max_abs_com_velocity || std::fabs(st.cdot_y) > o.max_abs_com_velocity) return false;
  if (std::fabs(st.p_x) > o.max_abs_cop || std::fabs(st.p_y) > o.max_abs_cop) return false;
  if (std::fabs(st.swing_x) > o.max_abs_swing_foot || std::fabs(st.swing_y) > o.max_abs_swing_foot) return false;
  if (std::fabs(st.s_x_ref) > o.max_abs_swing_foot || std::fabs(st.s_y_ref) > o.max_abs_swing_foot) return false;
  if (st.T_ref > 10.0 * o.T_max) return false;
  // the plan's own step: NaN means "none" (use s_ref); anything else must be a finite, sane step
  for (double nom : {st.s_x_nom, st.s_y_nom}) {
    if (!std::isnan(nom) && !(std::fabs(nom) <= o.max_abs_swing_foot)) return false;
  }

  omega_ = o.Omega();  // Eq. (1)
  linearized_ = o.bilinear_form == BilinearForm::kLinearized;
  chosen_step_com_ = o.final_com_reference == FinalComReference::kChosenStep;
  t_e_clamped_ = st.t_e > o.T_max;
  t_e_ = std::min(st.t_e, o.T_max);

  // duration references of (8); past T_ref the reference is "land now" (dT_ref clamped at 0)
  const double dT_ref = std::max(st.T_ref - t_e_, 0.0);
  const double E_ref = std::exp(omega_ * dT_ref);
  t_ch_ref_ = 0.5 * (E_ref + 1.0 / E_ref);  // Eq. (8): cosh(omega dT_ref)
  t_sh_ref_ = 0.5 * (E_ref - 1.0 / E_ref);  // Eq. (8): sinh(omega dT_ref)
  sigma_t_ch_ = o.weights.sigma_t_ch;
  sigma_t_sh_ = o.weights.sigma_t_sh;

  // x axis
  // touchdown state of the periodic reference gait (lip/periodic_gait.h), one tanh for both axes;
  // tanh(x/2) = -m / (2 + m), m = e^-x - 1 (shared with the DCM preview's kappa below)
  const double expm1_neg = std::expm1(-omega_ * st.T_ref);
  const double tanh_half = -expm1_neg / (2.0 + expm1_neg);
  lip::PeriodicGaitAxis gx, gy;
  gx.end.c = 0.5 * st.s_x_ref;
  gx.end.cdot = omega_ * 0.5 * st.s_x_ref / tanh_half;
  const double s_x_nom = std::isfinite(st.s_x_nom) ? st.s_x_nom : st.s_x_ref;
  const double s_y_nom = std::isfinite(st.s_y_nom) ? st.s_y_nom : st.s_y_ref;
  gx.b = 0.5 * s_x_nom * (1.0 / tanh_half - 1.0);
  gy.end.c = 0.5 * st.s_y_ref;
  gy.end.cdot = omega_ * 0.5 * st.s_y_ref * tanh_half;
  gy.b = 0.5 * s_y_nom * (tanh_half - 1.0);
  Axis& ax = axis_[0];
  ax.c_e = st.c_x, ax.cdot_e = st.cdot_x, ax.p_e = st.p_x;
  ax.vw = st.cdot_x / omega_;  // cdot / omega, for xi_e, xi_t and the residuals below
  ax.xi_e = st.c_x + ax.vw;
  ax.s_ref = st.s_x_ref, ax.c_ref = gx.end.c, ax.cdot_ref = gx.end.cdot, ax.b_ref = gx.b;
  ax.s_min = o.s_x_min, ax.s_max = o.s_x_max;
  ax.p_min = o.p_x_min, ax.p_max = o.p_x_max;
  ax.f = st.swing_x, ax.v_min = o.sdot_x_min, ax.v_max = o.sdot_x_max;
  ax.sigma_s = o.weights.sigma_s_x, ax.sigma_p = o.weights.sigma_p_x, ax.sigma_c = o.weights.sigma_c_x;
  ax.sigma_cdot = o.weights.sigma_cdot_x, ax.sigma_b = o.weights.sigma_b_x;

  // y axis: the sign of s_y by support leg (left support => swing foot lands right, s_y < 0);
  // CoP and swing-velocity bounds given for the left foot, mirrored for the right
  const bool left = st.support_leg == SupportLeg::kLeft;
  Axis& ay = axis_[1];
  ay.c_e = st.c_y, ay.cdot_e = st.cdot_y, ay.p_e = st.p_y;
  ay.vw = st.cdot_y / omega_;
  ay.xi_e = st.c_y + ay.vw;
  ay.s_ref = st.s_y_ref, ay.c_ref = gy.end.c, ay.cdot_ref = gy.end.cdot, ay.b_ref = gy.b;
  ay.s_min = left ? -o.s_y_abs_max : o.s_y_abs_min;
  ay.s_max = left ? -o.s_y_abs_min : o.s_y_abs_max;
  const bool mirror = !left && o.mirror_p_y_for_right_support;
  ay.p_min = mirror ? -o.p_y_max : o.p_y_min;
  ay.p_max = mirror ? -o.p_y_min : o.p_y_max;
  ay.f = st.swing_y;
  ay.v_min = left ? o.sdot_y_min : -o.sdot_y_max;
  ay.v_max = left ? o.sdot_y_max : -o.sdot_y_min;
  ay.sigma_s = o.weights.sigma_s_y, ay.sigma_p = o.weights.sigma_p_y, ay.sigma_c = o.weights.sigma_c_y;
  ay.sigma_cdot = o.weights.sigma_cdot_y, ay.sigma_b = o.weights.sigma_b_y;

  // the reachable box of a swing under way (clamped into the step bounds, so never empty)
  if (st.step_box) {
    const double lo[2] = {st.s_x_lo, st.s_y_lo}, hi[2] = {st.s_x_hi, st.s_y_hi};
    for (int i = 0; i < 2; ++i) {
      if (!std::isfinite(lo[i]) || !std::isfinite(hi[i]) || lo[i] > hi[i]) return false;
      const double l = Clamp(lo[i], axis_[i].s_min, axis_[i].s_max), h = Clamp(hi[i], axis_[i].s_min, axis_[i].s_max);
      axis_[i].s_min = l;
      axis_[i].s_max = h;
    }
  }

  // capture-aware mode: the next stance foot's region of r = xi(T) - s, shrunk by the margin (a point at its middle
  // when the margin leaves nothing), in the support frame: w = r on left support (the next stance is the right
  // foot, whose inward side is +y), w = -r on right support
  capture_ = o.capture_constraint;
  for (Axis& a : axis_) a.xi_t = a.xi_e, a.cap_lo = -INFINITY, a.cap_hi = INFINITY, a.sigma_cap = 0.0;
  if (capture_) {
    const CaptureRegion& g = PrepareCapture(o);
    const double m = o.capture_margin;
    const double x_lo = std::min(g.x_lo + m, 0.5 * (g.x_lo + g.x_hi)), x_hi = std::max(g.x_hi - m, 0.5 * (g.x_lo + g.x_hi));
    const double w_lo = std::min(g.w_lo + m, 0.5 * (g.w_lo + g.w_hi)), w_hi = std::max(g.w_hi - m, 0.5 * (g.w_lo + g.w_hi));
    axis_[0].cap_lo = x_lo, axis_[0].cap_hi = x_hi;
    axis_[1].cap_lo = left ? w_lo : -w_hi, axis_[1].cap_hi = left ? w_hi : -w_lo;
    for (Axis& a : axis_) a.sigma_cap = o.capture_penalty;
  }

  // constants of the per-dT subproblems
  const double kappa = o.dcm_preview ? -expm1_neg : 1.0;  // 1 - e^{-omega T_ref}
  for (Axis& a : axis_) {
    a.pb = linearized_ ? 0.0 : 1.0;
    a.c0 = linearized_ ? a.c_e - a.p_e : a.c_e;
    a.a_c = chosen_step_com_ ? -0.5 : 0.0;
    a.c_ref_eff = chosen_step_com_ ? 0.0 : a.c_ref;
    // DCM preview: xi(T) - kappa s - (b_ref + (1 - kappa) s_ref), kappa = 1 - e^{-omega T_ref}
    a.a_b = -kappa;
    a.b_ref_eff = a.b_ref + (1.0 - kappa) * a.s_ref;
    a.h_ss = a.sigma_s + a.sigma_c * a.a_c * a.a_c + a.sigma_b * a.a_b * a.a_b;
    a.inv_h_ss = 1.0 / a.h_ss;
    a.v_min_u = a.v_min / omega_;
    a.v_max_u = a.v_max / omega_;
  }

  // Eq. (13) in u = omega dT, with the state's earliest end T_lo (the swing's touchdown)
  const double T_floor = std::min(std::max(o.T_min, st.T_lo), o.T_max);
  u_duration_min_ = omega_ * std::max(T_floor - t_e_, 0.0);
  u_max_ = omega_ * (o.T_max - t_e_);
  // swing-velocity limits: the earliest u at which [f + v_min dT, f + v_max dT] meets [s_min, s_max]
  u_min_ = u_duration_min_;
  for (const Axis& a : axis_) {
    if (a.f < a.s_min) u_min_ = std::max(u_min_, omega_ * (a.s_min - a.f) / a.v_max);
    if (a.f > a.s_max) u_min_ = std::max(u_min_, omega_ * (a.f - a.s_max) / (-a.v_min));
  }
  velocity_relaxed_ = u_min_ > u_max_;
  if (velocity_relaxed_) u_min_ = u_duration_min_;
  // kinks of the s interval: f + v_min dT reaches s_min, f + v_max dT reaches s_max
  num_kinks_ = 0;
  if (!velocity_relaxed_) {
    for (int i = 0; i < 2; ++i) {
      const Axis& a = axis_[i];
      const double k[2] = {a.f > a.s_min ? (a.s_min - a.f) / a.v_min_u : -1.0,
                           a.f < a.s_max ? (a.s_max - a.f) / a.v_max_u : -1.0};
      for (int b = 0; b < 2; ++b) {
        if (k[b] > u_min_ && k[b] < u_max_) kinks_[num_kinks_] = k[b], kink_bound_[num_kinks_++] = 2 * i + b;
      }
    }
    for (int i = 1; i < num_kinks_; ++i) {  // insertion sort of at most four
      const double k = kinks_[i];
      const int kb = kink_bound_[i];
      int j = i;
      for (; j > 0 && kinks_[j - 1] > k; --j) kinks_[j] = kinks_[j - 1], kink_bound_[j] = kink_bound_[j - 1];
      kinks_[j] = k, kink_bound_[j] = kb;
    }
  }
  return true;
}

const CaptureRegion& QcqpProblem::PrepareCapture(const QcqpOptions& o) noexcept {
  const double key[12] = {o.g,     o.z_c,     o.s_x_min, o.s_x_max, o.s_y_abs_min, o.s_y_abs_max,
                          o.T_min, o.T_max,   o.p_x_min, o.p_x_max, o.p_y_min,     o.p_y_max};
  if (!std::equal(key, key + 12, capture_key_)) {  // NaN never compares equal: the first call computes
    capture_region_ = ComputeCaptureRegion(o);
    std::copy(key, key + 12, capture_key_);
  }
  return capture_region_;
}

double QcqpProblem::CaptureKink(int bit, double a, double b) const noexcept {
  const Axis& A = axis_[(bit / 2) & 1];
  const bool below = bit % 2 == 0;
  const double p_c = below ? A.p_min : A.p_max, r_end = below ? A.cap_lo : A.cap_hi;
  // the corner's offset r = xi_t E - (E - 1) p - s minus the end, with s's bounds as value_function.h computes them,
  // and its u-derivative
  auto g = [&](double u, double* dg) {
    double lo = A.s_min, hi = A.s_max, dlo = 0.0, dhi = 0.0;
    if (!velocity_relaxed_) {
      const double lo_v = A.f + A.v_min_u * u, hi_v = A.f + A.v_max_u * u;
      if (lo_v > lo) lo = lo_v, dlo = A.v_min_u;
      if (hi_v < hi) hi = hi_v, dhi = A.v_max_u;
      if (lo > hi) lo = hi = 0.5 * (lo + hi), dlo = dhi = 0.5 * (dlo + dhi);
    }
    const double E = std::exp(u);
    *dg = (A.xi_t - p_c) * E - (below ? dlo : dhi);
    return A.xi_t * E - (E - 1.0) * p_c - (below ? lo : hi) - r_end;
  };
  double dg;
  double g_a = g(a, &dg), g_b = g(b, &dg);
  if (g_a == 0.0) return a;
  if (g_b == 0.0) return b;
  if (!((g_a < 0.0) != (g_b < 0.0))) return NAN;  // no crossing (or NaN)
  // safeguarded Newton: Newton's step while it stays inside the bracket, else false position with the Illinois
  // weighting (the root can sit on a kink of s's bounds, where Newton's step leaves the bracket), else bisection
  const bool rising = g_a < 0.0;
  double x = a - g_a * (b - a) / (g_b - g_a);
  int side = 0;
  for (int it = 0; it < 60; ++it) {
    const double g_x = g(x, &dg);
    if (g_x == 0.0) return x;
    if ((g_x < 0.0) == rising) {
      a = x, g_a = g_x;
      if (side == -1) g_b *= 0.5;
      side = -1;
    } else {
      b = x, g_b = g_x;
      if (side == 1) g_a *= 0.5;
      side = 1;
    }
    double xn = x - g_x / dg;
    if (!(xn > a && xn < b)) xn = a - g_a * (b - a) / (g_b - g_a);
    if (!(xn > a && xn < b)) xn = 0.5 * (a + b);
    const double tol = 2.0 * std::numeric_limits<double>::epsilon() * std::fabs(xn);
    if (std::fabs(xn - x) <= tol || b - a <= tol) return xn;
    x = xn;
  }
  return x;
}

double QcqpProblem::CaptureViolation(const QcqpSolution& x) const noexcept {
  if (!capture_) return 0.0;
  const double X[6] = {x.s_x, x.s_y, x.t_ch, x.t_sh, x.p_x, x.p_y};
  return std::max(CaptureDistance(0, X), CaptureDistance(1, X));
}

void QcqpProblem::SnapToCaptureRegion(QcqpSolution* x) const noexcept {
  if (!capture_) return;
  constexpr double kMaxSnap = 1e-12;  // m: rounding only
  double* s[2] = {&x->s_x, &x->s_y};
  const double p[2] = {x->p_x, x->p_y};
  const double E = x->t_ch + x->t_sh;  // e^{omega dT}, as CaptureOffset
  for (int i = 0; i < 2; ++i) {
    const Axis& a = axis_[i];
    double lo = NAN, hi = NAN;  // s's bounds at the solution's dT, once a snap is needed
    for (int it = 0; it < 4; ++it) {
      const double r = a.xi_t * E + (1.0 - E) * p[i] - *s[i];  // CaptureOffset: r = ... - s, a larger s lowers r
      const double excess = r > a.cap_hi ? r - a.cap_hi : (r < a.cap_lo ? r - a.cap_lo : 0.0);
      if (excess == 0.0 || std::fabs(excess) > kMaxSnap) break;
      if (std::isnan(lo)) {
        SBounds(i, omega_ * x->delta_T, &lo, &hi);
        lo = std::max(lo, a.s_min), hi = std::min(hi, a.s_max);
      }
      const double moved = *s[i] + excess;
      const double next = std::nextafter(moved, excess > 0.0 ? INFINITY : -INFINITY);
      if (!(next >= lo && next <= hi)) break;
      *s[i] = next;
    }
  }
}

void QcqpProblem::SBounds(int i, double u, double* lo, double* hi) const noexcept {
  const Axis& a = axis_[i];
  double l = a.s_min, h = a.s_max;
  if (!velocity_relaxed_) {
    const double dT = u / omega_;
    l = std::max(l, a.f + a.v_min * dT);  // Table V: s - f >= sdot_min dT
    h = std::min(h, a.f + a.v_max * dT);  // Table V: s - f <= sdot_max dT
    if (l > h) l = h = 0.5 * (l + h);     // rounding at u = u_min
  }
  *lo = l;
  *hi = h;
}

void QcqpProblem::AxisQp(int i, double u, double E, BoxQp2d* qp) const noexcept {
  const double Einv = 1.0 / E;
  AxisResiduals r;
  MakeAxisResiduals(axis_[i], omega_, E, 0.5 * (E + Einv), 0.5 * (E - Einv), &r);
  FillAxisQp(axis_[i], r, qp);
  SBounds(i, u, &qp->s_lo, &qp->s_hi);
  qp->p_lo = axis_[i].p_min;  // Eq. (15)
  qp->p_hi = axis_[i].p_max;
}

void QcqpProblem::Value(double u, double E, ValueAtU* out) const noexcept {
  const double Einv = 1.0 / E;
  const double ch = 0.5 * (E + Einv), sh = 0.5 * (E - Einv);  // Eq. (4), (14) by construction
  double dv = 0.0;
  const double v = TimeCost(ch, sh, &dv);
  AxisPair pair;
  PackAxes(axis_[0], axis_[1], omega_, velocity_relaxed_, &pair);
  LaneValue<V2> z;
  if (capture_) {
    EvalLanes<V2, true, true>(pair, Splat<V2>(u), Splat<V2>(E), Splat<V2>(Einv), &z);
  } else {
    EvalLanes<V2, true>(pair, Splat<V2>(u), Splat<V2>(E), Splat<V2>(Einv), &z);
  }
  for (int i = 0; i < 2; ++i) {
    out->s[i] = z.s[i];
    out->p[i] = z.p[i];
    out->s_active[i] = z.s[i] <= z.s_lo[i] ? -1 : (z.s[i] >= z.s_hi[i] ? 1 : 0);
    out->p_active[i] = z.p[i] <= axis_[i].p_min ? -1 : (z.p[i] >= axis_[i].p_max ? 1 : 0);
    out->capture_active[i] = static_cast<int>(z.capture_regime[i]);
  }
  out->u = u;
  out->value = v + (z.value[0] + z.value[1]);
  out->dvalue = dv + (z.dvalue[0] + z.dvalue[1]);
  out->d2value = TimeCostCurvature(ch, sh) + (z.d2value[0] + z.d2value[1]);
}

double QcqpProblem::ValueAndSlope(double u, double E, double* dvalue) const noexcept {
  ValueAtU v;
  Value(u, E, &v);
  *dvalue = v.dvalue;
  return v.value;
}

double QcqpProblem::Objective(const double X[6], double grad[6], bool with_capture) const noexcept {
  const double t_ch = X[2], t_sh = X[3];
  const double E = t_ch + t_sh;
  const double pb = linearized_ ? 0.0 : 1.0;
  double g_tch = 0.0, g_tsh = 0.0;
  const double rtc = t_ch - t_ch_ref_, rts = t_sh - t_sh_ref_;
  double f = 0.5 * (sigma_t_ch_ * rtc * rtc + sigma_t_sh_ * rts * rts);  // Eq. (7), duration terms
  g_tch += sigma_t_ch_ * rtc;
  g_tsh += sigma_t_sh_ * rts;
  for (int i = 0; i < 2; ++i) {
    const Axis& a = axis_[i];
    const double s = X[i], p = X[4 + i];
    const double c0 = a.c0, vw = a.vw;  // Setup: c_e (- p_e linearized), cdot_e / omega
    const double cT = c0 * t_ch + vw * t_sh + p * (1.0 - pb * t_ch);         // Eq. (5)
    const double cdT = omega_ * (c0 * t_sh + vw * t_ch) - pb * p * omega_ * t_sh;  // Eq. (5)
    const double xiT = (c0 + vw) * E + p * (1.0 - pb * E);
    const double r_s = s - a.s_ref;
    const double r_c = cT - (chosen_step_com_ ? 0.5 * s : a.c_ref);  // Eq. (8) or (6)
    const double r_cd = cdT - a.cdot_ref;
    const double r_b = xiT + a.a_b * s - a.b_ref_eff;  // DCM coupling
    f += 0.5 * (a.sigma_s * r_s * r_s + a.sigma_p * p * p + a.sigma_c * r_c * r_c + a.sigma_cdot * r_cd * r_cd +
                a.sigma_b * r_b * r_b);
    if (grad != nullptr) {
      grad[i] = a.sigma_s * r_s + a.sigma_c * r_c * (chosen_step_com_ ? -0.5 : 0.0) + a.sigma_b * r_b * a.a_b;
      grad[4 + i] = a.sigma_p * p + a.sigma_c * r_c * (1.0 - pb * t_ch) - a.sigma_cdot * r_cd * pb * omega_ * t_sh +
                    a.sigma_b * r_b * (1.0 - pb * E);
      const double dcoef = c0 - pb * p;
      g_tch += a.sigma_c * r_c * dcoef + a.sigma_cdot * r_cd * omega_ * vw + a.sigma_b * r_b * (dcoef + vw);
      g_tsh += a.sigma_c * r_c * vw + a.sigma_cdot * r_cd * omega_ * dcoef + a.sigma_b * r_b * (dcoef + vw);
    }
  }
  // capture-aware mode: sigma_cap dist(r, [r_lo, r_hi]), r = xi_t E + (1 - E) p - s (a subgradient)
  if (capture_ && with_capture) {
    for (int i = 0; i < 2; ++i) {
      const Axis& a = axis_[i];
      const double r = CaptureOffset(i, X);
      const double sgn = r > a.cap_hi ? 1.0 : (r < a.cap_lo ? -1.0 : 0.0);
      if (sgn == 0.0) continue;
      f += a.sigma_cap * (sgn > 0.0 ? r - a.cap_hi : a.cap_lo - r);
      if (grad != nullptr) {
        const double l = a.sigma_cap * sgn, dr_dE = a.xi_t - X[4 + i];
        grad[i] -= l;
        grad[4 + i] += l * (1.0 - E);
        g_tch += l * dr_dE;
        g_tsh += l * dr_dE;
      }
    }
  }
  if (grad != nullptr) {
    grad[2] = g_tch;
    grad[3] = g_tsh;
  }
  return f;
}

void QcqpProblem::VelocityConstraints(const double X[6], double g[4], double jac[24]) const noexcept {
  if (jac != nullptr) std::fill(jac, jac + 24, 0.0);
  if (velocity_relaxed_) {
    std::fill(g, g + 4, -1.0);
    return;
  }
  const double t_sh = X[3];
  const double dT = std::asinh(t_sh) / omega_;
  const double ddT = 1.0 / (omega_ * std::sqrt(1.0 + t_sh * t_sh));
  for (int i = 0; i < 2; ++i) {
    const Axis& a = axis_[i];
    g[2 * i] = X[i] - a.f - a.v_max * dT;      // Table V: (s - f) / dT <= sdot_max
    g[2 * i + 1] = a.f + a.v_min * dT - X[i];  // Table V: (s - f) / dT >= sdot_min
    if (jac != nullptr) {
      jac[(2 * i) * 6 + i] = 1.0;
      jac[(2 * i) * 6 + 3] = -a.v_max * ddT;
      jac[(2 * i + 1) * 6 + i] = -1.0;
      jac[(2 * i + 1) * 6 + 3] = a.v_min * ddT;
    }
  }
}

void QcqpProblem::Bounds(double lb[6], double ub[6]) const noexcept {
  for (int i = 0; i < 2; ++i) {
    lb[i] = axis_[i].s_min, ub[i] = axis_[i].s_max;
    lb[4 + i] = axis_[i].p_min, ub[4 + i] = axis_[i].p_max;  // Eq. (15)
  }
  lb[2] = std::cosh(u_duration_min_), ub[2] = std::cosh(u_max_);  // Eq. (13)
  lb[3] = std::sinh(u_duration_min_), ub[3] = std::sinh(u_max_);
}

QcqpSolution QcqpProblem::MakeSolution(double u, const double s[2], const double p[2]) const noexcept {
  QcqpSolution x;
  x.s_x = s[0], x.s_y = s[1];
  x.p_x = p[0], x.p_y = p[1];
  const double E = std::exp(u);
  x.t_ch = 0.5 * (E + 1.0 / E);  // Eq. (4)
  x.t_sh = 0.5 * (E - 1.0 / E);
  x.delta_T = u / omega_;
  x.T = t_e_ + x.delta_T;
  return x;
}

QcqpSolution QcqpProblem::Project(double s_x, double s_y, double p_x, double p_y, double T) const noexcept {
  const double u_ref = std::asinh(t_sh_ref_);
  const double u = Clamp(std::isfinite(T) ? omega_ * (T - t_e_) : u_ref, u_min_, u_max_);
  const double s_in[2] = {s_x, s_y}, p_in[2] = {p_x, p_y};
  double s[2], p[2];
  for (int i = 0; i < 2; ++i) {
    double lo, hi;
    SBounds(i, u, &lo, &hi);
    s[i] = std::isfinite(s_in[i]) ? Clamp(s_in[i], lo, hi) : 0.5 * (lo + hi);
    p[i] = Clamp(std::isfinite(p_in[i]) ? p_in[i] : 0.0, axis_[i].p_min, axis_[i].p_max);
  }
  return MakeSolution(u, s, p);
}

double QcqpProblem::MaxViolation(const QcqpSolution& x) const noexcept {
  double v = 0.0;
  const double s[2] = {x.s_x, x.s_y}, p[2] = {x.p_x, x.p_y};
  for (int i = 0; i < 2; ++i) {
    v = std::max({v, axis_[i].s_min - s[i], s[i] - axis_[i].s_max});
    v = std::max({v, axis_[i].p_min - p[i], p[i] - axis_[i].p_max});  // Eq. (15)
  }
  v = std::max(v, std::fabs(x.t_ch * x.t_ch - x.t_sh * x.t_sh - 1.0));  // Eq. (14)
  v = std::max(v, std::fabs(x.T - t_e_ - x.delta_T));
  const double u = omega_ * x.delta_T;
  v = std::max({v, (u_duration_min_ - u) / omega_, (u - u_max_) / omega_});  // Eq. (13), in s
  const double E = std::exp(u);
  v = std::max(v, std::fabs(x.t_sh - 0.5 * (E - 1.0 / E)));  // t_sh consistent with dT
  if (!velocity_relaxed_) {
    for (int i = 0; i < 2; ++i) {
      const Axis& a = axis_[i];
      v = std::max({v, s[i] - a.f - a.v_max * x.delta_T, a.f + a.v_min * x.delta_T - s[i]});  // Table V
    }
  }
  if (!std::isfinite(v)) return INFINITY;
  return v;
}

std::uint32_t QcqpProblem::ActiveConstraints(const QcqpSolution& x, double tol) const noexcept {
  std::uint32_t bits = 0;
  const Axis& ax = axis_[0];
  const Axis& ay = axis_[1];
  if (x.s_x <= ax.s_min + tol) bits |= kStepXMin;
  if (x.s_x >= ax.s_max - tol) bits |= kStepXMax;
  const bool left = ay.s_max < 0.0;
  const bool y_at_min = x.s_y <= ay.s_min + tol, y_at_max = x.s_y >= ay.s_max - tol;
  if (left ? y_at_max : y_at_min) bits |= kStepYInner;
  if (left ? y_at_min : y_at_max) bits |= kStepYOuter;
  if (!velocity_relaxed_) {
    const double dT = x.delta_T;
    if (x.s_x - ax.f - ax.v_max * dT >= -tol) bits |= kSwingVelXMax;
    if (ax.f + ax.v_min * dT - x.s_x >= -tol) bits |= kSwingVelXMin;
    if (x.s_y - ay.f - ay.v_max * dT >= -tol) bits |= kSwingVelYMax;
    if (ay.f + ay.v_min * dT - x.s_y >= -tol) bits |= kSwingVelYMin;
  }
  const double u = omega_ * x.delta_T;
  if (u <= u_duration_min_ + tol * omega_) bits |= kDurationMin;
  if (u >= u_max_ - tol * omega_) bits |= kDurationMax;
  if (x.p_x <= ax.p_min + tol) bits |= kCopXMin;
  if (x.p_x >= ax.p_max - tol) bits |= kCopXMax;
  if (x.p_y <= ay.p_min + tol) bits |= kCopYMin;
  if (x.p_y >= ay.p_max - tol) bits |= kCopYMax;
  if (capture_) {
    // the touchdown DCM offset on (or, in the soft fallback, beyond) an end of the capture region
    const double X[6] = {x.s_x, x.s_y, x.t_ch, x.t_sh, x.p_x, x.p_y};
    for (int i = 0; i < 2; ++i) {
      const double r = CaptureOffset(i, X);
      if (r >= axis_[i].cap_hi - tol || r <= axis_[i].cap_lo + tol) bits |= i == 0 ? kCaptureX : kCaptureY;
    }
  }
  return bits;
}

double QcqpProblem::Cost(const QcqpSolution& x) const noexcept {
  const double X[6] = {x.s_x, x.s_y, x.t_ch, x.t_sh, x.p_x, x.p_y};
  return Objective(X, nullptr);
}

}  // namespace gaitsynth::qcqp
