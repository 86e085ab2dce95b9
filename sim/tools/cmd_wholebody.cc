// gaitsynth wholebody --scenario FILE [...]: the MuJoCo whole-body simulation of COMAN+ around the whole-body
// controller and the planner (issue 13, Sec. V.B).
#ifdef GAITSYNTH_WITH_MUJOCO
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli_args.h"
#include "command.h"
#include "gaitsynth/config/planner_config.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"
#include "gaitsynth/core/sha256.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/simulator.h"
#include "gaitsynth/sim/wholebody_io.h"
#include "gaitsynth/sim/wholebody_sim.h"
#include "gaitsynth/wholebody/wholebody_controller.h"
#include "wholebody_render.h"
#include "sim_flags.h"
#include "wholebody_tool.h"

namespace gaitsynth::tools {
namespace {

const char* kUsage =
    "usage: gaitsynth wholebody --scenario FILE [--config FILE] [--model FILE] [--robot FILE] [--out DIR] [--json]\n"
    "                           [--push-scale K] [--max-push-scale] [--oracle-state] [--write-golden FILE]\n"
    "                           [--duration S] [--render DIR] [--noise] [--noise-seed S] [--default-estimator]\n"
    "                           [--compliance] [--stiffness K]\n"
    "  Simulates COMAN+ in MuJoCo (physics 1 kHz) under the scenario's pushes (forces on the pelvis), closed\n"
    "  around the whole-body controller (estimation from IMU, encoders and ankle F/T; the planner; DCM stabilizer;\n"
    "  leg IK; joint impedance) at 500 Hz.\n"
    "  --config          planner configuration (default artifacts/config/comanplus_wholebody.pbtxt if present, else\n"
    "                    the built-in whole-body options: mass 64.23 kg, Z_c 0.82 m, whole_body weights)\n"
    "  --model           swing KMP artifact (default artifacts/swing_kmp.pb if present, else 'synthetic')\n"
    "  --robot           MJCF robot file (default sim/robots/comanplus/comanplus.xml)\n"
    "  --out DIR         writes timeseries.csv (true and estimated CoM, CoP, footsteps, swing foot, joint torques),\n"
    "                    steps.csv, steps.txt (Table III-like), summary.json\n"
    "  --json            prints a JSON summary (recovered, fall_time, fall_reason, steps, estimator and tracking\n"
    "                    errors, pushes in N, N s and m/s, real-time factor, tick times)\n"
    "  --push-scale K    multiplies every push force by K (default 1)\n"
    "  --max-push-scale  bisects for the largest recovered scale (prints max_push_scale)\n"
    "  --oracle-state    the controller gets the true CoM and CoP instead of its estimate (to tell estimation\n"
    "                    errors from control errors)\n"
    "  --write-golden F  records scenario, config, model and robot sha256 and the trajectories (binary protobuf,\n"
    "                    re-run by gaitsynth validate)\n"
    "  --duration S      simulated walking time (default: the scenario's)\n"
    "  --render DIR      writes DIR/strip.png (8 snapshots around the pushes, like Fig. 7; times in strip.txt) and\n"
    "                    DIR/video.mp4 (the run at real time), rendered off-screen (OSMesa) and encoded by ffmpeg\n"
    "  --noise           seeded sensor noise and faults on the readings (sim/wholebody_sensor_noise.h), with the\n"
    "                    estimator tuned for them (wholebody::NoisySensorEstimatorOptions; --default-estimator:\n"
    "                    without); --noise-seed S (default the options')\n"
    "  --compliance      series-elastic leg joints (sim/wholebody_compliance.h), --stiffness K in N m/rad\n";

int RunWholeBody(int argc, char** argv) {
  SimFlags io;
  PushFlags push;
  WholeBodyFlags wb;
  std::string render_dir;
  bool oracle = false;
  double duration = -1.0;
  std::string command = "gaitsynth";
  for (int i = 0; i < argc; ++i) command += std::string(" ") + argv[i];
  // the shared flag groups (sim_flags.h), then this command's own flags
  const int exit_code = ParseOptions(argc, argv, "wholebody", kUsage, [&](const std::string& a, const auto& value) {
    if (io.Parse(a, value) || push.Parse(a, value) || wb.Parse(a, value)) return true;
    if (a == "--oracle-state") {
      oracle = true;
    } else if (a == "--render") {
      render_dir = value();
#if !defined(GAITSYNTH_WITH_RENDER)
      throw Error("--render violates this build without OSMesa (libosmesa6-dev)");
#endif
    } else if (a == "--duration") {
      duration = ParseDouble("--duration", value());
      if (!(duration > 0.0 && duration <= 3600.0)) throw Error("--duration violates in (0, 3600] s");
    } else {
      return false;
    }
    return true;
  });
  if (exit_code >= 0) return exit_code;
  if (io.scenario.empty()) {
    std::fprintf(stderr, "gaitsynth wholebody: --scenario is required\n%s", kUsage);
    return 2;
  }
  if (!push.golden.empty() && duration > 0.0) {
    throw Error("--write-golden violates no --duration (gaitsynth validate replays the scenario's duration)");
  }

  // inputs
  const sim::Scenario scenario = sim::LoadScenario(io.scenario);
  std::string config_text, config_origin;
  const planner::PlannerOptions config = LoadWholeBodyConfig(io.config, &config_text, &config_origin);
  const sim::ModelSource model = sim::LoadModelSource(sim::DefaultModelName(io.model));
  const Kmp kmp(model.model);
  sim::WholeBodySimOptions options;
  options.model_path = wb.robot;
  options.oracle_state = oracle;
  options.duration = duration;
  ApplyWholeBodyFlags(wb, &options);
  if (!push.golden.empty() && (wb.noise || wb.compliance)) {
    throw Error("--write-golden violates no --noise / --compliance (gaitsynth validate replays the default model)");
  }
  sim::WholeBodySimulator simulator(sim::OptionsForScenario(config, scenario), kmp, options);

  double k_max = -1.0;
  if (push.max_scale) {
    k_max = simulator.MaxPushScale(scenario);
    push.push_scale = k_max;
  }
  const sim::WholeBodySimResult result = simulator.Run(scenario, push.push_scale);
#if defined(GAITSYNTH_WITH_RENDER)
  if (!render_dir.empty()) RenderWholeBodyRun(result, scenario, wb.robot, render_dir);
#endif

  if (!io.out.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(io.out, ec);
    if (ec) throw Error(io.out + ": cannot create the output folder: " + ec.message());
    WriteFileAtomically(io.out + "/timeseries.csv", sim::WholeBodySamplesCsv(result));
    WriteFileAtomically(io.out + "/steps.csv", sim::WholeBodyStepsCsv(result));
    WriteFileAtomically(io.out + "/steps.txt", sim::WholeBodyStepTable(result));
    WriteFileAtomically(io.out + "/summary.json",
                        WholeBodyJson(result, scenario, config.robot.mass, model, config_origin, wb.robot, k_max) +
                            "\n");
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
    info.simulator = "wholebody";
    info.robot = wb.robot;
    info.robot_sha256 = Sha256OfFile(wb.robot);
    info.oracle_state = oracle;
    sim::WriteGolden(push.golden, info, sim::WholeBodyOutcome(result), sim::WholeBodyChannels(result, info.decimation));
  }
  if (io.json) {
    std::printf("%s\n", WholeBodyJson(result, scenario, config.robot.mass, model, config_origin, wb.robot, k_max)
                            .c_str());
    return result.unstable ? 3 : 0;
  }
  std::printf("scenario %s (%s weights), model %s, config %s, robot %s, push scale %.4f%s\n", scenario.name.c_str(),
              scenario.weights.c_str(), model.name.c_str(), config_origin.c_str(), wb.robot.c_str(), push.push_scale,
              oracle ? ", oracle state" : "");
  std::printf("%s", sim::WholeBodyStepTable(result).c_str());
  PrintPushes(result, scenario, config.robot.mass);
  if (result.unstable) std::printf("UNSTABLE: %s\n", result.message.c_str());
  if (result.fell) std::printf("FELL at t = %.3f s (%s)\n", result.fall_time, result.fall_reason.c_str());
  std::printf("recovered: %s (%s)\n", result.recovered ? "yes" : "no", result.recovery_note.c_str());
  std::printf("estimator: CoM position error max %.4f m (RMS %.4f), velocity max %.4f m/s (RMS %.4f), CoP max %.4f m\n",
              result.max_com_position_error, result.rms_com_position_error, result.max_com_velocity_error,
              result.rms_com_velocity_error, result.max_cop_error);
  std::printf("tracking: CoM vs plan max %.4f m (RMS %.4f), swing foot max %.4f m (RMS %.4f); torque <= %.3f of the "
              "limits\n", result.max_com_tracking_error, result.rms_com_tracking_error, result.max_swing_error,
              result.rms_swing_error, result.max_torque_ratio);
  std::printf("speed: %.1fx real time (%.2f s wall), controller tick median %.1f us, worst %.1f us\n",
              result.real_time_factor, result.wall_time, result.tick_median_us, result.tick_max_us);
  if (push.max_scale) std::printf("max_push_scale = %.4f\n", k_max);
  if (!io.out.empty()) std::printf("outputs in %s/\n", io.out.c_str());
  return result.unstable ? 3 : 0;
}

RegisterCommand reg("wholebody", "MuJoCo whole-body simulation of COMAN+ around the controller (Sec. V.B)",
                    &RunWholeBody);

}  // namespace
}  // namespace gaitsynth::tools
#endif  // GAITSYNTH_WITH_MUJOCO
