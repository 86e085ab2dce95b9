// Proves that Planner::Tick allocates nothing: every heap allocation of this binary (global operator
// new/delete and the C allocator, which Eigen uses) goes through counters that the test reads.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include <Eigen/Core>

#include "gaitsynth/planner/planner.h"
#include "testing/allocation_counter.h"
#include "runtime/planner/planner_test_util.h"

namespace gaitsynth::planner {
namespace {

using gaitsynth::testing::AllocationsDuring;

TEST(PlannerAllocation, CounterSeesDeliberateAllocations) {
  // negative control: the counter sees operator new, malloc and an Eigen dynamic matrix
  long n = AllocationsDuring([] {
    std::vector<int>* v = new std::vector<int>(100);
    delete v;
  });
  EXPECT_GE(n, 2);
  // volatile: gcc removes a free(malloc(n)) pair, which the ASan build then would not see
  n = AllocationsDuring([] {
    void* volatile p = malloc(64);
    free(p);
  });
  EXPECT_EQ(n, 1);
  n = AllocationsDuring([] {
    Eigen::MatrixXd m = Eigen::MatrixXd::Random(20, 20);
    EXPECT_GT(m.norm(), 0.0);
  });
  EXPECT_GE(n, 1);
}

TEST(PlannerAllocation, TickAllocatesNothingThroughSolvesReplansAndRejections) {
  Planner planner(PlannerOptions(), testing::SyntheticKmp());
  testing::ClosedLoop loop(&planner);
  // warm-up outside the counter (first-touch of anything lazily initialized by the libraries)
  loop.Run(10);
  planner.Reset(0.0);
  testing::ClosedLoop counted(&planner);
  // 12 steps (4200 ticks) with pushes forward and sideways: solves, step switches, swing starts and re-plans
  int kicks = 0;
  auto kick = [&kicks](double t, Eigen::Vector2d* v) {
    if (kicks == 0 && t >= 2.3 - 1e-9) *v += Eigen::Vector2d(0.2, 0.05), ++kicks;
    if (kicks == 1 && t >= 5.0 - 1e-9) *v += Eigen::Vector2d(-0.1, -0.1), ++kicks;
  };
  const long n = AllocationsDuring([&] { counted.Run(12 * 350, kick); });
  EXPECT_EQ(n, 0);
  const PlannerOutput& o = planner.last_output();
  EXPECT_EQ(kicks, 2);
  EXPECT_GE(o.step_index, 10);
  EXPECT_GT(o.num_solves, 12 * 12);
  EXPECT_GT(o.num_replans, 12 + 10);  // swing starts plus re-plans after the pushes
  // rejected inputs and a Reset allocate nothing either
  PlannerInput bad;
  bad.t = o.t + 0.002;
  bad.com_position = Eigen::Vector2d(std::nan(""), 0.0);
  PlannerOutput out;
  const long m = AllocationsDuring([&] {
    for (int k = 0; k < 1000; ++k) planner.Tick(bad, &out);
    planner.Reset(0.0);
  });
  EXPECT_EQ(m, 0);
  // with the sensor-fault policy a NaN CoM is predicted (the stamp repeats: no time advance)
  EXPECT_EQ(out.status, PlannerStatus::kFaultCompensated);
  EXPECT_TRUE(out.faults & kFaultNonFiniteCom);
  // a NaN stamp is rejected
  bad.t = std::nan("");
  const long r = AllocationsDuring([&] {
    for (int k = 0; k < 1000; ++k) planner.Tick(bad, &out);
  });
  EXPECT_EQ(r, 0);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedNonFinite);
}

TEST(PlannerAllocation, TickAllocatesNothingOnTheSensorFaultPaths) {
  Planner planner(PlannerOptions(), testing::SyntheticKmp());
  // every fault path: NaN and implausible CoM (prediction, then degraded), a frozen estimate, CoP outside the
  // foot and NaN, jittered periods, duplicated, backward, gapped and NaN stamps
  Eigen::Vector2d c0, v0;
  double last_stamp = 0.0;
  const double nan = std::nan("");
  // std::function built here: its captures exceed the small-object buffer (a heap allocation outside the count)
  const testing::FaultLoop::Corrupt corrupt = [&](long k, PlannerInput* in) {
    const long j = k % 700;
    if (j >= 100 && j < 250) in->com_position.x() = nan;          // 0.3 s: degraded after 0.2 s
    if (j >= 250 && j < 260) in->com_velocity.y() += 50.0;        // implausible
    if (j == 300) c0 = in->com_position, v0 = in->com_velocity;
    if (j > 300 && j < 340) in->com_position = c0, in->com_velocity = v0;  // frozen
    if (j % 5 == 1) in->cop.x() += 0.4;
    if (j % 11 == 2) in->cop.y() = nan;
    if (j == 400) in->t -= 0.004;  // backwards
    if (j == 450) in->t = last_stamp;  // duplicate
    if (j == 500) in->t += 1.0;    // a single future stamp (rejected)
    if (j == 550) in->t = nan;
    if (std::isfinite(in->t) && in->t >= last_stamp && in->t < last_stamp + 0.5) last_stamp = in->t;
  };
  // jittered periods, and a real 0.3 s gap (re-anchored on the second tick after it)
  const testing::FaultLoop::Period period = [](long k) {
    return k % 700 == 600 ? 0.3 : 0.001 + 0.003 * ((k * 7919) % 1000) / 1000.0;
  };
  testing::FaultLoop warm(&planner);
  warm.Run(1400, corrupt, nullptr, period);
  planner.Reset(0.0);
  testing::FaultLoop counted(&planner);
  const long n = AllocationsDuring([&] { counted.Run(4200, corrupt, nullptr, period); });
  EXPECT_EQ(n, 0);
  const PlannerOutput& o = planner.last_output();
  const std::uint32_t all = (1u << kNumSensorFaults) - 1;
  EXPECT_EQ(o.faults_seen, all);  // every path was taken
  EXPECT_GT(o.num_degraded_ticks, 0);
  EXPECT_GE(o.fault_ticks[9], 12);  // kFaultTimeGap: 6 gaps x (rejected + re-anchored) + 6 future stamps
  EXPECT_GE(o.step_index, 8);
}

}  // namespace
}  // namespace gaitsynth::planner
