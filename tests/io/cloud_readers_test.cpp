// Point cloud readers and writers: real third-party files (real_data.h, TILAM_TEST_DATA_DIR, checked
// against their READMEs and raw bytes/text), round trips, the 3DTK frame and pose conventions, and every kind
// of bad input. PCL as an oracle is in cloud_readers_pcl_test.cpp.

#include "tilam/io/cloud_readers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>

#include "io_test_util.h"
#include "real_data.h"

namespace tilam {
namespace {

namespace fs = std::filesystem;
using test::floatExact;
using test::freshDir;
using test::readText;
using test::writeText;

#define EXPECT_HAS(text, part) EXPECT_NE((text).find(part), std::string::npos) << "in: " << (text)

const fs::path kData = test::realDataDir();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

LoadedCloud readOk(const fs::path& path, const CloudReadOptions& options = {}) {
  auto r = readPointCloud(path, options);
  EXPECT_TRUE(r) << r.message();
  return r ? std::move(*r) : LoadedCloud{};
}

std::string parseError(const std::string& bytes, const std::string& source, CloudFormat format,
                       const CloudReadOptions& options = {}) {
  auto r = parsePointCloud(bytes, source, format, options);
  EXPECT_FALSE(r) << source << " parsed, expected an error";
  return r ? std::string() : r.message();
}

struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = -Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  double max_range = 0.0;
  double max_xy_range = 0.0;  // horizontal
};
Box boundingBox(const PointCloud& cloud) {
  Box b;
  for (const auto& p : cloud.points) {
    b.min = b.min.cwiseMin(p);
    b.max = b.max.cwiseMax(p);
    b.max_range = std::max(b.max_range, p.norm());
    b.max_xy_range = std::max(b.max_xy_range, p.head<2>().norm());
  }
  return b;
}

template <class T>
T rawValue(const std::string& bytes, std::size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof(T));
  return v;
}

// A float-exact random cloud, optionally with intensities, lines and labels.
PointCloud randomCloud(unsigned seed, std::size_t n, double extent_m, bool intensity, bool extras = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> c(-extent_m, extent_m), i(0.0, 255.0);
  std::uniform_int_distribution<int> label(-1, 1), line(0, 500);
  PointCloud cloud;
  for (std::size_t k = 0; k < n; ++k) {
    cloud.points.emplace_back(floatExact(c(rng)), floatExact(c(rng)), floatExact(c(rng)));
    if (intensity) cloud.intensity.push_back(static_cast<float>(i(rng)));
    if (extras) {
      cloud.line.push_back(line(rng));
      cloud.label.push_back(static_cast<PointLabel>(label(rng)));
    }
  }
  return cloud;
}

void expectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.points[i], b.points[i]) << "point " << i;
  EXPECT_EQ(a.intensity, b.intensity);
  EXPECT_EQ(a.line, b.line);
  EXPECT_EQ(a.label, b.label);
}

// ---------------------------------------------------------------------------------------------------------
// Formats

TEST(CloudFormat, FromExtensionIsCaseInsensitive) {
  EXPECT_EQ(cloudFormatFromPath("a/b.pcd"), CloudFormat::Pcd);
  EXPECT_EQ(cloudFormatFromPath("B.PLY"), CloudFormat::Ply);
  EXPECT_EQ(cloudFormatFromPath("000000.bin"), CloudFormat::KittiBin);
  EXPECT_EQ(cloudFormatFromPath("scan000.3d"), CloudFormat::Uos3d);
  EXPECT_EQ(cloudFormatFromPath("c.csv"), CloudFormat::Csv);
  EXPECT_EQ(cloudFormatFromPath("c.XYZ"), CloudFormat::Csv);
  EXPECT_EQ(cloudFormatFromPath("c.txt"), CloudFormat::Csv);
  EXPECT_EQ(cloudFormatFromPath("c.las"), std::nullopt);
  EXPECT_EQ(cloudFormatFromPath("noextension"), std::nullopt);
}

TEST(CloudFormat, NamesRoundTrip) {
  for (CloudFormat f :
       {CloudFormat::Pcd, CloudFormat::Ply, CloudFormat::KittiBin, CloudFormat::Uos3d, CloudFormat::Csv})
    EXPECT_EQ(cloudFormatFromString(toString(f)), f) << toString(f);
  EXPECT_EQ(cloudFormatFromString("PCD"), std::nullopt);
}

TEST(CloudRead, UnknownExtensionIsAnErrorNamingFileAndExtension) {
  auto r = readPointCloud("/nonexistent/cloud.las");
  ASSERT_FALSE(r);
  EXPECT_HAS(r.message(), "/nonexistent/cloud.las: unknown point cloud extension '.las'");
}

