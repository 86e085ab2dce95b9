#include "gaitsynth/qcqp/exact_search.h"

#include <cmath>
#include <algorithm>
#include <limits>

#include "gaitsynth/qcqp/value_function.h"

namespace gaitsynth::qcqp {
namespace {

// One point of the 1-D search: u, V(u), dV/du from the right and from the left (they differ only
// at a kink) and d2V/du2 inside the active set (NaN for grid points, which do not compute it).
// No default member values: the search's chunk of grid points is not initialized before use.
struct Eval {
  double u, value, dvalue, dvalue_left, d2value;
  unsigned bounds;  // bit 2 i: s of axis i at its lower bound, bit 2 i + 1: at its upper bound
  // capture-aware mode: bit 2 i: the touchdown DCM of axis i below the region at every (s, p) of the box (the
  // penalty strictly active), bit 2 i + 1: above it
  unsigned penalized;
  // a minimum found by Refine (Newton converged, or the bracket closed to the tolerance): its slopes are zero up
  // to rounding, whose sign says nothing, so a cell ending at it is not a bracket of another minimum
  bool refined;
};

// The bounds bits of Eval from lanes i (x), i + 1 (y) of z.
template <class V>
unsigned BoundBits(const LaneValue<V>& z, int i) noexcept {
  return static_cast<unsigned>(z.bounds[i] | z.bounds[i + 1]);
}

// The penalized bits of Eval from lanes i (x), i + 1 (y) of z (capture_regime -1: below, +1: above).
template <class V>
unsigned PenaltyBits(const LaneValue<V>& z, int i) noexcept {
  return (z.capture_regime[i] == -1.0 ? 1u : 0u) | (z.capture_regime[i] == 1.0 ? 2u : 0u) |
         (z.capture_regime[i + 1] == -1.0 ? 4u : 0u) | (z.capture_regime[i + 1] == 1.0 ? 8u : 0u);
}

// The grid of the search in increasing u: u_min, the geometric sub-points of a degenerate first cell
// and the uniform grid of at most options.exact_grid_step up to u_max (the kinks of V' are added by
// ExactSearch where they matter). e^u by running products where possible.
class GridPoints {
 public:
  GridPoints(const QcqpProblem& P, const QcqpOptions& o) noexcept
      : u_lo_(P.u_min()), u_hi_(P.u_max()), sub_log2_(o.exact_start_ratio_log2) {
    E_lo_ = u_lo_ == 0.0 ? 1.0 : std::exp(u_lo_);  // u_min = 0 once t_e >= T_min
    const double span = u_hi_ - u_lo_;
    if (!(span > 1e-14)) return;  // a single point
    n_ = static_cast<int>(std::ceil(span / o.exact_grid_step)) + 1;
    n_ = n_ < 2 ? 2 : (n_ > o.exact_max_grid_points ? o.exact_max_grid_points : n_);
    h_ = span / (n_ - 1);
    // At u = 0 the CoP has no lever (its effect grows like u), and at a u_min set by the
    // swing-velocity limits the step interval collapses; V can dip sharply right after such a
    // point (measured: V' from +8e8 to -3e7 within u = 5e-4 as the CoP saturates, then a local
    // minimum at u = 0.004), so the first cell gets geometric points u_lo + h R^-k, k = n_sub..1,
    // R = 2^options.exact_start_ratio_log2, down to kMinSubStep in u (0.03 ms).
    // (R = 8: 1 miss in 10,000 random states with R = 16, none with 4 or 8; see the option)
    // This also holds for a u_lo just above 0 (t_e just below T_min; measured: u_lo = 1.3e-5, V' from
    // +4e8 to -1.6e8 by u = 0.006, minimum at u = 0.035, missed by the plain grid under a 2 m/s push
    // with the WholeBody weights, qcqp_dense_reference_test), so every u_lo < kDegenerateStart counts as degenerate.
    const bool special_start = u_lo_ < std::min(h_, kDegenerateStart) || u_lo_ > P.u_duration_min();
    frac_ = 1.0;  // R^-n_sub (powers of two: exact)
    if (special_start) {
      const double inv_r = 1.0 / (1 << sub_log2_);
      while (n_sub_ < 12 && h_ * frac_ * inv_r >= kMinSubStep) ++n_sub_, frac_ *= inv_r;
    }
    ratio_ = std::exp(h_);
    r_sub_ = n_sub_ > 0 ? std::exp(h_ * frac_) : ratio_;
    E_ = E_lo_;
    j_ = 1 - n_sub_;
  }

