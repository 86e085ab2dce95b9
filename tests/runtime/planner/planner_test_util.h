#pragma once

// Closed-loop LIP simulation around the planner for the tests: the LIP is integrated exactly
// (lip/lip_model.h, eq. 3) with the planner's CoP held constant between 500 Hz ticks.
#include <functional>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gaitsynth/kmp/kmp.h"
#include "gaitsynth/kmp/retargeting_covariance.h"
#include "gaitsynth/lip/lip_model.h"
#include "gaitsynth/planner/planner.h"
#include "runtime/kmp/kmp_test_models.h"

namespace gaitsynth::testing {

inline constexpr double kTickPeriod = 0.002;  // 500 Hz

// The kmp tests' synthetic swing (x -0.1 -> 0.1 m, z bell of 0.07 m) moved onto the left foot's line,
// y = 0.206 m in the support-foot frame (conventions "left foot swings"), like a trained model: with the
// re-targeting covariance and the kernel of the shipped model of issue 12 (precision 2.68, lambda 300; until
// issue 12 100 and 1, with the planner's pre-scaling of the swing doing the re-targeting).
inline void LikeATrainedModel(KmpModel* m) {
  AddRetargetingCovariance(RetargetingOptions(), 0.1, 0.206, &m->reference);
  m->provenance.retargeting = RetargetingOptions().Record(0.1, 0.206);
  m->kmp.precision = 2.67577;
  m->kmp.lambda_mean = 300.0;
}

inline KmpModel PlannerTestModel() {
  KmpModel m = MakeSyntheticModel(SyntheticOptions());
  for (Eigen::VectorXd& mean : m.reference.mean) mean(1) += 0.206;
  LikeATrainedModel(&m);
  return m;
}

// A model with the shape of the trained artifacts/swing_kmp.pb before issue 12 (CMU subject 08, the human sole's
// clearance): x -0.1 -> 0.1 m, y ~0.21 m with a 2 cm lateral bulge, and a height that starts at 0.024 m, peaks
// early (0.064 m at phase 0.25), dips to ~0.01 m at phase 0.8 and ends at 0.014 m: the late dip is what an
// adaptation pushed under the floor, a hard case for the swing's safeguards. Covariances and kernel as
// PlannerTestModel.
struct TrainedShapeSwing {
  static Eigen::Vector3d Position(double s) {
    const double pi = 3.14159265358979323846, q = std::sin(pi * s) * std::sin(pi * s);
    return {-0.1 + 0.2 * (3 * s * s - 2 * s * s * s), 0.21 - 0.006 * s + 0.02 * std::sin(pi * s),
            0.024 * (1 - s) + 0.014 * s + 0.133 * q * (1 - 1.44 * s)};
  }
  static Eigen::Vector3d Velocity(double s) {
    const double pi = 3.14159265358979323846, q = std::sin(pi * s) * std::sin(pi * s);
    const double dq = pi * std::sin(2 * pi * s);
    return {0.2 * (6 * s - 6 * s * s), -0.006 + 0.02 * pi * std::cos(pi * s),
            -0.01 + 0.133 * (dq * (1 - 1.44 * s) - 1.44 * q)};
  }
};

inline KmpModel TrainedShapeTestModel() {
  KmpModel m = MakeSyntheticModel(SyntheticOptions());
  for (std::size_t i = 0; i < m.reference.phase.size(); ++i) {
    const double s = m.reference.phase[i];
    m.reference.mean[i].head(3) = TrainedShapeSwing::Position(s);
    m.reference.mean[i].tail(3) = TrainedShapeSwing::Velocity(s);
  }
  LikeATrainedModel(&m);
  m.conventions.swing_convention = "left_foot_swings";
  return m;
}

inline const Kmp& TrainedShapeKmp() {
  static const Kmp kmp(TrainedShapeTestModel());
  return kmp;
}

// One synthetic KMP model shared by the tests of a binary.
inline const Kmp& SyntheticKmp() {
  static const Kmp kmp(PlannerTestModel());
  return kmp;
}

struct LoopRecord {
  planner::PlannerInput input;
  planner::PlannerOutput output;
};

// Runs the planner in closed loop from its reference state at t = 0 for `ticks` ticks.
// `kick(t, &velocity)` may change the CoM velocity before the tick at time t (an impulsive push).
class ClosedLoop {
 public:
  explicit ClosedLoop(planner::Planner* planner) : planner_(planner) {
    const planner::ReferenceState ref = planner->ReferenceStateAt(0.0);
    c_ = ref.com_position;
    cdot_ = ref.com_velocity;
    cop_ = ref.cop;
  }

