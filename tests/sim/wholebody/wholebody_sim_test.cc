// The whole-body simulation of COMAN+ (issue 13): scenarios 1-3 without a fall, the Table II footholds, the
// Sec. V.B.2 pushes recovered, the negative controls (stabilizer off, stepping off) falling under the same pushes,
// the estimator's error bounds, torque limits, determinism and a run that goes unstable stopping with a message.
#include "gaitsynth/sim/wholebody_sim.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>
#include <map>
#include <memory>
#include <string>

#include "gaitsynth/artifact/kmp_artifact.h"
#include "gaitsynth/core/error.h"
#include "gaitsynth/sim/simulator.h"
#include "gaitsynth/sim/sweep.h"

namespace gaitsynth::sim {
namespace {

const std::string kDir = GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/";
const std::string kRobot = GAITSYNTH_SOURCE_DIR "/sim/robots/comanplus/comanplus.xml";

const Kmp& ShippedKmp() {
  static const KmpModel model = LoadKmpModel(GAITSYNTH_SOURCE_DIR "/artifacts/swing_kmp.pb");
  static const Kmp kmp(model);
  return kmp;
}

WholeBodySimOptions SimOptions() {
  WholeBodySimOptions o;
  o.model_path = kRobot;
  o.record = false;
  return o;
}

// One run per (scenario, variant), shared by the tests of this binary (each run is 10-20 s of simulated time).
// kAnticipating: the capture-aware QCQP with the planner's push anticipation (issue 15, docs/capture_aware.md),
// recorded
enum class Variant { kDefault, kNoStabilizer, kNoStepping, kOracle, kAnticipating };
const WholeBodySimResult& RunOf(const std::string& scenario, Variant variant = Variant::kDefault) {
  static std::map<std::pair<std::string, int>, WholeBodySimResult> cache;
  const auto key = std::make_pair(scenario, static_cast<int>(variant));
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  const Scenario sc = LoadScenario(kDir + scenario + ".pbtxt");
  WholeBodySimOptions so = SimOptions();
  planner::PlannerOptions po = OptionsForScenario(wholebody::WholeBodyPlannerOptions(), sc);
  if (variant == Variant::kNoStabilizer) so.controller.stabilizer.enabled = false;
  if (variant == Variant::kNoStepping) po = ApplyStrategy(po, Strategy::kAnkle, sc.default_step);
  if (variant == Variant::kOracle) so.oracle_state = true;
  if (variant == Variant::kAnticipating) {
    po.qcqp.capture_constraint = true;
    po.planner.push_anticipation_s = 0.1;
    so.record = true;
  }
  WholeBodySimulator sim(po, ShippedKmp(), so);
  return cache.emplace(key, sim.Run(sc)).first->second;
}

std::string Why(const WholeBodySimResult& r) {
  return r.scenario + ": fell " + std::to_string(r.fell) + " unstable " + std::to_string(r.unstable) + " '" +
         r.message + "' " + r.recovery_note;
}

// Scenario 1: 20 steps of the default gait, and 20 steps in place.
TEST(WholeBodySim, DefaultGaitWalksTwentyStepsOnThePlannedFootholds) {
  const WholeBodySimResult& r = RunOf("wb_walk_default");
  ASSERT_FALSE(r.fell) << Why(r);
  ASSERT_FALSE(r.unstable) << Why(r);
  EXPECT_GE(static_cast<int>(r.steps.size()), 19);
  EXPECT_TRUE(r.recovered) << Why(r);
  // 20 steps of 0.1 m: the robot arrives about 2 m ahead
  EXPECT_GT(r.steps.back().landing_x, 1.7);
  EXPECT_LE(r.max_footstep_error, 0.02) << Why(r);
}

TEST(WholeBodySim, SteppingInPlaceTwentyStepsStaysInPlace) {
  const WholeBodySimResult& r = RunOf("wb_step_in_place");
  ASSERT_FALSE(r.fell) << Why(r);
  EXPECT_GE(static_cast<int>(r.steps.size()), 19);
  EXPECT_LE(r.max_footstep_error, 0.02) << Why(r);
  for (const WholeBodyStep& s : r.steps) EXPECT_LT(std::abs(s.landing_x), 0.02) << s.index;
}

// Scenario 2: Sec. V.B.1, the non-periodic walking of Table II: every foothold within 2 cm of the plan.
TEST(WholeBodySim, NonPeriodicWalkingOfTableTwoLandsWithinTwoCentimetres) {
  const WholeBodySimResult& r = RunOf("sec5b1_non_periodic");
  ASSERT_FALSE(r.fell) << Why(r);
  ASSERT_GE(static_cast<int>(r.steps.size()), 10);
  double worst = 0.0;
  for (const WholeBodyStep& s : r.steps) {
    worst = std::max({worst, std::abs(s.landing_x - s.ref_landing_x), std::abs(s.landing_y - s.ref_landing_y)});
  }
  EXPECT_LE(worst, 0.02);
  // the backward steps of Table II are walked backwards
  bool backward = false;
  for (const WholeBodyStep& s : r.steps) backward = backward || s.s_x < -0.05;
  EXPECT_TRUE(backward);
}

// Scenario 3: Sec. V.B.2, 150 N rightward at 9.9 s and leftward at 12.5 s while stepping in place: recovered,
// and the steps after each push widen (Table III).
TEST(WholeBodySim, LateralPushesOfSecVB2AreRecoveredByWiderSteps) {
  const WholeBodySimResult& r = RunOf("sec5b2_stepping_in_place");
  ASSERT_FALSE(r.fell) << Why(r);
  EXPECT_TRUE(r.recovered) << Why(r);
  // the impulse actually applied: 150 N x 0.1 s each, within one physics step
  ASSERT_EQ(r.push_impulse_y.size(), 2u);
  EXPECT_NEAR(r.push_impulse_y[0], -15.0, 0.15 + 1e-9);
  EXPECT_NEAR(r.push_impulse_y[1], 15.0, 0.15 + 1e-9);
  double widest = 0.0;
  for (const WholeBodyStep& s : r.steps) widest = std::max(widest, std::abs(s.s_y));
  EXPECT_GT(widest, 0.206 + 0.03);  // a crossing or widened step answers the push
}

// Issue 15 on the multibody: the capture-aware QCQP with push anticipation recovers the Sec. V.B.2 pushes, and the
// planner's estimate of the push (from the estimator's CoM and the F/T CoP, what a robot has) is the applied force
// over the mass within the multibody's deviation from the LIP; without a push it stays (almost) silent.
TEST(WholeBodySim, PushAnticipationEstimatesTheSecVB2PushesAndRecoversThem) {
  const WholeBodySimResult& r = RunOf("sec5b2_stepping_in_place", Variant::kAnticipating);
  ASSERT_FALSE(r.fell) << Why(r);
  EXPECT_TRUE(r.recovered) << Why(r);
  const double mass = wholebody::WholeBodyPlannerOptions().robot.mass;
  std::vector<double> error;
  int quiet = 0, false_alarms = 0;
  for (std::size_t k = 2; k < r.samples.size(); ++k) {
    const WholeBodySample& s = r.samples[k];
    // the push over the two previous intervals (the estimate's persistence, planner.cc ObservePush)
    const bool pushed = r.samples[k - 1].force_y != 0.0 && r.samples[k - 2].force_y != 0.0;
    const bool none = s.force_y == 0.0 && r.samples[k - 1].force_y == 0.0 && r.samples[k - 2].force_y == 0.0;
    if (pushed) error.push_back(std::abs(s.a_push_y - r.samples[k - 1].force_y / mass));
    if (none && s.phase == 2) {
      ++quiet;
      false_alarms += (s.a_push_x != 0.0 || s.a_push_y != 0.0) ? 1 : 0;
    }
  }
  ASSERT_GT(error.size(), 80u);  // two pushes of 50 ticks
  std::sort(error.begin(), error.end());
  const double median = error[error.size() / 2];
  std::printf("push estimate error (y): median %.3f, max %.3f m/s^2 of %.3f; %d of %d quiet ticks with an estimate\n",
              median, error.back(), 150.0 / mass, false_alarms, quiet);
  // measured median 0.086 m/s^2 (4 % of the push's 2.34 m/s^2), max 0.48; 48 of 9396 quiet ticks (0.5 %) with an estimate
  EXPECT_LT(median, 0.3);
  EXPECT_LT(false_alarms, quiet / 50);
}

// The late re-timing of the swing (planner.retime_on_capture_loss) on the multibody: a push toward the swing foot at
// the apex of the 4th step (the whole-body Fig. 9 270 deg cell, 360 N for 0.1 s) that the capture-aware planner with
// anticipation does not survive with the kept touchdown, survived re-timed; the re-timed swing stays above the floor
// and the robot's sole follows it (docs/capture_aware.md: the cell's largest tolerated force 310 -> 410 N)
TEST(WholeBodySim, LateRetimingSurvivesAnApexPushTheKeptTouchdownDoesNot) {
  Scenario sc = LoadScenario(kDir + "wb_walk_default.pbtxt");
  sc.duration = 9.8;
  Push p;
  p.label = "apex";
  p.force_y = -360.0;
  p.onset = 2.45;
  p.duration = 0.1;
  sc.pushes.push_back(p);
  WholeBodySimResult r[2];
  for (int retime = 0; retime < 2; ++retime) {
    WholeBodySimOptions so = SimOptions();
    so.record = true;
    planner::PlannerOptions po = OptionsForScenario(wholebody::WholeBodyPlannerOptions(), sc);
    po.qcqp.capture_constraint = true;
    po.planner.push_anticipation_s = 0.1;
    po.planner.retime_on_capture_loss = retime == 1;
    WholeBodySimulator sim(po, ShippedKmp(), so);
    r[retime] = sim.Run(sc);
  }
  EXPECT_TRUE(r[0].fell) << Why(r[0]);
  ASSERT_FALSE(r[1].fell) << Why(r[1]);
  // the pushed step (index 3) ends earlier re-timed
  ASSERT_GT(r[0].steps.size(), 4u);
  ASSERT_GT(r[1].steps.size(), 4u);
  std::printf("pushed step: T %.3f s kept, %.3f s re-timed; swing tracking max %.4f m (kept run %.4f m)\n",
              r[0].steps[3].T, r[1].steps[3].T, r[1].max_swing_error, r[0].max_swing_error);
  EXPECT_LT(r[1].steps[3].T, r[0].steps[3].T - 0.03);  // measured 0.512 against 0.574 s
  for (const WholeBodySample& s : r[1].samples) EXPECT_GE(s.swing_ref_z, 0.0) << s.t;
  // the sole follows the faster descent about as well as a nominal swing: measured 0.014 m (the default walk's
  // swings 0.012 m)
  EXPECT_LT(r[1].max_swing_error, 0.02);
  EXPECT_LE(r[1].max_torque_ratio, 1.0);
}

// Negative controls: without the stabilizer, or without stepping (ankle strategy only), the same pushes fell
// the robot. Otherwise the pushes above would not test the controller.
TEST(WholeBodySim, WithoutTheStabilizerThePushesOfSecVB2FellTheRobot) {
  const WholeBodySimResult& r = RunOf("sec5b2_stepping_in_place", Variant::kNoStabilizer);
  EXPECT_TRUE(r.fell) << Why(r);
  EXPECT_FALSE(r.recovered);
  EXPECT_GT(r.fall_time, 9.9);
}

TEST(WholeBodySim, WithoutSteppingThePushesOfSecVB2FellTheRobot) {
  const WholeBodySimResult& r = RunOf("sec5b2_stepping_in_place", Variant::kNoStepping);
  EXPECT_TRUE(r.fell) << Why(r);
  EXPECT_GT(r.fall_time, 9.9);
}

// The estimator against the ground truth (logged, never fed back). Measured (shipped model): default gait CoM
// 0.31 mm / 1.4 mm/s, Sec. V.B.2 1.4 mm / 6.9 mm/s (the pushes); the bounds leave ~75 % headroom for other
// trained models.
TEST(WholeBodySim, EstimatorErrorStaysWithinItsMeasuredBounds) {
  for (const char* name : {"wb_walk_default", "sec5b2_stepping_in_place"}) {
    const WholeBodySimResult& r = RunOf(name);
    ASSERT_FALSE(r.fell) << Why(r);
    EXPECT_LT(r.max_com_position_error, 0.0025) << name;
    EXPECT_LT(r.max_com_velocity_error, 0.012) << name;
    EXPECT_GT(r.max_com_position_error, 0.0) << name;  // the estimate is not the ground truth
  }
  // with the oracle the controller's estimate is the ground truth
  const WholeBodySimResult& o = RunOf("sec5b2_stepping_in_place", Variant::kOracle);
  EXPECT_LT(o.max_com_position_error, 1e-9);
  EXPECT_FALSE(o.fell) << Why(o);
}

// Torques: the controller's commands stay within the URDF's effort limits (the MJCF's ctrlrange), and the
// effort limits of the model are the URDF's.
TEST(WholeBodySim, CommandedTorquesStayWithinTheEffortLimits) {
  for (const char* name : {"wb_walk_default", "sec5b2_stepping_in_place", "sec5b1_non_periodic"}) {
    const WholeBodySimResult& r = RunOf(name);
    EXPECT_LE(r.max_torque_ratio, 1.0 + 1e-12) << name << " at " << r.max_torque_joint;
    EXPECT_GT(r.max_torque_ratio, 0.1) << name;
  }
  // headroom: the un-pushed gaits never reach a limit (measured: 0 ticks, at most 0.40 of a limit); the 150 N
  // pushes of Sec. V.B.2 saturate a hip for a few ticks (measured 4 of 10,500)
  EXPECT_EQ(RunOf("wb_walk_default").saturated_ticks, 0);
  EXPECT_EQ(RunOf("sec5b1_non_periodic").saturated_ticks, 0);
  EXPECT_LT(RunOf("sec5b2_stepping_in_place").saturated_ticks, 50);
}

// Determinism: the same build and inputs give bitwise the same trajectory.
TEST(WholeBodySim, SameInputsGiveTheSameTrajectoryBitwise) {
  const Scenario sc = LoadScenario(kDir + "wb_push_forward.pbtxt");
  WholeBodySimOptions so = SimOptions();
  so.record = true;
  so.duration = 4.0;
  const planner::PlannerOptions po = OptionsForScenario(wholebody::WholeBodyPlannerOptions(), sc);
  WholeBodySimulator a(po, ShippedKmp(), so);
  const WholeBodySimResult ra = a.RunOnce(sc, 1.0, true);
  const WholeBodySimResult rb = a.RunOnce(sc, 1.0, true);  // the same simulator, reset
  WholeBodySimulator b(po, ShippedKmp(), so);
  const WholeBodySimResult rc = b.RunOnce(sc, 1.0, true);  // a second simulator
  ASSERT_EQ(ra.samples.size(), rb.samples.size());
  ASSERT_EQ(ra.samples.size(), rc.samples.size());
  ASSERT_GT(ra.samples.size(), 1000u);
  for (std::size_t i = 0; i < ra.samples.size(); ++i) {
    for (const WholeBodySimResult* x : {&rb, &rc}) {
      ASSERT_EQ(ra.samples[i].c_x, x->samples[i].c_x) << i;
      ASSERT_EQ(ra.samples[i].c_y, x->samples[i].c_y) << i;
      ASSERT_EQ(ra.samples[i].swing_z, x->samples[i].swing_z) << i;
      ASSERT_EQ(ra.samples[i].torque, x->samples[i].torque) << i;
    }
  }
}

// A simulation that goes unstable stops with a message, never silent NaN output: a push of 1.5e11 N (scale 1e9 of
// the 150 N push) makes MuJoCo's accelerations non-finite within one step (its bad_qacc warning).
TEST(WholeBodySim, DivergingPhysicsStopsWithAMessage) {
  const Scenario sc = LoadScenario(kDir + "wb_push_forward.pbtxt");
  WholeBodySimOptions so = SimOptions();
  so.duration = 3.5;
  WholeBodySimulator sim(OptionsForScenario(wholebody::WholeBodyPlannerOptions(), sc), ShippedKmp(), so);
  const WholeBodySimResult r = sim.RunOnce(sc, 1e9, true);
  EXPECT_TRUE(r.unstable);
  EXPECT_NE(r.message.find("bad_qacc"), std::string::npos) << r.message;
  EXPECT_NEAR(r.end_time, 3.15, 0.01);  // the push's onset
  ASSERT_FALSE(r.samples.empty());
  for (const WholeBodySample& s : r.samples) {
    ASSERT_TRUE(std::isfinite(s.c_x) && std::isfinite(s.c_y) && std::isfinite(s.c_z)) << s.t;
    for (double tau : s.torque) ASSERT_TRUE(std::isfinite(tau)) << s.t;
  }
  // an ordinary run of the same simulator afterwards is unaffected (Run resets MuJoCo's state and warnings)
  EXPECT_FALSE(sim.RunOnce(sc, 0.0, false).unstable);
}

TEST(WholeBodySim, BadOptionsAreRefusedWithTheFieldNamed) {
  WholeBodySimOptions so = SimOptions();
  so.control_period = 0.0015;  // not a multiple of the 1 ms physics step
  std::string error;
  EXPECT_FALSE(so.Validate(&error));
  EXPECT_NE(error.find("control_period"), std::string::npos) << error;
  so = SimOptions();
  so.model_path = "/nonexistent/robot.xml";
  const Scenario sc = LoadScenario(kDir + "wb_walk_default.pbtxt");
  try {
    WholeBodySimulator sim(OptionsForScenario(wholebody::WholeBodyPlannerOptions(), sc), ShippedKmp(), so);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.xml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gaitsynth::sim