  // the first point, u_min
  double u_lo() const noexcept { return u_lo_; }
  double E_lo() const noexcept { return E_lo_; }
  // points left after the last Next()
  int Remaining() const noexcept { return n_ - j_; }

  // the next point after the last one; false when done
  bool Next(double* u, double* E) noexcept {
    while (j_ < n_) {
      MakeGridPoint();
      if (pending_u_ <= last_u_) continue;
      *u = last_u_ = pending_u_;
      *E = pending_E_;
      return true;
    }
    return false;
  }

 private:
  static constexpr double kMinSubStep = 1e-4;
  // u_lo below this (or below one grid step h, if smaller) is a degenerate start: the CoP's lever e^u - 1 ~ u is
  // small, and the dips measured after such a start end by u = 0.035 (above); 0.1 in u (30 ms) is three times that.
  // Before, every u_lo < h (~0.47) counted: the geometric points cost 4 evaluations in 37 % of the benchmark states
  // (median 10 -> 7 evaluations). Dense reference (4001 points, as qcqp_dense_reference_test), no miss with 0.1:
  // 8 configurations x 50,000 random states (defaults, capture mode, WholeBody, both, linearized, capture +
  // linearized, slow swing limits with and without the mode; pushes up to 2 m/s), and 6 x 30,000 states whose
  // u_lo lies in [0.1, 0.5) (t_e 30-150 ms before T_min), the range that lost its points (measured 2026-12-20).
  static constexpr double kDegenerateStart = 0.1;

  void MakeGridPoint() noexcept {
    const int j = j_++;
    if (j <= 0) {  // geometric sub-points of the first cell: e^{h R^-k} raised to the R-th power per point
      pending_u_ = u_lo_ + h_ * frac_;
      pending_E_ = E_lo_ * r_sub_;
      for (int k = 0; k < sub_log2_; ++k) r_sub_ *= r_sub_;
      frac_ *= static_cast<double>(1 << sub_log2_);
    } else {
      E_ *= ratio_;
      pending_u_ = j == n_ - 1 ? u_hi_ : u_lo_ + j * h_;
      pending_E_ = j == n_ - 1 ? std::exp(u_hi_) : E_;
    }
  }

  double u_lo_, u_hi_, E_lo_;
  int sub_log2_;  // log2 of the ratio of the geometric points
  int n_ = 1, n_sub_ = 0, j_ = 1;
  double h_ = 0.0, r_sub_ = 1.0, ratio_ = 1.0, frac_ = 1.0, E_ = 1.0;
  double pending_u_ = 0.0, pending_E_ = 1.0, last_u_ = -INFINITY;
};

// The root in (0, 1) of p'(t) for the cubic Hermite model p of V on [a, b] from the values and slopes
// at both ends (ga = V'(a) < 0 < gb = V'(b): p' is a quadratic with one root there), as a point in u.
double HermiteRoot(const Eval& a, double ga, const Eval& b, double gb) noexcept {
  const double h = b.u - a.u;
  const double c1 = h * ga, c2 = 3.0 * (b.value - a.value) - h * (2.0 * ga + gb),
               c3 = 2.0 * (a.value - b.value) + h * (ga + gb);
  // p'(t) = c1 + 2 c2 t + 3 c3 t^2, p'(0) < 0 < p'(1)
  const double qa = 3.0 * c3, qb = 2.0 * c2, qc = c1;
  double t = -ga / (gb - ga);  // the secant root of V' (the quadratic degenerate)
  const double disc = qb * qb - 4.0 * qa * qc;
  if (std::fabs(qa) > 1e-300 && disc >= 0.0) {
    const double sq = std::sqrt(disc);
    const double q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));  // stable roots q / qa and qc / q
    const double r1 = q / qa, r2 = q != 0.0 ? qc / q : -1.0;
    // the root where p' crosses from - to +: p'' = qb + 2 qa t > 0
    const double r = qb + 2.0 * qa * r1 > 0.0 ? r1 : r2;
    if (r > 0.0 && r < 1.0) t = r;
  }
  constexpr double kEdge = 1e-3;  // a first guess at an end would only re-evaluate it
  t = t < kEdge ? kEdge : (t > 1.0 - kEdge ? 1.0 - kEdge : t);
  return a.u + h * t;
}

