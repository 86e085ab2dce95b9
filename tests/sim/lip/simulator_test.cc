#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/simulator.h"
#include "gaitsynth/sim/synthetic_swing_model.h"

namespace gaitsynth::sim {
namespace {

const std::string kDir = GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/";

// Synthetic swing model (no training needed) and the shipped COMAN+ configuration.
class SimulatorTest : public ::testing::Test {
 protected:
  SimulatorTest()
      : model_(MakeSyntheticSwingModel()),
        kmp_(model_),
        config_(LoadConfigOrDefault(GAITSYNTH_SOURCE_DIR "/artifacts/config/comanplus.pbtxt", nullptr, nullptr)) {}

  std::unique_ptr<Simulator> Make(const Scenario& s) {
    const planner::PlannerOptions o = OptionsForScenario(config_, s);
    return std::make_unique<Simulator>(o, o, kmp_, model_.conventions.swing_convention);
  }

  KmpModel model_;
  Kmp kmp_;
  planner::PlannerOptions config_;
};

// Samples of `r` within [t0, t1) during step `step`.
std::vector<SimSample> Window(const SimResult& r, double t0, double t1, int step) {
  std::vector<SimSample> out;
  for (const SimSample& s : r.samples) {
    if (s.t >= t0 && s.t < t1 && s.step == step) out.push_back(s);
  }
  return out;
}

template <class F>
double MaxOf(const std::vector<SimSample>& v, F f) {
  double m = -1e300;
  for (const SimSample& s : v) m = std::max(m, f(s));
  return m;
}
template <class F>
double MinOf(const std::vector<SimSample>& v, F f) {
  double m = 1e300;
  for (const SimSample& s : v) m = std::min(m, f(s));
  return m;
}

TEST_F(SimulatorTest, StateMovesOnlyByTheLipDynamicsAndThePushes) {
  // Re-integrate every tick of a pushed run with RK4 (independent of the closed form) from the recorded state,
  // the applied CoP and the scenario's forces: the next recorded state must follow. The planner's predictions
  // never enter.
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  auto sim = Make(s);
  const SimResult r = sim->Run(s, 0.3);
  ASSERT_GT(r.samples.size(), 4000u);
  const double omega = std::sqrt(9.81 / 0.89), m = 69.0;
  double worst = 0.0;
  for (std::size_t i = 0; i + 1 < r.samples.size(); ++i) {
    const SimSample& a = r.samples[i];
    double y[4] = {a.c_x, a.c_y, a.cdot_x, a.cdot_y};
    const double t_end = r.samples[i + 1].t;
    auto f = [&](double t, const double* q, double* dq) {
      double fx = 0, fy = 0;
      for (const Push& p : s.pushes) {
        if (t >= p.onset && t < p.onset + p.duration) {
          fx += 0.3 * p.force_x;
          fy += 0.3 * p.force_y;
        }
      }
      dq[0] = q[2];
      dq[1] = q[3];
      dq[2] = omega * omega * (q[0] - a.p_x) + fx / m;  // eq. (1) with the external force
      dq[3] = omega * omega * (q[1] - a.p_y) + fy / m;
    };
    // RK4 sub-steps, the tick split at the push edges (the force is discontinuous there)
    std::vector<double> cuts = {a.t, t_end};
    for (const Push& p : s.pushes) {
      for (double e : {p.onset, p.onset + p.duration}) {
        if (e > a.t && e < t_end) cuts.push_back(e);
      }
    }
    std::sort(cuts.begin(), cuts.end());
    for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
      const int n = 100;
      const double h = (cuts[c + 1] - cuts[c]) / n;
      for (int k = 0; k < n; ++k) {
        // evaluate the force at the sub-interval's midpoint side so an edge counts for the next segment
        const double t = cuts[c] + k * h + 1e-15;
        double k1[4], k2[4], k3[4], k4[4], q[4];
        f(t, y, k1);
        for (int j = 0; j < 4; ++j) q[j] = y[j] + 0.5 * h * k1[j];
        f(t + 0.5 * h, q, k2);
        for (int j = 0; j < 4; ++j) q[j] = y[j] + 0.5 * h * k2[j];
        f(t + 0.5 * h, q, k3);
        for (int j = 0; j < 4; ++j) q[j] = y[j] + h * k3[j];
        f(t + h - 2e-15, q, k4);
        for (int j = 0; j < 4; ++j) y[j] += h / 6 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j]);
      }
    }
    const SimSample& b = r.samples[i + 1];
    worst = std::max({worst, std::abs(y[0] - b.c_x), std::abs(y[1] - b.c_y), std::abs(y[2] - b.cdot_x),
                      std::abs(y[3] - b.cdot_y)});
  }
  // measured 2.4e-15 (RK4 with 20 us sub-steps vs the closed form); 1e-12 allowed
  EXPECT_LT(worst, 1e-12);
}

