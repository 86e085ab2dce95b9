#include "gaitsynth/train/gltf/walk_gltf.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <assimp/Exporter.hpp>
#include <assimp/anim.h>
#include <assimp/material.h>
#include <assimp/mesh.h>
#include <assimp/scene.h>

#include "gaitsynth/core/error.h"
#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/sim/scenario.h"
#include "gaitsynth/sim/sim_io.h"

namespace gaitsynth::train {
namespace {

namespace fs = std::filesystem;

aiVector3D Ai(const Eigen::Vector3d& v) {
  return aiVector3D(static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()), static_cast<ai_real>(v.z()));
}

// an octahedron of radius r, one material
aiMesh* MarkerMesh(const std::string& name, double r, unsigned material) {
  static const int kFaces[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                   {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  auto* mesh = new aiMesh();
  mesh->mName.Set(name);
  mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  mesh->mMaterialIndex = material;
  mesh->mNumVertices = 6;
  mesh->mVertices = new aiVector3D[6];
  const ai_real a = static_cast<ai_real>(r);
  mesh->mVertices[0] = aiVector3D(a, 0, 0);
  mesh->mVertices[1] = aiVector3D(-a, 0, 0);
  mesh->mVertices[2] = aiVector3D(0, a, 0);
  mesh->mVertices[3] = aiVector3D(0, -a, 0);
  mesh->mVertices[4] = aiVector3D(0, 0, a);
  mesh->mVertices[5] = aiVector3D(0, 0, -a);
  mesh->mNumFaces = 8;
  mesh->mFaces = new aiFace[8];
  for (int f = 0; f < 8; ++f) {
    mesh->mFaces[f].mNumIndices = 3;
    mesh->mFaces[f].mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) mesh->mFaces[f].mIndices[k] = static_cast<unsigned>(kFaces[f][k]);
  }
  return mesh;
}

aiMaterial* Material(const std::string& name, float r, float g, float b) {
  auto* m = new aiMaterial();
  aiString s(name);
  m->AddProperty(&s, AI_MATKEY_NAME);
  aiColor4D c(r, g, b, 1.0f);
  m->AddProperty(&c, 1, AI_MATKEY_COLOR_DIFFUSE);
  return m;
}

aiNode* NewNode(const std::string& name, aiNode* parent, const Eigen::Vector3d& position, int mesh) {
  auto* node = new aiNode(name);
  node->mParent = parent;
  node->mTransformation = aiMatrix4x4();
  node->mTransformation.a4 = static_cast<ai_real>(position.x());
  node->mTransformation.b4 = static_cast<ai_real>(position.y());
  node->mTransformation.c4 = static_cast<ai_real>(position.z());
  if (mesh >= 0) {
    node->mNumMeshes = 1;
    node->mMeshes = new unsigned[1];
    node->mMeshes[0] = static_cast<unsigned>(mesh);
  }
  return node;
}

void SetChildren(aiNode* node, const std::vector<aiNode*>& children) {
  node->mNumChildren = static_cast<unsigned>(children.size());
  node->mChildren = new aiNode*[children.size()];
  for (std::size_t i = 0; i < children.size(); ++i) node->mChildren[i] = children[i];
}

// marker mesh of a node: 0 CoM, 1 CoP / DCM, 2 feet, 3 footsteps
int MeshOf(const std::string& node) {
  if (node == "com") return 0;
  if (node == "cop" || node == "dcm") return 1;
  if (node.rfind("footstep_", 0) == 0) return 3;
  return 2;
}

}  // namespace

void WalkGltfOptions::Validate() const {
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.9g", value);
    throw Error("WalkGltfOptions." + field + " = " + buf + " violates " + rule);
  };
  if (key_stride < 1) fail("key_stride", key_stride, ">= 1");
  if (!std::isfinite(com_height_m) || !(com_height_m > 0.0)) fail("com_height_m", com_height_m, "> 0 and finite");
  if (!std::isfinite(marker_radius_m) || marker_radius_m < 0.0) fail("marker_radius_m", marker_radius_m, ">= 0");
}

Eigen::Vector3d GltfFromWorld(const Eigen::Vector3d& p_W) { return Eigen::Vector3d(p_W.y(), p_W.z(), p_W.x()); }

