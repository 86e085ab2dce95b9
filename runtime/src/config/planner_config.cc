// Text-format loader of the robot and planner configuration: parse, convert, validate.
#include "gaitsynth/config/planner_config.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"
#include "gaitsynth/planner_config.pb.h"

namespace gaitsynth::config {

namespace {

using google::protobuf::Descriptor;
using google::protobuf::FieldDescriptor;
using google::protobuf::TextFormat;

// Keeps the first syntax error as "<origin>:<line>:<col>: message" (1-based).
class FirstErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  explicit FirstErrorCollector(const std::string& origin) : origin_(origin) {}
  void AddError(int line, google::protobuf::io::ColumnNumber column, const std::string& message) override {
    if (!message_.empty()) return;
    message_ = origin_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
  }
  const std::string& message() const { return message_; }

 private:
  std::string origin_;
  std::string message_;
};

// "<line>:<col>: " of the field named by a validation path ("qcqp.weights.sigma_s_x",
// "gait.steps[2].T"), or "" when the field is not in the text.
std::string LocationOf(const std::string& path, const TextFormat::ParseInfoTree& root) {
  const Descriptor* descriptor = proto::PlannerConfig::descriptor();
  const TextFormat::ParseInfoTree* tree = &root;
  std::size_t begin = 0;
  while (true) {
    const std::size_t dot = path.find('.', begin);
    std::string part = path.substr(begin, dot == std::string::npos ? std::string::npos : dot - begin);
    int index = -1;
    const std::size_t bracket = part.find('[');
    if (bracket != std::string::npos) {
      index = std::atoi(part.c_str() + bracket + 1);
      part = part.substr(0, bracket);
    }
    const FieldDescriptor* field = descriptor->FindFieldByName(part);
    // protobuf throws FatalException for a repeated field without an index (or a singular one with one)
    if (field == nullptr || field->is_repeated() != (index >= 0)) return "";
    if (dot == std::string::npos || field->type() != FieldDescriptor::TYPE_MESSAGE) {
      const auto location = tree->GetLocation(field, index);
      if (location.line < 0) return "";
      return std::to_string(location.line + 1) + ":" + std::to_string(location.column + 1) + ": ";
    }
    const TextFormat::ParseInfoTree* nested = tree->GetTreeForNested(field, index);
    if (nested == nullptr) return "";
    tree = nested;
    descriptor = field->message_type();
    begin = dot + 1;
  }
}

// The path in a validation message: everything before " = ".
std::string FieldPathOf(const std::string& message) { return message.substr(0, message.find(" = ")); }

// Sets *out when the optional field is present.
#define GAITSYNTH_TAKE(msg, field, out) \
  if ((msg).has_##field()) (out) = (msg).field()

void ConvertStep(const proto::Step& p, planner::StepSpec* s) {
  GAITSYNTH_TAKE(p, s_x, s->s_x);
  GAITSYNTH_TAKE(p, s_y_abs, s->s_y_abs);
  GAITSYNTH_TAKE(p, t, s->T);
}

void ConvertWeights(const proto::Weights& p, qcqp::QcqpWeights* w) {
  GAITSYNTH_TAKE(p, sigma_s_x, w->sigma_s_x);
  GAITSYNTH_TAKE(p, sigma_s_y, w->sigma_s_y);
  GAITSYNTH_TAKE(p, sigma_t_ch, w->sigma_t_ch);
  GAITSYNTH_TAKE(p, sigma_t_sh, w->sigma_t_sh);
  GAITSYNTH_TAKE(p, sigma_p_x, w->sigma_p_x);
  GAITSYNTH_TAKE(p, sigma_p_y, w->sigma_p_y);
  GAITSYNTH_TAKE(p, sigma_c_x, w->sigma_c_x);
  GAITSYNTH_TAKE(p, sigma_c_y, w->sigma_c_y);
  GAITSYNTH_TAKE(p, sigma_cdot_x, w->sigma_cdot_x);
  GAITSYNTH_TAKE(p, sigma_cdot_y, w->sigma_cdot_y);
  GAITSYNTH_TAKE(p, sigma_b_x, w->sigma_b_x);
  GAITSYNTH_TAKE(p, sigma_b_y, w->sigma_b_y);
}

// A string field that must be one of a fixed set of names; the message names field, value and rule.
class Choice {
 public:
  Choice(const std::string& field, const std::string& value) : field_(field), value_(value) {}
  bool Is(const char* name) {
    names_ += (names_.empty() ? "" : ", ") + std::string(name);
    return value_ == name;
  }
  [[noreturn]] void Fail(const std::string& prefix) const {
    throw Error(prefix + field_ + " = \"" + value_ + "\" violates one of {" + names_ + "}");
  }

 private:
  std::string field_, value_, names_;
};

planner::PlannerOptions Convert(const proto::PlannerConfig& p, const std::string& origin,
                                const TextFormat::ParseInfoTree& tree) {
  auto where = [&](const std::string& path) {
    const std::string at = LocationOf(path, tree);
    return origin + ":" + (at.empty() ? " " : at);
  };
  planner::PlannerOptions o;
  // robot (the QCQP shares g and Z_c)
  const proto::Robot& r = p.robot();
  GAITSYNTH_TAKE(r, name, o.robot_name);
  GAITSYNTH_TAKE(r, mass_kg, o.robot.mass);
  GAITSYNTH_TAKE(r, z_c, o.robot.z_c);
  GAITSYNTH_TAKE(r, g, o.robot.g);
  o.qcqp.g = o.robot.g;
  o.qcqp.z_c = o.robot.z_c;

  // reference gait
  const proto::Gait& g = p.gait();
  if (g.has_first_support_leg()) {
    Choice leg("gait.first_support_leg", g.first_support_leg());
    if (leg.Is("left")) {
      o.gait.first_support_leg = planner::SupportLeg::kLeft;
    } else if (leg.Is("right")) {
      o.gait.first_support_leg = planner::SupportLeg::kRight;
    } else {
      leg.Fail(where("gait.first_support_leg"));
    }
  }
  GAITSYNTH_TAKE(g, s_x, o.gait.nominal.s_x);
  GAITSYNTH_TAKE(g, s_y_abs, o.gait.nominal.s_y_abs);
  GAITSYNTH_TAKE(g, t, o.gait.nominal.T);
  GAITSYNTH_TAKE(g, num_steps, o.gait.num_steps);
  for (const proto::Step& step : g.steps()) {
    planner::StepSpec s = o.gait.nominal;
    ConvertStep(step, &s);
    o.gait.steps.push_back(s);
  }

  // swing
  const proto::Swing& s = p.swing();
  GAITSYNTH_TAKE(s, l_h, o.swing.l_h);
  GAITSYNTH_TAKE(s, single_support_fraction, o.swing.single_support_fraction);
  GAITSYNTH_TAKE(s, via_phase, o.swing.via_phase);
  GAITSYNTH_TAKE(s, start_position_variance, o.swing.start_position_variance);
  GAITSYNTH_TAKE(s, start_velocity_variance, o.swing.start_velocity_variance);
  GAITSYNTH_TAKE(s, target_position_variance, o.swing.target_position_variance);
  GAITSYNTH_TAKE(s, target_velocity_variance, o.swing.target_velocity_variance);
  GAITSYNTH_TAKE(s, replan_position_tolerance, o.swing.replan_position_tolerance);
  GAITSYNTH_TAKE(s, replan_duration_tolerance, o.swing.replan_duration_tolerance);
  GAITSYNTH_TAKE(s, min_swing_remaining_s, o.swing.min_swing_remaining_s);
  GAITSYNTH_TAKE(s, model_swings_left_foot, o.swing.model_swings_left_foot);

  // QCQP: preset first, then single-weight overrides, Table V bounds, solver
  const proto::Qcqp& q = p.qcqp();
  if (q.has_weights_preset() && !qcqp::QcqpWeights::FromPresetName(q.weights_preset(), &o.qcqp.weights)) {
    Choice preset("qcqp.weights_preset", q.weights_preset());
    preset.Is("lip");
    preset.Is("whole_body");
    preset.Fail(where("qcqp.weights_preset"));
  }
  ConvertWeights(q.weights(), &o.qcqp.weights);
  GAITSYNTH_TAKE(q, s_x_min, o.qcqp.s_x_min);
  GAITSYNTH_TAKE(q, s_x_max, o.qcqp.s_x_max);
  GAITSYNTH_TAKE(q, s_y_abs_min, o.qcqp.s_y_abs_min);
  GAITSYNTH_TAKE(q, s_y_abs_max, o.qcqp.s_y_abs_max);
  GAITSYNTH_TAKE(q, t_min, o.qcqp.T_min);
  GAITSYNTH_TAKE(q, t_max, o.qcqp.T_max);
  GAITSYNTH_TAKE(q, sdot_x_min, o.qcqp.sdot_x_min);
  GAITSYNTH_TAKE(q, sdot_x_max, o.qcqp.sdot_x_max);
  GAITSYNTH_TAKE(q, sdot_y_min, o.qcqp.sdot_y_min);
  GAITSYNTH_TAKE(q, sdot_y_max, o.qcqp.sdot_y_max);
  GAITSYNTH_TAKE(q, p_x_min, o.qcqp.p_x_min);
  GAITSYNTH_TAKE(q, p_x_max, o.qcqp.p_x_max);
  GAITSYNTH_TAKE(q, p_y_min, o.qcqp.p_y_min);
  GAITSYNTH_TAKE(q, p_y_max, o.qcqp.p_y_max);
  GAITSYNTH_TAKE(q, mirror_p_y_for_right_support, o.qcqp.mirror_p_y_for_right_support);
  if (q.has_solver()) {
    Choice solver("qcqp.solver", q.solver());
    if (solver.Is("exact")) {
      o.qcqp.solver = qcqp::QcqpSolverType::kExact;
    } else if (solver.Is("sqp")) {
      o.qcqp.solver = qcqp::QcqpSolverType::kSqp;
    } else {
      solver.Fail(where("qcqp.solver"));
    }
  }
  if (q.has_bilinear_form()) {
    Choice form("qcqp.bilinear_form", q.bilinear_form());
    if (form.Is("true")) {
      o.qcqp.bilinear_form = qcqp::BilinearForm::kTrue;
    } else if (form.Is("linearized")) {
      o.qcqp.bilinear_form = qcqp::BilinearForm::kLinearized;
    } else {
      form.Fail(where("qcqp.bilinear_form"));
    }
  }
  if (q.has_final_com_reference()) {
    Choice ref("qcqp.final_com_reference", q.final_com_reference());
    if (ref.Is("reference_step")) {
      o.qcqp.final_com_reference = qcqp::FinalComReference::kReferenceStep;
    } else if (ref.Is("chosen_step")) {
      o.qcqp.final_com_reference = qcqp::FinalComReference::kChosenStep;
    } else {
      ref.Fail(where("qcqp.final_com_reference"));
    }
  }
  GAITSYNTH_TAKE(q, warm_start, o.qcqp.warm_start);
  GAITSYNTH_TAKE(q, exact_grid_step, o.qcqp.exact_grid_step);
  GAITSYNTH_TAKE(q, exact_max_grid_points, o.qcqp.exact_max_grid_points);
  GAITSYNTH_TAKE(q, exact_u_tolerance, o.qcqp.exact_u_tolerance);
  GAITSYNTH_TAKE(q, exact_max_refine_iterations, o.qcqp.exact_max_refine_iterations);
  GAITSYNTH_TAKE(q, exact_start_ratio_log2, o.qcqp.exact_start_ratio_log2);
  GAITSYNTH_TAKE(q, sqp_max_evaluations, o.qcqp.sqp_max_evaluations);
  GAITSYNTH_TAKE(q, sqp_max_time, o.qcqp.sqp_max_time);
  GAITSYNTH_TAKE(q, sqp_xtol_rel, o.qcqp.sqp_xtol_rel);
  GAITSYNTH_TAKE(q, sqp_ftol_rel, o.qcqp.sqp_ftol_rel);
  GAITSYNTH_TAKE(q, sqp_equality_tolerance, o.qcqp.sqp_equality_tolerance);
  GAITSYNTH_TAKE(q, sqp_feasibility_tolerance, o.qcqp.sqp_feasibility_tolerance);
  GAITSYNTH_TAKE(q, max_abs_com_position, o.qcqp.max_abs_com_position);
  GAITSYNTH_TAKE(q, max_abs_com_velocity, o.qcqp.max_abs_com_velocity);
  GAITSYNTH_TAKE(q, max_abs_cop, o.qcqp.max_abs_cop);
  GAITSYNTH_TAKE(q, max_abs_swing_foot, o.qcqp.max_abs_swing_foot);
  GAITSYNTH_TAKE(q, capture_constraint, o.qcqp.capture_constraint);
  GAITSYNTH_TAKE(q, capture_margin, o.qcqp.capture_margin);
  GAITSYNTH_TAKE(q, capture_penalty, o.qcqp.capture_penalty);

  // loop
  const proto::Loop& l = p.planner();
  GAITSYNTH_TAKE(l, qcqp_period_s, o.planner.qcqp_period_s);
  GAITSYNTH_TAKE(l, switch_time_tolerance_s, o.planner.switch_time_tolerance_s);
  GAITSYNTH_TAKE(l, max_tick_interval_s, o.planner.max_tick_interval_s);
  GAITSYNTH_TAKE(l, max_com_offset, o.planner.max_com_offset);
  GAITSYNTH_TAKE(l, max_com_speed, o.planner.max_com_speed);
  GAITSYNTH_TAKE(l, max_cop_offset, o.planner.max_cop_offset);
  GAITSYNTH_TAKE(l, push_anticipation_s, o.planner.push_anticipation_s);
  GAITSYNTH_TAKE(l, push_detection_threshold, o.planner.push_detection_threshold);
  GAITSYNTH_TAKE(l, retime_on_capture_loss, o.planner.retime_on_capture_loss);

  std::string error;
  if (!o.Validate(&error)) throw Error(where(FieldPathOf(error)) + error);
  return o;
}

#undef GAITSYNTH_TAKE

}  // namespace

planner::PlannerOptions ParsePlannerConfig(const std::string& text, const std::string& origin) {
  proto::PlannerConfig config;
  FirstErrorCollector errors(origin);
  TextFormat::ParseInfoTree tree;
  TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&tree);
  if (!parser.ParseFromString(text, &config)) {
    throw Error(errors.message().empty() ? origin + ": not a valid PlannerConfig text" : errors.message());
  }
  return Convert(config, origin, tree);
}

planner::PlannerOptions LoadPlannerConfig(const std::string& path) {
  return ParsePlannerConfig(ReadFileToString(path), path);
}

}  // namespace gaitsynth::config
