// PCL as the oracle of the point cloud readers and writers: PCL reads the PLY files we write (float and double
// coordinates), we read the PLY files PCL writes (ascii and binary), both read the same big-endian file alike,
// and our non-finite policy agrees with PCL on organised PCDs full of NaN points.

#include <gtest/gtest.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "io_test_util.h"
#include "pcl_test_util.h"
#include "tilam/io/cloud_readers.h"

namespace tilam {
namespace {

using test::freshDir;

pcl::PointCloud<pcl::PointXYZI> randomPclCloud(unsigned seed, std::size_t n) {
  return test::randomPclCloud(seed, n, 30.0f, 1.0f);
}

// Field `name` of point i of a PCLPointCloud2, as a double (FLOAT32 or FLOAT64 fields).
double pclValue(const pcl::PCLPointCloud2& blob, const std::string& name, std::size_t i) {
  for (const auto& f : blob.fields) {
    if (f.name != name) continue;
    const std::uint8_t* p = blob.data.data() + i * blob.point_step + f.offset;
    if (f.datatype == pcl::PCLPointField::FLOAT64) {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
    EXPECT_EQ(f.datatype, pcl::PCLPointField::FLOAT32) << name;
    float v;
    std::memcpy(&v, p, 4);
    return v;
  }
  ADD_FAILURE() << "PCL found no field " << name;
  return 0.0;
}

std::uint8_t pclType(const pcl::PCLPointCloud2& blob, const std::string& name) {
  for (const auto& f : blob.fields)
    if (f.name == name) return f.datatype;
  return 0;
}

PointCloud ourCloud(unsigned seed, std::size_t n, const Eigen::Vector3d& offset) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> c(-40.0, 40.0);
  std::uniform_real_distribution<float> i(0.0f, 255.0f);
  PointCloud cloud;
  for (std::size_t k = 0; k < n; ++k) {
    cloud.points.push_back(test::floatExact(Eigen::Vector3d(c(rng), c(rng), c(rng))) + offset);
    cloud.intensity.push_back(i(rng));
  }
  return cloud;
}

TEST(CloudReadersWithPcl, PclReadsOurFloatPly) {
  const auto dir = freshDir();
  const PointCloud cloud = ourCloud(31, 400, Eigen::Vector3d::Zero());
  ASSERT_TRUE(writePointCloud(dir / "ours.ply", cloud));
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::PLYReader().read((dir / "ours.ply").string(), blob), 0);
  ASSERT_EQ(static_cast<std::size_t>(blob.width) * blob.height, cloud.size());
  EXPECT_EQ(pclType(blob, "x"), pcl::PCLPointField::FLOAT32);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_EQ(Eigen::Vector3d(pclValue(blob, "x", i), pclValue(blob, "y", i), pclValue(blob, "z", i)), cloud.points[i])
        << i;
    ASSERT_EQ(pclValue(blob, "intensity", i), cloud.intensity[i]) << i;
  }
}

TEST(CloudReadersWithPcl, PclReadsOurGroundLabelsAsAnUnsignedByteField) {
  const auto dir = freshDir();
  PointCloud cloud = ourCloud(33, 200, Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < cloud.size(); ++i)
    cloud.label.push_back(i % 3 ? PointLabel::Ground : PointLabel::NonGround);
  CloudWriteOptions options;
  options.label_field = LabelField::Ground;
  ASSERT_TRUE(writePointCloud(dir / "ground.pcd", cloud, options));
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::PCDReader().read((dir / "ground.pcd").string(), blob), 0);
  ASSERT_EQ(static_cast<std::size_t>(blob.width) * blob.height, cloud.size());
  const auto field =
      std::find_if(blob.fields.begin(), blob.fields.end(), [](const auto& f) { return f.name == "ground"; });
  ASSERT_NE(field, blob.fields.end());
  EXPECT_EQ(field->datatype, pcl::PCLPointField::UINT8);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_EQ(Eigen::Vector3d(pclValue(blob, "x", i), pclValue(blob, "y", i), pclValue(blob, "z", i)), cloud.points[i])
        << i;
    const std::uint8_t ground = blob.data[i * blob.point_step + field->offset];
    ASSERT_EQ(ground, cloud.label[i] == PointLabel::Ground ? 1 : 0) << i;
  }
}

TEST(CloudReadersWithPcl, PclReadsOurDoublePlyOfAGeoreferencedMap) {
  const auto dir = freshDir();
  const PointCloud cloud = ourCloud(32, 300, Eigen::Vector3d(451234.123456789, 5401234.987654321, 311.7));
  ASSERT_TRUE(writePointCloud(dir / "map.ply", cloud));
  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::PLYReader().read((dir / "map.ply").string(), blob), 0);
  ASSERT_EQ(static_cast<std::size_t>(blob.width) * blob.height, cloud.size());
  EXPECT_EQ(pclType(blob, "x"), pcl::PCLPointField::FLOAT64);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    ASSERT_EQ(Eigen::Vector3d(pclValue(blob, "x", i), pclValue(blob, "y", i), pclValue(blob, "z", i)), cloud.points[i])
        << i;
}