TEST(CloudRead, ForcedFormatOverridesExtension) {
  const auto dir = freshDir();
  writeText(dir / "points.dat", "1 2 3\n4 5 6\n");
  CloudReadOptions options;
  options.format = CloudFormat::Csv;
  const LoadedCloud c = readOk(dir / "points.dat", options);
  ASSERT_EQ(c.cloud.size(), 2u);
  EXPECT_EQ(c.cloud.points[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(c.format, CloudFormat::Csv);
}

TEST(CloudRead, MissingFileNamesPath) {
  auto r = readPointCloud("/nonexistent/dir/a.pcd");
  ASSERT_FALSE(r);
  EXPECT_HAS(r.message(), "/nonexistent/dir/a.pcd: cannot open");
}

TEST(CloudRead, EmptyFileOfEveryFormatIsAnErrorNamingTheFile) {
  for (CloudFormat f :
       {CloudFormat::Pcd, CloudFormat::Ply, CloudFormat::KittiBin, CloudFormat::Uos3d, CloudFormat::Csv}) {
    const std::string message = parseError("", "empty." + std::string(toString(f)), f);
    EXPECT_EQ(message.rfind("empty." + std::string(toString(f)) + ":", 0), 0u) << message;
  }
  EXPECT_EQ(parseError("", "e.csv", CloudFormat::Csv), "e.csv: no points (0 record(s))");
  EXPECT_EQ(parseError("\n\n# only a comment\n", "e.xyz", CloudFormat::Csv), "e.xyz: no points (0 record(s))");
  EXPECT_EQ(parseError("", "e.bin", CloudFormat::KittiBin), "e.bin: no points (0 record(s))");
}

TEST(CloudReadOptions, ValidateRejectsBadRanges) {
  CloudReadOptions o;
  EXPECT_TRUE(o.validate());
  o.uos_min_range_cm = 100.0;
  o.uos_max_range_cm = 50.0;
  EXPECT_FALSE(o.validate());
  o.uos_min_range_cm = kNaN;
  EXPECT_FALSE(o.validate());
  auto r = parsePointCloud("1 2 3\n", "a.3d", CloudFormat::Uos3d, o);
  ASSERT_FALSE(r);
  EXPECT_HAS(r.message(), "a.3d: cloud read options: uos_min_range_cm");
}

// ---------------------------------------------------------------------------------------------------------
// Real data, read in place

TEST(RealData, KoidePcdMatchesReadmeCountBoundsAndRawBytes) {
  TILAM_REQUIRE_REAL_DATA("koide3-gicp-pair");
  const fs::path file = kData / "koide3-gicp-pair" / "251370668.pcd";
  const LoadedCloud c = readOk(file);
  ASSERT_EQ(c.cloud.size(), 69088u);  // README: 69088 points, x y z intensity float32
  EXPECT_EQ(c.num_records, 69088u);
  EXPECT_EQ(c.num_skipped_non_finite, 0u);
  ASSERT_TRUE(c.cloud.hasIntensity());
  EXPECT_FALSE(c.cloud.hasLabel());
  // README: x[-23.3,19.0] y[-74.7,8.9] z[-3.0,10.8] m, max range 76.8 m (one decimal; the range is the
  // horizontal one, the 3D maximum is 77.6 m).
  const Box b = boundingBox(c.cloud);
  EXPECT_NEAR(b.min.x(), -23.3, 0.05);
  EXPECT_NEAR(b.max.x(), 19.0, 0.05);
  EXPECT_NEAR(b.min.y(), -74.7, 0.05);
  EXPECT_NEAR(b.max.y(), 8.9, 0.05);
  EXPECT_NEAR(b.min.z(), -3.0, 0.05);
  EXPECT_NEAR(b.max.z(), 10.8, 0.05);
  EXPECT_NEAR(b.max_xy_range, 76.8, 0.05);
  // First and last point against the raw binary data.
  const std::string raw = readText(file);
  const std::size_t data = raw.find("DATA binary\n") + std::string("DATA binary\n").size();
  for (std::size_t i : {std::size_t{0}, std::size_t{69087}}) {
    const std::size_t at = data + 16 * i;
    EXPECT_EQ(c.cloud.points[i],
              Eigen::Vector3d(rawValue<float>(raw, at), rawValue<float>(raw, at + 4), rawValue<float>(raw, at + 8)));
    EXPECT_EQ(c.cloud.intensity[i], rawValue<float>(raw, at + 12));
  }
}

TEST(RealData, CarCloud400CsvWithHeaderAndSpacesAroundCommas) {
  TILAM_REQUIRE_REAL_DATA("libpointmatcher-car-pair");
  const LoadedCloud c = readOk(kData / "libpointmatcher-car-pair" / "car_cloud400.csv");
  ASSERT_EQ(c.cloud.size(), 24989u);  // README: header "x,y,z,nx,ny,nz", 24989 rows
  EXPECT_FALSE(c.cloud.hasIntensity());
  // First and last rows of the raw text.
  EXPECT_EQ(c.cloud.points.front(), Eigen::Vector3d(-3.5376, 0.639553, -1.37678));
  EXPECT_EQ(c.cloud.points.back(), Eigen::Vector3d(-0.0559087, 1.29374, 6.64353));
  EXPECT_LT(boundingBox(c.cloud).max_range, 80.0);  // README: max ~74 m
}

TEST(RealData, CarCloud401WhitespaceWithoutHeader) {
  TILAM_REQUIRE_REAL_DATA("libpointmatcher-car-pair");
  const LoadedCloud c = readOk(kData / "libpointmatcher-car-pair" / "car_cloud401.csv");
  ASSERT_EQ(c.cloud.size(), 25193u);  // README: no header, 25193 rows
  EXPECT_EQ(c.cloud.points[0], Eigen::Vector3d(2.6247663e+00, 5.2711742e-02, -1.0169336e+00));
  EXPECT_EQ(c.cloud.points[2], Eigen::Vector3d(2.7682294e+00, 5.5536428e-02, -1.0077459e+00));
  EXPECT_LT(boundingBox(c.cloud).max_range, 80.0);
}

TEST(RealData, KittiBinMatchesReadmeCountAndRawRecords) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  const fs::path file = kData / "kitti00-semantickitti-6frames" / "000000.bin";
  const LoadedCloud c = readOk(file);
  ASSERT_EQ(c.cloud.size(), 124668u);  // README: 124668 points
  ASSERT_TRUE(c.cloud.hasIntensity());
  const std::string raw = readText(file);
  for (std::size_t i : {std::size_t{0}, std::size_t{1}, std::size_t{124667}}) {
    EXPECT_EQ(c.cloud.points[i], Eigen::Vector3d(rawValue<float>(raw, 16 * i), rawValue<float>(raw, 16 * i + 4),
                                                 rawValue<float>(raw, 16 * i + 8)));
    EXPECT_EQ(c.cloud.intensity[i], rawValue<float>(raw, 16 * i + 12));
  }
  for (float r : c.cloud.intensity) ASSERT_TRUE(r >= 0.0f && r <= 1.0f) << r;  // KITTI reflectance in [0, 1]
  EXPECT_LT(boundingBox(c.cloud).max_range, 130.0);                            // HDL-64E: 120 m
}

// Brute-force oracle for the uos range filter: the raw text through an independent stream parser.
std::size_t countInRange(const std::string& text, double min_cm, double max_cm) {
  std::istringstream in(text);
  double x, y, z;
  std::size_t n = 0;
  while (in >> x >> y >> z) {
    const double r = std::sqrt(x * x + y * y + z * z);
    if (r > min_cm && r < max_cm) ++n;
  }
  return n;
}

TEST(RealData, UosScanRangeFilterMatchesReadmeCounts) {
  TILAM_REQUIRE_REAL_DATA("3dtk-dat-uos");
  const fs::path file = kData / "3dtk-dat-uos" / "scan000.3d";
  const LoadedCloud c = readOk(file);
  EXPECT_EQ(c.num_records, 81360u);               // README: 81360 lines
  EXPECT_EQ(c.cloud.size(), 77614u);              // README: 77614 valid points
  EXPECT_EQ(c.num_skipped_range, 2265u + 1481u);  // README: 2265 closer than 48 cm, 1481 at max range
  EXPECT_EQ(c.format, CloudFormat::Uos3d);
  EXPECT_HAS(c.frame_note, "3DTK");
  for (const auto& p : c.cloud.points) {
    ASSERT_GT(p.norm(), 0.48);
    ASSERT_LT(p.norm(), 32.75);
  }

  // 3DTK's own max=3276 keeps the 76 saturated returns at 3275.8-3275.9 cm (see CloudReadOptions).
  CloudReadOptions literal;
  literal.uos_max_range_cm = 3276.0;
  const std::string text = readText(file);
  EXPECT_EQ(readOk(file, literal).cloud.size(), countInRange(text, 48.0, 3276.0));
  EXPECT_EQ(countInRange(text, 48.0, 3276.0), 77614u + 76u);
  EXPECT_EQ(countInRange(text, 48.0, 3275.0), 77614u);
}

TEST(RealData, UosScanWithoutFilterKeepsEveryLineInOurFrame) {
  TILAM_REQUIRE_REAL_DATA("3dtk-dat-uos");
  CloudReadOptions all;
  all.uos_range_filter = false;
  const LoadedCloud c = readOk(kData / "3dtk-dat-uos" / "scan000.3d", all);
  ASSERT_EQ(c.cloud.size(), 81360u);
  EXPECT_EQ(c.num_skipped_range, 0u);
  // Lines 1 and 2 of the file: "10.1 0 0" and "10.0996 -0.0662149 0.0581712" (cm, x right, y up, z forward).
  EXPECT_NEAR((c.cloud.points[0] - Eigen::Vector3d(0.0, -0.101, 0.0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((c.cloud.points[1] - Eigen::Vector3d(0.000581712, -0.100996, -0.000662149)).norm(), 0.0, 1e-15);
}

TEST(RealData, UosPoseOfScan001InOurFrame) {
  TILAM_REQUIRE_REAL_DATA("3dtk-dat-uos");
  auto T = readUosPose(kData / "3dtk-dat-uos" / "scan001.pose");
  ASSERT_TRUE(T) << T.message();
  // README: "-3.10605 -7.50803 156.917" cm (x right, y up, z forward): 1.57 m forward, 3 cm left, 7.5 cm down.
  EXPECT_NEAR((T->translation() - Eigen::Vector3d(1.56917, 0.0310605, -0.0750803)).norm(), 0.0, 1e-12);
  const Eigen::Vector3d theta = Eigen::Vector3d(1.35694, -0.852409, -0.56224) * M_PI / 180.0;
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(theta.x(), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(-theta.y(), Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-theta.z(), Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_LT((T->linear() - expected).norm(), 1e-12);

  auto T0 = readUosPose(kData / "3dtk-dat-uos" / "scan000.pose");  // "0 0 0 / -0 0 -0"
  ASSERT_TRUE(T0) << T0.message();
  EXPECT_TRUE(T0->isApprox(Eigen::Isometry3d::Identity()));
}

// ---------------------------------------------------------------------------------------------------------
// 3DTK frame and pose conventions

TEST(UosFrame, AxesMapPhysicalDirectionsAndAreAReflection) {
  const Eigen::Matrix3d A = uosAxesToOurs();
  // 3DTK coordinates of the physical directions right, up, forward, and ours.
  EXPECT_EQ(A * Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, -1, 0));  // right = -y (left)
  EXPECT_EQ(A * Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1));   // up
  EXPECT_EQ(A * Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 0));   // forward
  EXPECT_TRUE((A * A.transpose()).isIdentity());
  // Left-handed coordinates to right-handed ones of the same space: the map reverses orientation (det -1);
  // a proper rotation would mirror the scene.
  EXPECT_DOUBLE_EQ(A.determinant(), -1.0);
  // The 3DTK basis is left-handed in our coordinates: right x up = backward, not forward.
  EXPECT_EQ((A.col(0)).cross(A.col(1)), -A.col(2));
  EXPECT_EQ(pointFromUos(Eigen::Vector3d(100, 200, 300)), Eigen::Vector3d(3, -1, 2));
}

// 3DTK's EulerToMatrix4 (include/slam6d/globals.icc), element by element (column-major), applied as
// transform3: the oracle for uosPoseToOurs.
Eigen::Vector3d tdtkTransform(const Eigen::Vector3d& pos, const Eigen::Vector3d& theta_rad, const Eigen::Vector3d& p) {
  const double sx = std::sin(theta_rad[0]), cx = std::cos(theta_rad[0]);
  const double sy = std::sin(theta_rad[1]), cy = std::cos(theta_rad[1]);
  const double sz = std::sin(theta_rad[2]), cz = std::cos(theta_rad[2]);
  double m[16];
  m[0] = cy * cz;
  m[1] = sx * sy * cz + cx * sz;
  m[2] = -cx * sy * cz + sx * sz;
  m[3] = 0.0;
  m[4] = -cy * sz;
  m[5] = -sx * sy * sz + cx * cz;
  m[6] = cx * sy * sz + sx * cz;
  m[7] = 0.0;
  m[8] = sy;
  m[9] = -sx * cy;
  m[10] = cx * cy;
  m[11] = 0.0;
  m[12] = pos[0];
  m[13] = pos[1];
  m[14] = pos[2];
  m[15] = 1.0;
  return Eigen::Vector3d(p[0] * m[0] + p[1] * m[4] + p[2] * m[8] + m[12],
                         p[0] * m[1] + p[1] * m[5] + p[2] * m[9] + m[13],
                         p[0] * m[2] + p[1] * m[6] + p[2] * m[10] + m[14]);
}

TEST(UosPose, AgreesWith3dtkEulerToMatrix4ForRandomPoses) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-180.0, 180.0), position(-5000.0, 5000.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d pos(position(rng), position(rng), position(rng));
    const Eigen::Vector3d theta_deg(angle(rng), angle(rng), angle(rng));
    const Eigen::Isometry3d T = uosPoseToOurs(pos, theta_deg);
    ASSERT_NEAR(T.linear().determinant(), 1.0, 1e-12);
    ASSERT_TRUE((T.linear() * T.linear().transpose()).isIdentity(1e-12));
    const Eigen::Vector3d p_cm(position(rng), position(rng), position(rng));
    const Eigen::Vector3d world_3dtk = tdtkTransform(pos, theta_deg * M_PI / 180.0, p_cm);
    ASSERT_LT((T * pointFromUos(p_cm) - pointFromUos(world_3dtk)).norm(), 1e-9) << k;
  }
}

TEST(UosPose, HandComputedQuarterTurns) {
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  // theta_y = 90 deg about 3DTK's up axis: Ry(90) takes forward (0,0,1) to (1,0,0) = right, so the scanner
  // turned right: yaw -90 deg in our frame, forward -> -y.
  const Eigen::Isometry3d yaw = uosPoseToOurs(zero, Eigen::Vector3d(0, 90, 0));
  EXPECT_LT((yaw.linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d(0, -1, 0)).norm(), 1e-15);
  EXPECT_LT((yaw.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
  // theta_x = 90 deg about 3DTK's right axis: Rx(90) takes up (0,1,0) to (0,0,1) = forward.
  const Eigen::Isometry3d pitch = uosPoseToOurs(zero, Eigen::Vector3d(90, 0, 0));
  EXPECT_LT((pitch.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  // theta_z = 90 deg about 3DTK's forward axis: Rz(90) takes right (1,0,0) to (0,1,0) = up.
  const Eigen::Isometry3d roll = uosPoseToOurs(zero, Eigen::Vector3d(0, 0, 90));
  EXPECT_LT((roll.linear() * Eigen::Vector3d(0, -1, 0) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
  // Translation: 100 cm right, 50 cm up, 200 cm forward.
  EXPECT_EQ(uosPoseToOurs(Eigen::Vector3d(100, 50, 200), Eigen::Vector3d::Zero()).translation(),
            Eigen::Vector3d(2.0, -1.0, 0.5));
}

TEST(UosPose, BadFilesNameLineOrCount) {
  auto r = parseUosPose("1 2 3\n4 5\n", "scan007.pose");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.message(),
            "scan007.pose: expected 6 numbers (x y z in cm, then theta_x theta_y theta_z in degrees), found 5");
  r = parseUosPose("1 2 3\n4 5 6\n7\n", "p.pose");
  ASSERT_FALSE(r);
  EXPECT_HAS(r.message(), "p.pose:3: expected 6 numbers");
  r = parseUosPose("1 2 3\n4 five 6\n", "p.pose");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.message(), "p.pose:2: expected a finite number, found 'five'");
  r = parseUosPose("1 2 nan\n4 5 6\n", "p.pose");
  ASSERT_FALSE(r);
  EXPECT_HAS(r.message(), "p.pose:1: expected a finite number, found 'nan'");
  EXPECT_FALSE(readUosPose("/nonexistent/scan000.pose"));
}

TEST(Uos, OldHeaderLineIsSkippedOnlyOnTheFirstLine) {
  CloudReadOptions all;
  all.uos_range_filter = false;
  auto r = parsePointCloud("360 x 225\n100 0 0\n", "scan.3d", CloudFormat::Uos3d, all);
  ASSERT_TRUE(r) << r.message();
  ASSERT_EQ(r->cloud.size(), 1u);
  EXPECT_EQ(r->cloud.points[0], Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(parseError("100 0 0\n360 x 225\n", "scan.3d", CloudFormat::Uos3d, all),
            "scan.3d:2: column 'y': expected a number, found 'x'");
}

TEST(Uos, BadLinesNameFileAndLine) {
  EXPECT_EQ(parseError("100 0 0\n100 0\n", "scan.3d", CloudFormat::Uos3d),
            "scan.3d:2: expected 3 values (x y z in cm), found 2");
  EXPECT_EQ(parseError("100 0 0\n\n100 0 1e\n", "scan.3d", CloudFormat::Uos3d),
            "scan.3d:3: column 'z': expected a number, found '1e'");
  CloudReadOptions strict;
  strict.skip_non_finite = false;
  EXPECT_HAS(parseError("100 0 0\nnan 0 0\n", "scan.3d", CloudFormat::Uos3d, strict),
             "scan.3d:2: point 1: expected finite values, found x y z = nan 0 0");
}

TEST(Uos, EverythingFilteredIsNoPoints) {
  EXPECT_EQ(parseError("10 0 0\n3276.5 0 0\n", "scan.3d", CloudFormat::Uos3d),
            "scan.3d: no points (2 record(s), 2 out of the range filter)");
}

// ---------------------------------------------------------------------------------------------------------
// Round trips

class CloudRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(CloudRoundTrip, FloatExactCloudWithIntensityReadsBackExactly) {
  const auto dir = freshDir();
  const fs::path file = dir / (std::string("cloud") + GetParam());
  const PointCloud cloud = randomCloud(21, 500, 50.0, /*intensity=*/true);
  ASSERT_TRUE(writePointCloud(file, cloud));
  const LoadedCloud back = readOk(file);
  expectSameCloud(cloud, back.cloud);
}

TEST_P(CloudRoundTrip, CloudWithoutIntensityReadsBackWithout) {
  const auto dir = freshDir();
  const fs::path file = dir / (std::string("cloud") + GetParam());
  const PointCloud cloud = randomCloud(22, 50, 5.0, /*intensity=*/false);
  ASSERT_TRUE(writePointCloud(file, cloud));
  expectSameCloud(cloud, readOk(file).cloud);
}

TEST_P(CloudRoundTrip, GeoreferencedCoordinatesAreKeptToTheLastBit) {
  const auto dir = freshDir();
  const fs::path file = dir / (std::string("map") + GetParam());
  PointCloud cloud = randomCloud(23, 100, 50.0, /*intensity=*/true);
  for (auto& p : cloud.points) p += Eigen::Vector3d(4.5e5 + 0.123456789, 5.4e6 + 0.987654321, 312.000001);
  ASSERT_TRUE(writePointCloud(file, cloud));
  expectSameCloud(cloud, readOk(file).cloud);
}

INSTANTIATE_TEST_SUITE_P(AllWriters, CloudRoundTrip, ::testing::Values(".pcd", ".ply", ".xyz", ".txt", ".csv"),
                         [](const auto& info) { return std::string(info.param + 1); });

TEST(CloudWrite, FloatPrecisionIsUsedUpTo1e4MetresWithinHalfAMillimetre) {
  PointCloud cloud;
  cloud.points = {{0.1, -0.2, 0.3}, {9999.999999, -9999.123456789, 1234.56789}};
  for (CloudFormat f : {CloudFormat::Pcd, CloudFormat::Ply}) {
    auto bytes = encodePointCloud(cloud, f);
    ASSERT_TRUE(bytes) << bytes.message();
    EXPECT_HAS(*bytes, f == CloudFormat::Pcd ? "SIZE 4 4 4\n" : "property float x\n");
    auto back = parsePointCloud(*bytes, "c", f);
    ASSERT_TRUE(back) << back.message();
    for (std::size_t i = 0; i < cloud.size(); ++i)
      EXPECT_LE((back->cloud.points[i] - cloud.points[i]).cwiseAbs().maxCoeff(), 0.49e-3) << i;
  }
  cloud.points.emplace_back(10000.5, 0.0, 0.0);
  for (CloudFormat f : {CloudFormat::Pcd, CloudFormat::Ply}) {
    auto bytes = encodePointCloud(cloud, f);
    ASSERT_TRUE(bytes) << bytes.message();
    EXPECT_HAS(*bytes, f == CloudFormat::Pcd ? "SIZE 8 8 8\n" : "property double x\n");
    auto back = parsePointCloud(*bytes, "c", f);
    ASSERT_TRUE(back) << back.message();
    EXPECT_EQ(back->cloud.points, cloud.points);
  }
}

TEST(CloudWrite, PcdKeepsLinesAndLabels) {
  const auto dir = freshDir();
  const PointCloud cloud = randomCloud(24, 300, 20.0, /*intensity=*/true, /*extras=*/true);
  ASSERT_TRUE(writePointCloud(dir / "c.pcd", cloud));
  EXPECT_HAS(readText(dir / "c.pcd"), "FIELDS x y z intensity line true_ground\n");
  expectSameCloud(cloud, readOk(dir / "c.pcd").cloud);
}

TEST(CloudWrite, PcdLabelsUnderTheGroundFieldReadBackAsLabels) {
  const auto dir = freshDir();
  const PointCloud cloud = randomCloud(25, 300, 20.0, /*intensity=*/true, /*extras=*/true);
  CloudWriteOptions options;
  options.label_field = LabelField::Ground;
  ASSERT_TRUE(writePointCloud(dir / "g.pcd", cloud, options));
  const std::string text = readText(dir / "g.pcd");
  EXPECT_HAS(text, "FIELDS x y z intensity line ground\n");
  EXPECT_EQ(text.find("true_ground"), std::string::npos);
  expectSameCloud(cloud, readOk(dir / "g.pcd").cloud);
  // The default stays true_ground (session scans do not change).
  auto bytes = encodePointCloud(cloud, CloudFormat::Pcd);
  ASSERT_TRUE(bytes) << bytes.message();
  EXPECT_HAS(*bytes, " true_ground\n");
}

TEST(CloudWrite, TextHeaderOnlyWhenNeeded) {
  PointCloud cloud;
  cloud.points = {{1.5, -2.25, 1e-3}};
  auto xyz = encodePointCloud(cloud, CloudFormat::Csv);
  ASSERT_TRUE(xyz);
  EXPECT_EQ(*xyz, "1.5 -2.25 0.001\n");
  cloud.intensity = {0.1f};
  xyz = encodePointCloud(cloud, CloudFormat::Csv);
  ASSERT_TRUE(xyz);
  EXPECT_EQ(*xyz, "x y z intensity\n1.5 -2.25 0.001 0.1\n");
  auto csv = encodePointCloud(cloud, CloudFormat::Csv, TextSeparator::Comma);
  ASSERT_TRUE(csv);
  EXPECT_EQ(*csv, "x,y,z,intensity\n1.5,-2.25,0.001,0.1\n");
}

TEST(CloudWrite, ErrorsNameFileAndPoint) {
  const auto dir = freshDir();
  PointCloud cloud;
  cloud.points = {{1, 2, 3}, {4, kNaN, 6}};
  Status s = writePointCloud(dir / "bad.ply", cloud);
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), (dir / "bad.ply").string() + ": point cloud: point 1 has a non-finite coordinate");
  cloud.points[1].y() = 5;
  cloud.intensity = {1.0f, std::numeric_limits<float>::infinity()};
  s = writePointCloud(dir / "bad.pcd", cloud);
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), "point 1: intensity inf is not finite");
  EXPECT_FALSE(fs::exists(dir / "bad.pcd"));
  s = writePointCloud(dir / "c.bin", randomCloud(1, 3, 1.0, false));
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), "c.bin: cannot write point clouds with extension '.bin'");
  s = writePointCloud(dir / "missing" / "c.pcd", randomCloud(1, 3, 1.0, false));
  ASSERT_FALSE(s);
  EXPECT_HAS(s.message(), (dir / "missing" / "c.pcd").string());
  EXPECT_FALSE(encodePointCloud(randomCloud(1, 3, 1.0, false), CloudFormat::KittiBin));
}

