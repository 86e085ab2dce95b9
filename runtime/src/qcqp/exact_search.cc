#include "gaitsynth/qcqp/exact_search.h"

#include <cmath>
#include <limits>

#include "gaitsynth/qcqp/value_function.h"

namespace gaitsynth::qcqp {
namespace {

// One point of the 1-D search: u, V(u), dV/du from the right and from the left (they differ
// only at a kink).
struct Eval {
  double u = 0.0, value = INFINITY, dvalue = 0.0, dvalue_left = 0.0;
};

// The search state: problem, budget and the best point so far with its minimizers.
class Search {
 public:
  Search(const QcqpProblem& P, const QcqpOptions& o, ExactSearchResult* r) noexcept : P_(P), o_(o), r_(r) {
    PackAxes(P.axis(0), P.axis(1), P.omega(), P.velocity_relaxed(), &pair_);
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

  // V(u), dV/du with E = e^u; keeps the minimizers if the point is the best so far
  void EvalAt(double u, double E, Eval* e) noexcept {
    const double Einv = 1.0 / E;
    const double ch = 0.5 * (E + Einv), sh = 0.5 * (E - Einv);  // Eq. (4); (14) holds by construction
    double dv;
    const double v = P_.TimeCost(ch, sh, &dv);
    PairValue z;
    EvalAxisPair(pair_, u, E, Einv, &z);
    e->u = u;
    e->value = v + z.value;
    e->dvalue = dv + z.dvalue;
    e->dvalue_left = dv + z.dvalue_left;
    ++r_->evaluations;
    if (e->value < r_->best.value) {
      QcqpProblem::ValueAtU& b = r_->best;
      b.u = u, b.value = e->value, b.dvalue = e->dvalue;
      b.s[0] = z.s[0], b.s[1] = z.s[1], b.p[0] = z.p[0], b.p[1] = z.p[1];
    }
  }

  // Brent's safeguarded root search (inverse quadratic / secant steps, bisection fallback) on
  // dV/du in [a, b] with dV(a) < 0 <= dV(b), V smooth inside.
  Eval RefineBracket(Eval a, Eval b) noexcept {
    const double eps = std::numeric_limits<double>::epsilon();
    Eval c = a;
    double d = b.u - a.u, e = d;
    for (int it = 0; it < o_.exact_max_refine_iterations; ++it) {
      if ((b.dvalue > 0.0) == (c.dvalue > 0.0)) {
        c = a;
        d = e = b.u - a.u;
      }
      if (std::fabs(c.dvalue) < std::fabs(b.dvalue)) {
        a = b;
        b = c;
        c = a;
      }
      const double tol = 2.0 * eps * std::fabs(b.u) + 0.5 * o_.exact_u_tolerance;
      const double m = 0.5 * (c.u - b.u);
      if (std::fabs(m) <= tol || b.dvalue == 0.0) break;
      if (!NeedBudget()) break;
      if (std::fabs(e) >= tol && std::fabs(a.dvalue) > std::fabs(b.dvalue)) {
        double p, q;
        const double s = b.dvalue / a.dvalue;
        if (a.u == c.u) {
          p = 2.0 * m * s;  // secant
          q = 1.0 - s;
        } else {
          const double qa = a.dvalue / c.dvalue, r = b.dvalue / c.dvalue;  // inverse quadratic
          p = s * (2.0 * m * qa * (qa - r) - (b.u - a.u) * (r - 1.0));
          q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
        }
        if (p > 0.0) q = -q; else p = -p;
        if (2.0 * p < std::fmin(3.0 * m * q - std::fabs(tol * q), std::fabs(e * q))) {
          e = d;
          d = p / q;
        } else {
          d = m;
          e = d;
        }
      } else {
        d = m;
        e = d;
      }
      a = b;
      const double u_next = b.u + (std::fabs(d) > tol ? d : (m > 0.0 ? tol : -tol));
      EvalAt(u_next, std::exp(u_next), &b);
    }
    return b;
  }

  // One cell [a, b] of the search, V smooth inside (kinks are cell ends). A sign change of dV/du
  // from - (right of a) to + (left of b) brackets a local minimum: refined, and the two parts on
  // either side of it are checked as below (a bracket may hold three extrema). Otherwise the cubic
  // Hermite model of V from the
  // values and slopes at both ends is checked for an interior local minimum (a dip with two extrema
  // inside the cell, which the sign test cannot see); if it has one, the cell is split there. At most
  // kMaxSplitDepth levels.
  static constexpr int kMaxSplitDepth = 3;
  void Cell(const Eval& a, const Eval& b, double warm_u, int depth) noexcept {
    const double ga = a.dvalue, gb = b.dvalue_left;
    if (ga < 0.0 && gb >= 0.0) {
      Eval lo = a, hi = b;
      hi.dvalue = gb;
      if (warm_u > lo.u && warm_u < hi.u && HasBudget()) {  // warm start: split at the previous optimum
        Eval w;
        EvalAt(warm_u, std::exp(warm_u), &w);
        if (w.dvalue < 0.0) lo = w; else hi = w;
      }
      Eval root = RefineBracket(lo, hi);
      root.dvalue_left = root.dvalue;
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
      if (disc > 0.0) {
        // the root with p'' = qb + 2 qa t > 0
        const double sq = std::sqrt(disc);
        const double q = -0.5 * (qb + (qb >= 0.0 ? sq : -sq));  // stable roots q / qa and qc / q
        const double r1 = q / qa, r2 = q != 0.0 ? qc / q : -1.0;
        t_min = qb + 2.0 * qa * r1 > 0.0 ? r1 : r2;
      }
    }
    constexpr double kEdge = 1e-3;  // a model minimum at an end is the end itself
    if (!(t_min > kEdge && t_min < 1.0 - kEdge) || !NeedBudget()) return;
    Eval m;
    const double um = a.u + h * t_min;
    EvalAt(um, std::exp(um), &m);
    // a split point that is the best so far with a nonzero slope sits beside a minimum that the grid
    // could not bracket (both slopes of the cell > 0 around a dip; measured: 1 state in 20,000):
    // secant steps on dV/du from it, starting from the model's curvature, until dV/du changes sign,
    // then Brent on that bracket (at most kMaxFollowSteps steps)
    if (m.value <= r_->best.value && m.dvalue != 0.0) {
      double k = (qb + 2.0 * qa * t_min) / (h * h);  // p'' in u
      Eval cur = m;
      constexpr int kMaxFollowSteps = 8;
      for (int it = 0; it < kMaxFollowSteps && k > 0.0; ++it) {
        double un = cur.u - cur.dvalue / k;
        const double lo_u = a.u + 1e-6 * h, hi_u = b.u - 1e-6 * h;
        un = un < lo_u ? lo_u : (un > hi_u ? hi_u : un);
        if (un == cur.u || !NeedBudget()) break;
        Eval n;
        EvalAt(un, std::exp(un), &n);
        if ((n.dvalue < 0.0) != (cur.dvalue < 0.0)) {
          if (n.u < cur.u) RefineBracket(n, cur); else RefineBracket(cur, n);
          break;
        }
        k = (n.dvalue - cur.dvalue) / (n.u - cur.u);  // secant curvature
        if (n.value <= cur.value) cur = n;
      }
    }
    Cell(a, m, warm_u, depth + 1);
    Cell(m, b, warm_u, depth + 1);
  }

 private:
  const QcqpProblem& P_;
  const QcqpOptions& o_;
  ExactSearchResult* r_;
  AxisPair pair_;
  int grid_left_ = 0;  // grid points and kinks not yet evaluated
  bool cut_ = false;   // refinement wanted an evaluation beyond the budget
};

}  // namespace

void ExactSearch(const QcqpProblem& P, const QcqpOptions& o, double warm_u, ExactSearchResult* result) noexcept {
  Search search(P, o, result);
  const double u_lo = P.u_min(), u_hi = P.u_max();
  const double E_lo = std::exp(u_lo);
  Eval prev, cur;
  search.EvalAt(u_lo, E_lo, &prev);
  const double span = u_hi - u_lo;
  if (span > 1e-14) {
    int n = static_cast<int>(std::ceil(span / o.exact_grid_step)) + 1;
    n = n < 2 ? 2 : (n > o.exact_max_grid_points ? o.exact_max_grid_points : n);
    const double h = span / (n - 1);
    // At u = 0 the CoP has no lever (its effect grows like u), and at a u_min set by the
    // swing-velocity limits the step interval collapses; V can dip sharply right after such a
    // point (measured: V' from +8e8 to -3e7 within u = 5e-4 as the CoP saturates, then a local
    // minimum at u = 0.004), so the first cell gets geometric points u_lo + h R^-k, k = n_sub..1,
    // R = 2^kSubLog2, down to kMinSubStep in u (0.03 ms).
    // (R = 8: 1 miss in 10,000 random states with R = 16, none with 4 or 8)
    constexpr int kSubLog2 = 3;
    constexpr double kMinSubStep = 1e-4;
    // This also holds for a u_lo just above 0 (t_e just below T_min; measured: u_lo = 1.3e-5, V' from
    // +4e8 to -1.6e8 by u = 0.006, minimum at u = 0.035, missed by the plain grid under a 2 m/s push
    // with the WholeBody weights, qcqp_dense_reference_test), so every u_lo < h counts as degenerate.
    const bool special_start = u_lo < h || u_lo > P.u_duration_min();
    int n_sub = 0;
    if (special_start) {
      while (n_sub < 12 && h * std::ldexp(1.0, -kSubLog2 * (n_sub + 1)) >= kMinSubStep) ++n_sub;
    }
    // e^u by running products: one exp for e^{h R^-n_sub}, raised to the R-th power per sub-point
    double r_sub = std::exp(std::ldexp(h, -kSubLog2 * n_sub));
    double ratio = std::exp(h);
    if (!(std::isfinite(warm_u) && warm_u > u_lo && warm_u < u_hi)) warm_u = -1.0;
    double E = E_lo, frac = std::ldexp(1.0, -kSubLog2 * n_sub);
    int kink = 0;
    for (int j = 1 - n_sub; j < n; ++j) {
      double u, E_u;
      if (j <= 0) {  // geometric sub-points of the first cell
        u = u_lo + h * frac;
        E_u = E_lo * r_sub;
        for (int k = 0; k < kSubLog2; ++k) r_sub *= r_sub;
        frac = std::ldexp(frac, kSubLog2);
      } else {
        E *= ratio;
        u = j == n - 1 ? u_hi : u_lo + j * h;
        E_u = j == n - 1 ? std::exp(u_hi) : E;
      }
    // the kinks of V' are search points too, so that V is smooth inside every cell
      while (kink < P.num_kinks() && P.kink(kink) < u) {
        const double uk = P.kink(kink++);
        if (uk <= prev.u) continue;
        search.EvalAt(uk, std::exp(uk), &cur);
        search.SetGridLeft((n - j) + (P.num_kinks() - kink));
        search.Cell(prev, cur, warm_u, 0);
        prev = cur;
      }
      search.EvalAt(u, E_u, &cur);
      search.SetGridLeft((n - 1 - j) + (P.num_kinks() - kink));
      search.Cell(prev, cur, warm_u, 0);
      prev = cur;
    }
  }
  search.SetGridLeft(0);
  result->budget_exhausted = search.cut();
}

}  // namespace gaitsynth::qcqp
