#include "gaitsynth/planner/planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "gaitsynth/core/error.h"
#include "runtime/planner/planner_test_util.h"

namespace gaitsynth::planner {
namespace {

using testing::ClosedLoop;
using testing::kTickPeriod;
using testing::LoopRecord;
using testing::SyntheticKmp;

constexpr int kTicksPerStep = 350;  // 0.7 s at 500 Hz

std::vector<LoopRecord> RunLoop(const PlannerOptions& options, int ticks,
                                const std::function<void(double, Eigen::Vector2d*)>& kick = nullptr) {
  Planner planner(options, SyntheticKmp());
  ClosedLoop loop(&planner);
  std::vector<LoopRecord> records;
  loop.Run(ticks, kick, &records);
  return records;
}

// An impulsive push: the CoM velocity changes by dv at the first tick at or after t_push.
std::function<void(double, Eigen::Vector2d*)> Kick(double t_push, Eigen::Vector2d dv) {
  auto done = std::make_shared<bool>(false);
  return [=](double t, Eigen::Vector2d* v) {
    if (!*done && t >= t_push - 1e-9) {
      *v += dv;
      *done = true;
    }
  };
}

bool AllFinite(const PlannerOutput& o) {
  const double scalars[] = {o.t, o.t_e, o.step_start_time, o.step.s_x, o.step.s_y, o.step.T, o.step.p_x, o.step.p_y,
                            o.step.t_ch, o.step.t_sh, o.swing_phase, o.qcqp_summary.cost};
  for (double v : scalars) {
    if (!std::isfinite(v)) return false;
  }
  return o.cop_reference.allFinite() && o.com_position_reference.allFinite() && o.com_velocity_reference.allFinite() &&
         o.previous_footstep.allFinite() && o.support_foot.allFinite() && o.next_footstep.allFinite() &&
         o.next_footstep_reference.allFinite() && o.swing_foot_position.allFinite() &&
         o.swing_foot_velocity.allFinite();
}

TEST(PlannerClosedLoop, UnperturbedLoopTracksReferenceFootstepsAndTiming) {
  Planner planner(PlannerOptions(), SyntheticKmp());
  ClosedLoop loop(&planner);
  std::vector<LoopRecord> records;
  loop.Run(12 * kTicksPerStep + 10, nullptr, &records);
  double worst_step = 0.0, worst_T = 0.0, worst_p = 0.0, worst_com = 0.0, worst_switch = 0.0;
  int switches = 0;
  for (const LoopRecord& r : records) {
    const PlannerOutput& o = r.output;
    ASSERT_EQ(o.status, PlannerStatus::kOk);
    if (o.solved) {
      EXPECT_TRUE(o.qcqp_summary.usable);
      worst_step = std::max(worst_step, (o.next_footstep - o.next_footstep_reference).cwiseAbs().maxCoeff());
      worst_T = std::max(worst_T, std::abs(o.step.T - 0.7));
      worst_p = std::max(worst_p, std::max(std::abs(o.step.p_x), std::abs(o.step.p_y)));
    }
    const ReferenceState ref = planner.ReferenceStateAt(r.input.t);
    if (o.step_switched) {
      ++switches;
      // the switch happens at the reference time (the tick clock k * 2 ms rounds by ~1e-15 s)
      const ReferenceState next = planner.ReferenceStateAt(r.input.t + 1e-6);
      worst_switch = std::max(worst_switch, std::abs(r.input.t - next.step_start));
      EXPECT_EQ(o.step_index, next.step);
    }
    if (ref.t_e > 0.004 && ref.t_e < 0.696) {
      worst_com = std::max(worst_com, (r.input.com_position - ref.com_position).cwiseAbs().maxCoeff());
      EXPECT_EQ(o.step_index, ref.step);
      EXPECT_EQ(o.support_leg, ref.support_leg);
      EXPECT_LT((o.support_foot - ref.support_foot).cwiseAbs().maxCoeff(), 1e-9);
    }
  }
  std::printf("unperturbed: step %.3g m, T %.3g s, p %.3g m, com %.3g m, switch %.3g s\n", worst_step, worst_T, worst_p,
              worst_com, worst_switch);
  EXPECT_EQ(switches, 12);
  // measured: footsteps 4.5e-14 m, T 7.2e-13 s, CoP 1.1e-12 m, CoM 2.9e-13 m, switch 8.9e-16 s: the
  // reference is a fixed point of planner + exact LIP (rounding grows with sigma_b = 100 sigma_s); ~10x
  EXPECT_LT(worst_step, 5e-13);
  EXPECT_LT(worst_T, 8e-12);
  EXPECT_LT(worst_p, 1.2e-11);
  EXPECT_LT(worst_com, 3e-12);
  EXPECT_LT(worst_switch, 1e-13);
}

TEST(PlannerClosedLoop, SwingStartsAtPreviousFootstepPassesViaPointAndLandsAtRest) {
  const PlannerOptions options;
  const std::vector<LoopRecord> records = RunLoop(options, 8 * kTicksPerStep);
  double worst_start = 0, worst_via = 0, worst_via_v = 0, worst_end = 0, worst_end_v = 0, worst_touch = 0;
  int lift_offs = 0, vias = 0, touchdowns = 0;
  for (std::size_t k = 1; k < records.size(); ++k) {
    const PlannerOutput& o = records[k].output;
    const PlannerOutput& prev = records[k - 1].output;
    const Eigen::Vector3d start(o.previous_footstep.x(), o.previous_footstep.y(), 0.0);
    const Eigen::Vector3d end(o.next_footstep.x(), o.next_footstep.y(), 0.0);
    if (o.swing_state == SwingState::kSwinging && prev.swing_state == SwingState::kBeforeLiftOff) {
      // lift-off at 0.1 T: the swing starts at the previous footstep at rest
      ++lift_offs;
      EXPECT_NEAR(o.t_e, 0.07, 1e-9);
      worst_start = std::max(worst_start, (o.swing_foot_position - start).cwiseAbs().maxCoeff());
      worst_start = std::max(worst_start, o.swing_foot_velocity.cwiseAbs().maxCoeff() * kTickPeriod);
    }
    if (std::abs(o.t_e - 0.35) < 1e-9) {
      // mid-step = mid-swing: the via-point [d^i_x, (d^{i-1}_y + d^{i+1}_y)/2, l_h] with the velocity of Sec. V
      ++vias;
      EXPECT_NEAR(o.swing_phase, 0.5, 1e-9);
      const Eigen::Vector3d via(o.support_foot.x(), 0.5 * (o.previous_footstep.y() + o.next_footstep.y()),
                                options.swing.l_h);
      const Eigen::Vector3d via_v((o.next_footstep.x() - o.previous_footstep.x()) / o.step.T,
                                  (o.next_footstep.y() - o.previous_footstep.y()) / o.step.T, 0.0);
      worst_via = std::max(worst_via, (o.swing_foot_position - via).cwiseAbs().maxCoeff());
      worst_via_v = std::max(worst_via_v, (o.swing_foot_velocity - via_v).cwiseAbs().maxCoeff());
    }
    if (o.swing_state == SwingState::kSwinging) {
      // the swing foot stays on its own side of the support foot (mirroring for right-foot swings)
      const double side = o.support_leg == SupportLeg::kRight ? 1.0 : -1.0;
      EXPECT_GT(side * (o.swing_foot_position.y() - o.support_foot.y()), 0.1);
      EXPECT_GE(o.swing_foot_position.z(), -1e-3);
    }
    if (o.swing_state == SwingState::kLanded && prev.swing_state == SwingState::kSwinging) {
      // touchdown at 0.9 T: the last swinging tick is at the landing point with ~zero velocity
      ++touchdowns;
      EXPECT_NEAR(o.t_e, 0.63, 1e-9);
      worst_end = std::max(worst_end, (prev.swing_foot_position - end).cwiseAbs().maxCoeff());
      // landing velocity extrapolated linearly from the last two swinging ticks
      const Eigen::Vector3d v_land = 2.0 * prev.swing_foot_velocity - records[k - 2].output.swing_foot_velocity;
      worst_end_v = std::max(worst_end_v, v_land.cwiseAbs().maxCoeff());
      worst_touch = std::max(worst_touch, (o.swing_foot_position - end).cwiseAbs().maxCoeff());
    }
  }
  std::printf("swing: start %.3g m, via %.3g m, via velocity %.3g m/s, end (1 tick early) %.3g m, landing velocity %.3g m/s, "
              "landed %.3g m\n", worst_start, worst_via, worst_via_v, worst_end, worst_end_v, worst_touch);
  EXPECT_EQ(lift_offs, 8);
  EXPECT_EQ(vias, 8);
  EXPECT_EQ(touchdowns, 8);
  // measured: start 1.5e-8 m, via 7.9e-5 m and 6.9e-5 m/s (KMP target variances 1e-8 m^2, 1e-6 (m/s)^2),
  // 5e-5 m one tick before touchdown, landing velocity (extrapolated, so dominated by the
  // extrapolation error) 0.013 m/s; bounds ~10x
  EXPECT_LT(worst_start, 1e-7);
  EXPECT_LT(worst_via, 1e-3);
  EXPECT_LT(worst_via_v, 7e-4);
  EXPECT_LT(worst_end, 1e-3);
  EXPECT_LT(worst_end_v, 0.13);
  EXPECT_LT(worst_touch, 1e-12);
}

TEST(PlannerClosedLoop, ForwardKickLengthensTheStepAndMovesCopForward) {
  // a forward push during the 4th step (left support). Kicks of 0.3 m/s and more diverge with the
  // current QCQP weights (T stays near T_ref, see the report), so the test uses recoverable ones.
  const std::vector<LoopRecord> records = RunLoop(PlannerOptions(), 10 * kTicksPerStep, Kick(2.3, {0.2, 0.0}));
  double s_x_kicked = 0.0, T_kicked = 0.0, p_x_max = -1.0;
  for (const LoopRecord& r : records) {
    const PlannerOutput& o = r.output;
    ASSERT_EQ(o.status, PlannerStatus::kOk);
    ASSERT_TRUE(AllFinite(o));
    if (o.step_index == 3) {
      s_x_kicked = o.next_footstep.x() - o.support_foot.x();
      T_kicked = o.step.T;
      p_x_max = std::max(p_x_max, o.step.p_x);
    }
  }
  std::printf("kick 0.2 m/s: step 4 s_x %.4f m, T %.4f s, max p_x %.4f m\n", s_x_kicked, T_kicked, p_x_max);
  // measured: s_x 0.109 m, T 0.6985 s, p_x at the front edge of the CoP box (Table V: 0.07)
  EXPECT_GT(s_x_kicked, 0.105);
  EXPECT_LE(s_x_kicked, 0.2 + 1e-12);
  EXPECT_LT(T_kicked, 0.7);
  EXPECT_NEAR(p_x_max, 0.07, 1e-9);
  // a smaller kick steps longer by less
  const std::vector<LoopRecord> small = RunLoop(PlannerOptions(), 5 * kTicksPerStep, Kick(2.3, {0.1, 0.0}));
  double s_x_small = 0.0;
  for (const LoopRecord& r : small) {
    if (r.output.step_index == 3) s_x_small = r.output.next_footstep.x() - r.output.support_foot.x();
  }
  EXPECT_GT(s_x_small, 0.1 + 1e-3);
  EXPECT_LT(s_x_small, s_x_kicked);
}

TEST(PlannerClosedLoop, ReturnsToReferenceFootstepsAfterKick) {
  const std::vector<LoopRecord> records = RunLoop(PlannerOptions(), 14 * kTicksPerStep, Kick(2.3, {0.2, 0.0}));
  const PlannerOutput& last = records.back().output;
  // eq. (9) tracks the global footsteps: a few steps later the planned landing is the reference again
  EXPECT_LT((last.next_footstep - last.next_footstep_reference).cwiseAbs().maxCoeff(), 2e-3)
      << last.next_footstep.transpose() << " vs " << last.next_footstep_reference.transpose();
}

TEST(PlannerClosedLoop, SwingHasNoJumpAtReplans) {
  const std::vector<LoopRecord> records = RunLoop(PlannerOptions(), 10 * kTicksPerStep, Kick(2.3, {0.25, 0.08}));
  // one-tick prediction error |p_k - p_{k-1} - v_{k-1} dt|: O(a dt^2) on a smooth trajectory
  double worst_replan = 0.0, worst_smooth = 0.0, worst_dv_replan = 0.0, worst_dv_smooth = 0.0;
  int replans = 0;
  for (std::size_t k = 1; k < records.size(); ++k) {
    const PlannerOutput& o = records[k].output;
    const PlannerOutput& prev = records[k - 1].output;
    if (o.swing_state != SwingState::kSwinging || prev.swing_state != SwingState::kSwinging) continue;
    const double jump = (o.swing_foot_position - prev.swing_foot_position - prev.swing_foot_velocity * kTickPeriod)
                            .cwiseAbs()
                            .maxCoeff();
    const double dv = (o.swing_foot_velocity - prev.swing_foot_velocity).cwiseAbs().maxCoeff();
    if (o.swing_replanned) {
      ++replans;
      worst_replan = std::max(worst_replan, jump);
      worst_dv_replan = std::max(worst_dv_replan, dv);
    } else {
      worst_smooth = std::max(worst_smooth, jump);
      worst_dv_smooth = std::max(worst_dv_smooth, dv);
    }
  }
  std::printf("replans %d: position jump %.3g m (elsewhere %.3g m), velocity change %.3g m/s (elsewhere %.3g m/s)\n",
              replans, worst_replan, worst_smooth, worst_dv_replan, worst_dv_smooth);
  EXPECT_GE(replans, 5);
  // measured: 6.3e-5 m and 0.062 m/s at re-plans, below the one-tick change of the smooth parts
  // (3e-4 m, 0.29 m/s); bounds 10x the re-plan residual and no worse than the smooth parts
  EXPECT_LT(worst_replan, 6e-4);
  EXPECT_LT(worst_replan, worst_smooth);
  EXPECT_LT(worst_dv_replan, 0.6);
  EXPECT_LT(worst_dv_replan, worst_dv_smooth);
}

// Without the sensor-fault policy (SensorFaultOptions::enabled = false) any bad input is rejected and the
// previous output held; with it, see planner_sensor_fault_test.cc.
SensorFaultOptions RejectAndHold() {
  SensorFaultOptions o;
  o.enabled = false;
  return o;
}

TEST(PlannerRobustness, NonFiniteInputIsRejectedAndReferencesHeldWithoutTheFaultPolicy) {
  Planner planner(PlannerOptions(), SyntheticKmp(), SwingSafetyOptions(), RejectAndHold());
  ClosedLoop loop(&planner);
  loop.Run(200);
  const PlannerOutput before = planner.last_output();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PlannerInput bad;
  bad.t = before.t + kTickPeriod;
  bad.com_position = loop.com();
  bad.com_velocity = Eigen::Vector2d(nan, 0.0);
  bad.cop = before.cop_reference;
  PlannerOutput out;
  planner.Tick(bad, &out);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedNonFinite);
  EXPECT_TRUE(out.input_rejected);
  EXPECT_FALSE(out.solved);
  EXPECT_TRUE(AllFinite(out));
  EXPECT_EQ(out.cop_reference, before.cop_reference);
  EXPECT_EQ(out.swing_foot_position, before.swing_foot_position);
  EXPECT_EQ(out.num_rejected, 1);
  // infinite time, CoP and position too
  bad.com_velocity.setZero();
  bad.cop.x() = std::numeric_limits<double>::infinity();
  planner.Tick(bad, &out);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedNonFinite);
  bad.cop = before.cop_reference;
  bad.t = nan;
  planner.Tick(bad, &out);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedNonFinite);
  EXPECT_TRUE(AllFinite(out));
  // a valid tick afterwards is accepted
  bad.t = before.t + kTickPeriod;
  bad.com_velocity = loop.com_velocity();
  planner.Tick(bad, &out);
  EXPECT_EQ(out.status, PlannerStatus::kOk);
  EXPECT_FALSE(out.input_rejected);
  EXPECT_EQ(out.num_rejected, 3);
}