  void Run(int ticks, const std::function<void(double, Eigen::Vector2d*)>& kick = nullptr,
           std::vector<LoopRecord>* records = nullptr) {
    const double omega = planner_->omega();
    for (int k = 0; k < ticks; ++k) {
      const double t = k_ * kTickPeriod;
      if (kick) kick(t, &cdot_);
      planner::PlannerInput in;
      in.t = t;
      in.com_position = c_;
      in.com_velocity = cdot_;
      in.cop = cop_;
      planner::PlannerOutput out;
      planner_->Tick(in, &out);
      if (records != nullptr) records->push_back({in, out});
      // the CoP follows its reference exactly; exact LIP over one tick (eq. 3)
      cop_ = out.cop_reference;
      for (int a = 0; a < 2; ++a) {
        const lip::LipAxisState s = lip::PropagateAxis({c_[a], cdot_[a]}, cop_[a], omega, kTickPeriod);
        c_[a] = s.c;
        cdot_[a] = s.cdot;
      }
      ++k_;
    }
  }

  const Eigen::Vector2d& com() const { return c_; }
  const Eigen::Vector2d& com_velocity() const { return cdot_; }

 private:
  planner::Planner* planner_;
  long k_ = 0;
  Eigen::Vector2d c_, cdot_, cop_;
};

// A push: the external acceleration a (world, m/s^2) over ticks [first, last] (the interval after each tick).
struct HeldPush {
  long first = -1, last = -1;
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
};

// The planner from its reference state at t = 0 over `ticks` ticks; the CoP follows its reference, the LIP is
// propagated exactly over each tick with the CoP and the push held. Allocation-free when out == nullptr.
inline void RunWithPush(planner::Planner* planner, long ticks, const HeldPush& push,
                        std::vector<planner::PlannerOutput>* out, double velocity_noise = 0.0) {
  const double omega = planner->omega();
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  const planner::ReferenceState ref = planner->ReferenceStateAt(0.0);
  Eigen::Vector2d c = ref.com_position, cdot = ref.com_velocity, cop = ref.cop;
  planner::PlannerOutput o;
  for (long k = 0; k < ticks; ++k) {
    planner::PlannerInput in;
    in.t = k * kTickPeriod;
    in.com_position = c;
    in.com_velocity = cdot;
    if (velocity_noise > 0.0) in.com_velocity += velocity_noise * Eigen::Vector2d(noise(rng), noise(rng));
    in.cop = cop;
    planner->Tick(in, &o);
    if (out != nullptr) out->push_back(o);
    cop = o.cop_reference;
    const Eigen::Vector2d a = k >= push.first && k <= push.last ? push.a : Eigen::Vector2d::Zero();
    for (int i = 0; i < 2; ++i) {
      const lip::LipAxisState s = lip::PropagateAxisWithForce({c[i], cdot[i]}, cop[i], a[i], omega, kTickPeriod);
      c[i] = s.c;
      cdot[i] = s.cdot;
    }
  }
}

// One tick of a FaultLoop: what the planner was given, what it returned, the true state at the tick.
struct FaultRecord {
  planner::PlannerInput input;
  planner::PlannerOutput output;
  Eigen::Vector2d c, cdot;  // true CoM at the tick
  double period = 0.0;      // true time to the next tick
};

// ClosedLoop with a period per tick (`period(k)`, default 2 ms) and a hook that corrupts what the planner is given
// (`corrupt(k, &input)`, after the true state and time are filled in). The LIP moves over the TRUE periods with the
// CoP reference of each tick held (exact, eq. 3). Allocation-free per tick when records == nullptr.
class FaultLoop {
 public:
  using Corrupt = std::function<void(long, planner::PlannerInput*)>;
  using Period = std::function<double(long)>;
  explicit FaultLoop(planner::Planner* planner) : planner_(planner) {
    const planner::ReferenceState ref = planner->ReferenceStateAt(0.0);
    c_ = ref.com_position;
    cdot_ = ref.com_velocity;
    cop_ = ref.cop;
  }

