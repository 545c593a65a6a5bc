// trajcast runtime: constant-velocity extrapolation, the one definition of it in the project.
// The ECU's fallback when a network forecast does not fit the frame (firmware_sim's degraded
// mode), the toolchain's constant-velocity baseline, and the base a residual model adds to.
//
// With v = (last - prev) / span per axis: out[k] = last + (k + 1) * v for k = 0 .. horizon - 1.
// out: [horizon][2] = (x, y). Header-only, no heap, no exceptions; Real is float or double.
#ifndef TRAJCAST_EXTRAPOLATE_H_
#define TRAJCAST_EXTRAPOLATE_H_

#include <cstdint>

namespace trajcast {

template <typename Real>
inline void ExtrapolateConstantVelocity(Real last_x, Real last_y, Real prev_x, Real prev_y, uint32_t span,
                                        uint32_t horizon, Real* out) {
  const Real inv = span > 1 ? Real(1) / static_cast<Real>(span) : Real(1);
  const Real vx = (last_x - prev_x) * inv, vy = (last_y - prev_y) * inv;
  for (uint32_t k = 0; k < horizon; ++k) {
    const Real steps = static_cast<Real>(k + 1);
    out[2 * k] = last_x + steps * vx;
    out[2 * k + 1] = last_y + steps * vy;
  }
}

}  // namespace trajcast

#endif  // TRAJCAST_EXTRAPOLATE_H_
