#pragma once
// Raw turntable scans and their conversion to points (paper eq. 1-3, docs/method.md §Scan geometry).

#include <cstdint>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

namespace tilam {

/// Which reading of the paper's scan geometry a session uses. In both, z_L = R sin(gamma) (eq. 1).
enum class ScanAngleConvention {
  /// Eq. 2-3 as printed: y_L = R cos(gamma) cos(phi), x_L = R cos(gamma) sin(phi); phi = 0 scans along +y_L.
  PaperEquations,
  /// The paper's text: phi = 0 scans along +x_L and phi = 180 deg along -x_L:
  /// x_L = R cos(gamma) cos(phi), y_L = R cos(gamma) sin(phi).
  PaperText,
};

/// Stable names used in session files: "paper-equations", "paper-text".
std::string_view toString(ScanAngleConvention convention);
/// Parses the names of toString; an Error naming the accepted values otherwise.
Result<ScanAngleConvention> scanAngleConventionFromString(std::string_view name);

/// One laser return.
struct RawMeasurement {
  double range_m = 0.0;        ///< R: distance from the mirror centre
  double beam_rad = 0.0;       ///< gamma: angle between the beam and the x_L-y_L plane
  double turntable_rad = 0.0;  ///< phi: turntable angle
  float intensity = 0.0f;      ///< reflectivity, sensor units
  std::int32_t line = 0;       ///< scan line index (turntable step), in scan order
};

/// A 3D scan as measured: returns in scan order (line by line, beams in fan order within a line).
/// Beams without a return are not stored.
struct RawScan {
  ScanAngleConvention convention = ScanAngleConvention::PaperEquations;
  std::vector<RawMeasurement> measurements;
};

/// Eq. 1-3: the point in the laser frame for one measurement.
Eigen::Vector3d laserPointFromRaw(double range_m, double beam_rad, double turntable_rad,
                                  ScanAngleConvention convention);

/// The scan as points in the laser frame L, in scan order, with intensity and line attributes.
PointCloud laserPointsFromRaw(const RawScan& scan);

}  // namespace tilam
