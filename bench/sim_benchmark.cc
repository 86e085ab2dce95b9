// Simulator and sweep throughput (issue 5: "Sweep: uses all cores; report points per second").
#include <benchmark/benchmark.h>

#include "gaitsynth/sim/capturability.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/simulator.h"
#include "gaitsynth/sim/sweep.h"
#include "gaitsynth/sim/synthetic_swing_model.h"

namespace {

using namespace gaitsynth;

struct Setup {
  KmpModel model = sim::MakeSyntheticSwingModel();
  Kmp kmp{model};
  planner::PlannerOptions config =
      sim::LoadConfigOrDefault(GAITSYNTH_SOURCE_DIR "/artifacts/config/comanplus.pbtxt", nullptr, nullptr);
  sim::Scenario scenario = sim::LoadScenario(GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/sec5a_push_recovery.pbtxt");
};

Setup& S() {
  static Setup s;
  return s;
}

// One 10 s Sec. V.A run at push scale 0.3 (5000 planner ticks + exact LIP propagation), without recording.
void BM_SimRunSec5a(benchmark::State& state) {
  const auto o = sim::OptionsForScenario(S().config, S().scenario);
  sim::SimulatorOptions so;
  so.record = state.range(0) != 0;
  sim::Simulator simulator(o, o, S().kmp, S().model.conventions.swing_convention, so);
  long ticks = 0;
  for (auto _ : state) {
    const sim::SimResult r = simulator.RunOnce(S().scenario, 0.3, so.record);
    ticks += static_cast<long>(r.end_time / r.tick) + 1;
    benchmark::DoNotOptimize(r.steps.size());
  }
  state.counters["ticks/s"] = benchmark::Counter(static_cast<double>(ticks), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimRunSec5a)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The per-tick fall test: the recoverable region at the current elapsed time.
void BM_RecoverableAt(benchmark::State& state) {
  const sim::CapturabilityAnalysis a{sim::CapturabilityBounds{}};
  double t_e = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(a.RecoverableAt(sim::DcmAxis::kLateral, t_e));
    t_e = t_e > 1.0 ? 0.0 : t_e + 0.002;
  }
}
BENCHMARK(BM_RecoverableAt);

// A small Fig. 9 sweep on all cores: sweep points (bisections) per second.
void BM_Sweep(benchmark::State& state) {
  sim::SweepOptions o;
  o.directions = 8;
  o.phases = 1;
  o.threads = static_cast<int>(state.range(0));
  double points = 0, runs = 0;
  for (auto _ : state) {
    const sim::SweepResult r = sim::RunSweep(S().scenario, S().config, S().kmp, S().model.conventions.swing_convention, o);
    points += r.points.size();
    runs += r.runs;
  }
  state.counters["points/s"] = benchmark::Counter(points, benchmark::Counter::kIsRate);
  state.counters["runs/s"] = benchmark::Counter(runs, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sweep)->Arg(1)->Arg(0)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// Issue 15's report: for today's optimizer and the capture-aware mode (qcqp.capture_constraint), each with the QCQP
// every 0.05 s (Sec. V) and every tick, the Sec. V.A largest recoverable push scale (bisection 0.005, bound 0.740)
// and the Fig. 9 ankle + stepping sweep (8 directions x 2 onsets) as ratios tolerated / capturability bound per cell:
// counters max_push_scale, median_ratio, worst_ratio (docs/capture_aware.md). Arg: bit 0 capture, bit 1 every tick,
// bit 2 the planner's push anticipation (planner.push_anticipation_s = 0.1 s), bit 3 the late re-timing of the swing
// (planner.retime_on_capture_loss; with the capture mode only: args 9, 11, 13, 15).
void BM_CaptureAwareReport(benchmark::State& state) {
  planner::PlannerOptions config = S().config;
  config.qcqp.capture_constraint = (state.range(0) & 1) != 0;
  config.planner.qcqp_period_s = (state.range(0) & 2) != 0 ? 0.002 : 0.05;
  config.planner.push_anticipation_s = (state.range(0) & 4) != 0 ? 0.1 : 0.0;
  config.planner.retime_on_capture_loss = (state.range(0) & 8) != 0;
  sim::SweepOptions o;
  o.strategies = {sim::Strategy::kAnkleStepping};
  o.directions = 8;
  o.phases = 2;
  double scale = 0.0, median = 0.0, worst = 0.0;
  for (auto _ : state) {
    const auto so = sim::OptionsForScenario(config, S().scenario);
    sim::Simulator simulator(so, so, S().kmp, S().model.conventions.swing_convention);
    scale = simulator.MaxPushScale(S().scenario, 0.005);
    const sim::SweepResult r = sim::RunSweep(S().scenario, config, S().kmp, S().model.conventions.swing_convention, o);
    median = r.MedianRatio(sim::Strategy::kAnkleStepping);
    worst = r.WorstRatio(sim::Strategy::kAnkleStepping);
  }
  state.counters["max_push_scale"] = scale;
  state.counters["median_ratio"] = median;
  state.counters["worst_ratio"] = worst;
}
BENCHMARK(BM_CaptureAwareReport)
    ->DenseRange(0, 7)
    ->Arg(9)
    ->Arg(11)
    ->Arg(13)
    ->Arg(15)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
