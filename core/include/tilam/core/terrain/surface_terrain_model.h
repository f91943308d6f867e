#pragma once
// The default robot-terrain inclination model (docs/method.md §Terrain models): a height surface fitted to the ground
// points of one scan, and a rigid footprint standing on it.
//
// Surface. A regular grid of nodes over the ground points' x-y bounding box grown by max_fill_distance_m. Each
// node's height comes from a local least-squares fit of the points within fit_radius_m R: a quadratic
// z = a + b u + c v + d u² + e uv + f v² (fit_degree 2; a plane for 1) in (u, v) = (x, y) - node, weighted by
// the biweight kernel (1 - r²/R²)² and by Tukey's biweight of the residual (robust_iterations passes, starting
// from the median height; scale 1.4826 * median |residual|): the grass roughness averages out and a few
// misclassified points (a trunk's foot) get weight 0. The node's height is a. A node is Measured when that fit
// has min_points_per_fit points spread over both directions (smallest weighted standard deviation of their
// positions >= min_fit_spread_fraction * R; points on one scan ring do not fix the slope across it). Any other
// node within max_fill_distance_m of a ground point is Filled by the same fit over growing radii (from
// max(1.5 R, nearest point + R), times 1.5, up to R + max_fill_distance_m; the first that succeeds): holes
// behind obstacles and the gaps between the far rings of a turntable scan. Farther nodes are Uncovered.
// Node sigmas: the sandwich standard errors of a and of (b, c); a filled node adds fill_slope_sigma_rad to the
// slope and fill_slope_sigma_rad * (distance to the nearest point) to the height, in quadrature. They are
// statistical errors that ignore the spatial correlation of the grass, so they understate the actual pitch/roll
// errors (docs/method.md §Deviations); a consumer should add its own floor, as the EKF does.
//
// Interpolant. Bicubic Hermite patches over the cells with node derivatives by finite differences of the node
// heights (central, one-sided next to uncovered nodes): Catmull-Rom inside the covered area. Heights and
// gradients are continuous (C1), planes are reproduced exactly, quadratics wherever central differences
// apply. A point is covered when the four nodes of its cell are.
//
// Footprint (the simulator's contact model, drivers/src/sim/robot_on_terrain.cpp). The base B stands at (x, y)
// with heading yaw; heights at the 3 x 3 samples u in {0, l/2, l} ahead of the rear axle, v in {-w/2, 0, w/2}
// to the left; the least-squares plane z = c0 + c1 u + c2 v through them gives
//     pitch = -atan(c1),  roll = atan(c2 cos(pitch)),  z = c0 + base_height_above_ground_m.
// The yaw is not predicted (the surface says nothing about the heading). The Jacobian is analytic: the chain
// rule through the nine samples' surface gradients.
//
// Thread safety: immutable after construction; every const member function may be called concurrently.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"
#include "tilam/core/robot.h"
#include "tilam/core/terrain/terrain_model.h"

