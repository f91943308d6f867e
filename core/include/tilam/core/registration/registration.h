#pragma once
// Rigid registration of two point clouds (ICP): point-to-point, point-to-plane and GICP (docs/method.md §ICP mapping).
//
// Pipeline: voxel reduction (optionally a coarse level first), a k-d tree over the target, per-point normals or
// covariances, then robust Gauss-Newton / Levenberg-Marquardt on SE(3) with nearest-neighbour correspondences,
// then a quality gate. All parallel work runs on a TBB arena of `num_threads` threads created per call; nothing
// is global. The result does not depend on the number of threads (deterministic reductions).
//
// Tangent convention (for the update, the information matrix and its covariance): right perturbation
// T_target_source * Exp(delta), delta = (omega, v), ROTATION FIRST: omega (rad) about the source frame's axes,
// v (m) along them; Exp is the SE(3) exponential.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

#include <Eigen/Geometry>

#include "tilam/core/point_cloud.h"
#include "tilam/core/progress.h"
#include "tilam/core/result.h"
#include "tilam/core/rotation.h"

namespace tilam {

/// The residual that is minimised.
enum class RegistrationMetric {
  PointToPoint,  ///< |q - T p|², the paper's ICP (Besl & McKay)
  PointToPlane,  ///< (n_q . (q - T p))², target normals (Chen & Medioni)
  Gicp,          ///< r^T (C_q + R C_p R^T)^-1 r, plane-regularised covariances (Segal et al. 2009)
};

/// Robust kernel on the residual length in metres (|r| for point-to-point and GICP, |n . r| for
/// point-to-plane), applied by iteratively reweighted least squares.
enum class RobustKernel {
  None,    ///< least squares
  Huber,   ///< weight 1 up to kernel_scale_m, then kernel_scale_m / |r|
  Cauchy,  ///< weight 1 / (1 + (|r| / kernel_scale_m)²)
};

/// How correspondences are searched.
enum class NeighborSearch {
  KdTree,        ///< a fresh search from the root for every query
  CachedKdTree,  ///< Nüchter et al. 2007: each source point starts where its previous search ended
};

/// The non-linear least-squares solver.
enum class Optimizer {
  GaussNewton,
  LevenbergMarquardt,  ///< Marquardt's diagonal damping, step accepted only when the cost decreases
};

const char* toString(RegistrationMetric metric);  ///< "p2p", "p2plane", "gicp"
const char* toString(RobustKernel kernel);        ///< "none", "huber", "cauchy"
const char* toString(NeighborSearch search);      ///< "kdtree", "cached-kdtree"
const char* toString(Optimizer optimizer);        ///< "gn", "lm"
/// Parses the names above; the error lists the accepted names.
[[nodiscard]] Status fromString(std::string_view text, RegistrationMetric& out);
[[nodiscard]] Status fromString(std::string_view text, RobustKernel& out);
[[nodiscard]] Status fromString(std::string_view text, NeighborSearch& out);
[[nodiscard]] Status fromString(std::string_view text, Optimizer& out);

/// The fewest inliers (correspondences within max_correspondence_m at the final transform) a registration must
/// keep to be accepted. Six unknowns need a seventh correspondence to leave one residual degree of freedom:
/// without it final_cost / (num_inliers - 6), the scale of the covariance (RegistrationResult::information),
/// is undefined, and the pipeline could not weigh the result (stateCovarianceFromRegistration).
constexpr std::size_t kMinRegistrationInliers = 7;

/// Every knob of registerClouds. The defaults are what `tilam merge` uses; they were chosen on the real pairs of
/// the test data (the measurements behind each: docs/method.md §Deviations; current timings and errors: README).
struct RegistrationSettings {
  RegistrationMetric metric = RegistrationMetric::Gicp;

  // Preprocessing (of target and source alike).
  /// Fine-level voxel edge; 0 = use the points as they are.
  double voxel_size_m = 0.2;
  /// A coarse level is solved first (few points, wide basin): fewer fine iterations from a poor guess.
  /// 0 = no coarse level. Skipped when it would keep fewer than num_neighbors points.
  double coarse_voxel_size_m = 1.0;
  int num_neighbors = 10;       ///< k for normals / covariances (more neighbours blur 0.2 m voxels)
  double plane_epsilon = 1e-3;  ///< GICP covariance eigenvalues (1, 1, plane_epsilon), as small_gicp

  // Correspondences.
  double max_correspondence_m = 1.0;         ///< fine level: pairs farther apart are not used
  double coarse_max_correspondence_m = 2.5;  ///< coarse level
  /// Both give identical correspondences; the cached one is not faster (docs/method.md §Deviations).
  NeighborSearch search = NeighborSearch::KdTree;
  /// The robust kernel down-weights moving objects and clutter beyond kernel_scale_m.
  RobustKernel kernel = RobustKernel::Cauchy;
  double kernel_scale_m = 0.1;         ///< Huber / Cauchy scale at the fine level
  double coarse_kernel_scale_m = 0.5;  ///< at the coarse level (far from the solution a tight kernel stalls)

