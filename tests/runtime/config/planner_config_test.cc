#include "gaitsynth/config/planner_config.h"

#include <gtest/gtest.h>

#include <string>

#include "gaitsynth/core/error.h"

namespace gaitsynth::config {
namespace {

using planner::PlannerOptions;

// The message of the Error thrown by parsing `text`, "" if none.
std::string ParseError(const std::string& text) {
  try {
    ParsePlannerConfig(text, "test.pbtxt");
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void ExpectWeightsEqual(const qcqp::QcqpWeights& a, const qcqp::QcqpWeights& b) {
  EXPECT_EQ(a.sigma_s_x, b.sigma_s_x);
  EXPECT_EQ(a.sigma_s_y, b.sigma_s_y);
  EXPECT_EQ(a.sigma_t_ch, b.sigma_t_ch);
  EXPECT_EQ(a.sigma_t_sh, b.sigma_t_sh);
  EXPECT_EQ(a.sigma_p_x, b.sigma_p_x);
  EXPECT_EQ(a.sigma_p_y, b.sigma_p_y);
  EXPECT_EQ(a.sigma_c_x, b.sigma_c_x);
  EXPECT_EQ(a.sigma_c_y, b.sigma_c_y);
  EXPECT_EQ(a.sigma_cdot_x, b.sigma_cdot_x);
  EXPECT_EQ(a.sigma_cdot_y, b.sigma_cdot_y);
  EXPECT_EQ(a.sigma_b_x, b.sigma_b_x);
  EXPECT_EQ(a.sigma_b_y, b.sigma_b_y);
}

// Field-by-field equality of two option sets (exact: the file spells the same decimals).
void ExpectOptionsEqual(const PlannerOptions& a, const PlannerOptions& b) {
  EXPECT_EQ(a.robot_name, b.robot_name);
  EXPECT_EQ(a.robot.mass, b.robot.mass);
  EXPECT_EQ(a.robot.z_c, b.robot.z_c);
  EXPECT_EQ(a.robot.g, b.robot.g);
  EXPECT_EQ(a.gait.first_support_leg, b.gait.first_support_leg);
  EXPECT_EQ(a.gait.nominal.s_x, b.gait.nominal.s_x);
  EXPECT_EQ(a.gait.nominal.s_y_abs, b.gait.nominal.s_y_abs);
  EXPECT_EQ(a.gait.nominal.T, b.gait.nominal.T);
  EXPECT_EQ(a.gait.num_steps, b.gait.num_steps);
  ASSERT_EQ(a.gait.steps.size(), b.gait.steps.size());
  for (std::size_t i = 0; i < a.gait.steps.size(); ++i) {
    EXPECT_EQ(a.gait.steps[i].s_x, b.gait.steps[i].s_x) << i;
    EXPECT_EQ(a.gait.steps[i].s_y_abs, b.gait.steps[i].s_y_abs) << i;
    EXPECT_EQ(a.gait.steps[i].T, b.gait.steps[i].T) << i;
  }
  EXPECT_EQ(a.swing.l_h, b.swing.l_h);
  EXPECT_EQ(a.swing.single_support_fraction, b.swing.single_support_fraction);
  EXPECT_EQ(a.swing.via_phase, b.swing.via_phase);
  EXPECT_EQ(a.swing.start_position_variance, b.swing.start_position_variance);
  EXPECT_EQ(a.swing.start_velocity_variance, b.swing.start_velocity_variance);
  EXPECT_EQ(a.swing.target_position_variance, b.swing.target_position_variance);
  EXPECT_EQ(a.swing.target_velocity_variance, b.swing.target_velocity_variance);
  EXPECT_EQ(a.swing.replan_position_tolerance, b.swing.replan_position_tolerance);
  EXPECT_EQ(a.swing.replan_duration_tolerance, b.swing.replan_duration_tolerance);
  EXPECT_EQ(a.swing.min_swing_remaining_s, b.swing.min_swing_remaining_s);
  EXPECT_EQ(a.swing.model_swings_left_foot, b.swing.model_swings_left_foot);
  EXPECT_EQ(a.planner.qcqp_period_s, b.planner.qcqp_period_s);
  EXPECT_EQ(a.planner.switch_time_tolerance_s, b.planner.switch_time_tolerance_s);
  EXPECT_EQ(a.planner.max_tick_interval_s, b.planner.max_tick_interval_s);
  EXPECT_EQ(a.planner.max_com_offset, b.planner.max_com_offset);
  EXPECT_EQ(a.planner.max_com_speed, b.planner.max_com_speed);
  EXPECT_EQ(a.planner.max_cop_offset, b.planner.max_cop_offset);
  EXPECT_EQ(a.planner.push_anticipation_s, b.planner.push_anticipation_s);
  EXPECT_EQ(a.planner.push_detection_threshold, b.planner.push_detection_threshold);
  const qcqp::QcqpOptions& p = a.qcqp;
  const qcqp::QcqpOptions& q = b.qcqp;
  ExpectWeightsEqual(p.weights, q.weights);
  EXPECT_EQ(p.g, q.g);
  EXPECT_EQ(p.z_c, q.z_c);
  EXPECT_EQ(p.s_x_min, q.s_x_min);
  EXPECT_EQ(p.s_x_max, q.s_x_max);
  EXPECT_EQ(p.s_y_abs_min, q.s_y_abs_min);
  EXPECT_EQ(p.s_y_abs_max, q.s_y_abs_max);
  EXPECT_EQ(p.T_min, q.T_min);
  EXPECT_EQ(p.T_max, q.T_max);
  EXPECT_EQ(p.sdot_x_min, q.sdot_x_min);
  EXPECT_EQ(p.sdot_x_max, q.sdot_x_max);
  EXPECT_EQ(p.sdot_y_min, q.sdot_y_min);
  EXPECT_EQ(p.sdot_y_max, q.sdot_y_max);
  EXPECT_EQ(p.p_x_min, q.p_x_min);
  EXPECT_EQ(p.p_x_max, q.p_x_max);
  EXPECT_EQ(p.p_y_min, q.p_y_min);
  EXPECT_EQ(p.p_y_max, q.p_y_max);
  EXPECT_EQ(p.mirror_p_y_for_right_support, q.mirror_p_y_for_right_support);
  EXPECT_EQ(p.bilinear_form, q.bilinear_form);
  EXPECT_EQ(p.final_com_reference, q.final_com_reference);
  EXPECT_EQ(p.solver, q.solver);
  EXPECT_EQ(p.warm_start, q.warm_start);
  EXPECT_EQ(p.exact_grid_step, q.exact_grid_step);
  EXPECT_EQ(p.exact_max_grid_points, q.exact_max_grid_points);
  EXPECT_EQ(p.exact_u_tolerance, q.exact_u_tolerance);
  EXPECT_EQ(p.exact_max_refine_iterations, q.exact_max_refine_iterations);
  EXPECT_EQ(p.exact_start_ratio_log2, q.exact_start_ratio_log2);
  EXPECT_EQ(p.sqp_max_evaluations, q.sqp_max_evaluations);
  EXPECT_EQ(p.sqp_max_time, q.sqp_max_time);
  EXPECT_EQ(p.sqp_xtol_rel, q.sqp_xtol_rel);
  EXPECT_EQ(p.sqp_ftol_rel, q.sqp_ftol_rel);
  EXPECT_EQ(p.sqp_equality_tolerance, q.sqp_equality_tolerance);
  EXPECT_EQ(p.sqp_feasibility_tolerance, q.sqp_feasibility_tolerance);
  EXPECT_EQ(p.max_abs_com_position, q.max_abs_com_position);
  EXPECT_EQ(p.max_abs_com_velocity, q.max_abs_com_velocity);
  EXPECT_EQ(p.max_abs_cop, q.max_abs_cop);
  EXPECT_EQ(p.max_abs_swing_foot, q.max_abs_swing_foot);
}

TEST(PlannerConfig, ShippedComanPlusConfigEqualsStructDefaults) {
  const PlannerOptions loaded = LoadPlannerConfig(std::string(GAITSYNTH_SOURCE_DIR) + "/" + kDefaultPlannerConfigPath);
  const PlannerOptions defaults;
  ExpectOptionsEqual(loaded, defaults);
  std::string error;
  EXPECT_TRUE(defaults.Validate(&error)) << error;
}

TEST(PlannerConfig, DefaultsMatchThePaper) {
  const PlannerOptions o;
  EXPECT_EQ(o.robot.mass, 69.0);          // Sec. V
  EXPECT_EQ(o.robot.z_c, 0.89);           // Sec. V
  EXPECT_EQ(o.planner.qcqp_period_s, 0.05);  // Sec. V: dt
  EXPECT_EQ(o.gait.nominal.s_x, 0.1);
  EXPECT_EQ(o.gait.nominal.s_y_abs, 0.206);
  EXPECT_EQ(o.gait.nominal.T, 0.7);
  EXPECT_EQ(o.swing.l_h, 0.07);
  EXPECT_EQ(o.swing.single_support_fraction, 0.8);
  EXPECT_EQ(o.gait.first_support_leg, planner::SupportLeg::kRight);  // Sec. V.A push timing
  ExpectWeightsEqual(o.qcqp.weights, qcqp::QcqpWeights::Lip());
}

TEST(PlannerConfig, EmptyTextGivesDefaults) {
  ExpectOptionsEqual(ParsePlannerConfig("", "empty.pbtxt"), PlannerOptions());
}

TEST(PlannerConfig, PresetAndSingleWeightOverride) {
  const PlannerOptions o = ParsePlannerConfig(
      "qcqp { weights_preset: \"whole_body\" weights { sigma_s_x: 2.5e8 } solver: \"sqp\" bilinear_form: "
      "\"linearized\" }\n",
      "t");
  qcqp::QcqpWeights expected = qcqp::QcqpWeights::WholeBody();
  expected.sigma_s_x = 2.5e8;
  ExpectWeightsEqual(o.qcqp.weights, expected);
  EXPECT_EQ(o.qcqp.solver, qcqp::QcqpSolverType::kSqp);
  EXPECT_EQ(o.qcqp.bilinear_form, qcqp::BilinearForm::kLinearized);
}

TEST(PlannerConfig, ExplicitStepsTakeNominalForMissingFields) {
  const PlannerOptions o = ParsePlannerConfig(
      "gait { first_support_leg: \"left\" T: 0.8 steps { s_x: 0 } steps { s_x: -0.05 s_y_abs: 0.15 T: 0.6 } }", "t");
  EXPECT_EQ(o.gait.first_support_leg, planner::SupportLeg::kLeft);
  ASSERT_EQ(o.gait.steps.size(), 2u);
  EXPECT_EQ(o.gait.steps[0].s_x, 0.0);
  EXPECT_EQ(o.gait.steps[0].s_y_abs, 0.206);
  EXPECT_EQ(o.gait.steps[0].T, 0.8);
  EXPECT_EQ(o.gait.steps[1].s_x, -0.05);
  EXPECT_EQ(o.gait.steps[1].s_y_abs, 0.15);
  EXPECT_EQ(o.gait.steps[1].T, 0.6);
}

TEST(PlannerConfig, RobotParametersAreSharedWithTheQcqp) {
  const PlannerOptions o = ParsePlannerConfig("robot { z_c: 0.95 g: 9.8 }", "t");
  EXPECT_EQ(o.qcqp.z_c, 0.95);
  EXPECT_EQ(o.qcqp.g, 9.8);
}

TEST(PlannerConfig, SyntaxErrorNamesFileLineAndColumn) {
  const std::string e = ParseError("robot {\n  mass_kg: 69\n  z_c 0.89\n}\n");
  EXPECT_EQ(e.rfind("test.pbtxt:3:7: ", 0), 0u) << e;
}

TEST(PlannerConfig, UnknownFieldNamesLine) {
  const std::string e = ParseError("planner {\n  qcqp_period: 0.05\n}\n");
  EXPECT_EQ(e.rfind("test.pbtxt:2:", 0), 0u) << e;
  EXPECT_NE(e.find("qcqp_period"), std::string::npos) << e;
}

TEST(PlannerConfig, NegativePeriodNamesFieldValueAndRule) {
  const std::string e = ParseError("planner {\n  qcqp_period_s: -1\n}\n");
  EXPECT_EQ(e, "test.pbtxt:2:3: planner.qcqp_period_s = -1 violates > 0");
}

TEST(PlannerConfig, ContradictoryStepLengthBounds) {
  const std::string e = ParseError("qcqp {\n  s_x_min: 0.3\n  s_x_max: 0.2\n}\n");
  EXPECT_EQ(e, "test.pbtxt:3:3: qcqp.s_x_max = 0.20000000000000001 violates finite and > s_x_min (0.29999999999999999)");
}

TEST(PlannerConfig, ContradictoryDurationBounds) {
  const std::string e = ParseError("qcqp { T_min: 1.0 T_max: 0.9 }");
  EXPECT_NE(e.find("qcqp.T_max = 0.90000000000000002 violates finite and > T_min (1)"), std::string::npos) << e;
  EXPECT_EQ(e.rfind("test.pbtxt:1:", 0), 0u) << e;
}

TEST(PlannerConfig, ContradictoryCopBounds) {
  const std::string e = ParseError("qcqp { p_y_min: 0.05 p_y_max: -0.04 }");
  EXPECT_NE(e.find("qcqp.p_y_max = -0.040000000000000001 violates finite and > p_y_min (0.050000000000000003)"),
            std::string::npos)
      << e;
}

TEST(PlannerConfig, ReferenceStepOutsideBoundsIsContradictory) {
  const std::string e = ParseError("gait {\n  steps { s_x: 0.1 }\n  steps { s_x: 0.1 T: 1.5 }\n}\n");
  EXPECT_EQ(e, "test.pbtxt:3:20: gait.steps[1].T = 1.5 violates <= qcqp.T_max (1.2)");
  const std::string w = ParseError("gait { s_y_abs: 0.3 }");
  EXPECT_EQ(w, "test.pbtxt:1:8: gait.s_y_abs = 0.29999999999999999 violates <= qcqp.s_y_abs_max (0.26000000000000001)");
}

TEST(PlannerConfig, UnknownPresetNamesTheChoices) {
  const std::string e = ParseError("qcqp {\n  weights_preset: \"robot\"\n}\n");
  EXPECT_EQ(e, "test.pbtxt:2:3: qcqp.weights_preset = \"robot\" violates one of {lip, whole_body}");
}

TEST(PlannerConfig, UnknownSolverAndLegNameTheChoices) {
  EXPECT_EQ(ParseError("qcqp { solver: \"ipopt\" }"),
            "test.pbtxt:1:8: qcqp.solver = \"ipopt\" violates one of {exact, sqp}");
  EXPECT_EQ(ParseError("gait { first_support_leg: \"middle\" }"),
            "test.pbtxt:1:8: gait.first_support_leg = \"middle\" violates one of {left, right}");
  EXPECT_EQ(ParseError("qcqp { bilinear_form: \"false\" }"),
            "test.pbtxt:1:8: qcqp.bilinear_form = \"false\" violates one of {true, linearized}");
}

TEST(PlannerConfig, WeightOverrideViolationNamesNestedField) {
  const std::string e = ParseError("qcqp {\n  weights {\n    sigma_p_x: -5\n  }\n}\n");
  EXPECT_EQ(e, "test.pbtxt:3:5: qcqp.weights.sigma_p_x = -5 violates finite and > 0");
}

TEST(PlannerConfig, SwingFractionAndMassRules) {
  EXPECT_EQ(ParseError("swing { single_support_fraction: 1.2 }"),
            "test.pbtxt:1:9: swing.single_support_fraction = 1.2 violates in (0, 1]");
  EXPECT_EQ(ParseError("robot { mass_kg: 0 }"), "test.pbtxt:1:9: robot.mass_kg = 0 violates > 0");
  EXPECT_EQ(ParseError("gait { num_steps: 0 }"), "test.pbtxt:1:8: gait.num_steps = 0 violates in [1, 1000000]");
}

TEST(PlannerConfig, MissingFileNamesPath) {
  try {
    LoadPlannerConfig("/nonexistent/planner.pbtxt");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/planner.pbtxt"), std::string::npos) << e.what();
  }
}

TEST(PlannerOptionsValidate, QcqpRobotMismatchIsRejected) {
  PlannerOptions o;
  o.qcqp.z_c = 1.0;
  std::string error;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_EQ(error, "qcqp.z_c = 1 violates == robot.z_c (0.89000000000000001)");
}

}  // namespace
}  // namespace gaitsynth::config
