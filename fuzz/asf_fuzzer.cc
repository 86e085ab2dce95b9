// libFuzzer harness of the ASF parser (train/src/mocap/asf_parser.cc): ParseAsfString, then the forward
// kinematics model of an accepted skeleton evaluated at its rest pose.
#include <cmath>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_harness.h"
#include "gaitsynth/train/mocap/asf_parser.h"
#include "gaitsynth/train/mocap/forward_kinematics.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) { return 0; }

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using gaitsynth::fuzz::Require;
  const std::string origin = "fuzz.asf";
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  gaitsynth::fuzz::g_last_outcome = gaitsynth::fuzz::Run(origin, [&] {
    const gaitsynth::train::Skeleton skeleton = gaitsynth::train::ParseAsfString(text, origin);
    // the hierarchy is a tree over every bone, parents first
    Require(skeleton.topological_order.size() == skeleton.bones.size(), "topological order covers every bone");
    std::vector<char> placed(skeleton.bones.size(), 0);
    for (int b : skeleton.topological_order) {
      Require(b >= 0 && b < static_cast<int>(skeleton.bones.size()), "topological index in range");
      const int parent = skeleton.bones[b].parent;
      Require(parent == -1 || placed[parent], "parent before child");
      placed[b] = 1;
    }
    for (const auto& bone : skeleton.bones) {
      Require(bone.limits.empty() || bone.limits.size() == bone.dofs.size(), "one limit pair per dof");
      Require(std::isfinite(bone.length) && bone.length >= 0.0, "finite non-negative length");
      Require(bone.direction.allFinite(), "finite direction");
      const double norm = bone.direction.norm();
      Require(std::abs(norm - 1.0) < 1e-9 || (norm == 0.0 && bone.length == 0.0),
              "unit direction, or zero direction and zero length");
    }
    // a skeleton the parser accepts must be usable by the kinematics
    const gaitsynth::train::ForwardKinematicsModel fk(skeleton);
    std::vector<double> rest(static_cast<std::size_t>(fk.values_per_frame()), 0.0);
    std::vector<Eigen::Vector3d> positions(static_cast<std::size_t>(fk.num_joints()));
    std::vector<Eigen::Matrix3d> rotations(static_cast<std::size_t>(fk.num_joints()));
    fk.ComputeFrame(rest.data(), 1.0, positions.data(), rotations.data());
  });
  return 0;
}
