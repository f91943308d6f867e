#pragma once
// The paper's robot-terrain inclination model (§3.1, Fig. 5-6, eq. 6-9; `--terrain paper`), for reproduction
// and ablation. The surface model (surface_terrain_model.h) is the default.
//
// Triangles. The planned path is cut into parts of arc length step_m (the paper: the robot length l). For each
// part, B is the path point at arc length s and A the one at s + l: B is the rear-axle midpoint (the base
// origin) and A the front of the footprint, since eq. 6 gives a positive, nose-up alpha when A is higher than
// B. C is w/2 from B, perpendicular to AB, on the LEFT: then eq. 7's phi is positive when the left side is up,
// which is REP-103's positive roll, so phi = roll with no sign change (alpha = -pitch, rotation.h).
//     Fig. 5 has BC perpendicular to AB on the terrain (in 3D). We first sample the height at the horizontal
// perpendicular, then move C to B + (w/2) y_hat, y_hat the in-plane perpendicular of AB in the plane of that
// first triangle, and sample again. With C at the horizontal perpendicular, eq. 7 would be off by up to
// 0.3 deg on a 10 deg x 10 deg plane; with C on the 3D perpendicular, eq. 6-7 give the rigid footprint's
// attitude exactly on any plane (alpha = atan(c1), phi = asin(c2 / sqrt(1 + c1² + c2²))).
//     Corner heights: a robust, kernel-weighted plane fit of the ground points within corner_radius_m (the
// surface model's node fit with degree 1), evaluated at the corner; a triangle with a corner without enough
// points is skipped, so only the part of the path covered by ground points counts.
//
// Angles (eq. 6-9), with B = (x1, y1, z1), C = (x2, y2, z2), A = (x3, y3, z3):
//     alpha = asin((z3 - z1) / |BA|),  beta = asin((z2 - z1) / |BC|),  phi = asin(sin(beta) / cos(alpha)),
// theta = atan2 of B -> A in x-y (unwrapped along the path).
//
// Model (eq. 11). Least-squares lines over the triangles, exactly the paper's choice of regressors:
//     theta = h1(x),  alpha = h2(y),  phi = h3(z),
// with (x, y, z) the base origin B (z + base_height_above_ground_m). This is the paper's oddity, kept on
// purpose: pitch depends on y only and roll on z only, whatever the heading; on a straight path along x the
// pitch regressor y barely varies. A regressor whose standard deviation over the triangles is below
// min_regressor_std_m gives a constant (slope 0, intercept = mean): a slope over a few millimetres of spread
// is noise. sigma of each line: the residual standard deviation (n - 2 degrees of freedom; n - 1 if constant).
//
// predict: has_yaw, no height; yaw = h1(x), pitch = -h2(y), roll = h3(z); the Jacobian holds the three
// slopes. Covered: within max_distance_from_path_m (x-y) of some triangle's B.
//
// Thread safety: immutable after construction; every const member function may be called concurrently.

#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"
#include "tilam/core/robot.h"
#include "tilam/core/terrain/terrain_model.h"

namespace tilam {

/// Every knob of PaperTerrainModel::build. Triangle size from the RobotGeometry: |AB| = l, |BC| = w/2.
struct PaperTerrainSettings {
  /// Arc length between successive triangles (paper: the path is divided into parts of l = 15 cm).
  double step_m = 0.15;
  /// Radius of the corner-height fits (the paper does not say). 0.5 m: smaller radii let corners with little
  /// data swing single predictions; larger ones gain nothing, the three lines being the limit
  /// (docs/method.md §Deviations).
  double corner_radius_m = 0.5;
  /// Fewest ground points within corner_radius_m for a corner height.
  int min_points_per_corner = 6;
  /// As SurfaceTerrainSettings: the corner fit's points must spread this fraction of the radius both ways.
  double min_fit_spread_fraction = 0.15;
  int robust_iterations = 2;            ///< Tukey reweighting passes of the corner fits
  double robust_scale_floor_m = 0.003;  ///< lower bound of their robust scale
  /// Fewest triangles with data for a model (two points always fit a line; three give a residual sigma).
  int min_triangles = 3;
  /// Below this standard deviation of a regressor over the triangles, its line is a constant (see above).
  double min_regressor_std_m = 0.05;
  /// predict is empty farther than this (x-y) from every triangle's B: the lines are fitted along the path.
  double max_distance_from_path_m = 1.0;
  /// Height of the base origin above the ground, added to B's z for h3 (0 for the simulator).
  double base_height_above_ground_m = 0.0;