// The lane vector of the search: four lanes on AVX (two points per pass, or one point twice), else two (one point).
#if defined(__AVX__)
using SearchLanes = V4;
#else
using SearchLanes = V2;
#endif

// The search state: problem, budget and the best point so far with its minimizers.
class Search {
 public:
  Search(const QcqpProblem& P, const QcqpOptions& o, ExactSearchResult* r) noexcept : P_(P), o_(o), r_(r) {
    PackAxes(P.axis(0), P.axis(1), P.omega(), P.velocity_relaxed(), &lanes_);
    r_->best.value = INFINITY;
    r_->evaluations = 0;
    r_->budget_exhausted = false;
  }

  // refinement may spend the budget except what the rest of the grid still needs
  bool HasBudget() const noexcept { return r_->evaluations + grid_left_ < o_.exact_max_evaluations; }
  // HasBudget() at a point where the search needs one more evaluation: records a cut if there is none
  // (so that a budget reached exactly, with nothing left to do, is not reported as exhausted)
  bool NeedBudget() noexcept {
    if (HasBudget()) return true;
    cut_ = true;
    return false;
  }
  bool cut() const noexcept { return cut_; }
  void SetGridLeft(int n) noexcept { grid_left_ = n; }

  // V(u), dV/du and d2V/du2 at one point (E = e^u); keeps the minimizers if it is the best so far
  void EvalAt(double u, double E, Eval* e) noexcept {
    const double Einv = 1.0 / E;
    const double ch = 0.5 * (E + Einv), sh = 0.5 * (E - Einv);  // Eq. (4); (14) holds by construction
    double dv;
    const double v = P_.TimeCost(ch, sh, &dv);
    // one point: on AVX the four-lane pass with the point twice (the same operations per lane as a V2)
    LaneValue<SearchLanes> z;
    Pass<true>(Splat<SearchLanes>(u), Splat<SearchLanes>(E), Splat<SearchLanes>(Einv), &z);
    e->u = u;
    e->value = v + (z.value[0] + z.value[1]);
    e->dvalue = dv + (z.dvalue[0] + z.dvalue[1]);
    e->dvalue_left = dv + (z.dvalue_left[0] + z.dvalue_left[1]);
    e->d2value = P_.TimeCostCurvature(ch, sh) + (z.d2value[0] + z.d2value[1]);
    e->bounds = BoundBits(z, 0);
    e->penalized = capture_mode() ? PenaltyBits(z, 0) : 0u;
    e->refined = false;
    ++r_->evaluations;
    Keep(*e, z.s[0], z.s[1], z.p[0], z.p[1]);
  }
  void EvalAt(double u, Eval* e) noexcept { EvalAt(u, std::exp(u), e); }

