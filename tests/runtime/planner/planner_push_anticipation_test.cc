// Push anticipation (issue 15, LoopOptions::push_anticipation_s): the planner's estimate of an external force
// from the CoM's deviation from the LIP prediction, the solve it triggers, and what it leaves alone. Each test
// closes the planner around an exact LIP with a held external force (lip::PropagateAxisWithForce, independent of
// the planner's estimator, which inverts the velocity's deviation).
#include "gaitsynth/planner/planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <tuple>
#include <vector>

#include "gaitsynth/lip/lip_model.h"
#include "runtime/planner/planner_test_util.h"
#include "testing/allocation_counter.h"

namespace gaitsynth::planner {
namespace {

using testing::kTickPeriod;
using testing::SyntheticKmp;

using testing::HeldPush;
using testing::RunWithPush;

PlannerOptions Anticipating(double h) {
  PlannerOptions o;
  o.planner.push_anticipation_s = h;
  return o;
}

// 2.0 m/s^2 forward, -1.5 m/s^2 sideways (138 N and 104 N on 69 kg) over 0.1 s from t = 2.3 s (0.2 s into the
// 4th step, mid-swing)
HeldPush ThePush() {
  HeldPush p;
  p.first = 1150;
  p.last = 1199;
  p.a = Eigen::Vector2d(2.0, -1.5);
  return p;
}

TEST(PlannerPushAnticipation, EstimatesAHeldForceExactlyFromItsSecondTickAndNothingElse) {
  Planner planner(Anticipating(0.1), SyntheticKmp());
  std::vector<PlannerOutput> out;
  const HeldPush push = ThePush();
  RunWithPush(&planner, 1500, push, &out);
  double worst = 0.0;
  for (long k = 0; k < 1500; ++k) {
    const Eigen::Vector2d& a = out[k].push_acceleration;
    // tick k sees the interval before it; the first pushed interval alone is not yet a lasting push
    const bool pushed = k >= push.first + 2 && k <= push.last + 1;
    if (pushed) {
      worst = std::max(worst, (a - push.a).cwiseAbs().maxCoeff());
    } else {
      ASSERT_EQ(a.x(), 0.0) << "tick " << k;
      ASSERT_EQ(a.y(), 0.0) << "tick " << k;
    }
  }
  std::printf("largest estimation error over the push: %.3g m/s^2\n", worst);
  // rounding of the velocity's deviation (~1e-16 m/s) over sinh(omega dt)/omega = 2 ms: measured 2.5e-13
  EXPECT_LT(worst, 1e-11);
}

TEST(PlannerPushAnticipation, SolvesOnTheTickThePushIsDetectedAndAtItsEnd) {
  // Sec. V's 0.05 s period: without anticipation the push at 2.0 s waits for the next periodic solve
  Planner planner(Anticipating(0.1), SyntheticKmp());
  std::vector<PlannerOutput> out;
  const HeldPush push = ThePush();
  RunWithPush(&planner, 1500, push, &out);
  const long detected = push.first + 2, ended = push.last + 2;
  EXPECT_TRUE(out[detected].solved);
  EXPECT_EQ(out[detected].push_acceleration_at_solve, out[detected].push_acceleration);
  EXPECT_TRUE(out[ended].solved);
  EXPECT_EQ(out[ended].push_acceleration_at_solve, Eigen::Vector2d::Zero());
  // in between only the periodic solves (every 25 ticks)
  int solves = 0;
  for (long k = detected + 1; k < ended; ++k) solves += out[k].solved ? 1 : 0;
  EXPECT_LE(solves, 3);
}

TEST(PlannerPushAnticipation, MovesTheCopTowardsThePushBeforeTheNextPeriodicSolve) {
  Planner off(PlannerOptions(), SyntheticKmp()), on(Anticipating(0.1), SyntheticKmp());
  std::vector<PlannerOutput> a, b;
  const HeldPush push = ThePush();
  RunWithPush(&off, 1300, push, &a);
  RunWithPush(&on, 1300, push, &b);
  // 10 ms after the onset: the CoP forward and to the right (the push's direction in the support frame) with
  // anticipation; without it still the CoP of the last periodic solve
  const long k = push.first + 5;
  const Eigen::Vector2d before = a[push.first].cop_reference;
  EXPECT_EQ(a[k].cop_reference, before);
  EXPECT_GT(b[k].cop_reference.x() - before.x(), 0.01);
  EXPECT_LT(b[k].cop_reference.y() - before.y(), -0.01);
}

TEST(PlannerPushAnticipation, WithoutAPushTheOutputsAreBitwiseThoseWithoutAnticipation) {
  Planner off(PlannerOptions(), SyntheticKmp()), on(Anticipating(0.1), SyntheticKmp());
  std::vector<PlannerOutput> a, b;
  RunWithPush(&off, 3500, HeldPush(), &a);
  RunWithPush(&on, 3500, HeldPush(), &b);
  for (long k = 0; k < 3500; ++k) {
    ASSERT_EQ(b[k].push_acceleration, Eigen::Vector2d::Zero()) << k;
    ASSERT_EQ(a[k].solved, b[k].solved) << k;
    ASSERT_EQ(std::memcmp(&a[k].step, &b[k].step, sizeof(StepParameters)), 0) << k;
    ASSERT_EQ(a[k].cop_reference, b[k].cop_reference) << k;
    ASSERT_EQ(a[k].swing_foot_position, b[k].swing_foot_position) << k;
  }
  // off: no estimate even under the push
  std::vector<PlannerOutput> c;
  Planner off2(PlannerOptions(), SyntheticKmp());
  RunWithPush(&off2, 1300, ThePush(), &c);
  for (const PlannerOutput& o : c) ASSERT_EQ(o.push_acceleration, Eigen::Vector2d::Zero());
}

TEST(PlannerPushAnticipation, AnImpulseIsNotTakenForAHeldForce) {
  // a velocity step of 0.2 m/s in one tick (an impact): 100 m/s^2 over one interval, nothing after
  Planner planner(Anticipating(0.1), SyntheticKmp());
  std::vector<PlannerOutput> out;
  HeldPush impulse;
  impulse.first = impulse.last = 1000;
  impulse.a = Eigen::Vector2d(100.0, 0.0);
  RunWithPush(&planner, 1200, impulse, &out);
  for (const PlannerOutput& o : out) ASSERT_EQ(o.push_acceleration, Eigen::Vector2d::Zero()) << o.t;
}

// White noise of 5 mm/s on the measured velocity reads as a random force of ~3.5 m/s^2 per tick: the detection
// threshold rises to 4x the estimate's noise instead (before, anticipating it made the LIP walk fall within 0.8 s),
// so the walk is the one without anticipation up to the rare detections left.
TEST(PlannerPushAnticipation, SensorNoiseRaisesTheThresholdInsteadOfReadingAsAPush) {
  Planner off(PlannerOptions(), SyntheticKmp()), on(Anticipating(0.1), SyntheticKmp());
  std::vector<PlannerOutput> a, b;
  RunWithPush(&off, 3500, HeldPush(), &a, 0.005);
  RunWithPush(&on, 3500, HeldPush(), &b, 0.005);
  int detected = 0;
  double threshold = 0.0, deviation = 0.0;
  for (std::size_t k = 500; k < b.size(); ++k) {
    detected += b[k].push_acceleration.any() ? 1 : 0;
    threshold = std::max(threshold, b[k].push_threshold.minCoeff());
    deviation = std::max(deviation, (b[k].support_foot - a[k].support_foot).cwiseAbs().maxCoeff());
  }
  const double min_threshold = b.back().push_threshold.minCoeff();
  std::printf("threshold %.2f (max %.2f) m/s^2, %d of %zu ticks detected, foothold deviation %.3g m\n",
              min_threshold, threshold, detected, b.size() - 500, deviation);
  // measured 17.3: 4 x sqrt(3) 5 mm/s / 2 ms (consecutive estimates share a sample, so their change overstates white
  // noise by sqrt(3/2): conservative)
  EXPECT_GT(min_threshold, 10.0);
  EXPECT_LT(detected, 10);
  EXPECT_LT(deviation, 0.01);
}

TEST(PlannerPushAnticipation, TickAllocatesNothingThroughAPush) {
  Planner planner(Anticipating(0.1), SyntheticKmp());
  RunWithPush(&planner, 10, HeldPush(), nullptr);  // warm-up
  planner.Reset(0.0);
  const long n = gaitsynth::testing::AllocationsDuring([&] { RunWithPush(&planner, 2000, ThePush(), nullptr); });
  EXPECT_EQ(n, 0);
  // the periodic solves (0.05 s) outside the landed phases, and the two of the push
  EXPECT_GT(planner.last_output().num_solves, 60);
}

TEST(PlannerPushAnticipation, OptionsOutOfRangeAreRejectedNamingTheField) {
  for (const auto& [h, threshold, field] :
       {std::tuple<double, double, const char*>{-0.1, 0.5, "planner.push_anticipation_s"},
        {1.5, 0.5, "planner.push_anticipation_s"},
        {NAN, 0.5, "planner.push_anticipation_s"},
        {0.2, 0.0, "planner.push_detection_threshold"},
        {0.2, -1.0, "planner.push_detection_threshold"}}) {
    PlannerOptions o;
    o.planner.push_anticipation_s = h;
    o.planner.push_detection_threshold = threshold;
    std::string error;
    EXPECT_FALSE(o.Validate(&error)) << h << " " << threshold;
    EXPECT_NE(error.find(field), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace gaitsynth::planner
