// PCL as the oracle for our PCD codec: PCL reads what we write, we read what PCL writes (ascii, binary,
// binary_compressed, with PCL's padding and field layout).

#include <gtest/gtest.h>

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cstring>
#include <random>

#include "io_test_util.h"
#include "pcl_test_util.h"
#include "tilam/io/pcd.h"

namespace tilam {
namespace {

using test::freshDir;

pcl::PointCloud<pcl::PointXYZI> randomPclCloud(unsigned seed, std::size_t n) {
  return test::randomPclCloud(seed, n, 20.0f, 255.0f);
}

TEST(PcdWithPcl, PclReadsOurBinaryFile) {
  const auto dir = freshDir();
  std::mt19937 rng(11);
  const Scan scan = test::makeRawScan(rng, 300, ScanAngleConvention::PaperText, /*labels=*/true);
  ASSERT_TRUE(writeScanPcd(dir / "ours.pcd", scan));

  pcl::PCLPointCloud2 blob;
  ASSERT_EQ(pcl::PCDReader().read((dir / "ours.pcd").string(), blob), 0);
  ASSERT_EQ(blob.fields.size(), 9u);
  EXPECT_EQ(blob.fields[7].name, "line");
  EXPECT_EQ(blob.fields[7].datatype, pcl::PCLPointField::INT32);
  EXPECT_EQ(blob.fields[8].name, "true_ground");
  EXPECT_EQ(blob.fields[8].datatype, pcl::PCLPointField::UINT8);

  pcl::PointCloud<pcl::PointXYZI> cloud;
  pcl::fromPCLPointCloud2(blob, cloud);
  ASSERT_EQ(cloud.size(), scan.cloud_L.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    ASSERT_EQ(static_cast<double>(cloud[i].x), scan.cloud_L.points[i].x()) << i;
    ASSERT_EQ(static_cast<double>(cloud[i].y), scan.cloud_L.points[i].y()) << i;
    ASSERT_EQ(static_cast<double>(cloud[i].z), scan.cloud_L.points[i].z()) << i;
    ASSERT_EQ(cloud[i].intensity, scan.cloud_L.intensity[i]) << i;
  }
}

enum class Writer { Ascii, Binary, BinaryCompressed };

class PcdFromPcl : public ::testing::TestWithParam<Writer> {};

TEST_P(PcdFromPcl, WeReadWhatPclWrites) {
  const auto dir = freshDir();
  const auto cloud = randomPclCloud(12, 500);
  const std::string file = (dir / "pcl.pcd").string();
  switch (GetParam()) {
    case Writer::Ascii:
      ASSERT_EQ(pcl::io::savePCDFileASCII(file, cloud), 0);
      break;
    case Writer::Binary:
      ASSERT_EQ(pcl::io::savePCDFileBinary(file, cloud), 0);
      break;
    case Writer::BinaryCompressed:
      ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(file, cloud), 0);
      break;
  }
  auto scan = readScanPcd(file, ScanAngleConvention::PaperEquations);
  ASSERT_TRUE(scan) << scan.message();
  ASSERT_EQ(scan->cloud_L.size(), cloud.size());
  ASSERT_TRUE(scan->cloud_L.hasIntensity());
  // PCL's ascii writer prints 8 significant digits, one short of a float's 9: allow the last digit.
  const double tolerance = GetParam() == Writer::Ascii ? 1e-6 : 0.0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d expected(cloud[i].x, cloud[i].y, cloud[i].z);
    ASSERT_LE((scan->cloud_L.points[i] - expected).cwiseAbs().maxCoeff(), tolerance * 20.0) << i;
    ASSERT_LE(std::abs(scan->cloud_L.intensity[i] - cloud[i].intensity), tolerance * 255.0) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, PcdFromPcl,
                         ::testing::Values(Writer::Ascii, Writer::Binary, Writer::BinaryCompressed),
                         [](const auto& info) {
                           switch (info.param) {
                             case Writer::Ascii:
                               return "Ascii";
                             case Writer::Binary:
                               return "Binary";
                             case Writer::BinaryCompressed:
                               break;
                           }
                           return "BinaryCompressed";
                         });

// A binary file with a padding field "_" (older PCL writers emit them): x y z _ (4 bytes) intensity.
// (binary_compressed files are not tested with padding: PCL's writers never emit it there, and PCL's own
// reader disagrees with itself about the size of such data.)
std::string paddedBinaryFile(std::size_t n) {
  std::string out =
      "VERSION 0.7\nFIELDS x y z _ intensity\nSIZE 4 4 4 1 4\nTYPE F F F U F\nCOUNT 1 1 1 4 1\n"
      "WIDTH " +
      std::to_string(n) + "\nHEIGHT 1\nPOINTS " + std::to_string(n) + "\nDATA binary\n";
  for (std::size_t i = 0; i < n; ++i) {
    for (int f : {0, 1, 2, 3}) {
      if (f == 3) out.append("\xAA\xBB\xCC\xDD", 4);  // the padding
      const float v = static_cast<float>(i) * 1.25f + static_cast<float>(f);
      out.append(reinterpret_cast<const char*>(&v), 4);
    }
  }
  return out;
}

TEST(PcdWithPcl, PaddingFieldsAreReadLikePclReadsThem) {
  const auto dir = freshDir();
  const std::string file = (dir / "padded.pcd").string();
  test::writeText(file, paddedBinaryFile(50));
  pcl::PointCloud<pcl::PointXYZI> oracle;
  ASSERT_EQ(pcl::io::loadPCDFile(file, oracle), 0);
  auto scan = readScanPcd(file, ScanAngleConvention::PaperEquations);
  ASSERT_TRUE(scan) << scan.message();
  ASSERT_EQ(scan->cloud_L.size(), oracle.size());
  for (std::size_t i = 0; i < oracle.size(); ++i) {
    ASSERT_EQ(scan->cloud_L.points[i], Eigen::Vector3d(oracle[i].x, oracle[i].y, oracle[i].z)) << i;
    ASSERT_EQ(scan->cloud_L.intensity[i], oracle[i].intensity) << i;
  }
  EXPECT_EQ(scan->cloud_L.points[7], Eigen::Vector3d(8.75, 9.75, 10.75));
  EXPECT_EQ(scan->cloud_L.intensity[7], 11.75f);
}

TEST(PcdWithPcl, NanPointInOrganizedPclCloudIsRejectedNamingIt) {
  const auto dir = freshDir();
  pcl::PointCloud<pcl::PointXYZ> cloud(4, 3);  // organized 4 x 3
  for (auto& p : cloud) p = pcl::PointXYZ(1.0f, 2.0f, 3.0f);
  cloud.is_dense = false;
  cloud.at(3, 1).x = std::numeric_limits<float>::quiet_NaN();  // point index 1 * 4 + 3 = 7
  ASSERT_EQ(pcl::io::savePCDFileBinary((dir / "organized.pcd").string(), cloud), 0);
  auto scan = readScanPcd(dir / "organized.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_NE(scan.message().find("point 7: x is nan"), std::string::npos) << scan.message();
  EXPECT_NE(scan.message().find("organized.pcd: byte "), std::string::npos) << scan.message();
}

TEST(PcdWithPcl, CorruptCompressedBlockIsAnErrorNotGarbage) {
  const auto dir = freshDir();
  const std::string file = (dir / "c.pcd").string();
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(file, randomPclCloud(13, 200)), 0);
  std::string bytes = test::readText(file);
  auto header = parsePcdHeader(bytes, file);
  ASSERT_TRUE(header) << header.message();
  // Claim a shorter LZF block than PCL wrote: it can no longer expand to the announced size.
  std::uint32_t compressed = 0;
  std::memcpy(&compressed, &bytes[header->data_offset], 4);
  compressed -= 16;
  std::memcpy(&bytes[header->data_offset], &compressed, 4);
  auto scan = parseScanPcd(bytes, "c.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_NE(scan.message().find("c.pcd: byte " + std::to_string(header->data_offset + 8) +
                                ": corrupt binary_compressed data"),
            std::string::npos)
      << scan.message();
}

TEST(PcdWithPcl, TruncatedCompressedFileNamesSizes) {
  const auto dir = freshDir();
  const std::string file = (dir / "c.pcd").string();
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(file, randomPclCloud(14, 200)), 0);
  const std::string bytes = test::readText(file);
  auto scan = parseScanPcd(bytes.substr(0, bytes.size() - 10), "c.pcd", ScanAngleConvention::PaperEquations);
  ASSERT_FALSE(scan);
  EXPECT_NE(scan.message().find("c.pcd: truncated: binary_compressed data needs "), std::string::npos)
      << scan.message();
}

}  // namespace
}  // namespace tilam