  // V(u), dV/du at two grid points: in one pass of four lanes (x0, y0, x1, y1) where the target has
  // 256-bit registers (AVX), else two passes of two lanes (four-lane vectors on SSE2 only spill)
  void EvalTwo(double u0, double E0, double u1, double E1, Eval* e0, Eval* e1) noexcept {
#if defined(__AVX__)
    const V4 U = {u0, u0, u1, u1}, E = {E0, E0, E1, E1};
    const V4 Einv = 1.0 / E;
    LaneValue<V4> z;
    Pass<false>(U, E, Einv, &z);
    Finish(u0, E0, Einv[0], z, 0, e0);
    Finish(u1, E1, Einv[2], z, 2, e1);
#else
    LaneValue<V2> z0, z1;
    const double Einv0 = 1.0 / E0, Einv1 = 1.0 / E1;
    Pass<false>(Splat<V2>(u0), Splat<V2>(E0), Splat<V2>(Einv0), &z0);
    Pass<false>(Splat<V2>(u1), Splat<V2>(E1), Splat<V2>(Einv1), &z1);
    Finish(u0, E0, Einv0, z0, 0, e0);
    Finish(u1, E1, Einv1, z1, 0, e1);
#endif
    r_->evaluations += 2;
  }

  // V(u), dV/du at one grid point or kink (no curvature: cell ends need none), as EvalTwo with the point twice
  void EvalOne(double u, double E, Eval* e) noexcept {
    const double Einv = 1.0 / E;
    LaneValue<SearchLanes> z;
    Pass<false>(Splat<SearchLanes>(u), Splat<SearchLanes>(E), Splat<SearchLanes>(Einv), &z);
    Finish(u, E, Einv, z, 0, e);
    ++r_->evaluations;
  }

