#include "gaitsynth/train/bvh/bvh_import.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <assimp/Importer.hpp>
#include <assimp/anim.h>
#include <assimp/config.h>
#include <assimp/scene.h>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "gaitsynth/core/error.h"

namespace gaitsynth::train {
namespace {

// one node of the imported hierarchy, parents before children
struct Node {
  const aiNode* node = nullptr;
  int parent = -1;
  const aiNodeAnim* channel = nullptr;  // null for End Sites
  int first_child = -1;                 // first child node (joint or End Site), -1 for none
};

void Flatten(const aiNode* node, int parent, std::vector<Node>* out) {
  const int index = static_cast<int>(out->size());
  out->push_back({node, parent, nullptr, -1});
  if (parent >= 0 && (*out)[parent].first_child < 0) (*out)[parent].first_child = index;
  for (unsigned c = 0; c < node->mNumChildren; ++c) Flatten(node->mChildren[c], index, out);
}

std::string Str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

}  // namespace

void BvhImportOptions::Validate() const {
  if (!(metres_per_unit > 0.0) || !std::isfinite(metres_per_unit)) {
    throw Error("BvhImportOptions.metres_per_unit = " + Str(metres_per_unit) + " violates > 0 and finite");
  }
  if (!(frame_rate_hz >= 0.0) || !std::isfinite(frame_rate_hz)) {
    throw Error("BvhImportOptions.frame_rate_hz = " + Str(frame_rate_hz) + " violates >= 0 (0 = from the file)");
  }
}

JointTrajectories ImportBvh(const std::string& path, const BvhImportOptions& options) {
  options.Validate();
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": no such BVH file");

