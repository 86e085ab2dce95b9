// gaitsynth-train end to end: the command line, the artifact, the report and the CSV.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <assimp/scene.h>

#include "gaitsynth/artifact/kmp_artifact.h"
#include "gaitsynth/core/file_io.h"
#include "gaitsynth/train/bvh/bvh_writer.h"
#include "gaitsynth/train/mocap/amc_parser.h"
#include "gaitsynth/train/mocap/asf_parser.h"
#include "gaitsynth/train_report.pb.h"
#include "testing/tool_runner.h"

namespace gaitsynth {
namespace {

namespace fs = std::filesystem;

testing::ToolRun RunTool(const std::string& args) {
  return testing::RunCommand(std::string(GAITSYNTH_TRAIN_TOOL) + " " + args);
}

class TrainTool : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gaitsynth_train_tool_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(TrainTool, TrainsSubject08AndWritesArtifactReportAndCsv) {
  const testing::ToolRun run = RunTool("--data " GAITSYNTH_SOURCE_DIR "/datasets/cmu/08 --out " + Path("m.pb") + " --report " +
                          Path("r.json") + " --export-demos " + Path("d.csv"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("08_01.amc: 277 frames, 4 swings"), std::string::npos) << run.output;

  const KmpModel model = LoadKmpModel(Path("m.pb"));
  EXPECT_EQ(model.provenance.demonstrations, 5u);

  proto::TrainReport report;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(ReadFileToString(Path("r.json")), &report).ok());
  EXPECT_EQ(report.swings(), 13u);
  ASSERT_EQ(report.trials_size(), 3);
  EXPECT_EQ(report.trials(0).swings(), 4u);
  EXPECT_NE(report.trials(0).file().find("08_01.amc"), std::string::npos);
  EXPECT_EQ(report.components(), model.quality.components);
  EXPECT_EQ(report.iterations(), model.quality.em_iterations);
  EXPECT_DOUBLE_EQ(report.log_likelihood(), model.quality.log_likelihood);

  // CSV: header and one row per GMM sample
  std::ifstream csv(Path("d.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line, "demo,phase,x,y,z,vx,vy,vz");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, static_cast<int>(model.provenance.samples));
}

TEST_F(TrainTool, HelpExitsZero) {
  const testing::ToolRun run = RunTool("--help");
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_NE(run.output.find("usage: gaitsynth-train"), std::string::npos);
}

TEST_F(TrainTool, UnknownOptionFailsWithAMessage) {
  const testing::ToolRun run = RunTool("--frobnicate");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("unknown option '--frobnicate'"), std::string::npos) << run.output;
}

TEST_F(TrainTool, FailedTrainingLeavesThePreviousArtifactIntact) {
  WriteFileAtomically(Path("m.pb"), "previous");
  const testing::ToolRun run = RunTool("--data " + Path("empty") + " --out " + Path("m.pb"));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("no such file or directory"), std::string::npos) << run.output;
  EXPECT_EQ(ReadFileToString(Path("m.pb")), "previous");
}

TEST_F(TrainTool, MalformedMotionFileIsReportedWithFileAndLine) {
  fs::copy_file(GAITSYNTH_SOURCE_DIR "/datasets/cmu/08/08.asf", dir_ / "08.asf");
  std::string amc = ReadFileToString(GAITSYNTH_SOURCE_DIR "/datasets/cmu/08/08_02.amc");
  const std::size_t cut = amc.find("\n", amc.size() / 2);
  WriteFileAtomically(Path("08_02.amc"), amc.substr(0, cut) + "\nlfemur 1 2 x\n");
  const testing::ToolRun run = RunTool("--data " + dir_.string() + " --out " + Path("m.pb"));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("08_02.amc:"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(Path("m.pb")));
}

// ---- BVH input and glTF export (issue 7) ----

// The subject-08 trials converted to BVH (CMU BVH names, ASF units) into dir.
void WriteSubject08Bvh(const fs::path& dir) {
  fs::create_directories(dir);
  const train::Skeleton skeleton = train::ParseAsf(GAITSYNTH_SOURCE_DIR "/datasets/cmu/08/08.asf");
  for (const char* trial : {"08_01", "08_02", "08_04"}) {
    const train::Motion motion =
        train::ParseAmc(std::string(GAITSYNTH_SOURCE_DIR "/datasets/cmu/08/") + trial + ".amc", skeleton);
    train::WriteBvhFile((dir / (std::string(trial) + ".bvh")).string(), skeleton, motion);
  }
}

double MaxAbsDiff(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    worst = std::max(worst, (a[i] - b[i]).cwiseAbs().maxCoeff());
  }
  return worst;
}

double MaxAbsDiff(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    worst = std::max(worst, (a[i] - b[i]).cwiseAbs().maxCoeff());
  }
  return worst;
}

template <typename T>
double MaxAbs(const std::vector<T>& v) {
  double m = 0.0;
  for (const auto& x : v) m = std::max(m, x.cwiseAbs().maxCoeff());
  return m;
}

