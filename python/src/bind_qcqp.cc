// QCQP of Sec. III.B (qcqp_solver.h) and the planner configuration it is read from (config/).
#include "bindings.h"
#include "gaitsynth/config/planner_config.h"
#include "gaitsynth/config/planner_options.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/qcqp/qcqp_options.h"
#include "gaitsynth/qcqp/qcqp_solver.h"
#include "gaitsynth/qcqp/qcqp_types.h"

namespace gaitsynth::python {

namespace {

using qcqp::QcqpOptions;
using qcqp::QcqpSolution;
using qcqp::QcqpState;
using qcqp::QcqpSummary;
using qcqp::QcqpWeights;

py::list ActiveConstraintNames(std::uint32_t bits) {
  py::list names;
  for (int b = 0; b < qcqp::kNumQcqpConstraints; ++b) {
    if (bits & (1u << b)) names.append(qcqp::QcqpConstraintName(1u << b));
  }
  return names;
}

template <class T>
void Validated(const T& options, const char* what) {
  std::string error;
  if (!options.Validate(&error)) throw Error(std::string(what) + ": " + error);
}

}  // namespace

void BindQcqp(py::module_& m) {
  py::enum_<qcqp::SupportLeg>(m, "SupportLeg")
      .value("LEFT", qcqp::SupportLeg::kLeft)
      .value("RIGHT", qcqp::SupportLeg::kRight);
  py::enum_<qcqp::BilinearForm>(m, "BilinearForm")
      .value("TRUE", qcqp::BilinearForm::kTrue)
      .value("LINEARIZED", qcqp::BilinearForm::kLinearized);
  py::enum_<qcqp::FinalComReference>(m, "FinalComReference")
      .value("REFERENCE_STEP", qcqp::FinalComReference::kReferenceStep)
      .value("CHOSEN_STEP", qcqp::FinalComReference::kChosenStep);
  py::enum_<qcqp::QcqpSolverType>(m, "QcqpSolverType")
      .value("EXACT", qcqp::QcqpSolverType::kExact)
      .value("SQP", qcqp::QcqpSolverType::kSqp);

  // weights of the cost (7), Table IV
  py::class_<QcqpWeights> weights(m, "QcqpWeights", "Weights of the cost (7): Table IV plus the DCM coupling.");
#define GS_RW(field) def_readwrite(#field, &QcqpWeights::field)
  weights.GS_RW(sigma_s_x).GS_RW(sigma_s_y).GS_RW(sigma_t_ch).GS_RW(sigma_t_sh).GS_RW(sigma_p_x).GS_RW(sigma_p_y)
      .GS_RW(sigma_c_x).GS_RW(sigma_c_y).GS_RW(sigma_cdot_x).GS_RW(sigma_cdot_y).GS_RW(sigma_b_x).GS_RW(sigma_b_y)
      .def_static("lip", &QcqpWeights::Lip, "Table IV right column (LIP simulations).")
      .def_static("whole_body", &QcqpWeights::WholeBody, "Table IV left column.")
      .def_static(
          "preset",
          [](const std::string& name) {
            QcqpWeights w;
            if (!QcqpWeights::FromPresetName(name, &w)) {
              throw Error("preset = '" + name + "' violates one of lip, whole_body");
            }
            return w;
          },
          py::arg("name"));
#undef GS_RW
  DefKeywordInit(weights);

  // options: Table V bounds, robot, solver
  py::class_<QcqpOptions> options(m, "QcqpOptions", "Everything the QCQP needs; defaults: Table IV (lip), Table V.");
#define GS_RW(field) def_readwrite(#field, &QcqpOptions::field)
  options.GS_RW(weights).GS_RW(g).GS_RW(z_c).GS_RW(s_x_min).GS_RW(s_x_max).GS_RW(s_y_abs_min).GS_RW(s_y_abs_max)
      .GS_RW(T_min).GS_RW(T_max).GS_RW(sdot_x_min).GS_RW(sdot_x_max).GS_RW(sdot_y_min).GS_RW(sdot_y_max)
      .GS_RW(p_x_min).GS_RW(p_x_max).GS_RW(p_y_min).GS_RW(p_y_max).GS_RW(mirror_p_y_for_right_support)
      .GS_RW(bilinear_form).GS_RW(final_com_reference).GS_RW(solver).GS_RW(dcm_preview).GS_RW(warm_start)
      .GS_RW(exact_grid_step).GS_RW(exact_max_grid_points).GS_RW(exact_u_tolerance)
      .GS_RW(exact_max_refine_iterations).GS_RW(exact_start_ratio_log2).GS_RW(sqp_max_evaluations).GS_RW(sqp_max_time).GS_RW(sqp_xtol_rel)
      .GS_RW(sqp_ftol_rel).GS_RW(sqp_equality_tolerance).GS_RW(sqp_feasibility_tolerance)
      .GS_RW(max_abs_com_position).GS_RW(max_abs_com_velocity).GS_RW(max_abs_cop).GS_RW(max_abs_swing_foot)
      .GS_RW(capture_constraint).GS_RW(capture_margin).GS_RW(capture_penalty)
      .def("validate", [](const QcqpOptions& o) { Validated(o, "QcqpOptions"); },
           "Raises gaitsynth.Error 'field = value violates rule' for a field out of range.")
      .def_property_readonly("omega", &QcqpOptions::Omega);
#undef GS_RW
  DefKeywordInit(options);

  // the measured state of one solve, support-foot frame
  py::class_<QcqpState> state(m, "QcqpState",
                              "Measured input of one solve, support-foot frame: support leg, elapsed time t_e, CoM\n"
                              "c, cdot, CoP p, swing foot, reference step s_x_ref, s_y_ref (signed), T_ref.");
#define GS_RW(field) def_readwrite(#field, &QcqpState::field)
  state.GS_RW(support_leg).GS_RW(t_e).GS_RW(c_x).GS_RW(c_y).GS_RW(cdot_x).GS_RW(cdot_y).GS_RW(p_x).GS_RW(p_y)
      .GS_RW(swing_x).GS_RW(swing_y).GS_RW(s_x_ref).GS_RW(s_y_ref).GS_RW(T_ref).GS_RW(s_x_nom).GS_RW(s_y_nom)
      .GS_RW(step_box).GS_RW(s_x_lo).GS_RW(s_x_hi).GS_RW(s_y_lo).GS_RW(s_y_hi);
#undef GS_RW
  DefKeywordInit(state);

  py::class_<QcqpSolution>(m, "QcqpSolution", "X = [s_x, s_y, t_ch, t_sh, p_x, p_y], T = t_e + dT.")
#define GS_RO(field) def_readonly(#field, &QcqpSolution::field)
      .GS_RO(s_x).GS_RO(s_y).GS_RO(t_ch).GS_RO(t_sh).GS_RO(p_x).GS_RO(p_y).GS_RO(T).GS_RO(delta_T)
#undef GS_RO
      .def_property_readonly("X", [](const QcqpSolution& x) {
        return ToArray({x.s_x, x.s_y, x.t_ch, x.t_sh, x.p_x, x.p_y});
      });

  py::class_<QcqpSummary>(m, "QcqpSummary", "Outcome of a solve: termination, fallback, cost, active constraints.")
      .def_property_readonly("termination", [](const QcqpSummary& s) { return qcqp::ToString(s.termination); })
      .def_property_readonly("fallback", [](const QcqpSummary& s) { return qcqp::ToString(s.fallback); })
#define GS_RO(field) def_readonly(#field, &QcqpSummary::field)
      .GS_RO(usable).GS_RO(iterations).GS_RO(cost).GS_RO(max_constraint_violation).GS_RO(elapsed_time_clamped)
      .GS_RO(swing_velocity_relaxed).GS_RO(capture_violation)
#undef GS_RO
      .def_property_readonly("active_constraint_bits", [](const QcqpSummary& s) { return s.active_constraints; })
      .def_property_readonly("active_constraints",
                             [](const QcqpSummary& s) { return ActiveConstraintNames(s.active_constraints); });

  py::class_<qcqp::QcqpSolver>(m, "QcqpSolver", "The QCQP solver (exact or SLSQP); keeps the warm start of a step.")
      .def(py::init<const QcqpOptions&>(), py::arg("options") = QcqpOptions{})
      .def(
          "solve",
          [](qcqp::QcqpSolver& solver, const QcqpState& state) {
            QcqpSolution x;
            QcqpSummary summary;
            solver.Solve(state, &x, &summary);
            return py::make_tuple(x, summary);
          },
          py::arg("state"), "One solve: (QcqpSolution, QcqpSummary). Never raises; a failure is a fallback output.")
      .def("reset_warm_start", &qcqp::QcqpSolver::ResetWarmStart)
      .def_property_readonly("options", &qcqp::QcqpSolver::options);
  m.def(
      "solve_qcqp",
      [](const QcqpState& state, const QcqpOptions& options) {
        qcqp::QcqpSolver solver(options);
        QcqpSolution x;
        QcqpSummary summary;
        solver.Solve(state, &x, &summary);
        return py::make_tuple(x, summary);
      },
      py::arg("state"), py::arg("options") = QcqpOptions{}, "One cold solve: (QcqpSolution, QcqpSummary).");

  // planner configuration (config/planner_options.h)
  py::class_<lip::LipParameters> robot(m, "LipParameters", "Robot: g, Z_c (Sec. V: 0.89 m), mass (69 kg).");
  robot.def_readwrite("g", &lip::LipParameters::g)
      .def_readwrite("z_c", &lip::LipParameters::z_c)
      .def_readwrite("mass", &lip::LipParameters::mass);
  DefKeywordInit(robot);
  py::class_<planner::StepSpec> step(m, "StepSpec", "One planned step: s_x, |s_y| (s_y_abs), T.");
  step.def_readwrite("s_x", &planner::StepSpec::s_x)
      .def_readwrite("s_y_abs", &planner::StepSpec::s_y_abs)
      .def_readwrite("T", &planner::StepSpec::T);
  DefKeywordInit(step);
  py::class_<planner::GaitOptions> gait(m, "GaitOptions", "The reference gait of eq. (9).");
  gait.def_readwrite("first_support_leg", &planner::GaitOptions::first_support_leg)
      .def_readwrite("nominal", &planner::GaitOptions::nominal)
      .def_readwrite("num_steps", &planner::GaitOptions::num_steps)
      .def_readwrite("steps", &planner::GaitOptions::steps);
  DefKeywordInit(gait);
  py::class_<planner::SwingOptions> swing(m, "PlannerSwingOptions", "Swing-leg generation with the KMP (Sec. V).");
#define GS_RW(field) def_readwrite(#field, &planner::SwingOptions::field)
  swing.GS_RW(l_h).GS_RW(single_support_fraction).GS_RW(via_phase).GS_RW(start_position_variance)
      .GS_RW(start_velocity_variance).GS_RW(target_position_variance).GS_RW(target_velocity_variance)
      .GS_RW(replan_position_tolerance).GS_RW(replan_duration_tolerance).GS_RW(min_swing_remaining_s)
      .GS_RW(model_swings_left_foot);
#undef GS_RW
  DefKeywordInit(swing);
  py::class_<planner::LoopOptions> loop(m, "LoopOptions", "The per-tick loop (QCQP period 0.05 s, Sec. V).");
#define GS_RW(field) def_readwrite(#field, &planner::LoopOptions::field)
  loop.GS_RW(qcqp_period_s).GS_RW(switch_time_tolerance_s).GS_RW(max_tick_interval_s).GS_RW(max_com_offset)
      .GS_RW(max_com_speed).GS_RW(max_cop_offset)
      .GS_RW(push_anticipation_s).GS_RW(push_detection_threshold).GS_RW(retime_on_capture_loss);
#undef GS_RW
  DefKeywordInit(loop);
  py::class_<planner::PlannerOptions> planner_options(m, "PlannerOptions",
                                                      "Robot and planner configuration (config/planner_options.h).");
  planner_options.def_readwrite("robot_name", &planner::PlannerOptions::robot_name)
      .def_readwrite("robot", &planner::PlannerOptions::robot)
      .def_readwrite("gait", &planner::PlannerOptions::gait)
      .def_readwrite("swing", &planner::PlannerOptions::swing)
      .def_readwrite("planner", &planner::PlannerOptions::planner)
      .def_readwrite("qcqp", &planner::PlannerOptions::qcqp)
      .def("validate", [](const planner::PlannerOptions& o) { Validated(o, "PlannerOptions"); });
  DefKeywordInit(planner_options);

  m.def("load_planner_config", &config::LoadPlannerConfig, py::arg("path"),
        "Reads a planner configuration (protobuf text, e.g. default_config_path()); raises gaitsynth.Error.");
  m.def("parse_planner_config", &config::ParsePlannerConfig, py::arg("text"), py::arg("origin") = "<string>");
}

}  // namespace gaitsynth::python
