#include "gaitsynth/train/mocap/forward_kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "gaitsynth/core/error.h"
#include "gaitsynth/train/mocap/amc_parser.h"
#include "gaitsynth/train/mocap/asf_parser.h"
#include "mocap_test_util.h"
#include "testing/allocation_counter.h"

namespace gaitsynth::train {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using testing::CmuDir;
using testing::ExpectError;
using testing::kTinyAmc;
using testing::kTinyAsf;
using testing::ReadOrFail;
using testing::ReplaceLine;
using testing::ToLf;

constexpr double kDeg = 3.14159265358979323846 / 180.0;

const Skeleton& Subject08() {
  static const Skeleton s = ParseAsf(CmuDir("08") + "/08.asf");
  return s;
}

JointTrajectories Trial08(const std::string& trial) {
  return LoadTrial(CmuDir("08") + "/08.asf", CmuDir("08") + "/" + trial + ".amc");
}

Vector3d ZUp(const Vector3d& p_cmu) { return Vector3d(p_cmu.x(), -p_cmu.z(), p_cmu.y()); }

Matrix3d AxisAngle(int axis, double angle) {
  return Eigen::AngleAxisd(angle, Vector3d::Unit(axis)).toRotationMatrix();
}

// Independent reference: Eigen::AngleAxis per axis, computed in the CMU y-up frame and mapped to
// z up at the end. reversed_dofs composes the AMC rotations in the opposite order (a wrong
// convention, used as a negative control).
std::vector<std::vector<Vector3d>> ReferenceFk(const Skeleton& s, const Motion& m, bool reversed_dofs) {
  const double u = s.MetresPerUnit();
  const double rad = m.RadiansPerUnit();
  std::vector<std::vector<Vector3d>> out(m.num_frames, std::vector<Vector3d>(1 + s.bones.size()));
  auto axis_matrix = [](const Vector3d& angles, const AxisOrder& order) {
    Matrix3d c = Matrix3d::Identity();
    for (int k = 0; k < 3; ++k) c = AxisAngle(order[k], angles[order[k]]) * c;
    return c;
  };
  for (int f = 0; f < m.num_frames; ++f) {
    auto motion_rotation = [&](int joint, const std::vector<Dof>& dofs) {
      Matrix3d r = Matrix3d::Identity();
      for (std::size_t k = 0; k < dofs.size(); ++k) {
        if (!IsRotation(dofs[k])) continue;
        const Matrix3d step = AxisAngle(DofAxis(dofs[k]), m.Value(f, joint, static_cast<int>(k)) * rad);
        r = reversed_dofs ? Matrix3d(r * step) : Matrix3d(step * r);
      }
      return r;
    };
    std::vector<Matrix3d> global(1 + s.bones.size());
    std::vector<Vector3d> p(1 + s.bones.size());
    const Matrix3d c_root = axis_matrix(s.root.orientation_rad, s.root.axis);
    global[0] = c_root * motion_rotation(0, s.root.order) * c_root.transpose();
    Vector3d t = Vector3d::Zero();
    for (std::size_t k = 0; k < s.root.order.size(); ++k) {
      if (!IsRotation(s.root.order[k])) t[DofAxis(s.root.order[k])] = m.Value(f, 0, static_cast<int>(k));
    }
    p[0] = (s.root.position + t) * u;
    for (int b : s.topological_order) {
      const Bone& bone = s.bones[b];
      const Matrix3d c = axis_matrix(bone.axis_rad, bone.axis_order);
      const int parent = bone.parent < 0 ? 0 : 1 + bone.parent;
      global[1 + b] = global[parent] * c * motion_rotation(1 + b, bone.dofs) * c.inverse();
      p[1 + b] = p[parent] + global[1 + b] * bone.direction * bone.length * u;
    }
    for (std::size_t j = 0; j < p.size(); ++j) out[f][j] = ZUp(p[j]);
  }
  return out;
}

double MaxDeviation(const std::vector<std::vector<Vector3d>>& a, const std::vector<std::vector<Vector3d>>& b) {
  double worst = 0.0;
  for (std::size_t f = 0; f < a.size(); ++f) {
    for (std::size_t j = 0; j < a[f].size(); ++j) worst = std::max(worst, (a[f][j] - b[f][j]).norm());
  }
  return worst;
}

// Horizontal speed of joint j between frames f-1 and f, m/s.
double HorizontalSpeed(const JointTrajectories& t, int f, int j) {
  const Vector3d d = t.positions[f][j] - t.positions[f - 1][j];
  return std::hypot(d.x(), d.y()) * t.frame_rate_hz;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

TEST(ForwardKinematics, MatchesIndependentAxisAngleReference) {
  const Skeleton& s = Subject08();
  for (const char* trial : {"08_01", "08_04"}) {
    const Motion m = ParseAmc(CmuDir("08") + "/" + trial + ".amc", s);
    const JointTrajectories t = ComputeForwardKinematics(s, m);
    // measured max deviation 9.1e-16 m
    EXPECT_LT(MaxDeviation(t.positions, ReferenceFk(s, m, false)), 1e-14) << trial;
  }
}

TEST(ForwardKinematics, ZeroPoseIsRestPoseSumOfDirectionsTimesLengths) {
  const Skeleton& s = Subject08();
  Motion m = ParseAmc(CmuDir("08") + "/08_01.amc", s);
  m.num_frames = 1;
  m.values.assign(m.values_per_frame, 0.0);
  const JointTrajectories t = ComputeForwardKinematics(s, m);
  const double u = s.MetresPerUnit();
  ASSERT_EQ(t.positions.size(), 1u);
  EXPECT_EQ(t.positions[0][0], Vector3d::Zero());
  for (std::size_t b = 0; b < s.bones.size(); ++b) {
    Vector3d sum = Vector3d::Zero();
    for (int at = static_cast<int>(b); at >= 0; at = s.bones[at].parent) {
      sum += s.bones[at].direction * s.bones[at].length * u;
    }
    // measured at most 2.3e-16 m
    EXPECT_LT((t.positions[0][1 + b] - ZUp(sum)).norm(), 3e-15) << s.bones[b].name;
  }
  // at rest CMU's legs point down (-y in the file): the ankles are below the root, in z up
  EXPECT_LT(t.positions[0][t.Index("ltibia")].z(), -0.7);
  EXPECT_GT(t.positions[0][t.Index("head")].z(), 0.5);
}

TEST(ForwardKinematics, BoneRotationIsConjugatedByAxisFrame) {
  // one bone along +x with axis 0 0 90 (C = Rz(90)), rx = 90 deg: L = C Rx(90) C^-1 = Ry(90),
  // so the end goes to Ry(90) (1,0,0) = (0,0,-1) (y up) = (0,1,0) (z up), times the length
  const std::string asf =
      ":units\n length 1\n angle deg\n:root\n order TX TY TZ RX RY RZ\n axis XYZ\n position 0 0 0\n"
      " orientation 0 0 0\n:bonedata\n begin\n id 1\n name b\n direction 1 0 0\n length 10\n"
      " axis 0 0 90 XYZ\n dof rx\n end\n:hierarchy\n begin\n root b\n end\n";
  const Skeleton s = ParseAsfString(asf, "one.asf");
  const Motion m = ParseAmcString(":DEGREES\n1\nroot 1 2 3 0 0 0\nb 90\n2\nroot 0 0 0 0 90 0\nb 0\n", "one.amc", s);
  const JointTrajectories t = ComputeForwardKinematics(s, m);
  const double l = 10 * 0.0254;  // length unit 1 = 1 inch
  // frame 1: root at (1, 2, 3) inch y up = (1, -3, 2) inch z up
  EXPECT_LT((t.positions[0][0] - Vector3d(1, -3, 2) * 0.0254).norm(), 1e-15);
  EXPECT_LT((t.positions[0][1] - t.positions[0][0] - Vector3d(0, l, 0)).norm(), 1e-15);
  // frame 2: root ry = 90 deg turns +x into -z (y up) = +y (z up)
  EXPECT_LT((t.positions[1][1] - Vector3d(0, l, 0)).norm(), 1e-15);
}

TEST(ForwardKinematics, DofsComposeInFileOrderAboutFixedAxes) {
  // dof rx rz with rx = 90, rz = 90: M = Rz(90) Rx(90); +y -> Rx -> +z -> Rz -> +z.
  // The other order, Rx(90) Rz(90), would give +y -> -x -> -x.
  const std::string asf =
      ":root\n order TX TY TZ RX RY RZ\n axis XYZ\n:bonedata\n begin\n name b\n direction 0 1 0\n length 1\n"
      " axis 0 0 0 XYZ\n dof rx rz\n end\n:hierarchy\n begin\n root b\n end\n";
  const Skeleton s = ParseAsfString(asf, "order.asf");
  const Motion m = ParseAmcString("1\nroot 0 0 0 0 0 0\nb 90 90\n", "order.amc", s);
  ForwardKinematicsOptions yup;
  yup.z_up = false;
  const JointTrajectories t = ComputeForwardKinematics(s, m, yup);
  EXPECT_LT((t.positions[0][1] - Vector3d(0, 0, 0.0254)).norm(), 1e-15);
  // "dof rz rx" reads the values in the other order and applies rz first: +y -> -x -> -x
  const Skeleton r = ParseAsfString(ReplaceLine(asf, 10, " dof rz rx"), "order.asf");
  const JointTrajectories tr = ComputeForwardKinematics(r, ParseAmcString("1\nroot 0 0 0 0 0 0\nb 90 90\n", "o.amc", r), yup);
  EXPECT_LT((tr.positions[0][1] - Vector3d(-0.0254, 0, 0)).norm(), 1e-15);
}

TEST(ForwardKinematics, TranslationAndLengthDofsMoveTheBoneEnd) {
  // tx along the bone's C axes (C = Rz(90): x -> y), l lengthens the bone; units: length 1 = 1 inch
  const std::string asf =
      ":root\n order TX TY TZ RX RY RZ\n axis XYZ\n:bonedata\n begin\n name b\n direction 1 0 0\n length 2\n"
      " axis 0 0 90 XYZ\n dof tx l\n end\n:hierarchy\n begin\n root b\n end\n";
  const Skeleton s = ParseAsfString(asf, "t.asf");
  ForwardKinematicsOptions yup;
  yup.z_up = false;
  const JointTrajectories t = ComputeForwardKinematics(s, ParseAmcString("1\nroot 0 0 0 0 0 0\nb 3 1\n", "t.amc", s), yup);
  EXPECT_LT((t.positions[0][1] - Vector3d(3, 3, 0) * 0.0254).norm(), 1e-15);
}

TEST(ForwardKinematics, ZUpIsRotationOfYUpFrame) {
  const Skeleton& s = Subject08();
  const Motion m = ParseAmc(CmuDir("08") + "/08_02.amc", s);
  ForwardKinematicsOptions yup;
  yup.z_up = false;
  const JointTrajectories a = ComputeForwardKinematics(s, m);
  const JointTrajectories b = ComputeForwardKinematics(s, m, yup);
  double worst = 0.0;
  for (std::size_t f = 0; f < a.positions.size(); ++f) {
    for (std::size_t j = 0; j < a.names.size(); ++j) worst = std::max(worst, (a.positions[f][j] - ZUp(b.positions[f][j])).norm());
  }
  EXPECT_LT(worst, 1e-14);  // measured 8.9e-16 m
}

TEST(ForwardKinematics, PreservesBoneLengthsInEveryFrame) {
  for (const auto& [subject, trial] : {std::pair<std::string, std::string>{"08", "08_01"}, {"08", "08_04"}, {"35", "35_01"}}) {
    const Skeleton s = ParseAsf(CmuDir(subject) + "/" + subject + ".asf");
    const JointTrajectories t = ComputeForwardKinematics(s, ParseAmc(CmuDir(subject) + "/" + trial + ".amc", s));
    double worst = 0.0;
    for (const auto& frame : t.positions) {
      for (std::size_t b = 0; b < s.bones.size(); ++b) {
        const int parent = s.bones[b].parent < 0 ? 0 : 1 + s.bones[b].parent;
        const double l = (frame[1 + b] - frame[parent]).norm();
        worst = std::max(worst, std::abs(l - s.bones[b].length * s.MetresPerUnit()));
      }
    }
    // measured at most 3.3e-16 m (the issue asks for 1e-9; we hold ten times the residual)
    EXPECT_LT(worst, 5e-15) << trial;
  }
}

TEST(ForwardKinematics, FeetMeetTheGroundAtOneHeightAcrossFeetAndTrials) {
  // Stance: frames where the ball of the foot (lfoot/rfoot end) moves < 0.15 m/s horizontally.
  // Measured median stance ball heights: 08_01 0.040/0.028, 08_02 0.049/0.024, 08_04 0.041/0.031 m
  // (l/r); 35_01 0.038/0.034. Lowest ankle (tibia end) per trial and foot: 0.002-0.036 m.
  std::vector<double> stance_heights;
  std::vector<double> min_ankles;
  for (const char* trial : {"08_01", "08_02", "08_04"}) {
    const JointTrajectories t = Trial08(trial);
    for (const char* side : {"l", "r"}) {
      const int ball = t.Index(std::string(side) + "foot");
      const int ankle = t.Index(std::string(side) + "tibia");
      ASSERT_GE(ball, 0);
      ASSERT_GE(ankle, 0);
      std::vector<double> heights;
      double min_ankle = 1e9;
      for (std::size_t f = 1; f < t.positions.size(); ++f) {
        min_ankle = std::min(min_ankle, t.positions[f][ankle].z());
        if (HorizontalSpeed(t, static_cast<int>(f), ball) < 0.15) heights.push_back(t.positions[f][ball].z());
      }
      // each foot is in stance for a good part of a walk (measured 68-201 frames)
      EXPECT_GT(heights.size(), 50u) << trial << side;
      const double h = Median(heights);
      EXPECT_GT(h, 0.0) << trial << side;
      EXPECT_LT(h, 0.07) << trial << side;
      stance_heights.push_back(h);
      min_ankles.push_back(min_ankle);
    }
  }
  const auto [lo, hi] = std::minmax_element(stance_heights.begin(), stance_heights.end());
  EXPECT_LT(*hi - *lo, 0.035);  // measured spread 0.024 m: one floor for both feet, all trials
  const auto [alo, ahi] = std::minmax_element(min_ankles.begin(), min_ankles.end());
  EXPECT_GT(*alo, -0.02);
  EXPECT_LT(*ahi, 0.06);
  EXPECT_LT(*ahi - *alo, 0.05);  // measured 0.033 m
}

TEST(ForwardKinematics, BodyIsUprightWithZUp) {
  for (const char* trial : {"08_01", "08_02", "08_04"}) {
    const JointTrajectories t = Trial08(trial);
    const int root = t.Index("root");
    const int head = t.Index("head");
    ASSERT_EQ(root, 0);
    for (const auto& frame : t.positions) {
      // measured: head at least 0.609 m above the root, root at 0.84-0.95 m
      ASSERT_GT(frame[head].z() - frame[root].z(), 0.5) << trial;
      ASSERT_GT(frame[root].z(), 0.75) << trial;
      ASSERT_LT(frame[root].z(), 1.05) << trial;
      ASSERT_GT(frame[t.Index("lowerneck")].z(), frame[t.Index("lowerback")].z()) << trial;
    }
  }
}

TEST(ForwardKinematics, WalkingSpeedIsPlausible) {
  // Mean horizontal root speed over the trial. Measured: 08_01 1.60, 08_02 1.54, 08_04 (slow
  // walk) 1.05 m/s; subject 35 1.18-1.29 m/s. Adults walk at 1.2-1.5 m/s, briskly up to ~1.8.
  auto speed = [](const JointTrajectories& t, double* straightness) {
    const Vector3d d = t.positions.back()[0] - t.positions.front()[0];
    double path = 0.0;
    for (std::size_t f = 1; f < t.positions.size(); ++f) path += HorizontalSpeed(t, static_cast<int>(f), 0) / t.frame_rate_hz;
    const double distance = std::hypot(d.x(), d.y());
    *straightness = path / distance;
    return distance / ((t.positions.size() - 1) / t.frame_rate_hz);
  };
  double straightness = 0.0;
  const double v1 = speed(Trial08("08_01"), &straightness);
  EXPECT_GT(v1, 1.3);
  EXPECT_LT(v1, 1.9);
  EXPECT_LT(straightness, 1.05);  // a straight walk (measured 1.0007)
  const double v2 = speed(Trial08("08_02"), &straightness);
  EXPECT_GT(v2, 1.3);
  EXPECT_LT(v2, 1.9);
  const double v4 = speed(Trial08("08_04"), &straightness);
  EXPECT_GT(v4, 0.8);
  EXPECT_LT(v4, 1.3);
  EXPECT_LT(v4, 0.8 * v1);  // the slow walk is slower
  const JointTrajectories t35 = LoadTrial(CmuDir("35") + "/35.asf", CmuDir("35") + "/35_01.amc");
  const double v35 = speed(t35, &straightness);
  EXPECT_GT(v35, 1.0);
  EXPECT_LT(v35, 1.6);
  // frame rate is an option and scales speed
  ForwardKinematicsOptions slow;
  slow.frame_rate_hz = 60.0;
  const JointTrajectories half = LoadTrial(CmuDir("08") + "/08.asf", CmuDir("08") + "/08_01.amc", slow);
  EXPECT_EQ(half.frame_rate_hz, 60.0);
  EXPECT_NEAR(speed(half, &straightness), v1 / 2, 1e-12);
}

TEST(ForwardKinematics, AcclaimRotationOrderKeepsTheStanceFootStill) {
  // Physics check of the rotation convention: while walking one foot is nearly always planted,
  // so the slower of the two balls of the feet should barely move. Measured median of
  // min(left, right) ball speed: 0.137 / 0.091 m/s (08_01 / 08_04) with M = Rz Ry Rx; composing
  // the same values as Rx Ry Rz gives 0.377 / 0.239 m/s.
  const Skeleton& s = Subject08();
  for (const char* trial : {"08_01", "08_04"}) {
    const Motion m = ParseAmc(CmuDir("08") + "/" + trial + ".amc", s);
    JointTrajectories t = ComputeForwardKinematics(s, m);
    auto planted_speed = [&](const std::vector<std::vector<Vector3d>>& positions) {
      t.positions = positions;
      std::vector<double> v;
      for (std::size_t f = 1; f < positions.size(); ++f) {
        v.push_back(std::min(HorizontalSpeed(t, static_cast<int>(f), t.Index("lfoot")),
                             HorizontalSpeed(t, static_cast<int>(f), t.Index("rfoot"))));
      }
      return Median(v);
    };
    const double acclaim = planted_speed(ComputeForwardKinematics(s, m).positions);
    const double reversed = planted_speed(ReferenceFk(s, m, true));
    EXPECT_LT(acclaim, 0.2) << trial;
    EXPECT_GT(reversed, 2.0 * acclaim) << trial;
  }
}

TEST(ForwardKinematics, CrlfAndLfGiveIdenticalTrajectories) {
  const Skeleton& s = Subject08();
  const std::string crlf = ReadOrFail(CmuDir("08") + "/08_01.amc");
  const JointTrajectories a = ComputeForwardKinematics(s, ParseAmcString(crlf, "08_01.amc", s));
  const JointTrajectories b = ComputeForwardKinematics(s, ParseAmcString(ToLf(crlf), "08_01.amc", s));
  const Skeleton s_lf = ParseAsfString(ToLf(ReadOrFail(CmuDir("08") + "/08.asf")), "08.asf");
  const JointTrajectories c = ComputeForwardKinematics(s_lf, ParseAmcString(ToLf(crlf), "08_01.amc", s_lf));
  EXPECT_EQ(MaxDeviation(a.positions, b.positions), 0.0);
  EXPECT_EQ(MaxDeviation(a.positions, c.positions), 0.0);
}

TEST(ForwardKinematics, LoadTrialNamesJointsAndSource) {
  const std::string amc = CmuDir("08") + "/08_01.amc";
  const JointTrajectories t = LoadTrial(CmuDir("08") + "/08.asf", amc);
  EXPECT_EQ(t.source, amc);
  EXPECT_EQ(t.frame_rate_hz, 120.0);
  ASSERT_EQ(t.names.size(), 31u);
  EXPECT_EQ(t.names[0], "root");
  EXPECT_EQ(t.names[1], "lhipjoint");
  EXPECT_EQ(t.Index("ltoes"), 5);
  EXPECT_EQ(t.Index("rtoes"), 10);
  EXPECT_EQ(t.Index("nose"), -1);
  ASSERT_EQ(t.positions.size(), 277u);
  for (const auto& frame : t.positions) ASSERT_EQ(frame.size(), 31u);
  const Motion m = ParseAmc(amc, Subject08());
  EXPECT_EQ(MaxDeviation(t.positions, ComputeForwardKinematics(Subject08(), m).positions), 0.0);
  // the root is where the AMC puts it: "root 7.1998 15.3951 -37.2754" (y up, 1/0.45 inch)
  EXPECT_LT((t.positions[0][0] - ZUp(Vector3d(7.1998, 15.3951, -37.2754) * (0.0254 / 0.45))).norm(), 1e-15);
}

TEST(ForwardKinematics, RejectsBadOptionsAndMismatchedMotion) {
  ForwardKinematicsOptions bad;
  bad.frame_rate_hz = -1.0;
  ExpectError([&] { bad.Validate(); }, "ForwardKinematicsOptions.frame_rate_hz = -1", "violates > 0");
  bad.frame_rate_hz = NAN;
  ExpectError([&] { ForwardKinematicsModel model(Subject08(), bad); }, "ForwardKinematicsOptions.frame_rate_hz", "violates");
  const Skeleton tiny = ParseAsfString(kTinyAsf, "tiny.asf");
  const Motion m = ParseAmcString(kTinyAmc, "tiny.amc", tiny);
  ExpectError([&] { ComputeForwardKinematics(Subject08(), m); }, "tiny.amc: motion layout (4 joints, 10 values per frame)",
              "does not match skeleton");
}

TEST(ForwardKinematics, ComputeFrameDoesNotAllocate) {
  const Skeleton& s = Subject08();
  const Motion m = ParseAmc(CmuDir("08") + "/08_01.amc", s);
  const ForwardKinematicsModel model(s);
  std::vector<Vector3d> positions(model.num_joints());
  std::vector<Matrix3d> rotations(model.num_joints());
  // counted by testing/allocation_counter.h (malloc and operator new; the sanitizer's hooks under ASan)
  const long n = gaitsynth::testing::AllocationsDuring([&] {
    for (int f = 0; f < m.num_frames; ++f) {
      model.ComputeFrame(m.FrameValues(f), m.RadiansPerUnit(), positions.data(), rotations.data());
    }
  });
  EXPECT_EQ(n, 0);
  // negative control: the whole-trial function allocates its output, and the counter sees it
  JointTrajectories t;
  const long n_all = gaitsynth::testing::AllocationsDuring([&] { t = ComputeForwardKinematics(s, m); });
  EXPECT_GT(n_all, m.num_frames);
  EXPECT_EQ(positions, t.positions.back());
  // the rotations are proper: R^T R = I, det R = 1 (measured 1.0e-15 and 2.2e-16)
  for (const Matrix3d& r : rotations) {
    EXPECT_LT((r.transpose() * r - Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
  }
}

}  // namespace
}  // namespace gaitsynth::train
