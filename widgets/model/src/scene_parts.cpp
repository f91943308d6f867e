#include "scene_parts.h"

#include <algorithm>
#include <utility>

namespace tilam::inspector::parts {

std::vector<Scene> single(Scene scene) {
  std::vector<Scene> out;
  out.push_back(std::move(scene));
  return out;
}

std::string methodName(LocalizationMethod method) {
  switch (method) {
    case LocalizationMethod::Tilam:
      return "TILAM";
    case LocalizationMethod::IcpSlam:
      return "ICP-SLAM";
    case LocalizationMethod::Odometry:
      return "odometry";
  }
  return "?";
}

Rgb methodColor(LocalizationMethod method) {
  switch (method) {
    case LocalizationMethod::Tilam:
      return palette::kTilam;
    case LocalizationMethod::IcpSlam:
      return palette::kIcpSlam;
    case LocalizationMethod::Odometry:
      return palette::kOdometry;
  }
  return palette::kUnknown;
}

std::vector<Eigen::Vector3d> pathPoints(const Trajectory& trajectory, double step_m) {
  std::vector<Eigen::Vector3d> out;
  for (const StampedPose& p : trajectory) {
    const Eigen::Vector3d x = p.T_W_B.translation();
    if (out.empty() || (x - out.back()).norm() >= step_m) out.push_back(x);
  }
  if (!trajectory.empty() && out.back() != trajectory.back().T_W_B.translation())
    out.push_back(trajectory.back().T_W_B.translation());
  return out;
}

PointCloud withLabel(const PointCloud& cloud, PointLabel wanted) {
  PointCloud out;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.label[i] != wanted) continue;
    out.points.push_back(cloud.points[i]);
    if (cloud.hasIntensity()) out.intensity.push_back(cloud.intensity[i]);
    if (cloud.hasLine()) out.line.push_back(cloud.line[i]);
    out.label.push_back(wanted);
  }
  return out;
}

std::size_t countLabel(const std::vector<PointLabel>& labels, PointLabel wanted) {
  return static_cast<std::size_t>(std::count(labels.begin(), labels.end(), wanted));
}

std::string thousands(std::size_t n) {
  std::string digits = std::to_string(n), out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

PolylineLayer trajectoryLayer(LocalizationMethod method, const Trajectory& trajectory, const std::string& legend) {
  PolylineLayer line;
  line.name = std::string("trajectory ") + toString(method);
  line.legend = legend;
  line.points = pathPoints(trajectory);
  line.color = methodColor(method);
  line.dashed = method != LocalizationMethod::Tilam;
  return line;
}

MarkerLayer markerLayer(const std::vector<Marker>& markers) {
  MarkerLayer layer;
  layer.name = "markers";
  layer.legend = "ground-truth markers";
  for (const Marker& m : markers) layer.points.push_back(m.position_W);
  return layer;
}

SurfaceLayer surfaceOf(const TerrainMesh& mesh) {
  SurfaceLayer layer;
  layer.vertices = mesh.vertices_W;
  layer.triangles = mesh.triangles;
  layer.values = mesh.slope_deg;
  return layer;
}

}  // namespace tilam::inspector::parts
