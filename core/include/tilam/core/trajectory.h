#pragma once
// Time-stamped poses and positions.

#include <optional>
#include <vector>

#include <Eigen/Geometry>

namespace tilam {

/// The pose of the base in the world at time t (seconds on the session clock).
struct StampedPose {
  double t_s = 0.0;
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
};

/// Poses sorted by time.
using Trajectory = std::vector<StampedPose>;

/// A ground-truth marker: where the base was (world frame) at time t.
struct Marker {
  double t_s = 0.0;
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
};

/// The pose at time t: linear in translation, slerp in rotation between the two samples around t.
/// Empty when t is outside [front().t_s, back().t_s] or the trajectory is empty. O(log n).
std::optional<Eigen::Isometry3d> interpolatePose(const Trajectory& trajectory, double t_s);

/// Length of the polyline through the trajectory's positions, metres.
double pathLength(const Trajectory& trajectory);

}  // namespace tilam
