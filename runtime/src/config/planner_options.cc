// Validation of the planner options: one rule at a time, "<field> = <value> violates <rule>".
#include "gaitsynth/config/planner_options.h"

#include <cmath>
#include <sstream>

namespace gaitsynth::planner {

namespace {

std::string Num(double v) {
  std::ostringstream out;
  out.precision(17);
  out << v;
  return out.str();
}

// Keeps the first broken rule.
class Checker {
 public:
  bool ok() const { return message_.empty(); }
  const std::string& message() const { return message_; }
  void Fail(const std::string& message) {
    if (ok()) message_ = message;
  }
  void Require(bool ok, const std::string& field, double value, const std::string& rule) {
    if (!ok) Fail(field + " = " + Num(value) + " violates " + rule);
  }
  void Positive(const std::string& field, double v) { Require(std::isfinite(v) && v > 0.0, field, v, "> 0"); }
  void NonNegative(const std::string& field, double v) { Require(std::isfinite(v) && v >= 0.0, field, v, ">= 0"); }
  void Finite(const std::string& field, double v) { Require(std::isfinite(v), field, v, "finite"); }
  // lo <= v <= hi, the bounds named after their fields
  void Within(const std::string& field, double v, double lo, const std::string& lo_name, double hi,
              const std::string& hi_name) {
    Require(std::isfinite(v) && v >= lo, field, v, ">= " + lo_name + " (" + Num(lo) + ")");
    Require(std::isfinite(v) && v <= hi, field, v, "<= " + hi_name + " (" + Num(hi) + ")");
  }

 private:
  std::string message_;
};

void CheckStep(Checker* c, const std::string& prefix, const StepSpec& s, const qcqp::QcqpOptions& q) {
  // a reference step outside the feasibility bounds of Table V contradicts them
  c->Within(prefix + ".s_x", s.s_x, q.s_x_min, "qcqp.s_x_min", q.s_x_max, "qcqp.s_x_max");
  c->Within(prefix + ".s_y_abs", s.s_y_abs, q.s_y_abs_min, "qcqp.s_y_abs_min", q.s_y_abs_max, "qcqp.s_y_abs_max");
  c->Within(prefix + ".T", s.T, q.T_min, "qcqp.T_min", q.T_max, "qcqp.T_max");
}

}  // namespace

bool PlannerOptions::Validate(std::string* error) const {
  Checker c;
  // robot, Sec. V
  c.Positive("robot.mass_kg", robot.mass);
  c.Positive("robot.z_c", robot.z_c);
  c.Positive("robot.g", robot.g);
  // the QCQP: its own rules (Table V contradictions included), then the shared robot parameters
  std::string qcqp_error;
  if (c.ok() && !qcqp.Validate(&qcqp_error)) {
    const std::string kPrefix = "QcqpOptions.";
    if (qcqp_error.compare(0, kPrefix.size(), kPrefix) == 0) qcqp_error = qcqp_error.substr(kPrefix.size());
    c.Fail("qcqp." + qcqp_error);
  }
  c.Require(qcqp.g == robot.g, "qcqp.g", qcqp.g, "== robot.g (" + Num(robot.g) + ")");
  c.Require(qcqp.z_c == robot.z_c, "qcqp.z_c", qcqp.z_c, "== robot.z_c (" + Num(robot.z_c) + ")");
  // reference gait
  if (c.ok()) {
    CheckStep(&c, "gait", gait.nominal, qcqp);
    if (gait.steps.empty()) {
      c.Require(gait.num_steps >= 1 && gait.num_steps <= 1000000, "gait.num_steps", gait.num_steps,
                "in [1, 1000000]");
    }
    for (std::size_t i = 0; i < gait.steps.size() && c.ok(); ++i) {
      CheckStep(&c, "gait.steps[" + std::to_string(i) + "]", gait.steps[i], qcqp);
    }
  }
  // swing, Sec. V
  c.Positive("swing.l_h", swing.l_h);
  c.Require(std::isfinite(swing.single_support_fraction) && swing.single_support_fraction > 0.0 &&
                swing.single_support_fraction <= 1.0,
            "swing.single_support_fraction", swing.single_support_fraction, "in (0, 1]");
  c.Require(std::isfinite(swing.via_phase) && swing.via_phase > 0.0 && swing.via_phase < 1.0, "swing.via_phase",
            swing.via_phase, "in (0, 1)");
  c.Positive("swing.start_position_variance", swing.start_position_variance);
  c.Positive("swing.start_velocity_variance", swing.start_velocity_variance);
  c.Positive("swing.target_position_variance", swing.target_position_variance);
  c.Positive("swing.target_velocity_variance", swing.target_velocity_variance);
  c.NonNegative("swing.replan_position_tolerance", swing.replan_position_tolerance);
  c.NonNegative("swing.replan_duration_tolerance", swing.replan_duration_tolerance);
  c.Positive("swing.min_swing_remaining_s", swing.min_swing_remaining_s);
  // the shortest swing, f T_min, must leave room for the minimum remaining swing time
  if (c.ok()) {
    const double shortest_swing = swing.single_support_fraction * qcqp.T_min;
    c.Require(swing.min_swing_remaining_s < shortest_swing, "swing.min_swing_remaining_s",
              swing.min_swing_remaining_s,
              "< swing.single_support_fraction * qcqp.T_min (" + Num(shortest_swing) + ")");
  }
  // loop
  c.Positive("planner.qcqp_period_s", planner.qcqp_period_s);
  c.NonNegative("planner.switch_time_tolerance_s", planner.switch_time_tolerance_s);
  c.Positive("planner.max_tick_interval_s", planner.max_tick_interval_s);
  c.Positive("planner.max_com_offset", planner.max_com_offset);
  c.Positive("planner.max_com_speed", planner.max_com_speed);
  c.Positive("planner.max_cop_offset", planner.max_cop_offset);
  c.NonNegative("planner.push_anticipation_s", planner.push_anticipation_s);
  c.Positive("planner.push_detection_threshold", planner.push_detection_threshold);
  if (c.ok()) {
    // a force assumed to last beyond the slowest step is no longer a push: 1 s is 3.3 LIP time constants
    c.Require(planner.push_anticipation_s <= 1.0, "planner.push_anticipation_s", planner.push_anticipation_s,
              "<= 1 s");
    // the trigger is the capture-aware QCQP's violation
    c.Require(!planner.retime_on_capture_loss || qcqp.capture_constraint, "planner.retime_on_capture_loss", 1.0,
              "needs qcqp.capture_constraint = true");
    c.Require(planner.switch_time_tolerance_s < planner.qcqp_period_s, "planner.switch_time_tolerance_s",
              planner.switch_time_tolerance_s, "< planner.qcqp_period_s (" + Num(planner.qcqp_period_s) + ")");
  }
  if (!c.ok() && error != nullptr) *error = c.message();
  return c.ok();
}

}  // namespace gaitsynth::planner