TEST(CloudWrite, OverwriteIsAtomicAndLeavesNoTempFiles) {
  const auto dir = freshDir();
  ASSERT_TRUE(writePointCloud(dir / "c.ply", randomCloud(2, 10, 1.0, true)));
  ASSERT_TRUE(writePointCloud(dir / "c.ply", randomCloud(3, 20, 1.0, true)));
  EXPECT_EQ(test::listDir(dir), std::vector<std::string>{"c.ply"});
  EXPECT_EQ(readOk(dir / "c.ply").cloud.size(), 20u);
}

// ---------------------------------------------------------------------------------------------------------
// Non-finite points

// An organised ascii PCD, 3 x 2, with NaN "no return" points at indices 1 and 4.
const std::string kOrganisedPcd =
    "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 3\n"
    "HEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\nDATA ascii\n"
    "1 2 3 10\nnan nan nan 0\n4 5 6 11\n7 8 9 12\nnan nan nan nan\n1 1 1 13\n";

TEST(NonFinite, OrganisedPcdNanPointsAreSkippedAndCounted) {
  auto r = parsePointCloud(kOrganisedPcd, "org.pcd", CloudFormat::Pcd);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->num_records, 6u);
  EXPECT_EQ(r->num_skipped_non_finite, 2u);
  ASSERT_EQ(r->cloud.size(), 4u);
  EXPECT_EQ(r->cloud.points[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(r->cloud.intensity, (std::vector<float>{10, 11, 12, 13}));
}

TEST(NonFinite, StrictReadNamesLineAndPointIndex) {
  CloudReadOptions strict;
  strict.skip_non_finite = false;
  EXPECT_EQ(parseError(kOrganisedPcd, "org.pcd", CloudFormat::Pcd, strict),
            "org.pcd:13: point 1: expected finite values, found x y z = nan nan nan, intensity = 0 "
            "(CloudReadOptions::skip_non_finite drops such points)");
  EXPECT_HAS(parseError("x,y,z\n1,2,3\n1,inf,3\n", "c.csv", CloudFormat::Csv, strict),
             "c.csv:3: point 1: expected finite values, found x y z = 1 inf 3");
}

TEST(NonFinite, AllNanIsNoPoints) {
  EXPECT_EQ(parseError("nan nan nan\nnan 0 0\n", "n.xyz", CloudFormat::Csv),
            "n.xyz: no points (2 record(s), 2 non-finite)");
}

TEST(NonFinite, KittiNanRecordNamesByteOffset) {
  std::string bytes(48, '\0');
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&bytes[16 + 4], &nan, 4);
  auto r = parsePointCloud(bytes, "k.bin", CloudFormat::KittiBin);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->cloud.size(), 2u);
  EXPECT_EQ(r->num_skipped_non_finite, 1u);
  CloudReadOptions strict;
  strict.skip_non_finite = false;
  EXPECT_HAS(parseError(bytes, "k.bin", CloudFormat::KittiBin, strict), "k.bin: byte 16: point 1: expected finite");
}

