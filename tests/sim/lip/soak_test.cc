// The soak of issue 6: one simulated hour of walking with seeded random pushes below half the tolerable force:
// no fall, every push recovered, the footstep tracking error bounded, no allocation after warm-up.
#include "gaitsynth/sim/soak.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "gaitsynth/core/error.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/simulator.h"
#include "gaitsynth/sim/sweep.h"
#include "gaitsynth/sim/synthetic_swing_model.h"
#include "testing/allocation_counter.h"

namespace gaitsynth::sim {
namespace {

using gaitsynth::testing::AllocationsDuring;

const std::string kDir = GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/";

long ResidentKb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * (sysconf(_SC_PAGESIZE) / 1024);
}

class SoakTest : public ::testing::Test {
 protected:
  SoakTest()
      : model_(MakeSyntheticSwingModel()),
        kmp_(model_),
        config_(LoadConfigOrDefault(GAITSYNTH_SOURCE_DIR "/artifacts/config/comanplus.pbtxt", nullptr, nullptr)),
        walk_(LoadScenario(kDir + "sec5a_push_recovery.pbtxt")) {}

  // The tolerable forces of ankle + stepping (the Fig. 9 sweep, 8 directions x 2 onset phases), once per binary.
  const std::vector<double>& Tolerable() {
    static const std::vector<double> forces = [this] {
      SweepOptions o;
      o.strategies = {Strategy::kAnkleStepping};
      o.directions = 8;
      o.phases = 2;
      return TolerableForces(RunSweep(walk_, config_, kmp_, model_.conventions.swing_convention, o),
                             Strategy::kAnkleStepping);
    }();
    return forces;
  }

  SoakOptions Options(double duration) {
    SoakOptions o;
    o.duration_s = duration;
    o.tolerable_force_N = Tolerable();
    return o;
  }

  // ten minutes with every injected sensor fault (seeded)
  SoakOptions FaultSoakOptions() {
    SoakOptions o = Options(600.0);
    o.seed = 2;
    o.faults = SensorFaultModel::FromNames("all", 5);
    return o;
  }