TEST_F(SimulatorTest, WalkWithoutPushesStaysOnTheReference) {
  Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  auto sim = Make(s);
  const SimResult r = sim->Run(s, 0.0);
  EXPECT_FALSE(r.fell);
  EXPECT_TRUE(r.recovered) << r.recovery_note;
  ASSERT_GE(r.steps.size(), 13u);
  for (const SimStep& st : r.steps) {
    // measured 1e-14: the planner's fixed point (tolerance 1e-9)
    EXPECT_NEAR(st.s_x, 0.1, 1e-9) << st.index;
    EXPECT_NEAR(std::abs(st.s_y), 0.206, 1e-9) << st.index;
    EXPECT_NEAR(st.T, 0.7, 1e-9) << st.index;
    EXPECT_NEAR(st.landing_x, st.ref_landing_x, 1e-9);
    EXPECT_NEAR(st.landing_y, st.ref_landing_y, 1e-9);
    EXPECT_EQ(st.right_support, st.index % 2 == 0);  // the 1st step is on the right foot
  }
  EXPECT_EQ(r.cop_clamped_ticks, 0);
  EXPECT_EQ(r.rejected_ticks, 0);
}

TEST_F(SimulatorTest, Sec5aForwardLeftPushLengthensNarrowsAndMovesCopTowardThePush) {
  // Full strength, up to the fall: the first push exceeds the capturability limit (capturability_test), and
  // the robot falls before the backward push comes.
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  auto sim = Make(s);
  const SimResult r = sim->Run(s, 1.0);
  ASSERT_TRUE(r.fell);
  EXPECT_EQ(r.fall_reason, "dcm");
  EXPECT_GT(r.fall_time, 2.1);
  EXPECT_LT(r.fall_time, 2.8);  // measured 2.18 s, within the 4th step
  EXPECT_FALSE(r.recovered);
  // the 4th step (index 3) is on the left foot
  const auto w = Window(r, 2.1, 3.0, 3);
  ASSERT_FALSE(w.empty());
  EXPECT_EQ(w.front().support_right, 0);
  // measured: s_x 0.100 -> 0.141, |s_y| 0.206 -> 0.167, CoP at the front-left corner (0.07, 0.05)
  EXPECT_GT(MaxOf(w, [](const SimSample& q) { return q.s_x; }), 0.13);
  EXPECT_LT(MinOf(w, [](const SimSample& q) { return std::abs(q.s_y); }), 0.18);
  EXPECT_GT(MaxOf(w, [](const SimSample& q) { return q.sp_x; }), 0.06);
  EXPECT_GT(MaxOf(w, [](const SimSample& q) { return q.sp_y; }), 0.04);
  // the DCM left the recoverable region only at the fall
  const SimSample& last = r.samples.back();
  EXPECT_TRUE(last.d_w < last.limit_w_lo - s.fall.dcm_margin || last.d_x > last.limit_x_hi + s.fall.dcm_margin);
  const SimSample& before = r.samples[r.samples.size() - 2];
  EXPECT_GE(before.d_w, before.limit_w_lo - s.fall.dcm_margin);
  EXPECT_LE(before.d_x, before.limit_x_hi + s.fall.dcm_margin);
}

