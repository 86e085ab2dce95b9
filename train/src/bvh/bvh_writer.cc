#include "gaitsynth/train/bvh/bvh_writer.h"

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsynth/core/error.h"
#include "gaitsynth/core/file_io.h"

namespace gaitsynth::train {
namespace {

constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

Eigen::Matrix3d AxisRotation(int axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  r(i, i) = c;
  r(i, j) = -s;
  r(j, i) = s;
  r(j, j) = c;
  return r;
}

// C of an Acclaim `axis` line: the first axis of the order is applied first (fixed axes)
Eigen::Matrix3d AcclaimAxis(const Eigen::Vector3d& angles_rad, const AxisOrder& order) {
  Eigen::Matrix3d c = Eigen::Matrix3d::Identity();
  for (int k = 0; k < 3; ++k) c = AxisRotation(order[k], angles_rad[order[k]]) * c;
  return c;
}

const char* kRotationChannel[3] = {"Xrotation", "Yrotation", "Zrotation"};

struct BvhJoint {
  int bone = -1;                    // -1 = root
  std::string name;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // BVH units
  std::vector<int> children;        // BvhJoint indices
  Eigen::Vector3d end_site = Eigen::Vector3d::Zero();
  std::array<int, 3> order = {2, 1, 0};
  Eigen::Matrix3d c = Eigen::Matrix3d::Identity();
  const std::vector<Dof>* dofs = nullptr;
  int value_offset = 0;             // first AMC value of this joint in a frame
};

class Formatter {
 public:
  explicit Formatter(int precision) : precision_(precision) {}
  void Number(double v, std::string* out) const {
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.*g", precision_, v == 0.0 ? 0.0 : v);  // no "-0"
    out->append(buf);
  }