// ---------------------------------------------------------------------------------------------------------
// PCD specifics

std::string pcdHeader(const std::string& fields, const std::string& size, const std::string& type, std::size_t n,
                      const std::string& data) {
  std::string count;
  for (std::size_t i = 0, k = 0; i < fields.size(); ++i)
    if (i == 0 || fields[i] == ' ') count += (k++ == 0 ? "1" : " 1");
  return "VERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type + "\nCOUNT " + count + "\nWIDTH " +
         std::to_string(n) + "\nHEIGHT 1\nPOINTS " + std::to_string(n) + "\nDATA " + data + "\n";
}

TEST(PcdCloud, IntegerGroundFieldGivesLabels) {
  const std::string text =
      pcdHeader("x y z ground", "4 4 4 1", "F F F U", 3, "ascii") + "1 2 3 1\n4 5 6 0\n7 8 9 255\n";
  auto r = parsePointCloud(text, "g.pcd", CloudFormat::Pcd);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->cloud.label, (std::vector<PointLabel>{PointLabel::Ground, PointLabel::NonGround, PointLabel::Unknown}));
  EXPECT_FALSE(r->cloud.hasIntensity());
}

TEST(PcdCloud, TrueGroundWinsOverGroundAndFloatGroundIsIgnored) {
  auto r = parsePointCloud(pcdHeader("x y z ground true_ground", "4 4 4 1 1", "F F F U I", 1, "ascii") + "1 2 3 0 1\n",
                           "g.pcd", CloudFormat::Pcd);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->cloud.label, std::vector<PointLabel>{PointLabel::Ground});
  r = parsePointCloud(pcdHeader("x y z ground", "4 4 4 4", "F F F F", 1, "ascii") + "1 2 3 0.7\n", "g.pcd",
                      CloudFormat::Pcd);
  ASSERT_TRUE(r) << r.message();
  EXPECT_FALSE(r->cloud.hasLabel());
}

