#include "tilam/inspector/point_octree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

namespace tilam::inspector {

Status OctreeSettings::validate() const {
  if (grid_cells < 2 || grid_cells > 1024) return Error("OctreeSettings.grid_cells: must be in 2..1024");
  if (max_leaf_points < 1) return Error("OctreeSettings.max_leaf_points: must be at least 1");
  if (max_depth < 0 || max_depth > 30) return Error("OctreeSettings.max_depth: must be in 0..30");
  return Status::ok();
}

namespace {

// Keeps one point of `candidates` per cell of `node`'s grid in node.indices (the first in input order) and
// returns the others by the octant they fall in. `stamp` marks the cells taken: stamp[cell] == mark.
std::array<std::vector<std::uint32_t>, 8> splitNode(const std::vector<Eigen::Vector3d>& points, int g, OctreeNode& node,
                                                    const std::vector<std::uint32_t>& candidates,
                                                    std::vector<std::uint32_t>& stamp, std::uint32_t mark) {
  std::array<std::vector<std::uint32_t>, 8> rest;
  const double inv_cell = 1.0 / node.spacing_m;
  for (const std::uint32_t i : candidates) {
    int c[3];
    for (int k = 0; k < 3; ++k)
      c[k] = std::clamp(static_cast<int>(std::floor((points[i][k] - node.lo[k]) * inv_cell)), 0, g - 1);
    const std::size_t key = (static_cast<std::size_t>(c[0]) * g + c[1]) * g + c[2];
    if (stamp[key] != mark) {
      stamp[key] = mark;
      node.indices.push_back(i);
    } else {
      // The octant by the same cell coordinates, so a child's cube holds exactly the cells it inherits.
      const int octant = (c[0] >= g / 2 ? 1 : 0) | (c[1] >= g / 2 ? 2 : 0) | (c[2] >= g / 2 ? 4 : 0);
      rest[static_cast<std::size_t>(octant)].push_back(i);
    }
  }
  return rest;
}

OctreeNode childOf(const OctreeNode& node, int octant, int parent_id) {
  OctreeNode child;
  child.size_m = 0.5 * node.size_m;
  child.lo = node.lo + child.size_m * Eigen::Vector3d(octant & 1 ? 1 : 0, octant & 2 ? 1 : 0, octant & 4 ? 1 : 0);
  child.depth = node.depth + 1;
  child.parent = parent_id;
  return child;
}

// The subtree under `root` (node 0 of the result; parent and child ids local to the result).
std::vector<OctreeNode> buildSubtree(const std::vector<Eigen::Vector3d>& points, const OctreeSettings& settings,
                                     OctreeNode root, std::vector<std::uint32_t> candidates) {
  const int g = settings.grid_cells;
  std::vector<std::uint32_t> stamp(static_cast<std::size_t>(g) * g * g, 0);
  std::vector<OctreeNode> nodes;
  root.parent = -1;
  nodes.push_back(std::move(root));
  std::vector<std::pair<int, std::vector<std::uint32_t>>> work;
  work.emplace_back(0, std::move(candidates));
  while (!work.empty()) {
    auto [id, mine] = std::move(work.back());
    work.pop_back();
    OctreeNode& node = nodes[static_cast<std::size_t>(id)];
    node.spacing_m = node.size_m / g;
    if (mine.size() <= settings.max_leaf_points || node.depth >= settings.max_depth) {
      node.indices = std::move(mine);
      continue;
    }
    std::array<std::vector<std::uint32_t>, 8> rest =
        splitNode(points, g, node, mine, stamp, static_cast<std::uint32_t>(id) + 1);
    mine = {};
    for (int o = 0; o < 8; ++o) {
      if (rest[static_cast<std::size_t>(o)].empty()) continue;
      const int child_id = static_cast<int>(nodes.size());
      nodes.push_back(childOf(nodes[static_cast<std::size_t>(id)], o, id));
      nodes[static_cast<std::size_t>(id)].children[static_cast<std::size_t>(o)] = child_id;
      work.emplace_back(child_id, std::move(rest[static_cast<std::size_t>(o)]));
    }
  }
  return nodes;
}

}  // namespace

PointOctree PointOctree::build(const std::vector<Eigen::Vector3d>& points, const OctreeSettings& settings) {
  if (Status s = settings.validate(); !s) throw std::invalid_argument(s.message());
  if (points.size() >= std::numeric_limits<std::uint32_t>::max())
    throw std::invalid_argument("PointOctree::build: more than 2^32 - 1 points");
  PointOctree tree;
  tree.num_points_ = points.size();
  if (points.empty()) return tree;

  Eigen::Vector3d lo = points.front(), hi = points.front();
  for (const Eigen::Vector3d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  // A cube a little larger than the bounds, so that the highest points fall inside the last cell.
  const double extent = std::max((hi - lo).maxCoeff(), 1e-6);
  OctreeNode root;
  root.lo = lo - Eigen::Vector3d::Constant(1e-6 * extent);
  root.size_m = extent * (1.0 + 2e-6);
  root.spacing_m = root.size_m / settings.grid_cells;
  std::vector<std::uint32_t> all(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
  if (all.size() <= settings.max_leaf_points || settings.max_depth == 0) {
    tree.nodes_ = buildSubtree(points, settings, std::move(root), std::move(all));
    return tree;
  }
  // The root here, then its children's subtrees on two threads (each subtree is independent), joined in
  // octant order: the tree is the same as one thread would build.
  const int g = settings.grid_cells;
  std::array<std::vector<std::uint32_t>, 8> rest;
  {
    std::vector<std::uint32_t> stamp(static_cast<std::size_t>(g) * g * g, 0);
    rest = splitNode(points, g, root, all, stamp, 1);
  }
  all = {};
  std::array<std::vector<OctreeNode>, 8> subtrees;
  std::array<std::size_t, 2> load{0, 0};
  std::array<std::vector<int>, 2> share;
  for (int o = 0; o < 8; ++o) {
    if (rest[static_cast<std::size_t>(o)].empty()) continue;
    const std::size_t t = load[0] <= load[1] ? 0 : 1;
    load[t] += rest[static_cast<std::size_t>(o)].size();
    share[t].push_back(o);
  }
  const auto run = [&](std::size_t t) {
    for (const int o : share[t])
      subtrees[static_cast<std::size_t>(o)] =
          buildSubtree(points, settings, childOf(root, o, 0), std::move(rest[static_cast<std::size_t>(o)]));
  };
  std::thread helper(run, 1);
  run(0);
  helper.join();
  tree.nodes_.push_back(std::move(root));
  for (int o = 0; o < 8; ++o) {
    std::vector<OctreeNode>& sub = subtrees[static_cast<std::size_t>(o)];
    if (sub.empty()) continue;
    const int offset = static_cast<int>(tree.nodes_.size());
    tree.nodes_[0].children[static_cast<std::size_t>(o)] = offset;
    for (OctreeNode& node : sub) {
      node.parent = node.parent < 0 ? 0 : node.parent + offset;
      for (int& child : node.children)
        if (child >= 0) child += offset;
      tree.nodes_.push_back(std::move(node));
    }
  }
  return tree;
}

namespace {

// Whether the cube is wholly outside one of the planes: its corner farthest along the plane's normal is out.
bool outsideFrustum(const OctreeNode& node, const OctreeCamera& camera) {
  for (const Eigen::Vector4d& plane : camera.planes) {
    if (plane.head<3>().squaredNorm() == 0.0) continue;
    Eigen::Vector3d corner = node.lo;
    for (int k = 0; k < 3; ++k)
      if (plane[k] > 0.0) corner[k] += node.size_m;
    if (plane.head<3>().dot(corner) + plane[3] < 0.0) return true;
  }
  return false;
}

// Pixels per metre at distance `distance_m` from the eye.
double pixelsPerMetre(const OctreeCamera& camera, double distance_m) {
  const double half_px = 0.5 * camera.viewport_height_px;
  if (camera.parallel) return half_px / std::max(camera.parallel_scale_m, 1e-12);
  const double tan_half = std::tan(0.5 * camera.view_angle_deg * 3.14159265358979323846 / 180.0);
  return half_px / (std::max(distance_m, 1e-9) * tan_half);
}

}  // namespace

double projectedSizePx(const OctreeNode& node, const OctreeCamera& camera) {
  const double distance = (node.center() - camera.eye).norm();
  // Inside the sphere the node fills the view.
  if (!camera.parallel && distance <= node.radius_m()) return std::numeric_limits<double>::infinity();
  return node.radius_m() * pixelsPerMetre(camera, distance);
}

std::vector<int> selectOctreeNodes(const PointOctree& tree, const OctreeCamera& camera,
                                   const OctreeSelectionSettings& settings) {
  std::vector<int> selected;
  if (tree.nodes().empty()) return selected;
  using Entry = std::pair<double, int>;  // projected size, node
  std::priority_queue<Entry> queue;
  const auto visit = [&](int id) {
    const OctreeNode& node = tree.nodes()[static_cast<std::size_t>(id)];
    if (!outsideFrustum(node, camera)) queue.emplace(projectedSizePx(node, camera), id);
  };
  visit(0);
  std::size_t points = 0;
  while (!queue.empty()) {
    const int id = queue.top().second;
    queue.pop();
    const OctreeNode& node = tree.nodes()[static_cast<std::size_t>(id)];
    if (points + node.indices.size() > settings.budget_points) break;
    points += node.indices.size();
    selected.push_back(id);
    const double distance = (node.center() - camera.eye).norm();
    // The spacing at the node's nearest distance: a near node is refined while any part of it needs it.
    const double near = std::max(distance - node.radius_m(), 0.0);
    if (node.spacing_m * pixelsPerMetre(camera, near) < settings.min_spacing_px) continue;
    for (int child : node.children)
      if (child >= 0) visit(child);
  }
  return selected;
}

}  // namespace tilam::inspector
