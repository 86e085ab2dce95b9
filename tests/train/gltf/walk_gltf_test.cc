// glTF 2.0 export of a simulated walk, re-imported with assimp: node names, key counts, key times and positions
// against the simulator's samples.
#include "gaitsynth/train/gltf/walk_gltf.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <assimp/Importer.hpp>
#include <assimp/scene.h>

#include <Eigen/LU>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "gaitsynth/core/error.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sim_io.h"
#include "gaitsynth/sim/synthetic_swing_model.h"

namespace gaitsynth::train {
namespace {

namespace fs = std::filesystem;

// A 2.2 s walk (three 0.7 s steps) of the default plan with the synthetic swing model and the shipped config.
const sim::SimResult& ShortWalk() {
  static const sim::SimResult result = [] {
    sim::Scenario scenario;
    scenario.name = "short_walk";
    scenario.duration = 2.2;
    std::string text, origin;
    const planner::PlannerOptions config = sim::LoadConfigOrDefault(
        std::string(GAITSYNTH_SOURCE_DIR) + "/artifacts/config/comanplus.pbtxt", &text, &origin);
    static const KmpModel model = sim::MakeSyntheticSwingModel();
    static const Kmp kmp(model);
    const planner::PlannerOptions options = sim::OptionsForScenario(config, scenario);
    sim::Simulator simulator(options, options, kmp, model.conventions.swing_convention);
    return simulator.RunOnce(scenario, 1.0, true);
  }();
  return result;
}

// every animation channel of the scene by node name (assimp may split a glTF file's animations per node)
std::map<std::string, const aiNodeAnim*> ChannelsByNode(const aiScene& scene, std::map<std::string, double>* tps) {
  std::map<std::string, const aiNodeAnim*> out;
  for (unsigned a = 0; a < scene.mNumAnimations; ++a) {
    const aiAnimation* anim = scene.mAnimations[a];
    for (unsigned c = 0; c < anim->mNumChannels; ++c) {
      out[anim->mChannels[c]->mNodeName.C_Str()] = anim->mChannels[c];
      (*tps)[anim->mChannels[c]->mNodeName.C_Str()] = anim->mTicksPerSecond > 0 ? anim->mTicksPerSecond : 1.0;
    }
  }
  return out;
}

class WalkGltf : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("gaitsynth_walk_gltf_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST(GltfFrame, WorldToGltfIsAProperRotationToYUp) {
  EXPECT_EQ(GltfFromWorld({1, 0, 0}), Eigen::Vector3d(0, 0, 1));  // forward -> +Z
  EXPECT_EQ(GltfFromWorld({0, 1, 0}), Eigen::Vector3d(1, 0, 0));  // left -> +X
  EXPECT_EQ(GltfFromWorld({0, 0, 1}), Eigen::Vector3d(0, 1, 0));  // up -> +Y
  Eigen::Matrix3d m;
  for (int k = 0; k < 3; ++k) m.col(k) = GltfFromWorld(Eigen::Vector3d::Unit(k));
  EXPECT_DOUBLE_EQ(m.determinant(), 1.0);
}

// Re-imports `path` and checks every track against the simulator's samples, computed here from SimSample directly.
void ExpectWalkMatchesSimulation(const std::string& path, const sim::SimResult& run, const WalkGltfOptions& options) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path, 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  std::map<std::string, double> tps;
  const auto channels = ChannelsByNode(*scene, &tps);

