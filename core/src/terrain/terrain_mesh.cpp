#include "tilam/core/terrain/terrain_mesh.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tilam/core/rotation.h"

namespace tilam {

TerrainMesh terrainMesh(const SurfaceTerrainModel& model) {
  const SurfaceTerrainGrid& grid = model.grid();
  const std::vector<double> slopes = model.nodeSlopesDeg();
  TerrainMesh mesh;
  mesh.vertices_W.reserve(grid.size());
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const Eigen::Vector2d xy = grid.nodePosition(i, j);
      mesh.vertices_W.emplace_back(xy.x(), xy.y(), grid.height_m[grid.index(i, j)]);
      mesh.slope_deg.push_back(slopes[grid.index(i, j)]);
    }
  }
  const auto covered = [&](int i, int j) { return grid.state[grid.index(i, j)] != TerrainNodeState::Uncovered; };
  for (int j = 0; j + 1 < grid.ny; ++j) {
    for (int i = 0; i + 1 < grid.nx; ++i) {
      if (!covered(i, j) || !covered(i + 1, j) || !covered(i, j + 1) || !covered(i + 1, j + 1)) continue;
      const int a = static_cast<int>(grid.index(i, j)), b = static_cast<int>(grid.index(i + 1, j));
      const int c = static_cast<int>(grid.index(i + 1, j + 1)), d = static_cast<int>(grid.index(i, j + 1));
      mesh.triangles.push_back({a, b, c});
      mesh.triangles.push_back({a, c, d});
    }
  }
  return mesh;
}

TerrainMesh terrainMesh(const PaperTerrainModel& model) {
  TerrainMesh mesh;
  for (const PaperTriangle& t : model.triangles()) {
    const Eigen::Vector3d n = (t.A_W - t.B_W).cross(t.C_W - t.B_W);
    const double slope_deg = n.norm() > 0.0 ? std::acos(std::min(1.0, std::abs(n.z()) / n.norm())) * kRadToDeg : 0.0;
    const int base = static_cast<int>(mesh.vertices_W.size());
    for (const Eigen::Vector3d* v : {&t.A_W, &t.B_W, &t.C_W}) {
      mesh.vertices_W.push_back(*v);
      mesh.slope_deg.push_back(slope_deg);
    }
    mesh.triangles.push_back({base, base + 1, base + 2});
  }
  return mesh;
}

std::vector<double> meshVertexSlopesDeg(const std::vector<Eigen::Vector3d>& vertices,
                                        const std::vector<std::array<int, 3>>& triangles) {
  std::vector<Eigen::Vector3d> normal_sum(vertices.size(), Eigen::Vector3d::Zero());
  for (const std::array<int, 3>& t : triangles) {
    for (int i : t)
      if (i < 0 || static_cast<std::size_t>(i) >= vertices.size())
        throw std::out_of_range("meshVertexSlopesDeg: triangle index " + std::to_string(i) + " of " +
                                std::to_string(vertices.size()) + " vertices");
    // The cross product's length is twice the area: the sum is area-weighted. Orient each upwards first, so
    // triangles wound either way add up instead of cancelling.
    Eigen::Vector3d n = (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
    if (n.z() < 0.0) n = -n;
    for (int i : t) normal_sum[i] += n;
  }
  std::vector<double> slopes(vertices.size(), 0.0);
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    const double norm = normal_sum[v].norm();
    if (norm > 0.0) slopes[v] = std::acos(std::min(1.0, std::abs(normal_sum[v].z()) / norm)) * kRadToDeg;
  }
  return slopes;
}

}  // namespace tilam