  // Safeguarded Newton on dV/du in [lo, hi] with dV(lo) < 0 <= dV(hi), V smooth inside, from x in
  // (lo, hi): Newton's step with the analytic d2V/du2 while it stays inside the bracket and, after a
  // Newton step, at least halves the step before last; else false position with the Illinois weighting
  // (which also closes on a root at an end of the bracket, where V' may jump), kept at least the
  // tolerance inside the bracket, or bisection if the bracket did not halve over the last two steps (d2V/du2 jumps where
  // the active set of the per-dT QPs changes). Stops when the Newton step or the bracket falls below
  // the tolerance; returns the last point evaluated (u = NaN if none).
  Eval Refine(Eval lo, Eval hi, double x) noexcept {
    const double eps = std::numeric_limits<double>::epsilon();
    Eval c{NAN, INFINITY, 0.0, 0.0, NAN, 0u, 0u, false};
    double f_lo = lo.dvalue, f_hi = hi.dvalue;
    double dx = hi.u - lo.u, dx_old = dx;
    double width_1 = hi.u - lo.u, width_2 = INFINITY;  // the bracket one and two steps ago
    int side = 0, repeats = 0;  // the end the last point replaced (-1 lo, +1 hi), how many times in a row
    double kink_u[4] = {NAN, NAN, NAN, NAN};  // capture-aware mode: the kink of each penalized bit in this bracket
    bool kink_taken[4] = {false, false, false, false};  // ... and whether it was evaluated
    bool newton_last = false;   // the last point came from a Newton step
    for (int it = 0; it < o_.exact_max_refine_iterations; ++it) {
      if (!NeedBudget()) break;
      EvalAt(x, &c);
      if (c.dvalue == 0.0) break;
      // the bracket; Illinois: halve the slope kept at an end that survived twice
      const int new_side = c.dvalue < 0.0 ? -1 : 1;
      repeats = new_side == side ? repeats + 1 : 1;
      side = new_side;
      if (side < 0) {
        lo = c, f_lo = c.dvalue;
        if (repeats > 1) f_hi *= 0.5;
      } else {
        hi = c, f_hi = c.dvalue;
        if (repeats > 1) f_lo *= 0.5;
      }
      const double tol = 2.0 * eps * std::fabs(c.u) + 0.5 * o_.exact_u_tolerance;
      const double width = hi.u - lo.u;
      if (width <= 2.0 * tol) return Closed(c, lo, hi);
      // capture-aware mode: where the region's end becomes reachable V' jumps by the penalty (~1e13 against ~1e9
      // on the other side), which Newton and false position approach only linearly. That kink u_k is a root of the
      // box corner's offset (QcqpProblem::CaptureKink, once per bracket: it stays inside as the bracket shrinks);
      // the next point is 4 tol past it, first on the side of the end that is not penalized there, then on the
      // other side, so the bracket either moves into one regime, where V is smooth again, or closes around u_k
      // within 4 tol on both sides: then u_k itself, and the minimum is the kink (the best point is kept).
      if (const unsigned diff = lo.penalized ^ hi.penalized) {
        double xk = NAN;
        bool straddles = false;
        for (int bit = 0; bit < 4 && std::isnan(xk); ++bit) {
          if (!(diff & (1u << bit))) continue;
          if (!(kink_u[bit] >= lo.u && kink_u[bit] <= hi.u)) kink_u[bit] = P_.CaptureKink(bit, lo.u, hi.u);
          const double uk = kink_u[bit];
          if (std::isnan(uk)) continue;
          const double toward = (lo.penalized & (1u << bit)) ? 4.0 * tol : -4.0 * tol;
          for (const double x_try : {uk + toward, uk - toward}) {
            if (x_try > lo.u + tol && x_try < hi.u - tol) {
              xk = x_try;
              break;
            }
          }
          // straddled: u_k itself once (4 tol beside it the other axis's penalty may still be active, whose slope
          // would cost 4 tol x 1e13)
          if (std::isnan(xk) && !kink_taken[bit] && uk > lo.u && uk < hi.u) xk = uk, kink_taken[bit] = true;
          straddles |= std::isnan(xk);
        }
        if (std::isnan(xk) && straddles) return Closed(c, lo, hi);
        if (!std::isnan(xk)) {
          newton_last = false;
          width_2 = width_1;
          width_1 = width;
          dx_old = dx;
          dx = xk - c.u;
          x = xk;
          continue;
        }
      }
      const double step = c.d2value > 0.0 ? -c.dvalue / c.d2value : NAN;
      if (std::fabs(step) <= tol) {  // Newton converged
        c.refined = true;
        break;
      }
      double xn = c.u + step;
      // the halving test guards a run of Newton steps; after a false-position or bisection step (whose size
      // says nothing about Newton's convergence) a Newton step inside the bracket is taken
      const bool newton = xn > lo.u && xn < hi.u && (!newton_last || 2.0 * std::fabs(step) <= std::fabs(dx_old));
      newton_last = newton;
      if (!newton) {
        if (width > 0.5 * width_2) {
          xn = 0.5 * (lo.u + hi.u);
        } else {
          xn = lo.u - f_lo * width / (f_hi - f_lo);  // false position
          xn = xn < lo.u + tol ? lo.u + tol : (xn > hi.u - tol ? hi.u - tol : xn);
          if (!(xn > lo.u && xn < hi.u)) xn = 0.5 * (lo.u + hi.u);
        }
      }
      width_2 = width_1;
      width_1 = width;
      dx_old = dx;
      dx = xn - c.u;
      x = xn;
    }
    return c;
  }

  // The last point c of a bracket [lo, hi] closed to the tolerance around the minimum, with the slopes of V on
  // either side of the bracket: left of it lo's right derivative, right of it hi's left one (at a kink minimum,
  // where V' jumps from - to + inside the bracket, c's own derivative from one side would tell Split that the
  // other side of c still descends, and it would search there again)
  static Eval Closed(Eval c, const Eval& lo, const Eval& hi) noexcept {
    if (c.u == hi.u) c.dvalue_left = lo.dvalue;
    if (c.u == lo.u) c.dvalue = hi.dvalue_left;
    c.refined = true;
    return c;
  }

