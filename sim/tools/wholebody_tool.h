#pragma once

// Shared by the whole-body commands (wholebody, validate, sweep --wholebody): defaults, the configuration, the JSON.
#ifdef GAITSYNTH_WITH_MUJOCO
#include <string>

#include "gaitsynth/config/planner_options.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/wholebody_sim.h"
#include "sim_flags.h"

namespace gaitsynth::tools {

inline constexpr const char* kDefaultWholeBodyConfig = "artifacts/config/comanplus_wholebody.pbtxt";

// `path` if given; else artifacts/config/comanplus_wholebody.pbtxt if it exists; else the built-in
// wholebody::WholeBodyPlannerOptions(). *text receives the file's text ("" for the built-in), *origin the source.
planner::PlannerOptions LoadWholeBodyConfig(const std::string& path, std::string* text, std::string* origin);

// The run's JSON: the simulator's summary plus the model, config and robot, every push in N, N s and m/s
// (velocity change = impulse / mass) and, when k_max >= 0, max_push_scale.
std::string WholeBodyJson(const sim::WholeBodySimResult& result, const sim::Scenario& scenario, double mass,
                          const sim::ModelSource& model, const std::string& config, const std::string& robot,
                          double k_max);
// The pushes as a text table (N, N s, m/s).
void PrintPushes(const sim::WholeBodySimResult& result, const sim::Scenario& scenario, double mass);
// Sets --noise (with the estimator tuned for it unless --default-estimator), --noise-seed, --compliance and
// --stiffness on `options` (the robot file is the caller's).
void ApplyWholeBodyFlags(const WholeBodyFlags& flags, sim::WholeBodySimOptions* options);

}  // namespace gaitsynth::tools
#endif  // GAITSYNTH_WITH_MUJOCO
