// Ground split of clouds that are not one sensor-centred scan (map_ground.h, ground_split.h): a synthetic wavy
// map, objects on a plane with known classes, the scan/map detector on real KITTI scans, and clouds
// with absurd coordinates (a corrupt KITTI record) that once crashed estimateSensorHeight.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/core/ground/ground_filter.h"
#include "tilam/core/ground/ground_split.h"
#include "tilam/core/ground/map_ground.h"

#include "real_data.h"

namespace tilam {
namespace {

namespace fs = std::filesystem;

// The synthetic wavy map (the same generator as `tilam bench ground`'s map case): x, y uniform in
// +-100 m, z = 0.05 x + 0.3 sin(y / 7), every point ground, no other field.
PointCloud syntheticMap(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  PointCloud cloud;
  cloud.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = u(rng), y = u(rng);
    cloud.points.emplace_back(x, y, 0.05 * x + 0.3 * std::sin(y / 7.0));
  }
  return cloud;
}

std::size_t countGround(const std::vector<PointLabel>& labels) {
  return static_cast<std::size_t>(std::count(labels.begin(), labels.end(), PointLabel::Ground));
}

TEST(GroundMap, SyntheticMapOfTenMillionPointsIsDetectedAsAMapAndIsAllGround) {
  // The benchmark's cloud itself, 10 M points (a few seconds). The surface is smooth (slope <= 0.05 + 0.043,
  // curvature <= 0.006 /m): no opening up to the 10-cell window lowers it by 0.3 m, and the cell's rise covers
  // the lowest point's offset, so every point is ground: the bound is exact, 0 non-ground.
  const PointCloud map = syntheticMap(10'000'000, 1);
  Result<GroundSplit> split = splitGround(map);
  ASSERT_TRUE(split.isOk()) << split.message();
  ASSERT_TRUE(split->detected.has_value());
  EXPECT_EQ(split->method, CloudKind::Map);
  // Seen from the origin (on the surface) whole rising directions hold the terrain at every range: 48 %
  // measured, against at most 0.5 % for a scan.
  EXPECT_GT(split->detected->behind_fraction, 0.3);
  EXPECT_EQ(countGround(split->labels), map.size());
  std::cout << "synthetic map: " << 100.0 * split->detected->behind_fraction << " % behind; "
            << map.size() - countGround(split->labels) << " non-ground; " << describe(*split) << "\n";
}

TEST(GroundMap, TheScanMethodOnTheSyntheticMapLosesWholeSectorsWhichIsWhyTheMapMethodExists) {
  // The failure that made the map method, at a tenth of the points and the same extent: the scan method assumes a
  // sensor above the origin. This pins the reason for the detector, not a property of the new method.
  const PointCloud map = syntheticMap(1'000'000, 2);
  GroundSplitSettings scan;
  scan.method = GroundMethod::Scan;
  Result<GroundSplit> split = splitGround(map, scan);
  ASSERT_TRUE(split.isOk()) << split.message();
  EXPECT_LT(static_cast<double>(countGround(split->labels)), 0.95 * static_cast<double>(map.size()));
}

// A 60 m x 60 m plane of slope 0.1 along x with 0.02 m noise, 25 points/m^2, with a box (a building) of
// 12 m x 12 m x 6 m (roof and walls only: no ground under it), a 0.3 m post 4 m tall, and a 2.5 m high wall
// with ground on both sides. Truth: the plane is ground, the rest is not.
PointCloud plotWithObjects() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  const auto ground = [](double x) { return 0.1 * x; };
  PointCloud c;
  const auto add = [&](double x, double y, double z, PointLabel l) {
    c.points.emplace_back(x, y, z);
    c.label.push_back(l);
  };
  const auto inBuilding = [](double x, double y) { return x > 10 && x < 22 && y > 10 && y < 22; };
  for (int i = 0; i < 60 * 60 * 25; ++i) {
    const double x = -30.0 + 60.0 * u(rng), y = -30.0 + 60.0 * u(rng);
    if (!inBuilding(x, y)) add(x, y, ground(x) + noise(rng), PointLabel::Ground);
  }
  for (int i = 0; i < 12 * 12 * 25; ++i) {  // the roof, flat at the building's highest ground + 6 m
    add(10.0 + 12.0 * u(rng), 10.0 + 12.0 * u(rng), ground(22.0) + 6.0, PointLabel::NonGround);
  }
  for (int i = 0; i < 4 * 12 * 6 * 25; ++i) {  // its four walls, from the ground to the roof
    const double t = 12.0 * u(rng), side = std::floor(4.0 * u(rng));
    const double x = side == 0 ? 10.0 : side == 1 ? 22.0 : 10.0 + t, y = side < 2 ? 10.0 + t : side == 2 ? 10.0 : 22.0;
    const double z = ground(x) + (ground(22.0) + 6.0 - ground(x)) * u(rng);
    add(x, y, z, PointLabel::NonGround);
  }
  for (int i = 0; i < 2000; ++i) {  // the post at (-10, 0)
    const double a = 2.0 * M_PI * u(rng);
    const double x = -10.0 + 0.15 * std::cos(a), y = 0.15 * std::sin(a);
    add(x, y, ground(x) + 4.0 * u(rng), PointLabel::NonGround);
  }
  for (int i = 0; i < 8000; ++i) {  // the wall along y = -15, x in [-20, 0]
    const double x = -20.0 + 20.0 * u(rng);
    add(x, -15.0 + 0.25 * u(rng), ground(x) + 2.5 * u(rng), PointLabel::NonGround);
  }
  return c;
}

