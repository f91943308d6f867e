#pragma once
// Point clouds with optional per-point attributes.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/result.h"

namespace tilam {

/// Per-point class labels. Values are stable: they are written to files.
enum class PointLabel : std::int8_t {
  Unknown = -1,
  NonGround = 0,
  Ground = 1,
};

/// A point cloud in one frame (the frame is the owner's business: name the variable `cloud_L`, `map_W`).
/// Attribute vectors are either empty (attribute absent) or exactly as long as `points`.
struct PointCloud {
  std::vector<Eigen::Vector3d> points;  ///< metres
  std::vector<float> intensity;         ///< sensor units (LMS200: reflectivity 0..255)
  std::vector<std::int32_t> line;       ///< scan line index (turntable step), -1 for none
  std::vector<PointLabel> label;        ///< class of each point

  std::size_t size() const noexcept { return points.size(); }
  bool empty() const noexcept { return points.empty(); }
  bool hasIntensity() const noexcept { return !intensity.empty(); }
  bool hasLine() const noexcept { return !line.empty(); }
  bool hasLabel() const noexcept { return !label.empty(); }

  /// Reserves room for n points in `points` and in every present attribute.
  void reserve(std::size_t n);

  /// Checks that attribute sizes match and that every coordinate is finite; the error names the first
  /// offending point index.
  [[nodiscard]] Status validate() const;
};

/// Applies T (4x4 rigid, as an Isometry3d's matrix) to every point: the attributes are kept.
template <class Transform>
PointCloud transformed(const PointCloud& cloud, const Transform& T) {
  PointCloud out = cloud;
  for (auto& p : out.points) p = T * p;
  return out;
}

}  // namespace tilam
