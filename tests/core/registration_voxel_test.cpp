// Voxel reduction against a brute-force map from voxel index to its points.
#include "tilam/core/registration/voxel_grid.h"

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "registration_test_util.h"

namespace tilam {
namespace {

using VoxelIndex = std::tuple<std::int64_t, std::int64_t, std::int64_t>;

// The oracle: voxel (i, j, k) = floor(p * (1 / s)) -- the documented grid, computed the same way -- and the
// voxels in order of their first point.
struct BruteForceVoxels {
  std::vector<VoxelIndex> order;
  std::map<VoxelIndex, std::vector<std::size_t>> members;

  BruteForceVoxels(const std::vector<Eigen::Vector3d>& points, double s) {
    const double inv = 1.0 / s;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const VoxelIndex v{static_cast<std::int64_t>(std::floor(points[i].x() * inv)),
                         static_cast<std::int64_t>(std::floor(points[i].y() * inv)),
                         static_cast<std::int64_t>(std::floor(points[i].z() * inv))};
      auto [it, is_new] = members.try_emplace(v);
      if (is_new) order.push_back(v);
      it->second.push_back(i);
    }
  }
};

void expectCentroidsMatch(const std::vector<Eigen::Vector3d>& points, double s,
                          const std::vector<Eigen::Vector3d>& reduced) {
  const BruteForceVoxels oracle(points, s);
  ASSERT_EQ(reduced.size(), oracle.order.size());
  for (std::size_t v = 0; v < reduced.size(); ++v) {
    const auto& idx = oracle.members.at(oracle.order[v]);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t i : idx) sum += points[i];
    const Eigen::Vector3d centroid = sum / static_cast<double>(idx.size());
    EXPECT_LE((reduced[v] - centroid).norm(), 1e-9 * (1.0 + centroid.norm())) << "voxel " << v;
  }
}

TEST(VoxelDownsample, CentroidsAndOrderMatchBruteForce) {
  for (double s : {0.05, 0.3, 1.0, 7.0}) {
    const auto points = test::uniformPoints(20000, 5.0, 7);
    expectCentroidsMatch(points, s, voxelCentroids(points, s));
    PointCloud cloud;
    cloud.points = points;
    expectCentroidsMatch(points, s, voxelDownsample(cloud, s).points);
  }
}

TEST(VoxelDownsample, StructuredSceneWithPointsOnVoxelFacesMatchesBruteForce) {
  PointCloud scene = test::structuredScene(10000, 3);
  // Points exactly on voxel boundaries and negative coordinates.
  for (int i = -20; i <= 20; ++i) scene.points.emplace_back(0.25 * i, -0.25 * i, 0.0);
  expectCentroidsMatch(scene.points, 0.25, voxelCentroids(scene.points, 0.25));
}

TEST(VoxelDownsample, FarFromTheOriginAndWiderThanPackedKeysStillExact) {
  // Map coordinates (UTM-like).
  auto utm = test::uniformPoints(5000, 50.0, 9);
  for (auto& p : utm) p += Eigen::Vector3d(5.4e5, 5.8e6, 300.0);
  expectCentroidsMatch(utm, 0.5, voxelCentroids(utm, 0.5));
  // A cloud spanning more than 2^20 voxels per axis takes the wide-key path.
  const auto wide = test::uniformPoints(3000, 100.0, 10);
  expectCentroidsMatch(wide, 1e-4, voxelCentroids(wide, 1e-4));
}

TEST(VoxelDownsample, AttributesAreAveragedOrKeptFromTheFirstPoint) {
  PointCloud cloud;
  cloud.points = {{0.1, 0.1, 0.1}, {0.2, 0.2, 0.2}, {1.5, 0.1, 0.1}, {0.3, 0.3, 0.3}, {1.6, 0.2, 0.2}};
  cloud.intensity = {10.0f, 20.0f, 5.0f, 30.0f, 7.0f};
  cloud.line = {4, 5, 6, 7, 8};
  cloud.label = {PointLabel::Ground, PointLabel::Ground, PointLabel::Ground, PointLabel::NonGround, PointLabel::Ground};
  const PointCloud out = voxelDownsample(cloud, 1.0);
  ASSERT_EQ(out.size(), 2u);
  ASSERT_TRUE(out.validate());
  EXPECT_TRUE(out.points[0].isApprox(Eigen::Vector3d(0.2, 0.2, 0.2), 1e-12));
  EXPECT_TRUE(out.points[1].isApprox(Eigen::Vector3d(1.55, 0.15, 0.15), 1e-12));
  EXPECT_FLOAT_EQ(out.intensity[0], 20.0f);
  EXPECT_FLOAT_EQ(out.intensity[1], 6.0f);
  EXPECT_EQ(out.line, (std::vector<std::int32_t>{4, 6}));
  EXPECT_EQ(out.label[0], PointLabel::Unknown);  // Ground and NonGround mixed
  EXPECT_EQ(out.label[1], PointLabel::Ground);
}

TEST(VoxelDownsample, AbsentAttributesStayAbsentAndEmptyStaysEmpty) {
  PointCloud cloud;
  cloud.points = test::uniformPoints(100, 1.0, 2);
  const PointCloud out = voxelDownsample(cloud, 0.5);
  EXPECT_FALSE(out.hasIntensity());
  EXPECT_FALSE(out.hasLine());
  EXPECT_FALSE(out.hasLabel());
  EXPECT_TRUE(voxelDownsample(PointCloud{}, 0.5).empty());
  EXPECT_TRUE(voxelCentroids({}, 0.5).empty());
}

TEST(VoxelDownsample, BrokenPreconditionsThrow) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}};
  EXPECT_THROW(voxelDownsample(cloud, 0.0), std::invalid_argument);
  EXPECT_THROW(voxelDownsample(cloud, -1.0), std::invalid_argument);
  EXPECT_THROW(voxelDownsample(cloud, std::numeric_limits<double>::infinity()), std::invalid_argument);
  cloud.points.emplace_back(std::nan(""), 0.0, 0.0);
  EXPECT_THROW(voxelDownsample(cloud, 1.0), std::invalid_argument);
  cloud.points.back() = Eigen::Vector3d(1e300, 0.0, 0.0);
  EXPECT_THROW(voxelDownsample(cloud, 1.0), std::invalid_argument);
  PointCloud bad;
  bad.points = {{0, 0, 0}, {1, 1, 1}};
  bad.intensity = {1.0f};
  EXPECT_THROW(voxelDownsample(bad, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace tilam
