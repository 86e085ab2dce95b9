// The gait planner of a 500 Hz controller (planner.h): construct from options + model, tick.
#include <string>
#include <vector>

#include "bindings.h"
#include "gaitsynth/planner/footstep_plan.h"
#include "gaitsynth/planner/planner.h"

namespace gaitsynth::python {

void BindPlanner(py::module_& m) {
  using planner::Planner;
  using planner::PlannerOutput;

  py::class_<planner::StepParameters>(m, "StepParameters", "The current step's X of eq. (7), support-foot frame.")
#define GS_RO(field) def_readonly(#field, &planner::StepParameters::field)
      .GS_RO(s_x).GS_RO(s_y).GS_RO(T).GS_RO(p_x).GS_RO(p_y).GS_RO(t_ch).GS_RO(t_sh);
#undef GS_RO

  py::class_<planner::ReferenceState>(m, "ReferenceState", "The reference LIP state at a time of the plan.")
#define GS_RO(field) def_readonly(#field, &planner::ReferenceState::field)
      .GS_RO(step).GS_RO(support_leg).GS_RO(t_e).GS_RO(step_start).GS_RO(spec).GS_RO(s_y).GS_RO(previous_footstep)
      .GS_RO(support_foot).GS_RO(next_footstep).GS_RO(com_position).GS_RO(com_velocity).GS_RO(cop);
#undef GS_RO

  py::class_<PlannerOutput>(m, "PlannerOutput",
                            "References of one tick, world frame (x forward, y left) unless the field says so.")
      .def_property_readonly("status", [](const PlannerOutput& o) { return planner::ToString(o.status); })
      .def_property_readonly("swing_state", [](const PlannerOutput& o) { return planner::ToString(o.swing_state); })
      .def_property_readonly("swing_status", [](const PlannerOutput& o) { return KmpStatusName(o.swing_status); })
#define GS_RO(field) def_readonly(#field, &PlannerOutput::field)
      .GS_RO(solved).GS_RO(step_switched).GS_RO(input_rejected).GS_RO(swing_replanned).GS_RO(swing_committed)
      .GS_RO(swing_ground_clamped).GS_RO(t).GS_RO(step_index).GS_RO(support_leg).GS_RO(t_e).GS_RO(step_start_time)
      .GS_RO(step).GS_RO(cop_reference).GS_RO(com_position_reference).GS_RO(com_velocity_reference)
      .GS_RO(previous_footstep).GS_RO(support_foot).GS_RO(next_footstep).GS_RO(next_footstep_reference)
      .GS_RO(swing_phase).GS_RO(swing_foot_position).GS_RO(swing_foot_velocity).GS_RO(qcqp_summary)
      .GS_RO(num_solves).GS_RO(num_replans).GS_RO(num_rejected).GS_RO(num_ground_clamps)
      .GS_RO(max_ground_clamp_depth)
      // push anticipation (LoopOptions.push_anticipation_s): the estimated external acceleration f/m (world, m/s^2)
      .GS_RO(push_acceleration).GS_RO(push_acceleration_at_solve).GS_RO(push_threshold)
      // late re-timing (LoopOptions.retime_on_capture_loss): this tick re-timed the swing / it follows the descent
      .GS_RO(swing_retimed).GS_RO(swing_descending).GS_RO(num_retimes).GS_RO(num_retime_attempts)
      // sensor faults (SensorFaultOptions): bits of this tick / since reset, their names, the CoM actually used
      .GS_RO(faults).GS_RO(faults_seen).GS_RO(com_predicted).GS_RO(prediction_age_s).GS_RO(com_position_used)
      .GS_RO(com_velocity_used)
      .def_property_readonly("fault_names", [](const PlannerOutput& o) {
        std::vector<std::string> names;
        for (int i = 0; i < planner::kNumSensorFaults; ++i) {
          if (o.faults & (1u << i)) names.push_back(planner::SensorFaultName(1u << i));
        }
        return names;
      });
#undef GS_RO

  py::class_<Planner>(m, "Planner",
                      "The gait planner (Sec. III-V): QCQP every 0.05 s and at step switches, KMP swing.\n"
                      "Planner(options, model): options a PlannerOptions (e.g. load_planner_config(...)), model a\n"
                      "KmpModel; the swing convention comes from the model.")
      .def(py::init([](const planner::PlannerOptions& options, const KmpModel& model) {
             return Planner::Create(options, model);
           }),
           py::arg("options"), py::arg("model"))
      .def("reset", &Planner::Reset, py::arg("t0") = 0.0, "Back to step 0 at time t0.")
      .def(
          "tick",
          [](Planner& p, double t, const Eigen::Vector2d& com_position, const Eigen::Vector2d& com_velocity,
             const Eigen::Vector2d& cop) {
            planner::PlannerInput in;
            in.t = t;
            in.com_position = com_position;
            in.com_velocity = com_velocity;
            in.cop = cop;
            PlannerOutput out;
            p.Tick(in, &out);
            return out;
          },
          py::arg("t"), py::arg("com_position"), py::arg("com_velocity"), py::arg("cop"),
          "One control cycle from the measured CoM position/velocity and CoP (world, m, m/s).")
      .def("reference_state_at", &Planner::ReferenceStateAt, py::arg("t"),
           "Reference LIP state at time t (where a simulation starts on the plan).")
      .def_property_readonly("omega", &Planner::omega)
      .def_property_readonly("options", &Planner::options);
}

}  // namespace gaitsynth::python