namespace tilam {

/// Every knob of SurfaceTerrainModel::build. The footprint comes from the RobotGeometry passed with it.
///
/// The defaults were chosen on simulated scans (tests/drivers/terrain_sim_test.cpp) against the simulator's
/// contact model along the next 6 m of path; the measurements, with those of the smaller plane fits that the
/// grass and the sparse far rings of the scan spoil, are in docs/method.md §Deviations.
struct SurfaceTerrainSettings {
  /// Node spacing. 0.5 m: the surface is smooth at the fit radius, so finer nodes cost more and gain nothing
  /// measurable; Catmull-Rom's slope error on a hill of sigma 2.5 m is ~(c / sigma)² / 3 = 1.3 % of its slope.
  double cell_size_m = 0.5;
  /// Radius of a node's fit. 2 m: the soil the wheels feel is smooth at metres (hills sigma >= 2.5 m), the
  /// grass and the range noise are not; a quadratic fit keeps the hills' curvature, which biases a plane fit
  /// of this radius by (R²/16) * laplacian.
  double fit_radius_m = 2.0;
  /// Degree of the local fits: 1 plane, 2 quadratic (see fit_radius_m).
  int fit_degree = 2;
  /// Fewest points within fit_radius_m for a measured node (a quadratic has 6 unknowns; 12 leaves a scale).
  int min_points_per_fit = 12;
  /// A fit needs a weighted standard deviation of its points' positions of at least this fraction of
  /// fit_radius_m in every direction (for filled nodes too). Spread evenly over the kernel: 0.35.
  double min_fit_spread_fraction = 0.15;
  /// Tukey reweighting passes after the robust start; 0: plain kernel-weighted least squares.
  int robust_iterations = 2;
  /// Lower bound of the robust residual scale: on noise-free data the scale would collapse to 0 and reject
  /// good points for rounding noise. 3 mm: below the laser's noise (1 cm), above rounding.
  double robust_scale_floor_m = 0.003;
  /// Nodes farther than this from every ground point are uncovered; closer non-measured nodes are filled.
  /// 3 m: past fit_radius_m, so that holes wider than the fit (the shadow of a tree) are filled, and the
  /// gaps between the far rings of a scan (1.7 m apart at 10 m range for a laser 0.5 m high with 0.5 deg
  /// beam steps) are bridged.
  double max_fill_distance_m = 3.0;
  /// Model uncertainty of a filled node (see the header comment). 0.01 rad (0.6 deg): filled nodes along the
  /// simulated paths were as good as measured ones; this still marks a filled hole as less certain than
  /// measured ground without making it useless next to the EKF's own floor.
  double fill_slope_sigma_rad = 0.01;
  /// Height of the base origin above the surface, vertical (0 for the simulator, whose base origin is on the
  /// wheel contact plane).
  double base_height_above_ground_m = 0.0;
  /// Largest grid (nx * ny): a stray point kilometres away is an error, not a gigabyte allocation.
  std::size_t max_grid_nodes = 4'000'000;

  /// Ok, or an Error naming the first bad field.
  [[nodiscard]] Status validate() const;
};

/// What a grid node is. Values are stable: they are written to files.
enum class TerrainNodeState : std::uint8_t {
  Uncovered = 0,  ///< no ground point within max_fill_distance_m (or no fit succeeded): no height
  Measured = 1,   ///< a fit of radius fit_radius_m
  Filled = 2,     ///< a fit of a larger radius (hole, gap between scan rings, edge of the data)
};

/// "uncovered", "measured", "filled".
const char* toString(TerrainNodeState state);

/// The grid data of a surface model: what build() computes and what a file stores. Node (i, j), 0 <= i < nx,
/// 0 <= j < ny, is at origin_W + cell_size_m * (i, j); per-node vectors are row-major, index j * nx + i.
struct SurfaceTerrainGrid {
  Eigen::Vector2d origin_W = Eigen::Vector2d::Zero();  ///< x, y of node (0, 0), metres
  double cell_size_m = 0.5;
  int nx = 0;                              ///< >= 2
  int ny = 0;                              ///< >= 2
  std::vector<double> height_m;            ///< surface height; 0 for uncovered nodes
  std::vector<TerrainNodeState> state;     ///< see TerrainNodeState
  std::vector<double> fit_rms_m;           ///< weighted RMS residual of the node's fit; 0 when uncovered
  std::vector<std::uint32_t> point_count;  ///< points within the radius of the node's fit
  std::vector<double> height_sigma_m;      ///< 1-sigma height uncertainty; 0 when uncovered
  std::vector<double> slope_sigma_rad;     ///< 1-sigma slope uncertainty (per axis); 0 when uncovered

