#pragma once

#include <string>
#include <vector>

#include "gaitsynth/train/bvh/cmu_bvh_names.h"
#include "gaitsynth/train/mocap/forward_kinematics.h"

namespace gaitsynth::train {

// Options of the BVH motion import (a second mocap input path to the same trainer).
struct BvhImportOptions {
  // Metres per BVH length unit. The CMU BVH conversions keep the ASF unit, 1/0.45 inch = 0.056444 m
  // (datasets/README.md); other exporters write inches (0.0254) or centimetres (0.01).
  double metres_per_unit = 0.0254 / 0.45;
  // BVH is y up: convert to the project's z-up frame, (x, y, z)_zup = (x, -z, y)_bvh, as the ASF/AMC FK does.
  bool z_up = true;
  // 0: the file's `Frame Time`, snapped to the nearest integer rate when within 0.1 % of it (text frame times are
  // truncated: 0.008333 s is 120.005 Hz, and assimp reads it as a float). > 0 overrides the file.
  double frame_rate_hz = 0.0;
  // BVH joint -> project joint names (the segmentation uses the CMU ASF bone names).
  BvhJointMap joint_map = CmuBvhJointMap();
  // Project joints the file must provide (SegmentationOptions' defaults).
  std::vector<std::string> required_joints = {"root", "ltibia", "lfoot", "ltoes", "rtibia", "rfoot", "rtoes"};

  // Throws gaitsynth::Error naming the field, its value and the rule it breaks.
  void Validate() const;
};

// Reads a BVH file with assimp (skeleton = node hierarchy, motion = the aiAnimation's per-frame position and
// rotation keys; assimp composes each joint's Euler channels in its CHANNELS order into a quaternion) and evaluates
// the world position of every joint in every frame, in the JointTrajectories layout of the ASF/AMC forward
// kinematics: names[0] = "root" is the BVH ROOT joint's origin; every other joint, renamed by joint_map, is the
// segment that starts at it, positioned at its distal end (the origin of its first child joint, or its End Site);
// metres, z up. assimp semantics kept: a joint with 6 channels takes its position channels as its translation
// (its OFFSET is then ignored), any other joint its OFFSET. Throws gaitsynth::Error "<path>: <what>" on a missing or
// malformed file (with assimp's message), on missing required joints (BVH and project names), on a required joint
// without a child or End Site, on a zero or negative Frame Time, no frames, or a non-finite value.
JointTrajectories ImportBvh(const std::string& path, const BvhImportOptions& options = {});

}  // namespace gaitsynth::train
