#include "tilam/core/scan.h"

#include <cmath>
#include <string>

namespace tilam {

std::string_view toString(ScanAngleConvention convention) {
  switch (convention) {
    case ScanAngleConvention::PaperEquations:
      return "paper-equations";
    case ScanAngleConvention::PaperText:
      return "paper-text";
  }
  throw std::invalid_argument("toString: unknown ScanAngleConvention");
}

Result<ScanAngleConvention> scanAngleConventionFromString(std::string_view name) {
  if (name == "paper-equations") return ScanAngleConvention::PaperEquations;
  if (name == "paper-text") return ScanAngleConvention::PaperText;
  return Error("unknown scan angle convention '" + std::string(name) + "', expected 'paper-equations' or 'paper-text'");
}

Eigen::Vector3d laserPointFromRaw(double range_m, double beam_rad, double turntable_rad,
                                  ScanAngleConvention convention) {
  const double horizontal = range_m * std::cos(beam_rad);
  const double z = range_m * std::sin(beam_rad);  // eq. 1
  const double c = std::cos(turntable_rad), s = std::sin(turntable_rad);
  switch (convention) {
    case ScanAngleConvention::PaperEquations:
      return {horizontal * s, horizontal * c, z};  // eq. 3 (x_L), eq. 2 (y_L)
    case ScanAngleConvention::PaperText:
      return {horizontal * c, horizontal * s, z};
  }
  throw std::invalid_argument("laserPointFromRaw: unknown ScanAngleConvention");
}

PointCloud laserPointsFromRaw(const RawScan& scan) {
  PointCloud cloud;
  const std::size_t n = scan.measurements.size();
  cloud.points.reserve(n);
  cloud.intensity.reserve(n);
  cloud.line.reserve(n);
  for (const RawMeasurement& m : scan.measurements) {
    cloud.points.push_back(laserPointFromRaw(m.range_m, m.beam_rad, m.turntable_rad, scan.convention));
    cloud.intensity.push_back(m.intensity);
    cloud.line.push_back(m.line);
  }
  return cloud;
}

}  // namespace tilam