TEST(PlannerRobustness, AbsurdInputAndBackwardTimeAreRejectedWithoutTheFaultPolicy) {
  Planner planner(PlannerOptions(), SyntheticKmp(), SwingSafetyOptions(), RejectAndHold());
  ClosedLoop loop(&planner);
  loop.Run(100);
  const PlannerOutput before = planner.last_output();
  PlannerInput in;
  in.t = before.t + kTickPeriod;
  in.com_position = loop.com() + Eigen::Vector2d(5.0, 0.0);  // 5 m from the support foot
  in.com_velocity = loop.com_velocity();
  in.cop = before.cop_reference;
  PlannerOutput out;
  planner.Tick(in, &out);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedAbsurd);
  EXPECT_EQ(out.com_position_reference, before.com_position_reference);
  in.com_position = loop.com();
  in.com_velocity = Eigen::Vector2d(0.0, 50.0);
  planner.Tick(in, &out);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedAbsurd);
  in.com_velocity = loop.com_velocity();
  in.t = before.t - 0.01;  // backwards
  planner.Tick(in, &out);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedTime);
  in.t = before.t + 1.0;  // a 1 s gap
  planner.Tick(in, &out);
  EXPECT_EQ(out.status, PlannerStatus::kRejectedTime);
  EXPECT_TRUE(AllFinite(out));
  EXPECT_EQ(out.step_index, before.step_index);
}