  // Optimisation.
  Optimizer optimizer = Optimizer::LevenbergMarquardt;
  int max_iterations = 50;                          ///< per level (GICP needs 3 to 10; point-to-point up to 100+)
  double translation_tolerance_m = 1e-3;            ///< converged when an update moves less than this ...
  double rotation_tolerance_rad = 0.1 * kDegToRad;  ///< ... and turns less than this
  int num_threads = 0;                              ///< threads of the TBB arena created for the call; 0 = all cores

  // Quality gate (RegistrationResult::accepted).
  /// Fraction of the reduced source points with a correspondence within max_correspondence_m (what well
  /// overlapping pairs reach: docs/method.md §Deviations).
  double min_inlier_ratio = 0.3;
  /// RMS correspondence distance over inliers. It includes the sampling distance of the two clouds, so it is
  /// well above the alignment error.
  double max_rms_m = 0.5;
  /// Smallest over largest eigenvalue of the scaled information (RegistrationResult::information_ratio): near
  /// 0 in a corridor (point-to-plane, GICP), far above this for outdoor and urban scenes.
  /// Point-to-point's information has full rank on any scene, so this cannot catch its degeneracies.
  double min_information_ratio = 0.01;

  /// Ok, or an Error naming the first bad field and its value.
  [[nodiscard]] Status validate() const;
};

/// The outcome of a registration that could run. Check `accepted` before using the transform.
struct RegistrationResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();  ///< maps source points into the target
  bool converged = false;             ///< the last update was below both tolerances (fine level)
  int iterations = 0;                 ///< updates applied, all levels
  std::size_t num_source_points = 0;  ///< after voxel reduction (fine level)
  std::size_t num_target_points = 0;  ///< after voxel reduction (fine level)
  std::size_t num_inliers = 0;        ///< source points with a correspondence at the final transform
  double inlier_ratio = 0.0;          ///< num_inliers / num_source_points
  double rms_m = 0.0;                 ///< RMS distance to the corresponding target point, over inliers
  /// The robustly weighted cost of the metric at the final transform, sum of w r^T M r (M = I for
  /// point-to-point, n n^T for point-to-plane, (C_q + R C_p R^T)^-1 for GICP).
  double final_cost = 0.0;
  /// J^T W M J at the final transform and correspondences: the Gauss-Newton Hessian of final_cost / 2 in the
  /// tangent of the header comment, ROTATION FIRST (rows/columns 0-2 omega, 3-5 v). GICP covariances are
  /// unitless, so the scale is arbitrary: a covariance of delta is
  /// (final_cost / (num_inliers - 6)) * information^-1.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  /// Smallest over largest eigenvalue of `information` taken about the centroid of the matched source points,
  /// its rotation block scaled by their RMS spread (unitless, independent of the frame origin). Near 0: a
  /// direction the data does not constrain.
  double information_ratio = 0.0;
  bool accepted = false;         ///< the quality gate passed
  std::string rejection_reason;  ///< every failed check, "; "-separated; empty when accepted
  double preprocess_s = 0.0;     ///< reduction, trees, normals/covariances (wall clock)
  double optimize_s = 0.0;       ///< correspondence search and solving, all levels (wall clock)
};

namespace detail {
struct PreparedCloud;
}
class RegistrationTarget;

/// Registers `source` to `target` from the initial guess T_target_source_init.
/// Errors (never a crash or a NaN transform): invalid settings; an empty, too small, collinear (or, for
/// point-to-plane and GICP, coplanar) cloud; a non-finite coordinate; a non-rigid or non-finite initial guess;
/// cancellation through `progress`. A run that goes wrong numerically or finds no correspondences is not an
/// Error: it returns a result with accepted = false and the reason.
/// `progress` is called on the calling thread before preprocessing and once per iteration. Reentrant: calls
/// may run concurrently (each makes its own arena).
Result<RegistrationResult> registerClouds(const PointCloud& target, const PointCloud& source,
                                          const Eigen::Isometry3d& T_target_source_init,
                                          const RegistrationSettings& settings, const ProgressCallback& progress = {});
/// The same against a prepared target; result.preprocess_s then counts the source only.
Result<RegistrationResult> registerClouds(const RegistrationTarget& target, const PointCloud& source,
                                          const Eigen::Isometry3d& T_target_source_init,
                                          const RegistrationSettings& settings, const ProgressCallback& progress = {});

/// A target reduced, indexed and with its normals/covariances computed once, to register many sources against
/// it (a map). Immutable and cheap to copy (shared); safe to use from several threads at once.
class RegistrationTarget {
 public:
  /// Prepares `target` for the preprocessing fields of `settings` (voxel sizes, num_neighbors, metric,
  /// plane_epsilon), on settings.num_threads threads; registering with other values of those fields is an
  /// Error. Errors as for registerClouds.
  static Result<RegistrationTarget> prepare(const PointCloud& target, const RegistrationSettings& settings);

  std::size_t numPoints() const;  ///< after reduction (fine level)

 private:
  explicit RegistrationTarget(std::shared_ptr<const detail::PreparedCloud> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const detail::PreparedCloud> impl_;
  friend Result<RegistrationResult> registerClouds(const RegistrationTarget&, const PointCloud&,
                                                   const Eigen::Isometry3d&, const RegistrationSettings&,
                                                   const ProgressCallback&);
};

}  // namespace tilam