  // One cell [a, b] of the search, V smooth inside (kinks are cell ends). A sign change of dV/du
  // from - (right of a) to + (left of b) brackets a local minimum: refined (from the previous optimum
  // if the bracket holds it, else from the cubic Hermite model's minimum), and the two parts on either
  // side of it are checked as below (a bracket may hold three extrema). Otherwise the cubic Hermite
  // model of V from the values and slopes at both ends is checked for an interior local minimum (a dip
  // with two extrema inside the cell, which the sign test cannot see); if it has one, the cell is split
  // there. At most kMaxSplitDepth levels.
  static constexpr int kMaxSplitDepth = 3;
  void Cell(const Eval& a, const Eval& b, double warm_u, int depth) noexcept {
    const double ga = a.dvalue, gb = b.dvalue_left;
    // (a minimum found before at an end is that end: the Hermite check below still looks for a dip inside)
    if (ga < 0.0 && gb >= 0.0 && !a.refined && !b.refined) {
      Eval hi = b;
      hi.dvalue = gb;
      const double x = warm_u > a.u && warm_u < b.u ? warm_u : HermiteRoot(a, ga, b, gb);
      const Eval root = Refine(a, hi, x);
      if (root.u > a.u && root.u < b.u) {
        Split(a, root, warm_u, depth + 1);
        Split(root, b, warm_u, depth + 1);
      }
      return;
    }
    Split(a, b, warm_u, depth);
  }

