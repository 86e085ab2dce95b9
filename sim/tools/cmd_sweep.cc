// gaitsynth sweep: the largest tolerable push per strategy and direction (Fig. 9), in parallel on all cores.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "cli_args.h"
#include "command.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/sweep.h"
#include "sim_flags.h"
#ifdef GAITSYNTH_WITH_MUJOCO
#include "gaitsynth/sim/wholebody_sweep.h"
#include "wholebody_tool.h"
#endif

namespace gaitsynth::tools {
namespace {

const char* kUsage =
    "usage: gaitsynth sweep [--strategies ankle,stepping,ankle_stepping] [--directions N] [--phases M]\n"
    "                       [--scenario FILE] [--config FILE] [--model FILE|synthetic] [--threads K]\n"
    "                       [--max-force N] [--force-tolerance N] [--criterion survive|recover]\n"
    "                       [--window-steps N] [--json] [--out FILE.json]\n"
    "       gaitsynth sweep --probe STRATEGY --angle DEG --phase J --force N [--phases M] [--out DIR]\n"
    "  For each strategy (Fig. 9), push direction (0 deg = forward, counter-clockwise) and onset phase of the\n"
    "  4th step, bisects the largest push magnitude (0.1 s) the robot tolerates. --criterion survive\n"
    "  (default, Fig. 9): no fall (DCM within the recoverable region of the strategy's own bounds) during\n"
    "  --window-steps (10) reference steps after the push step and touchdown DCM offsets of the last 2 steps\n"
    "  within recovery.dcm_tolerance of the un-pushed run; recover: back on the reference footsteps within\n"
    "  recovery.within_steps steps (Simulator's `recovered`). Default scenario: the\n"
    "  Sec. V.A walking (artifacts/scenarios/sec5a_push_recovery.pbtxt) without its pushes.\n"
    "  --probe runs the one simulation of a sweep point (strategy, direction, onset phase J of M, force) and\n"
    "  prints its summary and step table; with --out DIR it writes timeseries.csv, steps.csv, summary.json.\n"
    "\n"
    "       gaitsynth sweep --wholebody [the options above] [--robot FILE] [--grid-step N] [--no-lip]\n"
    "                       [--noise] [--noise-seed S] [--default-estimator] [--compliance] [--stiffness K]\n"
    "       gaitsynth sweep --wholebody --runs FILE,FILE,... [--max-push-scale] [--noise] [--noise-seed S]\n"
    "                       [--default-estimator] [--compliance] [--stiffness K]\n"
    "  --wholebody: the same sweep on the MuJoCo COMAN+ around the whole-body controller (issue 14), one\n"
    "  simulator per thread and strategy, beside the LIP sweep of the same pushes on the same configuration\n"
    "  (--no-lip: without it); default scenario artifacts/scenarios/wb_walk_default.pbtxt, configuration\n"
    "  artifacts/config/comanplus_wholebody.pbtxt, 2 phases, ceiling --max-force 600 N, --grid-step 40 N (upward\n"
    "  scan; every grid force below the threshold passes), bisection to --force-tolerance 5 N, criterion survive\n"
    "  (no fall until the end of the window) or recover. --noise: the seeded sensor noise and faults\n"
    "  (wholebody_sensor_noise.h) with the estimator tuned for them (wholebody::NoisySensorEstimatorOptions;\n"
    "  --default-estimator: without), --compliance: the series-elastic joints (wholebody_compliance.h, --stiffness\n"
    "  N m/rad). --runs: each scenario once (no sweep), one summary line each (outcome, steps, foothold error,\n"
    "  estimator errors, torque ratio, spring deflection; --max-push-scale: the largest recovered push scale).\n";



int RunSweepCommand(int argc, char** argv) {
  SimFlags io;
  io.scenario = "artifacts/scenarios/sec5a_push_recovery.pbtxt";
  sim::SweepOptions o;
  std::string probe;
  double probe_angle = 0.0, probe_force = 0.0;
  int probe_phase = 0;
  // --wholebody
  WholeBodyFlags wb;
  bool wholebody = false, no_lip = false, phases_set = false, max_force_set = false, tolerance_set = false,
       max_scale = false;
  double grid_step = 40.0;
  std::string runs_list;
  // the shared flag groups (sim_flags.h), then this command's own flags
  const int exit_code = ParseOptions(argc, argv, "sweep", kUsage, [&](const std::string& a, const auto& value) {
    if (io.Parse(a, value) || wb.Parse(a, value)) return true;
    if (a == "--strategies") {
      o.strategies.clear();
      std::stringstream ss(value());
      std::string name;
      while (std::getline(ss, name, ',')) {
        sim::Strategy s;
        if (!sim::StrategyFromName(name, &s)) {
          throw Error("--strategies: '" + name + "' violates one of {ankle, stepping, ankle_stepping}");
        }
        o.strategies.push_back(s);
      }
    } else if (a == "--directions") {
      o.directions = ParseInt(a, value());
      if (o.directions < 1 || o.directions > 360) throw Error("--directions violates in [1, 360]");
    } else if (a == "--phases") {
      o.phases = ParseInt(a, value());
      if (o.phases < 1 || o.phases > 100) throw Error("--phases violates in [1, 100]");
      phases_set = true;
    } else if (a == "--threads") {
      o.threads = ParseInt(a, value());
      if (o.threads < 0) throw Error("--threads violates >= 0");
    } else if (a == "--max-force") {
      o.max_force = ParseDouble(a, value());
      if (!(o.max_force > 0)) throw Error("--max-force violates > 0");
      max_force_set = true;
    } else if (a == "--force-tolerance") {
      o.force_tolerance = ParseDouble(a, value());
      if (!(o.force_tolerance > 0)) throw Error("--force-tolerance violates > 0");
      tolerance_set = true;
    } else if (a == "--window-steps") {
      o.window_steps = ParseInt(a, value());
      if (o.window_steps < 2 || o.window_steps > 1000) throw Error("--window-steps violates in [2, 1000]");
    } else if (a == "--criterion") {
      const std::string name = value();
      if (!sim::CriterionFromName(name, &o.criterion)) throw Error("--criterion: '" + name + "' violates one of {survive, recover}");
    } else if (a == "--probe") {
      probe = value();
    } else if (a == "--angle") {
      probe_angle = ParseDouble(a, value());
    } else if (a == "--phase") {
      probe_phase = ParseInt(a, value());
      if (probe_phase < 0) throw Error("--phase violates >= 0");
    } else if (a == "--force") {
      probe_force = ParseDouble(a, value());
      if (!(probe_force >= 0)) throw Error("--force violates >= 0");
    } else if (a == "--wholebody") {
      wholebody = true;
    } else if (a == "--no-lip") {
      no_lip = true;
    } else if (a == "--max-push-scale") {
      max_scale = true;
    } else if (a == "--grid-step") {
      grid_step = ParseDouble(a, value());
      if (!(grid_step > 0)) throw Error("--grid-step violates > 0");
    } else if (a == "--runs") {
      runs_list = value();
    } else {
      return false;
    }
    return true;
  });
  if (exit_code >= 0) return exit_code;
  if (wholebody) {
#ifdef GAITSYNTH_WITH_MUJOCO
    if (!probe.empty()) throw Error("--probe violates not with --wholebody (use gaitsynth wholebody)");
    if (!io.scenario_set) io.scenario = "artifacts/scenarios/wb_walk_default.pbtxt";
    sim::WholeBodySweepOptions wo;
    sim::SweepOptions& so = wo.sweep;
    so.strategies = o.strategies;
    so.directions = o.directions;
    so.threads = o.threads;
    so.window_steps = o.window_steps;
    if (phases_set) so.phases = o.phases;
    if (max_force_set) so.max_force = o.max_force;
    if (tolerance_set) so.force_tolerance = o.force_tolerance;
    wo.grid_step = grid_step;
    wo.criterion = o.criterion == sim::SweepCriterion::kRecover ? sim::WholeBodyCriterion::kRecover
                                                                 : sim::WholeBodyCriterion::kSurvive;
    wo.run_lip = !no_lip;
    wo.sim.model_path = wb.robot.empty() ? std::string(kDefaultRobot) : wb.robot;
    ApplyWholeBodyFlags(wb, &wo.sim);
    std::string config_text, config_origin;
    const planner::PlannerOptions wconfig = LoadWholeBodyConfig(io.config, &config_text, &config_origin);
    const sim::ModelSource wmodel = sim::LoadModelSource(sim::DefaultModelName(io.model));
    const Kmp wkmp(wmodel.model);
    if (!runs_list.empty()) {
      // each scenario once, one line each
      std::string error;
      if (!wo.sim.Validate(&error)) throw Error(error);
      wo.sim.record = false;
      std::printf("scenario                    noise compl outcome    steps  foothold_err(m)  CoM_err max/RMS (mm)  "
                  "CoMv_err max/RMS (mm/s)  CoP_err max (mm)  tau/limit  spring_max(deg)  ft_dropouts  wall(s)\n");
      std::stringstream ss(runs_list);
      std::string path;
      while (std::getline(ss, path, ',')) {
        const sim::Scenario sc = sim::LoadScenario(path);
        sim::WholeBodySimulator simulator(sim::OptionsForScenario(wconfig, sc), wkmp, wo.sim);
        const double k_max = max_scale ? simulator.MaxPushScale(sc) : -1.0;
        const sim::WholeBodySimResult r = simulator.Run(sc);
        const char* outcome = r.unstable ? "UNSTABLE" : r.fell ? "FELL" : r.recovered ? "recovered" : "no_fall";
        std::printf("%-27s %-5s %-5s %-10s %5zu  %15.4f  %9.2f / %-9.2f  %10.1f / %-10.1f  %16.1f  %9.3f  %15.2f  %11ld  %7.1f\n",
                    sc.name.c_str(), wb.noise ? "on" : "off", wb.compliance ? "on" : "off", outcome, r.steps.size(),
                    r.max_footstep_error, 1e3 * r.max_com_position_error, 1e3 * r.rms_com_position_error,
                    1e3 * r.max_com_velocity_error, 1e3 * r.rms_com_velocity_error, 1e3 * r.max_cop_error,
                    r.max_torque_ratio, r.max_spring_deflection * 180.0 / M_PI, r.noise.ft_dropouts, r.wall_time);
        if (!r.message.empty()) std::printf("  %s\n", r.message.c_str());
        if (max_scale) std::printf("  max_push_scale = %.4f\n", k_max);
        std::fflush(stdout);
      }
      return 0;
    }
    const sim::Scenario wscenario = sim::LoadScenario(io.scenario);
    const sim::WholeBodySweepResult wr =
        sim::RunWholeBodySweep(wscenario, wconfig, wkmp, wmodel.model.conventions.swing_convention, wo);
    const std::string js = sim::WholeBodySweepJson(wr);
    if (!io.out.empty()) WriteFileAtomically(io.out, js + "\n");
    if (io.json) {
      std::printf("%s\n", js.c_str());
    } else {
      std::printf("%s", sim::WholeBodySweepTable(wr).c_str());
    }
    return 0;
#else
    throw Error("--wholebody violates a build with MuJoCo (libmujoco-dev)");
#endif
  }
  const sim::Scenario scenario = sim::LoadScenario(io.scenario);
  const planner::PlannerOptions config = sim::LoadConfigOrDefault(io.config, nullptr, nullptr);
  const sim::ModelSource model = sim::LoadModelSource(sim::DefaultModelName(io.model));
  const Kmp kmp(model.model);
  if (!probe.empty()) {
    // one sweep point, recorded
    sim::Strategy strategy;
    if (!sim::StrategyFromName(probe, &strategy)) {
      throw Error("--probe: '" + probe + "' violates one of {ankle, stepping, ankle_stepping}");
    }
    auto simulator =
        sim::MakeSweepSimulator(scenario, config, kmp, model.model.conventions.swing_convention, o, strategy, true);
    const sim::Scenario sc = sim::SweepScenario(scenario, o, probe_angle, sim::SweepOnset(scenario, o, probe_phase));
    const sim::SimResult run = simulator->Run(sc, probe_force);
    std::string note;
    const bool tolerated = sim::Tolerated(sc, run, simulator->reference_run(), o, &note);
    const std::string summary = sim::SummaryJson(run);
    std::printf("%s\ntolerated (%s): %s (%s)\n%s", summary.c_str(), sim::ToString(o.criterion),
                tolerated ? "yes" : "no", note.c_str(), sim::StepTable(run).c_str());
    if (!io.out.empty()) {
      WriteFileAtomically(io.out + "/timeseries.csv", sim::SamplesCsv(run));
      WriteFileAtomically(io.out + "/steps.csv", sim::StepsCsv(run));
      WriteFileAtomically(io.out + "/summary.json", summary + "\n");
    }
    return 0;
  }
  const sim::SweepResult r = sim::RunSweep(scenario, config, kmp, model.model.conventions.swing_convention, o);
  const std::string js = sim::SweepJson(r);
  if (!io.out.empty()) WriteFileAtomically(io.out, js + "\n");
  if (io.json) {
    std::printf("%s\n", js.c_str());
  } else {
    std::printf("%s", sim::SweepTable(r).c_str());
  }
  return 0;
}

RegisterCommand reg("sweep", "largest tolerable push per strategy and direction (Fig. 9)", &RunSweepCommand);

}  // namespace
}  // namespace gaitsynth::tools
