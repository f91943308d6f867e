#pragma once
// The terrain profile of a run: the base's pitch and roll against the distance travelled, next to what a
// terrain model predicts there (the report's pitch/roll plot; the models: docs/method.md §Terrain models; the
// angles: rotation.h, ZYX yaw, pitch, roll, positive pitch = nose down, so a climb has negative pitch).

#include <optional>
#include <vector>

#include "tilam/core/trajectory.h"

namespace tilam {

class TerrainModel;

/// One point of a terrain profile.
struct TerrainProfileSample {
  double distance_m = 0.0;  ///< along the trajectory's path from its first pose
  double pitch_deg = 0.0;   ///< of the trajectory's attitude here
  double roll_deg = 0.0;
  /// The model's prediction for the base here (with the trajectory's heading); empty where it does not cover.
  std::optional<double> model_pitch_deg, model_roll_deg;
};

/// Pitch and roll of `trajectory` against distance along its path, every `step_m` (linear interpolation along
/// the path), with the terrain model's prediction (TerrainModel::predict(position_W, yaw)) where it covers the
/// position.
///
/// Samples are at distances 0, step_m, 2 step_m, ... and a last one at pathLength(trajectory) exactly (unless
/// that is a multiple of step_m already). Between two poses the position is linear and the rotation a slerp in
/// the distance (not the time); of poses at one position (the robot standing) the last counts, the one it moves
/// on with, and at the end of the path the last pose. Empty for an empty trajectory, one sample for a path of
/// length 0. `model` may be null (no model values). Throws std::invalid_argument unless step_m is finite and > 0,
/// or when a position is not finite. Thread-safe (the model is immutable).
std::vector<TerrainProfileSample> terrainProfile(const Trajectory& trajectory, const TerrainModel* model,
                                                 double step_m = 0.1);

}  // namespace tilam
