#pragma once
// Where the robot's base sits when it stands on the terrain.

#include <Eigen/Geometry>

#include "tilam/core/robot.h"
#include "tilam/drivers/sim/world.h"

namespace tilam::sim {

/// The pose T_W_B of the base standing on the terrain with its rear-axle midpoint above (x, y) and heading
/// yaw (radians, counter-clockwise from +x).
///
/// Wheel contact: the wheels stand on the soil under the grass, so the contact uses the smooth height h_s
/// only (grass does not shake the robot). The robot plane is the least-squares plane z = c0 + c1 u + c2 v
/// through h_s at a 3 x 3 grid over the footprint: u in {0, l/2, l} ahead of the rear axle along the
/// heading, v in {-w/2, 0, w/2} to the left (l, w from `geometry`). Then
///   * z_B is the plane's upward unit normal,
///   * x_B is the heading direction lifted into the plane, (cos yaw, sin yaw, c1) normalised, so the yaw of
///     T_W_B is exactly `yaw_rad`; pitch = -atan(c1) (climbing: negative), roll = atan(c2 cos(pitch)),
///   * the origin is the plane's point above (x, y): (x, y, c0).
/// On a planar terrain this is exact. Thread-safe.
Eigen::Isometry3d poseOnTerrain(const World& world, const RobotGeometry& geometry, double x_m, double y_m,
                                double yaw_rad);

}  // namespace tilam::sim