TEST(PlannerLifecycle, ResetReproducesTheSameRun) {
  Planner planner(PlannerOptions(), SyntheticKmp());
  std::vector<LoopRecord> first, second;
  ClosedLoop(&planner).Run(3 * kTicksPerStep, Kick(1.0, {0.3, -0.1}), &first);
  planner.Reset(0.0);
  ClosedLoop(&planner).Run(3 * kTicksPerStep, Kick(1.0, {0.3, -0.1}), &second);
  ASSERT_EQ(first.size(), second.size());
  for (std::size_t k = 0; k < first.size(); ++k) {
    ASSERT_EQ(first[k].output.swing_foot_position, second[k].output.swing_foot_position) << k;
    ASSERT_EQ(first[k].output.cop_reference, second[k].output.cop_reference) << k;
    ASSERT_EQ(first[k].output.step_index, second[k].output.step_index) << k;
  }
}

TEST(PlannerLifecycle, InvalidOptionsThrowNamingTheField) {
  PlannerOptions o;
  o.planner.qcqp_period_s = -1.0;
  try {
    Planner planner(o, SyntheticKmp());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "PlannerOptions: planner.qcqp_period_s = -1 violates > 0");
  }
}

TEST(PlannerLifecycle, CreateReadsTheSwingConventionOfTheModel) {
  KmpModel model = testing::PlannerTestModel();
  model.conventions.swing_convention = "left_foot_swings: support-foot heading frame";
  const std::unique_ptr<Planner> planner = Planner::Create(PlannerOptions(), model);
  EXPECT_TRUE(planner->options().swing.model_swings_left_foot);
  ClosedLoop loop(planner.get());
  std::vector<LoopRecord> records;
  loop.Run(2 * kTicksPerStep, nullptr, &records);
  // left support (step 1): the right foot swings, mirrored from the left-foot model
  const PlannerOutput& mid = records[kTicksPerStep + 175].output;
  EXPECT_EQ(mid.support_leg, SupportLeg::kLeft);
  EXPECT_NEAR(mid.swing_foot_position.y(), mid.support_foot.y() - 0.206, 1e-3);
  model.conventions.swing_convention = "right_foot_swings";
  EXPECT_FALSE(Planner::Create(PlannerOptions(), model)->options().swing.model_swings_left_foot);
  model.conventions.swing_convention = "both feet";
  EXPECT_THROW(Planner::Create(PlannerOptions(), model), Error);
}

}  // namespace
}  // namespace gaitsynth::planner