TEST_F(SimulatorTest, Sec5aAtTheLargestRecoverableScaleRecoversAndTheBackwardPushShortensTheStep) {
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  auto sim = Make(s);
  const double k = sim->MaxPushScale(s, 0.005);
  // measured 0.5977 (bisection tolerance 0.005; 0.6133 before the swing foot was kept physical: landing
  // changes limited to what the foot can reach in its remaining swing time, committed late in the swing):
  // the planner holds 81 % of what the capturability analysis allows any controller for this push sequence
  // (joint bound 0.740, capturability_test)
  EXPECT_NEAR(k, 0.5977, 0.01);
  EXPECT_LT(k, 0.740);
  const SimResult r = sim->Run(s, k);
  EXPECT_FALSE(r.fell);
  EXPECT_TRUE(r.recovered) << r.recovery_note;
  EXPECT_LE(r.recovered_from_step, r.last_push_step + s.recovery.within_steps);
  EXPECT_EQ(r.last_push_step, 6);
  // after the backward-right push (7th step, right support): shorter step, longer duration, CoP back-right
  const auto w = Window(r, 4.5, 5.2, 6);
  ASSERT_FALSE(w.empty());
  EXPECT_EQ(w.front().support_right, 1);
  // measured s_x 0.070, T 0.709, CoP (-0.030, -0.047)
  EXPECT_LT(MinOf(w, [](const SimSample& q) { return q.s_x; }), 0.08);
  EXPECT_GT(MaxOf(w, [](const SimSample& q) { return q.T; }), 0.705);
  EXPECT_LT(MinOf(w, [](const SimSample& q) { return q.sp_x; }), -0.025);
  EXPECT_LT(MinOf(w, [](const SimSample& q) { return q.sp_y; }), -0.04);
  // a slightly larger scale does not recover (the bisection's bracket)
  EXPECT_FALSE(sim->Run(s, k + 0.02).recovered);
}

TEST_F(SimulatorTest, NonPeriodicTableTwoWalkRecovers) {
  const Scenario s = LoadScenario(kDir + "sec5b1_non_periodic.pbtxt");
  auto sim = Make(s);
  const SimResult r = sim->Run(s, 1.0);
  EXPECT_FALSE(r.fell);
  EXPECT_TRUE(r.recovered) << r.recovery_note;
  // measured largest foothold deviation from the plan 4.4 mm (speed changes need CoM acceleration); 1 cm allowed
  EXPECT_LT(r.max_footstep_error, 0.01);
  const double table2[12] = {0, 0.05, 0.1, 0.1, 0.1, 0, -0.05, -0.05, -0.05, -0.05, -0.05, 0};
  ASSERT_GE(r.steps.size(), 12u);
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(r.steps[k].s_x, table2[k], 0.06) << k;
}

TEST_F(SimulatorTest, SteppingInPlaceRecoversAtItsMeasuredScale) {
  // measured largest recoverable scale 1.012 with the whole_body weights (1.074 before issue 12's swing bounds, which
  // keep the QCQP from shortening a step beyond what its swing can follow; 1.082 before the swing-foot fix), below
  // the capturability bound 1.357
  const Scenario s = LoadScenario(kDir + "sec5b2_stepping_in_place.pbtxt");
  auto sim = Make(s);
  const double k = sim->MaxPushScale(s, 0.005);
  EXPECT_NEAR(k, 1.012, 0.01);
  EXPECT_LT(k, 1.357);
  const SimResult r = sim->Run(s, k);
  EXPECT_FALSE(r.fell);
  EXPECT_TRUE(r.recovered) << r.recovery_note;
  // the bisection's bracket: a slightly larger push is not recovered
  EXPECT_FALSE(sim->Run(s, k + 0.02).recovered);
}

// Sec. V.B.2 at the paper's 150 N (with sigma_b = sigma_s it fell at 10.73 s: the step narrowed only to
// |s_y| = 0.128 m; with sigma_b = 100 sigma_s it narrows to the bound and recovers).
TEST_F(SimulatorTest, SteppingInPlaceRecoversAtFullStrength) {
  const Scenario s = LoadScenario(kDir + "sec5b2_stepping_in_place.pbtxt");
  auto sim = Make(s);
  const SimResult r = sim->Run(s, 1.0);
  EXPECT_TRUE(r.recovered) << r.recovery_note;
}

