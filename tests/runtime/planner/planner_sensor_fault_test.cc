// Sensor faults on the planner's input (issue 6): NaN CoM, a frozen estimate, CoP outside the foot, period jitter
// and bad time stamps. Each test runs the planner in closed loop (FaultLoop: the exact LIP over the true periods),
// injects one fault and checks the SensorFaultOptions policy: finite references inside the Table V bounds, the
// fault reported, the walk going on.
#include "gaitsynth/planner/planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "gaitsynth/core/error.h"
#include "runtime/planner/planner_test_util.h"

namespace gaitsynth::planner {
namespace {

using testing::FaultLoop;
using testing::FaultRecord;
using testing::kTickPeriod;
using testing::OutputFinite;
using testing::OutsideBounds;
using testing::SyntheticKmp;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Every record finite and inside the bounds; returns the number of records checked.
void ExpectSafe(const std::vector<FaultRecord>& records, const PlannerOptions& options) {
  for (std::size_t k = 0; k < records.size(); ++k) {
    ASSERT_TRUE(OutputFinite(records[k].output)) << "tick " << k;
    ASSERT_EQ(OutsideBounds(records[k].output, options.qcqp), "") << "tick " << k;
  }
}

// Largest per-axis distance of the realized footholds (support_foot at each step) from the plan's.
double MaxFootholdError(const std::vector<FaultRecord>& records, const Planner& planner) {
  double err = 0.0;
  for (const FaultRecord& r : records) {
    const Eigen::Vector2d d_ref = planner.plan().Footstep(r.output.step_index);
    err = std::max(err, (r.output.support_foot - d_ref).cwiseAbs().maxCoeff());
  }
  std::printf("largest foothold deviation from the plan: %.3g m\n", err);
  return err;
}

TEST(PlannerSensorFaults, NanComBurstIsReplacedByTheLipPredictionAndReported) {
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  // 50 ticks (0.1 s) of NaN position and velocity from t = 1.0 s, then Inf velocity for 10 ticks
  loop.Run(5 * 350, [](long k, PlannerInput* in) {
    if (k >= 500 && k < 550) in->com_position.x() = kNan, in->com_velocity.y() = kNan;
    if (k >= 900 && k < 910) in->com_velocity.x() = kInf;
  }, &records);
  ExpectSafe(records, options);
  double worst = 0.0;
  for (long k = 500; k < 550; ++k) {
    const PlannerOutput& o = records[k].output;
    ASSERT_EQ(o.status, PlannerStatus::kFaultCompensated) << k;
    ASSERT_TRUE(o.faults & kFaultNonFiniteCom) << k;
    ASSERT_TRUE(o.com_predicted) << k;
    ASSERT_FALSE(o.input_rejected) << k;
    EXPECT_NEAR(o.prediction_age_s, (k - 499) * kTickPeriod, 1e-9);
    // the loop applies the CoP reference exactly, so the prediction is the true state up to rounding
    worst = std::max({worst, (o.com_position_used - records[k].c).cwiseAbs().maxCoeff(),
                      (o.com_velocity_used - records[k].cdot).cwiseAbs().maxCoeff()});
  }
  // bound 10x the measured
  std::printf("NaN burst: largest prediction error %.3g\n", worst);
  EXPECT_LT(worst, 1e-15);  // measured 6.9e-17 (NaN burst), 4.2e-17 m (frozen): bound 10x
  EXPECT_EQ(records[550].output.status, PlannerStatus::kOk);
  EXPECT_EQ(records[905].output.faults, static_cast<std::uint32_t>(kFaultNonFiniteCom));
  const PlannerOutput& last = records.back().output;
  EXPECT_EQ(last.fault_ticks[0], 60);  // bit 0: kFaultNonFiniteCom
  EXPECT_EQ(last.num_faulted_ticks, 60);
  EXPECT_EQ(last.num_rejected, 0);
  EXPECT_EQ(last.faults_seen, static_cast<std::uint32_t>(kFaultNonFiniteCom));
  // the walk went on through the burst, on the plan (measured 2.0e-13 m, bound 10x)
  EXPECT_GE(last.step_index, 4);
  EXPECT_LT(MaxFootholdError(records, planner), 2e-12);
}

TEST(PlannerSensorFaults, LongComOutageDegradesAfterMaxPredictionAndRecovers) {
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  // 0.5 s without a CoM sample (implausible 5 m offsets, then NaN) and a forward kick during it, unseen
  const double max_age = planner.fault_options().max_prediction_s;
  loop.Run(8 * 350, [](long k, PlannerInput* in) {
    if (k >= 700 && k < 800) in->com_position.x() += 5.0;
    if (k >= 800 && k < 950) in->com_position.y() = kNan;
  }, &records, nullptr, [](double t, Eigen::Vector2d* v) {
    if (std::abs(t - 1.6) < 1e-6) v->x() += 0.1;
  });
  ExpectSafe(records, options);
  int degraded = 0;
  for (long k = 700; k < 950; ++k) {
    const PlannerOutput& o = records[k].output;
    ASSERT_TRUE(o.com_predicted) << k;
    ASSERT_TRUE(o.faults & (k < 800 ? kFaultImplausibleCom : kFaultNonFiniteCom)) << k;
    const bool expired = o.prediction_age_s > max_age + 1e-9;
    ASSERT_EQ(o.status, expired ? PlannerStatus::kDegraded : PlannerStatus::kFaultCompensated) << k;
    ASSERT_EQ((o.faults & kFaultPredictionExpired) != 0, expired) << k;
    degraded += expired;
  }
  // 0.2 s of the 0.5 s outage within the bound: 100 ticks (age 0.002 .. 0.2), the rest degraded
  EXPECT_EQ(degraded, 150);
  EXPECT_EQ(records[950].output.status, PlannerStatus::kOk);
  EXPECT_EQ(records.back().output.num_degraded_ticks, 150);
  EXPECT_NEAR(records.back().output.max_prediction_age_s, 0.5, 1e-9);
  // the unseen kick is corrected once the samples return: back on the plan at the end (2 cm: the recovery rule)
  const PlannerOutput& last = records.back().output;
  EXPECT_GE(last.step_index, 6);
  EXPECT_LT((last.support_foot - planner.plan().Footstep(last.step_index)).cwiseAbs().maxCoeff(), 0.02);
}

TEST(PlannerSensorFaults, FrozenEstimateIsDetectedAgainstTheLipPrediction) {
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  // the estimator repeats the sample of t = 1.2 s for 0.1 s (50 ticks)
  Eigen::Vector2d c0, v0;
  loop.Run(4 * 350, [&](long k, PlannerInput* in) {
    if (k == 600) c0 = in->com_position, v0 = in->com_velocity;
    if (k > 600 && k < 650) in->com_position = c0, in->com_velocity = v0;
  }, &records);
  ExpectSafe(records, options);
  long first = -1;
  for (long k = 601; k < 650; ++k) {
    if (records[k].output.faults & kFaultFrozenEstimate) {
      first = k;
      break;
    }
  }
  ASSERT_GT(first, 600);
  std::printf("frozen estimate detected after %ld ticks\n", first - 600);
  // detected when the prediction moved 2 mm or 0.02 m/s: measured after 8 ticks (the CoM moves ~0.3 mm/tick)
  EXPECT_LE(first - 600, 20);
  double worst = 0.0;
  for (long k = first; k < 650; ++k) {
    const PlannerOutput& o = records[k].output;
    ASSERT_EQ(o.status, PlannerStatus::kFaultCompensated) << k;
    ASSERT_TRUE(o.faults & kFaultFrozenEstimate) << k;
    ASSERT_TRUE(o.com_predicted) << k;
    EXPECT_NEAR(o.prediction_age_s, (k - 600) * kTickPeriod, 1e-9);  // counted from the first occurrence
    worst = std::max(worst, (o.com_position_used - records[k].c).cwiseAbs().maxCoeff());
  }
  // the prediction from the first occurrence tracks the truth (exact LIP here)
  std::printf("frozen estimate: largest prediction error %.3g\n", worst);
  EXPECT_LT(worst, 1e-15);  // measured 4.2e-17 m (frozen), 6.9e-17 (NaN burst): bound 10x
  EXPECT_EQ(records[650].output.status, PlannerStatus::kOk);
  EXPECT_LT(MaxFootholdError(records, planner), 1.5e-12);  // measured 1.5e-13 m
}

TEST(PlannerSensorFaults, EstimatorAtHalfTheTickRateIsNotFrozen) {
  // each sample is given twice (an estimator at 250 Hz): consistent with the LIP within the thresholds
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  Eigen::Vector2d c0, v0;
  loop.Run(3 * 350, [&](long k, PlannerInput* in) {
    if (k % 2 == 0) c0 = in->com_position, v0 = in->com_velocity;
    in->com_position = c0;
    in->com_velocity = v0;
  }, &records);
  ExpectSafe(records, options);
  for (const FaultRecord& r : records) ASSERT_EQ(r.output.faults & kFaultFrozenEstimate, 0u);
  EXPECT_EQ(records.back().output.faults_seen, 0u);
  EXPECT_LT(MaxFootholdError(records, planner), 1e-4);  // measured 1.1e-5 m (half-rate samples), bound 10x
}

TEST(PlannerSensorFaults, CopOutsideTheSupportPolygonIsClampedAndNonFiniteCopReplaced) {
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  // every 3rd tick a reading up to 0.5 m off, every 7th a NaN/Inf one
  loop.Run(4 * 350, [&](long k, PlannerInput* in) {
    if (k % 3 == 1) in->cop += Eigen::Vector2d(u(gen), u(gen));
    if (k % 7 == 2) in->cop.y() = (k % 2) ? kNan : -kInf;
  }, &records);
  ExpectSafe(records, options);
  int clamped = 0, replaced = 0;
  for (std::size_t k = 1; k < records.size(); ++k) {
    const PlannerOutput& o = records[k].output;
    const PlannerInput& in = records[k].input;
    ASSERT_NE(o.status, PlannerStatus::kRejectedAbsurd);
    ASSERT_FALSE(o.input_rejected);
    // the CoP used is inside the box of the support foot the QCQP solves in (after a switch on this tick)
    const Eigen::Vector2d d = o.support_foot;
    const bool right = o.support_leg == SupportLeg::kRight;
    const double py_lo = right ? -options.qcqp.p_y_max : options.qcqp.p_y_min;
    const double py_hi = right ? -options.qcqp.p_y_min : options.qcqp.p_y_max;
    const Eigen::Vector2d p = o.cop_used - d;
    ASSERT_GE(p.x(), options.qcqp.p_x_min - 1e-9) << k;
    ASSERT_LE(p.x(), options.qcqp.p_x_max + 1e-9) << k;
    ASSERT_GE(p.y(), py_lo - 1e-9) << k;
    ASSERT_LE(p.y(), py_hi + 1e-9) << k;
    if (!in.cop.allFinite()) {
      ASSERT_TRUE(o.faults & kFaultNonFiniteCop) << k;
      ++replaced;
    }
    if (o.faults & kFaultCopOutsidePolygon) ++clamped;
    // unchanged when unflagged, unless in double support (inside the hull of both feet, clamped onto the support)
    const bool double_support = o.step_switched || o.swing_state != SwingState::kSwinging ||
                                records[k - 1].output.swing_state != SwingState::kSwinging;  // lift-off tick
    if (in.cop.allFinite() && !(o.faults & kFaultCopOutsidePolygon) && !double_support) {
      ASSERT_EQ(o.cop_used, in.cop) << k;
    }
  }
  EXPECT_EQ(replaced, 200);
  EXPECT_GT(clamped, 300);  // most of the 467 outliers leave the 0.10 x 0.09 m box
  // the true-form QCQP does not use the measured CoP: the walk is unchanged, on the plan (measured 5.5e-13 m)
  EXPECT_LT(MaxFootholdError(records, planner), 5e-12);
}

TEST(PlannerSensorFaults, JitteredTickPeriodsUseTheActualTimestamps) {
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(0.001, 0.004);
  std::vector<double> periods(3000);
  for (double& p : periods) p = u(gen);
  loop.Run(3000, nullptr, &records, [&](long k) { return periods[k]; });
  ExpectSafe(records, options);
  int jitter = 0;
  std::vector<double> switches;
  for (std::size_t k = 1; k < records.size(); ++k) {
    const PlannerOutput& o = records[k].output;
    const double dt = records[k].input.t - records[k - 1].input.t;
    ASSERT_EQ((o.faults & kFaultTickJitter) != 0, std::abs(dt - 0.002) > 0.0005) << k;
    ASSERT_NE(o.status, PlannerStatus::kDegraded);
    jitter += (o.faults & kFaultTickJitter) != 0;
    if (o.step_switched) switches.push_back(o.t);
  }
  EXPECT_GT(jitter, 1500);  // 2/3 of the periods are more than 0.5 ms off 2 ms
  // steps of 0.7 s from the actual switch: each at most one period (4 ms) longer
  ASSERT_GE(switches.size(), 8u);
  for (std::size_t i = 0; i < switches.size(); ++i) {
    const double T = switches[i] - (i ? switches[i - 1] : 0.0);
    EXPECT_GE(T, 0.7 - 1e-6);
    EXPECT_LE(T, 0.7 + 0.004 + 1e-6);
  }
  // the footholds stay on the plan (measured 6.7e-5 m, bound 10x)
  EXPECT_LT(MaxFootholdError(records, planner), 7e-4);
}

TEST(PlannerSensorFaults, BackwardTimeIsRejectedAndDuplicatedTimeDoesNotAdvance) {
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  // every 50th tick a stamp 1 ms before the previous one, every 50th + 25 a duplicate of the previous stamp
  loop.Run(5 * 350, [](long k, PlannerInput* in) {
    if (k > 0 && k % 50 == 0) in->t -= 0.003;
    if (k % 50 == 25) in->t -= 0.002;
  }, &records);
  ExpectSafe(records, options);
  for (std::size_t k = 1; k < records.size(); ++k) {
    const PlannerOutput& o = records[k].output;
    const PlannerOutput& before = records[k - 1].output;
    if (k % 50 == 0) {
      ASSERT_EQ(o.status, PlannerStatus::kRejectedTime) << k;
      ASSERT_TRUE(o.input_rejected);
      ASSERT_EQ(o.faults, static_cast<std::uint32_t>(kFaultTimeBackwards)) << k;
      ASSERT_EQ(o.cop_reference, before.cop_reference);  // held
      ASSERT_EQ(o.t, before.t);
    } else if (k % 50 == 25) {
      ASSERT_EQ(o.status, PlannerStatus::kFaultCompensated) << k;
      ASSERT_EQ(o.faults, static_cast<std::uint32_t>(kFaultDuplicateTime)) << k;
      ASSERT_NEAR(o.t_e, before.t_e, 1e-12) << k;  // t_k - 2 ms is t_(k-1) up to rounding
    }
  }
  const PlannerOutput& last = records.back().output;
  EXPECT_EQ(last.num_rejected, 34);
  EXPECT_EQ(last.fault_ticks[8], 34);  // kFaultTimeBackwards
  EXPECT_EQ(last.fault_ticks[7], 35);  // kFaultDuplicateTime
  // a rejected tick after a gap, a NaN stamp
  PlannerInput in = records.back().input;
  PlannerOutput out;
  in.t = last.t + 0.5;
  planner.Tick(in, &out);
  EXPECT_EQ(out.faults, static_cast<std::uint32_t>(kFaultTimeGap));
  EXPECT_EQ(out.status, PlannerStatus::kRejectedTime);
  in.t = kNan;
  planner.Tick(in, &out);
  EXPECT_EQ(out.faults, static_cast<std::uint32_t>(kFaultNonFiniteTime));
  EXPECT_EQ(out.status, PlannerStatus::kRejectedNonFinite);
  EXPECT_TRUE(OutputFinite(out));
  // the walk went on, on the plan (measured 5.6e-5 m, bound 10x)
  EXPECT_GE(last.step_index, 4);
  EXPECT_LT(MaxFootholdError(records, planner), 6e-4);
}

TEST(PlannerSensorFaults, EveryFaultAtOnceKeepsTheReferencesSafe) {
  // all faults mixed, seeded: NaN/Inf in any channel, frozen windows, implausible values, CoP outliers, jitter,
  // duplicated and backward stamps
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  std::mt19937_64 gen(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Vector2d c0, v0;
  long frozen_until = -1;
  auto corrupt = [&](long k, PlannerInput* in) {
    if (k < frozen_until) {
      in->com_position = c0;
      in->com_velocity = v0;
    } else if (u(gen) < 0.005) {
      frozen_until = k + 30;
      c0 = in->com_position;
      v0 = in->com_velocity;
    }
    const double r = u(gen);
    if (r < 0.01) in->com_position.x() = kNan;
    else if (r < 0.02) in->com_velocity.y() = -kInf;
    else if (r < 0.03) in->com_velocity.x() += 40.0;
    if (u(gen) < 0.05) in->cop += Eigen::Vector2d(u(gen) - 0.5, u(gen) - 0.5);
    if (u(gen) < 0.01) in->cop.x() = kNan;
    if (u(gen) < 0.01) in->t -= 0.0015;
  };
  std::vector<double> periods(6000);
  for (double& p : periods) p = 0.001 + 0.003 * u(gen);
  loop.Run(6000, corrupt, &records, [&](long k) { return periods[k]; });
  ExpectSafe(records, options);
  const PlannerOutput& last = records.back().output;
  const std::uint32_t expected = kFaultNonFiniteCom | kFaultImplausibleCom | kFaultFrozenEstimate |
                                 kFaultNonFiniteCop | kFaultCopOutsidePolygon | kFaultTickJitter |
                                 kFaultTimeBackwards;
  EXPECT_EQ(last.faults_seen & expected, expected);
  EXPECT_EQ(last.num_degraded_ticks, 0);
  EXPECT_GE(last.step_index, 13);
  EXPECT_LT(MaxFootholdError(records, planner), 5e-3);  // measured 4.2e-4 m, bound 10x
}

// The ticks at which the fault-free closed loop switches the step (the walk is deterministic, and the true-form
// QCQP does not use the measured CoP, so CoP corruptions do not move them).
std::vector<long> SwitchTicks(const PlannerOptions& options, int ticks) {
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  loop.Run(ticks, nullptr, &records);
  std::vector<long> switches;
  for (std::size_t k = 0; k < records.size(); ++k) {
    if (records[k].output.step_switched) switches.push_back(static_cast<long>(k));
  }
  return switches;
}

// True if p is inside the Table V box of the support foot of output o (mirrored for the right foot), +- tol.
bool InSupportBox(const PlannerOutput& o, const PlannerOptions& options, const Eigen::Vector2d& p, double tol) {
  const bool right = o.support_leg == SupportLeg::kRight;
  const Eigen::Vector2d l = p - o.support_foot;
  const qcqp::QcqpOptions& q = options.qcqp;
  const double py_lo = right ? -q.p_y_max : q.p_y_min, py_hi = right ? -q.p_y_min : q.p_y_max;
  return l.x() >= q.p_x_min - tol && l.x() <= q.p_x_max + tol && l.y() >= py_lo - tol && l.y() <= py_hi + tol;
}

// The measured CoP follows the applied one with a first-order lag of time constant tau (a force-sensor filter, an
// ankle that tracks the reference late): after a switch it stays on the old foot for several ticks. tau = 4 ms
// (a 40 Hz filter): 61 % of the jump is left at the switch tick, 3.7e-7 of it at lift-off 0.05 s later (double
// support is 0.1 T = 0.05 s here; a reading still off the stance foot in single support is a fault: a CoP
// cannot be there once the other foot is in the air).
void RunWithCopLag(Planner* planner, double tau, std::vector<FaultRecord>* records) {
  FaultLoop loop(planner);
  Eigen::Vector2d lag = planner->ReferenceStateAt(0.0).cop;
  const double a = 1.0 - std::exp(-kTickPeriod / tau);
  loop.Run(6 * 350, [&](long, PlannerInput* in) {
    lag += a * (in->cop - lag);  // in->cop: the CoP reference applied over the last tick
    in->cop = lag;
  }, records);
}

TEST(PlannerSensorFaults, CopLaggingInDoubleSupportIsNotAFaultAndIsHandedOnInTheNewSupportFrame) {
  // the true form (the default) only: the linearized form drifts sideways by ~0.1 m per step in this loop with
  // or without a lag, and with the fault policy off as well (measured: 0.15 m off by step 3), a property of that
  // form here, not of the CoP it is given
  for (const qcqp::BilinearForm form : {qcqp::BilinearForm::kTrue}) {
    PlannerOptions options;
    options.qcqp.bilinear_form = form;
    std::vector<FaultRecord> records;
    Planner planner(options, SyntheticKmp());
    RunWithCopLag(&planner, 0.004, &records);
    ExpectSafe(records, options);
    int switches = 0;
    double worst_outside = 0.0;  // how far the lagging reading was from the support box at a switch
    for (std::size_t k = 1; k < records.size(); ++k) {
      const PlannerOutput& o = records[k].output;
      ASSERT_EQ(o.faults, 0u) << k << " t_e " << o.t_e;
      ASSERT_EQ(o.status, PlannerStatus::kOk) << k;
      // what the QCQP got is on the foot it solves for (a reading within cop_tolerance of it is kept as is)
      ASSERT_TRUE(InSupportBox(o, options, o.cop_used, planner.fault_options().cop_tolerance)) << k;
      if (o.step_switched) {
        ++switches;
        const Eigen::Vector2d l = records[k].input.cop - o.support_foot;
        worst_outside = std::max(worst_outside, std::abs(l.x()));
      }
    }
    std::printf("CoP lag (form %d): %d switches, the reading was up to %.3f m from the new support foot\n",
                static_cast<int>(form), switches, worst_outside);
    EXPECT_GE(switches, 5);
    EXPECT_GT(worst_outside, 0.05);  // the lag is real: the reading was on the old foot (measured 0.10 m)
    // the walk is on the plan: the true form does not use the CoP (measured 2.9e-15 m, as without the lag)
    EXPECT_LT(MaxFootholdError(records, planner), 2e-12);
  }
}

TEST(PlannerSensorFaults, CopOutsideBothFeetAtASwitchIsFlaggedAndOneBetweenThemIsNot) {
  const PlannerOptions options;
  const std::vector<long> switches = SwitchTicks(options, 5 * 350);
  ASSERT_GE(switches.size(), 4u);
  // pass 1: at each switch tick the reading is 0.4 m beside both feet (outside their hull); pass 2: halfway
  // between the old and the new support foot (inside the hull, outside both boxes)
  for (int pass = 0; pass < 2; ++pass) {
    Planner planner(options, SyntheticKmp());
    FaultLoop loop(&planner);
    std::vector<FaultRecord> records;
    loop.Run(5 * 350, [&](long k, PlannerInput* in) {
      if (std::find(switches.begin(), switches.end(), k) == switches.end()) return;
      // before this tick: the support foot and the landing it switches to
      const PlannerOutput& before = planner.last_output();
      in->cop = pass == 0 ? Eigen::Vector2d(in->cop + Eigen::Vector2d(0.0, 0.4))
                          : Eigen::Vector2d(0.5 * (before.support_foot + before.next_footstep));
    }, &records);
    ExpectSafe(records, options);
    for (long k : switches) {
      const PlannerOutput& o = records[k].output;
      ASSERT_TRUE(o.step_switched) << k;
      ASSERT_TRUE(InSupportBox(o, options, o.cop_used, 1e-12)) << k;
      if (pass == 0) {
        ASSERT_EQ(o.faults, static_cast<std::uint32_t>(kFaultCopOutsidePolygon)) << k;
        ASSERT_EQ(o.status, PlannerStatus::kFaultCompensated) << k;
      } else {
        ASSERT_FALSE(InSupportBox(records[k - 1].output, options, records[k].input.cop, 0.0)) << k;
        ASSERT_EQ(o.faults, 0u) << k;
      }
    }
    if (pass == 0) {
      EXPECT_EQ(records.back().output.fault_ticks[5], static_cast<int>(switches.size()));
    }
    EXPECT_LT(MaxFootholdError(records, planner), 2e-12);  // the true form: the walk is unchanged
  }
}

TEST(PlannerSensorFaults, NanBurstAcrossAStepSwitchKeepsThePredictionExact) {
  // 50 ticks of NaN CoM centred on the second switch: the prediction crosses the CoP jump from the old foot to
  // the new one (cop_applied_ is the world-frame reference of each tick, so the jump is followed exactly)
  const PlannerOptions options;
  const std::vector<long> switches = SwitchTicks(options, 5 * 350);
  ASSERT_GE(switches.size(), 2u);
  const long s = switches[1], k0 = s - 25, k1 = s + 25;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  loop.Run(5 * 350, [&](long k, PlannerInput* in) {
    if (k >= k0 && k < k1) in->com_position.y() = kNan;
  }, &records);
  ExpectSafe(records, options);
  ASSERT_TRUE(records[s].output.step_switched);
  double worst = 0.0;
  for (long k = k0; k < k1; ++k) {
    const PlannerOutput& o = records[k].output;
    ASSERT_EQ(o.status, PlannerStatus::kFaultCompensated) << k;
    ASSERT_TRUE(o.com_predicted) << k;
    worst = std::max({worst, (o.com_position_used - records[k].c).cwiseAbs().maxCoeff(),
                      (o.com_velocity_used - records[k].cdot).cwiseAbs().maxCoeff()});
  }
  std::printf("NaN burst across a switch: largest prediction error %.3g\n", worst);
  // the same bound as within a step: the loop applies the CoP reference exactly, the prediction integrates the
  // same eq. (3) over the same intervals, only rounding differs: measured 1.7e-16 (3 ulp of the ~0.3-0.6 m world
  // coordinates there, vs 6.9e-17 within the first step), so the within-step bound 1e-15 is kept (6x)
  EXPECT_LT(worst, 1e-15);
  EXPECT_LT(MaxFootholdError(records, planner), 2e-12);
}

TEST(PlannerSensorFaults, FrozenSampleInterruptedAcrossASwitchIsPredictedWithEachFootsCop) {
  // the estimator's sample of 10 ticks before a switch, then NaN until 10 ticks after it, then that sample again
  // (stuck): the prediction from its first occurrence must follow the CoP of the old foot, then of the new one
  const PlannerOptions options;
  const std::vector<long> switches = SwitchTicks(options, 5 * 350);
  ASSERT_GE(switches.size(), 2u);
  const long s = switches[1], k_first = s - 10, k_back = s + 10, k_end = s + 40;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  Eigen::Vector2d c0, v0;
  loop.Run(5 * 350, [&](long k, PlannerInput* in) {
    if (k == k_first) c0 = in->com_position, v0 = in->com_velocity;
    if (k > k_first && k < k_back) in->com_position.x() = kNan;
    if (k >= k_back && k < k_end) in->com_position = c0, in->com_velocity = v0;
  }, &records);
  ExpectSafe(records, options);
  double worst = 0.0;
  for (long k = k_back; k < k_end; ++k) {
    const PlannerOutput& o = records[k].output;
    // the prediction moved ~20 ticks x 0.3 mm > 2 mm: frozen from the first repetition
    ASSERT_TRUE(o.faults & kFaultFrozenEstimate) << k;
    ASSERT_TRUE(o.com_predicted) << k;
    EXPECT_NEAR(o.prediction_age_s, (k - k_first) * kTickPeriod, 1e-9);
    worst = std::max({worst, (o.com_position_used - records[k].c).cwiseAbs().maxCoeff(),
                      (o.com_velocity_used - records[k].cdot).cwiseAbs().maxCoeff()});
  }
  std::printf("frozen across a switch: largest prediction error %.3g\n", worst);
  // exact up to rounding, as within a step (the old code propagated the whole interval with the new foot's CoP:
  // an error of omega^2 |s| t^2 / 2 ~ 2 mm after 40 ms); measured 1.7e-16, the same 1e-15 bound (6x)
  EXPECT_LT(worst, 1e-15);
  EXPECT_LT(MaxFootholdError(records, planner), 2e-12);
}

TEST(PlannerSensorFaults, TimeGapIsRejectedOnceThenThePlannerReanchorsAndWalksOn) {
  // 0.3 s without a tick from t = 1.0 s (the loop holds the last CoP reference over it, like a controller would),
  // then normal ticks; and a single stamp 1 s in the future at t = 3.0 s
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp());
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  loop.Run(6 * 350, [](long k, PlannerInput* in) {
    if (k == 1350) in->t += 1.0;
  }, &records, [](long k) { return k == 500 ? 0.3 : kTickPeriod; });
  ExpectSafe(records, options);
  // the first tick after the gap: rejected, held (one stamp beyond the gap could be a corrupted one)
  const PlannerOutput& first = records[501].output;
  EXPECT_EQ(first.status, PlannerStatus::kRejectedTime);
  EXPECT_EQ(first.faults, static_cast<std::uint32_t>(kFaultTimeGap));
  EXPECT_EQ(first.cop_reference, records[500].output.cop_reference);
  // the second: confirmed, processed on its sample
  const PlannerOutput& second = records[502].output;
  EXPECT_EQ(second.status, PlannerStatus::kFaultCompensated);
  EXPECT_EQ(second.faults, static_cast<std::uint32_t>(kFaultTimeGap));
  EXPECT_FALSE(second.input_rejected);
  EXPECT_FALSE(second.com_predicted);
  EXPECT_NEAR(second.t, records[502].input.t, 0.0);
  EXPECT_TRUE(second.solved);
  // afterwards every tick is used; the future stamp alone is rejected
  for (std::size_t k = 503; k < records.size(); ++k) {
    const PlannerOutput& o = records[k].output;
    if (k == 1350) {
      ASSERT_EQ(o.status, PlannerStatus::kRejectedTime) << k;
      ASSERT_EQ(o.faults, static_cast<std::uint32_t>(kFaultTimeGap)) << k;
    } else {
      ASSERT_FALSE(o.input_rejected) << k;
      ASSERT_EQ(o.faults & kFaultTimeGap, 0u) << k;
    }
  }
  const PlannerOutput& last = records.back().output;
  EXPECT_EQ(last.num_rejected, 2);
  EXPECT_GE(last.step_index, 6);
  // the 0.3 s of a held CoP let the DCM drift; the planner recovers it: back on the plan (the recovery rule's
  // 2 cm) within the run
  const double end_err = (last.support_foot - planner.plan().Footstep(last.step_index)).cwiseAbs().maxCoeff();
  std::printf("after a 0.3 s gap: foothold off the plan by %.3g m at step %d\n", end_err, last.step_index);
  EXPECT_LT(end_err, 0.02);

  // with gap_confirm_ticks = 1 the first tick after the gap is used
  SensorFaultOptions at_once;
  at_once.gap_confirm_ticks = 1;
  Planner planner1(options, SyntheticKmp(), SwingSafetyOptions(), at_once);
  FaultLoop loop1(&planner1);
  std::vector<FaultRecord> records1;
  loop1.Run(600, nullptr, &records1, [](long k) { return k == 500 ? 0.3 : kTickPeriod; });
  EXPECT_EQ(records1[501].output.status, PlannerStatus::kFaultCompensated);
  EXPECT_EQ(records1[501].output.faults, static_cast<std::uint32_t>(kFaultTimeGap));
  EXPECT_EQ(records1.back().output.num_rejected, 0);
  ExpectSafe(records1, options);
}

TEST(PlannerSensorFaults, DisabledPolicyRejectsAndHoldsAsBefore) {
  SensorFaultOptions off;
  off.enabled = false;
  const PlannerOptions options;
  Planner planner(options, SyntheticKmp(), SwingSafetyOptions(), off);
  FaultLoop loop(&planner);
  std::vector<FaultRecord> records;
  loop.Run(600, [](long k, PlannerInput* in) {
    if (k >= 500 && k < 520) in->com_position.x() = kNan;
  }, &records);
  for (long k = 500; k < 520; ++k) {
    ASSERT_EQ(records[k].output.status, PlannerStatus::kRejectedNonFinite);
    ASSERT_EQ(records[k].output.cop_reference, records[499].output.cop_reference);
    ASSERT_EQ(records[k].output.faults, 0u);
  }
  EXPECT_EQ(records.back().output.num_rejected, 20);
}

TEST(PlannerSensorFaults, InvalidFaultOptionsThrowNamingTheField) {
  SensorFaultOptions o;
  o.max_prediction_s = 0.0;
  try {
    Planner planner(PlannerOptions(), SyntheticKmp(), SwingSafetyOptions(), o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "SensorFaultOptions: faults.max_prediction_s = 0 violates in (0, 10]");
  }
  o = SensorFaultOptions();
  o.freeze_velocity_threshold = -1.0;
  std::string error;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_EQ(error, "faults.freeze_velocity_threshold = -1 violates in (0, 10]");
  o = SensorFaultOptions();
  o.gap_confirm_ticks = 0;
  EXPECT_FALSE(o.Validate(&error));
  EXPECT_EQ(error, "faults.gap_confirm_ticks = 0 violates in [1, 1000]");
  EXPECT_TRUE(SensorFaultOptions().Validate(&error));
  EXPECT_STREQ(SensorFaultName(kFaultFrozenEstimate), "frozen_estimate");
  EXPECT_STREQ(SensorFaultName(1u << 30), "");
  EXPECT_STREQ(ToString(PlannerStatus::kDegraded), "degraded");
}

}  // namespace
}  // namespace gaitsynth::planner