WalkAnimation BuildWalkAnimation(const sim::SimResult& result, const WalkGltfOptions& options) {
  options.Validate();
  if (result.samples.empty()) throw Error(result.scenario + ": the simulated run has no recorded samples");
  WalkAnimation walk;
  const char* names[] = {"com", "cop", "dcm", "swing_foot", "left_foot", "right_foot"};
  for (const char* n : names) walk.tracks.push_back({n, {}, {}});
  const std::size_t n = result.samples.size();
  const std::size_t stride = static_cast<std::size_t>(options.key_stride);
  std::vector<std::size_t> keys;
  for (std::size_t i = 0; i < n; i += stride) keys.push_back(i);
  if (keys.back() != n - 1) keys.push_back(n - 1);
  for (std::size_t i : keys) {
    const sim::SimSample& s = result.samples[i];
    const Eigen::Vector3d swing(s.swing_x, s.swing_y, s.swing_z);
    const Eigen::Vector3d stance(s.support_x, s.support_y, 0.0);
    const Eigen::Vector3d p_W[] = {{s.c_x, s.c_y, options.com_height_m},
                                   {s.p_x, s.p_y, 0.0},
                                   {s.xi_x, s.xi_y, 0.0},
                                   swing,
                                   s.support_right ? swing : stance,
                                   s.support_right ? stance : swing};
    for (std::size_t k = 0; k < walk.tracks.size(); ++k) {
      walk.tracks[k].times_s.push_back(s.t);
      walk.tracks[k].positions.push_back(GltfFromWorld(p_W[k]));
    }
  }
  walk.duration_s = result.samples.back().t - result.samples.front().t;
  for (std::size_t k = 0; k < result.steps.size(); ++k) {
    const sim::SimStep& step = result.steps[k];
    char name[32];
    std::snprintf(name, sizeof(name), "footstep_%03zu", k);
    walk.footsteps.push_back({name, GltfFromWorld(Eigen::Vector3d(step.foot_x, step.foot_y, 0.0))});
  }
  if (!result.steps.empty()) {
    const sim::SimStep& last = result.steps.back();
    char name[32];
    std::snprintf(name, sizeof(name), "footstep_%03zu", result.steps.size());
    walk.footsteps.push_back({name, GltfFromWorld(Eigen::Vector3d(last.landing_x, last.landing_y, 0.0))});
  }
  return walk;
}

