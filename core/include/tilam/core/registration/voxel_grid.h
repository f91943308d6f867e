#pragma once
// Voxel-grid point reduction.

#include <vector>

#include <Eigen/Core>

#include "tilam/core/point_cloud.h"

namespace tilam {

/// Replaces the points of each cubic voxel of edge voxel_size_m (voxels aligned to the frame origin: voxel
/// (i, j, k) covers [i s, (i + 1) s) x ...) by their centroid. O(n) expected time (one hash pass), memory
/// proportional to the number of voxels.
///
/// Output order is deterministic: voxels appear in the order of their first point in the input. Attributes:
/// `intensity` is the mean over the voxel, `line` the line of the voxel's first point, `label` the label shared
/// by all its points (PointLabel::Unknown when they disagree); absent attributes stay absent.
///
/// Preconditions (std::invalid_argument otherwise): voxel_size_m > 0 and finite, every point finite, and
/// |coordinate| / voxel_size_m < 2^62. Attribute vectors must be empty or as long as `points`.
PointCloud voxelDownsample(const PointCloud& cloud, double voxel_size_m);

/// The same for bare points: the centroids only, in the same order as voxelDownsample's points.
std::vector<Eigen::Vector3d> voxelCentroids(const std::vector<Eigen::Vector3d>& points, double voxel_size_m);

}  // namespace tilam
