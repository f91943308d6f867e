#pragma once
// The pieces the scene builders share (scenes.cpp for files and runs, live_model.cpp for the live stream).
// Internal to tilam::inspector.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/point_cloud.h"
#include "tilam/core/terrain/terrain_mesh.h"
#include "tilam/core/trajectory.h"
#include "tilam/inspector/scene.h"

namespace tilam::inspector::parts {

/// One scene as a vector, moved in: `std::vector<Scene>{scene}` would copy it (an initializer list holds
/// copies), and a map scene holds the whole cloud.
std::vector<Scene> single(Scene scene);
std::string methodName(LocalizationMethod method);  ///< "TILAM", "ICP-SLAM", "odometry"
Rgb methodColor(LocalizationMethod method);
/// Trajectory positions at least `step_m` apart (and the last one).
std::vector<Eigen::Vector3d> pathPoints(const Trajectory& trajectory, double step_m = 0.05);
/// The points of `cloud` labelled `wanted` (cloud must have labels).
PointCloud withLabel(const PointCloud& cloud, PointLabel wanted);
std::size_t countLabel(const std::vector<PointLabel>& labels, PointLabel wanted);
/// 1234567 -> "1,234,567".
std::string thousands(std::size_t n);
PolylineLayer trajectoryLayer(LocalizationMethod method, const Trajectory& trajectory, const std::string& legend);
MarkerLayer markerLayer(const std::vector<Marker>& markers);
/// The terrain model as a surface coloured by slope (core's terrainMesh, shared with tilam-robot's stream).
SurfaceLayer surfaceOf(const TerrainMesh& mesh);

}  // namespace tilam::inspector::parts
