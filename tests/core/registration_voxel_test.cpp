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

// A cloud with every attribute, in a box of half-width `half` around `centre`.
PointCloud attributedCloud(std::size_t n, double half, const Eigen::Vector3d& centre, std::uint32_t seed, int line) {
  PointCloud cloud;
  cloud.points = test::uniformPoints(n, half, seed);
  for (Eigen::Vector3d& p : cloud.points) p += centre;
  for (std::size_t i = 0; i < n; ++i) {
    cloud.intensity.push_back(static_cast<float>((i * 37 + seed) % 255));
    cloud.line.push_back(line);
    cloud.label.push_back(i % 3 == 0 ? PointLabel::Ground : PointLabel::NonGround);
  }
  return cloud;
}

PointCloud concatenated(const std::vector<PointCloud>& parts) {
  PointCloud all;
  for (const PointCloud& p : parts) {
    all.points.insert(all.points.end(), p.points.begin(), p.points.end());
    all.intensity.insert(all.intensity.end(), p.intensity.begin(), p.intensity.end());
    all.line.insert(all.line.end(), p.line.begin(), p.line.end());
    all.label.insert(all.label.end(), p.label.begin(), p.label.end());
  }
  return all;
}

void expectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.line, b.line);
  EXPECT_EQ(a.label, b.label);
}

TEST(VoxelMap, IncrementalEqualsVoxelDownsampleOfEverythingBitForBit) {
  std::vector<PointCloud> parts;
  VoxelMap map(0.3);
  for (int k = 0; k < 6; ++k) {
    // Overlapping boxes, so later clouds add to the voxels of earlier ones.
    parts.push_back(attributedCloud(3000, 4.0, Eigen::Vector3d(2.0 * k, 0.5 * k, 0.0), 100 + k, k));
    map.add(parts.back());
    expectSameCloud(map.cloud(), voxelDownsample(concatenated(parts), 0.3));
  }
  EXPECT_EQ(map.size(), map.cloud().size());
}

TEST(VoxelMap, CloudNearIsTheBruteForceSelectionOfCentroids) {
  VoxelMap map(0.25, 2.0);
  for (int k = 0; k < 4; ++k) map.add(attributedCloud(4000, 10.0, Eigen::Vector3d(5.0 * k, -3.0 * k, 0.0), 7 + k, k));
  const PointCloud all = map.cloud();
  for (const auto& [centre, radius] : std::vector<std::pair<Eigen::Vector2d, double>>{
           {{0.0, 0.0}, 3.0}, {{12.0, -7.0}, 6.5}, {{-9.9, 9.9}, 1.0}, {{100.0, 0.0}, 5.0}, {{5.0, 5.0}, 0.0}}) {
    PointCloud expected;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if ((all.points[i].head<2>() - centre).squaredNorm() > radius * radius) continue;
      expected.points.push_back(all.points[i]);
      expected.intensity.push_back(all.intensity[i]);
      expected.line.push_back(all.line[i]);
      expected.label.push_back(all.label[i]);
    }
    SCOPED_TRACE(testing::Message() << "centre " << centre.transpose() << " radius " << radius);
    expectSameCloud(map.cloudNear(centre, radius), expected);
  }
}

TEST(VoxelMap, IntensityIsKeptOnlyWhileEveryCloudHasIt) {
  VoxelMap map(0.5);
  map.add(attributedCloud(100, 2.0, Eigen::Vector3d::Zero(), 1, 0));
  EXPECT_TRUE(map.cloud().hasIntensity());
  PointCloud plain = attributedCloud(100, 2.0, Eigen::Vector3d(1.0, 0.0, 0.0), 2, 1);
  plain.intensity.clear();
  map.add(plain);
  EXPECT_FALSE(map.cloud().hasIntensity());
  EXPECT_TRUE(map.cloud().hasLine());
  EXPECT_TRUE(map.cloud().hasLabel());
}

TEST(VoxelMap, ABadCloudThrowsAndLeavesTheMapAsItWas) {
  VoxelMap map(0.5);
  map.add(attributedCloud(200, 2.0, Eigen::Vector3d::Zero(), 3, 0));
  const PointCloud before = map.cloud();
  PointCloud bad = attributedCloud(10, 2.0, Eigen::Vector3d::Zero(), 4, 1);
  bad.points[7] = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_THROW(map.add(bad), std::invalid_argument);
  PointCloud no_line = attributedCloud(10, 2.0, Eigen::Vector3d::Zero(), 5, 1);
  no_line.line.clear();
  EXPECT_THROW(map.add(no_line), std::invalid_argument);
  expectSameCloud(map.cloud(), before);
  EXPECT_THROW(VoxelMap(0.0), std::invalid_argument);
  EXPECT_THROW(VoxelMap(1.0, 0.5), std::invalid_argument);
  EXPECT_THROW((void)map.cloudNear(Eigen::Vector2d::Zero(), -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace tilam
