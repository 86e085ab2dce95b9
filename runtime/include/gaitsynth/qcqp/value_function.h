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

// the vector ?: (GCC >= 4.8 in C++: one blend instruction per select on SSE4.1 / AVX)
template <class V, class M>
inline V Select(M mask, V a, V b) noexcept {
  return mask ? a : b;
}
template <class V>
inline V Min2(V a, V b) noexcept { return a < b ? a : b; }
template <class V>
inline V Max2(V a, V b) noexcept { return a > b ? a : b; }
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
  V xi_t, cap_lo, cap_hi, sigma_cap;  // capture-aware mode (qcqp_problem.h)
  bool velocity_relaxed = false;
  bool capture = false;
};
using AxisPair = AxisLanes<V2>;

template <class V>
inline void PackAxes(const QcqpProblem::Axis& x, const QcqpProblem::Axis& y, double omega, bool velocity_relaxed,
                     AxisLanes<V>* out) noexcept {
  constexpr int kLanes = sizeof(V) / sizeof(double);
  // the lane vector {x, y, x, y, ...} of one value per axis (built in registers, not lane by lane in memory)
  auto pair = [](double vx, double vy) noexcept {
    V v;
    for (int i = 0; i < kLanes; ++i) v[i] = i % 2 == 0 ? vx : vy;
    return v;
  };
  double bc[2][3], dc[2][3], bcd[2][3], dcd[2][3], bb[2][3], db[2][3];
  const QcqpProblem::Axis* ax[2] = {&x, &y};
  for (int i = 0; i < 2; ++i) {
    const QcqpProblem::Axis& a = *ax[i];
    const double pb = a.pb, c0 = a.c0, vw = a.vw;
    // Eq. (5): c(T) - c_ref = (1 - pb t_ch) p + c0 t_ch + vw t_sh - c_ref_eff (+ a_c s)
    bc[i][0] = -0.5 * pb, bc[i][1] = 1.0, bc[i][2] = -0.5 * pb;
    dc[i][0] = 0.5 * (c0 - vw), dc[i][1] = -a.c_ref_eff, dc[i][2] = 0.5 * (c0 + vw);
    // Eq. (5): cdot(T) - cdot_ref = -pb omega t_sh p + omega (c0 t_sh + vw t_ch) - cdot_ref
    bcd[i][0] = 0.5 * pb * omega, bcd[i][1] = 0.0, bcd[i][2] = -0.5 * pb * omega;
    dcd[i][0] = 0.5 * omega * (vw - c0), dcd[i][1] = -a.cdot_ref, dcd[i][2] = 0.5 * omega * (c0 + vw);
    // xi(T) = (xi_e - p) e^{omega dT} + p: (1 - pb E) p + (c0 + vw) E - b_ref_eff (+ a_b s)
    bb[i][0] = 0.0, bb[i][1] = 1.0, bb[i][2] = -pb;
    db[i][0] = 0.0, db[i][1] = -a.b_ref_eff, db[i][2] = c0 + vw;
  }
  for (int n = 0; n < 3; ++n) {
    out->bc[n] = pair(bc[0][n], bc[1][n]), out->dc[n] = pair(dc[0][n], dc[1][n]);
    out->bcd[n] = pair(bcd[0][n], bcd[1][n]), out->dcd[n] = pair(dcd[0][n], dcd[1][n]);
    out->bb[n] = pair(bb[0][n], bb[1][n]), out->db[n] = pair(db[0][n], db[1][n]);
  }
  out->a_c = pair(x.a_c, y.a_c); out->a_b = pair(x.a_b, y.a_b); out->s_ref = pair(x.s_ref, y.s_ref);
  out->sigma_s = pair(x.sigma_s, y.sigma_s); out->sigma_p = pair(x.sigma_p, y.sigma_p);
  out->sigma_c = pair(x.sigma_c, y.sigma_c); out->sigma_cdot = pair(x.sigma_cdot, y.sigma_cdot);
  out->sigma_b = pair(x.sigma_b, y.sigma_b); out->h_ss = pair(x.h_ss, y.h_ss);
  out->inv_h_ss = pair(x.inv_h_ss, y.inv_h_ss); out->s_min = pair(x.s_min, y.s_min);
  out->s_max = pair(x.s_max, y.s_max); out->p_min = pair(x.p_min, y.p_min); out->p_max = pair(x.p_max, y.p_max);
  out->f = pair(x.f, y.f); out->v_min_u = pair(x.v_min_u, y.v_min_u); out->v_max_u = pair(x.v_max_u, y.v_max_u);
  out->xi_t = pair(x.xi_t, y.xi_t); out->cap_lo = pair(x.cap_lo, y.cap_lo); out->cap_hi = pair(x.cap_hi, y.cap_hi);
  out->sigma_cap = pair(x.sigma_cap, y.sigma_cap);
  out->velocity_relaxed = velocity_relaxed;
  out->capture = x.sigma_cap > 0.0;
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
  // capture-aware mode: 0 inside the region, +-1 the penalty strictly active (beyond cap_hi / cap_lo), +-2 on the
  // line r = cap_hi / cap_lo; 0 with the mode off
  V capture_regime;
};

