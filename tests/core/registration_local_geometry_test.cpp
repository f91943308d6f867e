// Normals and GICP covariances from k nearest neighbours.
#include "tilam/core/registration/local_geometry.h"

#include <algorithm>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "registration_test_util.h"

namespace tilam {
namespace {

TEST(LocalGeometry, PlaneGivesItsNormalTowardsTheOriginAndAFlatCovariance) {
  // The plane z = 2 (the origin, i.e. the sensor, lies below it).
  std::vector<Eigen::Vector3d> points;
  for (const auto& p : test::uniformPoints(2000, 4.0, 1)) points.emplace_back(p.x(), p.y(), 2.0);
  const KdTree tree(points);
  const LocalGeometry g = estimateLocalGeometry(tree, 12, true, true, 1e-3);
  ASSERT_EQ(g.normals.size(), points.size());
  ASSERT_EQ(g.covariances.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    EXPECT_NEAR(g.normals[i].z(), -1.0, 1e-9);
    const Eigen::Matrix3d& C = g.covariances[i];
    EXPECT_NEAR(C(2, 2), 1e-3, 1e-9);
    EXPECT_NEAR(C(0, 0), 1.0, 1e-9);
    EXPECT_NEAR(C(1, 1), 1.0, 1e-9);
    EXPECT_LE((C - C.transpose()).norm(), 1e-12);
  }
}

TEST(LocalGeometry, MatchesBruteForceNeighbourhoods) {
  const PointCloud scene = test::structuredScene(3000, 5, 0.02);
  const KdTree tree(scene.points);
  const int k = 10;
  const LocalGeometry g = estimateLocalGeometry(tree, k, true, true, 1e-3);
  for (std::size_t i = 0; i < scene.size(); i += 7) {
    // Oracle: sort all points by distance, take k, plain covariance, eigen decomposition.
    std::vector<std::pair<double, std::size_t>> d;
    for (std::size_t j = 0; j < scene.size(); ++j) d.emplace_back((scene.points[j] - scene.points[i]).squaredNorm(), j);
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int j = 0; j < k; ++j) mean += scene.points[d[j].second];
    mean /= k;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int j = 0; j < k; ++j) {
      const Eigen::Vector3d e = scene.points[d[j].second] - mean;
      cov += e * e.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / k);
    // Where the two smallest eigenvalues are close the normal is not defined by the data: skip.
    if (eig.eigenvalues()(1) < 1.5 * eig.eigenvalues()(0)) continue;
    const Eigen::Vector3d normal = eig.eigenvectors().col(0);
    EXPECT_NEAR(std::abs(normal.dot(g.normals[i])), 1.0, 1e-6) << "point " << i;
    EXPECT_LE(g.normals[i].dot(scene.points[i]), 1e-12) << "normal must face the origin";
    const Eigen::Matrix3d expected =
        eig.eigenvectors() * Eigen::Vector3d(1e-3, 1.0, 1.0).asDiagonal() * eig.eigenvectors().transpose();
    EXPECT_LE((expected - g.covariances[i]).norm(), 1e-6) << "point " << i;
  }
}

TEST(LocalGeometry, IndependentOfThreadCountAndOfWhatIsAskedFor) {
  const PointCloud scene = test::structuredScene(20000, 6, 0.01);
  const KdTree tree(scene.points);
  const LocalGeometry one = estimateLocalGeometry(tree, 10, true, true, 1e-3, 1);
  const LocalGeometry two = estimateLocalGeometry(tree, 10, true, true, 1e-3, 2);
  const LocalGeometry only_normals = estimateLocalGeometry(tree, 10, true, false, 1e-3, 2);
  EXPECT_TRUE(only_normals.covariances.empty());
  for (std::size_t i = 0; i < scene.size(); ++i) {
    ASSERT_EQ(one.normals[i], two.normals[i]);
    ASSERT_EQ(one.covariances[i], two.covariances[i]);
    ASSERT_EQ(one.normals[i], only_normals.normals[i]);
  }
}

TEST(LocalGeometry, DegenerateNeighbourhoodsStayFinite) {
  // All points identical, and fewer points than k.
  const KdTree same(std::vector<Eigen::Vector3d>(30, Eigen::Vector3d(1, 2, 3)));
  const LocalGeometry g = estimateLocalGeometry(same, 10, true, true);
  for (std::size_t i = 0; i < 30; ++i) {
    EXPECT_TRUE(g.normals[i].allFinite());
    EXPECT_NEAR(g.normals[i].norm(), 1.0, 1e-12);
    EXPECT_TRUE(g.covariances[i].allFinite());
  }
  const KdTree few({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  EXPECT_EQ(estimateLocalGeometry(few, 10, true, true).covariances.size(), 4u);
  EXPECT_THROW(estimateLocalGeometry(few, 2, true, true), std::invalid_argument);
  EXPECT_THROW(estimateLocalGeometry(few, 10, true, true, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace tilam
