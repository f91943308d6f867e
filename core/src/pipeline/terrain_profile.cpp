#include "tilam/core/pipeline/terrain_profile.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "tilam/core/rotation.h"
#include "tilam/core/terrain/terrain_model.h"

namespace tilam {
namespace {

// The pose at distance d (0 <= d <= the path length) along the path, cumulative[i] being the distance of pose i
// (non-decreasing, cumulative[0] = 0).
Eigen::Isometry3d poseAtDistance(const Trajectory& trajectory, const std::vector<double>& cumulative, double d) {
  // The first pose beyond d; the segment before it contains d. Of poses at one position (the same distance) the
  // segment starts at the last one, so the pose the robot moves on with counts.
  const auto after = std::upper_bound(cumulative.begin(), cumulative.end(), d);
  if (after == cumulative.end()) return trajectory.back().T_W_B;        // d is the path length
  const auto b = static_cast<std::size_t>(after - cumulative.begin());  // >= 1: cumulative[0] = 0 <= d
  const std::size_t a = b - 1;
  const double s = (d - cumulative[a]) / (cumulative[b] - cumulative[a]);  // cumulative[b] > d >= cumulative[a]
  const Eigen::Isometry3d& Ta = trajectory[a].T_W_B;
  const Eigen::Isometry3d& Tb = trajectory[b].T_W_B;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(Ta.linear()).slerp(s, Eigen::Quaterniond(Tb.linear())).toRotationMatrix();
  T.translation() = (1.0 - s) * Ta.translation() + s * Tb.translation();
  return T;
}

}  // namespace

std::vector<TerrainProfileSample> terrainProfile(const Trajectory& trajectory, const TerrainModel* model,
                                                 double step_m) {
  if (!std::isfinite(step_m) || step_m <= 0.0)
    throw std::invalid_argument("terrainProfile: step_m must be finite and > 0, got " + std::to_string(step_m));
  if (trajectory.empty()) return {};

  // Summed in pathLength's order, so that the last distance equals pathLength(trajectory) exactly.
  std::vector<double> cumulative(trajectory.size(), 0.0);
  for (std::size_t i = 1; i < trajectory.size(); ++i)
    cumulative[i] =
        cumulative[i - 1] + (trajectory[i].T_W_B.translation() - trajectory[i - 1].T_W_B.translation()).norm();
  const double length_m = cumulative.back();
  if (!std::isfinite(length_m)) throw std::invalid_argument("terrainProfile: the trajectory has non-finite positions");

  // k * step_m rather than a running sum (no drift); a last sample closer than rounding to a multiple of the
  // step replaces it rather than following it at a distance of 1e-15 m.
  std::vector<double> distances;
  const auto steps = static_cast<std::size_t>(std::floor(length_m / step_m));
  for (std::size_t k = 0; k <= steps; ++k) distances.push_back(std::min(static_cast<double>(k) * step_m, length_m));
  const double tolerance_m = 1e-9 * std::max(1.0, length_m);
  if (length_m - distances.back() > tolerance_m)
    distances.push_back(length_m);
  else
    distances.back() = length_m;

  std::vector<TerrainProfileSample> profile;
  profile.reserve(distances.size());
  for (const double d : distances) {
    const Eigen::Isometry3d T_W_B = poseAtDistance(trajectory, cumulative, d);
    const EulerZYX euler = eulerFromRotation(T_W_B.linear());
    TerrainProfileSample sample;
    sample.distance_m = d;
    sample.pitch_deg = euler.pitch_rad * kRadToDeg;
    sample.roll_deg = euler.roll_rad * kRadToDeg;
    if (model) {
      if (const auto prediction = model->predict(T_W_B.translation(), euler.yaw_rad)) {
        sample.model_pitch_deg = prediction->attitude.pitch_rad * kRadToDeg;
        sample.model_roll_deg = prediction->attitude.roll_rad * kRadToDeg;
      }
    }
    profile.push_back(sample);
  }
  return profile;
}

}  // namespace tilam