TEST(PcdCloud, BadLabelNamesPointAndLine) {
  EXPECT_EQ(parseError(pcdHeader("x y z ground", "4 4 4 1", "F F F U", 2, "ascii") + "1 2 3 1\n4 5 6 7\n", "g.pcd",
                       CloudFormat::Pcd),
            "g.pcd:11: point 1: ground is 7, expected 1 (ground), 0 (not ground), 255 or -1 (unknown)");
}

TEST(PcdCloud, TruncatedBinaryNamesFileAndByteOffset) {
  const auto dir = freshDir();
  ASSERT_TRUE(writePointCloud(dir / "c.pcd", randomCloud(4, 100, 10.0, true)));
  std::string bytes = readText(dir / "c.pcd");
  const std::size_t header = bytes.find("DATA binary\n") + 12;
  bytes.resize(bytes.size() - 7);
  writeText(dir / "cut.pcd", bytes);
  auto r = readPointCloud(dir / "cut.pcd");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.message(), (dir / "cut.pcd").string() +
                             ": truncated: binary data needs 1600 bytes after the header at byte " +
                             std::to_string(header) + ", the file has " + std::to_string(bytes.size()) + " bytes");
}

TEST(PcdCloud, MissingCoordinateIsNamed) {
  EXPECT_EQ(parseError(pcdHeader("x y intensity", "4 4 4", "F F F", 1, "ascii") + "1 2 3\n", "c.pcd", CloudFormat::Pcd),
            "c.pcd: no field 'z' (FIELDS: x y intensity); a point cloud needs x y z");
}