TEST(GroundMap, BuildingPostAndWallStayNonGroundAboveTheBandAndThePlaneIsGround) {
  const PointCloud c = plotWithObjects();
  Result<std::vector<PointLabel>> labels = classifyGroundInMap(c);
  ASSERT_TRUE(labels.isOk()) << labels.message();
  const MapGroundSettings s;
  // No object point higher above the plane than the band may be ground: limit_dz_m + the rise of a 1 m cell
  // on slope 0.1 (0.05 m) + how far the lowest of a cell's ~25 noisy points lies below the plane (3 sigma,
  // 0.06 m), + 0.09 m for the surface beside the building's walls, half of which is the opening under the
  // building (a guess, not a measurement). Measured: the highest object point labelled ground is 0.448 m up.
  const double band_m = s.limit_dz_m + 0.5 * s.cell_size_m * 0.1 + 0.06 + 0.09;
  std::size_t object_high = 0, object_high_as_ground = 0, plane = 0, plane_as_ground = 0;
  double highest_object_ground = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double above = c.points[i].z() - 0.1 * c.points[i].x();
    if (c.label[i] == PointLabel::Ground) {
      ++plane;
      plane_as_ground += (*labels)[i] == PointLabel::Ground;
    } else if ((*labels)[i] == PointLabel::Ground) {
      highest_object_ground = std::max(highest_object_ground, above);
    }
    if (c.label[i] == PointLabel::NonGround && above > band_m) {
      ++object_high;
      object_high_as_ground += (*labels)[i] == PointLabel::Ground;
    }
  }
  EXPECT_EQ(object_high_as_ground, 0u) << "of " << object_high << "; highest " << highest_object_ground;
  EXPECT_EQ(plane_as_ground, plane);  // 0.02 m noise, 5 sigma = 0.1 m, well inside the 0.3 m band
  const GroundScore score = scoreGround(*labels, c.label);
  // The only errors: object points within the band above the ground (the foot of walls and post: about
  // 0.35 / 6 of the building's walls, 0.35 / 4 of the post, 0.35 / 2.5 of the wall).
  EXPECT_GE(score.precision, 0.97);
  EXPECT_EQ(score.recall, 1.0);
}

TEST(GroundMap, ALoneLowPointDoesNotPullTheSurfaceDown) {
  PointCloud c;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) c.points.emplace_back(0.25 * i, 0.25 * j, 0.0);
  c.points.emplace_back(5.1, 5.1, -8.3e32);  // a corrupt record
  c.points.emplace_back(2.6, 2.6, -3.0);     // a multipath return
  Result<std::vector<PointLabel>> labels = classifyGroundInMap(c);
  ASSERT_TRUE(labels.isOk()) << labels.message();
  EXPECT_EQ(countGround(*labels), c.size() - 2);
  EXPECT_EQ((*labels)[c.size() - 2], PointLabel::NonGround);
  EXPECT_EQ((*labels)[c.size() - 1], PointLabel::NonGround);
}

TEST(GroundMap, LabelsDoNotDependOnTheInputOrder) {
  const PointCloud c = plotWithObjects();
  std::vector<std::size_t> order(c.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937_64(3));
  PointCloud shuffled;
  for (const std::size_t i : order) shuffled.points.push_back(c.points[i]);
  Result<std::vector<PointLabel>> a = classifyGroundInMap(c), b = classifyGroundInMap(shuffled);
  ASSERT_TRUE(a.isOk() && b.isOk());
  for (std::size_t k = 0; k < order.size(); ++k) ASSERT_EQ((*b)[k], (*a)[order[k]]) << "point " << order[k];
}

