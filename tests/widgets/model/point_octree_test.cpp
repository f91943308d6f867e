// The level-of-detail octree and its node choice, against brute-force checks of their invariants.
#include "tilam/inspector/point_octree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace tilam::inspector {
namespace {

// A 100 m x 100 m gently waving ground with a denser patch near the origin, seeded.
std::vector<Eigen::Vector3d> terrain(std::size_t n) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 0; i < n; ++i) {
    const bool patch = i % 4 == 0;
    const double x = patch ? 10.0 * u(rng) : 100.0 * u(rng), y = patch ? 10.0 * u(rng) : 100.0 * u(rng);
    points.emplace_back(x, y, 0.5 * std::sin(0.1 * x) + 0.01 * u(rng));
  }
  return points;
}

OctreeSettings smallNodes() {
  OctreeSettings s;
  s.grid_cells = 16;
  s.max_leaf_points = 500;
  return s;
}

std::tuple<int, int, int> cellOf(const OctreeNode& node, const Eigen::Vector3d& p) {
  int c[3];
  for (int k = 0; k < 3; ++k) {
    const int g = static_cast<int>(std::lround(node.size_m / node.spacing_m));
    c[k] = std::clamp(static_cast<int>(std::floor((p[k] - node.lo[k]) / node.spacing_m)), 0, g - 1);
  }
  return {c[0], c[1], c[2]};
}

