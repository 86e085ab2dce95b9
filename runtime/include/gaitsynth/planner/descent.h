#pragma once

#include <Eigen/Core>

namespace gaitsynth::planner {

// The swing foot's emergency descent (beyond the paper; SwingSafetyOptions::retime_on_capture_loss): a quintic per
// axis from the foot's commanded state (p0, v0, a0) now to the landing (p1, 0, 0) at rest after `duration`
// (the minimum-jerk boundary conditions of Sec. V's end-point: zero velocity at touchdown, and zero acceleration
// so the foot does not hit the ground accelerating). Coefficients of p(t) = sum c_k t^k, t in [0, duration].
struct QuinticDescent {
  Eigen::Vector3d c[6];
  double duration = 0.0;

  // duration > 0 (else a segment that holds p1)
  static QuinticDescent Make(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                             const Eigen::Vector3d& p1, double duration) noexcept;
  // position, velocity, acceleration at t (clamped to [0, duration])
  void Evaluate(double t, Eigen::Vector3d* p, Eigen::Vector3d* v, Eigen::Vector3d* a) const noexcept;

  // Per axis the lowest and highest velocity and the largest |acceleration| over the segment, and the lowest z, at
  // the ends and the local extrema: the sign changes of each derivative, isolated exactly (those of its own
  // derivative split the segment into monotone pieces, recursively) and found by bisection to 1e-14 s.
  struct Extremes {
    Eigen::Vector3d min_velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d max_velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d max_abs_acceleration = Eigen::Vector3d::Zero();
    double min_z = 0.0;
  };
  Extremes ComputeExtremes() const noexcept;
};

// The landings (x, y) a descent of `duration` from (p0, v0, a0) reaches with its velocity within [v_lo, v_hi] and
// |acceleration| <= a_max per axis: an interval per axis, because the quintic is affine in its end point (p(t) =
// p_fixed(t) + (p1 - p0) m(t), m the minimum-jerk profile), checked at 65 instants and shrunk by 1 % of its width
// on each side for what lies between them (ComputeExtremes is exact). False if it is empty on either axis.
bool ReachableLandings(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                       double duration, const Eigen::Vector2d& v_lo, const Eigen::Vector2d& v_hi, double a_max,
                       Eigen::Vector2d* lo, Eigen::Vector2d* hi) noexcept;

// The earliest touchdown of a vertical descent from height z0 >= 0 with vertical velocity vz0 and acceleration az0
// to z = 0 at rest: the smallest duration in [tau_lo, tau_hi) whose quintic keeps z >= 0 and |z''| <= a_max (each
// candidate checked exactly by the extremes of ComputeExtremes), searched on a 4 ms grid from tau_lo and refined to
// the first feasible 1 ms point within the 4 ms before it (feasibility is a threshold in the duration for a descent
// from near rest; a window shorter than 4 ms would be missed). tau_hi if none is (the kept touchdown then holds).
// Bounded: at most (tau_hi - tau_lo) / 4 ms + 3 candidates.
double EarliestDescent(double z0, double vz0, double az0, double a_max, double tau_lo, double tau_hi) noexcept;

}  // namespace gaitsynth::planner
