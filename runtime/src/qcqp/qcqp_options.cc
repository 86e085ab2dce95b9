#include "gaitsynth/qcqp/qcqp_options.h"

#include <cmath>
#include <sstream>

namespace gaitsynth::qcqp {

QcqpWeights QcqpWeights::Lip() { return QcqpWeights(); }

QcqpWeights QcqpWeights::WholeBody() {
  QcqpWeights w;
  w.sigma_s_x = 1e8;     // Table IV, left column
  w.sigma_s_y = 2e8;     // Table IV, left column
  w.sigma_t_ch = 3e8;    // Table IV, left column
  w.sigma_t_sh = 3e8;    // Table IV, left column
  w.sigma_p_x = 3.5e7;   // Table IV, left column
  w.sigma_p_y = 4e7;     // Table IV, left column
  w.sigma_c_x = 5e7;     // Table IV, left column
  w.sigma_c_y = 4e7;     // Table IV, left column
  w.sigma_cdot_x = 2e5;  // Table IV, left column
  w.sigma_cdot_y = 5e6;  // Table IV, left column
  w.sigma_b_x = 1e10;    // DCM coupling (ours): = 100 sigma_s_x
  w.sigma_b_y = 2e10;    // DCM coupling (ours): = 100 sigma_s_y
  return w;
}

bool QcqpWeights::FromPresetName(const std::string& name, QcqpWeights* weights) {
  if (name == "lip") {
    *weights = Lip();
    return true;
  }
  if (name == "whole_body") {
    *weights = WholeBody();
    return true;
  }
  return false;
}


namespace {

// Collects the first broken rule as "QcqpOptions.<field> = <value> violates <rule>".
class Checker {
 public:
  void Require(bool ok, const char* field, double value, const std::string& rule) {
    if (ok || !message_.empty()) return;
    std::ostringstream out;
    out.precision(17);
    out << "QcqpOptions." << field << " = " << value << " violates " << rule;
    message_ = out.str();
  }
  void Positive(const char* field, double value) {
    Require(std::isfinite(value) && value > 0.0, field, value, "finite and > 0");
  }
  void NonNegative(const char* field, double value) {
    Require(std::isfinite(value) && value >= 0.0, field, value, "finite and >= 0");
  }
  void Finite(const char* field, double value) { Require(std::isfinite(value), field, value, "finite"); }
  const std::string& message() const { return message_; }

