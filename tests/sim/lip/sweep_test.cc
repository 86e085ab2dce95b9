#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/sweep.h"
#include "gaitsynth/sim/synthetic_swing_model.h"

namespace gaitsynth::sim {
namespace {

TEST(Sweep, StrategiesAreBoundsOfTheSameQcqp) {
  const planner::PlannerOptions o;
  const StepSpec nominal;
  const auto ankle = ApplyStrategy(o, Strategy::kAnkle, nominal);
  EXPECT_NEAR(ankle.qcqp.s_x_max - ankle.qcqp.s_x_min, 2e-4, 1e-12);
  EXPECT_NEAR(ankle.qcqp.T_max - ankle.qcqp.T_min, 2e-3, 1e-12);
  EXPECT_DOUBLE_EQ(ankle.qcqp.p_x_max, o.qcqp.p_x_max);
  const auto stepping = ApplyStrategy(o, Strategy::kStepping, nominal);
  EXPECT_NEAR(stepping.qcqp.p_x_max - stepping.qcqp.p_x_min, 2e-4, 1e-12);
  EXPECT_DOUBLE_EQ(stepping.qcqp.s_x_max, o.qcqp.s_x_max);
  const auto both = ApplyStrategy(o, Strategy::kAnkleStepping, nominal);
  EXPECT_DOUBLE_EQ(both.qcqp.s_x_max, o.qcqp.s_x_max);
  EXPECT_DOUBLE_EQ(both.qcqp.p_x_max, o.qcqp.p_x_max);
  Strategy s;
  EXPECT_TRUE(StrategyFromName("ankle_stepping", &s));
  EXPECT_EQ(s, Strategy::kAnkleStepping);
  EXPECT_FALSE(StrategyFromName("hip", &s));
}

TEST(Sweep, AnkleAndSteppingToleratesAtLeastEachSingleStrategyAndClearlyMoreForward) {
  const KmpModel model = MakeSyntheticSwingModel();
  const Kmp kmp(model);
  const planner::PlannerOptions config =
      LoadConfigOrDefault(GAITSYNTH_SOURCE_DIR "/artifacts/config/comanplus.pbtxt", nullptr, nullptr);
  const Scenario base = LoadScenario(GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/sec5a_push_recovery.pbtxt");
  SweepOptions o;
  o.directions = 8;
  o.phases = 1;
  o.force_tolerance = 2.0;
  const SweepResult r = RunSweep(base, config, kmp, model.conventions.swing_convention, o);
  ASSERT_EQ(r.points.size(), 3u * 8u);
  for (int d = 0; d < o.directions; ++d) {
    const double both = r.MaxForce(Strategy::kAnkleStepping, d);
    // each bisection ends within force_tolerance of its boundary, so two of them differ by up to 2x that
    EXPECT_GE(both, r.MaxForce(Strategy::kAnkle, d) - 2 * o.force_tolerance) << d;
    EXPECT_GE(both, r.MaxForce(Strategy::kStepping, d) - 2 * o.force_tolerance) << d;
    EXPECT_GT(both, 0.0) << d;
  }
  // forward (0 deg), phase 0: measured 254.9 N with both vs 147.9 N ankle only and 92.3 N stepping only
  EXPECT_GT(r.MaxForce(Strategy::kAnkleStepping, 0), 1.1 * r.MaxForce(Strategy::kAnkle, 0));
  EXPECT_GT(r.MaxForce(Strategy::kAnkleStepping, 0), r.MaxForce(Strategy::kStepping, 0) + 50.0);
  // stepping only tolerates a meaningful push in every direction (measured at phase 0, N, 0..315 deg:
  // 92.3 45.4 41.0 51.3 57.1 82.0 80.6 114.3; before the DCM coupling tracked the plan's DCM with a preview
  // 2..23 N): the bounds are about half of the measured minimum and forward value
  for (int d = 0; d < o.directions; ++d) EXPECT_GT(r.MaxForce(Strategy::kStepping, d), 20.0) << d;
  EXPECT_GT(r.MaxForce(Strategy::kStepping, 0), 45.0);
  EXPECT_GT(r.runs, 3 * 8 * 5);
  EXPECT_NE(SweepJson(r).find("\"max_force_N\""), std::string::npos);
  // issue 15: each cell's capturability bound (any controller within the strategy's bounds, from the reference)
  // is above what this controller tolerates, up to the bisection's tolerance
  for (const SweepPoint& p : r.points) {
    EXPECT_GT(p.bound_N, 0.0) << ToString(p.strategy) << " " << p.direction;
    EXPECT_LE(p.max_force_N, p.bound_N + o.force_tolerance) << ToString(p.strategy) << " " << p.direction;
  }
  for (Strategy st : o.strategies) {
    EXPECT_GT(r.WorstRatio(st), 0.0);
    EXPECT_LE(r.WorstRatio(st), r.MedianRatio(st));
    EXPECT_LE(r.MedianRatio(st), 1.0 + o.force_tolerance / 100.0);
  }
  EXPECT_NE(SweepJson(r).find("\"ratios\""), std::string::npos);
  EXPECT_NE(SweepTable(r).find("median ratio"), std::string::npos);
}

// Why the old criterion made stepping only look helpless: with the CoP pinned the robot survives a 40 N forward
// push but walks on in a foothold oscillation of about +-0.1 m around the reference instead of returning to it.
// With the CoP pinned the step-to-step loop must still settle back on the plan: the DCM coupling tracks
// the plan's absolute DCM with a one-step preview (qcqp_problem.h). Before that (b_ref from eq. (9)'s
// corrected s_ref, no preview) a 40 N push left the footholds 0.126 m off the plan, oscillating.
TEST(Sweep, SteppingOnlyReturnsToTheFootstepsAfterAForwardPush) {
  const KmpModel model = MakeSyntheticSwingModel();
  const Kmp kmp(model);
  const planner::PlannerOptions config =
      LoadConfigOrDefault(GAITSYNTH_SOURCE_DIR "/artifacts/config/comanplus.pbtxt", nullptr, nullptr);
  const Scenario base = LoadScenario(GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/sec5a_push_recovery.pbtxt");
  SweepOptions o;
  auto sim = MakeSweepSimulator(base, config, kmp, model.conventions.swing_convention, o, Strategy::kStepping, false);
  // the strategy's own bounds define the fall: the recoverable region with the CoP pinned is narrower
  EXPECT_NEAR(sim->capturability().bounds().p_x_max - sim->capturability().bounds().p_x_min, 2e-4, 1e-12);
  const Scenario sc = SweepScenario(base, o, 0.0, SweepOnset(base, o, 0));
  ASSERT_EQ(sc.pushes.size(), 1u);
  EXPECT_NEAR(sc.pushes[0].force_x, 1.0, 1e-12);
  EXPECT_NEAR(sc.pushes[0].onset, 2.1, 1e-12);
  EXPECT_NEAR(sc.duration, 2.1 + 11 * 0.7, 1e-9);
  const SimResult run = sim->Run(sc, 40.0);
  std::string note;
  o.criterion = SweepCriterion::kSurvive;
  EXPECT_TRUE(Tolerated(sc, run, sim->reference_run(), o, &note)) << note;
  o.criterion = SweepCriterion::kRecover;
  EXPECT_TRUE(Tolerated(sc, run, sim->reference_run(), o, &note)) << note;
  EXPECT_FALSE(run.fell);
  // measured: back on the plan (2 cm) from step index 6, two steps after the push; the last footholds within
  // 1 cm of the un-pushed run's
  const SimResult& ref = sim->reference_run();
  const std::size_t n = std::min(run.steps.size(), ref.steps.size());
  ASSERT_GE(n, 10u);
  double first = 0.0, last = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double e = std::abs(run.steps[k].landing_x - ref.steps[k].landing_x);
    if (k < 6) first = std::max(first, e);
    if (k + 3 >= n) last = std::max(last, e);
  }
  EXPECT_GT(first, 0.05);  // the push does move the footholds (s_x to its 0.2 m bound)
  EXPECT_LT(last, 0.02);
  // a far larger push is not survived (measured: 200 N falls at 2.156 s)
  o.criterion = SweepCriterion::kSurvive;
  const SimResult big = sim->Run(sc, 200.0);
  EXPECT_TRUE(big.fell);
  EXPECT_FALSE(Tolerated(sc, big, sim->reference_run(), o, nullptr));
}

// Issue 15: the Fig. 9 cells (ankle + stepping, 8 directions x 2 onsets) as ratios of the tolerated push to the
// cell's capturability bound, today's optimizer (Sec. V's 0.05 s) against the capture-aware mode every tick. The
// issue's targets (median >= 0.95, worst >= 0.85) are not met; this pins what is (docs/capture_aware.md), to the
// bisection's resolution (2 N against bounds of 142 N and more: 0.015 in a ratio).
// The Fig. 9 cells of issue 15 (ankle + stepping, 8 directions x 2 onsets of the 4th step of Sec. V.A's walk) on the
// synthetic swing model, for a configuration derived from the shipped one.
struct Fig9Cells {
  KmpModel model = MakeSyntheticSwingModel();
  Kmp kmp{model};
  planner::PlannerOptions today =
      LoadConfigOrDefault(GAITSYNTH_SOURCE_DIR "/artifacts/config/comanplus.pbtxt", nullptr, nullptr);
  Scenario base = LoadScenario(GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/sec5a_push_recovery.pbtxt");
  SweepOptions o = [] {
    SweepOptions so;
    so.strategies = {Strategy::kAnkleStepping};
    so.directions = 8;
    so.phases = 2;
    return so;
  }();
  SweepResult Run(const planner::PlannerOptions& config) const {
    return RunSweep(base, config, kmp, model.conventions.swing_convention, o);
  }
  // the shipped config with the capture-aware QCQP every qcqp_period_s, push anticipation h (0: off) and the late
  // re-timing of the swing (docs/capture_aware.md)
  planner::PlannerOptions CaptureAware(double qcqp_period_s, double h, bool retime) const {
    planner::PlannerOptions c = today;
    c.qcqp.capture_constraint = true;
    c.planner.qcqp_period_s = qcqp_period_s;
    c.planner.push_anticipation_s = h;
    c.planner.retime_on_capture_loss = retime;
    return c;
  }
};

TEST(Sweep, CaptureAwareModeEveryTickRaisesTheRatiosToTheCapturabilityBound) {
  const Fig9Cells cells;
  const SweepOptions& o = cells.o;
  const SweepResult a = cells.Run(cells.today);
  const SweepResult b = cells.Run(cells.CaptureAware(0.002, 0.0, false));
  ASSERT_EQ(a.points.size(), 16u);
  ASSERT_EQ(b.points.size(), 16u);
  const Strategy s = Strategy::kAnkleStepping;
  std::printf("ratio tolerated / bound: today median %.3f worst %.3f; capture-aware every tick median %.3f worst %.3f\n",
              a.MedianRatio(s), a.WorstRatio(s), b.MedianRatio(s), b.WorstRatio(s));
  // the same pushes, the same bounds (the capture mode changes neither)
  for (std::size_t k = 0; k < a.points.size(); ++k) EXPECT_EQ(a.points[k].bound_N, b.points[k].bound_N) << k;
  // measured 0.819 / 0.558 and 0.900 / 0.588
  EXPECT_NEAR(a.MedianRatio(s), 0.819, 0.015);
  EXPECT_NEAR(a.WorstRatio(s), 0.558, 0.015);
  EXPECT_NEAR(b.MedianRatio(s), 0.900, 0.015);
  EXPECT_NEAR(b.WorstRatio(s), 0.588, 0.015);
  EXPECT_GT(b.MedianRatio(s), a.MedianRatio(s) + 0.05);
  // no cell worse than today's by more than the resolution
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    EXPECT_GE(b.points[k].max_force_N, a.points[k].max_force_N - o.force_tolerance) << k;
  }
}

// The same cells with the planner's push anticipation at Sec. V's 0.05 s (planner.push_anticipation_s = 0.1 s) and
// the capture mode: the median target (>= 0.95) is met; the worst cells stay the mid-swing onsets that the kept
// touchdown of issue 12 limits (docs/capture_aware.md), below the 0.85 target (the late re-timing below lifts them).
TEST(Sweep, PushAnticipationRaisesTheMedianRatioAboveTheTarget) {
  const Fig9Cells cells;
  const SweepOptions& o = cells.o;
  const SweepResult a = cells.Run(cells.today);
  const SweepResult b = cells.Run(cells.CaptureAware(0.05, 0.1, false));
  ASSERT_EQ(b.points.size(), 16u);
  const Strategy s = Strategy::kAnkleStepping;
  std::printf("ratio tolerated / bound, capture-aware + anticipation at 0.05 s: median %.3f worst %.3f\n",
              b.MedianRatio(s), b.WorstRatio(s));
  EXPECT_GE(b.MedianRatio(s), 0.95);
  EXPECT_LT(b.MedianRatio(s), 1.0);
  for (std::size_t k = 0; k < b.points.size(); ++k) {
    EXPECT_LE(b.points[k].max_force_N, b.points[k].bound_N + o.force_tolerance) << k;  // no controller beats it
    EXPECT_GE(b.points[k].max_force_N, a.points[k].max_force_N - o.force_tolerance) << k;
  }
}

// ... and with the late re-timing of the swing (planner.retime_on_capture_loss): the apex cells that the kept
// touchdown limited rise (270 deg 0.595 -> 0.988, 315 deg 0.595 -> 0.916, 180/225 deg 0.86/0.84 -> 0.99, 0 deg
// 0.710 -> 0.866), no cell falls: both Fig. 9 targets (median >= 0.95, worst cell >= 0.85) are met. The worst cell is
// the forward push at the apex (0 deg), where the foot's speed limits the landing (docs/capture_aware.md)
TEST(Sweep, LateRetimingRaisesTheApexCellsTheKeptTouchdownLimited) {
  const Fig9Cells cells;
  const SweepOptions& o = cells.o;
  const SweepResult a = cells.Run(cells.CaptureAware(0.05, 0.1, false));
  const SweepResult b = cells.Run(cells.CaptureAware(0.05, 0.1, true));
  ASSERT_EQ(b.points.size(), 16u);
  const Strategy s = Strategy::kAnkleStepping;
  std::printf("ratio tolerated / bound, + late re-timing: median %.3f worst %.3f (without: %.3f / %.3f)\n",
              b.MedianRatio(s), b.WorstRatio(s), a.MedianRatio(s), a.WorstRatio(s));
  // the targets; measured 0.985 / 0.866 (0 deg at the apex), from 0.977 / 0.595
  EXPECT_GE(b.MedianRatio(s), 0.95);
  EXPECT_GE(b.WorstRatio(s), 0.85);
  EXPECT_GT(b.WorstRatio(s), a.WorstRatio(s) + 0.25);
  for (std::size_t k = 0; k < b.points.size(); ++k) {
    EXPECT_LE(b.points[k].max_force_N, b.points[k].bound_N + o.force_tolerance) << k;
    EXPECT_GE(b.points[k].max_force_N, a.points[k].max_force_N - o.force_tolerance) << k;
  }
  // the apex cells (phase 1 of 2) the kept touchdown limited: 180, 225, 270, 315 deg (points direction * 2 + 1)
  for (int d : {4, 5, 6, 7}) {
    EXPECT_GE(b.points[2 * d + 1].ratio(), 0.9) << b.points[2 * d + 1].angle_deg;
    EXPECT_LT(a.points[2 * d + 1].ratio(), 0.87) << a.points[2 * d + 1].angle_deg;
  }
}

}  // namespace
}  // namespace gaitsynth::sim
