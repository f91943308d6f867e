// The ground split of a cloud file: scan or map method, chosen or detected (ground_split.h).
#include "tilam/core/ground/ground_split.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <sstream>
#include <utility>

#include "../settings_check.h"
#include "fast_angle.h"

namespace tilam {

const char* toString(CloudKind kind) { return kind == CloudKind::Map ? "map" : "scan"; }

const char* toString(GroundMethod method) {
  switch (method) {
    case GroundMethod::Scan:
      return "scan";
    case GroundMethod::Map:
      return "map";
    case GroundMethod::Auto:
      break;
  }
  return "auto";
}

std::optional<GroundMethod> groundMethodFromString(std::string_view name) {
  for (const GroundMethod m : {GroundMethod::Auto, GroundMethod::Scan, GroundMethod::Map})
    if (name == toString(m)) return m;
  return std::nullopt;
}

Status CloudKindSettings::validate() const {
  using core_detail::fieldError;
  using core_detail::isPositive;
  constexpr const char* kName = "cloud kind settings";
  if (!(std::isfinite(cell_deg) && cell_deg >= 0.1 && cell_deg <= 10.0))
    return Error(fieldError(kName, "cell_deg", cell_deg, "in [0.1, 10]"));
  if (!(std::isfinite(behind_ratio) && behind_ratio >= 1.0))
    return Error(fieldError(kName, "behind_ratio", behind_ratio, ">= 1"));
  if (!core_detail::isNonNegative(behind_margin_m))
    return Error(fieldError(kName, "behind_margin_m", behind_margin_m, ">= 0"));
  if (!(std::isfinite(max_behind_fraction) && max_behind_fraction >= 0.0 && max_behind_fraction < 1.0))
    return Error(fieldError(kName, "max_behind_fraction", max_behind_fraction, "in [0, 1)"));
  if (!isPositive(min_range_m)) return Error(fieldError(kName, "min_range_m", min_range_m, "> 0"));
  if (!(isPositive(max_range_m) && max_range_m > min_range_m && max_range_m <= 1e7))
    return Error(fieldError(kName, "max_range_m", max_range_m, "in (min_range_m, 1e7]"));
  if (max_points < 1000) return Error(fieldError(kName, "max_points", static_cast<double>(max_points), ">= 1000"));
  return Status::ok();
}

Result<CloudKindEvidence> detectCloudKind(const PointCloud& cloud, const CloudKindSettings& settings) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  if (auto s = cloud.validate(); !s) return s.error().withContext("cloud kind");
  const double cell_rad = settings.cell_deg * M_PI / 180.0;
  const auto num_azimuth = static_cast<std::size_t>(std::ceil(2.0 * M_PI / cell_rad));
  const auto num_elevation = static_cast<std::size_t>(std::ceil(M_PI / cell_rad)) + 1;
  // The direction cell of a point, or npos when it is not considered. Every conversion below is of an angle in
  // [0, 2 pi] (the range check first keeps the angles finite).
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  const auto cellOf = [&](const Eigen::Vector3d& p, double& range) {
    if (!(p.cwiseAbs().maxCoeff() <= settings.max_range_m)) return kNone;
    const double horizontal2 = p.x() * p.x() + p.y() * p.y();  // no overflow: |coordinates| <= 1e7
    const double horizontal = std::sqrt(horizontal2);
    range = std::sqrt(horizontal2 + p.z() * p.z());
    if (!(range >= settings.min_range_m && range <= settings.max_range_m)) return kNone;
    const auto a =
        std::min(num_azimuth - 1, static_cast<std::size_t>(core_detail::azimuthRad(p.y(), p.x()) / cell_rad));
    // azimuthRad(z, horizontal) - pi is the elevation in [-pi/2, pi/2]; minus pi/2 puts it in [0, pi].
    const double elevation = core_detail::azimuthRad(p.z(), horizontal) - M_PI_2;
    const auto e = std::min(num_elevation - 1, static_cast<std::size_t>(std::max(0.0, elevation) / cell_rad));
    return e * num_azimuth + a;
  };
  // Ranges as floats (1e-7 relative), the same value in both passes: a point is never behind itself.
  std::vector<float> nearest(num_azimuth * num_elevation, std::numeric_limits<float>::infinity());
  CloudKindEvidence evidence;
  // Each considered point's cell and range, for the second pass.
  std::vector<std::pair<std::uint32_t, float>> seen;
  const std::size_t stride = std::max<std::size_t>(1, (cloud.size() + settings.max_points - 1) / settings.max_points);
  seen.reserve(cloud.size() / stride + 1);
  for (std::size_t i = 0; i < cloud.size(); i += stride) {
    double range = 0.0;
    const std::size_t cell = cellOf(cloud.points[i], range);
    if (cell == kNone) continue;
    const auto r = static_cast<float>(range);  // <= 1e7 m
    nearest[cell] = std::min(nearest[cell], r);
    seen.emplace_back(static_cast<std::uint32_t>(cell), r);
  }
  evidence.considered = seen.size();
  // The nearer surface must cover the point's cell and its eight neighbours (azimuth wraps around): a point
  // beside a trunk's edge, with the trunk in its own cell but open background in the next, is not behind.
  std::vector<float> covering(nearest.size(), 0.0f);
  for (std::size_t e = 0; e < num_elevation; ++e) {
    for (std::size_t a = 0; a < num_azimuth; ++a) {
      float farthest = 0.0f;
      for (std::size_t de = (e == 0 ? 0 : e - 1); de <= std::min(num_elevation - 1, e + 1); ++de)
        for (std::size_t k = 0; k < 3; ++k)
          farthest = std::max(farthest, nearest[de * num_azimuth + (a + num_azimuth - 1 + k) % num_azimuth]);
      covering[e * num_azimuth + a] = farthest;
    }
  }
  std::size_t behind = 0;
  for (const auto& [cell, range] : seen)
    behind += static_cast<double>(range) >
              settings.behind_ratio * static_cast<double>(covering[cell]) + settings.behind_margin_m;
  evidence.behind_fraction =
      evidence.considered == 0 ? 1.0 : static_cast<double>(behind) / static_cast<double>(evidence.considered);
  evidence.kind = evidence.behind_fraction > settings.max_behind_fraction ? CloudKind::Map : CloudKind::Scan;
  return evidence;
}