void ExportWalkGltf(const WalkAnimation& walk, const std::string& path, const WalkGltfOptions& options) {
  options.Validate();
  for (const WalkTrack& t : walk.tracks) {
    if (t.times_s.empty() || t.times_s.size() != t.positions.size()) {
      throw Error(path + ": track '" + t.node + "' has " + std::to_string(t.times_s.size()) + " times and " +
                  std::to_string(t.positions.size()) + " positions (expected the same number, >= 1)");
    }
  }
  const bool markers = options.marker_radius_m > 0.0;

  // scene: materials and marker meshes (owned by the aiScene, freed by its destructor)
  auto scene = std::make_unique<aiScene>();
  scene->mNumMaterials = 4;
  scene->mMaterials = new aiMaterial*[4];
  scene->mMaterials[0] = Material("com", 0.85f, 0.15f, 0.15f);
  scene->mMaterials[1] = Material("cop_dcm", 0.95f, 0.75f, 0.10f);
  scene->mMaterials[2] = Material("feet", 0.15f, 0.35f, 0.85f);
  scene->mMaterials[3] = Material("footsteps", 0.55f, 0.55f, 0.55f);
  if (markers) {
    const double r = options.marker_radius_m;
    scene->mNumMeshes = 4;
    scene->mMeshes = new aiMesh*[4];
    scene->mMeshes[0] = MarkerMesh("com_marker", 2.0 * r, 0);
    scene->mMeshes[1] = MarkerMesh("cop_dcm_marker", r, 1);
    scene->mMeshes[2] = MarkerMesh("foot_marker", r, 2);
    scene->mMeshes[3] = MarkerMesh("footstep_marker", 0.6 * r, 3);
  }

  // nodes: the animated tracks start at their first key; the footsteps are static
  aiNode* root = new aiNode("gaitsynth_walk");
  scene->mRootNode = root;
  std::vector<aiNode*> children;
  for (const WalkTrack& t : walk.tracks) {
    children.push_back(NewNode(t.node, root, t.positions[0], markers ? MeshOf(t.node) : -1));
  }
  aiNode* group = NewNode("footsteps", root, Eigen::Vector3d::Zero(), -1);
  std::vector<aiNode*> steps;
  for (const WalkMarker& m : walk.footsteps) steps.push_back(NewNode(m.node, group, m.position, markers ? 3 : -1));
  if (!steps.empty()) SetChildren(group, steps);
  children.push_back(group);
  SetChildren(root, children);

  // one animation, key times in seconds (ticks per second = 1); one rotation and one scale key per node (identity),
  // since some assimp versions write a sampler for every path
  auto* anim = new aiAnimation();
  anim->mName.Set("walk");
  anim->mTicksPerSecond = 1.0;
  anim->mDuration = walk.duration_s;
  anim->mNumChannels = static_cast<unsigned>(walk.tracks.size());
  anim->mChannels = new aiNodeAnim*[walk.tracks.size()];
  for (std::size_t k = 0; k < walk.tracks.size(); ++k) {
    const WalkTrack& t = walk.tracks[k];
    auto* ch = new aiNodeAnim();
    ch->mNodeName.Set(t.node);
    ch->mNumPositionKeys = static_cast<unsigned>(t.times_s.size());
    ch->mPositionKeys = new aiVectorKey[t.times_s.size()];
    for (std::size_t i = 0; i < t.times_s.size(); ++i) {
      ch->mPositionKeys[i].mTime = t.times_s[i];
      ch->mPositionKeys[i].mValue = Ai(t.positions[i]);
    }
    ch->mNumRotationKeys = 1;
    ch->mRotationKeys = new aiQuatKey[1];
    ch->mRotationKeys[0].mTime = t.times_s[0];
    ch->mRotationKeys[0].mValue = aiQuaternion();
    ch->mNumScalingKeys = 1;
    ch->mScalingKeys = new aiVectorKey[1];
    ch->mScalingKeys[0].mTime = t.times_s[0];
    ch->mScalingKeys[0].mValue = aiVector3D(1, 1, 1);
    anim->mChannels[k] = ch;
  }
  scene->mNumAnimations = 1;
  scene->mAnimations = new aiAnimation*[1];
  scene->mAnimations[0] = anim;

  // export into a temporary folder beside the target, then rename into place
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  const fs::path tmp = dir / (".gltf_export_" + std::to_string(::getpid()) + "_" + target.filename().string());
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(path + ": the folder " + dir.string() + " does not exist");
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  if (ec) throw Error(path + ": cannot create the temporary folder " + tmp.string() + ": " + ec.message());
  const fs::path staged = tmp / target.filename();
  Assimp::Exporter exporter;
  const aiReturn status = exporter.Export(scene.get(), options.binary ? "glb2" : "gltf2", staged.string());
  if (status != aiReturn_SUCCESS) {
    const std::string message = exporter.GetErrorString();
    fs::remove_all(tmp, ec);
    throw Error(path + ": glTF export failed (assimp): " + message);
  }
  // the buffer (.bin) first, so that the .gltf never refers to a missing file
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(tmp)) {
    if (entry.path() != staged) files.push_back(entry.path());
  }
  files.push_back(staged);
  for (const fs::path& f : files) {
    fs::rename(f, dir / f.filename(), ec);
    if (ec) {
      const std::string message = ec.message();
      fs::remove_all(tmp, ec);
      throw Error(path + ": cannot move the exported " + f.filename().string() + " into place: " + message);
    }
  }
  fs::remove_all(tmp, ec);
}

sim::SimResult ExportScenarioGltf(const std::string& scenario_path, const std::string& config_path,
                                  const std::string& model, double push_scale, const std::string& out_path,
                                  WalkGltfOptions options) {
  if (!(push_scale >= 0.0 && push_scale <= 100.0)) throw Error("push_scale violates in [0, 100]");
  const sim::Scenario scenario = sim::LoadScenario(scenario_path);
  std::string config_text, config_origin;
  const planner::PlannerOptions config = sim::LoadConfigOrDefault(config_path, &config_text, &config_origin);
  const sim::ModelSource source = sim::LoadModelSource(sim::DefaultModelName(model));
  const Kmp kmp(source.model);
  const planner::PlannerOptions planner_options = sim::OptionsForScenario(config, scenario);
  sim::Simulator simulator(planner_options, planner_options, kmp, source.model.conventions.swing_convention);
  const sim::SimResult result = simulator.RunOnce(scenario, push_scale, /*record=*/true);
  options.com_height_m = planner_options.robot.z_c;
  ExportWalkGltf(BuildWalkAnimation(result, options), out_path, options);
  return result;
}

}  // namespace gaitsynth::train