  const std::size_t n = run.samples.size();
  const std::size_t stride = static_cast<std::size_t>(options.key_stride);
  const std::size_t expected_keys = (n - 1) / stride + 1 + ((n - 1) % stride != 0 ? 1 : 0);
  const auto expected_position = [&](const std::string& node, const sim::SimSample& s) {
    // (X, Y, Z)_gltf = (y, z, x)_world
    const bool left_swings = s.support_right == 1;
    if (node == "com") return Eigen::Vector3d(s.c_y, options.com_height_m, s.c_x);
    if (node == "cop") return Eigen::Vector3d(s.p_y, 0.0, s.p_x);
    if (node == "dcm") return Eigen::Vector3d(s.xi_y, 0.0, s.xi_x);
    if (node == "swing_foot" || (node == "left_foot") == left_swings) {
      return Eigen::Vector3d(s.swing_y, s.swing_z, s.swing_x);
    }
    return Eigen::Vector3d(s.support_y, 0.0, s.support_x);
  };
  double worst_time = 0.0, worst_position = 0.0;
  for (const char* node : {"com", "cop", "dcm", "swing_foot", "left_foot", "right_foot"}) {
    ASSERT_TRUE(channels.count(node)) << "no animation channel for node " << node;
    ASSERT_NE(scene->mRootNode->FindNode(node), nullptr) << node;
    const aiNodeAnim* ch = channels.at(node);
    ASSERT_EQ(ch->mNumPositionKeys, expected_keys) << node;
    for (unsigned k = 0; k < ch->mNumPositionKeys; ++k) {
      const std::size_t i = std::min<std::size_t>(k * stride, n - 1);
      const sim::SimSample& s = run.samples[i];
      const aiVectorKey& key = ch->mPositionKeys[k];
      worst_time = std::max(worst_time, std::abs(key.mTime / tps.at(node) - s.t));
      const Eigen::Vector3d p(key.mValue.x, key.mValue.y, key.mValue.z);
      worst_position = std::max(worst_position, (p - expected_position(node, s)).norm());
    }
  }
  std::printf("%s: %zu keys per node, largest |key time - sim t| = %.3g s, |key - sim position| = %.3g m\n",
              path.c_str(), expected_keys, worst_time, worst_position);
  // glTF stores float32: measured up to 1.2e-7 s (t <= 2.2 s) and 2.1e-8 m (positions <= 0.9 m); ten times that
  EXPECT_LT(worst_time, 1.2e-6);
  EXPECT_LT(worst_position, 2e-7);

  // the footsteps: the stance foot of every completed step, then the last landing, at their positions
  ASSERT_GE(run.steps.size(), 2u);
  for (std::size_t k = 0; k <= run.steps.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "footstep_%03zu", k);
    const aiNode* node = scene->mRootNode->FindNode(name);
    ASSERT_NE(node, nullptr) << name;
    const bool last = k == run.steps.size();
    const double x = last ? run.steps.back().landing_x : run.steps[k].foot_x;
    const double y = last ? run.steps.back().landing_y : run.steps[k].foot_y;
    const aiMatrix4x4& m = node->mTransformation;
    EXPECT_NEAR(m.a4, y, 1e-6) << name;
    EXPECT_NEAR(m.b4, 0.0, 1e-6) << name;
    EXPECT_NEAR(m.c4, x, 1e-6) << name;
  }
  char past_last[32];
  std::snprintf(past_last, sizeof(past_last), "footstep_%03zu", run.steps.size() + 1);
  EXPECT_EQ(scene->mRootNode->FindNode(past_last), nullptr);
}

TEST_F(WalkGltf, ExportedWalkReimportsWithTheSimulatedTrajectories) {
  const sim::SimResult& run = ShortWalk();
  ASSERT_FALSE(run.fell);
  ASSERT_GT(run.samples.size(), 1000u);
  const WalkGltfOptions options;
  ExportWalkGltf(BuildWalkAnimation(run, options), Path("walk.gltf"), options);
  EXPECT_TRUE(fs::is_regular_file(Path("walk.gltf")));
  EXPECT_TRUE(fs::is_regular_file(Path("walk.bin")));
  // nothing but the two files is left behind
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.path().filename().string()[0] != '.' ? 1 : 100;
  EXPECT_EQ(files, 2);
  ExpectWalkMatchesSimulation(Path("walk.gltf"), run, options);
}

TEST_F(WalkGltf, BinaryGlbWithAnotherKeyStrideCarriesTheSameWalk) {
  const sim::SimResult& run = ShortWalk();
  WalkGltfOptions options;
  options.binary = true;
  options.key_stride = 7;  // not a divisor of the tick count: the last tick gets its own key
  options.marker_radius_m = 0.0;
  ExportWalkGltf(BuildWalkAnimation(run, options), Path("walk.glb"), options);
  EXPECT_TRUE(fs::is_regular_file(Path("walk.glb")));
  EXPECT_FALSE(fs::exists(Path("walk.bin")));
  ExpectWalkMatchesSimulation(Path("walk.glb"), run, options);
}

TEST_F(WalkGltf, ExportIntoAMissingFolderNamesThePath) {
  const WalkGltfOptions options;
  const std::string path = Path("absent/walk.gltf");
  try {
    ExportWalkGltf(BuildWalkAnimation(ShortWalk(), options), path, options);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(WalkGltfOptions, InvalidOptionsNameTheField) {
  WalkGltfOptions options;
  options.key_stride = 0;
  try {
    options.Validate();
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("WalkGltfOptions.key_stride = 0 violates >= 1"), std::string::npos) << e.what();
  }
  sim::SimResult empty;
  empty.scenario = "nothing";
  EXPECT_THROW(BuildWalkAnimation(empty), Error);
}

}  // namespace
}  // namespace gaitsynth::train