TEST_F(SimulatorTest, SensorNoiseIsSeededAndDelayed) {
  Scenario s = LoadScenario(kDir + "sec5b1_non_periodic.pbtxt");
  s.sensors.com_position_std = 0.001;
  s.sensors.com_velocity_std = 0.005;
  s.sensors.cop_std = 0.002;
  s.sensors.delay = 0.004;
  s.sensors.seed = 7;
  auto sim = Make(s);
  const SimResult a = sim->Run(s, 1.0), b = sim->Run(s, 1.0);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  double same = 0;
  for (std::size_t i = 0; i < a.samples.size(); ++i) same = std::max(same, std::abs(a.samples[i].c_x - b.samples[i].c_x));
  EXPECT_EQ(same, 0.0);
  s.sensors.seed = 8;
  const SimResult c = sim->Run(s, 1.0);
  double diff = 0;
  for (std::size_t i = 0; i < std::min(a.samples.size(), c.samples.size()); ++i) {
    diff = std::max(diff, std::abs(a.samples[i].c_x - c.samples[i].c_x));
  }
  EXPECT_GT(diff, 1e-5);
  // small noise and a 2-tick delay: the walk still tracks the plan (measured 3.9 mm; 2 cm = the recovery rule)
  EXPECT_FALSE(a.fell);
  EXPECT_LT(a.max_footstep_error, 0.02);
}

TEST_F(SimulatorTest, OutputsNameEveryChannel) {
  const Scenario s = LoadScenario(kDir + "sec5b1_non_periodic.pbtxt");
  auto sim = Make(s);
  const SimResult r = sim->Run(s, 1.0);
  const std::string csv = SamplesCsv(r);
  EXPECT_EQ(csv.substr(0, 10), "t,c_x,c_y,");
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), r.samples.size() + 1);
  const std::string json = SummaryJson(r);
  EXPECT_NE(json.find("\"recovered\": true"), std::string::npos);
  EXPECT_NE(json.find("\"fall_time\": null"), std::string::npos);
  EXPECT_NE(json.find("\"steps\": [{\"index\": 1,"), std::string::npos);
  EXPECT_NE(StepTable(r).find("   1  right"), std::string::npos);
}

// Issue 15: the capture-aware QCQP (qcqp.capture_constraint) re-solved every tick (planner.qcqp_period_s = 2 ms
// instead of Sec. V's 0.05 s), the best of the variants measured in docs/capture_aware.md. The un-pushed gait is
// still the planner's exact fixed point, and the Sec. V.A step directions hold at its largest recoverable scale.
// The paper's Sec. V.A step directions: after the forward-left push (4th step) longer and narrower, after the
// backward-right push (7th step) shorter.
void ExpectSec5aStepDirections(const SimResult& r) {
  const auto w4 = Window(r, 2.1, 2.8, 3);
  ASSERT_FALSE(w4.empty());
  EXPECT_GT(MaxOf(w4, [](const SimSample& q) { return q.s_x; }), 0.15);
  EXPECT_LT(MinOf(w4, [](const SimSample& q) { return std::abs(q.s_y); }), 0.15);
  const auto w7 = Window(r, 4.5, 5.3, 6);
  ASSERT_FALSE(w7.empty());
  EXPECT_LT(MinOf(w7, [](const SimSample& q) { return q.s_x; }), 0.08);
}

planner::PlannerOptions CaptureAware(planner::PlannerOptions o, double period) {
  o.qcqp.capture_constraint = true;
  o.planner.qcqp_period_s = period;
  return o;
}

// ... with the push anticipation of the planner (planner.push_anticipation_s, docs/capture_aware.md)
planner::PlannerOptions Anticipating(planner::PlannerOptions o, double h) {
  o.planner.push_anticipation_s = h;
  return o;
}

TEST_F(SimulatorTest, CaptureAwareWalkWithoutPushesStaysOnTheReference) {
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  for (const planner::PlannerOptions& c :
       {CaptureAware(config_, 0.05), CaptureAware(config_, 0.002), Anticipating(CaptureAware(config_, 0.05), 0.1)}) {
    SCOPED_TRACE("qcqp_period_s " + std::to_string(c.planner.qcqp_period_s) + ", push_anticipation_s " +
                 std::to_string(c.planner.push_anticipation_s));
    const planner::PlannerOptions o = OptionsForScenario(c, s);
    Simulator sim(o, o, kmp_, model_.conventions.swing_convention);
    const SimResult r = sim.Run(s, 0.0);
    EXPECT_FALSE(r.fell);
    EXPECT_TRUE(r.recovered) << r.recovery_note;
    ASSERT_GE(r.steps.size(), 13u);
    for (const SimStep& st : r.steps) {
      // the tolerance of WalkWithoutPushesStaysOnTheReference
      EXPECT_NEAR(st.s_x, 0.1, 1e-9) << st.index;
      EXPECT_NEAR(std::abs(st.s_y), 0.206, 1e-9) << st.index;
      EXPECT_NEAR(st.T, 0.7, 1e-9) << st.index;
      EXPECT_NEAR(st.landing_x, st.ref_landing_x, 1e-9);
      EXPECT_NEAR(st.landing_y, st.ref_landing_y, 1e-9);
    }
  }
}

