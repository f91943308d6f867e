#pragma once
// How much the terrain tells the robot's horizontal position (docs/method.md §Observability).
//
// One terrain constraint of the EKF (PoseEkf::terrainConstraint) says: the attitude states equal the model's
// attitude at the state's position. The attitude is known from the IMU, so the constraint tells the position
// only where the predicted attitude changes with position. Linearised, with J = d(pitch, roll)/d(x, y) the
// model's prediction Jacobian and R the constraint's noise on those rows (exactly the EKF's: the model's sigmas
// plus the EkfSettings floors), one constraint carries the Fisher information of (x, y)
//
//     I = J^T R^-1 J     (1/m^2; 2 x 2, rank <= 2),
//
// and the 1-sigma it gives along a unit direction h with the other direction held is 1 / sqrt(h^T I h)
// (infinite where h^T I h = 0: a plane, a constant slope, tells nothing; information under 1e-12 / m^2, a sigma
// of 1e6 m, is taken as the round-off it is).
//
// Rows left out:
//   * The height row (z = model_z(x, y)). The EKF's height state is not measured independently between scans:
//     it is dead-reckoned, z += -dt v sin(pitch), so an along-track error ds of the odometry comes with the
//     height error ds * slope, and the height residual z - model_z(x, y) is blind to it. Formally: with z a
//     free nuisance state, the information of the height row, h h^T / sigma_z^2 with h = (-grad z, 1), has a
//     zero Schur complement on (x, y); and because the surface model's attitude rows do not depend on z, the
//     (x, y) information of all three rows after eliminating z is exactly J^T R^-1 J above. This is the
//     conservative figure: where z is known from elsewhere (just after an ICP merge), the height row does add
//     (grad z)(grad z)^T / (sigma_z^2 + var z) -- a lot on a 10 deg incline -- until the dead-reckoned z drifts.
//   * The paper model's yaw row (h1(x), a fit of the planned path's heading): it is not the terrain's
//     inclination, and the paper model's roll h3(z) depends on z, which is left out with the height.
// The IMU's own attitude noise (the attitude states' variance) adds to R in the filter; it is left out here so
// that the figure is the terrain's alone, which makes it an upper bound of what the filter can get from it.
//
// Thread safety: free functions of immutable inputs.

#include <cstddef>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/localization/ekf.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/core/terrain/terrain_model.h"
#include "tilam/core/trajectory.h"

namespace tilam {

/// Information below this is round-off (a plane's Jacobian is ~1e-16 rad/m, not 0): a sigma of 1e6 m means nothing
/// on a model 20 m wide, so it is reported as none (1/m^2).
inline constexpr double kNegligibleInformation = 1e-12;

/// 1 / sqrt(information), the 1-sigma an information gives; inf where it is negligible.
double sigmaOfInformation(double information);

/// The (x, y) information of one terrain constraint and what it means along and across the heading.
struct TerrainObservability {
  Eigen::Matrix2d information = Eigen::Matrix2d::Zero();       ///< J^T R^-1 J, 1/m^2, W's x-y axes
  Eigen::Vector2d eigenvalues = Eigen::Vector2d::Zero();       ///< ascending, 1/m^2
  Eigen::Matrix2d eigenvectors = Eigen::Matrix2d::Identity();  ///< columns, unit, in the eigenvalues' order
  double along_information = 0.0;                              ///< h^T I h, h = (cos yaw, sin yaw)
  double across_information = 0.0;                             ///< l^T I l, l = (-sin yaw, cos yaw)
  /// 1 / sqrt(along_information): the along-track 1-sigma of this one constraint, the cross-track held; inf
  /// where uninformative.
  double along_sigma_m = std::numeric_limits<double>::infinity();
  double across_sigma_m = std::numeric_limits<double>::infinity();  ///< likewise across
  /// sqrt((I^-1)_hh): the along-track 1-sigma with the cross-track free as well; inf when I is singular.
  double along_marginal_sigma_m = std::numeric_limits<double>::infinity();
};

/// The observability of the constraint of `model` at (x, y) with heading yaw_rad, with the EKF's terrain
/// noise under `settings` (the model's sigmas plus terrain_min_angle_sigma_rad). Empty where the model does not
/// cover the position.
std::optional<TerrainObservability> terrainObservability(const TerrainModel& model, const Eigen::Vector2d& xy_W,
                                                         double yaw_rad, const EkfSettings& settings);

/// The least and the most along-track information h^T I h at (x, y) over `headings` >= 1 headings evenly spaced
/// in [0, pi) (yaw + pi gives the same information): the worst and the best heading to cross the place in.
struct HeadingInformationRange {
  double worst = 0.0;
  double best = 0.0;
};
/// Empty where the model covers the footprint at none of the headings.
std::optional<HeadingInformationRange> alongInformationOverHeadings(const TerrainModel& model,
                                                                    const Eigen::Vector2d& xy_W,
                                                                    const EkfSettings& settings, int headings);

/// The split of an information matrix along and across a heading (the eigen-decomposition and sigmas of
/// TerrainObservability); `information` must be symmetric positive semi-definite.
TerrainObservability decomposeInformation(const Eigen::Matrix2d& information, double yaw_rad);

/// A per-node map of a surface model's observability, for io and a GUI. Grid as SurfaceTerrainGrid: node
/// (i, j) at origin_W + cell_size_m * (i, j), vectors row-major, index j * nx + i. Every value is NaN where the
/// footprint at the node is not covered.
struct ObservabilityMap {
  Eigen::Vector2d origin_W = Eigen::Vector2d::Zero();
  double cell_size_m = 0.5;
  int nx = 0;
  int ny = 0;
  int headings_sampled = 0;                     ///< over [0, pi): the information is the same for yaw and yaw + pi
  std::vector<double> heading_rad;              ///< the heading of the node from the heading function
  std::vector<double> along_information;        ///< h^T I h at that heading, 1/m^2
  std::vector<double> across_information;       ///< l^T I l at that heading
  std::vector<double> min_eigenvalue;           ///< smallest eigenvalue of I at that heading
  std::vector<double> worst_along_information;  ///< min over the sampled headings of h^T I h
  std::vector<double> best_along_information;   ///< max over the sampled headings of h^T I h

  std::size_t size() const noexcept { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
};

/// The heading a robot would have at a place (e.g. that of the nearest pose of a trajectory).
using HeadingFunction = std::function<double(const Eigen::Vector2d& xy_W)>;

/// The heading of the trajectory's pose nearest to (x, y) in x-y (0 for an empty trajectory). O(poses) a call.
HeadingFunction nearestPoseHeading(const Trajectory& trajectory);

/// The observability map of `model` on its own grid, with `heading` and `headings_sampled` >= 1 headings over
/// [0, pi) for the worst and best case.
ObservabilityMap observabilityMap(const SurfaceTerrainModel& model, const HeadingFunction& heading,
                                  const EkfSettings& settings, int headings_sampled = 36);

}  // namespace tilam