TEST(PointOctree, EveryPointIsInExactlyOneNodeInsideItsCube) {
  const std::vector<Eigen::Vector3d> points = terrain(60'000);
  const PointOctree tree = PointOctree::build(points, smallNodes());
  ASSERT_GT(tree.nodes().size(), 10u) << "the cloud is split";
  std::vector<int> owner(points.size(), -1);
  for (std::size_t n = 0; n < tree.nodes().size(); ++n) {
    const OctreeNode& node = tree.nodes()[n];
    for (const std::uint32_t i : node.indices) {
      ASSERT_EQ(owner[i], -1) << "point " << i << " is in two nodes";
      owner[i] = static_cast<int>(n);
      const Eigen::Vector3d hi = node.lo + Eigen::Vector3d::Constant(node.size_m);
      EXPECT_TRUE((points[i].array() >= node.lo.array()).all() && (points[i].array() <= hi.array()).all())
          << "point " << i << " outside node " << n;
    }
  }
  EXPECT_EQ(std::count(owner.begin(), owner.end(), -1), 0) << "every point is in a node";
}

// Potree's rule: an inner node keeps one point per cell of its grid, and a point passes to a child only when
// its cell in the parent's grid is taken already.
TEST(PointOctree, InnerNodesKeepOnePointPerCellAndChildrenOnlyFillTakenCells) {
  const std::vector<Eigen::Vector3d> points = terrain(60'000);
  const PointOctree tree = PointOctree::build(points, smallNodes());
  for (std::size_t n = 0; n < tree.nodes().size(); ++n) {
    const OctreeNode& node = tree.nodes()[n];
    const bool leaf = std::all_of(node.children.begin(), node.children.end(), [](int c) { return c < 0; });
    if (leaf) continue;
    std::set<std::tuple<int, int, int>> cells;
    for (const std::uint32_t i : node.indices)
      EXPECT_TRUE(cells.insert(cellOf(node, points[i])).second) << "node " << n << " keeps two in a cell";
    for (int child : node.children) {
      if (child < 0) continue;
      const OctreeNode& c = tree.nodes()[static_cast<std::size_t>(child)];
      EXPECT_EQ(c.parent, static_cast<int>(n));
      EXPECT_EQ(c.depth, node.depth + 1);
      EXPECT_DOUBLE_EQ(c.size_m, 0.5 * node.size_m);
      for (const std::uint32_t i : c.indices)
        EXPECT_TRUE(cells.count(cellOf(node, points[i]))) << "a child point in a cell its parent left empty";
    }
  }
}

TEST(PointOctree, SmallAndEmptyInputs) {
  EXPECT_TRUE(PointOctree::build({}).nodes().empty());
  const PointOctree one = PointOctree::build({Eigen::Vector3d(1, 2, 3)});
  ASSERT_EQ(one.nodes().size(), 1u);
  EXPECT_EQ(one.nodes()[0].indices.size(), 1u);
  // A thousand copies of one point: split until max_depth, never lost.
  OctreeSettings s = smallNodes();
  s.max_depth = 3;
  const PointOctree same = PointOctree::build(std::vector<Eigen::Vector3d>(1000, Eigen::Vector3d(5, 5, 5)), s);
  std::size_t total = 0;
  for (const OctreeNode& node : same.nodes()) total += node.indices.size();
  EXPECT_EQ(total, 1000u);
  s.grid_cells = 1;
  EXPECT_FALSE(s.validate());
  EXPECT_THROW(PointOctree::build({Eigen::Vector3d::Zero()}, s), std::invalid_argument);
}

// Looking along +x from `eye`: a square frustum of 40 degrees, near 0.1 m, far 100 km.
OctreeCamera cameraAlongX(const Eigen::Vector3d& eye, int height_px) {
  OctreeCamera cam;
  cam.eye = eye;
  cam.view_angle_deg = 40.0;
  cam.viewport_height_px = height_px;
  const double t = std::tan(20.0 * M_PI / 180.0);
  const Eigen::Vector3d f(1, 0, 0);
  // Side planes through the eye with inward normals; square view for simplicity.
  const std::array<Eigen::Vector3d, 4> normals = {Eigen::Vector3d(t, 1, 0), Eigen::Vector3d(t, -1, 0),
                                                  Eigen::Vector3d(t, 0, 1), Eigen::Vector3d(t, 0, -1)};
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d n = normals[static_cast<std::size_t>(k)].normalized();
    cam.planes[static_cast<std::size_t>(k)] = Eigen::Vector4d(n.x(), n.y(), n.z(), -n.dot(eye));
  }
  cam.planes[4] = Eigen::Vector4d(f.x(), f.y(), f.z(), -f.dot(eye) - 0.1);
  cam.planes[5] = Eigen::Vector4d(-f.x(), -f.y(), -f.z(), f.dot(eye) + 1e5);
  return cam;
}

TEST(OctreeSelection, RespectsTheBudgetAndKeepsEveryParent) {
  const std::vector<Eigen::Vector3d> points = terrain(60'000);
  const PointOctree tree = PointOctree::build(points, smallNodes());
  const OctreeCamera cam = cameraAlongX(Eigen::Vector3d(-20, 50, 10), 800);
  for (const std::size_t budget : {std::size_t{1000}, std::size_t{8000}, std::size_t{30'000}}) {
    OctreeSelectionSettings s;
    s.budget_points = budget;
    s.min_spacing_px = 0.0;
    const std::vector<int> chosen = selectOctreeNodes(tree, cam, s);
    std::size_t drawn = 0;
    const std::set<int> set(chosen.begin(), chosen.end());
    for (int id : chosen) {
      drawn += tree.nodes()[static_cast<std::size_t>(id)].indices.size();
      const int parent = tree.nodes()[static_cast<std::size_t>(id)].parent;
      EXPECT_TRUE(parent < 0 || set.count(parent)) << "node " << id << " without its parent";
    }
    EXPECT_LE(drawn, budget);
    EXPECT_GT(drawn, budget / 4) << "the budget is used";
  }
}

// Among nodes of one depth that were candidates (parent chosen, inside the frustum), a chosen one is never
// farther from the eye than one left out: equal radii, so the projected size orders by distance.
TEST(OctreeSelection, PrefersNearNodesAndSkipsThoseBehindTheEye) {
  const std::vector<Eigen::Vector3d> points = terrain(60'000);
  const PointOctree tree = PointOctree::build(points, smallNodes());
  const OctreeCamera cam = cameraAlongX(Eigen::Vector3d(30, 50, 5), 800);
  OctreeSelectionSettings s;
  s.budget_points = 12'000;
  s.min_spacing_px = 0.0;
  const std::vector<int> chosen = selectOctreeNodes(tree, cam, s);
  const std::set<int> set(chosen.begin(), chosen.end());
  ASSERT_FALSE(chosen.empty());
  for (int id : chosen) {
    const OctreeNode& node = tree.nodes()[static_cast<std::size_t>(id)];
    EXPECT_GT(node.lo.x() + node.size_m, 30.0) << "node " << id << " lies wholly behind the eye";
  }
  const auto inside = [&](const OctreeNode& node) {
    for (const Eigen::Vector4d& plane : cam.planes) {
      Eigen::Vector3d corner = node.lo;
      for (int k = 0; k < 3; ++k)
        if (plane[k] > 0.0) corner[k] += node.size_m;
      if (plane.head<3>().dot(corner) + plane[3] < 0.0) return false;
    }
    return true;
  };
  int compared = 0;
  for (std::size_t a = 0; a < tree.nodes().size(); ++a) {
    const OctreeNode& na = tree.nodes()[a];
    if (!set.count(static_cast<int>(a))) continue;
    for (std::size_t b = 0; b < tree.nodes().size(); ++b) {
      const OctreeNode& nb = tree.nodes()[b];
      if (set.count(static_cast<int>(b)) || nb.depth != na.depth || nb.parent < 0 || !set.count(nb.parent) ||
          !inside(nb))
        continue;
      ++compared;
      EXPECT_LE((na.center() - cam.eye).norm(), (nb.center() - cam.eye).norm() + 1e-9)
          << "node " << a << " chosen over the nearer node " << b;
    }
  }
  EXPECT_GT(compared, 0) << "the budget left some candidates out";
}

TEST(OctreeSelection, StopsRefiningBelowTheMinimumSpacing) {
  const std::vector<Eigen::Vector3d> points = terrain(60'000);
  const PointOctree tree = PointOctree::build(points, smallNodes());
  OctreeSelectionSettings s;
  s.budget_points = points.size();
  s.min_spacing_px = 0.0;
  const std::size_t all = selectOctreeNodes(tree, cameraAlongX(Eigen::Vector3d(-20, 50, 10), 800), s).size();
  s.min_spacing_px = 2.0;
  // From 2 km away in a 10 px high view the root's 6.25 m spacing is 0.04 px.
  const std::vector<int> coarse = selectOctreeNodes(tree, cameraAlongX(Eigen::Vector3d(-2000, 50, 10), 10), s);
  EXPECT_EQ(coarse.size(), 1u);
  EXPECT_GT(all, 10u);
}

// A default camera's planes are zero and cull nothing: an unlimited budget without a spacing limit draws all.
TEST(OctreeSelection, DefaultPlanesCullNothingAndAnUnlimitedBudgetDrawsEveryNode) {
  const std::vector<Eigen::Vector3d> points = terrain(60'000);
  const PointOctree tree = PointOctree::build(points, smallNodes());
  OctreeCamera cam;
  cam.eye = Eigen::Vector3d(-50, -50, 80);
  OctreeSelectionSettings s;
  s.budget_points = std::numeric_limits<std::size_t>::max();
  s.min_spacing_px = 0.0;
  EXPECT_EQ(selectOctreeNodes(tree, cam, s).size(), tree.nodes().size());
}

}  // namespace
}  // namespace tilam::inspector
