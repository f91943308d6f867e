#pragma once
// A level-of-detail octree over a point cloud, and the choice of its nodes for a camera under a point budget
// (pure: no Qt, no VTK; SceneView turns each node into one VTK actor).
//
// Each node keeps a spatially even subsample of the points that reach it: at most one point per cell of a
// grid of `grid_cells`^3 cells over the node's cube (its spacing is the cube's edge / grid_cells); the other
// points go on to the eight children, whose grids are twice as fine. A node with few points keeps them all
// (a leaf). Drawing a node and its ancestors gives the cloud at that node's spacing; drawing every node gives
// the whole cloud, each point exactly once.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/result.h"

namespace tilam::inspector {

struct OctreeSettings {
  int grid_cells = 128;                   ///< cells per axis of a node's spacing grid
  std::size_t max_leaf_points = 20'000;   ///< a node reached by at most this many points keeps them all
  int max_depth = 16;                     ///< a node at this depth keeps all its points (duplicates)
  [[nodiscard]] Status validate() const;  ///< names the bad field
};

struct OctreeNode {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();                 ///< the cube's lowest corner, the points' frame
  double size_m = 0.0;                                          ///< the cube's edge
  double spacing_m = 0.0;                                       ///< size_m / grid_cells: the subsample's cell edge
  int depth = 0;                                                ///< 0 at the root
  int parent = -1;                                              ///< node index; -1 for the root
  std::array<int, 8> children{-1, -1, -1, -1, -1, -1, -1, -1};  ///< node indices, -1 where empty
  std::vector<std::uint32_t> indices;                           ///< the node's points, indices into the input
  Eigen::Vector3d center() const { return lo + Eigen::Vector3d::Constant(0.5 * size_m); }
  double radius_m() const { return 0.8660254037844386 * size_m; }  ///< the cube's circumscribed sphere
};

/// The octree of one point set; nodes()[0] is the root (absent for an empty input).
class PointOctree {
 public:
  PointOctree() = default;
  /// Builds the tree over `points` (at most 2^32 - 1). Throws std::invalid_argument for bad settings.
  /// Thread-safe (reads only its arguments); uses two threads below the root. About 3 s for 10 M points on
  /// this 2-core machine.
  static PointOctree build(const std::vector<Eigen::Vector3d>& points, const OctreeSettings& settings = {});
  const std::vector<OctreeNode>& nodes() const { return nodes_; }
  std::size_t numPoints() const { return num_points_; }

 private:
  std::vector<OctreeNode> nodes_;
  std::size_t num_points_ = 0;
};

/// A perspective (or parallel) camera in the octree's frame.
struct OctreeCamera {
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
  /// The frustum's planes (a, b, c, d): a point p is inside when a p.x + b p.y + c p.z + d >= 0 for all six.
  /// An all-zero plane (the default) culls nothing.
  std::array<Eigen::Vector4d, 6> planes = {Eigen::Vector4d::Zero(), Eigen::Vector4d::Zero(), Eigen::Vector4d::Zero(),
                                           Eigen::Vector4d::Zero(), Eigen::Vector4d::Zero(), Eigen::Vector4d::Zero()};
  double view_angle_deg = 30.0;   ///< vertical field of view (perspective)
  int viewport_height_px = 800;   ///< pixels the view angle spans
  bool parallel = false;          ///< parallel projection: `parallel_scale_m` is half the view's height
  double parallel_scale_m = 1.0;  ///< world metres of half the viewport height
};

struct OctreeSelectionSettings {
  std::size_t budget_points = 3'000'000;  ///< at most this many points in the selected nodes
  /// A node's children are visited only while its spacing projects to at least this many pixels: a finer
  /// subsample would only repaint pixels that are painted already.
  double min_spacing_px = 0.7;
};

/// The screen size of a node in pixels: its bounding sphere's radius projected at its centre's distance.
double projectedSizePx(const OctreeNode& node, const OctreeCamera& camera);

/// The nodes to draw for `camera`: from the root, largest projected size first (Potree's order), nodes wholly
/// outside the frustum skipped, until the next node would exceed the budget. Every selected node's parent is
/// selected. Returns node indices in the order chosen (coarse first).
std::vector<int> selectOctreeNodes(const PointOctree& tree, const OctreeCamera& camera,
                                   const OctreeSelectionSettings& settings);

}  // namespace tilam::inspector
