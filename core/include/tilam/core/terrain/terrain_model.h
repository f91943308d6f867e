#pragma once
// The robot-terrain inclination model (docs/method.md §Terrain models): what the terrain says about the attitude (and
// height) of the robot standing at a place. Two implementations: SurfaceTerrainModel (surface_terrain_model.h, the
// default: a fitted height surface and a rigid footprint on it) and PaperTerrainModel (paper_terrain_model.h:
// the paper's triangles along the planned path and linear fits, eq. 6-9).
//
// Angles follow rotation.h: ZYX yaw, pitch, roll, positive pitch = nose down (the paper's alpha = -pitch).

#include <optional>
#include <string_view>

#include <Eigen/Core>

#include "tilam/core/rotation.h"

namespace tilam {

/// What a terrain model predicts for the base standing at (x, y) with heading yaw.
struct TerrainPrediction {
  bool has_yaw = false;     ///< the model predicts yaw (paper mode: h1); the surface model does not
  bool has_height = false;  ///< the model predicts the base origin height z (surface mode)
  /// Predicted yaw (only if has_yaw; otherwise the queried heading), pitch, roll (our convention).
  EulerZYX attitude;
  double z_m = 0.0;  ///< predicted base-origin height (only if has_height)
  /// d(yaw, pitch, roll, z) / d(x, y, z, yaw): rows in that order, columns in that order. Rows of
  /// quantities not predicted are zero.
  Eigen::Matrix4d jacobian = Eigen::Matrix4d::Zero();
  /// 1-sigma uncertainty of the model's yaw, pitch, roll (rad) and z (m) here (fit residuals, filled holes).
  Eigen::Vector4d sigma = Eigen::Vector4d::Zero();
};

/// A robot-terrain inclination model (docs/method.md §Terrain models), immutable, thread-safe.
class TerrainModel {
 public:
  virtual ~TerrainModel() = default;
  /// The prediction for the base at position_W (x, y used; z only by the paper's h3) with heading yaw_rad;
  /// empty outside the area the model covers.
  virtual std::optional<TerrainPrediction> predict(const Eigen::Vector3d& position_W, double yaw_rad) const = 0;
  virtual std::string_view kind() const = 0;  ///< "surface" or "paper"

 protected:
  // Implementations are values (returned in Result<>, moved into shared_ptr); no slicing through the base.
  TerrainModel() = default;
  TerrainModel(const TerrainModel&) = default;
  TerrainModel(TerrainModel&&) = default;
  TerrainModel& operator=(const TerrainModel&) = default;
  TerrainModel& operator=(TerrainModel&&) = default;
};

}  // namespace tilam
