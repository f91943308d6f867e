#pragma once
// Voxel-grid point reduction.

#include <cstdint>
#include <memory>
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

/// voxelDownsample kept up to date as clouds arrive: after add(c1), ..., add(cn), cloud() is
/// voxelDownsample(c1 + ... + cn) bit for bit (same centroids, order and attributes), at O(|ci|) per add. A
/// horizontal index of cells lets cloudNear() return the voxels near a position in time proportional to their
/// number, whatever the size of the map. Intensity is kept while every added cloud has it; line and label are
/// kept when the first cloud has them, and every later cloud must then have them too.
class VoxelMap {
 public:
  /// voxel_size_m > 0 and finite; cell_size_m (the horizontal index) > voxel_size_m. std::invalid_argument
  /// otherwise.
  explicit VoxelMap(double voxel_size_m, double cell_size_m = 8.0);
  VoxelMap(const VoxelMap&);
  VoxelMap& operator=(const VoxelMap&);
  VoxelMap(VoxelMap&&) noexcept;
  VoxelMap& operator=(VoxelMap&&) noexcept;
  ~VoxelMap();

  /// Preconditions as voxelDownsample's (std::invalid_argument), and line/label present as described above.
  void add(const PointCloud& cloud);
  std::size_t size() const;  ///< voxels
  bool empty() const { return size() == 0; }
  double voxelSize() const;
  /// Every voxel's centroid and attributes, in order of first insertion.
  PointCloud cloud() const;
  /// The voxels whose centroid lies within radius_m of centre_xy in x-y, in order of first insertion.
  PointCloud cloudNear(const Eigen::Vector2d& centre_xy, double radius_m) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tilam
