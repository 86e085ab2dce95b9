// BVH import through assimp: hand-written files with known joint positions, units, axes, frame rates and the
// errors on malformed input.
#include "gaitsynth/train/bvh/bvh_import.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"

namespace gaitsynth::train {
namespace {

namespace fs = std::filesystem;

// Hips (6 channels) -> LeftUpLeg (3 channels in `order_a`, values `values_a`) -> LeftLeg (OFFSET 10 0 0,
// Zrotation Xrotation Yrotation, all 0) -> End Site (OFFSET 0 10 0). Frame 1: root at 0; frame 2: root at (1, 2, 3).
std::string TinyBvh(const std::string& order_a, const std::string& values_a, const std::string& frame_time = "0.008333",
                    const std::string& end_site = "      End Site\n      {\n        OFFSET 0 10 0\n      }\n") {
  return "HIERARCHY\n"
         "ROOT Hips\n"
         "{\n"
         "  OFFSET 0 0 0\n"
         "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
         "  JOINT LeftUpLeg\n"
         "  {\n"
         "    OFFSET 0 0 0\n"
         "    CHANNELS 3 " + order_a + "\n"
         "    JOINT LeftLeg\n"
         "    {\n"
         "      OFFSET 10 0 0\n"
         "      CHANNELS 3 Zrotation Xrotation Yrotation\n" +
         end_site +
         "    }\n"
         "  }\n"
         "}\n"
         "MOTION\n"
         "Frames: 2\n"
         "Frame Time: " + frame_time + "\n"
         "0 0 0 0 0 0 " + values_a + " 0 0 0\n"
         "1 2 3 0 0 0 " + values_a + " 0 0 0\n";
}

class BvhImport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gaitsynth_bvh_import_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    options_.metres_per_unit = 0.01;  // the tiny files are in centimetres
    options_.z_up = false;
    options_.required_joints = {"root", "lfemur", "ltibia"};
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    WriteFileAtomically(path, text);
    return path;
  }
  // the error message of ImportBvh, "" if it did not throw
  std::string ImportError(const std::string& path) {
    try {
      ImportBvh(path, options_);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
  BvhImportOptions options_;
};

void ExpectNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tol) {
  EXPECT_LT((actual - expected).norm(), tol) << "actual " << actual.transpose() << ", expected " << expected.transpose();
}

// Measured residual: 0 (< 1e-15 m) at these right angles in assimp's float keys; 1e-9 m stays far below what a
// wrong rotation order, unit or axis would cause (>= 0.1 m here).
constexpr double kTol = 1e-9;

TEST_F(BvhImport, XyzChannelOrderComposesRxRyRz) {
  // R = Rx(90) Ry(0) Rz(90): (10, 0, 0) -> (0, 0, 10), (0, 10, 0) -> (-10, 0, 0)
  const JointTrajectories t = ImportBvh(Write("xyz.bvh", TinyBvh("Xrotation Yrotation Zrotation", "90 0 90")), options_);
  ASSERT_EQ(t.positions.size(), 2u);
  ASSERT_GE(t.Index("lfemur"), 0);
  ASSERT_GE(t.Index("ltibia"), 0);
  ExpectNear(t.positions[0][t.Index("root")], {0, 0, 0}, kTol);
  ExpectNear(t.positions[0][t.Index("lfemur")], {0, 0, 0.1}, kTol);
  ExpectNear(t.positions[0][t.Index("ltibia")], {-0.1, 0, 0.1}, kTol);
  ExpectNear(t.positions[1][t.Index("root")], {0.01, 0.02, 0.03}, kTol);
  ExpectNear(t.positions[1][t.Index("ltibia")], {-0.09, 0.02, 0.13}, kTol);
}

TEST_F(BvhImport, ZxyChannelOrderComposesRzRxRy) {
  // the same angles per axis (Z = 90, X = 90, Y = 0) in another order: R = Rz(90) Rx(90) Ry(0):
  // (10, 0, 0) -> (0, 10, 0), (0, 10, 0) -> (0, 0, 10)
  const JointTrajectories t = ImportBvh(Write("zxy.bvh", TinyBvh("Zrotation Xrotation Yrotation", "90 90 0")), options_);
  ASSERT_EQ(t.positions.size(), 2u);
  ExpectNear(t.positions[0][t.Index("lfemur")], {0, 0.1, 0}, kTol);
  ExpectNear(t.positions[0][t.Index("ltibia")], {0, 0.1, 0.1}, kTol);
}

TEST_F(BvhImport, ZUpMapsBvhYUpLikeTheAsfKinematics) {
  options_.z_up = true;
  const JointTrajectories t = ImportBvh(Write("zup.bvh", TinyBvh("Xrotation Yrotation Zrotation", "90 0 90")), options_);
  // (x, y, z)_zup = (x, -z, y)_bvh
  ExpectNear(t.positions[0][t.Index("ltibia")], {-0.1, -0.1, 0}, kTol);
  ExpectNear(t.positions[1][t.Index("root")], {0.01, -0.03, 0.02}, kTol);
}

TEST_F(BvhImport, UnitsScaleEveryPosition) {
  options_.metres_per_unit = 0.0254;  // inches
  const JointTrajectories t = ImportBvh(Write("in.bvh", TinyBvh("Xrotation Yrotation Zrotation", "90 0 90")), options_);
  ExpectNear(t.positions[0][t.Index("ltibia")], {-0.254, 0, 0.254}, 10 * kTol);
}

TEST_F(BvhImport, FrameRateComesFromFrameTimeSnappedToWholeHertz) {
  EXPECT_EQ(ImportBvh(Write("a.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0", "0.008333")), options_)
                .frame_rate_hz, 120.0);  // 120.005 Hz as written
  EXPECT_EQ(ImportBvh(Write("b.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0", "0.04")), options_)
                .frame_rate_hz, 25.0);
  // 1 / 0.0075 = 133.33 Hz is not near a whole rate and is kept
  EXPECT_NEAR(ImportBvh(Write("c.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0", "0.0075")), options_)
                  .frame_rate_hz, 133.3333, 1e-3);
  options_.frame_rate_hz = 100.0;
  EXPECT_EQ(ImportBvh(Write("d.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0")), options_).frame_rate_hz, 100.0);
}