TEST(GroundMap, AHugeExtentIsAnErrorNamingIt) {
  PointCloud c = syntheticMap(1000, 4);
  c.points[10].x() = 1e30;
  Result<std::vector<PointLabel>> labels = classifyGroundInMap(c);
  ASSERT_FALSE(labels.isOk());
  EXPECT_NE(labels.message().find("spans"), std::string::npos) << labels.message();
  EXPECT_NE(labels.message().find("1e+30"), std::string::npos) << labels.message();
  EXPECT_NE(labels.message().find("max_cells"), std::string::npos) << labels.message();
}

TEST(GroundMap, EmptyCloudAndNonFinitePoints) {
  Result<std::vector<PointLabel>> empty = classifyGroundInMap(PointCloud{});
  ASSERT_TRUE(empty.isOk());
  EXPECT_TRUE(empty->empty());
  PointCloud c = syntheticMap(10, 5);
  c.points[3].z() = std::nan("");
  Result<std::vector<PointLabel>> labels = classifyGroundInMap(c);
  ASSERT_FALSE(labels.isOk());
  EXPECT_NE(labels.message().find("3"), std::string::npos) << labels.message();
  EXPECT_FALSE(detectCloudKind(c).isOk());
}

TEST(GroundMap, BadSettingsAreRejectedByName) {
  const auto rejects = [](MapGroundSettings s, const char* field) {
    const Status st = s.validate();
    EXPECT_FALSE(st.isOk()) << field;
    if (!st) {
      EXPECT_NE(st.message().find(field), std::string::npos) << st.message();
    }
  };
  EXPECT_TRUE(MapGroundSettings{}.validate().isOk());
  MapGroundSettings s;
  s.cell_size_m = 0.0;
  rejects(s, "cell_size_m");
  s = {};
  s.max_object_size_m = 0.5;
  rejects(s, "max_object_size_m");
  s = {};
  s.limit_slope = -1.0;
  rejects(s, "limit_slope");
  s = {};
  s.limit_dz_m = std::nan("");
  rejects(s, "limit_dz_m");
  s = {};
  s.max_cells = 0.0;
  rejects(s, "max_cells");
  CloudKindSettings k;
  EXPECT_TRUE(k.validate().isOk());
  k.cell_deg = 0.01;
  EXPECT_NE(k.validate().message().find("cell_deg"), std::string::npos);
  k = {};
  k.max_behind_fraction = 1.0;
  EXPECT_NE(k.validate().message().find("max_behind_fraction"), std::string::npos);
  k = {};
  k.max_points = 10;
  EXPECT_NE(k.validate().message().find("max_points"), std::string::npos);
  k = {};
  k.behind_ratio = 0.5;
  EXPECT_NE(k.validate().message().find("behind_ratio"), std::string::npos);
}

TEST(GroundMap, MethodNamesRoundTrip) {
  for (const GroundMethod m : {GroundMethod::Auto, GroundMethod::Scan, GroundMethod::Map})
    EXPECT_EQ(groundMethodFromString(toString(m)), m);
  EXPECT_FALSE(groundMethodFromString("csf").has_value());
}

// ---------------------------------------------------------------------------------------------------------
// SemanticKITTI 00 (kitti00-semantickitti-6frames of the real data, real_data.h): real single scans.

const fs::path kKitti = test::realData("kitti00-semantickitti-6frames");

PointCloud readKittiBin(const fs::path& path, std::size_t max_points = std::size_t(-1)) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  EXPECT_GT(bytes.size(), 0u) << path;
  PointCloud cloud;
  for (std::size_t i = 0; i < bytes.size() / 16 && i < max_points; ++i) {
    float xyz[3];
    std::memcpy(xyz, bytes.data() + 16 * i, sizeof xyz);
    cloud.points.emplace_back(xyz[0], xyz[1], xyz[2]);
  }
  return cloud;
}

