#pragma once
// The planned path of the simulated robot.

#include <vector>

#include <Eigen/Core>

namespace tilam::sim {

/// A smooth planned path in the world x-y plane, parametrised by its horizontal arc length s (metres).
///
/// heading(s) = start_heading + turn * sin(2 pi s / length): the path leaves and arrives with the start
/// heading, turns left up to `turn`, then right; for the default start heading 0 it is an arch along +x that
/// bulges to +y and ends on the x axis. Positions come from integrating (cos heading, sin heading) with
/// 5-point Gauss-Legendre quadrature (exact to rounding). Immutable and thread-safe.
class PlannedPath {
 public:
  /// Throws std::invalid_argument unless length_m > 0, |turn_rad| < pi / 2 and everything is finite.
  PlannedPath(double length_m, double start_heading_rad, double turn_rad,
              const Eigen::Vector2d& start_W = Eigen::Vector2d::Zero());

  double length_m() const noexcept { return length_m_; }
  /// The point at arc length s, metres; s is clamped to [0, length].
  Eigen::Vector2d position(double s_m) const;
  /// The direction of travel at s, radians counter-clockwise from +x; s clamped to [0, length].
  double heading(double s_m) const;
  /// d heading / ds at s, 1/m (positive: turning left).
  double curvature(double s_m) const;
  /// The largest |curvature| along the path, 1/m.
  double maxCurvature() const;
  /// Points every spacing_m from s = 0, plus the end point (so both ends are included).
  /// Throws std::invalid_argument unless spacing_m > 0.
  std::vector<Eigen::Vector2d> waypoints(double spacing_m) const;

 private:
  Eigen::Vector2d integrate(double s0, double s1) const;

  double length_m_;
  double start_heading_rad_;
  double turn_rad_;
  double node_spacing_m_;
  std::vector<Eigen::Vector2d> nodes_;  // positions every node_spacing_m_
};

}  // namespace tilam::sim
