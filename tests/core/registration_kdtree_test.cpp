// The k-d tree and the cached k-d tree against brute force (the oracle): nearest, knn and radius on random
// clouds of several sizes and shapes, with exact ties, and over an ICP-like sequence of moving queries.
#include "tilam/core/registration/kdtree.h"

#include <algorithm>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "registration_test_util.h"

namespace tilam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The documented distance: ((p.x - q.x)² + (p.y - q.y)²) + (p.z - q.z)².
double squaredDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& q) {
  const Eigen::Vector3d d = p - q;
  return (d.x() * d.x() + d.y() * d.y()) + d.z() * d.z();
}

// All points within max_distance, ordered by (squared distance, index): the tree's documented order.
std::vector<Neighbor> bruteForce(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& q, std::size_t k,
                                 double max_distance) {
  std::vector<Neighbor> all;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double d2 = squaredDistance(points[i], q);
    if (d2 <= max_distance * max_distance) all.push_back(Neighbor{static_cast<std::uint32_t>(i), d2});
  }
  std::sort(all.begin(), all.end(), [](const Neighbor& a, const Neighbor& b) {
    return a.squared_distance < b.squared_distance || (a.squared_distance == b.squared_distance && a.index < b.index);
  });
  if (all.size() > k) all.resize(k);
  return all;
}

void expectSame(const std::vector<Neighbor>& expected, const std::vector<Neighbor>& actual, const std::string& what) {
  ASSERT_EQ(expected.size(), actual.size()) << what;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(expected[i].index, actual[i].index) << what << ", rank " << i;
    EXPECT_EQ(expected[i].squared_distance, actual[i].squared_distance) << what << ", rank " << i;
  }
}

struct Shape {
  std::string name;
  std::vector<Eigen::Vector3d> points;
};

// Clouds that stress the tree: uniform, clustered, duplicated, on a line, on a plane, all identical, and an
// integer grid (many exactly equal distances), in several sizes.
std::vector<Shape> shapes() {
  std::vector<Shape> out;
  for (std::size_t n : {1u, 2u, 7u, 100u, 3000u}) {
    out.push_back({"uniform" + std::to_string(n), test::uniformPoints(n, 5.0, 11 + static_cast<std::uint32_t>(n))});
  }
  {
    std::mt19937 rng(3);
    std::normal_distribution<double> g(0.0, 0.05);
    std::vector<Eigen::Vector3d> pts;
    for (const auto& c : test::uniformPoints(20, 10.0, 4))
      for (int i = 0; i < 100; ++i) pts.push_back(c + Eigen::Vector3d(g(rng), g(rng), g(rng)));
    out.push_back({"clusters", pts});
  }
  {
    std::vector<Eigen::Vector3d> pts;
    for (const auto& p : test::uniformPoints(300, 2.0, 5))
      for (int i = 0; i < 4; ++i) pts.push_back(p);
    out.push_back({"duplicates", pts});
  }
  {
    std::vector<Eigen::Vector3d> line;
    std::vector<Eigen::Vector3d> plane;
    for (const auto& p : test::uniformPoints(1000, 3.0, 6)) {
      line.push_back(Eigen::Vector3d(1.0, 2.0, 3.0) + p.x() * Eigen::Vector3d(0.3, -0.5, 0.8));
      plane.push_back(Eigen::Vector3d(p.x(), p.y(), 1.5));
    }
    out.push_back({"line", line});
    out.push_back({"plane", plane});
  }
  out.push_back({"identical", std::vector<Eigen::Vector3d>(200, Eigen::Vector3d(1.0, -2.0, 0.5))});
  {
    std::vector<Eigen::Vector3d> grid;
    for (int x = 0; x < 12; ++x)
      for (int y = 0; y < 12; ++y)
        for (int z = 0; z < 6; ++z) grid.emplace_back(x, y, z);
    out.push_back({"grid", grid});
  }
  return out;
}

