#pragma once

// Inline core of the per-dT subproblem of one axis, shared by QcqpProblem and the exact search
// (kept inline so that the search's inner loop is one function).

#include "gaitsynth/qcqp/box_qp_2d.h"
#include "gaitsynth/qcqp/qcqp_problem.h"

// The code below is compiled for baseline x86-64 and, in exact_search.cc, for AVX2 (GAITSYNTH_AVX2); an
// inline namespace per instruction set keeps the two sets of inline functions apart at link time.
#if defined(__AVX__)
#define GAITSYNTH_QCQP_LANES_ISA avx
#else
#define GAITSYNTH_QCQP_LANES_ISA generic
#endif

namespace gaitsynth::qcqp {
inline namespace GAITSYNTH_QCQP_LANES_ISA {

// Residuals r = a s + b p + d of one axis at a fixed duration, for c(T) - c_ref, cdot(T) -
// cdot_ref and the DCM term xi(T) + a_b s - b_ref_eff, with the derivatives of b and d along u
// at fixed (s, p).
struct AxisResiduals {
  double b_c, d_c, b_cd, d_cd, b_b, d_b;
  double db_c, dd_c, db_cd, dd_cd, db_b, dd_b;
};

inline void MakeAxisResiduals(const QcqpProblem::Axis& a, double omega, double E, double ch, double sh,
                              AxisResiduals* r) noexcept {
  const double xw = a.c0 + a.vw;
  r->b_c = 1.0 - a.pb * ch;                            // Eq. (5): c(T) = (c - p) t_ch + cdot/omega t_sh + p
  r->d_c = a.c0 * ch + a.vw * sh - a.c_ref_eff;
  r->b_cd = -a.pb * omega * sh;                        // Eq. (5): cdot(T) = (c - p) omega t_sh + cdot t_ch
  r->d_cd = omega * (a.c0 * sh + a.vw * ch) - a.cdot_ref;
  r->b_b = 1.0 - a.pb * E;                             // xi(T) = (xi_e - p) e^{omega dT} + p
  r->d_b = xw * E - a.b_ref_eff;
  r->db_c = -a.pb * sh;
  r->dd_c = a.c0 * sh + a.vw * ch;
  r->db_cd = -a.pb * omega * ch;
  r->dd_cd = omega * (a.c0 * ch + a.vw * sh);
  r->db_b = -a.pb * E;
  r->dd_b = xw * E;
}

// sum of sigma [a b]^T [a b] over s - s_ref, p, c(T), cdot(T) and the DCM residual r_b
inline void FillAxisQp(const QcqpProblem::Axis& a, const AxisResiduals& r, BoxQp2d* qp) noexcept {
  qp->h_ss = a.h_ss;
  qp->h_sp = a.sigma_c * a.a_c * r.b_c + a.sigma_b * a.a_b * r.b_b;
  qp->h_pp = a.sigma_p + a.sigma_c * r.b_c * r.b_c + a.sigma_cdot * r.b_cd * r.b_cd + a.sigma_b * r.b_b * r.b_b;
  qp->q_s = -a.sigma_s * a.s_ref + a.sigma_c * a.a_c * r.d_c + a.sigma_b * a.a_b * r.d_b;
  qp->q_p = a.sigma_c * r.b_c * r.d_c + a.sigma_cdot * r.b_cd * r.d_cd + a.sigma_b * r.b_b * r.d_b;
  qp->k = 0.5 * (a.sigma_s * a.s_ref * a.s_ref + a.sigma_c * r.d_c * r.d_c + a.sigma_cdot * r.d_cd * r.d_cd +
                 a.sigma_b * r.d_b * r.d_b);
}


// Lane vectors (GCC/Clang vector extensions: SSE2/AVX on x86-64, NEON on AArch64). Lane i holds
// axis i % 2 (0 = x, 1 = y) of point i / 2: a V2 is one value of u (both axes), a V4 two values of u,
// evaluated in one pass (the search's grid; one AVX register, or two SSE2 registers whose work
// interleaves). The box QP is branch-free (both edge candidates computed, the right one selected),
// so the inner loop has no data-dependent branch to mispredict.
using V2 = double __attribute__((vector_size(16)));
using V4 = double __attribute__((vector_size(32)));

template <class V, class M>
inline V Select(M mask, V a, V b) noexcept {
  return reinterpret_cast<V>((mask & reinterpret_cast<M>(a)) | (~mask & reinterpret_cast<M>(b)));
}
template <class V>
inline V Min2(V a, V b) noexcept { return Select(a < b, a, b); }
template <class V>
inline V Max2(V a, V b) noexcept { return Select(a > b, a, b); }
template <class V>
inline V Splat(double v) noexcept { return V{} + v; }

// The data of QcqpProblem::Axis for both axes, lane-packed (ExactSearch and QcqpProblem::Value fill
// it): the residuals of the cost are r = b p + d (+ a s) with b, d three-term polynomials in E
// (coefficients of E^-1, 1, E), from eq. (4)-(5) with t_ch = (E + 1/E)/2, t_sh = (E - 1/E)/2.
template <class V>
struct AxisLanes {
  V bc[3], dc[3], bcd[3], dcd[3], bb[3], db[3];
  V a_c, a_b, s_ref, sigma_s, sigma_p, sigma_c, sigma_cdot, sigma_b;
  V h_ss, inv_h_ss, s_min, s_max, p_min, p_max, f, v_min_u, v_max_u;
  bool velocity_relaxed = false;
};
using AxisPair = AxisLanes<V2>;

template <class V>
inline void PackAxes(const QcqpProblem::Axis& x, const QcqpProblem::Axis& y, double omega, bool velocity_relaxed,
                     AxisLanes<V>* out) noexcept {
  constexpr int kLanes = sizeof(V) / sizeof(double);
  const QcqpProblem::Axis* ax[2] = {&x, &y};
  for (int i = 0; i < kLanes; ++i) {
    const QcqpProblem::Axis& a = *ax[i % 2];
    const double pb = a.pb, c0 = a.c0, vw = a.vw;
    // Eq. (5): c(T) - c_ref = (1 - pb t_ch) p + c0 t_ch + vw t_sh - c_ref_eff (+ a_c s)
    const double bc[3] = {-0.5 * pb, 1.0, -0.5 * pb}, dc[3] = {0.5 * (c0 - vw), -a.c_ref_eff, 0.5 * (c0 + vw)};
    // Eq. (5): cdot(T) - cdot_ref = -pb omega t_sh p + omega (c0 t_sh + vw t_ch) - cdot_ref
    const double bcd[3] = {0.5 * pb * omega, 0.0, -0.5 * pb * omega};
    const double dcd[3] = {0.5 * omega * (vw - c0), -a.cdot_ref, 0.5 * omega * (c0 + vw)};
    // xi(T) = (xi_e - p) e^{omega dT} + p: (1 - pb E) p + (c0 + vw) E - b_ref_eff (+ a_b s)
    const double bb[3] = {0.0, 1.0, -pb}, db[3] = {0.0, -a.b_ref_eff, c0 + vw};
    for (int n = 0; n < 3; ++n) {
      out->bc[n][i] = bc[n], out->dc[n][i] = dc[n], out->bcd[n][i] = bcd[n];
      out->dcd[n][i] = dcd[n], out->bb[n][i] = bb[n], out->db[n][i] = db[n];
    }
    out->a_c[i] = a.a_c, out->a_b[i] = a.a_b, out->s_ref[i] = a.s_ref;
    out->sigma_s[i] = a.sigma_s, out->sigma_p[i] = a.sigma_p, out->sigma_c[i] = a.sigma_c;
    out->sigma_cdot[i] = a.sigma_cdot, out->sigma_b[i] = a.sigma_b;
    out->h_ss[i] = a.h_ss, out->inv_h_ss[i] = a.inv_h_ss;
    out->s_min[i] = a.s_min, out->s_max[i] = a.s_max, out->p_min[i] = a.p_min, out->p_max[i] = a.p_max;
    out->f[i] = a.f, out->v_min_u[i] = a.v_min_u, out->v_max_u[i] = a.v_max_u;
  }
  out->velocity_relaxed = velocity_relaxed;
}

// Per lane: V_axis(u) (the per-dT QP of that axis, solved exactly), its right and left u-derivatives
// (they differ only at a kink, where a swing-velocity bound meets a step bound, QcqpProblem::kink),
// with kCurvature the second derivative inside the current active set, and the minimizer. Value and
// derivatives are computed from the residuals at the minimizer (as Objective does), not from the
// expanded quadratic, which loses digits to cancellation.
// bounds: per lane, the bit of the axis's s at its lower (bit 2 axis) or upper (bit 2 axis + 1) bound.
template <class V>
using LaneMask = decltype(V{} < V{});
template <class V>
struct LaneValue {
  V value, dvalue, dvalue_left, d2value, s, p, s_lo, s_hi;
  LaneMask<V> bounds;
};

// the mask vector {x_bit, y_bit, x_bit, y_bit, ...} (lane i holds axis i % 2)
template <class V>
inline LaneMask<V> AxisBits(long x_bit, long y_bit) noexcept {
  LaneMask<V> m{};
  for (int i = 0; i < static_cast<int>(sizeof(V) / sizeof(double)); ++i) m[i] = i % 2 == 0 ? x_bit : y_bit;
  return m;
}

template <class V, bool kCurvature>
inline void EvalLanes(const AxisLanes<V>& a, V u, V E, V Ei, LaneValue<V>* out) noexcept {
  // residual coefficients at this E and their u-derivatives (d/du E^n = n E^n)
  const V b_c = a.bc[0] * Ei + a.bc[1] + a.bc[2] * E, db_c = a.bc[2] * E - a.bc[0] * Ei;
  const V d_c = a.dc[0] * Ei + a.dc[1] + a.dc[2] * E, dd_c = a.dc[2] * E - a.dc[0] * Ei;
  const V b_cd = a.bcd[0] * Ei + a.bcd[2] * E, db_cd = a.bcd[2] * E - a.bcd[0] * Ei;
  const V d_cd = a.dcd[0] * Ei + a.dcd[1] + a.dcd[2] * E, dd_cd = a.dcd[2] * E - a.dcd[0] * Ei;
  const V b_b = a.bb[1] + a.bb[2] * E, db_b = a.bb[2] * E;
  const V d_b = a.db[1] + a.db[2] * E, dd_b = a.db[2] * E;
  // the QP: sum of sigma [a b]^T [a b] over s - s_ref, p, c(T), cdot(T), r_b
  const V sc = a.sigma_c, scd = a.sigma_cdot, sb = a.sigma_b;
  const V h_ss = a.h_ss;
  const V h_sp = sc * a.a_c * b_c + sb * a.a_b * b_b;
  const V h_pp = a.sigma_p + sc * b_c * b_c + scd * b_cd * b_cd + sb * b_b * b_b;
  const V q_s = -a.sigma_s * a.s_ref + sc * a.a_c * d_c + sb * a.a_b * d_b;
  const V q_p = sc * b_c * d_c + scd * b_cd * d_cd + sb * b_b * d_b;
  // Table V swing-velocity limits at this dT, intersected with the step bounds
  V lo = a.s_min, hi = a.s_max;
  const V lo_v = a.f + a.v_min_u * u, hi_v = a.f + a.v_max_u * u;
  if (!a.velocity_relaxed) {
    lo = Max2(lo, lo_v);
    hi = Min2(hi, hi_v);
    const V mid = 0.5 * (lo + hi);  // rounding at u = u_min
    const auto empty = lo > hi;
    lo = Select(empty, mid, lo);
    hi = Select(empty, mid, hi);
  }
  // box QP (as box_qp_2d.h): unconstrained minimizer; candidate A on the s edge (s clamped, best p),
  // B on the p edge; one division, 1/(det h_pp), gives 1/det and 1/h_pp
  const V det = h_ss * h_pp - h_sp * h_sp;
  const V r = Splat<V>(1.0) / (det * h_pp);
  const V inv_det = r * h_pp, inv_h_pp = r * det;
  const V s0 = (h_sp * q_p - h_pp * q_s) * inv_det;
  const V p0 = (h_sp * q_s - h_ss * q_p) * inv_det;
  const V s_a = Min2(Max2(s0, lo), hi);
  const V p_a = Min2(Max2(-(q_p + h_sp * s_a) * inv_h_pp, a.p_min), a.p_max);
  const V p_b = Min2(Max2(p0, a.p_min), a.p_max);
  const V s_b = Min2(Max2(-(q_s + h_sp * p_b) * a.inv_h_ss, lo), hi);
  const V f_a = 0.5 * (h_ss * s_a * s_a + h_pp * p_a * p_a) + h_sp * s_a * p_a + q_s * s_a + q_p * p_a;
  const V f_b = 0.5 * (h_ss * s_b * s_b + h_pp * p_b * p_b) + h_sp * s_b * p_b + q_s * s_b + q_p * p_b;
  // only s violated (or none): A; only p violated: B; both: the better of the two edges
  const auto s_out = (s0 < lo) | (s0 > hi);
  const auto p_out = (p0 < a.p_min) | (p0 > a.p_max);
  const auto use_b = p_out & (~s_out | (f_b < f_a));
  const V s = Select(use_b, s_b, s_a), p = Select(use_b, p_b, p_a);
  // value and envelope derivative (partial along u at the fixed minimizer) from the residuals
  const V r_s = s - a.s_ref;
  const V r_c = a.a_c * s + b_c * p + d_c, r_cd = b_cd * p + d_cd, r_b = a.a_b * s + b_b * p + d_b;
  const V value = 0.5 * (a.sigma_s * r_s * r_s + a.sigma_p * p * p + sc * r_c * r_c + scd * r_cd * r_cd +
                         sb * r_b * r_b);
  const V rc_u = db_c * p + dd_c, rcd_u = db_cd * p + dd_cd, rb_u = db_b * p + dd_b;  // dr/du at fixed (s, p)
  V dv = sc * r_c * rc_u + scd * r_cd * rcd_u + sb * r_b * rb_u;
  V dv_left = dv;
  // ... plus the multiplier times the motion of an active swing-velocity bound (when s_lo = s_hi
  // the sign of the gradient tells which bound holds s as u grows); w = ds/du along that bound
  const V zero = Splat<V>(0.0);
  V w = zero;
  if (!a.velocity_relaxed) {
    const V g_s = a.sigma_s * r_s + sc * a.a_c * r_c + sb * a.a_b * r_b;  // dF/ds
    const auto at_lo_bound = s <= lo, at_hi_bound = s >= hi;
    const V m_lo = g_s * a.v_min_u, m_hi = g_s * a.v_max_u;
    const auto fixed = lo == hi;
    const auto at_lo = (fixed & (g_s > zero)) | (~fixed & at_lo_bound);
    const auto at_hi = (at_lo_bound | at_hi_bound) & ~at_lo;
    constexpr double kKinkTol = 1e-12;
    // v_min < 0 < v_max (QcqpOptions::Validate): left of a kink the velocity bound holds s and moves, right
    // of it the step bound holds s fixed; at the kink itself, where the computed f + v u sits within rounding of
    // the step bound, the right derivative is that of the fixed bound and the left that of the moving one
    const auto moving_lo = at_lo & (lo_v > a.s_min + kKinkTol), moving_hi = at_hi & (hi_v < a.s_max - kKinkTol);
    dv += Select(moving_lo, m_lo, zero) + Select(moving_hi, m_hi, zero);
    dv_left += Select(at_lo & (lo_v > a.s_min - kKinkTol), m_lo, zero) +
               Select(at_hi & (hi_v < a.s_max + kKinkTol), m_hi, zero);
    w = Select(moving_lo, a.v_min_u, zero) + Select(moving_hi, a.v_max_u, zero);
  }
  if constexpr (kCurvature) {
    // d2V/du2 inside the active set: F_uu - F_uz^T H_ff^-1 F_zu over the free variables z, with s
    // moving along an active swing-velocity bound (s = f + v u: F_u -> F_u + w F_s); d2/du2 E^n = n^2 E^n
    const V rc_uu = (a.bc[2] * E + a.bc[0] * Ei) * p + a.dc[2] * E + a.dc[0] * Ei;
    const V rcd_uu = (a.bcd[2] * E + a.bcd[0] * Ei) * p + a.dcd[2] * E + a.dcd[0] * Ei;
    const V rb_uu = rb_u;
    const V F_uu = sc * (rc_u * rc_u + r_c * rc_uu) + scd * (rcd_u * rcd_u + r_cd * rcd_uu) +
                   sb * (rb_u * rb_u + r_b * rb_uu);
    const V F_us = sc * a.a_c * rc_u + sb * a.a_b * rb_u;
    const V F_up = sc * (b_c * rc_u + db_c * r_c) + scd * (b_cd * rcd_u + db_cd * r_cd) + sb * (b_b * rb_u + db_b * r_b);
    const V G_uu = F_uu + w * (2.0 * F_us + w * h_ss), G_up = F_up + w * h_sp;
    const auto s_free = (s > lo) & (s < hi), p_free = (p > a.p_min) & (p < a.p_max);
    const V both = F_uu - (h_pp * F_us * F_us - 2.0 * h_sp * F_us * F_up + h_ss * F_up * F_up) * inv_det;
    const V s_only = F_uu - F_us * F_us * a.inv_h_ss;
    const V p_only = G_uu - G_up * G_up * inv_h_pp;
    out->d2value = Select(s_free, Select(p_free, both, s_only), Select(p_free, p_only, G_uu));
  }
  out->value = value;
  out->dvalue = dv;
  out->dvalue_left = dv_left;
  out->s = s;
  out->p = p;
  out->s_lo = lo;
  out->s_hi = hi;
  out->bounds = ((s <= lo) & AxisBits<V>(1, 4)) | ((s >= hi) & AxisBits<V>(2, 8));
}

}  // namespace GAITSYNTH_QCQP_LANES_ISA
}  // namespace gaitsynth::qcqp
