// Planner tick time at 500 Hz (issue 5: median <= 5 us, worst <= 100 us over 10^5 ticks), including the
// ticks that re-solve the QCQP and re-adapt the KMP. The loop is closed on the exact LIP with a push
// every 2.8 s (alternating directions) so that re-plans happen throughout; a diverged loop restarts
// on the reference (counted). Counter held_MB: the live heap bytes a planner with its loaded model holds after
// construction (Kmp built from the artifact struct, which is then dropped; issue 5: <= 2 MB at N = 200), from
// tests/testing/live_heap_counter.h.
//   build-*/bench/planner_benchmark --benchmark_repetitions=3
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <memory>
#include <cmath>
#include <vector>

#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/lip/lip_model.h"
#include "gaitsynth/planner/planner.h"
#include "../tests/runtime/kmp/kmp_test_models.h"
#include "../tests/testing/live_heap_counter.h"

namespace {

using gaitsynth::planner::Planner;
using gaitsynth::planner::PlannerInput;
using gaitsynth::planner::PlannerOptions;
using gaitsynth::planner::PlannerOutput;

// The trained model's layout: N reference points, the shipped model's kernel precision (2.67577, chosen by the
// trainer's selection of issue 12; 100 before it), swing on the left foot's line.
gaitsynth::KmpModel BenchModel(int points) {
  gaitsynth::testing::SyntheticOptions o;
  o.points = points;
  o.precision = 2.67577;
  gaitsynth::KmpModel m = gaitsynth::testing::MakeSyntheticModel(o);
  for (Eigen::VectorXd& mean : m.reference.mean) mean(1) += 0.206;
  return m;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t k = static_cast<std::size_t>(q * (v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// Tick times of `planner` closed on the exact LIP over kTicks ticks from its reference: `kick(t, &cdot)` changes the
// CoM velocity before the tick at t (an impulsive push), `force(t, output)` is the external acceleration held over
// the tick after it (given that tick's planner output); a diverged loop restarts on the reference (counted). Sorted into solve / re-plan / re-timing / plain ticks.
struct TickTimes {
  std::vector<double> all, solve, replan, retime, plain;
  int restarts = 0;
  int retime_attempts = 0;  // PlannerOutput::num_retime_attempts at the end (re-timed or not)
};
template <class Kick, class Force>
void RunTicks(Planner& planner, int ticks, Kick kick, Force force, TickTimes* r) {
  planner.Reset(0.0);
  const gaitsynth::planner::ReferenceState ref = planner.ReferenceStateAt(0.0);
  Eigen::Vector2d c = ref.com_position, cdot = ref.com_velocity, cop = ref.cop;
  const double omega = planner.omega();
  *r = TickTimes();
  r->all.reserve(ticks);
  for (int k = 0; k < ticks; ++k) {
    const double t = k * 0.002;
    kick(t, &cdot);
    PlannerInput in;
    in.t = t;
    in.com_position = c;
    in.com_velocity = cdot;
    in.cop = cop;
    PlannerOutput out;
    const auto t0 = std::chrono::steady_clock::now();
    planner.Tick(in, &out);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out);
    const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    r->all.push_back(us);
    if (out.swing_retimed) {
      r->retime.push_back(us);
    } else if (out.swing_replanned) {
      r->replan.push_back(us);
    } else if (out.solved) {
      r->solve.push_back(us);
    } else {
      r->plain.push_back(us);
    }
    if (out.input_rejected) {
      // the closed loop diverged (the QCQP does not recover every push): restart on the reference
      planner.Reset(t + 0.002);
      const gaitsynth::planner::ReferenceState s = planner.ReferenceStateAt(t + 0.002);
      c = s.com_position, cdot = s.com_velocity, cop = s.cop;
      ++r->restarts;
      continue;
    }
    r->retime_attempts = out.num_retime_attempts;
    cop = out.cop_reference;
    const Eigen::Vector2d a = force(t, out);
    for (int i = 0; i < 2; ++i) {
      const gaitsynth::lip::LipAxisState s =
          gaitsynth::lip::PropagateAxisWithForce({c[i], cdot[i]}, cop[i], a[i], omega, 0.002);
      c[i] = s.c;
      cdot[i] = s.cdot;
    }
  }
}

double Worst(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }

void BM_PlannerTick(benchmark::State& state) {
  const int points = static_cast<int>(state.range(0));
  PlannerOptions options;
  options.gait.num_steps = 400;
  const long bytes_before = gaitsynth::testing::LiveHeapBytes();
  std::unique_ptr<gaitsynth::Kmp> kmp_owned;
  {
    const gaitsynth::KmpModel model = BenchModel(points);
    kmp_owned = std::make_unique<gaitsynth::Kmp>(model);
  }
  const gaitsynth::Kmp& kmp = *kmp_owned;
  std::unique_ptr<Planner> planner_owned = std::make_unique<Planner>(options, kmp);
  Planner& planner = *planner_owned;
  const double held_mb = static_cast<double>(gaitsynth::testing::LiveHeapBytes() - bytes_before) / (1024.0 * 1024.0);
  state.counters["kmp_rank"] = kmp.rank();
  TickTimes r;
  for (auto _ : state) {
    int pushes = 0;
    auto kick = [&pushes](double t, Eigen::Vector2d* cdot) {
      if (t >= 2.3 + 2.8 * pushes) {
        const double sign = pushes % 2 == 0 ? 1.0 : -1.0;
        *cdot += Eigen::Vector2d(0.1 * sign, 0.03 * sign);
        ++pushes;
      }
    };
    RunTicks(planner, 100000, kick, [](double, const PlannerOutput&) { return Eigen::Vector2d::Zero().eval(); }, &r);
    state.counters["restarts"] = r.restarts;
  }
  state.counters["held_MB"] = held_mb;
  state.counters["median_us"] = Percentile(r.all, 0.5);
  state.counters["p99_us"] = Percentile(r.all, 0.99);
  state.counters["worst_us"] = Worst(r.all);
  state.counters["solve_median_us"] = Percentile(r.solve, 0.5);
  state.counters["solve_worst_us"] = Worst(r.solve);
  state.counters["replan_median_us"] = Percentile(r.replan, 0.5);
  state.counters["replan_worst_us"] = Worst(r.replan);
  state.counters["plain_median_us"] = Percentile(r.plain, 0.5);
  state.counters["solve_ticks"] = static_cast<double>(r.solve.size());
  state.counters["replan_ticks"] = static_cast<double>(r.replan.size());
}
BENCHMARK(BM_PlannerTick)->Arg(100)->Arg(200)->Iterations(1)->Unit(benchmark::kMillisecond);

// The capture-aware planner with push anticipation and the late re-timing (issue 15, docs/capture_aware.md): a
// 380 N push for 0.1 s toward the swing foot at the apex of every 4th step (the Fig. 9 270 deg / 90 deg apex cells,
// alternating sides), each re-timed; the ticks that re-time (up to retime_candidates extra solves) against the rest.
void BM_PlannerRetimeTick(benchmark::State& state) {
  PlannerOptions options;
  options.gait.num_steps = 400;
  options.qcqp.capture_constraint = true;
  options.planner.push_anticipation_s = 0.1;
  options.planner.retime_on_capture_loss = true;
  const gaitsynth::Kmp kmp(BenchModel(100));
  Planner planner(options, kmp);
  TickTimes r;
  for (auto _ : state) {
    // every 4th step from the 4th, onset at its apex (t_e = 0.35 s of the planner's step), toward the swing foot
    auto force = [&](double, const PlannerOutput& o) {
      if (o.step_index < 3 || o.step_index % 4 != 3 || o.t_e < 0.35 - 1e-9 || o.t_e >= 0.45 - 1e-9) {
        return Eigen::Vector2d::Zero().eval();
      }
      const double side = o.support_leg == gaitsynth::qcqp::SupportLeg::kLeft ? -1.0 : 1.0;
      return Eigen::Vector2d(0.0, side * 380.0 / options.robot.mass).eval();
    };
    RunTicks(planner, 100000, [](double, Eigen::Vector2d*) {}, force, &r);
    state.counters["restarts"] = r.restarts;
  }
  state.counters["median_us"] = Percentile(r.all, 0.5);
  state.counters["p99_us"] = Percentile(r.all, 0.99);
  state.counters["worst_us"] = Worst(r.all);
  state.counters["retime_ticks"] = static_cast<double>(r.retime.size());
  state.counters["retime_attempts"] = r.retime_attempts;
  state.counters["retime_median_us"] = Percentile(r.retime, 0.5);
  state.counters["retime_worst_us"] = Worst(r.retime);
  state.counters["solve_median_us"] = Percentile(r.solve, 0.5);
  state.counters["solve_worst_us"] = Worst(r.solve);
  state.counters["replan_worst_us"] = Worst(r.replan);
}
BENCHMARK(BM_PlannerRetimeTick)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
