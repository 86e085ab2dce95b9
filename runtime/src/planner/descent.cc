#include "gaitsynth/planner/descent.h"

#include <algorithm>
#include <cmath>

namespace gaitsynth::planner {
namespace {

// value of sum_k c[k] t^k, k < n (Horner)
double Poly(const double* c, int n, double t) noexcept {
  double v = 0.0;
  for (int k = n - 1; k >= 0; --k) v = v * t + c[k];
  return v;
}

// The root of the polynomial c (n coefficients) in [a, b], where it changes sign: Newton's method kept inside the
// bracket (bisection when a step would leave it or not halve the one before), to 1e-14 s.
double Bisect(const double* c, int n, double a, double b) noexcept {
  double d[7] = {0, 0, 0, 0, 0, 0, 0};
  for (int k = 1; k < n; ++k) d[k - 1] = k * c[k];
  const bool neg_a = Poly(c, n, a) < 0.0;
  double x = 0.5 * (a + b), step_old = b - a;
  for (int it = 0; it < 60 && b - a > 1e-14; ++it) {
    const double f = Poly(c, n, x);
    if (f == 0.0) return x;
    ((f < 0.0) == neg_a ? a : b) = x;
    const double df = Poly(d, n - 1, x);
    const double newton = df != 0.0 ? x - f / df : NAN;
    const bool take = newton > a && newton < b && 2.0 * std::fabs(newton - x) <= step_old;
    const double next = take ? newton : 0.5 * (a + b);
    step_old = std::fabs(next - x);
    if (step_old < 1e-15) return next;
    x = next;
  }
  return x;
}

// The points in (a, b) where the polynomial c (n <= 8 coefficients) changes sign, increasing; returns how many.
// Exact isolation: the sign changes of the derivative (recursively) split (a, b) into pieces on which c is
// monotone, so each piece holds at most one, found by bisection where its ends differ in sign.
int SignChanges(const double* c, int n, double a, double b, double* roots) noexcept {
  if (n <= 1) return 0;
  double d[7];
  for (int k = 1; k < n; ++k) d[k - 1] = k * c[k];
  double ends[9];
  int m = 0;
  ends[m++] = a;
  m += SignChanges(d, n - 1, a, b, ends + m);
  ends[m++] = b;
  int count = 0;
  for (int j = 0; j + 1 < m; ++j) {
    const double fl = Poly(c, n, ends[j]), fr = Poly(c, n, ends[j + 1]);
    if ((fl < 0.0) != (fr < 0.0) && fl != 0.0 && fr != 0.0) roots[count++] = Bisect(c, n, ends[j], ends[j + 1]);
  }
  return count;
}

// The range of the polynomial p (n <= 8 coefficients) over [0, T]: its values at the ends and at the sign changes
// of its derivative (its local extrema)
void PolyRange(const double* p, int n, double T, double* lo, double* hi) noexcept {
  double d[7] = {0, 0, 0, 0, 0, 0, 0};
  for (int k = 1; k < n; ++k) d[k - 1] = k * p[k];
  double ext[8];
  const int m = SignChanges(d, n - 1, 0.0, T, ext);
  *lo = std::min(Poly(p, n, 0.0), Poly(p, n, T));
  *hi = std::max(Poly(p, n, 0.0), Poly(p, n, T));
  for (int j = 0; j < m; ++j) {
    const double v = Poly(p, n, ext[j]);
    *lo = std::min(*lo, v), *hi = std::max(*hi, v);
  }
}

// The largest |a0 + a1 t + a2 t^2 + a3 t^3| over [0, T]: at the ends or at a real root in (0, T) of the derivative,
// a quadratic (closed form, the stable pair of roots)
double MaxAbsCubic(double a0, double a1, double a2, double a3, double T) noexcept {
  const double c[4] = {a0, a1, a2, a3};
  double m = std::max(std::fabs(a0), std::fabs(Poly(c, 4, T)));
  const double qa = 3.0 * a3, qb = 2.0 * a2, qc = a1;
  double roots[2];
  int n = 0;
  if (std::fabs(qa) > 1e-300) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc), q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));  // roots q / qa and qc / q
      roots[n++] = q / qa;
      if (q != 0.0) roots[n++] = qc / q;
    }
  } else if (std::fabs(qb) > 1e-300) {
    roots[n++] = -qc / qb;
  }
  for (int r = 0; r < n; ++r) {
    if (roots[r] > 0.0 && roots[r] < T) m = std::max(m, std::fabs(Poly(c, 4, roots[r])));
  }
  return m;
}