  // The cubic Hermite check of Cell: splits [a, b] at the model's interior minimum, if any.
  void Split(const Eval& a, const Eval& b, double warm_u, int depth) noexcept {
    if (depth >= kMaxSplitDepth) return;
    const double ga = a.dvalue, gb = b.dvalue_left;
    // p(t) = c0 + c1 t + c2 t^2 + c3 t^3 on t in [0, 1]; p'(t) = c1 + 2 c2 t + 3 c3 t^2
    const double h = b.u - a.u;
    const double c1 = h * ga, c2 = 3.0 * (b.value - a.value) - h * (2.0 * ga + gb),
                 c3 = 2.0 * (a.value - b.value) + h * (ga + gb);
    double t_min = -1.0;
    const double qa = 3.0 * c3, qb = 2.0 * c2, qc = c1;
    if (std::fabs(qa) <= 1e-300) {
      if (qb > 0.0) t_min = -qc / qb;  // p'' = qb > 0
    } else {
      const double disc = qb * qb - 4.0 * qa * qc;
      // p' from >= 0 to <= 0 has one root in (0, 1), a maximum; with both end slopes of one sign a
      // minimum inside needs the vertex of p', -qb / (2 qa), inside (0, 1) (else p' is monotone there)
      if (!(disc > 0.0) || (ga >= 0.0 && gb <= 0.0)) return;
      if ((ga >= 0.0) == (gb >= 0.0) && !(qa > 0.0 ? (-qb > 0.0 && -qb < 2.0 * qa) : (-qb < 0.0 && -qb > 2.0 * qa))) {
        return;
      }
      // the root with p'' = qb + 2 qa t > 0
      const double sq = std::sqrt(disc);
      const double q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));  // stable roots q / qa and qc / q
      const double r1 = q / qa, r2 = q != 0.0 ? qc / q : -1.0;
      t_min = qb + 2.0 * qa * r1 > 0.0 ? r1 : r2;
    }
    constexpr double kEdge = 1e-3;  // a model minimum at an end is the end itself
    if (!(t_min > kEdge && t_min < 1.0 - kEdge) || !NeedBudget()) return;
    Eval m;
    EvalAt(a.u + h * t_min, &m);
    // a split point that is the best so far with a nonzero slope sits beside a minimum that the grid
    // could not bracket (both slopes of the cell > 0 around a dip; measured: 1 state in 20,000):
    // Newton steps on dV/du from it (the model's curvature where d2V/du2 <= 0), until dV/du changes
    // sign, then the safeguarded Newton on that bracket (at most kMaxFollowSteps steps)
    if (m.value <= r_->best.value && m.dvalue != 0.0) {
      double k = m.d2value > 0.0 ? m.d2value : (qb + 2.0 * qa * t_min) / (h * h);  // p'' in u
      Eval cur = m;
      constexpr int kMaxFollowSteps = 8;
      for (int it = 0; it < kMaxFollowSteps && k > 0.0; ++it) {
        double un = cur.u - cur.dvalue / k;
        const double lo_u = a.u + 1e-6 * h, hi_u = b.u - 1e-6 * h;
        un = un < lo_u ? lo_u : (un > hi_u ? hi_u : un);
        if (un == cur.u || !NeedBudget()) break;
        Eval n;
        EvalAt(un, &n);
        if ((n.dvalue < 0.0) != (cur.dvalue < 0.0)) {
          const Eval& lo = n.u < cur.u ? n : cur;
          const Eval& hi = n.u < cur.u ? cur : n;
          Refine(lo, hi, HermiteRoot(lo, lo.dvalue, hi, hi.dvalue));
          break;
        }
        k = n.d2value > 0.0 ? n.d2value : (n.dvalue - cur.dvalue) / (n.u - cur.u);  // else the secant's
        if (n.value <= cur.value) cur = n;
      }
    }
    Cell(a, m, warm_u, depth + 1);
    Cell(m, b, warm_u, depth + 1);
  }

 private:
  // a grid point from lanes i, i + 1 of z: the duration terms added, the best kept
  template <class V>
  void Finish(double u, double E, double Einv, const LaneValue<V>& z, int i, Eval* e) noexcept {
    const double ch = 0.5 * (E + Einv), sh = 0.5 * (E - Einv);  // Eq. (4)
    double dv;
    const double v = P_.TimeCost(ch, sh, &dv);
    e->u = u;
    e->value = v + (z.value[i] + z.value[i + 1]);
    e->dvalue = dv + (z.dvalue[i] + z.dvalue[i + 1]);
    e->dvalue_left = dv + (z.dvalue_left[i] + z.dvalue_left[i + 1]);
    e->d2value = NAN;
    e->bounds = BoundBits(z, i);
    e->penalized = capture_mode() ? PenaltyBits(z, i) : 0u;
    e->refined = false;
    Keep(*e, z.s[i], z.s[i + 1], z.p[i], z.p[i + 1]);
  }

  // the best point so far, with its minimizers
  void Keep(const Eval& e, double s_x, double s_y, double p_x, double p_y) noexcept {
    if (e.value < r_->best.value) {
      QcqpProblem::ValueAtU& b = r_->best;
      b.u = e.u, b.value = e.value, b.dvalue = e.dvalue;
      b.s[0] = s_x, b.s[1] = s_y, b.p[0] = p_x, b.p[1] = p_y;
    }
  }

  // one pass of EvalLanes over the packed axes, in the mode's variant (V = SearchLanes)
  template <bool kCurvature, class V>
  void Pass(V U, V E, V Einv, LaneValue<V>* z) const noexcept {
    if (lanes_.capture) {
      EvalLanes<V, kCurvature, true>(lanes_, U, E, Einv, z);
    } else {
      EvalLanes<V, kCurvature>(lanes_, U, E, Einv, z);
    }
  }

  // the capture-aware mode is on (else no lane is ever penalized)
  bool capture_mode() const noexcept { return lanes_.capture; }

  const QcqpProblem& P_;
  const QcqpOptions& o_;
  ExactSearchResult* r_;
  AxisLanes<SearchLanes> lanes_;
  int grid_left_ = 0;  // grid points and kinks not yet evaluated
  bool cut_ = false;   // refinement wanted an evaluation beyond the budget
};

}  // namespace