// true if some lane of the comparison mask m is (one movemask on x86-64, a loop elsewhere)
template <class V>
inline bool AnyLane(LaneMask<V> m) noexcept {
#if defined(__AVX__)
  if constexpr (sizeof(V) == 32) return __builtin_ia32_movmskpd256(reinterpret_cast<V>(m)) != 0;
#endif
#if defined(__SSE2__)
  if constexpr (sizeof(V) == 16) return __builtin_ia32_movmskpd(reinterpret_cast<V>(m)) != 0;
#endif
  bool any = false;
  for (int i = 0; i < static_cast<int>(sizeof(V) / sizeof(double)); ++i) any |= m[i] != 0;
  return any;
}

// the mask vector {x_bit, y_bit, x_bit, y_bit, ...} (lane i holds axis i % 2)
template <class V>
inline LaneMask<V> AxisBits(long x_bit, long y_bit) noexcept {
  LaneMask<V> m{};
  for (int i = 0; i < static_cast<int>(sizeof(V) / sizeof(double)); ++i) m[i] = i % 2 == 0 ? x_bit : y_bit;
  return m;
}

template <class V, bool kCurvature, bool kCapture = false>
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
  // capture-aware mode: a lane whose box lies beyond the region at every (s, p) (r affine in them, e1 >= 0: the
  // extremes at two corners) has its optimum at the box QP with the penalty's linear term lam0 grad r folded in
  V qs = q_s, qp = q_p, e1 = Splat<V>(0.0), lam0 = Splat<V>(0.0);
  LaneMask<V> pen_hi{}, pen_lo{};
  if constexpr (kCapture) {
    e1 = E - 1.0;
    const V r_max = a.xi_t * E - e1 * a.p_min - lo, r_min = a.xi_t * E - e1 * a.p_max - hi;
    pen_hi = r_min > a.cap_hi, pen_lo = r_max < a.cap_lo;
    lam0 = Select(pen_hi, a.sigma_cap, Select(pen_lo, -a.sigma_cap, Splat<V>(0.0)));
    qs = q_s - lam0, qp = q_p - lam0 * e1;
  }
  const V s0 = (h_sp * qp - h_pp * qs) * inv_det;
  const V p0 = (h_sp * qs - h_ss * qp) * inv_det;
  const V s_a = Min2(Max2(s0, lo), hi);
  const V p_a = Min2(Max2(-(qp + h_sp * s_a) * inv_h_pp, a.p_min), a.p_max);
  const V p_b = Min2(Max2(p0, a.p_min), a.p_max);
  const V s_b = Min2(Max2(-(qs + h_sp * p_b) * a.inv_h_ss, lo), hi);
  const V f_a = 0.5 * (h_ss * s_a * s_a + h_pp * p_a * p_a) + h_sp * s_a * p_a + qs * s_a + qp * p_a;
  const V f_b = 0.5 * (h_ss * s_b * s_b + h_pp * p_b * p_b) + h_sp * s_b * p_b + qs * s_b + qp * p_b;
  // only s violated (or none): A; only p violated: B; both: the better of the two edges
  const auto s_out = (s0 < lo) | (s0 > hi);
  const auto p_out = (p0 < a.p_min) | (p0 > a.p_max);
  const auto use_b = p_out & (~s_out | (f_b < f_a));
  V s = Select(use_b, s_b, s_a), p = Select(use_b, p_b, p_a);
  const V zero = Splat<V>(0.0);
  // capture-aware mode (qcqp_problem.h): the exact L1 penalty sigma_cap dist(r, [cap_lo, cap_hi]) on the touchdown DCM
  // offset r = xi_t E - e1 p - s (e1 = E - 1). lam: the multiplier of r (sigma_cap sgn where the penalty is strictly
  // active, from stationarity on the line r = r_b, 0 inside); pen: the penalty's value; on_line: the line case
  V lam = zero, pen = zero, ws = zero, side = zero;
  LaneMask<V> on_line{}, line_s_bound{}, at_one{};
  out->capture_regime = zero;
  // the capture branch runs only when some lane's box QP optimum is outside the region (else it is the optimum)
  bool cap_on = false;
  LaneMask<V> beyond_hi{}, beyond_lo{}, outside{};
  bool need_full = false;
  if constexpr (kCapture) {
    const V r0 = a.xi_t * E - e1 * p - s;
    beyond_hi = (r0 > a.cap_hi) | pen_hi, beyond_lo = ((r0 < a.cap_lo) | pen_lo) & ~beyond_hi;
    outside = beyond_hi | beyond_lo;
    const auto other = outside & ~(pen_hi | pen_lo);
    cap_on = AnyLane<V>(outside);
    need_full = AnyLane<V>(other);
    if (cap_on && !need_full) {
      // every outside lane is beyond everywhere: its optimum (s, p) is the QP above; the penalty strictly active
      const V sgn = Select(beyond_hi, Splat<V>(1.0), Splat<V>(-1.0));
      const V r_b = Select(beyond_hi, a.cap_hi, a.cap_lo);
      lam = Select(outside, a.sigma_cap * sgn, zero);
      side = Select(outside, sgn, zero);
      pen = Select(outside, a.sigma_cap * (r0 - r_b) * sgn, zero);
      at_one = outside & (e1 == zero);
      ws = (a.xi_t - p) * E;
      out->capture_regime = side;
    }
  }
  if (need_full) {
    const V sgn = Select(beyond_hi, Splat<V>(1.0), Splat<V>(-1.0));
    const V r_b = Select(beyond_hi, a.cap_hi, a.cap_lo);
    const V l1 = a.sigma_cap * sgn;
    // z1: the box QP with the penalty's linear term lam grad r = lam (-1, -e1) (the same Hessian)
    const V q1_s = q_s - l1, q1_p = q_p - l1 * e1;
    const V s01 = (h_sp * q1_p - h_pp * q1_s) * inv_det;
    const V p01 = (h_sp * q1_s - h_ss * q1_p) * inv_det;
    const V s1a = Min2(Max2(s01, lo), hi);
    const V p1a = Min2(Max2(-(q1_p + h_sp * s1a) * inv_h_pp, a.p_min), a.p_max);
    const V p1b = Min2(Max2(p01, a.p_min), a.p_max);
    const V s1b = Min2(Max2(-(q1_s + h_sp * p1b) * a.inv_h_ss, lo), hi);
    const V f1a = 0.5 * (h_ss * s1a * s1a + h_pp * p1a * p1a) + h_sp * s1a * p1a + q1_s * s1a + q1_p * p1a;
    const V f1b = 0.5 * (h_ss * s1b * s1b + h_pp * p1b * p1b) + h_sp * s1b * p1b + q1_s * s1b + q1_p * p1b;
    const auto s1_out = (s01 < lo) | (s01 > hi);
    const auto p1_out = (p01 < a.p_min) | (p01 > a.p_max);
    const auto use_1b = p1_out & (~s1_out | (f1b < f1a));
    const V s1 = Select(use_1b, s1b, s1a), p1 = Select(use_1b, p1b, p1a);
    const V dr1 = (a.xi_t * E - e1 * p1 - s1 - r_b) * sgn;  // >= 0: z1 stays beyond r_b
    // (a lane whose box lies beyond r_b at every (s, p) has its optimum at z1, dr1 >= 0; this path runs because some
    // other lane is outside, need_full)
    V s_l = zero, p_l = zero;
    {
      // the line r = r_b: s = c - e1 p, the cost's 1-D minimum in p on the segment inside the box (at e1 = 0, where
      // p has no effect on r, the NaN and infinite ends fall back on the p box: Max2 / Min2 return their second
      // argument)
      const V c = a.xi_t * E - r_b;
      const V h_l = (h_ss * e1 - 2.0 * h_sp) * e1 + h_pp;
      const V g_l = h_sp * c + q_p - e1 * (h_ss * c + q_s);
      const V inv_e1 = Splat<V>(1.0) / e1;
      const V pa = Max2((c - hi) * inv_e1, a.p_min), pb = Min2((c - lo) * inv_e1, a.p_max);
      p_l = Min2(Max2(-g_l / h_l, pa), pb);
      // s at its bound where p_l is the segment end that bound sets: c - e1 p_l only rounds to it (an ulp inside,
      // the multiplier below would come from the wrong free direction and V' flip sign between neighbouring u)
      const auto at_s_lo = (p_l >= pb) & ((c - lo) * inv_e1 < a.p_max);
      const auto at_s_hi = (p_l <= pa) & ((c - hi) * inv_e1 > a.p_min);
      s_l = Select(at_s_lo, lo, Select(at_s_hi, hi, Min2(Max2(c - e1 * p_l, lo), hi)));
    }
    const auto use_1 = outside & (dr1 >= zero);
    on_line = outside & ~use_1;
    s = Select(use_1, s1, Select(on_line, s_l, s));
    p = Select(use_1, p1, Select(on_line, p_l, p));
    lam = Select(use_1, l1, zero);
    side = Select(outside, sgn, zero);
    pen = Select(use_1, a.sigma_cap * dr1, zero);
    line_s_bound = on_line & ((s_l <= lo) | (s_l >= hi));
    // at u = 0 (E = 1) p does not move r, but at any u > 0 the penalty's term -lam e1 p sends p to a bound within
    // u ~ h_pp (p_max - p_min) / sigma_cap (~1e-6): the right derivative is the limit from there, at that bound
    // and the best s for it (else V' has the wrong sign at u_min = 0 and the grid misses the dip right after it)
    at_one = use_1 & (e1 == zero);
    ws = (a.xi_t - p) * E;  // dr/du at fixed (s, p)
    out->capture_regime = Select(use_1, side, Select(on_line, 2.0 * side, zero));
  }
  // value and envelope derivative (partial along u at the fixed minimizer) from the residuals
  V r_s = s - a.s_ref;
  V r_c = a.a_c * s + b_c * p + d_c, r_cd = b_cd * p + d_cd, r_b = a.a_b * s + b_b * p + d_b;
  const V value = 0.5 * (a.sigma_s * r_s * r_s + a.sigma_p * p * p + sc * r_c * r_c + scd * r_cd * r_cd +
                         sb * r_b * r_b) + pen;
  const V s_opt = s, p_opt = p;
  if (cap_on && AnyLane<V>(at_one)) {
    // the derivatives at u = 0 in the penalized regime: at the limit minimizer (above), p at the bound the penalty
    // pushes it to and the best s for it (lam = the penalty's multiplier on these lanes)
    const V p_lim = Select(lam > zero, a.p_max, a.p_min);
    const V s_lim = Min2(Max2(-(q_s - lam + h_sp * p_lim) * a.inv_h_ss, lo), hi);
    s = Select(at_one, s_lim, s);
    p = Select(at_one, p_lim, p);
    r_s = s - a.s_ref;
    r_c = a.a_c * s + b_c * p + d_c, r_cd = b_cd * p + d_cd, r_b = a.a_b * s + b_b * p + d_b;
    ws = (a.xi_t - p) * E;
  }
  const V rc_u = db_c * p + dd_c, rcd_u = db_cd * p + dd_cd, rb_u = db_b * p + dd_b;  // dr/du at fixed (s, p)
  // dF/ds of the smooth cost; with the capture penalty, dF/ds - lam is the multiplier of an active s bound
  const V f_s = a.sigma_s * r_s + sc * a.a_c * r_c + sb * a.a_b * r_b;
  V f_p = zero;
  if (need_full) {
    f_p = a.sigma_p * p + sc * b_c * r_c + scd * b_cd * r_cd + sb * b_b * r_b;
    // on the line: lam from the free direction (s free: dF/ds = lam; s at a bound: dF/dp = lam e1), within the
    // penalty's subdifferential [0, sigma_cap] sgn
    const auto e1_pos = e1 > zero;
    const V lam_line = Select(line_s_bound & e1_pos, f_p / Select(e1_pos, e1, Splat<V>(1.0)), f_s);
    const V lam_hi = Max2(Min2(lam_line, a.sigma_cap), zero), lam_lo = Max2(Min2(lam_line, zero), -a.sigma_cap);
    const V lam_clamped = Select(side > zero, lam_hi, lam_lo);
    lam = Select(on_line, lam_clamped, lam);
  }
  V dv = sc * r_c * rc_u + scd * r_cd * rcd_u + sb * r_b * rb_u;
  if (cap_on) dv += lam * ws;
  V dv_left = dv;
  // ... plus the multiplier times the motion of an active swing-velocity bound (when s_lo = s_hi
  // the sign of the gradient tells which bound holds s as u grows); w = ds/du along that bound
  V w = zero;
  if (!a.velocity_relaxed) {
    const V g_s = kCapture ? f_s - lam : f_s;  // dF/ds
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
    V F_uu = sc * (rc_u * rc_u + r_c * rc_uu) + scd * (rcd_u * rcd_u + r_cd * rcd_uu) +
             sb * (rb_u * rb_u + r_b * rb_uu);
    const V F_us = sc * a.a_c * rc_u + sb * a.a_b * rb_u;
    V F_up = sc * (b_c * rc_u + db_c * r_c) + scd * (b_cd * rcd_u + db_cd * r_cd) + sb * (b_b * rb_u + db_b * r_b);
    // the smooth cost's curvature along u on the line r = r_b (capture mode), before the penalty terms are added
    const V f_uu = F_uu, f_up = F_up;
    if (cap_on) {
      // where the penalty is strictly active it adds lam r (d2r/du2 = dr/du = ws, d2r/du dp = -E)
      F_uu += lam * ws;
      F_up -= lam * E;
    }
    const V G_uu = F_uu + w * (2.0 * F_us + w * h_ss), G_up = F_up + w * h_sp;
    const auto s_free = (s > lo) & (s < hi), p_free = (p > a.p_min) & (p < a.p_max);
    const V both = F_uu - (h_pp * F_us * F_us - 2.0 * h_sp * F_us * F_up + h_ss * F_up * F_up) * inv_det;
    const V s_only = F_uu - F_us * F_us * a.inv_h_ss;
    const V p_only = G_uu - G_up * G_up * inv_h_pp;
    V d2 = Select(s_free, Select(p_free, both, s_only), Select(p_free, p_only, G_uu));
    if (need_full) {
      // on the line r = r_b (lam from stationarity, the penalty's value 0 along it). s free: s = c(u) - e1 p with
      // ds/du = d2s/du2 = ws, ds/dp = -e1, d2s/du dp = -E; the reduced G(u, p) = f(s(u, p), p, u) gives
      // G_uu - G_up^2 / G_pp (p free) or G_uu (p at a bound). s at a bound moving by w: p = (xi_t E - r_b - s)/e1,
      // p' = (ws - w)/e1, p'' = (ws - 2 E p')/e1, d2V = f_uu + 2 f_us w + 2 f_up p' + h_ss w^2 + 2 h_sp w p' +
      // h_pp p'^2 + f_p p''
      const V Gl_uu = f_uu + 2.0 * F_us * ws + h_ss * ws * ws + f_s * ws;
      const V Gl_pp = (h_ss * e1 - 2.0 * h_sp) * e1 + h_pp;
      const V Gl_up = f_up + h_sp * ws - e1 * (F_us + h_ss * ws) - E * f_s;
      const V line_p_free = Gl_uu - Gl_up * Gl_up / Gl_pp;
      const auto e1_pos = e1 > zero;
      const V inv_e1 = Splat<V>(1.0) / Select(e1_pos, e1, Splat<V>(1.0));
      const V dp = (ws - w) * inv_e1, ddp = (ws - 2.0 * E * dp) * inv_e1;
      const V line_s_fixed = f_uu + 2.0 * (F_us * w + f_up * dp + h_sp * w * dp) + h_ss * w * w + h_pp * dp * dp +
                             f_p * ddp;
      const V d2_line = Select(line_s_bound & e1_pos, line_s_fixed, Select(p_free, line_p_free, Gl_uu));
      d2 = Select(on_line, d2_line, d2);
    }
    out->d2value = d2;
  }
  out->value = value;
  out->dvalue = dv;
  out->dvalue_left = dv_left;
  out->s = s_opt;
  out->p = p_opt;
  out->s_lo = lo;
  out->s_hi = hi;
  out->bounds = ((s_opt <= lo) & AxisBits<V>(1, 4)) | ((s_opt >= hi) & AxisBits<V>(2, 8));
}

}  // namespace GAITSYNTH_QCQP_LANES_ISA
}  // namespace gaitsynth::qcqp
