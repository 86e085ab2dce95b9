#pragma once

#include <string>
#include <utility>
#include <vector>

namespace gaitsynth::train {

// (BVH joint name, project / CMU ASF bone name) pairs.
using BvhJointMap = std::vector<std::pair<std::string, std::string>>;

// The joint names of the common CMU BVH conversions (cgspeed / B. Hahne, 2008), which keep the ASF skeleton's
// topology one to one: Hips = root, LHipJoint = lhipjoint, LeftUpLeg = lfemur, LeftLeg = ltibia,
// LeftFoot = lfoot, LeftToeBase = ltoes, ... (and Right*, LowerBack, Spine, Spine1, Neck, Neck1, Head,
// LeftShoulder, LeftArm, LeftForeArm, LeftHand, LeftFingerBase, LeftHandIndex1, LThumb, ...).
// A BVH joint is named after the segment that starts at it, an ASF bone after the same segment: BVH LeftLeg
// runs knee -> ankle like ASF ltibia, so the ASF bone's position (its distal end, the ankle) is the origin of the
// BVH joint's child (LeftFoot) or its End Site.
const BvhJointMap& CmuBvhJointMap();

// The project name of a BVH joint under `map` (the BVH name itself when unmapped), and the reverse.
std::string ProjectJointName(const BvhJointMap& map, const std::string& bvh_name);
std::string BvhJointName(const BvhJointMap& map, const std::string& project_name);

}  // namespace gaitsynth::train
