// Python bindings of the whole-body simulation of COMAN+ (issue 13): gaitsynth.simulate_wholebody,
// gaitsynth.wholebody_max_push_scale, WholeBodyResult. Present when the build has MuJoCo
// (gaitsynth.HAS_WHOLEBODY); the GIL is released while MuJoCo runs.
#include "bindings.h"

#ifdef GAITSYNTH_WITH_MUJOCO
#include <optional>

#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/simulator.h"
#include "gaitsynth/sim/synthetic_swing_model.h"
#include "gaitsynth/sim/wholebody_sim.h"
#include "gaitsynth/wholebody/wholebody_controller.h"
#endif

namespace gaitsynth::python {

#ifdef GAITSYNTH_WITH_MUJOCO
namespace {

using sim::WholeBodySample;
using sim::WholeBodySimResult;
using sim::WholeBodyStep;

struct SampleField {
  const char* name;
  double WholeBodySample::*member;
};
// the per-tick channels (sim/wholebody_sim.h WholeBodySample)
const SampleField kFields[] = {
    {"t", &WholeBodySample::t}, {"c_x", &WholeBodySample::c_x}, {"c_y", &WholeBodySample::c_y},
    {"c_z", &WholeBodySample::c_z}, {"cdot_x", &WholeBodySample::cdot_x}, {"cdot_y", &WholeBodySample::cdot_y},
    {"ce_x", &WholeBodySample::ce_x}, {"ce_y", &WholeBodySample::ce_y}, {"ce_z", &WholeBodySample::ce_z},
    {"cedot_x", &WholeBodySample::cedot_x}, {"cedot_y", &WholeBodySample::cedot_y},
    {"c_ref_x", &WholeBodySample::c_ref_x}, {"c_ref_y", &WholeBodySample::c_ref_y},
    {"c_cmd_x", &WholeBodySample::c_cmd_x}, {"c_cmd_y", &WholeBodySample::c_cmd_y},
    {"p_x", &WholeBodySample::p_x}, {"p_y", &WholeBodySample::p_y}, {"pm_x", &WholeBodySample::pm_x},
    {"pm_y", &WholeBodySample::pm_y}, {"p_ref_x", &WholeBodySample::p_ref_x}, {"p_ref_y", &WholeBodySample::p_ref_y},
    {"p_d_x", &WholeBodySample::p_d_x}, {"p_d_y", &WholeBodySample::p_d_y},
    {"support_x", &WholeBodySample::support_x}, {"support_y", &WholeBodySample::support_y},
    {"next_x", &WholeBodySample::next_x}, {"next_y", &WholeBodySample::next_y}, {"s_x", &WholeBodySample::s_x},
    {"s_y", &WholeBodySample::s_y}, {"T", &WholeBodySample::T}, {"swing_ref_x", &WholeBodySample::swing_ref_x},
    {"swing_ref_y", &WholeBodySample::swing_ref_y}, {"swing_ref_z", &WholeBodySample::swing_ref_z},
    {"swing_x", &WholeBodySample::swing_x}, {"swing_y", &WholeBodySample::swing_y},
    {"swing_z", &WholeBodySample::swing_z}, {"pelvis_z", &WholeBodySample::pelvis_z},
    {"tilt_deg", &WholeBodySample::tilt_deg}, {"force_x", &WholeBodySample::force_x},
    {"force_y", &WholeBodySample::force_y}, {"a_push_x", &WholeBodySample::a_push_x},
    {"a_push_y", &WholeBodySample::a_push_y}, {"max_torque_ratio", &WholeBodySample::max_torque_ratio},
};

// N x k array of one vector channel of the samples (torque, q, q_ref, qpos).
py::array_t<double> Matrix(const WholeBodySimResult& r, std::vector<double> WholeBodySample::*member) {
  const py::ssize_t n = static_cast<py::ssize_t>(r.samples.size());
  const py::ssize_t k = n > 0 ? static_cast<py::ssize_t>((r.samples.front().*member).size()) : 0;
  py::array_t<double> a({n, k});
  auto w = a.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    for (py::ssize_t j = 0; j < k; ++j) w(i, j) = (r.samples[i].*member)[j];
  }
  return a;
}

py::dict SamplesDict(const WholeBodySimResult& r) {
  py::dict d;
  const py::ssize_t n = static_cast<py::ssize_t>(r.samples.size());
  for (const SampleField& f : kFields) {
    py::array_t<double> a(n);
    auto w = a.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < n; ++i) w(i) = r.samples[i].*(f.member);
    d[f.name] = a;
  }
  d["torque"] = Matrix(r, &WholeBodySample::torque);
  d["q"] = Matrix(r, &WholeBodySample::q);
  d["q_ref"] = Matrix(r, &WholeBodySample::q_ref);
  d["qpos"] = Matrix(r, &WholeBodySample::qpos);
  return d;
}

py::dict StepsDict(const WholeBodySimResult& r) {
  std::vector<double> index, T, s_x, s_y, landing_x, landing_y, ref_x, ref_y, right;
  for (const WholeBodyStep& s : r.steps) {
    index.push_back(s.index + 1);  // 1-based like the tables
    T.push_back(s.T);
    s_x.push_back(s.s_x);
    s_y.push_back(s.s_y);
    landing_x.push_back(s.landing_x);
    landing_y.push_back(s.landing_y);
    ref_x.push_back(s.ref_landing_x);
    ref_y.push_back(s.ref_landing_y);
    right.push_back(s.right_support ? 1.0 : 0.0);
  }
  py::dict d;
  d["index"] = ToArray(index);
  d["T"] = ToArray(T);
  d["s_x"] = ToArray(s_x);
  d["s_y"] = ToArray(s_y);
  d["landing_x"] = ToArray(landing_x);
  d["landing_y"] = ToArray(landing_y);
  d["ref_landing_x"] = ToArray(ref_x);
  d["ref_landing_y"] = ToArray(ref_y);
  d["right_support"] = ToArray(right);
  return d;
}

