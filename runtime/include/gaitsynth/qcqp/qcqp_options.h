#pragma once

#include <cmath>
#include <string>

namespace gaitsynth::qcqp {

// Weight coefficients sigma of the cost (7). Table IV prints each entry as "a / b"; the Appendix
// says "the right one is for LIP simulations while the left one is for the whole-body
// simulations", so b is the `lip` preset and a is `whole_body`.
// sigma_b_x / sigma_b_y weight the DCM touchdown term added to make stepping engage (not in the
// paper; see qcqp_problem.h for the derivation and the choice sigma_b = 100 sigma_s).
struct QcqpWeights {
  double sigma_s_x = 3e8;       // Table IV, lip column
  double sigma_s_y = 1e9;       // Table IV, lip column
  double sigma_t_ch = 2.5e7;    // Table IV, lip column
  double sigma_t_sh = 2.5e7;    // Table IV, lip column
  double sigma_p_x = 5e6;       // Table IV, lip column
  double sigma_p_y = 5e6;       // Table IV, lip column
  double sigma_c_x = 1e6;       // Table IV, lip column: final CoM position c_x(T)
  double sigma_c_y = 8e6;       // Table IV, lip column
  double sigma_cdot_x = 8e6;    // Table IV, lip column: final CoM velocity
  double sigma_cdot_y = 8e5;    // Table IV, lip column
  double sigma_b_x = 3e10;      // DCM coupling (ours): = 100 sigma_s_x
  double sigma_b_y = 1e11;      // DCM coupling (ours): = 100 sigma_s_y

  static QcqpWeights Lip();        // Table IV right column + DCM coupling
  static QcqpWeights WholeBody();  // Table IV left column + DCM coupling
  // "lip" or "whole_body"; returns false for any other name.
  static bool FromPresetName(const std::string& name, QcqpWeights* weights);
};

// How the products p * t_ch, p * t_sh of eq. (5) enter the cost.
enum class BilinearForm {
  kTrue,        // the real bilinear dynamics (default; quadratic in (s, p) for a fixed dT)
  kLinearized,  // Sec. III.B: the CoP in the products replaced by the measured CoP, eq. (10)-(12)
};

// Reference of the final CoM position c(T) in the cost.
enum class FinalComReference {
  kReferenceStep,  // Eq. (8): c(T)^ref = s^ref / 2 (default)
  kChosenStep,     // Eq. (6) read literally: c(T)^ref = s / 2, couples c(T) to the chosen foothold
};

enum class QcqpSolverType {
  kExact,  // eliminate (14) by dT, exact 2-variable box QPs per dT, 1-D global search (default)
  kSqp,    // NLopt SLSQP on X = [s_x, s_y, t_ch, t_sh, p_x, p_y] with analytic gradients (the paper's)
};

// Everything the QCQP of Sec. III.B needs. Bounds from Table V, robot from Sec. V.
struct QcqpOptions {
  QcqpWeights weights = QcqpWeights::Lip();  // Sec. V.A (LIP simulations) is the default
  double g = 9.81;    // m/s^2
  double z_c = 0.89;  // Sec. V: Z_c = 0.89 m

  // step location, Table V; s_y is signed in the support frame: left support => s_y < 0
  double s_x_min = -0.05;     // Table V
  double s_x_max = 0.2;       // Table V
  double s_y_abs_min = 0.11;  // Table V, |s_y|
  double s_y_abs_max = 0.26;  // Table V, |s_y|

  // step duration T = t_e + dT, eq. (13)
  double T_min = 0.5;  // Table V
  double T_max = 1.2;  // Table V

  // swing-foot velocity limits, Table V: the swing foot covers s - (its current position) in the
  // remaining time dT, so sdot_min * dT <= s - f <= sdot_max * dT (linear in s for a fixed dT).
  // The y limits are given for left support and mirrored for right support.
  double sdot_x_min = -0.75;  // Table V, m/s
  double sdot_x_max = 1.5;    // Table V, m/s
  double sdot_y_min = -1.0;   // Table V, m/s
  double sdot_y_max = 1.0;    // Table V, m/s

  // CoP box (15) in the support-foot frame, Table V. The y bounds are read as the LEFT foot's
  // (outer edge +0.05, inner edge -0.04) and mirrored for the right foot, since the feet are
  // mirror images: right support uses [-p_y_max, -p_y_min] = [-0.05, 0.04].
  double p_x_min = -0.03;  // Table V
  double p_x_max = 0.07;   // Table V
  double p_y_min = -0.04;  // Table V
  double p_y_max = 0.05;   // Table V
  bool mirror_p_y_for_right_support = true;

  BilinearForm bilinear_form = BilinearForm::kTrue;
  FinalComReference final_com_reference = FinalComReference::kReferenceStep;
  QcqpSolverType solver = QcqpSolverType::kExact;
  // DCM coupling with a one-step preview (default; see qcqp_problem.h): penalize the DCM error at the end of the
  // NEXT step (CoP at the next foot, duration T_ref) instead of at this touchdown; false: xi(T) - s - b_ref
  bool dcm_preview = true;
  // start from the previous solution of the same step (exact: refine its basin first; SLSQP: x0)
  bool warm_start = true;

