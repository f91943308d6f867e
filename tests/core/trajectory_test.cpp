#include "tilam/core/trajectory.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"

namespace tilam {
namespace {

Trajectory straightTurn() {
  // 0 s at the origin, 10 s at (1, 0, 0) turned by 90 deg about z.
  return {{0.0, makeTransform({0, 0, 0}, {0, 0, 0})}, {10.0, makeTransform({1, 0, 0}, {M_PI / 2.0, 0, 0})}};
}

TEST(Trajectory, InterpolatesTranslationLinearlyAndRotationBySlerp) {
  const auto T = interpolatePose(straightTurn(), 5.0);
  ASSERT_TRUE(T.has_value());
  EXPECT_TRUE(T->translation().isApprox(Eigen::Vector3d(0.5, 0, 0), 1e-12));
  EXPECT_NEAR(eulerFromRotation(T->linear()).yaw_rad, M_PI / 4.0, 1e-12);
}

TEST(Trajectory, OutsideTheTimeRangeGivesNothing) {
  EXPECT_FALSE(interpolatePose(straightTurn(), -0.1).has_value());
  EXPECT_FALSE(interpolatePose(straightTurn(), 10.1).has_value());
  EXPECT_FALSE(interpolatePose({}, 0.0).has_value());
  EXPECT_TRUE(interpolatePose(straightTurn(), 10.0)->isApprox(straightTurn()[1].T_W_B, 1e-12));
}

TEST(Trajectory, PathLengthSumsSegments) {
  Trajectory t = straightTurn();
  t.push_back({20.0, makeTransform({1, 2, 0}, {})});
  EXPECT_NEAR(pathLength(t), 3.0, 1e-12);
}

}  // namespace
}  // namespace tilam
