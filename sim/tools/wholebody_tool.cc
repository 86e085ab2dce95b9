#ifdef GAITSYNTH_WITH_MUJOCO
#include "wholebody_tool.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>

#include "gaitsynth/config/planner_config.h"
#include "gaitsynth/core/file_io.h"
#include "gaitsynth/wholebody/wholebody_controller.h"

namespace gaitsynth::tools {

planner::PlannerOptions LoadWholeBodyConfig(const std::string& path, std::string* text, std::string* origin) {
  const std::string p = !path.empty() ? path : (std::filesystem::exists(kDefaultWholeBodyConfig)
                                                    ? std::string(kDefaultWholeBodyConfig) : std::string());
  if (p.empty()) {
    *text = "";
    *origin = "built-in whole-body options";
    return wholebody::WholeBodyPlannerOptions();
  }
  *text = ReadFileToString(p);
  *origin = p;
  return config::ParsePlannerConfig(*text, p);
}

void ApplyWholeBodyFlags(const WholeBodyFlags& flags, sim::WholeBodySimOptions* options) {
  options->noise.enabled = flags.noise;
  if (flags.noise_seed >= 0) options->noise.seed = static_cast<std::uint64_t>(flags.noise_seed);
  // the controller's estimator tuned for the noisy sensors (state_estimator.h), unless --default-estimator
  if (flags.noise && !flags.default_estimator) {
    options->controller.estimator = wholebody::NoisySensorEstimatorOptions(options->controller.estimator);
  }
  options->compliance.enabled = flags.compliance;
  if (flags.stiffness > 0.0) options->compliance.stiffness = flags.stiffness;
}

namespace {

struct PushFigures {
  double force, impulse, delta_v;
};

PushFigures Figures(const sim::Push& p, double scale, double mass) {
  const double f = scale * std::hypot(p.force_x, p.force_y);
  return {f, f * p.duration, f * p.duration / mass};
}

}  // namespace

std::string WholeBodyJson(const sim::WholeBodySimResult& r, const sim::Scenario& scenario, double mass,
                          const sim::ModelSource& model, const std::string& config, const std::string& robot,
                          double k_max) {
  std::string s = sim::WholeBodySummaryJson(r);
  s.pop_back();  // extend the object
  s += ", \"model\": " + sim::JsonQuote(model.name) + ", \"model_sha256\": " + sim::JsonQuote(model.sha256) +
       ", \"config\": " + sim::JsonQuote(config) + ", \"robot\": " + sim::JsonQuote(robot);
  char b[512];
  s += ", \"pushes\": [";
  for (std::size_t i = 0; i < scenario.pushes.size(); ++i) {
    const sim::Push& p = scenario.pushes[i];
    const PushFigures f = Figures(p, r.push_scale, mass);
    std::snprintf(b, sizeof(b),
                  "%s{\"label\": %s, \"onset\": %.4f, \"duration\": %.4f, \"force_x_N\": %.3f, \"force_y_N\": %.3f, "
                  "\"force_N\": %.3f, \"impulse_Ns\": %.4f, \"delta_v_mps\": %.5f}",
                  i ? ", " : "", sim::JsonQuote(p.label).c_str(), p.onset, p.duration, r.push_scale * p.force_x,
                  r.push_scale * p.force_y, f.force, f.impulse, f.delta_v);
    s += b;
  }
  std::snprintf(b, sizeof(b), "], \"applied_impulse_Ns\": [%.4f, %.4f], \"mass_kg\": %.3f", r.applied_impulse_x,
                r.applied_impulse_y, mass);
  s += b;
  if (k_max >= 0.0) {
    std::snprintf(b, sizeof(b), ", \"max_push_scale\": %.4f", k_max);
    s += b;
  }
  return s + "}";
}

void PrintPushes(const sim::WholeBodySimResult& r, const sim::Scenario& scenario, double mass) {
  for (const sim::Push& p : scenario.pushes) {
    const PushFigures f = Figures(p, r.push_scale, mass);
    std::printf("push %-10s at %.2f s for %.2f s: %.1f N, %.2f N s, %.3f m/s (%.1f kg)\n", p.label.c_str(), p.onset,
                p.duration, f.force, f.impulse, f.delta_v, mass);
  }
  if (!scenario.pushes.empty()) {
    std::printf("impulse applied on the pelvis: [%.3f, %.3f] N s\n", r.applied_impulse_x, r.applied_impulse_y);
  }
}

}  // namespace gaitsynth::tools
#endif  // GAITSYNTH_WITH_MUJOCO