// ---------------------------------------------------------------------------------------------------------
// KITTI specifics

TEST(Kitti, PartialRecordNamesItsByteOffset) {
  std::string bytes(16 * 3 + 5, '\0');
  EXPECT_EQ(parseError(bytes, "seq/000042.bin", CloudFormat::KittiBin),
            "seq/000042.bin: byte 48: truncated record: expected 16-byte records (float32 x y z reflectance), the "
            "last one has 5 byte(s) (file size 53)");
}

TEST(Kitti, TruncatedRealFileIsAnError) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
  const auto dir = freshDir();
  std::string bytes = readText(kData / "kitti00-semantickitti-6frames" / "000000.bin");
  bytes.resize(bytes.size() - 3);
  writeText(dir / "cut.bin", bytes);
  auto r = readPointCloud(dir / "cut.bin");
  ASSERT_FALSE(r);
  EXPECT_HAS(r.message(), (dir / "cut.bin").string() + ": byte " + std::to_string(124667 * 16) + ": truncated record");
}

// ---------------------------------------------------------------------------------------------------------
// CSV / XYZ specifics

TEST(TextCloud, CloudCompareHeaderWithIntensity) {
  auto r =
      parsePointCloud("//X,Y,Z,R,G,B,Intensity\n1,2,3,255,0,0,0.5\n4,5,6,0,255,0,0.25\n", "cc.txt", CloudFormat::Csv);
  ASSERT_TRUE(r) << r.message();
  ASSERT_EQ(r->cloud.size(), 2u);
  EXPECT_EQ(r->cloud.points[1], Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(r->cloud.intensity, (std::vector<float>{0.5f, 0.25f}));
}

TEST(TextCloud, HeaderColumnsInAnyOrderAndCase) {
  auto r = parsePointCloud("id Z y X\n7 3 2 1\n", "o.txt", CloudFormat::Csv);
  ASSERT_TRUE(r) << r.message();
  EXPECT_EQ(r->cloud.points[0], Eigen::Vector3d(1, 2, 3));
}

TEST(TextCloud, CommentsBlankLinesAndCrLfAreTolerated) {
  auto r = parsePointCloud("# exported\r\n\r\n1 2 3\r\n# mid\r\n4\t5  6\r\n", "w.xyz", CloudFormat::Csv);
  ASSERT_TRUE(r) << r.message();
  ASSERT_EQ(r->cloud.size(), 2u);
  EXPECT_EQ(r->cloud.points[1], Eigen::Vector3d(4, 5, 6));
}

TEST(TextCloud, BadNumberNamesLineAndColumn) {
  EXPECT_EQ(parseError("x,y,z,nx\n1 , 2 , 3 , 0\n4 , abc , 6 , 0\n", "car.csv", CloudFormat::Csv),
            "car.csv:3: column 'y': expected a number, found 'abc'");
  EXPECT_EQ(parseError("1 2 3\n4 5 6x\n", "a.xyz", CloudFormat::Csv),
            "a.xyz:2: column 'z': expected a number, found '6x'");
  EXPECT_EQ(parseError("X,Y,Z\n1,,3\n", "a.csv", CloudFormat::Csv), "a.csv:2: column 'Y': expected a number, found ''");
}

TEST(TextCloud, WrongColumnCountNamesLine) {
  EXPECT_EQ(parseError("x,y,z,nx,ny,nz\n1,2,3,0,0,1\n1,2,3,0,0\n", "car.csv", CloudFormat::Csv),
            "car.csv:3: expected 6 columns (as on line 1), found 5");
  EXPECT_EQ(parseError("1 2 3\n\n1 2 3 4\n", "a.xyz", CloudFormat::Csv),
            "a.xyz:3: expected 3 columns (as on line 1), found 4");
  EXPECT_EQ(parseError("1 2\n", "a.xyz", CloudFormat::Csv), "a.xyz:1: expected at least 3 columns (x y z), found 2");
}

TEST(TextCloud, HeaderWithoutCoordinateColumnIsNamed) {
  EXPECT_EQ(parseError("x,y,height\n1,2,3\n", "a.csv", CloudFormat::Csv),
            "a.csv:1: header: expected columns x, y and z, found no column 'z' in 'x,y,height'");
  EXPECT_HAS(parseError("x y z x\n1 2 3 4\n", "a.txt", CloudFormat::Csv), "a.txt:1: header: column 'x' (column 4)");
}

// ---------------------------------------------------------------------------------------------------------
// PLY specifics (PCL as oracle: cloud_readers_pcl_test.cpp)

std::string plyHeader(const std::string& format, const std::string& body) {
  return "ply\nformat " + format + " 1.0\ncomment test\n" + body + "end_header\n";
}

TEST(Ply, AsciiWithExtraPropertiesAndFaces) {
  const std::string text = plyHeader("ascii",
                                     "element vertex 2\nproperty float x\nproperty float y\nproperty double z\n"
                                     "property uchar red\nproperty float scalar_Intensity\nelement face 1\n"
                                     "property list uchar int vertex_indices\n") +
                           "1 2 3 255 0.5\n4 5 6.25 0 1.5\n3 0 1 1\n";
  auto r = parsePointCloud(text, "a.ply", CloudFormat::Ply);
  ASSERT_TRUE(r) << r.message();
  ASSERT_EQ(r->cloud.size(), 2u);
  EXPECT_EQ(r->cloud.points[1], Eigen::Vector3d(4, 5, 6.25));
  EXPECT_EQ(r->cloud.intensity, (std::vector<float>{0.5f, 1.5f}));
}

// A binary PLY with a list element before the vertices and a list inside them, in either byte order.
std::string binaryPlyWithLists(bool big_endian) {
  std::string out = plyHeader(big_endian ? "binary_big_endian" : "binary_little_endian",
                              "element meta 2\nproperty list uchar short tags\nelement vertex 2\nproperty short id\n"
                              "property list uchar uchar flags\nproperty double x\nproperty float y\nproperty int z\n");
  const auto put = [&](const void* p, std::size_t n) {
    std::string b(static_cast<const char*>(p), n);
    if (big_endian) std::reverse(b.begin(), b.end());
    out += b;
  };
  const auto u8 = [&](std::uint8_t v) { out += static_cast<char>(v); };
  const auto i16 = [&](std::int16_t v) { put(&v, 2); };
  u8(2), i16(7), i16(-8);  // meta 0: 2 tags
  u8(0);                   // meta 1: none
  for (int v = 0; v < 2; ++v) {
    i16(static_cast<std::int16_t>(v));
    u8(static_cast<std::uint8_t>(v + 1));
    for (int k = 0; k <= v; ++k) u8(9);
    const double x = 1.25 + v;
    const float y = -2.5f * static_cast<float>(v + 1);
    const std::int32_t z = 1000 * (v + 1);
    put(&x, 8), put(&y, 4), put(&z, 4);
  }
  return out;
}

TEST(Ply, BinaryListsAreWalkedInBothByteOrders) {
  for (bool be : {false, true}) {
    auto r = parsePointCloud(binaryPlyWithLists(be), "l.ply", CloudFormat::Ply);
    ASSERT_TRUE(r) << r.message();
    ASSERT_EQ(r->cloud.size(), 2u);
    EXPECT_EQ(r->cloud.points[0], Eigen::Vector3d(1.25, -2.5, 1000));
    EXPECT_EQ(r->cloud.points[1], Eigen::Vector3d(2.25, -5.0, 2000));
  }
}

TEST(Ply, TruncatedBinaryNamesVertexAndByteOffset) {
  const auto dir = freshDir();
  ASSERT_TRUE(writePointCloud(dir / "c.ply", randomCloud(5, 10, 10.0, true)));
  std::string bytes = readText(dir / "c.ply");
  const std::size_t data = bytes.find("end_header\n") + 11;
  bytes.resize(bytes.size() - 20);  // vertex 8 (16 bytes each) loses 4 bytes, vertex 9 all
  writeText(dir / "cut.ply", bytes);
  auto r = readPointCloud(dir / "cut.ply");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.message(), (dir / "cut.ply").string() + ": truncated: vertex data needs 10 x 16 bytes from byte " +
                             std::to_string(data) + ", the file has " + std::to_string(bytes.size()) +
                             " bytes; vertex 8 at byte " + std::to_string(data + 8 * 16) + " is incomplete");
}

