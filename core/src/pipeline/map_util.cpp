#include "map_util.h"

#include "tilam/core/registration/voxel_grid.h"

namespace tilam::core_detail {

PointCloud selectLabel(const PointCloud& cloud, const std::vector<PointLabel>& labels, PointLabel wanted,
                       bool keep_line_label) {
  PointCloud out;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (labels[i] != wanted) continue;
    out.points.push_back(cloud.points[i]);
    if (cloud.hasIntensity()) out.intensity.push_back(cloud.intensity[i]);
    if (keep_line_label && cloud.hasLine()) out.line.push_back(cloud.line[i]);
    if (keep_line_label && cloud.hasLabel()) out.label.push_back(cloud.label[i]);
  }
  return out;
}

void appendToMap(PointCloud& map, const PointCloud& scan_W, const std::vector<PointLabel>& labels, int scan_index) {
  const bool intensity = scan_W.hasIntensity() && (map.empty() || map.hasIntensity());
  for (std::size_t i = 0; i < scan_W.size(); ++i) {
    map.points.push_back(scan_W.points[i]);
    if (intensity) map.intensity.push_back(scan_W.intensity[i]);
    map.line.push_back(scan_index);
    map.label.push_back(labels[i]);
  }
  if (!intensity) map.intensity.clear();
}

PointCloud deduplicate(const PointCloud& map, double voxel_m) {
  PointCloud out;
  for (PointLabel label : {PointLabel::Ground, PointLabel::NonGround}) {
    PointCloud part;
    for (std::size_t i = 0; i < map.size(); ++i) {
      if (map.label[i] != label) continue;
      part.points.push_back(map.points[i]);
      if (map.hasIntensity()) part.intensity.push_back(map.intensity[i]);
      part.line.push_back(map.line[i]);
      part.label.push_back(label);
    }
    if (part.empty()) continue;
    const PointCloud reduced = voxelDownsample(part, voxel_m);
    out.points.insert(out.points.end(), reduced.points.begin(), reduced.points.end());
    out.intensity.insert(out.intensity.end(), reduced.intensity.begin(), reduced.intensity.end());
    out.line.insert(out.line.end(), reduced.line.begin(), reduced.line.end());
    out.label.insert(out.label.end(), reduced.label.begin(), reduced.label.end());
  }
  return out;
}

}  // namespace tilam::core_detail
