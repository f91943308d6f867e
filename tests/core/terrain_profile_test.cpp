// The terrain profile against closed forms: a rigid base on a plane (attitude from the plane's normal and the
// direction of travel, not from Euler angles), the slerp between two poses, and the surface model on that plane.

#include "tilam/core/pipeline/terrain_profile.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"
#include "tilam/core/terrain/surface_terrain_model.h"

namespace tilam {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// The plane z = g . (x, y).
struct Plane {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  double operator()(double x, double y) const { return g.dot(Eigen::Vector2d(x, y)); }
};

/// The base standing on `plane` at (x, y), heading along the unit vector `f` (x-y): x_B along the slope in
/// that direction, z_B the plane's upward normal.
Eigen::Isometry3d poseOnPlane(const Plane& plane, const Eigen::Vector2d& xy, const Eigen::Vector2d& f) {
  const Eigen::Vector3d x_B = Eigen::Vector3d(f.x(), f.y(), plane.g.dot(f)).normalized();
  const Eigen::Vector3d z_B = Eigen::Vector3d(-plane.g.x(), -plane.g.y(), 1.0).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x_B;
  T.linear().col(1) = z_B.cross(x_B);
  T.linear().col(2) = z_B;
  T.translation() = Eigen::Vector3d(xy.x(), xy.y(), plane(xy.x(), xy.y()));
  return T;
}

/// Poses from `start` along `f` every `spacing_m` (in x-y), `n` of them, one per second.
Trajectory straightOnPlane(const Plane& plane, const Eigen::Vector2d& start, const Eigen::Vector2d& f, double spacing_m,
                           int n) {
  Trajectory trajectory;
  for (int k = 0; k < n; ++k)
    trajectory.push_back(StampedPose{static_cast<double>(k), poseOnPlane(plane, start + k * spacing_m * f, f)});
  return trajectory;
}

/// Noise-free points on the plane, uniform over [lo, hi]².
PointCloud pointsOnPlane(const Plane& plane, double lo, double hi, std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  PointCloud cloud;
  for (std::size_t k = 0; k < n; ++k) {
    const double x = u(rng), y = u(rng);
    cloud.points.emplace_back(x, y, plane(x, y));
  }
  return cloud;
}

TEST(TerrainProfile, StraightClimbUpAPlaneHasPitchMinusAtanOfTheSlope) {
  // Straight up the fall line of a 0.25 slope: nose up, so pitch = -atan(0.25) (rotation.h), roll 0.
  const double slope = 0.25;
  const Plane plane{Eigen::Vector2d(slope, 0.0)};
  // Poses 0.37 m apart in x-y: sample distances fall between poses.
  const Trajectory trajectory = straightOnPlane(plane, {-2.0, 1.0}, {1.0, 0.0}, 0.37, 12);
  const auto profile = terrainProfile(trajectory, nullptr, 0.1);
  ASSERT_FALSE(profile.empty());
  for (const TerrainProfileSample& s : profile) {
    EXPECT_NEAR(s.pitch_deg, -std::atan(slope) / kDeg, 1e-9) << "at " << s.distance_m;
    EXPECT_NEAR(s.roll_deg, 0.0, 1e-9) << "at " << s.distance_m;
    EXPECT_FALSE(s.model_pitch_deg.has_value());
    EXPECT_FALSE(s.model_roll_deg.has_value());
  }
}

TEST(TerrainProfile, DiagonalOnAPlaneHasTheRigidAttitudeOfTheFootprint) {
  // Heading f across a plane of gradient g: pitch = -atan(g . f), roll = atan((g . left) cos(pitch)).
  const Plane plane{Eigen::Vector2d(0.2, -0.15)};
  const Eigen::Vector2d f = Eigen::Vector2d(std::cos(35 * kDeg), std::sin(35 * kDeg));
  const Eigen::Vector2d left(-f.y(), f.x());
  const double pitch = -std::atan(plane.g.dot(f));
  const double roll = std::atan(plane.g.dot(left) * std::cos(pitch));
  const auto profile = terrainProfile(straightOnPlane(plane, {0.0, 0.0}, f, 0.5, 6), nullptr, 0.1);
  ASSERT_FALSE(profile.empty());
  for (const TerrainProfileSample& s : profile) {
    EXPECT_NEAR(s.pitch_deg, pitch / kDeg, 1e-9);
    EXPECT_NEAR(s.roll_deg, roll / kDeg, 1e-9);
  }
}

TEST(TerrainProfile, DistancesAreMonotoneStepApartAndEndAtThePathLength) {
  const Plane plane{Eigen::Vector2d(0.1, 0.05)};
  Trajectory trajectory = straightOnPlane(plane, {0.0, 0.0}, {0.6, 0.8}, 0.37, 9);
  // A curve and a stop: the robot turns, and stands still for two poses.
  const Eigen::Vector2d f2(1.0, 0.0);
  const Eigen::Vector2d corner = trajectory.back().T_W_B.translation().head<2>();
  for (int k = 1; k <= 5; ++k)
    trajectory.push_back(StampedPose{9.0 + k, poseOnPlane(plane, corner + 0.29 * k * f2, f2)});
  trajectory.push_back(StampedPose{20.0, trajectory.back().T_W_B});
  trajectory.push_back(StampedPose{21.0, trajectory.back().T_W_B});

  const double step_m = 0.1;
  const auto profile = terrainProfile(trajectory, nullptr, step_m);
  const double length_m = pathLength(trajectory);
  ASSERT_GE(profile.size(), 2u);
  EXPECT_EQ(profile.front().distance_m, 0.0);
  EXPECT_EQ(profile.back().distance_m, length_m);
  EXPECT_EQ(profile.size(), static_cast<std::size_t>(std::ceil(length_m / step_m)) + 1);
  for (std::size_t k = 1; k < profile.size(); ++k) {
    EXPECT_GT(profile[k].distance_m, profile[k - 1].distance_m);
    if (k + 1 < profile.size()) {
      EXPECT_NEAR(profile[k].distance_m - profile[k - 1].distance_m, step_m, 1e-12);
    } else {
      EXPECT_LE(profile[k].distance_m - profile[k - 1].distance_m, step_m + 1e-12);
    }
  }
}

TEST(TerrainProfile, AttitudeIsInterpolatedLinearlyInTheDistance) {
  // Two poses 1 m apart, level then pitched 10 deg nose down (one axis: the slerp is linear in the angle),
  // the second reached after 9 s: halfway along the path is -5 deg, whatever the times.
  Trajectory trajectory;
  trajectory.push_back(StampedPose{0.0, makeTransform({0.0, 0.0, 0.0}, {0.0, 0.0, 0.0})});
  trajectory.push_back(StampedPose{9.0, makeTransform({1.0, 0.0, 0.0}, {0.0, 10 * kDeg, 0.0})});
  const auto profile = terrainProfile(trajectory, nullptr, 0.25);
  ASSERT_EQ(profile.size(), 5u);
  for (std::size_t k = 0; k < profile.size(); ++k) {
    EXPECT_DOUBLE_EQ(profile[k].distance_m, 0.25 * static_cast<double>(k));
    EXPECT_NEAR(profile[k].pitch_deg, 10.0 * profile[k].distance_m, 1e-9);
    EXPECT_NEAR(profile[k].roll_deg, 0.0, 1e-9);
  }
}

TEST(TerrainProfile, PlaneFittedSurfaceModelPredictsTheSameAttitudeWhereItCoversAndNothingBeyond) {
  // Ground points on a 14 deg incline with a cross slope over [-5, 5]²; the robot drives from x = -4 to
  // x = 11 along +x. The model covers to about max_fill_distance_m = 3 m past the points (the footprint
  // reaching 0.15 m ahead): model values at x <= 5, none at x >= 8.5.
  const Plane plane{Eigen::Vector2d(std::tan(14 * kDeg), 0.1)};
  const auto model =
      SurfaceTerrainModel::build(pointsOnPlane(plane, -5.0, 5.0, 8000, 7), RobotGeometry{}, SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const Eigen::Vector2d f(1.0, 0.0);
  const Trajectory trajectory = straightOnPlane(plane, {-4.0, 0.5}, f, 0.5, 31);
  const auto profile = terrainProfile(trajectory, &*model, 0.1);

  const double cos_incline = std::cos(std::atan(plane.g.dot(f)));  // path metres per metre of x
  const double pitch = -std::atan(plane.g.x());
  const double roll = std::atan(plane.g.y() * std::cos(pitch));
  int covered = 0, uncovered = 0;
  for (const TerrainProfileSample& s : profile) {
    const double x = -4.0 + s.distance_m * cos_incline;
    EXPECT_EQ(s.model_pitch_deg.has_value(), s.model_roll_deg.has_value());
    if (x <= 5.0) {
      ASSERT_TRUE(s.model_pitch_deg.has_value()) << "x = " << x;
      EXPECT_NEAR(*s.model_pitch_deg, pitch / kDeg, 1e-7) << "x = " << x;
      EXPECT_NEAR(*s.model_roll_deg, roll / kDeg, 1e-7) << "x = " << x;
      EXPECT_NEAR(*s.model_pitch_deg, s.pitch_deg, 1e-7) << "x = " << x;
      EXPECT_NEAR(*s.model_roll_deg, s.roll_deg, 1e-7) << "x = " << x;
      ++covered;
    } else if (x >= 8.5) {
      EXPECT_FALSE(s.model_pitch_deg.has_value()) << "x = " << x;
      ++uncovered;
    }
  }
  EXPECT_GT(covered, 80);
  EXPECT_GT(uncovered, 20);
}

TEST(TerrainProfile, EmptyAndSinglePoseTrajectories) {
  EXPECT_TRUE(terrainProfile({}, nullptr).empty());
  const Trajectory one{StampedPose{0.0, makeTransform({1.0, 2.0, 3.0}, {0.3, -0.2, 0.1})}};
  const auto profile = terrainProfile(one, nullptr);
  ASSERT_EQ(profile.size(), 1u);
  EXPECT_EQ(profile[0].distance_m, 0.0);
  EXPECT_NEAR(profile[0].pitch_deg, -0.2 / kDeg, 1e-9);
  EXPECT_NEAR(profile[0].roll_deg, 0.1 / kDeg, 1e-9);
}

TEST(TerrainProfile, BadStepOrNonFinitePositionThrows) {
  const Trajectory trajectory = straightOnPlane(Plane{}, {0.0, 0.0}, {1.0, 0.0}, 0.5, 3);
  EXPECT_THROW((void)terrainProfile(trajectory, nullptr, 0.0), std::invalid_argument);
  EXPECT_THROW((void)terrainProfile(trajectory, nullptr, -0.1), std::invalid_argument);
  EXPECT_THROW((void)terrainProfile(trajectory, nullptr, std::nan("")), std::invalid_argument);
  Trajectory bad = trajectory;
  bad[1].T_W_B.translation().x() = std::nan("");
  EXPECT_THROW((void)terrainProfile(bad, nullptr, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace tilam
