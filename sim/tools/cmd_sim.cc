// gaitsynth sim --scenario FILE [...]: LIP push-recovery simulation closed around the planner (issue 4).
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <cstdlib>
#include <cstring>
#include <string>

#include "cli_args.h"
#include "command.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/sim/capturability.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/simulator.h"
#include "sim_flags.h"

namespace gaitsynth::tools {
namespace {

const char* kUsage =
    "usage: gaitsynth sim --scenario FILE [--config FILE] [--model FILE|synthetic] [--out DIR] [--json]\n"
    "                     [--push-scale K] [--max-push-scale] [--write-golden FILE] [--capturability]\n"
    "                     [--faults nan,freeze,cop,jitter,time|all] [--fault-seed S] [--no-fault-policy]\n"
    "  Simulates the LIP (69 kg, Z_c = 0.89 m) under the scenario's pushes, closed around the planner at 500 Hz.\n"
    "  --config          planner configuration (default artifacts/config/comanplus.pbtxt, else built-in)\n"
    "  --model           swing KMP artifact (default artifacts/swing_kmp.pb if present, else 'synthetic')\n"
    "  --out DIR         writes timeseries.csv, steps.csv, steps.txt, run.pb, summary.json, capturability.txt,\n"
    "                    swings.csv and swings.json (per swing: height maxima, mid-swing clearance, peak\n"
    "                    acceleration and jerk of the commanded foot)\n"
    "  --json            prints a JSON summary (recovered, fall_time, steps [{index, s_x, s_y, T}], ...)\n"
    "  --push-scale K    multiplies every push force by K (default 1)\n"
    "  --max-push-scale  bisects for the largest recoverable scale (prints max_push_scale)\n"
    "  --write-golden F  records scenario, config, model sha256 and the trajectories (binary protobuf)\n"
    "  --capturability   prints the capturability analysis of the scenario's pushes\n"
    "  --faults LIST     injects seeded sensor faults into the planner's input (sim/sensor_faults.h): 20 ms NaN\n"
    "                    bursts and 50 ms freezes of the CoM at 0.5 Hz, 2 % CoP outliers + 0.5 % NaN CoP, tick\n"
    "                    periods in [1, 4] ms, 0.5 % duplicated + 0.2 % backward time stamps\n"
    "  --fault-seed S    seed of the injected faults (default 11)\n"
    "  --no-fault-policy the planner rejects and holds bad inputs instead (SensorFaultOptions::enabled = false)\n";


int RunSim(int argc, char** argv) {
  SimFlags io;
  PushFlags push;
  bool show_capturability = false;
  std::string faults_arg;
  double fault_seed = 11;
  bool fault_policy = true;
  std::string command = "gaitsynth sim";
  // the shared flag groups (sim_flags.h), then this command's own flags
  const int exit_code = ParseOptions(argc, argv, "sim", kUsage, [&](const std::string& a, const auto& value) {
    if (io.Parse(a, value) || push.Parse(a, value)) return true;
    if (a == "--capturability") {
      show_capturability = true;
    } else if (a == "--faults") {
      faults_arg = value();
    } else if (a == "--fault-seed") {
      fault_seed = ParseDouble("--fault-seed", value());
      if (!(fault_seed >= 0.0 && fault_seed <= 1e15 && fault_seed == std::floor(fault_seed))) {
        throw Error("--fault-seed violates an integer in [0, 1e15]");
      }
    } else if (a == "--no-fault-policy") {
      fault_policy = false;
    } else {
      return false;
    }
    return true;
  });
  if (exit_code >= 0) return exit_code;
  for (int i = 0; i < argc; ++i) command += i ? std::string(" ") + argv[i] : "";
  if (io.scenario.empty()) {
    std::fprintf(stderr, "gaitsynth sim: --scenario is required\n%s", kUsage);
    return 2;
  }

  if (!push.golden.empty() && !faults_arg.empty()) {
    throw Error("--write-golden violates no --faults (gaitsynth validate replays the run without sensor faults)");
  }

  // inputs
  const sim::Scenario scenario = sim::LoadScenario(io.scenario);
  std::string config_text, config_origin;
  const planner::PlannerOptions config = sim::LoadConfigOrDefault(io.config, &config_text, &config_origin);
  const sim::ModelSource model = sim::LoadModelSource(sim::DefaultModelName(io.model));
  const Kmp kmp(model.model);
  const planner::PlannerOptions options = sim::OptionsForScenario(config, scenario);
  sim::SimulatorOptions sim_options;
  if (!faults_arg.empty()) {
    sim_options.faults = sim::SensorFaultModel::FromNames(faults_arg, static_cast<std::uint64_t>(fault_seed));
  }
  sim_options.planner_faults.enabled = fault_policy;
  sim::Simulator simulator(options, options, kmp, model.model.conventions.swing_convention, sim_options);
  const auto pushes = sim::AnalyzePushes(scenario, simulator.capturability(), options.robot.mass);
  double joint_limit = 1e9;
  for (const auto& p : pushes) joint_limit = std::min(joint_limit, p.max_scale_joint);

  double k_max = -1.0;
  if (push.max_scale) {
    k_max = simulator.MaxPushScale(scenario);
    push.push_scale = k_max;
  }
  const sim::SimResult result = simulator.Run(scenario, push.push_scale);

  if (!io.out.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(io.out, ec);
    if (ec) throw Error(io.out + ": cannot create the output folder: " + ec.message());
    WriteFileAtomically(io.out + "/timeseries.csv", sim::SamplesCsv(result));
    WriteFileAtomically(io.out + "/steps.csv", sim::StepsCsv(result));
    WriteFileAtomically(io.out + "/steps.txt", sim::StepTable(result));
    WriteFileAtomically(io.out + "/run.pb", sim::SerializeSimRun(result, 1));
    WriteFileAtomically(io.out + "/summary.json", sim::SummaryJson(result) + "\n");
    const std::vector<sim::SimSwing> swings = sim::Swings(result);
    WriteFileAtomically(io.out + "/swings.csv", sim::SwingsCsv(swings));
    WriteFileAtomically(io.out + "/swings.json", sim::SwingsJson(swings) + "\n");
    WriteFileAtomically(io.out + "/capturability.txt", sim::CapturabilityReport(simulator.capturability(), pushes));
    WriteFileAtomically(io.out + "/capturability.json",
                        sim::CapturabilityJson(simulator.capturability(), pushes) + "\n");
  }
  if (!push.golden.empty()) {
    sim::GoldenInfo info;
    info.scenario_text = sim::ScenarioToText(scenario);
    info.scenario_origin = io.scenario;
    info.config_text = config_text;
    info.model = model.name;
    info.model_sha256 = model.sha256;
    info.command = command;
    info.push_scale = push.push_scale;
    sim::WriteGolden(push.golden, info, result);
  }

  if (io.json) {
    std::string s = sim::SummaryJson(result);
    s.pop_back();  // extend the object
    s += ", \"model\": " + sim::JsonQuote(model.name) + ", \"model_sha256\": " + sim::JsonQuote(model.sha256) +
         ", \"config\": " + sim::JsonQuote(config_origin);
    if (push.max_scale) {
      char b[160];
      std::snprintf(b, sizeof(b), ", \"max_push_scale\": %.4f, \"capturability_max_scale\": %.4f", k_max,
                    pushes.empty() ? 0.0 : joint_limit);
      s += b;
    }
    s += ", \"capturability\": " + sim::CapturabilityJson(simulator.capturability(), pushes);
    s += ", \"swing_quality\": " + sim::SwingsJson(sim::Swings(result)) + "}";
    std::printf("%s\n", s.c_str());
    return 0;
  }
  std::printf("scenario %s (%s weights), model %s, config %s, push scale %.4f\n", scenario.name.c_str(),
              scenario.weights.c_str(), model.name.c_str(), config_origin.c_str(), push.push_scale);
  std::printf("%s", sim::StepTable(result).c_str());
  {
    // the commanded swings' figures (issue 12)
    const std::vector<sim::SimSwing> swings = sim::Swings(result);
    int worst_maxima = 0;
    double clearance = 1e9, lowest = 1e9;
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (const sim::SimSwing& w : swings) {
      worst_maxima = std::max(worst_maxima, w.quality.height_maxima);
      clearance = std::min(clearance, w.quality.window_clearance);
      lowest = std::min(lowest, w.quality.lowest_before_touchdown);
      acc = acc.cwiseMax(w.quality.peak_acceleration);
    }
    if (!swings.empty()) {
      std::printf("swings: %zu, at most %d height maxima, lowest clearance over [0.2, 0.8] %.4f m, lowest before "
                  "touchdown %.4f m, peak acceleration [%.1f, %.1f, %.1f] m/s^2\n",
                  swings.size(), worst_maxima, clearance, lowest, acc.x(), acc.y(), acc.z());
    }
  }
  if (result.fell) {
    std::printf("FELL at t = %.3f s (%s)\n", result.fall_time, result.fall_reason.c_str());
  }
  std::printf("recovered: %s (%s)\n", result.recovered ? "yes" : "no", result.recovery_note.c_str());
  std::printf("CoP clamped on %d ticks, %d inputs rejected\n", result.cop_clamped_ticks, result.rejected_ticks);
  if (sim_options.faults.enabled() || result.fault_ticks > 0) {
    const sim::InjectedFaults& f = result.injected;
    std::printf("sensor faults injected: %ld NaN, %ld frozen, %ld CoP outlier, %ld CoP NaN ticks, %ld duplicated and "
                "%ld backward stamps, periods [%.4f, %.4f] s\n",
                f.nan_ticks, f.frozen_ticks, f.cop_outlier_ticks, f.cop_nan_ticks, f.duplicate_stamps,
                f.backward_stamps, f.min_period_s, f.max_period_s);
    std::printf("planner reported faults on %d ticks (%d degraded): %s\n", result.fault_ticks, result.degraded_ticks,
                sim::FaultNamesJson(result.faults_seen).c_str());
  }
  if (push.max_scale) {
    std::printf("max_push_scale = %.4f (capturability bound on the scale, joint: %.4f)\n", k_max, joint_limit);
  }
  if (show_capturability || push.max_scale) {
    std::printf("%s", sim::CapturabilityReport(simulator.capturability(), pushes).c_str());
  }
  if (!io.out.empty()) std::printf("outputs in %s/\n", io.out.c_str());
  return 0;
}

RegisterCommand reg("sim", "LIP push-recovery simulation around the planner (Sec. V)", &RunSim);

}  // namespace
}  // namespace gaitsynth::tools
