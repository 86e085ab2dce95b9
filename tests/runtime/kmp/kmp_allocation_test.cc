// Per-tick KMP calls allocate nothing, counted by the shared allocation counter
// (tests/testing/allocation_counter.h: the C allocator, which Eigen uses, and
// operator new; through the sanitizer's hooks in the ASan build).
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/kmp/swing_trajectory.h"
#include "runtime/kmp/kmp_test_models.h"
#include "testing/allocation_counter.h"

namespace gaitsynth {
namespace {

TEST(KmpAllocation, CounterSeesAllocations) {
  // negative control: the counter works for operator new and for Eigen's heap
  // storage
  std::vector<double> *v = nullptr;
  Eigen::MatrixXd m;
  const long n = testing::AllocationsDuring([&] {
    v = new std::vector<double>(100);
    m = Eigen::MatrixXd::Random(20, 20);
  });
  EXPECT_GE(n, 3);
  delete v;
  EXPECT_GT(m.norm(), 0.0);
}

TEST(KmpAllocation, PerTickCallsDoNotAllocate) {
  const Kmp kmp(testing::MakeSyntheticModel());
  KmpAdaptation w(kmp);
  const Eigen::Vector3d hard = Eigen::Vector3d::Constant(1e-8);
  const KmpDesiredPoint points[3] = {
      MakeKmpDesiredPoint(0.0, {-0.1, 0, 0}, {0, 0, 0.3}, hard, hard),
      MakeKmpDesiredPoint(0.43, {0, 0.02, 0.08}, {0.3, 0, 0}, hard, hard),
      MakeKmpDesiredPoint(1.0, {0.12, 0, 0}, {0, 0, 0}, hard, hard)};
  const double phases[3] = {0.0, 0.43, 1.0};
  Vector6d means[3];
  Matrix6d covs[3];
  for (int j = 0; j < 3; ++j)
    means[j] = points[j].mean, covs[j] = points[j].covariance;
  Eigen::Vector3d p, v;
  Vector6d xi;
  Matrix6d cov;
  double sink = 0.0;

  const long n = testing::AllocationsDuring([&] {
    EXPECT_EQ(w.SetDesiredPhases(phases, 3), KmpStatus::kOk);
    EXPECT_EQ(w.SetDesiredValues(means, covs), KmpStatus::kOk);
    EXPECT_EQ(w.Adapt(points, 3), KmpStatus::kOk);
    for (int i = 0; i <= 100; ++i) {
      EXPECT_EQ(w.Query(i / 100.0, &p, &v), KmpStatus::kOk);
      EXPECT_EQ(w.QueryMean(i / 100.0, &xi), KmpStatus::kOk);
      sink += p.sum() + v.sum() + xi.sum();
    }
    EXPECT_EQ(w.QueryCovariance(0.3, &cov), KmpStatus::kOk);
    const double moved[3] = {0.21, 0.43, 1.0};
    EXPECT_EQ(w.SetDesiredPhases(moved, 3), KmpStatus::kOk);
    EXPECT_EQ(w.SetDesiredPhases(phases, 3), KmpStatus::kOk);
    EXPECT_EQ(w.SetDesiredValues(means, covs), KmpStatus::kOk);
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink + cov.sum()));
}

// The re-use paths (cached Schur factor, new covariance, fewer points, Clear) and the exp-per-center query of
// non-uniform phases allocate nothing either.
TEST(KmpAllocation, ReusePathsAndNonUniformQueryDoNotAllocate) {
  testing::SyntheticOptions o;
  o.uniform = false;
  const Kmp kmp(testing::MakeSyntheticModel(o));
  ASSERT_FALSE(kmp.uniform_grid());
  KmpAdaptation w(kmp);
  const Eigen::Vector3d hard = Eigen::Vector3d::Constant(1e-8);
  const KmpDesiredPoint points[3] = {
      MakeKmpDesiredPoint(0.0, {-0.1, 0, 0}, {0, 0, 0.3}, hard, hard),
      MakeKmpDesiredPoint(0.43, {0, 0.02, 0.08}, {0.3, 0, 0}, hard, hard),
      MakeKmpDesiredPoint(1.0, {0.12, 0, 0}, {0, 0, 0}, hard, hard)};
  Vector6d means[3];
  Matrix6d covs[3];
  for (int j = 0; j < 3; ++j) means[j] = points[j].mean, covs[j] = points[j].covariance;
  Eigen::Vector3d p, v;
  double sink = 0.0;
  const long n = testing::AllocationsDuring([&] {
    EXPECT_EQ(w.Adapt(points, 3), KmpStatus::kOk);
    means[1](2) = 0.09;
    EXPECT_EQ(w.SetDesiredValues(means, covs), KmpStatus::kOk);  // re-used factor
    covs[1](2, 2) = 2e-8;
    EXPECT_EQ(w.SetDesiredValues(means, covs), KmpStatus::kOk);  // new covariance: refactorization
    EXPECT_EQ(w.Adapt(points, 2), KmpStatus::kOk);
    w.Clear();
    EXPECT_EQ(w.Adapt(points, 3), KmpStatus::kOk);
    for (int i = 0; i <= 100; ++i) {
      EXPECT_EQ(w.Query(i / 100.0, &p, &v), KmpStatus::kOk);
      sink += p.sum() + v.sum();
    }
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(KmpAllocation, SwingTrajectoryDoesNotAllocate) {
  const Kmp kmp(testing::MakeSyntheticModel());
  SwingTrajectory swing(kmp);
  SwingTargets targets;
  targets.via_position = {0.0, 0.02, 0.07};
  targets.via_velocity = {0.3, 0.0, 0.0};
  targets.end_position = {0.1, 0.0, 0.0};
  Eigen::Vector3d p, v;
  Matrix6d cov;
  const long n = testing::AllocationsDuring([&] {
    EXPECT_EQ(swing.Start(0.7, {-0.1, 0.0, 0.0}, {0.0, 0.0, 0.0}, targets),
              KmpStatus::kOk);
    EXPECT_EQ(swing.Evaluate(0.2, &p, &v), KmpStatus::kOk);
    targets.end_position.x() = 0.15;
    EXPECT_EQ(swing.Replan(0.2, 0.6, p, v, targets), KmpStatus::kOk);
    EXPECT_EQ(swing.Evaluate(0.3, &p, &v), KmpStatus::kOk);
    EXPECT_EQ(swing.EvaluateCovariance(0.3, &cov), KmpStatus::kOk);
  });
  EXPECT_EQ(n, 0);
  EXPECT_TRUE(p.allFinite() && v.allFinite() && cov.allFinite());
}

} // namespace
} // namespace gaitsynth