TEST_F(BvhImport, MissingFileIsAnErrorNamingIt) {
  const std::string path = (dir_ / "absent.bvh").string();
  const std::string e = ImportError(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("no such BVH file"), std::string::npos) << e;
}

TEST_F(BvhImport, TruncatedMotionReportsAssimpsMessage) {
  std::string text = TinyBvh("Xrotation Yrotation Zrotation", "0 0 0");
  text = text.substr(0, text.rfind("0 0 0 0 0 0\n"));  // the last frame loses 6 of its 12 values
  const std::string path = Write("truncated.bvh", text);
  const std::string e = ImportError(path);
  EXPECT_NE(e.find(path), std::string::npos) << e;
  EXPECT_NE(e.find("BVH import failed (assimp)"), std::string::npos) << e;
  EXPECT_NE(e.find("end of file"), std::string::npos) << e;
}

TEST_F(BvhImport, UnknownChannelIsReported) {
  const std::string e = ImportError(Write("channel.bvh", TinyBvh("Xrotation Wrotation Zrotation", "0 0 0")));
  EXPECT_NE(e.find("Wrotation"), std::string::npos) << e;
}

TEST_F(BvhImport, MissingRequiredJointsAreNamedInBothConventions) {
  options_.required_joints = BvhImportOptions().required_joints;  // the segmentation's feet
  const std::string e = ImportError(Write("legs.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0")));
  EXPECT_NE(e.find("missing joints"), std::string::npos) << e;
  EXPECT_NE(e.find("LeftFoot (lfoot)"), std::string::npos) << e;
  EXPECT_NE(e.find("RightToeBase (rtoes)"), std::string::npos) << e;
  EXPECT_EQ(e.find("LeftLeg"), std::string::npos) << e;  // present
}

TEST_F(BvhImport, RequiredJointWithoutEndSiteHasNoDistalEnd) {
  const std::string e = ImportError(Write("noend.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0", "0.008333", "")));
  EXPECT_NE(e.find("'LeftLeg' has no child joint or End Site"), std::string::npos) << e;
  EXPECT_NE(e.find("ltibia"), std::string::npos) << e;
}

TEST_F(BvhImport, ZeroFrameTimeIsRejected) {
  const std::string e = ImportError(Write("rate.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0", "0")));
  EXPECT_NE(e.find("Frame Time must be > 0"), std::string::npos) << e;
}

TEST_F(BvhImport, NoFramesIsRejected) {
  std::string text = TinyBvh("Xrotation Yrotation Zrotation", "0 0 0");
  text = text.substr(0, text.find("Frames: 2")) + "Frames: 0\nFrame Time: 0.008333\n";
  const std::string e = ImportError(Write("empty.bvh", text));
  EXPECT_NE(e.find("no frames"), std::string::npos) << e;
}

TEST_F(BvhImport, InvalidOptionsNameTheField) {
  options_.metres_per_unit = 0.0;
  const std::string e = ImportError(Write("ok.bvh", TinyBvh("Xrotation Yrotation Zrotation", "0 0 0")));
  EXPECT_NE(e.find("BvhImportOptions.metres_per_unit = 0 violates > 0"), std::string::npos) << e;
}

}  // namespace
}  // namespace gaitsynth::train