TEST(Ply, TruncatedListDataNamesInstanceAndByte) {
  std::string bytes = binaryPlyWithLists(false);
  bytes.resize(bytes.size() - 1);
  EXPECT_HAS(parseError(bytes, "l.ply", CloudFormat::Ply), "truncated: element 'vertex' (line 6) instance 1 of 2");
}

TEST(Ply, CorruptHeadersNameLineAndWhatWasExpected) {
  EXPECT_EQ(parseError("PLY\nformat ascii 1.0\nend_header\n", "h.ply", CloudFormat::Ply),
            "h.ply:1: not a PLY file: expected 'ply', found 'PLY'");
  EXPECT_EQ(parseError("ply\nformat binary 1.0\nend_header\n", "h.ply", CloudFormat::Ply),
            "h.ply:2: format: expected ascii, binary_little_endian or binary_big_endian, found 'binary'");
  EXPECT_EQ(parseError("ply\nformat ascii 2.0\nend_header\n", "h.ply", CloudFormat::Ply),
            "h.ply:2: expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0', found 'format ascii 2.0'");
  EXPECT_EQ(parseError(plyHeader("ascii", "element vertex many\n"), "h.ply", CloudFormat::Ply),
            "h.ply:4: element 'vertex': expected a count, found 'many'");
  EXPECT_EQ(parseError(plyHeader("ascii", "element vertex 1\nproperty float32x x\n"), "h.ply", CloudFormat::Ply),
            "h.ply:5: property 'x': unknown type 'float32x'");
  EXPECT_EQ(
      parseError(plyHeader("ascii", "element vertex 1\nproperty list float int idx\n"), "h.ply", CloudFormat::Ply),
      "h.ply:5: property list 'idx': expected an integer count type, found 'float'");
  EXPECT_EQ(parseError(plyHeader("ascii", "vertex 1\n"), "h.ply", CloudFormat::Ply),
            "h.ply:4: unknown PLY header keyword 'vertex' (expected format, comment, obj_info, element, property or "
            "end_header)");
  EXPECT_EQ(parseError(plyHeader("ascii", "property float x\n"), "h.ply", CloudFormat::Ply),
            "h.ply:4: 'property' before any 'element'");
  EXPECT_EQ(parseError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "h.ply", CloudFormat::Ply),
            "h.ply: not a PLY file or truncated header: no end_header line in 4 line(s)");
  EXPECT_EQ(parseError(plyHeader("ascii", "element face 0\n"), "h.ply", CloudFormat::Ply),
            "h.ply: no element 'vertex' (elements: face)");
  EXPECT_EQ(parseError(plyHeader("ascii", "element vertex 1\nproperty float x\nproperty float y\n") + "1 2\n", "h.ply",
                       CloudFormat::Ply),
            "h.ply:4: element vertex has no property 'z'");
  EXPECT_EQ(parseError(plyHeader("ascii", "element vertex 1\nproperty float x\nproperty float x\n"), "h.ply",
                       CloudFormat::Ply),
            "h.ply:6: element 'vertex': property 'x' listed twice");
  EXPECT_EQ(parseError("", "h.ply", CloudFormat::Ply), "h.ply: empty file, expected a PLY header starting with 'ply'");
}

TEST(Ply, AsciiErrorsNameLineAndVertex) {
  const std::string head = plyHeader("ascii",
                                     "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                                     "property uchar label\n");
  EXPECT_EQ(parseError(head + "1 2 3 0\n1 b 3 0\n", "a.ply", CloudFormat::Ply),
            "a.ply:11: vertex 1: property 'y': expected a float, found 'b'");
  EXPECT_EQ(parseError(head + "1 2 3 0\n1 2 3\n", "a.ply", CloudFormat::Ply),
            "a.ply:11: vertex 1: expected a value for property 'label', found the end of the line");
  EXPECT_EQ(parseError(head + "1 2 3 0 9\n", "a.ply", CloudFormat::Ply),
            "a.ply:10: vertex 0: expected 4 values, found 5");
  EXPECT_EQ(
      parseError(head + "1 2 3 0\n", "a.ply", CloudFormat::Ply),
      "a.ply: truncated: ascii data has 1 vertex line(s) after the header (line 9), element vertex (line 4) says 2");
}

}  // namespace
}  // namespace tilam