// Queries near the data, on data points, on the grid, and far away.
std::vector<Eigen::Vector3d> queriesFor(const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector3d> q = test::uniformPoints(150, 7.0, 99);
  for (std::size_t i = 0; i < points.size(); i += std::max<std::size_t>(1, points.size() / 40)) q.push_back(points[i]);
  q.emplace_back(0.5, 0.5, 0.5);
  q.emplace_back(3.0, 4.0, 2.0);
  q.emplace_back(1e6, -1e6, 1e6);
  return q;
}

TEST(KdTree, NearestMatchesBruteForce) {
  for (const Shape& shape : shapes()) {
    for (int leaf : {1, 3, 12, 64}) {
      const KdTree tree(shape.points, leaf);
      ASSERT_EQ(tree.size(), shape.points.size());
      for (const auto& q : queriesFor(shape.points)) {
        for (double max_d : {kInf, 0.7}) {
          const auto expected = bruteForce(shape.points, q, 1, max_d);
          const auto actual = tree.nearest(q, max_d);
          const std::string what = shape.name + " leaf " + std::to_string(leaf);
          ASSERT_EQ(expected.empty(), !actual.has_value()) << what;
          if (actual) expectSame(expected, {*actual}, what);
        }
      }
    }
  }
}

TEST(KdTree, KnnMatchesBruteForce) {
  for (const Shape& shape : shapes()) {
    const KdTree tree(shape.points, 8);
    for (const auto& q : queriesFor(shape.points)) {
      for (std::size_t k : {1u, 5u, 16u, 5000u}) {
        for (double max_d : {kInf, 1.0}) {
          expectSame(bruteForce(shape.points, q, k, max_d), tree.knn(q, k, max_d),
                     shape.name + " k " + std::to_string(k));
        }
      }
    }
  }
}

TEST(KdTree, RadiusMatchesBruteForce) {
  for (const Shape& shape : shapes()) {
    const KdTree tree(shape.points);
    for (const auto& q : queriesFor(shape.points)) {
      for (double r : {0.0, 0.3, 1.0, 2.5}) {
        expectSame(bruteForce(shape.points, q, shape.points.size(), r), tree.radius(q, r),
                   shape.name + " r " + std::to_string(r));
      }
    }
  }
}

TEST(KdTree, SearchDistanceIsInclusive) {
  const KdTree tree({{0, 0, 0}, {2, 0, 0}});
  const auto n = tree.nearest({1.0, 0.0, 0.0}, 1.0);
  ASSERT_TRUE(n.has_value());
  EXPECT_EQ(n->index, 0u);  // both at distance 1: the smaller index wins
  EXPECT_EQ(n->squared_distance, 1.0);
  EXPECT_FALSE(tree.nearest({1.0, 0.0, 0.0}, 0.999).has_value());
  EXPECT_EQ(tree.radius({1.0, 0.0, 0.0}, 1.0).size(), 2u);
}

TEST(KdTree, EmptyTreeAndNonFiniteQueriesFindNothing) {
  const KdTree empty;
  EXPECT_FALSE(empty.nearest({0, 0, 0}).has_value());
  EXPECT_TRUE(empty.knn({0, 0, 0}, 3).empty());
  EXPECT_TRUE(empty.radius({0, 0, 0}, 1.0).empty());
  const KdTree tree(test::uniformPoints(50, 1.0, 1));
  EXPECT_FALSE(tree.nearest({std::nan(""), 0, 0}).has_value());
  EXPECT_TRUE(tree.knn({0, std::numeric_limits<double>::infinity(), 0}, 3).empty());
}

TEST(KdTree, BrokenPreconditionsThrow) {
  EXPECT_THROW(KdTree({{0, 0, 0}, {std::nan(""), 0, 0}}), std::invalid_argument);
  EXPECT_THROW(KdTree({{0, 0, 0}}, 0), std::invalid_argument);
  EXPECT_THROW(KdTree({{0, 0, 0}}, 257), std::invalid_argument);
  const KdTree tree({{0, 0, 0}});
  EXPECT_THROW((void)tree.nearest({0, 0, 0}, -1.0), std::invalid_argument);
}

