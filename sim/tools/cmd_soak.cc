// gaitsynth soak [...]: a long walk with seeded random pushes below the tolerable force (issue 6, sim/soak.h).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "cli_args.h"
#include "command.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/simulator.h"
#include "gaitsynth/sim/soak.h"
#include "gaitsynth/sim/sweep.h"
#include "sim_flags.h"

namespace gaitsynth::tools {
namespace {

const char* kUsage =
    "usage: gaitsynth soak [--duration S] [--seed N] [--fraction-min F] [--fraction-max F] [--faults LIST]\n"
    "                      [--scenario FILE] [--config FILE] [--model FILE|synthetic] [--json] [--out FILE.json]\n"
    "  Walks the scenario's gait (default: the Sec. V.A walking without its pushes) for S simulated seconds\n"
    "  (default 600; 3600 = the issue's hour) at 500 Hz with one random push every 5-8 s: direction (8) and onset\n"
    "  phase (2) uniform, magnitude F_min..F_max (default 0.25..0.5) of the tolerable force of that direction and\n"
    "  phase, measured first by the Fig. 9 sweep (ankle + stepping, survive). Reports falls, pushes, the footstep\n"
    "  tracking error (realized footholds vs the plan), the recovery of every push (2 cm within 6 steps), the wall\n"
    "  time and the resident set sampled every simulated minute. Exit 1 on a fall or an unrecovered push.\n"
    "  --faults LIST     also injects sensor faults (see gaitsynth sim --help)\n";

// Resident set size (kB) from /proc/self/statm, 0 if unavailable.
long ResidentKb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  if (!(in >> pages >> resident)) return 0;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

int RunSoak(int argc, char** argv) {
  SimFlags io;
  io.scenario = "artifacts/scenarios/sec5a_push_recovery.pbtxt";
  std::string faults_arg;
  sim::SoakOptions o;
  o.duration_s = 600.0;
  // the shared flag groups (sim_flags.h), then this command's own flags
  const int exit_code = ParseOptions(argc, argv, "soak", kUsage, [&](const std::string& a, const auto& value) {
    if (io.Parse(a, value)) return true;
    if (a == "--duration") {
      o.duration_s = ParseDouble(a, value());
    } else if (a == "--seed") {
      const int seed = ParseInt(a, value());
      if (seed < 0) throw Error("--seed violates >= 0");
      o.seed = static_cast<std::uint64_t>(seed);
    } else if (a == "--fraction-min") {
      o.force_fraction_min = ParseDouble(a, value());
    } else if (a == "--fraction-max") {
      o.force_fraction_max = ParseDouble(a, value());
    } else if (a == "--faults") {
      faults_arg = value();
    } else {
      return false;
    }
    return true;
  });
  if (exit_code >= 0) return exit_code;
  if (!faults_arg.empty()) o.faults = sim::SensorFaultModel::FromNames(faults_arg, o.seed + 1000);
  const sim::Scenario scenario = sim::LoadScenario(io.scenario);
  const planner::PlannerOptions config = sim::LoadConfigOrDefault(io.config, nullptr, nullptr);
  const sim::ModelSource model = sim::LoadModelSource(sim::DefaultModelName(io.model));
  const Kmp kmp(model.model);

  // the tolerable forces of the controller (Fig. 9 sweep, ankle + stepping), 8 directions x 2 onset phases
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  sim::SweepOptions sweep_options;
  sweep_options.strategies = {sim::Strategy::kAnkleStepping};
  sweep_options.directions = o.directions;
  sweep_options.phases = o.phases;
  const sim::SweepResult sweep =
      sim::RunSweep(scenario, config, kmp, model.model.conventions.swing_convention, sweep_options);
  o.tolerable_force_N = sim::TolerableForces(sweep, sim::Strategy::kAnkleStepping);
  const double sweep_s = std::chrono::duration<double>(Clock::now() - t0).count();

  // the walk, the resident set sampled every simulated minute (after the first)
  sim::Soak soak(scenario, config, kmp, model.model.conventions.swing_convention, o);
  const auto t1 = Clock::now();
  soak.Advance(60.0);
  const long rss_start = ResidentKb();
  long rss_max = rss_start;
  while (!soak.done()) {
    soak.Advance(60.0);
    rss_max = std::max(rss_max, ResidentKb());
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - t1).count();
  const long rss_end = ResidentKb();
  const sim::SoakStats& s = soak.stats();

  char b[2048];
  std::snprintf(b, sizeof(b),
                "{\"duration_s\": %.1f, \"simulated_s\": %.3f, \"ticks\": %ld, \"steps\": %d, \"fell\": %s, "
                "\"fall_time\": %s, \"fall_reason\": \"%s\", \"pushes\": %d, \"mean_push_N\": %.1f, "
                "\"max_push_N\": %.1f, \"max_push_fraction\": %.3f, \"max_footstep_error_m\": %.4f, "
                "\"max_settled_footstep_error_m\": %.5f, \"max_recovery_steps\": %d, \"unrecovered_pushes\": %d, "
                "\"max_com_prediction_error_m\": %.4f, \"fault_ticks\": %d, \"rejected_ticks\": %d, "
                "\"degraded_ticks\": %d, \"faults_seen\": %s, \"sweep_wall_s\": %.2f, \"wall_s\": %.2f, "
                "\"us_per_tick\": %.3f, \"rss_kb_after_1min\": %ld, \"rss_kb_max\": %ld, \"rss_kb_end\": %ld, "
                "\"seed\": %llu}",
                o.duration_s, s.t, s.ticks, s.steps, s.fell ? "true" : "false",
                s.fell ? std::to_string(s.fall_time).c_str() : "null", s.fall_reason, s.pushes, s.mean_push_N,
                s.max_push_N, s.max_push_fraction, s.max_footstep_error, s.max_settled_footstep_error,
                s.max_recovery_steps, s.unrecovered_pushes, s.max_com_error, s.fault_ticks, s.rejected_ticks,
                s.degraded_ticks, sim::FaultNamesJson(s.faults_seen).c_str(), sweep_s, wall_s,
                s.ticks > 0 ? 1e6 * wall_s / s.ticks : 0.0, rss_start, rss_max, rss_end,
                static_cast<unsigned long long>(o.seed));
  const std::string js = b;
  if (!io.out.empty()) WriteFileAtomically(io.out, js + "\n");
  if (io.json) {
    std::printf("%s\n", js.c_str());
  } else {
    std::printf("soak: %.0f s simulated (%ld ticks, %d steps) in %.1f s wall (%.2f us/tick; sweep %.1f s)\n", s.t,
                s.ticks, s.steps, wall_s, s.ticks > 0 ? 1e6 * wall_s / s.ticks : 0.0, sweep_s);
    std::printf("pushes: %d, mean %.1f N, max %.1f N (%.0f %% of the tolerable force)\n", s.pushes, s.mean_push_N,
                s.max_push_N, 100.0 * s.max_push_fraction);
    std::printf("fell: %s%s\n", s.fell ? "YES at t = " : "no", s.fell ? std::to_string(s.fall_time).c_str() : "");
    std::printf("footstep tracking error (realized foothold vs plan, per axis): max %.4f m, settled %.5f m\n",
                s.max_footstep_error, s.max_settled_footstep_error);
    std::printf("recovery: every push within %d steps: %s (max %d steps, %d unrecovered)\n", o.recovery_within_steps,
                s.unrecovered_pushes == 0 ? "yes" : "NO", s.max_recovery_steps, s.unrecovered_pushes);
    std::printf("resident set: %ld kB after 1 min, max %ld kB, end %ld kB\n", rss_start, rss_max, rss_end);
    if (o.faults.enabled()) {
      std::printf("sensor faults: %d ticks reported (%d rejected, %d degraded): %s\n", s.fault_ticks,
                  s.rejected_ticks, s.degraded_ticks, sim::FaultNamesJson(s.faults_seen).c_str());
    }
  }
  return (s.fell || s.unrecovered_pushes > 0) ? 1 : 0;
}

RegisterCommand reg("soak", "long walk with random pushes below the tolerable force (issue 6)", &RunSoak);

}  // namespace
}  // namespace gaitsynth::tools