Result<GroundSplit> splitGround(const PointCloud& cloud, const GroundSplitSettings& settings) {
  GroundSplit split;
  split.method = settings.method == GroundMethod::Map ? CloudKind::Map : CloudKind::Scan;
  if (settings.method == GroundMethod::Auto) {
    Result<CloudKindEvidence> evidence = detectCloudKind(cloud, settings.detector);
    if (!evidence) return evidence.error();
    split.method = evidence->kind;
    split.detected = *evidence;
  }
  if (split.method == CloudKind::Map) {
    Result<std::vector<PointLabel>> labels = classifyGroundInMap(cloud, settings.map);
    if (!labels) return labels.error();
    split.labels = std::move(*labels);
    return split;
  }
  split.sensor_height_estimated = !settings.sensor_height_m;
  if (settings.sensor_height_m) {
    split.sensor_height_m = *settings.sensor_height_m;
  } else {
    Result<double> height = estimateSensorHeight(cloud);
    if (!height) return height.error();
    split.sensor_height_m = *height;
  }
  Result<std::vector<PointLabel>> labels = classifyGroundInSensorFrame(cloud, split.sensor_height_m, settings.scan);
  if (!labels) return labels.error();
  split.labels = std::move(*labels);
  return split;
}

std::string describe(const GroundSplit& split) {
  std::ostringstream s;
  s << toString(split.method) << " method";
  if (split.method == CloudKind::Scan)
    s << ", sensor " << std::fixed << std::setprecision(2) << split.sensor_height_m << " m above the ground ("
      << (split.sensor_height_estimated ? "estimated" : "given") << ")";
  else
    s << " (no sensor origin)";
  if (split.detected)
    s << "; detected: " << std::fixed << std::setprecision(1) << 100.0 * split.detected->behind_fraction
      << " % of the points lie behind nearer ones seen from the origin";
  else
    s << "; chosen";
  return s.str();
}

}  // namespace tilam