  void Run(int ticks, const Corrupt& corrupt = nullptr, std::vector<FaultRecord>* records = nullptr,
           const Period& period = nullptr, const std::function<void(double, Eigen::Vector2d*)>& kick = nullptr) {
    const double omega = planner_->omega();
    for (int i = 0; i < ticks; ++i) {
      const double h = period ? period(k_) : kTickPeriod;
      if (kick) kick(t_, &cdot_);
      planner::PlannerInput in;
      in.t = t_;
      in.com_position = c_;
      in.com_velocity = cdot_;
      in.cop = cop_;
      if (corrupt) corrupt(k_, &in);
      planner::PlannerOutput out;
      planner_->Tick(in, &out);
      if (records != nullptr) records->push_back({in, out, c_, cdot_, h});
      cop_ = out.cop_reference;
      for (int a = 0; a < 2; ++a) {
        const lip::LipAxisState s = lip::PropagateAxis({c_[a], cdot_[a]}, cop_[a], omega, h);
        c_[a] = s.c;
        cdot_[a] = s.cdot;
      }
      t_ += h;
      ++k_;
    }
  }

  const Eigen::Vector2d& com() const { return c_; }
  const Eigen::Vector2d& com_velocity() const { return cdot_; }
  double t() const { return t_; }

 private:
  planner::Planner* planner_;
  long k_ = 0;
  double t_ = 0.0;
  Eigen::Vector2d c_, cdot_, cop_;
};

// Every number of a planner output is finite.
inline bool OutputFinite(const planner::PlannerOutput& o) {
  const double scalars[] = {o.t, o.t_e, o.step_start_time, o.step.s_x, o.step.s_y, o.step.T, o.step.p_x,
                            o.step.p_y, o.step.t_ch, o.step.t_sh, o.swing_phase, o.prediction_age_s};
  for (double v : scalars) {
    if (!std::isfinite(v)) return false;
  }
  return o.cop_reference.allFinite() && o.com_position_reference.allFinite() && o.com_velocity_reference.allFinite() &&
         o.previous_footstep.allFinite() && o.support_foot.allFinite() && o.next_footstep.allFinite() &&
         o.next_footstep_reference.allFinite() && o.swing_foot_position.allFinite() &&
         o.swing_foot_velocity.allFinite() && o.com_position_used.allFinite() && o.com_velocity_used.allFinite() &&
         o.cop_used.allFinite();
}

// The references are inside the Table V bounds of `q`: step length and width, duration, the CoP in the support
// foot's box (mirrored for the right foot, also as cop_reference - support_foot), the swing foot not under the
// floor. Empty string if so, else what is violated.
inline std::string OutsideBounds(const planner::PlannerOutput& o, const qcqp::QcqpOptions& q) {
  constexpr double kTol = 1e-9;
  const bool mirror = o.support_leg == qcqp::SupportLeg::kRight && q.mirror_p_y_for_right_support;
  const double py_lo = mirror ? -q.p_y_max : q.p_y_min, py_hi = mirror ? -q.p_y_min : q.p_y_max;
  const Eigen::Vector2d p = o.cop_reference - o.support_foot;
  if (o.step.s_x < q.s_x_min - kTol || o.step.s_x > q.s_x_max + kTol) return "s_x";
  if (std::abs(o.step.s_y) < q.s_y_abs_min - kTol || std::abs(o.step.s_y) > q.s_y_abs_max + kTol) return "s_y";
  if (o.step.T < q.T_min - kTol || o.step.T > q.T_max + kTol) return "T";
  if (o.step.p_x < q.p_x_min - kTol || o.step.p_x > q.p_x_max + kTol || p.x() < q.p_x_min - kTol ||
      p.x() > q.p_x_max + kTol) {
    return "p_x";
  }
  if (o.step.p_y < py_lo - kTol || o.step.p_y > py_hi + kTol || p.y() < py_lo - kTol || p.y() > py_hi + kTol) {
    return "p_y";
  }
  if (o.swing_foot_position.z() < -kTol) return "swing z";
  return "";
}

}  // namespace gaitsynth::testing