// One axis of SwingDescent::ComputeExtremes (p: 8 coefficients): the largest |p''| over [0, T]; the range
// [v_lo, v_hi] of p' if v_lo is given; the lowest p if min_p is given.
void AxisExtremes(const double* p, double T, double* max_a, double* v_lo, double* v_hi, double* min_p) noexcept {
  const double v[7] = {p[1], 2.0 * p[2], 3.0 * p[3], 4.0 * p[4], 5.0 * p[5], 6.0 * p[6], 7.0 * p[7]};
  double lo, hi;
  if (p[6] == 0.0 && p[7] == 0.0) {
    *max_a = MaxAbsCubic(v[1], 2.0 * v[2], 3.0 * v[3], 4.0 * v[4], T);  // a quintic (flatten 0): closed form
  } else {
    const double a[6] = {v[1], 2.0 * v[2], 3.0 * v[3], 4.0 * v[4], 5.0 * v[5], 6.0 * v[6]};
    PolyRange(a, 6, T, &lo, &hi);
    *max_a = std::max(std::fabs(lo), std::fabs(hi));
  }
  if (v_lo != nullptr) PolyRange(v, 7, T, v_lo, v_hi);
  if (min_p != nullptr) PolyRange(p, 8, T, min_p, &hi);
}

// The unit profile m of SwingDescent with flatten f: coefficients of r^0 .. r^7 (m = 10 r^3 - 15 r^4 + 6 r^5 +
// 20 f (r^3 - 5 r^4 + 9 r^5 - 7 r^6 + 2 r^7))
void UnitProfile(double f, double* m) noexcept {
  const double g = 20.0 * f;
  m[0] = m[1] = m[2] = 0.0;
  m[3] = 10.0 + g, m[4] = -15.0 - 5.0 * g, m[5] = 6.0 + 9.0 * g, m[6] = -7.0 * g, m[7] = 2.0 * g;
}

}  // namespace

SwingDescent SwingDescent::Make(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                                const Eigen::Vector3d& p1, double duration, const Eigen::Vector3d& flatten) noexcept {
  SwingDescent q;
  for (int k = 0; k < 8; ++k) q.c[k].setZero();
  if (!(duration > 0.0)) {
    q.c[0] = p1;
    return q;
  }
  const double T = duration, T2 = T * T, T3 = T2 * T;
  q.duration = T;
  // q0: the quintic with p(0) = p0, p'(0) = v0, p''(0) = a0, p(T) = p0, p'(T) = p''(T) = 0
  q.c[0] = p0;
  q.c[1] = v0;
  q.c[2] = 0.5 * a0;
  q.c[3] = (-12.0 * T * v0 - 3.0 * T2 * a0) / (2.0 * T3);
  q.c[4] = (16.0 * T * v0 + 3.0 * T2 * a0) / (2.0 * T3 * T);
  q.c[5] = (-6.0 * T * v0 - T2 * a0) / (2.0 * T3 * T2);
  // + (p1 - p0) m(t / T): coefficient k of m over T^k
  const Eigen::Vector3d D = p1 - p0;
  for (int i = 0; i < 3; ++i) {
    double m[8];
    UnitProfile(flatten[i], m);
    double Tk = T3;
    for (int k = 3; k < 8; ++k, Tk *= T) q.c[k][i] += D[i] * m[k] / Tk;
  }
  return q;
}

void SwingDescent::Evaluate(double t, Eigen::Vector3d* p, Eigen::Vector3d* v, Eigen::Vector3d* a) const noexcept {
  t = std::clamp(t, 0.0, duration);
  Eigen::Vector3d P = c[7], V = 7.0 * c[7], A = 42.0 * c[7];
  for (int k = 6; k >= 0; --k) P = P * t + c[k];
  for (int k = 6; k >= 1; --k) V = V * t + k * c[k];
  for (int k = 6; k >= 2; --k) A = A * t + (k * (k - 1)) * c[k];
  *p = P, *v = V, *a = A;
}

SwingDescent::Extremes SwingDescent::ComputeExtremes() const noexcept {
  Extremes e;
  e.min_z = c[0].z();
  if (!(duration > 0.0)) return e;
  for (int i = 0; i < 3; ++i) {
    const double p[8] = {c[0][i], c[1][i], c[2][i], c[3][i], c[4][i], c[5][i], c[6][i], c[7][i]};
    AxisExtremes(p, duration, &e.max_abs_acceleration[i], &e.min_velocity[i], &e.max_velocity[i],
                 i == 2 ? &e.min_z : nullptr);
  }
  return e;
}

