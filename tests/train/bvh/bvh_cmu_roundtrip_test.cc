// Cross-check of the BVH import and the ASF/AMC forward kinematics: CMU trials of subject 08 written as BVH
// (bvh_writer.h) and read back by assimp give the joint positions of the project's own forward kinematics.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include <Eigen/Geometry>

#include "gaitsynth/core/error.h"
#include "gaitsynth/train/bvh/bvh_import.h"
#include "gaitsynth/train/bvh/bvh_writer.h"
#include "gaitsynth/train/mocap/amc_parser.h"
#include "gaitsynth/train/mocap/asf_parser.h"
#include "gaitsynth/train/mocap/forward_kinematics.h"

namespace gaitsynth::train {
namespace {

namespace fs = std::filesystem;

std::string Cmu08(const std::string& file) { return std::string(GAITSYNTH_SOURCE_DIR) + "/datasets/cmu/08/" + file; }

Eigen::Matrix3d Rot(int axis, double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
}

TEST(BvhRotationOrder, ReversesTheDofOrderAndAppendsTheMissingAxes) {
  using A = std::array<int, 3>;
  EXPECT_EQ(BvhRotationOrder({Dof::kRx, Dof::kRy, Dof::kRz}), (A{2, 1, 0}));
  EXPECT_EQ(BvhRotationOrder({Dof::kTx, Dof::kTy, Dof::kTz, Dof::kRx, Dof::kRy, Dof::kRz}), (A{2, 1, 0}));
  EXPECT_EQ(BvhRotationOrder({Dof::kRx}), (A{0, 1, 2}));
  EXPECT_EQ(BvhRotationOrder({Dof::kRx, Dof::kRz}), (A{2, 0, 1}));
  EXPECT_EQ(BvhRotationOrder({Dof::kRz, Dof::kRx, Dof::kRy}), (A{1, 0, 2}));
  EXPECT_EQ(BvhRotationOrder({}), (A{0, 1, 2}));
}

TEST(BvhEulerAngles, RecomposeEveryOrderIncludingGimbalLock) {
  const std::array<std::array<int, 3>, 6> orders = {{{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.1, 3.1);
  double worst = 0.0;
  for (const auto& order : orders) {
    for (int trial = 0; trial < 200; ++trial) {
      // every 10th rotation sits at gimbal lock (middle angle +-90 deg)
      const double b = trial % 10 == 0 ? (trial % 20 == 0 ? 1 : -1) * M_PI / 2 : angle(rng) / 2;
      const Eigen::Matrix3d r = Rot(order[0], angle(rng)) * Rot(order[1], b) * Rot(order[2], angle(rng));
      double m[3][3];
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) m[i][j] = r(i, j);
      }
      const std::array<double, 3> e = EulerAngles(m, order);
      const Eigen::Matrix3d back = Rot(order[0], e[0]) * Rot(order[1], e[1]) * Rot(order[2], e[2]);
      worst = std::max(worst, (back - r).cwiseAbs().maxCoeff());
    }
  }
  std::printf("largest |recomposed - R| = %.3g\n", worst);
  // measured 2.1e-8 (at gimbal lock the middle angle is an asin near 1); 2e-7 is ten times that
  EXPECT_LT(worst, 2e-7);
}

class BvhCmuRoundTrip : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gaitsynth_bvh_roundtrip_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_P(BvhCmuRoundTrip, AssimpImportReproducesTheForwardKinematics) {
  const std::string trial = GetParam();
  const Skeleton skeleton = ParseAsf(Cmu08("08.asf"));
  const Motion motion = ParseAmc(Cmu08(trial + ".amc"), skeleton);
  const JointTrajectories fk = ComputeForwardKinematics(skeleton, motion);
  const std::string bvh = (dir_ / (trial + ".bvh")).string();
  WriteBvhFile(bvh, skeleton, motion);
  const JointTrajectories imported = ImportBvh(bvh);

