#pragma once

#include <cstddef>

namespace gaitsynth::lip {

// Physical parameters of the linear inverted pendulum (Sec. III.A, Sec. V).
struct LipParameters {
  double g = 9.81;     // m/s^2
  double z_c = 0.89;   // Sec. V: constant LIP height Z_c = 0.89 m (COMAN+)
  double mass = 69.0;  // Sec. V: 69 kg; only used to turn a force into an acceleration
};

// Eq. (1): omega = sqrt(g / Z_c).
double Omega(double g, double z_c) noexcept;

// One horizontal axis of the CoM state, in the support frame.
struct LipAxisState {
  double c = 0.0;     // CoM position (m)
  double cdot = 0.0;  // CoM velocity (m/s)
};

// Both horizontal axes.
struct LipState {
  LipAxisState x;
  LipAxisState y;
};

// Eq. (2)/(3): closed-form state after time t with a constant CoP p on this axis.
LipAxisState PropagateAxis(const LipAxisState& state, double p, double omega, double t) noexcept;

// Closed form of c'' = omega^2 (c - p) + a with constant CoP p and constant external acceleration
// a = F / m: the force is equivalent to the CoP shifted by -a / omega^2.
LipAxisState PropagateAxisWithForce(const LipAxisState& state, double p, double a, double omega,
                                    double t) noexcept;

// The state offset that a constant external acceleration a held for h is equivalent to (issue 15's push
// anticipation): at any time after h the forced state equals the free state started from state + offset, both
// with the same CoP, since the LIP is linear; eq. (3) run back from h: (a/omega^2 (1 - cosh omega h),
// a/omega sinh omega h), a DCM offset of a/omega^2 (1 - e^{-omega h}).
LipAxisState HeldForceOffset(double a, double omega, double h) noexcept;

// Divergent component of motion (capture point) xi = c + cdot / omega.
double Dcm(const LipAxisState& state, double omega) noexcept;

// A segment of constant CoP and constant external force, both axes.
struct LipSegment {
  double duration = 0.0;  // s, >= 0
  double p_x = 0.0;       // CoP in the support frame (m)
  double p_y = 0.0;
  double force_x = 0.0;   // external horizontal force on the CoM (N)
  double force_y = 0.0;
};

// Exact propagation through piecewise-constant CoP and force: c'' = omega^2 (c - p) + F / m.
// For the simulator; allocation-free, noexcept.
LipState PropagatePiecewise(const LipState& state, const LipSegment* segments, std::size_t count,
                            double omega, double mass) noexcept;

}  // namespace gaitsynth::lip
