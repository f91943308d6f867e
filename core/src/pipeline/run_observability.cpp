#include "tilam/core/pipeline/run_observability.h"

#include <cmath>
#include <limits>

#include "tilam/core/terrain/observability.h"

namespace tilam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double yawOf(const StampedPose& p) { return eulerFromRotation(p.T_W_B.linear()).yaw_rad; }
Eigen::Vector2d xyOf(const StampedPose& p) { return p.T_W_B.translation().head<2>(); }

const TerrainModel* modelOfScan(const PipelineResult& result, int scan_index) {
  if (scan_index < 0) return nullptr;
  for (const TerrainSnapshot& t : result.terrain_models)
    if (t.scan_index == scan_index && (t.surface || t.paper)) return &t.model();
  return nullptr;
}

}  // namespace

double odometryDriftSigma(const Trajectory& trajectory, std::size_t first, std::size_t last,
                          const EkfSettings& settings) {
  if (trajectory.empty() || last >= trajectory.size() || first >= last) return 0.0;
  const double tau = settings.slip_correlation_time_s;
  // sum_k sum_m ds_k ds_m exp(-|t_k - t_m| / tau) = sum_k ds_k^2 + 2 sum_k ds_k S_k, S_k the decayed sum of the
  // earlier ds (each tick's travel is taken at its end time).
  double diagonal = 0.0, cross = 0.0, S = 0.0, white = 0.0;
  double previous_t = trajectory[first].t_s;
  for (std::size_t k = first + 1; k <= last; ++k) {
    const double dt = trajectory[k].t_s - trajectory[k - 1].t_s;
    const double ds = (xyOf(trajectory[k]) - xyOf(trajectory[k - 1])).norm();
    S *= std::exp(-(trajectory[k].t_s - previous_t) / tau);
    previous_t = trajectory[k].t_s;
    diagonal += ds * ds;
    cross += ds * S;
    S += ds;
    if (ds > 0.0) white += settings.speed_noise_m_s * settings.speed_noise_m_s * dt * dt;
  }
  return std::sqrt(settings.slip_fraction * settings.slip_fraction * (diagonal + 2.0 * cross) + white);
}

RunObservability runObservability(const PipelineResult& result, const Trajectory& ground_truth) {
  RunObservability out;
  // The filter's record: the constraints were applied at its positions, and its sigmas are what ran online.
  const bool smoothed = !result.filter_trajectory.empty();
  const Trajectory& trajectory = smoothed ? result.filter_trajectory : result.trajectory;
  const std::vector<double>& sigma = smoothed ? result.filter_position_sigma_m : result.position_sigma_m;
  const std::vector<Eigen::Matrix2d>& covariance =
      smoothed ? result.filter_position_covariance_xy_m2 : result.position_covariance_xy_m2;
  const EkfSettings& ekf = result.settings.ekf;
  std::size_t pose = 0;
  for (std::size_t n = 0; n < result.intervals.size(); ++n) {
    const IntervalOutcome& interval = result.intervals[n];
    IntervalObservability row;
    row.interval = static_cast<int>(n);
    row.t0_s = interval.t0_s;
    row.t1_s = interval.t1_s;
    row.terrain_scan_index = interval.terrain_scan_index;
    // The interval's poses: t0 <= t < t1 (the pose at t1 is the next interval's first, after the scan's merge).
    while (pose < trajectory.size() && trajectory[pose].t_s < interval.t0_s) ++pose;
    const std::size_t first = pose;
    std::size_t last = first;
    while (last + 1 < trajectory.size() && trajectory[last + 1].t_s < interval.t1_s) ++last;
    if (first >= trajectory.size()) {
      out.intervals.push_back(row);
      continue;
    }
    for (std::size_t k = first + 1; k <= last; ++k)
      row.distance_m += (xyOf(trajectory[k]) - xyOf(trajectory[k - 1])).norm();
    row.odometry_drift_sigma_m = odometryDriftSigma(trajectory, first, last, ekf);
    if (last < sigma.size()) row.ekf_position_sigma_m = sigma[last];
    const double yaw_end = yawOf(trajectory[last]);
    const Eigen::Vector2d h_end(std::cos(yaw_end), std::sin(yaw_end));
    if (last < covariance.size()) row.ekf_along_sigma_m = std::sqrt(std::max(0.0, h_end.dot(covariance[last] * h_end)));
    if (ground_truth.size() >= 2) {
      if (const std::optional<Eigen::Isometry3d> truth = interpolatePose(ground_truth, trajectory[last].t_s))
        row.along_error_m = h_end.dot(xyOf(trajectory[last]) - truth->translation().head<2>());
    }
    if (const TerrainModel* model = modelOfScan(result, interval.terrain_scan_index)) {
      // The EKF's spacing rule (PoseEkf::updateTerrain): restarted with the model, then every spacing of travel.
      std::optional<Eigen::Vector2d> last_xy;
      for (std::size_t k = first; k <= last; ++k) {
        const Eigen::Vector2d xy = xyOf(trajectory[k]);
        if (last_xy && (xy - *last_xy).norm() < ekf.terrain_update_spacing_m) continue;
        const double yaw = yawOf(trajectory[k]);
        const std::optional<TerrainObservability> o = terrainObservability(*model, xy, yaw, ekf);
        if (!o) continue;
        last_xy = xy;
        ++row.constraints;
        row.information += o->information;
        row.terrain_along_information += o->along_information;
        out.samples.push_back({trajectory[k].t_s, xy, yaw, o->along_information, o->along_sigma_m, o->across_sigma_m});
      }
    }
    row.terrain_along_sigma_m =
        row.terrain_along_information > 0.0 ? 1.0 / std::sqrt(row.terrain_along_information) : kInf;
    out.intervals.push_back(row);
  }
  return out;
}

}  // namespace tilam