bool ReachableLandings(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                       double duration, const Eigen::Vector2d& flatten, const Eigen::Vector2d& v_lo,
                       const Eigen::Vector2d& v_hi, double a_max, Eigen::Vector2d* lo, Eigen::Vector2d* hi) noexcept {
  if (!(duration > 0.0)) return false;
  const double T = duration;
  // the descent to p1 = p0 (D = 0), a quintic; each instant's velocity and acceleration are affine in D = p1 - p0
  const SwingDescent q0 = SwingDescent::Make(p0, v0, a0, p0, T);
  constexpr int kInstants = 64;
  for (int i = 0; i < 2; ++i) {
    double d_lo = -INFINITY, d_hi = INFINITY;
    // value + D slope in [b_lo, b_hi]
    auto within = [&](double value, double slope, double b_lo, double b_hi) {
      if (slope > 1e-12) {
        d_lo = std::max(d_lo, (b_lo - value) / slope), d_hi = std::min(d_hi, (b_hi - value) / slope);
      } else if (slope < -1e-12) {
        d_lo = std::max(d_lo, (b_hi - value) / slope), d_hi = std::min(d_hi, (b_lo - value) / slope);
      } else if (value < b_lo || value > b_hi) {
        d_lo = INFINITY;
      }
    };
    // q0's velocity and acceleration (coefficients in t), the unit profile's per metre of D (in r = t / T)
    const double qv[5] = {q0.c[1][i], 2.0 * q0.c[2][i], 3.0 * q0.c[3][i], 4.0 * q0.c[4][i], 5.0 * q0.c[5][i]};
    const double qa[4] = {qv[1], 2.0 * qv[2], 3.0 * qv[3], 4.0 * qv[4]};
    double m[8], dm[7], ddm[6];
    UnitProfile(flatten[i], m);
    for (int k = 1; k < 8; ++k) dm[k - 1] = k * m[k];
    for (int k = 1; k < 7; ++k) ddm[k - 1] = k * dm[k];
    for (int j = 0; j <= kInstants; ++j) {
      const double t = T * j / kInstants, r = static_cast<double>(j) / kInstants;
      within(Poly(qv, 5, t), Poly(dm, 7, r) / T, v_lo[i], v_hi[i]);
      within(Poly(qa, 4, t), Poly(ddm, 6, r) / (T * T), -a_max, a_max);
    }
    if (!(d_lo <= d_hi)) return false;
    const double margin = 0.01 * (d_hi - d_lo);
    (*lo)[i] = p0[i] + d_lo + margin;
    (*hi)[i] = p0[i] + d_hi - margin;
  }
  return true;
}

double EarliestDescent(double z0, double vz0, double az0, double a_max, double tau_lo, double tau_hi) noexcept {
  // the first feasible duration on a 4 ms grid, then the first feasible 1 ms point of the 4 ms before it
  constexpr double kCoarse = 4e-3, kFine = 1e-3;  // s
  if (!(tau_hi > tau_lo)) return tau_hi;
  auto feasible = [&](double tau) {
    const SwingDescent q = SwingDescent::Make(Eigen::Vector3d(0.0, 0.0, z0), Eigen::Vector3d(0.0, 0.0, vz0),
                                              Eigen::Vector3d(0.0, 0.0, az0), Eigen::Vector3d::Zero(), tau);
    const double p[6] = {q.c[0].z(), q.c[1].z(), q.c[2].z(), q.c[3].z(), q.c[4].z(), q.c[5].z()};
    // the acceleration first (closed form), the height only where that holds
    if (MaxAbsCubic(2.0 * p[2], 6.0 * p[3], 12.0 * p[4], 20.0 * p[5], tau) > a_max) return false;
    double lo, hi;
    PolyRange(p, 6, tau, &lo, &hi);
    return lo >= -1e-9;
  };
  const int n = static_cast<int>(std::ceil((tau_hi - tau_lo) / kCoarse));
  for (int j = 0; j < n; ++j) {
    const double tau = tau_lo + j * kCoarse;
    if (!feasible(tau)) continue;
    for (int i = 3; i >= 1 && j > 0; --i) {
      if (!feasible(tau - i * kFine)) continue;
      return tau - i * kFine;
    }
    return tau;
  }
  return tau_hi;
}

}  // namespace gaitsynth::planner
