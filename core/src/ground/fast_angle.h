#pragma once
// Internal: the fast atan2 of the ground code. Not public API.

#include <algorithm>
#include <cmath>

namespace tilam::core_detail {

/// atan2(y, x) + pi in [0, 2 pi], to 2e-4 rad (0.01 deg; a polynomial for atan on [0, 1]): the azimuth bins
/// only need a monotonic, accurate-enough angle, and libm's atan2 took a sixth of the filter's time. Finite
/// arguments only (a non-finite one gives NaN).
inline double azimuthRad(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double hi = std::max(ax, ay);
  if (hi == 0.0) return M_PI;
  const double a = std::min(ax, ay) / hi, s = a * a;
  double r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) r = M_PI_2 - r;
  if (x < 0.0) r = M_PI - r;
  if (y < 0.0) r = -r;
  return r + M_PI;
}

}  // namespace tilam::core_detail
