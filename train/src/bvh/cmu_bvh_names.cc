#include "gaitsynth/train/bvh/cmu_bvh_names.h"

namespace gaitsynth::train {

const BvhJointMap& CmuBvhJointMap() {
  // the 31 joints of the CMU skeleton, in 08.asf order after the root
  static const BvhJointMap map = {
      {"Hips", "root"},
      {"LHipJoint", "lhipjoint"},   {"LeftUpLeg", "lfemur"},      {"LeftLeg", "ltibia"},
      {"LeftFoot", "lfoot"},        {"LeftToeBase", "ltoes"},     {"RHipJoint", "rhipjoint"},
      {"RightUpLeg", "rfemur"},     {"RightLeg", "rtibia"},       {"RightFoot", "rfoot"},
      {"RightToeBase", "rtoes"},    {"LowerBack", "lowerback"},   {"Spine", "upperback"},
      {"Spine1", "thorax"},         {"Neck", "lowerneck"},        {"Neck1", "upperneck"},
      {"Head", "head"},             {"LeftShoulder", "lclavicle"}, {"LeftArm", "lhumerus"},
      {"LeftForeArm", "lradius"},   {"LeftHand", "lwrist"},       {"LeftFingerBase", "lhand"},
      {"LeftHandIndex1", "lfingers"}, {"LThumb", "lthumb"},       {"RightShoulder", "rclavicle"},
      {"RightArm", "rhumerus"},     {"RightForeArm", "rradius"},  {"RightHand", "rwrist"},
      {"RightFingerBase", "rhand"}, {"RightHandIndex1", "rfingers"}, {"RThumb", "rthumb"},
  };
  return map;
}

std::string ProjectJointName(const BvhJointMap& map, const std::string& bvh_name) {
  for (const auto& [bvh, project] : map) {
    if (bvh == bvh_name) return project;
  }
  return bvh_name;
}

std::string BvhJointName(const BvhJointMap& map, const std::string& project_name) {
  for (const auto& [bvh, project] : map) {
    if (project == project_name) return bvh;
  }
  return project_name;
}

}  // namespace gaitsynth::train
