#pragma once
// A terrain model as a triangle mesh with the slope at each vertex: what the inspector draws and the robot streams.

#include <array>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/terrain/paper_terrain_model.h"
#include "tilam/core/terrain/surface_terrain_model.h"

namespace tilam {

struct TerrainMesh {
  std::vector<Eigen::Vector3d> vertices_W;    ///< metres, world frame
  std::vector<std::array<int, 3>> triangles;  ///< indices into vertices_W
  std::vector<double> slope_deg;              ///< per vertex: the ground's inclination there
};

/// The surface model's covered grid: a vertex per node (its fitted height and slope), two triangles per cell whose
/// four nodes are covered.
TerrainMesh terrainMesh(const SurfaceTerrainModel& model);
/// The paper model's robot triangles along the path, each coloured by its own slope (vertices not shared).
TerrainMesh terrainMesh(const PaperTerrainModel& model);

/// The inclination (degrees from horizontal) of a triangle mesh at each vertex, from the mesh alone: the angle of
/// the area-weighted sum of the normals of the triangles that share the vertex (0 for a vertex in none). For a
/// mesh whose slopes were not sent with it (a foxglove.SceneUpdate carries colours, not slopes). Throws
/// std::out_of_range for a triangle index outside `vertices`.
std::vector<double> meshVertexSlopesDeg(const std::vector<Eigen::Vector3d>& vertices,
                                        const std::vector<std::array<int, 3>>& triangles);

}  // namespace tilam
