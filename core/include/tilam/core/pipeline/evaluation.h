#pragma once
// Accuracy of an estimated trajectory against ground truth (docs/method.md §Evaluation): errors at the markers (the
// paper's Table 1), ATE/RPE over a full ground-truth trajectory, and the convergence period of Table 3.
//
// Errors are estimate minus truth, in the world frame W that both share (no alignment: the pipeline's W is
// the start pose, as the simulator's ground truth). Estimates are interpolated at the truth's times
// (interpolatePose); truth samples outside the estimate's time span are not scored.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/trajectory.h"

namespace tilam {

/// Mean and spread of one error component (metres).
struct ErrorStats {
  double mean_m = 0.0;
  double variance_m2 = 0.0;  ///< population variance (divides by n)
  double std_m = 0.0;        ///< sqrt(variance)
  double rms_m = 0.0;
  double max_abs_m = 0.0;
};

/// ErrorStats of a sample; all zero when it is empty.
ErrorStats errorStats(const std::vector<double>& values);

/// Table 1: errors at the ground-truth markers.
struct MarkerErrors {
  std::vector<double> t_s;               ///< marker times scored
  std::vector<Eigen::Vector3d> error_m;  ///< estimate - truth at each
  ErrorStats x, y, z;
  ErrorStats d;                 ///< Euclidean distance |error|
  std::size_t num_markers = 0;  ///< markers given
  std::size_t num_scored = 0;   ///< inside the estimate's time span
};

MarkerErrors markerErrors(const Trajectory& estimate, const std::vector<Marker>& markers);

/// ATE and RPE over a ground-truth trajectory.
struct TrajectoryErrors {
  std::size_t num_poses = 0;  ///< ground-truth poses scored
  ErrorStats ate;             ///< |position error| at each scored ground-truth pose
  /// Relative position error over segments of rpe_distance_m of ground-truth path: for each scored pose i and
  /// the first pose j at least that far along the path, |(p_est_j - p_est_i) - (p_true_j - p_true_i)|.
  double rpe_distance_m = 1.0;
  ErrorStats rpe;
  std::size_t num_segments = 0;
};

TrajectoryErrors trajectoryErrors(const Trajectory& estimate, const Trajectory& truth, double rpe_distance_m = 1.0);

/// Table 3: how long an initial position error takes to die out. The convergence period is measured from
/// t_start_s (the start of the motion) to the first time after which the perturbed run stays within
/// threshold_m of the unperturbed one (compared at the perturbed run's poses). -1 when it never does;
/// 0 when it is within the threshold from t_start_s on.
double convergencePeriod(const Trajectory& perturbed, const Trajectory& nominal, double t_start_s, double threshold_m);

}  // namespace tilam