class PlyFromPcl : public ::testing::TestWithParam<bool> {};  // true: binary

TEST_P(PlyFromPcl, WeReadWhatPclWritesAsPclReadsIt) {
  const auto dir = freshDir();
  const auto cloud = randomPclCloud(33, 500);
  const std::string file = (dir / "pcl.ply").string();
  ASSERT_EQ(GetParam() ? pcl::io::savePLYFileBinary(file, cloud) : pcl::io::savePLYFileASCII(file, cloud), 0);
  pcl::PointCloud<pcl::PointXYZI> oracle;
  ASSERT_EQ(pcl::io::loadPLYFile(file, oracle), 0);
  ASSERT_EQ(oracle.size(), cloud.size());

  auto ours = readPointCloud(file);
  ASSERT_TRUE(ours) << ours.message();
  ASSERT_EQ(ours->cloud.size(), oracle.size());
  ASSERT_TRUE(ours->cloud.hasIntensity());
  for (std::size_t i = 0; i < oracle.size(); ++i) {
    const Eigen::Vector3d& p = ours->cloud.points[i];
    ASSERT_EQ(static_cast<float>(p.x()), oracle[i].x) << i;
    ASSERT_EQ(static_cast<float>(p.y()), oracle[i].y) << i;
    ASSERT_EQ(static_cast<float>(p.z()), oracle[i].z) << i;
    ASSERT_EQ(ours->cloud.intensity[i], oracle[i].intensity) << i;
    if (GetParam()) {
      ASSERT_EQ(p, Eigen::Vector3d(cloud[i].x, cloud[i].y, cloud[i].z)) << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BothEncodings, PlyFromPcl, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "Binary" : "Ascii"; });

TEST(CloudReadersWithPcl, BigEndianPlyReadsLikePclReadsIt) {
  const auto dir = freshDir();
  const std::size_t n = 64;
  std::string bytes = "ply\nformat binary_big_endian 1.0\nelement vertex " + std::to_string(n) +
                      "\nproperty float x\nproperty float y\nproperty float z\nproperty float intensity\nend_header\n";
  std::mt19937 rng(34);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  for (std::size_t i = 0; i < 4 * n; ++i) {
    const float v = u(rng);
    char b[4];
    std::memcpy(b, &v, 4);
    std::reverse(b, b + 4);
    bytes.append(b, 4);
  }
  const std::string file = (dir / "be.ply").string();
  test::writeText(file, bytes);
  pcl::PointCloud<pcl::PointXYZI> oracle;
  ASSERT_EQ(pcl::io::loadPLYFile(file, oracle), 0);
  auto ours = readPointCloud(file);
  ASSERT_TRUE(ours) << ours.message();
  ASSERT_EQ(ours->cloud.size(), oracle.size());
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(ours->cloud.points[i], Eigen::Vector3d(oracle[i].x, oracle[i].y, oracle[i].z)) << i;
    ASSERT_EQ(ours->cloud.intensity[i], oracle[i].intensity) << i;
  }
}

TEST(CloudReadersWithPcl, OrganisedPcdNanPointsAreSkippedAsPclCountsThem) {
  const auto dir = freshDir();
  pcl::PointCloud<pcl::PointXYZI> organised = randomPclCloud(35, 40 * 16);
  organised.width = 40;
  organised.height = 16;
  organised.is_dense = false;
  std::mt19937 rng(36);
  std::bernoulli_distribution missing(0.3);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (auto& p : organised.points)
    if (missing(rng)) p.x = p.y = p.z = nan;
  const std::string file = (dir / "organised.pcd").string();
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(file, organised), 0);

  pcl::PointCloud<pcl::PointXYZI> oracle;
  ASSERT_EQ(pcl::io::loadPCDFile(file, oracle), 0);
  std::vector<pcl::PointXYZI> finite;
  for (const auto& p : oracle.points)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) finite.push_back(p);
  ASSERT_LT(finite.size(), oracle.size());

  auto ours = readPointCloud(file);
  ASSERT_TRUE(ours) << ours.message();
  EXPECT_EQ(ours->num_records, oracle.size());
  EXPECT_EQ(ours->num_skipped_non_finite, oracle.size() - finite.size());
  ASSERT_EQ(ours->cloud.size(), finite.size());
  for (std::size_t i = 0; i < finite.size(); ++i) {
    ASSERT_EQ(ours->cloud.points[i], Eigen::Vector3d(finite[i].x, finite[i].y, finite[i].z)) << i;
    ASSERT_EQ(ours->cloud.intensity[i], finite[i].intensity) << i;
  }

  CloudReadOptions strict;
  strict.skip_non_finite = false;
  auto rejected = readPointCloud(file, strict);
  ASSERT_FALSE(rejected);
  EXPECT_NE(rejected.message().find(file + ": binary_compressed point "), std::string::npos) << rejected.message();
}

}  // namespace
}  // namespace tilam
