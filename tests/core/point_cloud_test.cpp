#include "tilam/core/point_cloud.h"

#include <limits>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"

namespace tilam {
namespace {

TEST(PointCloud, AttributeSizeMismatchIsReportedByName) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {1, 1, 1}};
  cloud.intensity = {1.0f};
  const Status s = cloud.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("intensity"), std::string::npos);
}

TEST(PointCloud, NonFinitePointIsReportedWithIndex) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {1, std::numeric_limits<double>::quiet_NaN(), 1}};
  const Status s = cloud.validate();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find("point 1"), std::string::npos);
}

TEST(PointCloud, TransformedMovesPointsAndKeepsAttributes) {
  PointCloud cloud;
  cloud.points = {{1, 0, 0}};
  cloud.label = {PointLabel::Ground};
  const Eigen::Isometry3d T = makeTransform({0, 0, 1}, {M_PI / 2.0, 0, 0});
  const PointCloud out = transformed(cloud, T);
  EXPECT_TRUE(out.points[0].isApprox(Eigen::Vector3d(0, 1, 1), 1e-12));
  EXPECT_EQ(out.label, cloud.label);
}

}  // namespace
}  // namespace tilam