  // Capture-aware mode (issue 15, beyond the paper; see qcqp_problem.h): the DCM offset at touchdown, xi(T) - s,
  // must lie in the next stance foot's capture region, the states from which the bounds of these options still
  // avoid a fall (viability kernel u capture basin at a step's start, capture_region.h), shrunk by capture_margin
  // on each side. Exact solver only. Enforced as an exact L1 penalty, capture_penalty per metre outside the region:
  // whenever some admissible (s, p, T) puts the DCM inside, the optimum does so (the penalty exceeds the
  // constraint's multiplier; qcqp_capture_test: 0 of 3000 random states outside where the region is reachable); a
  // state from which no admissible choice reaches it gets the choice nearest to it, the cost weighed against
  // capture_penalty per metre (measured at most 3e-8 m farther than the nearest; the soft fallback,
  // QcqpSummary::capture_violation says by how much). Off by default: today's optimizer (the shipped config,
  // artifacts/config/comanplus.pbtxt; docs/capture_aware.md has the measurements). Needs
  // mirror_p_y_for_right_support and T_min > 0.
  bool capture_constraint = false;
  // m: the simulator's fall margin is also 1 cm. Measured on Sec. V.A with the QCQP every tick (largest recoverable
  // scale with margins 0 / 0.005 / 0.01 / 0.015 / 0.02 / 0.03 m: 0.656 / 0.664 / 0.660 / 0.664 / 0.664 / 0.660,
  // docs/capture_aware.md): insensitive; 1 cm keeps the touchdown DCM off the region's end by the simulator's margin
  double capture_margin = 0.01;
  // cost per metre outside the region (the cost's units, Table IV): exact on every tested state (qcqp_capture_test),
  // and the penalty of r's rounding (1e14 x 1e-16 m = 0.01) stays negligible (Validate: at most 1e16)
  double capture_penalty = 1e14;

  // exact method: uniform grid in u = omega dT with at most this spacing (0.5 in u = 150 ms), plus
  // the kinks of V', geometric points after a degenerate start (u_min below 0.1 and one grid step, or set by
  // the swing-velocity limits) and cubic-model splits (exact_search.h). Tested, not proven:
  // qcqp_dense_reference_test finds no worse optimum (> 1e-9 relative) than an independent reference
  // (4001 points in u, golden section around every grid-local minimum) on 3 x 10,000 seeded random
  // states with pushes up to 2 m/s (default = shipped weights cold and warm, WholeBody cold); offline
  // also none on 3 x 100,000 such states, nor on 3 x 15,000 with a 16,001-point reference;
  // qcqp_random_states_test: none against its 1001-point reference and SLSQP on 2 x 10,000 states
  // with pushes up to 1 m/s (+ 2 x 1000 WholeBody / linearized). A dip inside a cell whose end slopes
  // have the same sign and whose Hermite model is monotone stays invisible to the search.
  // (The sign test alone missed 6 of 8000 at 0.25, and 8 of 10,000 even at 0.1 once the geometric
  // start points were 4 instead of 6; a u_min just above 0 without them: 1 of 30,000 WholeBody
  // states at 2 m/s, by 8.7e-4 relative.)
  // (With the Newton refinement and the kinks taken only where s is at their bound at a neighbouring
  // grid point: none either, offline, on the 3 x 100,000 states of the same three cases; worst +2.9e-14;
  // with the right-hand slope at a kink and Newton steps after bisection: none on other 3 x 100,000
  // (seeds 901-903), worst +6.1e-14.)
  // at most this many points; the Newton refinement on dV/du stops when its step or the bracket is below
  // this width in u, or after this many steps
  double exact_grid_step = 0.5;
  int exact_max_grid_points = 64;
  double exact_u_tolerance = 1e-13;
  int exact_max_refine_iterations = 60;
  // exact method: the first grid cell after u_min (where V can dip within 5e-4 in u) gets geometric points
  // u_min + h R^-k, R = 2^exact_start_ratio_log2, down to 1e-4 in u. 3 (R = 8) for the paper's limits (Table V):
  // no miss on the dense references above. With much slower swing-velocity limits a dip can fall between
  // two such points: sdot in [-0.3, 0.4] x [-0.3, 0.3] m/s and the swing foot up to 0.8 m off, 1 miss in
  // 30,000 states (by 0.26 %, SLSQP misses it too) with 3, none with 2 (R = 4), which costs 1.2 more
  // evaluations per solve (8.3 -> 9.5 on the default limits). In [1, 4].
  int exact_start_ratio_log2 = 3;
  // exact method: budget of evaluations of V per solve (grid, kinks, splits, refinement); must exceed
  // exact_max_grid_points + 16 so that the grid always completes; reaching it gives kMaxIterations
  int exact_max_evaluations = 256;

  // SLSQP (NLopt): evaluation and wall-time budget, tolerances
  int sqp_max_evaluations = 200;
  double sqp_max_time = 1e-3;  // s
  double sqp_xtol_rel = 1e-10;
  double sqp_ftol_rel = 1e-14;
  double sqp_equality_tolerance = 1e-10;  // of eq. (14)
  double sqp_feasibility_tolerance = 1e-6;  // a returned point violating more is not usable

  // measured states beyond these are rejected as absurd
  double max_abs_com_position = 2.0;   // m, support frame
  double max_abs_com_velocity = 10.0;  // m/s
  double max_abs_cop = 1.0;            // m
  double max_abs_swing_foot = 2.0;     // m

  // True if every field is in range; otherwise writes "field = value violates rule" to *error.
  bool Validate(std::string* error) const;
  double Omega() const { return std::sqrt(g / z_c); }  // Eq. (1)
};

const char* ToString(BilinearForm form);
const char* ToString(QcqpSolverType solver);

}  // namespace gaitsynth::qcqp
