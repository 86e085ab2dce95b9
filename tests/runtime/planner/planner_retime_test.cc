// Late re-timing of the swing (issue 15, LoopOptions::retime_on_capture_loss, SwingSafetyOptions::retime_*): a push
// at the swing's apex that the kept touchdown cannot answer lands the foot earlier along a quintic descent within
// the foot's limits; without such a push nothing changes. Closed around an exact LIP with a held force
// (planner_test_util.h RunWithPush).
#include "gaitsynth/planner/planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "runtime/planner/planner_test_util.h"
#include "testing/allocation_counter.h"

namespace gaitsynth::planner {
namespace {

using testing::HeldPush;
using testing::kTickPeriod;
using testing::RunWithPush;
using testing::SyntheticKmp;

// the capture-aware QCQP with push anticipation (docs/capture_aware.md), re-timing on or off
PlannerOptions CaptureAware(bool retime) {
  PlannerOptions o;
  o.qcqp.capture_constraint = true;
  o.planner.push_anticipation_s = 0.1;
  o.planner.retime_on_capture_loss = retime;
  return o;
}

// `force` N for 0.1 s at the apex of the 4th step (t = 2.1 + 0.35 s; left support, Sec. V.A), toward the swing
// foot's side (-y) and `forward` N forward: the Fig. 9 270 deg mid-swing cell for forward = 0
HeldPush MidSwingPush(const PlannerOptions& o, double force, double forward = 0.0) {
  HeldPush p;
  p.first = std::lround(2.45 / kTickPeriod);
  p.last = p.first + std::lround(0.1 / kTickPeriod) - 1;
  p.a = Eigen::Vector2d(forward, -force) / o.robot.mass;
  return p;
}

constexpr long kTicks = 5000;  // 10 s: 14 steps

TEST(PlannerRetime, ApexPushTheKeptTouchdownCannotAnswerLandsEarlierWithinTheFootsLimits) {
  const PlannerOptions o = CaptureAware(true);
  Planner planner(o, SyntheticKmp());
  ASSERT_EQ(planner.plan().SupportLegOf(3), SupportLeg::kLeft);
  std::vector<PlannerOutput> out;
  RunWithPush(&planner, kTicks, MidSwingPush(o, 380.0), &out);
  // once, in the push step, past the apex, within 20 ms of the onset (the anticipation's detection)
  ASSERT_EQ(out.back().num_retimes, 1);
  std::size_t k0 = 0;
  while (!out[k0].swing_retimed) ++k0;
  EXPECT_EQ(out[k0].step_index, 3);
  EXPECT_GE(out[k0 - 1].swing_phase, o.swing.via_phase);  // the KMP's phase, the tick before
  EXPECT_LE(out[k0].t, 2.45 + 0.02);
  const double kept_touchdown = 0.9 * out[k0 - 1].step.T;  // (1 + f)/2 T of the step before
  std::size_t k1 = k0;
  while (out[k1].swing_state == SwingState::kSwinging) ++k1;
  const double touchdown = out[k1].t_e;
  std::printf("re-timed at t_e = %.3f s (phase %.3f): touchdown %.3f s instead of %.3f s, step %.3f s\n",
              out[k0].t_e, out[k0].swing_phase, touchdown, kept_touchdown, out[k1].step.T);
  EXPECT_LT(touchdown, kept_touchdown - 0.05);
  // the descent: continuous with the KMP's swing, above the floor, within Table V's swing velocity limits at every
  // tick and the acceleration limit (a velocity difference over a tick is the acceleration somewhere in it)
  const SwingSafetyOptions s;
  const qcqp::QcqpOptions& q = o.qcqp;
  double peak_a = 0.0, peak_vx = 0.0, peak_vy = 0.0;
  for (std::size_t k = k0; k < k1; ++k) {
    const PlannerOutput& a = out[k];
    EXPECT_TRUE(a.swing_descending) << k;
    EXPECT_GE(a.swing_foot_position.z(), 0.0) << k;
    EXPECT_FALSE(a.swing_ground_clamped) << k;
    EXPECT_GE(a.swing_foot_velocity.x(), q.sdot_x_min - 1e-12) << k;
    EXPECT_LE(a.swing_foot_velocity.x(), q.sdot_x_max + 1e-12) << k;
    // left support: the right foot's lateral speed within [-sdot_y_max, -sdot_y_min]
    EXPECT_GE(a.swing_foot_velocity.y(), -q.sdot_y_max - 1e-12) << k;
    EXPECT_LE(a.swing_foot_velocity.y(), -q.sdot_y_min + 1e-12) << k;
    peak_vx = std::max(peak_vx, std::fabs(a.swing_foot_velocity.x()));
    peak_vy = std::max(peak_vy, std::fabs(a.swing_foot_velocity.y()));
    const Eigen::Vector3d acc = (out[k + 1].swing_foot_velocity - a.swing_foot_velocity) / kTickPeriod;
    if (k + 1 < k1) {
      EXPECT_LE(acc.cwiseAbs().maxCoeff(), s.retime_max_acceleration + 1e-9) << k;
    }
    peak_a = std::max(peak_a, acc.cwiseAbs().maxCoeff());
    // the landing is committed: the same point every tick until touchdown
    EXPECT_EQ(a.next_footstep, out[k0].next_footstep) << k;
    EXPECT_TRUE(a.swing_committed) << k;
  }
  std::printf("descent: peak |v_x| %.3f, |v_y| %.3f m/s, peak |a| %.1f m/s^2\n", peak_vx, peak_vy, peak_a);
  // no jump where the descent takes over: the step from the last KMP tick is what its velocity covers in one tick
  const Eigen::Vector3d jump = out[k0].swing_foot_position - out[k0 - 1].swing_foot_position;
  // (Taylor: within half the acceleration limit times the tick squared)
  EXPECT_LT((jump - kTickPeriod * out[k0 - 1].swing_foot_velocity).norm(),
            0.5 * s.retime_max_acceleration * kTickPeriod * kTickPeriod);
  // at touchdown the foot is at the committed landing at rest
  const PlannerOutput& last = out[k1 - 1];
  EXPECT_LT((last.swing_foot_position.head<2>() - out[k0].next_footstep).norm(), 1e-4);
  EXPECT_LT(last.swing_foot_position.z(), 1e-5);
  EXPECT_LT(last.swing_foot_velocity.norm(), 0.01);
  // ... and becomes the support there at the step's end (T >= the touchdown)
  std::size_t k2 = k1;
  while (out[k2].step_index == 3) ++k2;
  EXPECT_GE(out[k2].t - out[k2 - 1].step_start_time, touchdown - 1e-9);
  EXPECT_EQ(out[k2].support_foot, out[k0].next_footstep);
  EXPECT_EQ(out.back().num_ground_clamps, 0);
  // recovered in the QCQP's own terms: from the second step after the push on, every solve's touchdown DCM is in
  // the next foot's capture region, and the walk is back on its reference width at the end
  for (const PlannerOutput& a : out) {
    if (a.step_index >= 5 && a.solved) {
      EXPECT_EQ(a.qcqp_summary.capture_violation, 0.0) << a.t;
    }
  }
  EXPECT_NEAR(std::fabs(out.back().step.s_y), 0.206, 1e-3);
}

TEST(PlannerRetime, WithoutItTheSamePushLeavesTheCaptureRegion) {
  // the kept touchdown: the violation persists into the next step (a fall in the simulators' terms)
  const PlannerOptions o = CaptureAware(false);
  Planner planner(o, SyntheticKmp());
  std::vector<PlannerOutput> out;
  RunWithPush(&planner, 1700, MidSwingPush(o, 380.0), &out);
  EXPECT_EQ(out.back().num_retimes, 0);
  double violation_next_step = 0.0;
  for (const PlannerOutput& a : out) {
    EXPECT_FALSE(a.swing_descending);
    if (a.step_index == 4 && a.solved) violation_next_step = std::max(violation_next_step, a.qcqp_summary.capture_violation);
  }
  std::printf("kept touchdown: largest capture violation in the next step %.3f m\n", violation_next_step);
  EXPECT_GT(violation_next_step, 0.01);
}

TEST(PlannerRetime, WithoutACaptureLossTheOutputsAreBitwiseThoseWithoutIt) {
  // no push, and a push the kept touchdown answers (100 N): re-timing never fires and changes nothing
  for (double force : {0.0, 100.0}) {
    const PlannerOptions on = CaptureAware(true), off = CaptureAware(false);
    Planner a(on, SyntheticKmp()), b(off, SyntheticKmp());
    std::vector<PlannerOutput> ra, rb;
    RunWithPush(&a, kTicks, MidSwingPush(on, force), &ra);
    RunWithPush(&b, kTicks, MidSwingPush(off, force), &rb);
    ASSERT_EQ(ra.size(), rb.size());
    EXPECT_EQ(ra.back().num_retimes, 0) << force;
    for (std::size_t k = 0; k < ra.size(); ++k) {
      ASSERT_EQ(std::memcmp(&ra[k].cop_reference, &rb[k].cop_reference, sizeof(Eigen::Vector2d)), 0) << k;
      ASSERT_EQ(std::memcmp(&ra[k].swing_foot_position, &rb[k].swing_foot_position, sizeof(Eigen::Vector3d)), 0) << k;
      ASSERT_EQ(ra[k].step.T, rb[k].step.T) << k;
      ASSERT_EQ(ra[k].next_footstep, rb[k].next_footstep) << k;
    }
  }
}

TEST(PlannerRetime, TickAllocatesNothingThroughARetiming) {
  const PlannerOptions o = CaptureAware(true);
  Planner planner(o, SyntheticKmp());
  RunWithPush(&planner, 10, HeldPush(), nullptr);  // warm-up outside the counter
  planner.Reset(0.0);
  const long n = testing::AllocationsDuring([&] { RunWithPush(&planner, 2000, MidSwingPush(o, 380.0), nullptr); });
  EXPECT_EQ(n, 0);
  EXPECT_EQ(planner.last_output().num_retimes, 1);
}

TEST(PlannerRetime, OptionNeedsTheCaptureAwareQcqp) {
  PlannerOptions o;
  o.planner.retime_on_capture_loss = true;
  std::string error;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_NE(error.find("planner.retime_on_capture_loss"), std::string::npos) << error;
  EXPECT_NE(error.find("qcqp.capture_constraint"), std::string::npos) << error;
  o.qcqp.capture_constraint = true;
  EXPECT_TRUE(o.Validate(&error)) << error;
}

}  // namespace
}  // namespace gaitsynth::planner