TEST_F(TrainTool, TrainsFromBvhConversionsOfSubject08AsFromAsfAmc) {
  WriteSubject08Bvh(dir_ / "bvh");
  const testing::ToolRun asf = RunTool("--data " GAITSYNTH_SOURCE_DIR "/datasets/cmu/08 --out " + Path("asf.pb"));
  ASSERT_EQ(asf.exit_code, 0) << asf.output;
  const testing::ToolRun bvh =
      RunTool("--bvh-data " + Path("bvh") + " --out " + Path("bvh.pb") + " --report " + Path("r.json"));
  ASSERT_EQ(bvh.exit_code, 0) << bvh.output;
  EXPECT_NE(bvh.output.find("08_01.bvh: 277 frames, 4 swings"), std::string::npos) << bvh.output;

  const KmpModel a = LoadKmpModel(Path("asf.pb"));
  const KmpModel b = LoadKmpModel(Path("bvh.pb"));
  // the same swings, demonstrations, components and EM iterations
  EXPECT_EQ(b.provenance.sources.size(), 3u);  // no .asf
  EXPECT_EQ(b.provenance.demonstrations, a.provenance.demonstrations);
  EXPECT_EQ(b.provenance.samples, a.provenance.samples);
  EXPECT_EQ(b.quality.components, a.quality.components);
  EXPECT_EQ(b.quality.em_iterations, a.quality.em_iterations);
  EXPECT_EQ(b.provenance.options.frame_rate_hz, 120.0);
  for (std::size_t i = 0; i < b.provenance.sources.size(); ++i) {
    EXPECT_EQ(b.provenance.sources[i].swings_detected, a.provenance.sources[i + 1].swings_detected) << i;
    EXPECT_EQ(b.provenance.sources[i].frames, a.provenance.sources[i + 1].frames) << i;
    EXPECT_EQ(b.provenance.sources[i].swings_used, a.provenance.sources[i + 1].swings_used) << i;
  }
  // relative to the largest entry of the ASF/AMC model's (velocity entries dominate: ~1 m per unit phase)
  const double d_mean = MaxAbsDiff(a.reference.mean, b.reference.mean) / MaxAbs(a.reference.mean);
  const double d_cov = MaxAbsDiff(a.reference.covariance, b.reference.covariance) / MaxAbs(a.reference.covariance);
  const double d_gmm = MaxAbsDiff(a.gmm.means, b.gmm.means) / MaxAbs(a.gmm.means);
  std::printf("BVH vs ASF/AMC model, relative: reference mean %.3g, covariance %.3g, GMM means %.3g\n", d_mean, d_cov,
              d_gmm);
  // joint positions agree to 2.3e-7 m (bvh_cmu_roundtrip_test); through segmentation, the Ceres time warps and EM
  // this measured 2.4e-6 (mean), 8.3e-6 (covariance), 2.3e-6 (GMM means) relative, i.e. the input's 2e-7 m on
  // ~0.1 m swings; ten times that
  EXPECT_LT(d_mean, 2.5e-5);
  EXPECT_LT(d_cov, 8e-5);
  EXPECT_LT(d_gmm, 2.5e-5);
}

TEST_F(TrainTool, BvhWithoutFeetFailsNamingFileAndJoints) {
  const std::string path = Path("legless.bvh");
  WriteFileAtomically(path,
                      "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation "
                      "Yrotation Xrotation\n  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\nMOTION\nFrames: 1\n"
                      "Frame Time: 0.008333\n0 0 0 0 0 0\n");
  const testing::ToolRun run = RunTool(path + " --out " + Path("m.pb"));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find(path + ": missing joints LeftLeg (ltibia), LeftFoot (lfoot)"), std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(Path("m.pb")));
}

TEST_F(TrainTool, GltfCommandWritesTheSimulatedWalk) {
  const testing::ToolRun run =
      RunTool("gltf --scenario " GAITSYNTH_SOURCE_DIR "/artifacts/scenarios/sec5a_push_recovery.pbtxt "
              "--model synthetic --push-scale 0.5 --out " + Path("walk.gltf"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("wrote " + Path("walk.gltf")), std::string::npos) << run.output;
  ASSERT_TRUE(fs::is_regular_file(Path("walk.bin")));
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(Path("walk.gltf"), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  int channels = 0;
  for (unsigned a = 0; a < scene->mNumAnimations; ++a) channels += static_cast<int>(scene->mAnimations[a]->mNumChannels);
  EXPECT_EQ(channels, 6);
  for (const char* node : {"com", "cop", "dcm", "swing_foot", "left_foot", "right_foot", "footstep_000"}) {
    EXPECT_NE(scene->mRootNode->FindNode(node), nullptr) << node;
  }
}

TEST_F(TrainTool, GltfCommandRejectsBadArguments) {
  const testing::ToolRun no_scenario = RunTool("gltf --out " + Path("w.gltf"));
  EXPECT_EQ(no_scenario.exit_code, 1);
  EXPECT_NE(no_scenario.output.find("--scenario FILE is required"), std::string::npos) << no_scenario.output;
  const testing::ToolRun bad_ext = RunTool("gltf --scenario x.pbtxt --out " + Path("w.obj"));
  EXPECT_EQ(bad_ext.exit_code, 1);
  EXPECT_NE(bad_ext.output.find("expected a .gltf or .glb file name"), std::string::npos) << bad_ext.output;
  const testing::ToolRun help = RunTool("gltf --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("(X, Y, Z)_gltf = (y, z, x)_world"), std::string::npos) << help.output;
}

}  // namespace
}  // namespace gaitsynth