void ExactSearch(const QcqpProblem& P, const QcqpOptions& o, double warm_u, ExactSearchResult* result) noexcept {
  Search search(P, o, result);
  GridPoints grid(P, o);
  if (!(std::isfinite(warm_u) && warm_u > P.u_min() && warm_u < P.u_max())) warm_u = -1.0;
  // The grid in chunks: every grid point of a chunk is evaluated first, two per pass (independent
  // passes, which the CPU overlaps), then the kinks of V' that matter (below), then the cells in order.
  // g[0] is the last point of the previous chunk (u_min for the first).
  // A kink (a swing-velocity bound meets its step bound, QcqpProblem::kink) is where V' jumps up if
  // s rides that bound there; it becomes a cell end if s is at that bound at either grid point of its
  // cell. Otherwise V is smooth across it unless s touches the bound only in between, and even then V'
  // only jumps up there (V' from - to + is still a bracket whose root the refinement closes on; a kink
  // minimum beside a local maximum inside the same cell is left to the Hermite check). That last case is
  // not exercised by the tests: an instrumented copy saw s at a kink's bound at neither grid end in 0 of
  // 500,000 test states and in 2 of 4 million states with random weights, limits and options, neither a
  // miss (independent review, 2026-12-18).
  constexpr int kChunk = 64, kMaxKinks = 4;
  Eval g[kChunk + 1], kinks[kMaxKinks];
  const Eval* pts[kChunk + 1 + kMaxKinks];
  double us[kChunk + 1], Es[kChunk + 1];
  int kink_cell[kMaxKinks];
  us[0] = grid.u_lo(), Es[0] = grid.E_lo();
  int next_kink = 0;
  for (bool first = true;; first = false) {
    int n = 0;  // grid points of this chunk after g[0]
    while (n < kChunk && grid.Next(&us[n + 1], &Es[n + 1])) ++n;
    const bool last_chunk = n < kChunk;
    // the chunk's grid (the first chunk evaluates u_min too), two per pass; an odd last point waits for
    // the kinks' pass, and the kinks of its cell are then taken without looking at its bounds
    int k = first ? 0 : 1;
    const bool odd = (n + 1 - k) % 2 == 1;
    for (; k + 1 <= n; k += 2) search.EvalTwo(us[k], Es[k], us[k + 1], Es[k + 1], &g[k], &g[k + 1]);
    // the kinks inside its cells where s is at the kink's bound at either end
    int m = 0;
    for (int j = 1; j <= n && next_kink < P.num_kinks(); ++j) {
      for (; next_kink < P.num_kinks() && P.kink(next_kink) < us[j]; ++next_kink) {
        const double uk = P.kink(next_kink);
        const unsigned bit = 1u << P.kink_bound(next_kink);
        if (uk > us[j - 1] && ((odd && j == n) || ((g[j - 1].bounds | g[j].bounds) & bit))) {
          kink_cell[m] = j, kinks[m++].u = uk;
        }
      }
    }
    // the passes for the odd grid point and the kinks
    Eval* out[kMaxKinks + 1];
    double ju[kMaxKinks + 1], jE[kMaxKinks + 1];
    int jobs = 0;
    if (odd) out[jobs] = &g[n], ju[jobs] = us[n], jE[jobs++] = Es[n];
    for (int q = 0; q < m; ++q) out[jobs] = &kinks[q], ju[jobs] = kinks[q].u, jE[jobs++] = std::exp(kinks[q].u);
    for (k = 0; k + 1 < jobs; k += 2) search.EvalTwo(ju[k], jE[k], ju[k + 1], jE[k + 1], out[k], out[k + 1]);
    if (k < jobs) search.EvalOne(ju[k], jE[k], out[k]);
    // kinks of later chunks still to be evaluated count against the budget like grid points
    search.SetGridLeft(grid.Remaining() + (P.num_kinks() - next_kink));
    // the cells, kinks merged in
    int np = 0;
    pts[np++] = &g[0];
    for (int j = 1, q = 0; j <= n; ++j) {
      for (; q < m && kink_cell[q] == j; ++q) pts[np++] = &kinks[q];
      pts[np++] = &g[j];
    }
    for (int j = 1; j < np; ++j) search.Cell(*pts[j - 1], *pts[j], warm_u, 0);
    if (last_chunk) break;
    g[0] = g[n], us[0] = us[n], Es[0] = Es[n];
  }
  search.SetGridLeft(0);
  result->budget_exhausted = search.cut();
}

}  // namespace gaitsynth::qcqp