TEST(KdTree, ParallelBuildAndConcurrentQueriesGiveTheSequentialAnswers) {
  const auto points = test::uniformPoints(40000, 20.0, 21);  // large enough for the parallel build
  const KdTree sequential(points, KdTree::kDefaultLeafSize, 1);
  const KdTree parallel(points, KdTree::kDefaultLeafSize, 2);
  const auto queries = test::uniformPoints(4000, 22.0, 22);
  std::vector<std::uint32_t> expected(queries.size());
  for (std::size_t i = 0; i < queries.size(); ++i) expected[i] = sequential.nearest(queries[i])->index;
  std::vector<std::vector<std::uint32_t>> got(4, std::vector<std::uint32_t>(queries.size()));
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < got.size(); ++t) {
    threads.emplace_back([&, t] {
      for (std::size_t i = 0; i < queries.size(); ++i) got[t][i] = parallel.nearest(queries[i])->index;
    });
  }
  for (auto& th : threads) th.join();
  for (const auto& g : got) EXPECT_EQ(g, expected);
}

TEST(KdTree, PointAndLeafOfRefersToOriginalIndices) {
  const auto points = test::uniformPoints(500, 3.0, 8);
  const KdTree tree(points, 4);
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_EQ(tree.point(i), points[i]);
    KdTree::LeafId leaf = tree.leafOf(i);
    // Its own leaf holds the point: a cached search from there finds it at distance 0.
    const auto n = tree.nearestCached(points[i], leaf, 0.0);
    ASSERT_TRUE(n.has_value());
    EXPECT_EQ(n->index, i);
  }
}

// Nüchter et al.'s setting: each source point is queried once per ICP iteration while the transform converges;
// the cached search must return exactly the plain search's neighbour every time.
TEST(CachedKdTree, SameNeighboursAsPlainSearchOverAnIcpLikeSequence) {
  const PointCloud scene = test::structuredScene(8000, 31, 0.01);
  const KdTree tree(scene.points, 10);
  const PointCloud source = test::structuredScene(3000, 32, 0.01);
  const Eigen::Isometry3d T_start = test::makeRigid({0.8, -0.5, 0.3}, {1, 2, 3}, 0.2);
  for (double max_d : {kInf, 1.0, 0.2}) {
    CachedKdTree cached(tree, source.size());
    for (int iteration = 0; iteration < 12; ++iteration) {
      // The transform moves towards identity as ICP would: large steps first, then small ones.
      const double s = std::pow(0.5, iteration);
      const Eigen::Isometry3d T = test::makeRigid(s * T_start.translation(), {1, 2, 3}, 0.2 * s);
      for (std::size_t i = 0; i < source.size(); ++i) {
        const Eigen::Vector3d q = T * source.points[i];
        const auto plain = tree.nearest(q, max_d);
        const auto fast = cached.nearest(i, q, max_d);
        ASSERT_EQ(plain.has_value(), fast.has_value()) << "iteration " << iteration << " point " << i;
        if (plain) {
          ASSERT_EQ(plain->index, fast->index) << "iteration " << iteration << " point " << i;
          ASSERT_EQ(plain->squared_distance, fast->squared_distance);
        }
      }
    }
  }
}

TEST(CachedKdTree, KnnFromAnyStartLeafEqualsPlainKnn) {
  for (const Shape& shape : shapes()) {
    const KdTree tree(shape.points, 6);
    std::mt19937 rng(5);
    std::uniform_int_distribution<std::size_t> pick(0, shape.points.size() - 1);
    for (const auto& q : queriesFor(shape.points)) {
      // A good leaf, a stale one, none, and an id that is not a leaf.
      for (KdTree::LeafId start : {tree.leafOf(pick(rng)), tree.leafOf(pick(rng)), KdTree::kNoLeaf, KdTree::LeafId{0},
                                   KdTree::LeafId{123456789}}) {
        for (std::size_t k : {1u, 7u, 20u}) {
          std::vector<Neighbor> out(k);
          KdTree::LeafId leaf = start;
          out.resize(tree.knnCached(q, k, out.data(), leaf, 1.5));
          expectSame(tree.knn(q, k, 1.5), out, shape.name + " cached k " + std::to_string(k));
        }
      }
    }
  }
}

}  // namespace
}  // namespace tilam
