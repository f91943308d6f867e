#include "tilam/core/point_cloud.h"

#include <string>

namespace tilam {

void PointCloud::reserve(std::size_t n) {
  points.reserve(n);
  if (hasIntensity()) intensity.reserve(n);
  if (hasLine()) line.reserve(n);
  if (hasLabel()) label.reserve(n);
}

Status PointCloud::validate() const {
  const auto check = [&](std::size_t n, const char* name) -> Status {
    if (n != 0 && n != points.size())
      return Error(std::string("point cloud: attribute '") + name + "' has " + std::to_string(n) + " values for " +
                   std::to_string(points.size()) + " points");
    return Status::ok();
  };
  if (auto s = check(intensity.size(), "intensity"); !s) return s;
  if (auto s = check(line.size(), "line"); !s) return s;
  if (auto s = check(label.size(), "label"); !s) return s;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      return Error("point cloud: point " + std::to_string(i) + " has a non-finite coordinate");
  }
  return Status::ok();
}

}  // namespace tilam