 private:
  std::string message_;
};

std::string Num(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

}  // namespace

bool QcqpOptions::Validate(std::string* error) const {
  Checker c;
  const QcqpWeights& w = weights;
  // strict convexity of each per-dT QP needs sigma_s > 0 and sigma_p > 0
  c.Positive("weights.sigma_s_x", w.sigma_s_x);
  c.Positive("weights.sigma_s_y", w.sigma_s_y);
  c.Positive("weights.sigma_p_x", w.sigma_p_x);
  c.Positive("weights.sigma_p_y", w.sigma_p_y);
  c.NonNegative("weights.sigma_t_ch", w.sigma_t_ch);
  c.NonNegative("weights.sigma_t_sh", w.sigma_t_sh);
  c.NonNegative("weights.sigma_c_x", w.sigma_c_x);
  c.NonNegative("weights.sigma_c_y", w.sigma_c_y);
  c.NonNegative("weights.sigma_cdot_x", w.sigma_cdot_x);
  c.NonNegative("weights.sigma_cdot_y", w.sigma_cdot_y);
  c.NonNegative("weights.sigma_b_x", w.sigma_b_x);
  c.NonNegative("weights.sigma_b_y", w.sigma_b_y);
  c.Positive("g", g);
  c.Positive("z_c", z_c);
  c.Finite("s_x_min", s_x_min);
  c.Require(std::isfinite(s_x_max) && s_x_max > s_x_min, "s_x_max", s_x_max, "finite and > s_x_min (" + Num(s_x_min) + ")");
  c.NonNegative("s_y_abs_min", s_y_abs_min);
  c.Require(std::isfinite(s_y_abs_max) && s_y_abs_max > s_y_abs_min, "s_y_abs_max", s_y_abs_max,
            "finite and > s_y_abs_min (" + Num(s_y_abs_min) + ")");
  c.NonNegative("T_min", T_min);
  c.Require(std::isfinite(T_max) && T_max > T_min, "T_max", T_max, "finite and > T_min (" + Num(T_min) + ")");
  // the swing foot must be able to move both ways, so the reachable interval grows with dT
  c.Require(std::isfinite(sdot_x_min) && sdot_x_min < 0.0, "sdot_x_min", sdot_x_min, "finite and < 0");
  c.Require(std::isfinite(sdot_x_max) && sdot_x_max > 0.0, "sdot_x_max", sdot_x_max, "finite and > 0");
  c.Require(std::isfinite(sdot_y_min) && sdot_y_min < 0.0, "sdot_y_min", sdot_y_min, "finite and < 0");
  c.Require(std::isfinite(sdot_y_max) && sdot_y_max > 0.0, "sdot_y_max", sdot_y_max, "finite and > 0");
  c.Finite("p_x_min", p_x_min);
  c.Require(std::isfinite(p_x_max) && p_x_max > p_x_min, "p_x_max", p_x_max, "finite and > p_x_min (" + Num(p_x_min) + ")");
  c.Finite("p_y_min", p_y_min);
  c.Require(std::isfinite(p_y_max) && p_y_max > p_y_min, "p_y_max", p_y_max, "finite and > p_y_min (" + Num(p_y_min) + ")");
  c.Positive("exact_grid_step", exact_grid_step);
  c.Require(exact_max_grid_points >= 3 && exact_max_grid_points <= 4096, "exact_max_grid_points",
            exact_max_grid_points, "in [3, 4096]");
  c.Positive("exact_u_tolerance", exact_u_tolerance);
  c.Require(exact_max_refine_iterations >= 1, "exact_max_refine_iterations", exact_max_refine_iterations, ">= 1");
  c.Require(exact_start_ratio_log2 >= 1 && exact_start_ratio_log2 <= 4, "exact_start_ratio_log2",
            exact_start_ratio_log2, "in [1, 4]");
  c.Require(exact_max_evaluations >= exact_max_grid_points + 16 && exact_max_evaluations <= 100000,
            "exact_max_evaluations", exact_max_evaluations,
            "in [exact_max_grid_points + 16 (" + Num(exact_max_grid_points + 16) + "), 100000]");
  // bounded worst case per solve (issue 6): a config that passes must not let one solve run unboundedly
  c.Require(sqp_max_evaluations >= 1 && sqp_max_evaluations <= 100000, "sqp_max_evaluations", sqp_max_evaluations,
            "in [1, 100000]");
  c.Require(sqp_max_time > 0.0 && sqp_max_time <= 1.0, "sqp_max_time", sqp_max_time, "in (0, 1] s");
  c.Positive("sqp_xtol_rel", sqp_xtol_rel);
  c.Positive("sqp_ftol_rel", sqp_ftol_rel);
  c.Positive("sqp_equality_tolerance", sqp_equality_tolerance);
  c.Positive("sqp_feasibility_tolerance", sqp_feasibility_tolerance);
  c.Positive("max_abs_com_position", max_abs_com_position);
  c.Positive("max_abs_com_velocity", max_abs_com_velocity);
  c.Positive("max_abs_cop", max_abs_cop);
  c.Positive("max_abs_swing_foot", max_abs_swing_foot);
  c.NonNegative("capture_margin", capture_margin);
  // beyond 1e16 the penalty of r's rounding (1e-16 m) reaches the cost's units
  c.Require(std::isfinite(capture_penalty) && capture_penalty > 0.0 && capture_penalty <= 1e16, "capture_penalty",
            capture_penalty, "finite and in (0, 1e16]");
  if (capture_constraint) {
    // the capture-aware mode (issue 15) lives in the exact method's per-dT QPs; its region assumes mirror-image feet
    // and a shortest step that lets the DCM map contract (T_min > 0)
    c.Require(solver == QcqpSolverType::kExact, "capture_constraint", 1.0, "solver = exact (SLSQP has no capture mode)");
    c.Require(mirror_p_y_for_right_support, "capture_constraint", 1.0, "mirror_p_y_for_right_support = true");
    c.Require(T_min > 0.0, "T_min", T_min, "> 0 with capture_constraint");
  }
  if (!c.message().empty()) {
    if (error != nullptr) *error = c.message();
    return false;
  }
  return true;
}

const char* ToString(BilinearForm form) {
  return form == BilinearForm::kTrue ? "true" : "linearized";
}

const char* ToString(QcqpSolverType solver) { return solver == QcqpSolverType::kExact ? "exact" : "sqp"; }

}  // namespace gaitsynth::qcqp
