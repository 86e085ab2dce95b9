#include "gaitsynth/lip/lip_model.h"

#include <cmath>

namespace gaitsynth::lip {

double Omega(double g, double z_c) noexcept { return std::sqrt(g / z_c); }  // Eq. (1)

LipAxisState PropagateAxis(const LipAxisState& state, double p, double omega, double t) noexcept {
  const double ch = std::cosh(omega * t);
  const double sh = std::sinh(omega * t);
  LipAxisState out;
  out.c = (state.c - p) * ch + state.cdot / omega * sh + p;     // Eq. (3), first line
  out.cdot = (state.c - p) * omega * sh + state.cdot * ch;      // Eq. (3), second line
  return out;
}

LipAxisState PropagateAxisWithForce(const LipAxisState& state, double p, double a, double omega,
                                    double t) noexcept {
  // c'' = omega^2 (c - p_eff) with p_eff = p - a / omega^2
  return PropagateAxis(state, p - a / (omega * omega), omega, t);
}

double Dcm(const LipAxisState& state, double omega) noexcept { return state.c + state.cdot / omega; }

LipAxisState HeldForceOffset(double a, double omega, double h) noexcept {
  // the forced deviation at h, (a/omega^2 (cosh omega h - 1), a/omega sinh omega h), propagated back by -h
  const double w2 = omega * omega;
  return {a / w2 * (1.0 - std::cosh(omega * h)), a / omega * std::sinh(omega * h)};
}

LipState PropagatePiecewise(const LipState& state, const LipSegment* segments, std::size_t count,
                            double omega, double mass) noexcept {
  LipState s = state;
  for (std::size_t i = 0; i < count; ++i) {
    const LipSegment& seg = segments[i];
    s.x = PropagateAxisWithForce(s.x, seg.p_x, seg.force_x / mass, omega, seg.duration);
    s.y = PropagateAxisWithForce(s.y, seg.p_y, seg.force_y / mass, omega, seg.duration);
  }
  return s;
}

}  // namespace gaitsynth::lip
