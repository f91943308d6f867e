#pragma once
// Ground separation (paper §2.2, eq. 4-5, with the erratum of docs/method.md §Errata).
//
// Every scan line is sorted by horizontal range from the sensor and walked outward, starting from a seed on the
// ground under the sensor. A point is ground when both tests hold against ground ALREADY ACCEPTED on that line
// -- never against the previous raw point, which lets a tree top that follows a trunk become "ground":
//
//   eq. 5  |z_i - z_r| <= limit_slope * max(run, min_run_m),  run = |(x_i, y_i) - (x_r, y_r)|,
//          r = the last accepted point at least min_run_m away horizontally (the seed if none is);
//   eq. 4  z_i - z_g within limit_dz_m of the interval [min(0, c), max(0, c)], c = gradient * |xy_i - xy_g|,
//          g = the LAST accepted point, gradient = rise over run of the accepted ground over the last
//          gradient_run_m of the line (clamped to +-limit_slope). On open ground c is tiny and this is the
//          paper's |z_i - z_g| <= limit_dz; after an occlusion (a trunk beside the line) the ground ahead has
//          kept climbing, and without c a 20 deg hillside 2 m behind a trunk would fail eq. 4 for the rest of
//          the line, while a crown or a car roof still lies far above the band.
//
// Why a minimum run (eq. 5): over the few centimetres between neighbouring returns a rise over run is mostly
// range noise and grass; and with the run anchored min_run_m back, a densely sampled vertical surface (a
// trunk, a wall, a car door) cannot "creep" -- it is ground only up to limit_slope * min_run_m above its foot.
// Why sort by range: the LMS200's fans are radial, so on open ground scan order is range order; but a trunk
// beside the fan, seen in scan order after ground 18 m away, would otherwise be compared with that far ground
// (a tiny slope) and the trunk would creep in. By range, it is compared with the ground at its own distance.
//
// Lines: cloud.line when present (the lines must be radial profiles, like the turntable LMS200's vertical
// fans), pseudo scan lines otherwise: azimuth bins of pseudo_line_bin_deg around the sensor. Points with
// line < 0 go to pseudo lines. Cost: O(n log n) (a counting sort into lines, one sort per line, one pass),
// single-threaded, no shared state.

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam {

/// Every knob of classifyGround. The defaults are what the pipeline and `tilam ground` use, the same for the
/// simulated LMS200 scans (slopes up to about 20 deg, grass) and for KITTI's HDL-64 (roads, curbs); the
/// measurements behind them are in docs/method.md §Deviations.
struct GroundFilterSettings {
  /// Eq. 4: height band around the last accepted ground point g (see the file comment), metres. It bounds what
  /// a jump can reach: a crown, a car roof or a wall top seen beyond the ground in front of it lies more than
  /// this above the band. 0.3 m passes a curb (0.15 m) and grass; more lets car roofs and crowns in.
  double limit_dz_m = 0.3;
  /// Eq. 5: largest rise over run |z_i - z_r| / run (0.5 = 27 deg). Above the steepest simulated terrain
  /// (about 20 deg = 0.36) plus grass over min_run_m, far below a trunk, a wall or a car side.
  double limit_slope = 0.5;
  /// Shortest run of the slope test, metres: 0.1 m keeps the foot of a trunk or wall that passes as ground
  /// below 5 cm (limit_slope * min_run_m); a longer run lets more of every trunk and car side in.
  double min_run_m = 0.1;
  /// Baseline of the ground gradient carried across gaps by eq. 4, metres: long enough that ring-to-ring height
  /// offsets of a LiDAR (2-3 cm) change it by under 0.01, short enough that a line has that much ground before
  /// its first occlusion.
  double gradient_run_m = 4.0;
  /// Azimuth width of one pseudo scan line, degrees. A thin wedge is (nearly) one radial profile: 1 deg is 9 cm
  /// wide at 5 m and 0.9 m at 50 m.
  double pseudo_line_bin_deg = 1.0;
  /// false: ignore cloud.line and always build pseudo scan lines (for clouds whose lines are not radial
  /// profiles, e.g. the rings of a spinning multi-beam LiDAR).
  bool use_scan_lines = true;

  /// Ok, or an Error naming the first bad field.
  [[nodiscard]] Status validate() const;
};

/// Labels every point of `cloud` (in a gravity-aligned frame W: z up) as Ground or NonGround, in input order.
/// sensor_W: the sensor origin in that frame (pseudo scan lines are built around it); ground_seed_W: a point
/// known to lie on the ground under the sensor (a robot: the base origin; a car LiDAR: the sensor origin minus
/// its mounting height), the first "last accepted ground point" of every line.
/// Errors: invalid settings, a cloud that fails PointCloud::validate() (e.g. a non-finite point, named by
/// index), a non-finite sensor or seed. An empty cloud gives an empty vector. Points more than 100 km from the
/// sensor along an axis (finite but absurd, e.g. a corrupt record) are NonGround and do not enter a line.
/// Thread-safe.
Result<std::vector<PointLabel>> classifyGround(const PointCloud& cloud, const Eigen::Vector3d& sensor_W,
                                               const Eigen::Vector3d& ground_seed_W,
                                               const GroundFilterSettings& settings = {});

/// classifyGround for a cloud in its sensor frame S with z up (e.g. a KITTI Velodyne scan, whose HDL-64 is
/// 1.73 m above the road): the sensor at the origin, the seed sensor_height_m below it.
/// Errors: those of classifyGround, and a non-finite or negative sensor_height_m.
Result<std::vector<PointLabel>> classifyGroundInSensorFrame(const PointCloud& cloud_S, double sensor_height_m,
                                                            const GroundFilterSettings& settings = {});

/// The height of the sensor above the ground, estimated from a cloud in the sensor frame S with z up: the
/// densest 0.1 m layer of z among the points below the sensor within 3-25 m horizontally (on roads and open
/// terrain the ground is by far the most populated layer there), refined to the median z of that layer's
/// points. Returns minus that z, metres. An Error when no point lies in that annulus and 0-25 m below the
/// sensor (points outside it, however absurd, are ignored).
/// Fails (returns a wrong height) where the ground is not the most populated layer, e.g. under dense canopy.
Result<double> estimateSensorHeight(const PointCloud& cloud_S);

/// Confusion counts and quality of a ground classification. Ground is the positive class.
struct GroundScore {
  std::size_t true_positive = 0;   ///< predicted Ground, truly Ground
  std::size_t false_positive = 0;  ///< predicted Ground, truly NonGround
  std::size_t false_negative = 0;  ///< predicted not Ground, truly Ground
  std::size_t true_negative = 0;   ///< predicted not Ground, truly NonGround
  std::size_t scored = 0;          ///< points whose truth is not Unknown (the sum of the four counts)
  double precision = 0.0;          ///< tp / (tp + fp); 1 when nothing was predicted Ground
  double recall = 0.0;             ///< tp / (tp + fn); 1 when nothing is truly Ground
  double f1 = 0.0;                 ///< harmonic mean of precision and recall (0 when both are 0)
};

/// Scores `predicted` against `truth` point by point. Points whose truth is Unknown are not scored; a
/// predicted Unknown counts as "not Ground". Throws std::invalid_argument when the sizes differ.
GroundScore scoreGround(const std::vector<PointLabel>& predicted, const std::vector<PointLabel>& truth);

}  // namespace tilam
