#pragma once
// The terrain's observability of position along a run (docs/method.md §Observability), next to what the
// odometry loses and what the EKF believes over the same intervals. report.json's "observability" section.
//
// Per interval (between two used scans, IntervalOutcome) with a terrain model, the constraints the EKF would
// apply are taken where it applies them: at the interval's first pose (the spacing restarts with a new model)
// and then at each pose at least EkfSettings::terrain_update_spacing_m from the previous one, where the model
// covers the pose. Each gives the information of terrain/observability.h at the pose's position and heading.
// The along-track position is one coordinate s of the path, d(x, y)/ds = h (the heading), so the information
// of s is the sum of h_k^T I_k h_k over the interval's constraints, and
//     terrain-only along-track sigma = 1 / sqrt(sum_k h_k^T I_k h_k)
// is what the terrain alone would pin a common along-track offset to by the interval's end (inf: nothing).
//
// The odometry's along-track drift over the interval, from the EKF's slip model: the slip is a Gauss-Markov
// fraction of the speed (sigma slip_fraction, correlation time tau), so the distance error of ticks of travel
// ds_k at times t_k has the variance
//     slip^2 * sum_k sum_m ds_k ds_m exp(-|t_k - t_m| / tau)  +  sum_moving (speed_noise dt_k)^2,
// the double sum evaluated exactly in O(n) by the recursion S_{k+1} = exp(-(t_{k+1} - t_k)/tau) (S_k + ds_k).
// (For a constant speed v over T this is 2 slip^2 tau^2 v^2 (T/tau - 1 + exp(-T/tau)). The default EKF's random
// walk, 2 slip^2 tau v^2 T, is larger by 2 slip^2 tau^2 v^2 (1 - exp(-T/tau)): right only for T >> tau, and the
// reason the filter is conservative along track over its ~60 s intervals, docs/method.md §Observability.)

#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// One interval of a run.
struct IntervalObservability {
  int interval = 0;  ///< index into PipelineResult::intervals
  double t0_s = 0.0;
  double t1_s = 0.0;
  int terrain_scan_index = -1;  ///< -1: no terrain model served (the terrain fields are then 0 / inf)
  double distance_m = 0.0;      ///< horizontal travel of the estimate over the interval
  std::size_t constraints = 0;  ///< constraint places covered by the model
  Eigen::Matrix2d information = Eigen::Matrix2d::Zero();  ///< sum of the constraints' I, 1/m^2
  double terrain_along_information = 0.0;                 ///< sum of h_k^T I_k h_k, 1/m^2
  double terrain_along_sigma_m = 0.0;                     ///< 1 / sqrt of it; inf when 0
  double odometry_drift_sigma_m = 0.0;                    ///< the slip model's along-track drift over the interval
  double ekf_position_sigma_m = 0.0;    ///< PipelineResult::position_sigma_m (3-D) at the interval's last pose
  double ekf_along_sigma_m = 0.0;       ///< sqrt(h^T C_xy h) at that pose (0 when the run has no covariances)
  std::optional<double> along_error_m;  ///< (estimate - truth) . h at that pose, with a ground-truth trajectory
};

/// One constraint place, for a decimated per-pose series.
struct ObservabilitySample {
  double t_s = 0.0;
  Eigen::Vector2d xy_W = Eigen::Vector2d::Zero();
  double yaw_rad = 0.0;
  double along_information = 0.0;  ///< of this one constraint, 1/m^2
  double along_sigma_m = 0.0;      ///< inf where uninformative
  double across_sigma_m = 0.0;
};

struct RunObservability {
  std::vector<IntervalObservability> intervals;
  std::vector<ObservabilitySample> samples;  ///< every constraint place of every interval with a model
};

/// The analysis of a finished run; `ground_truth` (may be empty) gives along_error_m. The EKF sigmas are the
/// filter's (PipelineResult::filter_* when the run was smoothed), as the filter is what runs online.
RunObservability runObservability(const PipelineResult& result, const Trajectory& ground_truth);

/// The along-track drift of the slip model (header comment) over the poses [first, last] of `trajectory`.
double odometryDriftSigma(const Trajectory& trajectory, std::size_t first, std::size_t last,
                          const EkfSettings& settings);

}  // namespace tilam