  EXPECT_EQ(imported.frame_rate_hz, 120.0);
  ASSERT_EQ(imported.positions.size(), fk.positions.size());
  ASSERT_EQ(imported.names.size(), fk.names.size());
  double worst = 0.0;
  std::string worst_joint;
  for (std::size_t j = 0; j < fk.names.size(); ++j) {
    const int k = imported.Index(fk.names[j]);
    ASSERT_GE(k, 0) << fk.names[j] << " is missing from the BVH import";
    for (std::size_t f = 0; f < fk.positions.size(); ++f) {
      const double d = (imported.positions[f][k] - fk.positions[f][j]).norm();
      if (d > worst) {
        worst = d;
        worst_joint = fk.names[j];
      }
    }
  }
  RecordProperty("max_residual_m", std::to_string(worst));
  std::printf("%s: largest |BVH - FK| = %.3g m (%s), over %zu frames x %zu joints\n", trial.c_str(), worst,
              worst_joint.c_str(), fk.positions.size(), fk.names.size());
  // measured 2.05e-7 (08_01, 08_04) and 2.27e-7 m (08_02): assimp keeps floats (6e-8 relative on root positions
  // of up to ~50 ASF units = 2.8 m, and on the angles); 2e-6 m is ten times that
  EXPECT_LT(worst, 2e-6);
}

// Negative control: without folding the ASF `axis` into the channels (the raw AMC angles in the same channel order)
// the positions are off by centimetres, so the round trip above does test the fold.
TEST_F(BvhCmuRoundTrip, WithoutTheAxisFoldTheJointsAreOffByCentimetres) {
  const Skeleton skeleton = ParseAsf(Cmu08("08.asf"));
  const Motion motion = ParseAmc(Cmu08("08_01.amc"), skeleton);
  const JointTrajectories fk = ComputeForwardKinematics(skeleton, motion);
  Skeleton no_axis = skeleton;
  for (Bone& b : no_axis.bones) b.axis_rad.setZero();
  const std::string bvh = (dir_ / "no_axis.bvh").string();
  WriteBvhFile(bvh, no_axis, motion);
  const JointTrajectories imported = ImportBvh(bvh);
  const int j = fk.Index("ltoes");
  const int k = imported.Index("ltoes");
  ASSERT_GE(k, 0);
  double worst = 0.0;
  for (std::size_t f = 0; f < fk.positions.size(); ++f) {
    worst = std::max(worst, (imported.positions[f][k] - fk.positions[f][j]).norm());
  }
  std::printf("without the axis fold: largest ltoes error %.3g m\n", worst);
  EXPECT_GT(worst, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Subject08, BvhCmuRoundTrip, ::testing::Values("08_01", "08_02", "08_04"));

TEST(BvhWriter, WritesCmuNamesRotationOrdersAndOffsets) {
  const Skeleton skeleton = ParseAsf(Cmu08("08.asf"));
  const Motion motion = ParseAmc(Cmu08("08_01.amc"), skeleton);
  const std::string text = WriteBvhString(skeleton, motion);
  EXPECT_EQ(text.rfind("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition "
                       "Zrotation Yrotation Xrotation\n", 0), 0u) << text.substr(0, 200);
  // lfemur: rx ry rz; ltibia: rx; lfoot: rx rz
  const auto channels_of = [&](const std::string& joint) {
    const std::size_t at = text.find("JOINT " + joint + "\n");
    EXPECT_NE(at, std::string::npos) << joint;
    const std::size_t c = text.find("CHANNELS", at);
    return text.substr(c, text.find('\n', c) - c);
  };
  EXPECT_EQ(channels_of("LeftUpLeg"), "CHANNELS 3 Zrotation Yrotation Xrotation");
  EXPECT_EQ(channels_of("LeftLeg"), "CHANNELS 3 Xrotation Yrotation Zrotation");
  EXPECT_EQ(channels_of("LeftFoot"), "CHANNELS 3 Zrotation Xrotation Yrotation");
  EXPECT_NE(text.find("MOTION\nFrames: 277\nFrame Time: 0.008333333333\n"), std::string::npos);
  // LeftLeg's OFFSET is lfemur's direction * length (ASF units)
  const Bone& femur = skeleton.bones[skeleton.FindBone("lfemur")];
  const std::size_t at = text.find("JOINT LeftLeg\n");
  double x, y, z;
  ASSERT_EQ(std::sscanf(text.c_str() + text.find("OFFSET", at), "OFFSET %lf %lf %lf", &x, &y, &z), 3);
  EXPECT_NEAR(x, femur.direction.x() * femur.length, 1e-8);
  EXPECT_NEAR(y, femur.direction.y() * femur.length, 1e-8);
  EXPECT_NEAR(z, femur.direction.z() * femur.length, 1e-8);
}

TEST(BvhWriter, RejectsTranslationDofsOnBones) {
  Skeleton skeleton = ParseAsf(Cmu08("08.asf"));
  const Motion motion = ParseAmc(Cmu08("08_01.amc"), skeleton);
  skeleton.bones[skeleton.FindBone("ltibia")].dofs = {Dof::kTx};
  try {
    WriteBvhString(skeleton, motion);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bone 'ltibia' has dof 'tx': BVH joints only rotate"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace gaitsynth::train