  KmpModel model_;
  Kmp kmp_;
  planner::PlannerOptions config_;
  Scenario walk_;
};

TEST_F(SoakTest, OneHourWithRandomPushesBelowHalfTheTolerableForceNeverFallsAndAllocatesNothing) {
  // the sweep's forces (N, left support, phase 0 / mid-step): 226 forward, 122 backward at phase 0 (README table).
  // The sweep is deterministic: its only numerical error is the bisection's resolution SweepOptions::
  // force_tolerance (2 N), so the values are pinned to that (a larger change is a change of behaviour);
  // measured 225.59 N and 121.58 N (254.88 N and 128.91 N before issue 12's swing bounds)
  const std::vector<double>& f = Tolerable();
  ASSERT_EQ(f.size(), 16u);
  std::printf("tolerable forces: forward %.2f N, backward %.2f N (phase 0)\n", f[0], f[4 * 2]);
  const double resolution = SweepOptions().force_tolerance;
  EXPECT_NEAR(f[0], 225.6, resolution);
  EXPECT_NEAR(f[4 * 2], 121.6, resolution);
  // physically: a forward push is met by lengthening the step to s_x_max = 0.2 m (+0.1 m over the nominal), a
  // backward one by shortening it to s_x_min = -0.05 m (-0.15 m) but from a DCM already moving forward: forward
  // tolerates more; and every direction tolerates a push and stays inside the bisection's bracket
  EXPECT_GT(f[0], f[4 * 2]);
  for (double force : f) {
    EXPECT_GT(force, 0.0);
    EXPECT_LT(force, SweepOptions().max_force);
  }
  Soak soak(walk_, config_, kmp_, model_.conventions.swing_convention, Options(3600.0));
  // warm-up outside the counter: the first minute (first touch of everything the loop uses)
  soak.Advance(60.0);
  const long rss0 = ResidentKb();
  const auto t0 = std::chrono::steady_clock::now();
  const long n = AllocationsDuring([&] { soak.Advance(3600.0); });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long rss1 = ResidentKb();
  const SoakStats& s = soak.stats();
  std::printf("soak 1 h: %ld ticks, %d steps, %d pushes (mean %.1f N, max %.1f N = %.0f %% of tolerable), fell %d, "
              "footstep error max %.4f m, settled %.5f m, recovery max %d steps, %d unrecovered, CoM vs reference "
              "%.4f m, %ld allocations, RSS %ld -> %ld kB, %.2f s wall for the last 59 min\n",
              s.ticks, s.steps, s.pushes, s.mean_push_N, s.max_push_N, 100 * s.max_push_fraction, s.fell,
              s.max_footstep_error, s.max_settled_footstep_error, s.max_recovery_steps, s.unrecovered_pushes,
              s.max_com_error, n, rss0, rss1, wall);
  EXPECT_TRUE(soak.done());
  EXPECT_EQ(n, 0);
  // resident set flat: measured +64 kB over 59 min (page first-touches; no allocation), while a leak of even one
  // byte per tick would add 1.7 MB
  EXPECT_LT(rss1 - rss0, 1024);
  EXPECT_FALSE(s.fell) << s.fall_reason << " at " << s.fall_time;
  EXPECT_EQ(s.ticks, 1800000);
  EXPECT_GT(s.pushes, 450);  // one every 5-8 s (measured 511)
  EXPECT_LE(s.max_push_fraction, 0.5);
  EXPECT_GT(s.max_push_fraction, 0.49);
  // every push back on the plan (2 cm, the recovery rule) within 6 steps; measured at most 3 steps
  EXPECT_EQ(s.unrecovered_pushes, 0);
  EXPECT_LE(s.max_recovery_steps, 6);
  // footstep tracking error (realized foothold vs the plan's, per axis) during a recovery: not a 10x-residual
  // bound but a physical one (a recovery step IS off the plan): at most the largest one-step correction Table V
  // allows (s_x from the nominal 0.1 m to -0.05 m: 0.15 m). Measured 0.100 m: a forward push saturates s_x at
  // its 0.2 m bound, 0.1 m past the nominal, so the bound is reached only if a step leaves the Table V box
  EXPECT_LT(s.max_footstep_error, 0.15);
  // between pushes the footholds are on the plan: measured 1.9e-4 m, bound 10x
  EXPECT_LT(s.max_settled_footstep_error, 2e-3);
  EXPECT_EQ(s.rejected_ticks, 0);
  EXPECT_EQ(s.fault_ticks, 0);
}

// Issue 15: the same hour with the capture-aware QCQP re-solved every tick (qcqp.capture_constraint, planner.
// qcqp_period_s = 2 ms; docs/capture_aware.md), the pushes at up to half the forces today's optimizer tolerates
// (the sweep above): no fall, every push recovered, and the per-tick path allocates nothing in this mode either.
TEST_F(SoakTest, CaptureAwareOneHourNeverFallsAndAllocatesNothing) {
  planner::PlannerOptions o = config_;
  o.qcqp.capture_constraint = true;
  o.planner.qcqp_period_s = 0.002;
  Soak soak(walk_, o, kmp_, model_.conventions.swing_convention, Options(3600.0));
  soak.Advance(60.0);
  const long n = AllocationsDuring([&] { soak.Advance(3600.0); });
  const SoakStats& s = soak.stats();
  std::printf("capture-aware soak 1 h: %d pushes (max %.1f N), fell %d, footstep error max %.4f m, settled %.5f m, "
              "recovery max %d steps, %d unrecovered, %ld allocations\n",
              s.pushes, s.max_push_N, s.fell, s.max_footstep_error, s.max_settled_footstep_error,
              s.max_recovery_steps, s.unrecovered_pushes, n);
  EXPECT_TRUE(soak.done());
  EXPECT_EQ(n, 0);
  EXPECT_FALSE(s.fell) << s.fall_reason << " at " << s.fall_time;
  EXPECT_GT(s.pushes, 450);
  EXPECT_EQ(s.unrecovered_pushes, 0);
  EXPECT_LE(s.max_recovery_steps, 6);
  // the bounds of the test above (physical, and 10x the settled error measured there)
  EXPECT_LT(s.max_footstep_error, 0.15);
  EXPECT_LT(s.max_settled_footstep_error, 2e-3);
}

// ... and with the push anticipation of the planner at Sec. V's 0.05 s (planner.push_anticipation_s = 0.1 s, the
// configuration of docs/capture_aware.md), with every sensor fault injected: the estimate sees NaN bursts, frozen
// samples, CoP outliers and jittered periods; no fall, every push recovered, no allocation.
TEST_F(SoakTest, PushAnticipationTenMinutesWithEverySensorFaultNeverFalls) {
  planner::PlannerOptions o = config_;
  o.qcqp.capture_constraint = true;
  o.planner.push_anticipation_s = 0.1;
  Soak soak(walk_, o, kmp_, model_.conventions.swing_convention, FaultSoakOptions());
  soak.Advance(30.0);
  const long n = AllocationsDuring([&] { soak.Advance(600.0); });
  const SoakStats& s = soak.stats();
  std::printf("anticipation soak 10 min with faults: %d pushes (max %.1f N), fell %d, footstep error %.4f m, recovery "
              "max %d steps, %d unrecovered, %d fault ticks, %ld allocations\n",
              s.pushes, s.max_push_N, s.fell, s.max_footstep_error, s.max_recovery_steps, s.unrecovered_pushes,
              s.fault_ticks, n);
  EXPECT_TRUE(soak.done());
  EXPECT_EQ(n, 0);
  EXPECT_FALSE(s.fell) << s.fall_reason << " at " << s.fall_time;
  EXPECT_GT(s.pushes, 70);
  EXPECT_EQ(s.unrecovered_pushes, 0);
  EXPECT_LT(s.max_footstep_error, 0.15);
  EXPECT_GT(s.injected.nan_ticks, 1000);
}

TEST_F(SoakTest, TenMinutesWithEverySensorFaultAndPushesNeverFalls) {
  Soak soak(walk_, config_, kmp_, model_.conventions.swing_convention, FaultSoakOptions());
  soak.Advance(30.0);
  const long n = AllocationsDuring([&] { soak.Advance(600.0); });
  const SoakStats& s = soak.stats();
  std::printf("soak 10 min with faults: %d pushes, fell %d, footstep error %.4f m (settled %.5f m), recovery max %d "
              "steps, %d fault ticks, %d rejected, %d degraded, %ld NaN / %ld frozen ticks, %ld allocations\n",
              s.pushes, s.fell, s.max_footstep_error, s.max_settled_footstep_error, s.max_recovery_steps,
              s.fault_ticks, s.rejected_ticks, s.degraded_ticks, s.injected.nan_ticks, s.injected.frozen_ticks, n);
  EXPECT_TRUE(soak.done());
  EXPECT_EQ(n, 0);
  EXPECT_FALSE(s.fell);
  EXPECT_GT(s.pushes, 70);
  EXPECT_EQ(s.unrecovered_pushes, 0);
  EXPECT_LT(s.max_footstep_error, 0.15);
  EXPECT_GT(s.injected.nan_ticks, 1000);
  EXPECT_GT(s.injected.frozen_ticks, 1000);
  EXPECT_GT(s.rejected_ticks, 0);
  // the last tick within one jittered period (<= 4 ms) before the last fixed tick at 599.998 s
  EXPECT_GE(s.t, 599.998 - 0.004);
  EXPECT_LE(s.t, 599.998 + 1e-9);
}

TEST_F(SoakTest, PushesAreSeeded) {
  auto run = [&](std::uint64_t seed) {
    SoakOptions o = Options(60.0);
    o.seed = seed;
    Soak soak(walk_, config_, kmp_, model_.conventions.swing_convention, o);
    soak.Advance(60.0);
    return soak.stats();
  };
  const SoakStats a = run(3), b = run(3), c = run(4);
  EXPECT_EQ(a.pushes, b.pushes);
  EXPECT_EQ(a.mean_push_N, b.mean_push_N);
  EXPECT_EQ(a.max_footstep_error, b.max_footstep_error);
  EXPECT_NE(a.mean_push_N, c.mean_push_N);
}

TEST_F(SoakTest, InvalidOptionsNameTheField) {
  SoakOptions o;
  o.tolerable_force_N = {1.0, 2.0};
  try {
    Soak soak(walk_, config_, kmp_, model_.conventions.swing_convention, o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "soak.tolerable_force_N.size = 2 violates == directions * phases");
  }
  o = Options(10.0);
  o.force_fraction_max = 1.5;
  EXPECT_THROW(Soak(walk_, config_, kmp_, model_.conventions.swing_convention, o), Error);
}

}  // namespace
}  // namespace gaitsynth::sim
