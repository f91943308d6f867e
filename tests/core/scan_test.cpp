#include "tilam/core/scan.h"

#include <cmath>

#include <gtest/gtest.h>

namespace tilam {
namespace {

constexpr double kDeg = M_PI / 180.0;

void expectPoint(const Eigen::Vector3d& actual, double x, double y, double z) {
  EXPECT_NEAR(actual.x(), x, 1e-12);
  EXPECT_NEAR(actual.y(), y, 1e-12);
  EXPECT_NEAR(actual.z(), z, 1e-12);
}

// Hand-computed points for eq. 1-3 as printed: z = R sin g, y = R cos g cos f, x = R cos g sin f.
TEST(ScanGeometry, PaperEquationsHandComputedPoints) {
  const auto c = ScanAngleConvention::PaperEquations;
  expectPoint(laserPointFromRaw(2.0, 0.0, 0.0, c), 0.0, 2.0, 0.0);            // phi = 0 looks along +y_L
  expectPoint(laserPointFromRaw(2.0, 0.0, 90.0 * kDeg, c), 2.0, 0.0, 0.0);    // phi = 90 along +x_L
  expectPoint(laserPointFromRaw(2.0, 0.0, 180.0 * kDeg, c), 0.0, -2.0, 0.0);  // phi = 180 along -y_L
  expectPoint(laserPointFromRaw(4.0, 30.0 * kDeg, 0.0, c), 0.0, 4.0 * std::sqrt(3.0) / 2.0, 2.0);
  // R = 10, gamma = -45, phi = 45: horizontal 10/sqrt2 split equally over x and y, z = -10/sqrt2.
  expectPoint(laserPointFromRaw(10.0, -45.0 * kDeg, 45.0 * kDeg, c), 5.0, 5.0, -10.0 / std::sqrt(2.0));
}

// The text's reading: phi = 0 along +x_L, phi = 180 along -x_L.
TEST(ScanGeometry, PaperTextHandComputedPoints) {
  const auto c = ScanAngleConvention::PaperText;
  expectPoint(laserPointFromRaw(2.0, 0.0, 0.0, c), 2.0, 0.0, 0.0);
  expectPoint(laserPointFromRaw(2.0, 0.0, 90.0 * kDeg, c), 0.0, 2.0, 0.0);
  expectPoint(laserPointFromRaw(2.0, 0.0, 180.0 * kDeg, c), -2.0, 0.0, 0.0);
  expectPoint(laserPointFromRaw(4.0, 30.0 * kDeg, 60.0 * kDeg, c), 4.0 * std::sqrt(3.0) / 2.0 * 0.5,
              4.0 * std::sqrt(3.0) / 2.0 * std::sqrt(3.0) / 2.0, 2.0);
}

TEST(ScanGeometry, RangeIsPreservedInBothConventions) {
  for (auto c : {ScanAngleConvention::PaperEquations, ScanAngleConvention::PaperText}) {
    for (double g = -80.0; g <= 80.0; g += 7.5) {
      for (double f = 0.0; f <= 180.0; f += 11.0) {
        EXPECT_NEAR(laserPointFromRaw(7.25, g * kDeg, f * kDeg, c).norm(), 7.25, 1e-12);
      }
    }
  }
}

TEST(ScanGeometry, ConventionNamesRoundTripAndUnknownIsAnError) {
  for (auto c : {ScanAngleConvention::PaperEquations, ScanAngleConvention::PaperText}) {
    auto parsed = scanAngleConventionFromString(toString(c));
    ASSERT_TRUE(parsed) << parsed.message();
    EXPECT_EQ(*parsed, c);
  }
  auto bad = scanAngleConventionFromString("eq-2");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("paper-equations"), std::string::npos);
}

TEST(ScanGeometry, CloudFromRawKeepsOrderAndAttributes) {
  RawScan raw;
  raw.convention = ScanAngleConvention::PaperText;
  raw.measurements = {{1.0, 0.0, 0.0, 10.0f, 0}, {2.0, 0.0, M_PI / 2.0, 20.0f, 1}, {3.0, M_PI / 2.0, 0.0, 30.0f, 2}};
  const PointCloud cloud = laserPointsFromRaw(raw);
  ASSERT_EQ(cloud.size(), 3u);
  ASSERT_TRUE(cloud.validate());
  expectPoint(cloud.points[0], 1.0, 0.0, 0.0);
  expectPoint(cloud.points[1], 0.0, 2.0, 0.0);
  expectPoint(cloud.points[2], 0.0, 0.0, 3.0);
  EXPECT_EQ(cloud.intensity, (std::vector<float>{10.0f, 20.0f, 30.0f}));
  EXPECT_EQ(cloud.line, (std::vector<std::int32_t>{0, 1, 2}));
  EXPECT_FALSE(cloud.hasLabel());
}

}  // namespace
}  // namespace tilam