TEST(GroundMap, KittiFramesAreDetectedAsScans) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  for (const char* frame : {"000000", "000001", "000002", "000003", "000004", "000005"}) {
    const PointCloud cloud = readKittiBin(kKitti / (std::string(frame) + ".bin"));
    ASSERT_GT(cloud.size(), 100000u) << frame;
    Result<CloudKindEvidence> e = detectCloudKind(cloud);
    ASSERT_TRUE(e.isOk()) << e.message();
    EXPECT_EQ(e->kind, CloudKind::Scan) << frame << ": " << e->behind_fraction;
    std::cout << "KITTI " << frame << ": " << 100.0 * e->behind_fraction << " % behind\n";
  }
}

// The first 500 points of frame 000000 with point 105's z = -8.3e32: `tilam ground` died of a segmentation
// fault in estimateSensorHeight (the depth converted to size_t wrapped to layer 0, then the median of an
// empty vector). Every step of the split must take it.
TEST(GroundMap, RegressionAbsurdDepthInAKittiPrefixDoesNotCrashTheSplit) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  PointCloud cloud = readKittiBin(kKitti / "000000.bin", 500);
  ASSERT_EQ(cloud.size(), 500u);
  cloud.points[105].z() = -8.3e32;
  // The prefix is the top ring, every point above the sensor: the absurd depth was the only point "below" it,
  // and now it is ignored, so the height cannot be estimated -- a clear error.
  Result<double> height = estimateSensorHeight(cloud);
  ASSERT_FALSE(height.isOk());
  EXPECT_NE(height.message().find("give the height"), std::string::npos) << height.message();
  Result<std::vector<PointLabel>> scan = classifyGroundInSensorFrame(cloud, 1.73);
  ASSERT_TRUE(scan.isOk()) << scan.message();
  EXPECT_EQ((*scan)[105], PointLabel::NonGround);
  Result<std::vector<PointLabel>> map = classifyGroundInMap(cloud);
  ASSERT_TRUE(map.isOk()) << map.message();
  EXPECT_EQ((*map)[105], PointLabel::NonGround);
  for (const GroundMethod m : {GroundMethod::Auto, GroundMethod::Scan, GroundMethod::Map}) {
    GroundSplitSettings s;
    s.method = m;
    s.sensor_height_m = 1.73;
    Result<GroundSplit> split = splitGround(cloud, s);
    ASSERT_TRUE(split.isOk()) << toString(m) << ": " << split.message();
    EXPECT_EQ(split->labels[105], PointLabel::NonGround) << toString(m);
  }
}

TEST(GroundMap, RegressionAbsurdCoordinatesAreIgnoredByTheHeightEstimateAndNonGroundInTheScanFilter) {
  // A road 1.73 m below the sensor with corrupt records at every absurd place.
  PointCloud cloud;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    const double r = 4.0 + 20.0 * (0.5 + 0.5 * u(rng)), a = M_PI * u(rng);
    cloud.points.emplace_back(r * std::cos(a), r * std::sin(a), -1.73 + 0.02 * u(rng));
  }
  const std::vector<Eigen::Vector3d> absurd = {{5.0, 0.0, -8.3e32},      {5.0, 0.0, -1e300}, {1e30, 0.0, -1.7},
                                               {-1.7e308, 1.7e308, 0.0}, {5.0, 0.0, -30.0},  {0.0, 4.0, 1e19}};
  for (const Eigen::Vector3d& p : absurd) cloud.points.push_back(p);
  Result<double> h = estimateSensorHeight(cloud);
  ASSERT_TRUE(h.isOk()) << h.message();
  EXPECT_NEAR(*h, 1.73, 0.01);
  // Only corrupt points below the sensor: a clear error, not a crash.
  PointCloud only_absurd;
  only_absurd.points = absurd;
  Result<double> none = estimateSensorHeight(only_absurd);
  ASSERT_FALSE(none.isOk());
  EXPECT_NE(none.message().find("give the height"), std::string::npos) << none.message();

  Result<std::vector<PointLabel>> labels = classifyGroundInSensorFrame(cloud, 1.73);
  ASSERT_TRUE(labels.isOk()) << labels.message();
  for (std::size_t i = cloud.size() - absurd.size(); i < cloud.size(); ++i)
    EXPECT_EQ((*labels)[i], PointLabel::NonGround) << cloud.points[i].transpose();
  EXPECT_EQ(countGround(*labels), cloud.size() - absurd.size());  // the road is untouched
  Result<CloudKindEvidence> kind = detectCloudKind(cloud);
  ASSERT_TRUE(kind.isOk()) << kind.message();
  EXPECT_EQ(kind->considered, cloud.size() - 5);  // beyond 1e5 m: not considered
}

}  // namespace
}  // namespace tilam