  // assimp: hierarchy -> aiNode tree, MOTION -> one aiAnimation (no skeleton mesh, no post-processing)
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, 1);
  const aiScene* scene = importer.ReadFile(path, 0);
  if (scene == nullptr) throw Error(path + ": BVH import failed (assimp): " + importer.GetErrorString());
  if (scene->mRootNode == nullptr || scene->mNumAnimations != 1 || scene->mAnimations[0]->mNumChannels == 0) {
    throw Error(path + ": not a BVH motion (expected a HIERARCHY and one MOTION)");
  }
  const aiAnimation& anim = *scene->mAnimations[0];

  std::vector<Node> nodes;
  Flatten(scene->mRootNode, -1, &nodes);
  std::map<std::string, int> by_name;
  for (std::size_t i = 0; i < nodes.size(); ++i) by_name[nodes[i].node->mName.C_Str()] = static_cast<int>(i);
  for (unsigned c = 0; c < anim.mNumChannels; ++c) {
    const auto it = by_name.find(anim.mChannels[c]->mNodeName.C_Str());
    if (it == by_name.end()) {
      throw Error(path + ": animation channel of unknown joint '" +
                  std::string(anim.mChannels[c]->mNodeName.C_Str()) + "'");
    }
    nodes[it->second].channel = anim.mChannels[c];
  }

  // frames: one rotation key per frame and joint, at tick = frame index
  const aiNodeAnim* root_channel = nodes[0].channel;
  if (root_channel == nullptr) throw Error(path + ": the ROOT joint has no channels");
  const int num_frames = static_cast<int>(root_channel->mNumRotationKeys);
  if (num_frames < 1 || !(std::abs(anim.mDuration - (num_frames - 1)) < 0.5)) {
    throw Error(path + ": MOTION has no frames (Frames: must be >= 1)");
  }
  for (const Node& n : nodes) {
    if (n.channel == nullptr) continue;
    const std::string name = n.node->mName.C_Str();
    if (static_cast<int>(n.channel->mNumRotationKeys) != num_frames) {
      throw Error(path + ": joint '" + name + "' has " + std::to_string(n.channel->mNumRotationKeys) +
                  " rotation keys, expected " + std::to_string(num_frames));
    }
    if (n.channel->mNumPositionKeys != 1 && static_cast<int>(n.channel->mNumPositionKeys) != num_frames) {
      throw Error(path + ": joint '" + name + "' has " + std::to_string(n.channel->mNumPositionKeys) +
                  " position keys, expected 1 or " + std::to_string(num_frames));
    }
    for (int f = 0; f < num_frames; ++f) {
      if (std::abs(n.channel->mRotationKeys[f].mTime - f) > 1e-6) {
        throw Error(path + ": joint '" + name + "': key " + std::to_string(f) + " is not at tick " + std::to_string(f));
      }
    }
  }

  // frame rate: ticks are frames, mTicksPerSecond = 1 / Frame Time
  double rate = options.frame_rate_hz;
  if (rate == 0.0) {
    rate = anim.mTicksPerSecond;
    if (!(rate > 0.0) || !std::isfinite(rate)) {
      throw Error(path + ": Frame Time must be > 0 (got a rate of " + Str(rate) + " frames per second)");
    }
    const double nearest = std::round(rate);
    if (nearest >= 1.0 && std::abs(rate - nearest) <= 1e-3 * rate) rate = nearest;
  }

  // the output joints: the root at its origin, every other joint at its distal end
  JointTrajectories out;
  out.source = path;
  out.frame_rate_hz = rate;
  std::vector<int> tracked;  // node index per output joint
  std::vector<bool> at_origin;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].channel == nullptr) continue;  // End Site
    const std::string bvh_name = nodes[i].node->mName.C_Str();
    out.names.push_back(i == 0 ? std::string("root") : ProjectJointName(options.joint_map, bvh_name));
    tracked.push_back(static_cast<int>(i));
    at_origin.push_back(i == 0);
  }
  // required joints, reported by both names
  std::string missing;
  for (const std::string& req : options.required_joints) {
    const int index = out.Index(req);
    if (index < 0) {
      missing += (missing.empty() ? "" : ", ") + BvhJointName(options.joint_map, req) + " (" + req + ")";
    } else if (!at_origin[index] && nodes[tracked[index]].first_child < 0) {
      throw Error(path + ": joint '" + std::string(nodes[tracked[index]].node->mName.C_Str()) +
                  "' has no child joint or End Site, so its distal end ('" + req + "') is undefined");
    }
  }
  if (!missing.empty()) throw Error(path + ": missing joints " + missing);

  // world transforms per frame (double precision from assimp's float keys)
  Eigen::Matrix3d world_from_bvh = Eigen::Matrix3d::Identity();
  if (options.z_up) world_from_bvh << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const double scale = options.metres_per_unit;
  std::vector<Eigen::Matrix3d> rotation(nodes.size());
  std::vector<Eigen::Vector3d> origin(nodes.size());
  out.positions.assign(num_frames, std::vector<Eigen::Vector3d>(tracked.size()));
  for (int f = 0; f < num_frames; ++f) {
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const Node& n = nodes[i];
      Eigen::Vector3d t;
      Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
      if (n.channel != nullptr) {
        const aiVectorKey& pk = n.channel->mPositionKeys[n.channel->mNumPositionKeys == 1 ? 0 : f];
        t = Eigen::Vector3d(pk.mValue.x, pk.mValue.y, pk.mValue.z);
        const aiQuaternion& q = n.channel->mRotationKeys[f].mValue;
        r = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
      } else {
        const aiMatrix4x4& m = n.node->mTransformation;
        t = Eigen::Vector3d(m.a4, m.b4, m.c4);
      }
      if (n.parent < 0) {
        origin[i] = t * scale;
        rotation[i] = r;
      } else {
        origin[i] = origin[n.parent] + rotation[n.parent] * (t * scale);
        rotation[i] = rotation[n.parent] * r;
      }
    }
    for (std::size_t k = 0; k < tracked.size(); ++k) {
      const Node& n = nodes[tracked[k]];
      const int at = at_origin[k] || n.first_child < 0 ? tracked[k] : n.first_child;
      const Eigen::Vector3d p = world_from_bvh * origin[at];
      if (!p.allFinite()) {
        throw Error(path + ": frame " + std::to_string(f + 1) + ", joint '" + std::string(n.node->mName.C_Str()) +
                    "': non-finite position");
      }
      out.positions[f][k] = p;
    }
  }
  return out;
}

}  // namespace gaitsynth::train