  /// Ok, or an Error naming the first bad field.
  [[nodiscard]] Status validate() const;
};

/// One triangle ABC of Fig. 5 with its angles.
struct PaperTriangle {
  Eigen::Vector3d A_W = Eigen::Vector3d::Zero();  ///< front corner, on the path, l ahead of B
  Eigen::Vector3d B_W = Eigen::Vector3d::Zero();  ///< rear corner on the path: the base origin
  Eigen::Vector3d C_W = Eigen::Vector3d::Zero();  ///< left corner, w/2 from B, BC perpendicular to AB
  double path_s_m = 0.0;                          ///< arc length of B along the planned path
  double theta_rad = 0.0;                         ///< heading of B -> A (unwrapped along the path)
  double alpha_rad = 0.0;                         ///< eq. 6: nose-up pitch, = -pitch of rotation.h
  double phi_rad = 0.0;                           ///< eq. 7: roll, left side up positive (= roll of rotation.h)
};

/// value = intercept + slope * regressor, fitted by least squares.
struct PaperLinearFit {
  double slope = 0.0;
  double intercept = 0.0;
  double sigma = 0.0;          ///< residual standard deviation, in the value's unit (rad)
  std::size_t count = 0;       ///< triangles in the fit
  double regressor_min = 0.0;  ///< range of the regressor over the triangles (m)
  double regressor_max = 0.0;
  bool constant = false;  ///< the regressor's spread was below min_regressor_std_m: slope 0, intercept = mean
  double operator()(double regressor) const { return intercept + slope * regressor; }
};

/// The paper's model (see the header comment).
class PaperTerrainModel final : public TerrainModel {
 public:
  /// Triangles along path_W (the planned path in W, x-y) from the ground points in W, then the three lines.
  /// Errors: invalid settings, robot or cloud, an empty cloud, a path with fewer than 2 points or shorter than
  /// l, fewer than min_triangles triangles with data.
  static Result<PaperTerrainModel> build(const PointCloud& ground_W, const std::vector<Eigen::Vector2d>& path_W,
                                         const RobotGeometry& robot, const PaperTerrainSettings& settings);
  /// A model from stored parts (io's reader), taken as they are. Errors: invalid settings or robot, no
  /// triangle, non-finite values, negative sigmas.
  static Result<PaperTerrainModel> fromParts(std::vector<PaperTriangle> triangles, const PaperLinearFit& h1,
                                             const PaperLinearFit& h2, const PaperLinearFit& h3,
                                             const RobotGeometry& robot, const PaperTerrainSettings& settings);

  /// yaw = h1(x), pitch = -h2(y), roll = h3(z) (yaw_rad is not used); empty off the path.
  std::optional<TerrainPrediction> predict(const Eigen::Vector3d& position_W, double yaw_rad) const override;
  std::string_view kind() const override { return "paper"; }

  const std::vector<PaperTriangle>& triangles() const noexcept { return triangles_; }
  const PaperLinearFit& h1() const noexcept { return h1_; }  ///< theta(x)
  const PaperLinearFit& h2() const noexcept { return h2_; }  ///< alpha(y)
  const PaperLinearFit& h3() const noexcept { return h3_; }  ///< phi(z)
  const PaperTerrainSettings& settings() const noexcept { return settings_; }
  const RobotGeometry& robot() const noexcept { return robot_; }

 private:
  PaperTerrainModel(std::vector<PaperTriangle> triangles, const PaperLinearFit& h1, const PaperLinearFit& h2,
                    const PaperLinearFit& h3, const RobotGeometry& robot, const PaperTerrainSettings& settings);

  std::vector<PaperTriangle> triangles_;
  PaperLinearFit h1_, h2_, h3_;
  RobotGeometry robot_;
  PaperTerrainSettings settings_;
};

}  // namespace tilam
