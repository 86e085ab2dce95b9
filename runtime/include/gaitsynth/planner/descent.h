#pragma once

#include <Eigen/Core>

namespace gaitsynth::planner {

// The swing foot's descent when the planner re-times a swing (beyond the paper; LoopOptions::retime_on_capture_loss):
// per axis a polynomial of degree 7 from the foot's state (p0, v0, a0) now to the landing (p1, 0, 0) at rest after
// `duration` (Sec. V's end-point: zero velocity at touchdown, and zero acceleration so the foot does not hit the
// ground accelerating),
//   p(t) = q0(t) + (p1 - p0) m(t / duration),
// q0 the quintic from (p0, v0, a0) to (p0, 0, 0) (the foot's own motion brought to rest) and m a rest-to-rest unit
// profile (m(0) = 0, m(1) = 1, m' = m'' = 0 at both ends):
//   m(r) = 10 r^3 - 15 r^4 + 6 r^5 + 20 f r^3 (1 - r)^3 (1 - 2 r),
// f = `flatten` of the axis in [0, 1]. f = 0 is the minimum-jerk quintic (peak speed 1.875 x the mean, peak
// acceleration 5.77 D / T^2, peak jerk 60 D / T^3); f = 1 the flattest of the family (20 r^3 (1 - r)^3 (1 - 2 r)
// moves speed from the middle to the shoulders: peak speed 1.378 x the mean, the least over the coefficient, still
// monotone; acceleration 7.52 D / T^2, jerk 180 D / T^3), i.e. 36 % farther within the same peak speed.
struct SwingDescent {
  Eigen::Vector3d c[8];  // p(t) = sum c_k t^k, t in [0, duration]
  double duration = 0.0;

  // duration > 0 (else a segment that holds p1); flatten per axis (x, y, z) in [0, 1]
  static SwingDescent Make(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                           const Eigen::Vector3d& p1, double duration,
                           const Eigen::Vector3d& flatten = Eigen::Vector3d::Zero()) noexcept;
  // position, velocity, acceleration at t (clamped to [0, duration])
  void Evaluate(double t, Eigen::Vector3d* p, Eigen::Vector3d* v, Eigen::Vector3d* a) const noexcept;

  // Per axis the lowest and highest velocity and the largest |acceleration| over the segment, and the lowest z, at
  // the ends and the local extrema: the sign changes of each derivative, isolated exactly (those of its own
  // derivative split the segment into monotone pieces, recursively) and found by safeguarded Newton to 1e-14 s.
  struct Extremes {
    Eigen::Vector3d min_velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d max_velocity = Eigen::Vector3d::Zero();
    Eigen::Vector3d max_abs_acceleration = Eigen::Vector3d::Zero();
    double min_z = 0.0;
  };
  Extremes ComputeExtremes() const noexcept;
};

// The landings (x, y) a descent of `duration` from (p0, v0, a0) with `flatten` (x, y) reaches with its velocity
// within [v_lo, v_hi] and |acceleration| <= a_max per axis: an interval per axis, because the descent is affine in
// its end point (p(t) = q0(t) + (p1 - p0) m(t / duration)), checked at 65 instants and shrunk by 1 % of its width on
// each side for what lies between them (ComputeExtremes is exact). False if it is empty on either axis.
bool ReachableLandings(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0, const Eigen::Vector3d& a0,
                       double duration, const Eigen::Vector2d& flatten, const Eigen::Vector2d& v_lo,
                       const Eigen::Vector2d& v_hi, double a_max, Eigen::Vector2d* lo, Eigen::Vector2d* hi) noexcept;

// The earliest touchdown of a vertical descent from height z0 >= 0 with vertical velocity vz0 and acceleration az0
// to z = 0 at rest: the smallest duration in [tau_lo, tau_hi) whose quintic (flatten 0) keeps z >= 0 and |z''| <= a_max (each
// candidate checked exactly by the extremes of ComputeExtremes), searched on a 4 ms grid from tau_lo and refined to
// the first feasible 1 ms point within the 4 ms before it (feasibility is a threshold in the duration for a descent
// from near rest; a window shorter than 4 ms would be missed). tau_hi if none is (the kept touchdown then holds).
// Bounded: at most (tau_hi - tau_lo) / 4 ms + 3 candidates.
double EarliestDescent(double z0, double vz0, double az0, double a_max, double tau_lo, double tau_hi) noexcept;

}  // namespace gaitsynth::planner