struct Setup {
  planner::PlannerOptions options;
  KmpModel model;
  sim::WholeBodySimOptions sim;
};

Setup MakeSetup(const sim::Scenario& scenario, const std::optional<planner::PlannerOptions>& config,
                const std::optional<KmpModel>& model, const std::string& robot, bool oracle_state, bool record,
                double duration) {
  Setup s;
  s.options = sim::OptionsForScenario(config.value_or(wholebody::WholeBodyPlannerOptions()), scenario);
  s.model = model ? *model : sim::MakeSyntheticSwingModel();
  s.sim.model_path = robot;
  s.sim.oracle_state = oracle_state;
  s.sim.record = record;
  s.sim.duration = duration;
  return s;
}

}  // namespace

void BindWholeBody(py::module_& m) {
  m.attr("HAS_WHOLEBODY") = true;
  py::class_<WholeBodySimResult>(m, "WholeBodyResult",
                                 "One whole-body run of COMAN+ in MuJoCo: verdict, estimator and tracking errors, "
                                 "per-tick samples, steps.")
#define GS_RO(field) def_readonly(#field, &WholeBodySimResult::field)
      .GS_RO(scenario).GS_RO(push_scale).GS_RO(fell).GS_RO(fall_time).GS_RO(fall_reason).GS_RO(unstable)
      .GS_RO(message).GS_RO(recovered).GS_RO(recovered_from_step).GS_RO(recovery_note).GS_RO(max_footstep_error)
      .GS_RO(applied_impulse_x).GS_RO(applied_impulse_y).GS_RO(push_impulse_x).GS_RO(push_impulse_y)
      .GS_RO(end_time).GS_RO(max_com_position_error).GS_RO(rms_com_position_error).GS_RO(max_com_velocity_error)
      .GS_RO(rms_com_velocity_error).GS_RO(max_cop_error).GS_RO(rms_cop_error).GS_RO(max_com_tracking_error)
      .GS_RO(max_swing_error).GS_RO(max_torque_ratio).GS_RO(max_torque_joint).GS_RO(saturated_ticks)
      .GS_RO(real_time_factor).GS_RO(tick_median_us).GS_RO(tick_max_us).GS_RO(ticks).GS_RO(joint_names)
#undef GS_RO
      .def_property_readonly("samples", &SamplesDict,
                             "dict of per-tick arrays (t, c_x, ce_x, p_x, pm_x, ...; torque, q, q_ref, qpos as "
                             "N x k; see sim/wholebody_sim.h WholeBodySample).")
      .def_property_readonly("steps", &StepsDict, "dict of per-step arrays (index, T, s_x, s_y, landing_x, ...).")
      .def("step_table", &sim::WholeBodyStepTable, "The per-step table like the paper's Table III.")
      .def("summary_json", &sim::WholeBodySummaryJson, "The JSON summary of the run (no samples).");

  m.def(
      "simulate_wholebody",
      [](const sim::Scenario& scenario, std::optional<planner::PlannerOptions> config, std::optional<KmpModel> model,
         const std::string& robot, double push_scale, bool oracle_state, bool record, double duration) {
        const Setup s = MakeSetup(scenario, config, model, robot, oracle_state, record, duration);
        py::gil_scoped_release release;
        const Kmp kmp(s.model);
        sim::WholeBodySimulator simulator(s.options, kmp, s.sim);
        return simulator.Run(scenario, push_scale);
      },
      py::arg("scenario"), py::arg("config") = py::none(), py::arg("model") = py::none(),
      py::arg("robot") = "sim/robots/comanplus/comanplus.xml", py::arg("push_scale") = 1.0,
      py::arg("oracle_state") = false, py::arg("record") = true, py::arg("duration") = -1.0,
      "Simulates COMAN+ in MuJoCo around the whole-body controller (physics 1 kHz, control 500 Hz). config:\n"
      "PlannerOptions (default: wholebody_planner_options()); model: KmpModel (default: synthetic_model());\n"
      "robot: MJCF path (relative to the working directory). Raises gaitsynth.Error on bad inputs.");
  m.def(
      "wholebody_max_push_scale",
      [](const sim::Scenario& scenario, std::optional<planner::PlannerOptions> config, std::optional<KmpModel> model,
         const std::string& robot, double tolerance, double max_scale) {
        const Setup s = MakeSetup(scenario, config, model, robot, false, false, -1.0);
        py::gil_scoped_release release;
        const Kmp kmp(s.model);
        sim::WholeBodySimulator simulator(s.options, kmp, s.sim);
        return simulator.MaxPushScale(scenario, tolerance, max_scale);
      },
      py::arg("scenario"), py::arg("config") = py::none(), py::arg("model") = py::none(),
      py::arg("robot") = "sim/robots/comanplus/comanplus.xml", py::arg("tolerance") = 0.01,
      py::arg("max_scale") = 4.0, "Largest push scale the whole-body robot recovers from (bisection).");
  m.def("wholebody_planner_options", &wholebody::WholeBodyPlannerOptions,
        "The planner options of the whole-body robot: mass 64.23 kg, Z_c 0.82 m, whole_body weights.");
}
#else
void BindWholeBody(py::module_& m) { m.attr("HAS_WHOLEBODY") = false; }
#endif

}  // namespace gaitsynth::python