TEST_F(SimulatorTest, CaptureAwareSec5aRecoversMoreAndKeepsTheStepDirections) {
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  const planner::PlannerOptions o = OptionsForScenario(CaptureAware(config_, 0.002), s);
  Simulator sim(o, o, kmp_, model_.conventions.swing_convention);
  const double k = sim.MaxPushScale(s, 0.005);
  // measured 0.660 (bisection tolerance 0.005) against 0.590 with today's optimizer (the test above), 0.602 with
  // the capture mode at Sec. V's 0.05 s and 0.656 without it every tick; the bound of any controller is 0.740
  EXPECT_NEAR(k, 0.660, 0.01);
  EXPECT_LT(k, 0.740);
  const SimResult r = sim.Run(s, k);
  EXPECT_FALSE(r.fell);
  EXPECT_TRUE(r.recovered) << r.recovery_note;
  ExpectSec5aStepDirections(r);
  // after the forward-left push (4th step, left support): CoP in the front outer corner
  const auto w4 = Window(r, 2.1, 2.8, 3);
  ASSERT_FALSE(w4.empty());
  EXPECT_EQ(w4.front().support_right, 0);
  EXPECT_GT(MaxOf(w4, [](const SimSample& q) { return q.sp_x; }), 0.06);
  EXPECT_GT(MaxOf(w4, [](const SimSample& q) { return q.sp_y; }), 0.04);
  // after the backward-right push (7th step, right support): CoP back-right
  const auto w7 = Window(r, 4.5, 5.3, 6);
  ASSERT_FALSE(w7.empty());
  EXPECT_EQ(w7.front().support_right, 1);
  EXPECT_LT(MinOf(w7, [](const SimSample& q) { return q.sp_x; }), -0.025);
  EXPECT_LT(MinOf(w7, [](const SimSample& q) { return q.sp_y; }), -0.04);
  // the bisection's bracket
  EXPECT_FALSE(sim.Run(s, k + 0.02).recovered);
}

// Issue 15's Sec. V.A target (>= 0.70 of the bound 0.740) at Sec. V's 0.05 s: the capture mode with the planner's
// push anticipation (a solve at the detection, the force assumed to last 0.1 s more). The step directions of the
// paper hold at that scale, and re-solving every tick reaches 0.72.
TEST_F(SimulatorTest, CaptureAwareWithPushAnticipationMeetsTheSec5aTargetAtSecVPeriod) {
  const Scenario s = LoadScenario(kDir + "sec5a_push_recovery.pbtxt");
  // without and with the late re-timing of the swing (planner.retime_on_capture_loss): measured 0.7070 / 0.7109
  for (bool retime : {false, true}) {
    planner::PlannerOptions c = Anticipating(CaptureAware(config_, 0.05), 0.1);
    c.planner.retime_on_capture_loss = retime;
    const planner::PlannerOptions o = OptionsForScenario(c, s);
    Simulator sim(o, o, kmp_, model_.conventions.swing_convention);
    const double k = sim.MaxPushScale(s, 0.005);
    std::printf("Sec. V.A largest recoverable scale, capture-aware + anticipation%s at 0.05 s: %.4f\n",
                retime ? " + late re-timing" : "", k);
    EXPECT_GE(k, 0.70);
    EXPECT_LT(k, 0.740);
    const SimResult r = sim.Run(s, k);
    EXPECT_FALSE(r.fell);
    EXPECT_TRUE(r.recovered) << r.recovery_note;
    ExpectSec5aStepDirections(r);
    EXPECT_FALSE(sim.Run(s, k + 0.02).recovered);
  }
  // every tick
  const planner::PlannerOptions e = OptionsForScenario(Anticipating(CaptureAware(config_, 0.002), 0.1), s);
  const double k_every = Simulator(e, e, kmp_, model_.conventions.swing_convention).MaxPushScale(s, 0.005);
  std::printf("... every tick: %.4f\n", k_every);
  EXPECT_GE(k_every, 0.72);
  EXPECT_LT(k_every, 0.740);
}

}  // namespace
}  // namespace gaitsynth::sim