 private:
  int precision_;
};

void WriteJoint(const std::vector<BvhJoint>& joints, int j, int depth, const Formatter& fmt, std::string* out) {
  const BvhJoint& joint = joints[j];
  const std::string indent(depth, '\t');
  out->append(indent).append(depth == 0 ? "ROOT " : "JOINT ").append(joint.name).append("\n");
  out->append(indent).append("{\n");
  out->append(indent).append("\tOFFSET");
  for (int k = 0; k < 3; ++k) {
    out->push_back(' ');
    fmt.Number(joint.offset[k], out);
  }
  out->append("\n").append(indent).append(depth == 0 ? "\tCHANNELS 6 Xposition Yposition Zposition" : "\tCHANNELS 3");
  for (int k = 0; k < 3; ++k) out->append(" ").append(kRotationChannel[joint.order[k]]);
  out->append("\n");
  for (int child : joint.children) WriteJoint(joints, child, depth + 1, fmt, out);
  if (joint.children.empty()) {
    out->append(indent).append("\tEnd Site\n").append(indent).append("\t{\n").append(indent).append("\t\tOFFSET");
    for (int k = 0; k < 3; ++k) {
      out->push_back(' ');
      fmt.Number(joint.end_site[k], out);
    }
    out->append("\n").append(indent).append("\t}\n");
  }
  out->append(indent).append("}\n");
}

}  // namespace

void BvhWriterOptions::Validate() const {
  auto fail = [](const std::string& field, double value, const std::string& rule) {
    throw Error("BvhWriterOptions." + field + " = " + std::to_string(value) + " violates " + rule);
  };
  if (!(asf_units_per_bvh_unit > 0.0) || !std::isfinite(asf_units_per_bvh_unit)) {
    fail("asf_units_per_bvh_unit", asf_units_per_bvh_unit, "> 0 and finite");
  }
  if (!(frame_rate_hz > 0.0) || !std::isfinite(frame_rate_hz)) fail("frame_rate_hz", frame_rate_hz, "> 0 and finite");
  if (precision < 6 || precision > 17) fail("precision", precision, "in [6, 17]");
}

std::array<int, 3> BvhRotationOrder(const std::vector<Dof>& dofs) {
  std::array<int, 3> order{};
  bool used[3] = {false, false, false};
  int n = 0;
  for (auto it = dofs.rbegin(); it != dofs.rend(); ++it) {
    if (!IsRotation(*it)) continue;
    const int axis = DofAxis(*it);
    if (!used[axis]) {
      used[axis] = true;
      order[n++] = axis;
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (!used[axis]) order[n++] = axis;
  }
  return order;
}

std::array<double, 3> EulerAngles(const double r[3][3], const std::array<int, 3>& order) {
  const int i = order[0], j = order[1], k = order[2];
  // parity of the axis permutation: +1 for xyz, yzx, zxy
  const double s = ((j - i + 3) % 3 == 1) ? 1.0 : -1.0;
  const double sin_b = std::max(-1.0, std::min(1.0, s * r[i][k]));
  const double b = std::asin(sin_b);
  double a, c;
  if (std::abs(sin_b) < 1.0 - 1e-12) {
    a = std::atan2(-s * r[j][k], r[k][k]);
    c = std::atan2(-s * r[i][j], r[i][i]);
  } else {
    // gimbal lock: only a + c (or a - c) is defined; take c = 0
    c = 0.0;
    a = std::atan2(s * r[k][j], r[j][j]);
  }
  return {a, b, c};
}

std::string WriteBvhString(const Skeleton& skeleton, const Motion& motion, const BvhWriterOptions& options) {
  options.Validate();
  const int num_bones = static_cast<int>(skeleton.bones.size());
  // the motion must have been parsed against this skeleton
  bool layout_ok = static_cast<int>(motion.counts.size()) == 1 + num_bones &&
                   static_cast<int>(motion.offsets.size()) == 1 + num_bones && motion.num_frames >= 0 &&
                   motion.values.size() == static_cast<std::size_t>(motion.num_frames) * motion.values_per_frame &&
                   motion.counts[0] == static_cast<int>(skeleton.root.order.size());
  for (int b = 0; layout_ok && b < num_bones; ++b) {
    layout_ok = motion.counts[1 + b] == static_cast<int>(skeleton.bones[b].dofs.size());
  }
  if (!layout_ok) {
    throw Error(motion.source + ": motion layout does not match skeleton " + skeleton.source);
  }

  // hierarchy: one BVH joint per ASF joint, frames aligned with the ASF world frame at rest
  const double scale = 1.0 / options.asf_units_per_bvh_unit;
  std::vector<BvhJoint> joints;
  std::vector<int> joint_of_bone(num_bones, -1);
  joints.push_back({});
  joints[0].name = BvhJointName(options.joint_map, "root");
  joints[0].order = BvhRotationOrder(skeleton.root.order);
  joints[0].c = AcclaimAxis(skeleton.root.orientation_rad, skeleton.root.axis);
  joints[0].dofs = &skeleton.root.order;
  joints[0].value_offset = motion.offsets[0];
  // depth-first, children in :hierarchy order, so the MOTION columns follow the HIERARCHY text
  std::vector<std::pair<int, int>> stack;  // (bone, parent BvhJoint)
  for (auto it = skeleton.root_children.rbegin(); it != skeleton.root_children.rend(); ++it) stack.push_back({*it, 0});
  while (!stack.empty()) {
    const auto [b, parent] = stack.back();
    stack.pop_back();
    const Bone& bone = skeleton.bones[b];
    for (Dof d : bone.dofs) {
      if (!IsRotation(d)) {
        throw Error(skeleton.source + ":" + std::to_string(bone.line) + ": bone '" + bone.name + "' has dof '" +
                    DofName(d) + "': BVH joints only rotate (translation and length dofs are not supported)");
      }
    }
    BvhJoint joint;
    joint.bone = b;
    joint.name = BvhJointName(options.joint_map, bone.name);
    if (joints[parent].bone >= 0) {
      const Bone& pb = skeleton.bones[joints[parent].bone];
      joint.offset = pb.direction * pb.length * scale;
    }
    joint.end_site = bone.direction * bone.length * scale;
    joint.order = BvhRotationOrder(bone.dofs);
    joint.c = AcclaimAxis(bone.axis_rad, bone.axis_order);
    joint.dofs = &bone.dofs;
    joint.value_offset = motion.offsets[1 + b];
    const int index = static_cast<int>(joints.size());
    joints.push_back(joint);
    joints[parent].children.push_back(index);
    joint_of_bone[b] = index;
    for (auto it = bone.children.rbegin(); it != bone.children.rend(); ++it) stack.push_back({*it, index});
  }
  for (int b = 0; b < num_bones; ++b) {
    if (joint_of_bone[b] < 0) {
      throw Error(skeleton.source + ": bone '" + skeleton.bones[b].name + "' is not in the hierarchy");
    }
  }

  const Formatter fmt(options.precision);
  std::string out = "HIERARCHY\n";
  WriteJoint(joints, 0, 0, fmt, &out);
  out += "MOTION\nFrames: " + std::to_string(motion.num_frames) + "\nFrame Time: ";
  fmt.Number(1.0 / options.frame_rate_hz, &out);
  out += "\n";

  // motion: per joint the Euler angles of L = C M C^-1 in its BVH order (the `axis` fold)
  const double radians_per_unit = motion.RadiansPerUnit();
  for (int f = 0; f < motion.num_frames; ++f) {
    const double* values = motion.FrameValues(f);
    for (std::size_t j = 0; j < joints.size(); ++j) {
      const BvhJoint& joint = joints[j];
      const double* v = values + joint.value_offset;
      Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      for (std::size_t k = 0; k < joint.dofs->size(); ++k) {
        const Dof d = (*joint.dofs)[k];
        if (IsRotation(d)) {
          m = AxisRotation(DofAxis(d), v[k] * radians_per_unit) * m;
        } else if (d != Dof::kL) {
          t[DofAxis(d)] += v[k];
        }
      }
      if (j == 0) {
        const Eigen::Vector3d p = (skeleton.root.position + t) * scale;
        for (int k = 0; k < 3; ++k) {
          fmt.Number(p[k], &out);
          out.push_back(' ');
        }
      }
      const Eigen::Matrix3d local = joint.c * m * joint.c.transpose();
      double r[3][3];
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) r[a][b] = local(a, b);
      }
      const std::array<double, 3> angles = EulerAngles(r, joint.order);
      for (int k = 0; k < 3; ++k) {
        fmt.Number(angles[k] * kRadToDeg, &out);
        out.push_back(j + 1 == joints.size() && k == 2 ? '\n' : ' ');
      }
    }
  }
  return out;
}

void WriteBvhFile(const std::string& path, const Skeleton& skeleton, const Motion& motion,
                  const BvhWriterOptions& options) {
  WriteFileAtomically(path, WriteBvhString(skeleton, motion, options));
}

}  // namespace gaitsynth::train
