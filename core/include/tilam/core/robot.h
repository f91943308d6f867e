#pragma once
// Robot geometry (docs/method.md §Conventions: frames W, B, L).

#include <Eigen/Geometry>

#include "tilam/core/result.h"

namespace tilam {

/// The robot as the method needs it. The base frame B has its origin at the midpoint of the rear axle, on
/// the robot plane (the plane through the wheel contacts), x forward, z normal to the robot plane.
struct RobotGeometry {
  /// Footprint length l: from the rear axle to the front contact line along x_B (paper: l = 15 cm).
  double footprint_length_m = 0.15;
  /// Footprint width w: distance between the left and right contact lines (Pioneer 3-DX: 0.38 m).
  double footprint_width_m = 0.38;
  /// Fixed mount of the laser frame L (mirror centre) in the base frame.
  Eigen::Isometry3d T_B_L = Eigen::Isometry3d::Identity();

  [[nodiscard]] Status validate() const;
};

}  // namespace tilam