  std::size_t size() const noexcept { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
  std::size_t index(int i, int j) const noexcept {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i);
  }
  Eigen::Vector2d nodePosition(int i, int j) const { return origin_W + cell_size_m * Eigen::Vector2d(i, j); }
  /// Sizes, finiteness and signs; the error names the first bad field or node.
  [[nodiscard]] Status validate() const;
};

/// The surface and its derivatives at one point (all from the C1 interpolant).
struct SurfaceSample {
  double height_m = 0.0;
  Eigen::Vector2d gradient = Eigen::Vector2d::Zero();  ///< (dz/dx, dz/dy)
  Eigen::Matrix2d hessian = Eigen::Matrix2d::Zero();   ///< second derivatives inside the cell (not continuous)
  double height_sigma_m = 0.0;                         ///< bilinear in the node sigmas
  double slope_sigma_rad = 0.0;                        ///< bilinear in the node sigmas
};

/// The surface model (see the header comment).
class SurfaceTerrainModel final : public TerrainModel {
 public:
  /// Fits the surface to the ground points of a scan in W. Errors: invalid settings, robot or cloud, an empty
  /// cloud, a grid larger than max_grid_nodes, no covered cell (too few points anywhere).
  static Result<SurfaceTerrainModel> build(const PointCloud& ground_W, const RobotGeometry& robot,
                                           const SurfaceTerrainSettings& settings);
  /// A model from stored grid data (io's reader): the interpolant is rebuilt from the node heights and
  /// states, so predictions equal those of the model that was stored. Errors: invalid settings, robot or grid.
  static Result<SurfaceTerrainModel> fromGrid(SurfaceTerrainGrid grid, const RobotGeometry& robot,
                                              const SurfaceTerrainSettings& settings);

  /// The footprint prediction of the header comment (has_height, no yaw); empty unless all nine samples are
  /// covered. position_W.z() is not used (d/dz = 0).
  std::optional<TerrainPrediction> predict(const Eigen::Vector3d& position_W, double yaw_rad) const override;
  std::string_view kind() const override { return "surface"; }

  /// True when (x, y) is inside a cell whose four nodes are covered.
  bool covers(double x_m, double y_m) const;
  std::optional<double> height(double x_m, double y_m) const;             ///< metres
  std::optional<Eigen::Vector2d> gradient(double x_m, double y_m) const;  ///< (dz/dx, dz/dy)
  /// [[z_xx, z_xy], [z_xy, z_yy]] of the cell's patch (continuous inside a cell, not across cell edges).
  std::optional<Eigen::Matrix2d> hessian(double x_m, double y_m) const;
  /// Unit upward normal (-dz/dx, -dz/dy, 1) / norm.
  std::optional<Eigen::Vector3d> normal(double x_m, double y_m) const;
  /// d normal / d(x, y): column 0 is d/dx, column 1 d/dy.
  std::optional<Eigen::Matrix<double, 3, 2>> normalJacobian(double x_m, double y_m) const;
  /// Height, gradient, Hessian and the interpolated node sigmas at once.
  std::optional<SurfaceSample> sample(double x_m, double y_m) const;

  const SurfaceTerrainGrid& grid() const noexcept { return grid_; }
  const SurfaceTerrainSettings& settings() const noexcept { return settings_; }
  const RobotGeometry& robot() const noexcept { return robot_; }
  /// Slope of the interpolant at node (i, j) in degrees, atan |gradient|; NaN for uncovered nodes.
  double nodeSlopeDeg(int i, int j) const;
  /// nodeSlopeDeg of every node, row-major like the grid.
  std::vector<double> nodeSlopesDeg() const;
  /// How many nodes are in `state`.
  std::size_t countNodes(TerrainNodeState state) const;

 private:
  SurfaceTerrainModel(SurfaceTerrainGrid grid, const RobotGeometry& robot, const SurfaceTerrainSettings& settings);

  struct Cell {
    int i = 0, j = 0;     // lower-left node
    double t = 0, s = 0;  // position in the cell, [0, 1]
  };
  std::optional<Cell> locate(double x_m, double y_m) const;
  bool isCovered(int i, int j) const;
  // Height and first (and, when `second`, second) derivatives in the cell.
  SurfaceSample evaluate(const Cell& cell, bool second) const;
  void computeNodeDerivatives();

  SurfaceTerrainGrid grid_;
  SurfaceTerrainSettings settings_;
  RobotGeometry robot_;
  // Per node: height and the derivatives in cell units (dz/di, dz/dj, d²z/di dj), the bicubic Hermite data.
  std::vector<Eigen::Vector4d> hermite_;
  // The footprint's least-squares operator: (c0, c1, c2) = footprint_ls_ * (z of the nine samples).
  Eigen::Matrix<double, 3, 9> footprint_ls_;
  Eigen::Matrix<double, 9, 2> footprint_uv_;  // (u, v) of each sample, the order of footprint_ls_'s columns
};

}  // namespace tilam
