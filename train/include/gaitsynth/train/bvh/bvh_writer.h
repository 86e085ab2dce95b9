#pragma once

#include <array>
#include <string>
#include <vector>

#include "gaitsynth/train/bvh/cmu_bvh_names.h"
#include "gaitsynth/train/mocap/motion.h"
#include "gaitsynth/train/mocap/skeleton.h"

namespace gaitsynth::train {

// Options of the ASF/AMC -> BVH conversion (used to test the BVH import without shipping BVH recordings).
struct BvhWriterOptions {
  // BVH length unit = this many ASF length units (1: keep the ASF unit, as the CMU BVH conversions do).
  double asf_units_per_bvh_unit = 1.0;
  // AMC files do not store the rate; CMU records at 120 Hz (datasets/README.md).
  double frame_rate_hz = 120.0;
  // Significant digits of every number (assimp reads floats: 9 digits round-trip a float).
  int precision = 10;
  // ASF bone -> BVH joint names (the CMU BVH conversions' by default).
  BvhJointMap joint_map = CmuBvhJointMap();

  // Throws gaitsynth::Error naming the field, its value and the rule it breaks.
  void Validate() const;
};

// BVH rotation channels of an ASF joint, in the order they are listed (outermost first: R = R_c0 R_c1 R_c2).
// Acclaim applies the dofs in file order about fixed axes, M = R_dk ... R_d1, so the listing is the dof order
// reversed, followed by the axes the joint has no dof for (their angles are nonzero because of the `axis` fold,
// see WriteBvhString). rx ry rz -> {z, y, x} ("Zrotation Yrotation Xrotation", the CMU BVH root); rx -> {x, y, z};
// rx rz -> {z, x, y}. Axis 0 = x, 1 = y, 2 = z.
std::array<int, 3> BvhRotationOrder(const std::vector<Dof>& dofs);

// Euler angles (radians) of R = R_order[0](a0) R_order[1](a1) R_order[2](a2) about the coordinate axes
// (Tait-Bryan, distinct axes); at gimbal lock a2 = 0.
std::array<double, 3> EulerAngles(const double r[3][3], const std::array<int, 3>& order);

// BVH text of an ASF/AMC trial. Every BVH joint frame is aligned with the ASF world frame at rest (y up, ASF
// units), so a joint's OFFSET is its parent bone's direction * length (0 under the root) and an End Site's its own.
// ASF's per-bone `axis` C has no BVH counterpart: it is folded into the rotation channels, whose angles are the
// Euler angles (BvhRotationOrder) of the bone's local rotation L = C M C^-1 (forward_kinematics.h), not the AMC
// values. The root has 6 channels, OFFSET 0 and position channels = ASF root position + AMC translation. This keeps
// the hierarchy one to one with the ASF (no inserted fixed nodes), as the CMU BVH conversions do.
// Throws gaitsynth::Error if a bone has translation or length dofs (BVH joints rotate only) or the motion does not
// match the skeleton.
std::string WriteBvhString(const Skeleton& skeleton, const Motion& motion, const BvhWriterOptions& options = {});

// Same, written atomically to path.
void WriteBvhFile(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                  const BvhWriterOptions& options = {});

}  // namespace gaitsynth::train
