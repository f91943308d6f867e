#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"
#include "tilam/drivers/sim/path.h"
#include "tilam/drivers/sim/robot_on_terrain.h"
#include "tilam/drivers/sim/world_generator.h"

namespace tilam::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

RobotGeometry robot() {
  RobotGeometry g;
  g.footprint_length_m = 0.15;
  g.footprint_width_m = 0.38;
  return g;
}

World hillyWorld(std::uint64_t seed) {
  Result<World> world = generateWorld(WorldConfig(), seed, PlannedPath(15.0, 0.0, 25.0 * kDeg).waypoints(0.1));
  EXPECT_TRUE(world.isOk());
  return std::move(world).value();
}

// An independent least-squares plane z = c0 + c1 u + c2 v over an n x n grid of the footprint, in the
// heading frame (u forward from the rear axle, v to the left).
Eigen::Vector3d fitFootprintPlane(const Terrain& terrain, const RobotGeometry& g, double x, double y, double yaw,
                                  int n) {
  Eigen::MatrixXd A(n * n, 3);
  Eigen::VectorXd z(n * n);
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), l(-std::sin(yaw), std::cos(yaw));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double u = g.footprint_length_m * i / (n - 1);
      const double v = g.footprint_width_m * (static_cast<double>(j) / (n - 1) - 0.5);
      const Eigen::Vector2d p = Eigen::Vector2d(x, y) + u * f + v * l;
      A.row(i * n + j) << 1.0, u, v;
      z(i * n + j) = terrain.smoothHeight(p.x(), p.y());
    }
  }
  return A.householderQr().solve(z);
}

// The largest |second directional derivative| of h_s near (x, y), by finite differences.
double localCurvature(const Terrain& t, double x, double y) {
  const double h = 1e-3;
  double k = 0.0;
  for (double dx = -0.4; dx <= 0.4; dx += 0.2) {
    for (double dy = -0.4; dy <= 0.4; dy += 0.2) {
      const double px = x + dx, py = y + dy;
      const double c = t.smoothHeight(px, py);
      const double hxx = (t.smoothHeight(px + h, py) - 2 * c + t.smoothHeight(px - h, py)) / (h * h);
      const double hyy = (t.smoothHeight(px, py + h) - 2 * c + t.smoothHeight(px, py - h)) / (h * h);
      const double hxy = (t.smoothHeight(px + h, py + h) - t.smoothHeight(px + h, py - h) -
                          t.smoothHeight(px - h, py + h) + t.smoothHeight(px - h, py - h)) /
                         (4 * h * h);
      const Eigen::Matrix2d H = (Eigen::Matrix2d() << hxx, hxy, hxy, hyy).finished();
      k = std::max(k, H.cwiseAbs().rowwise().sum().maxCoeff());  // >= spectral norm
    }
  }
  return k;
}

TEST(SimPoseOnTerrain, TiltedPlaneGivesTheExactSlopeAsPitchAndRoll) {
  const Eigen::Vector2d incline(0.12, -0.07);
  const World world(Terrain::plane(incline, 0.3));
  const Eigen::Vector3d normal = Eigen::Vector3d(-incline.x(), -incline.y(), 1.0).normalized();
  for (double yaw_deg = -170.0; yaw_deg <= 180.0; yaw_deg += 17.0) {
    const double yaw = yaw_deg * kDeg;
    const Eigen::Isometry3d T = poseOnTerrain(world, robot(), 2.0, -1.0, yaw);
    const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), l(-std::sin(yaw), std::cos(yaw));
    const double rise_forward = incline.dot(f), rise_left = incline.dot(l);
    const EulerZYX e = eulerFromRotation(T.linear());
    EXPECT_NEAR(e.yaw_rad, wrapAngle(yaw), 1e-12);
    EXPECT_NEAR(e.pitch_rad, -std::atan(rise_forward), 1e-12);
    EXPECT_NEAR(e.roll_rad, std::atan(rise_left * std::cos(e.pitch_rad)), 1e-12);
    EXPECT_LT((T.linear().col(2) - normal).norm(), 1e-12) << "z_B is the plane normal";
    EXPECT_NEAR(T.translation().z(), 0.3 + incline.dot(Eigen::Vector2d(2.0, -1.0)), 1e-12);
    EXPECT_NEAR(T.translation().x(), 2.0, 0.0);
    EXPECT_NEAR(T.translation().y(), -1.0, 0.0);
    EXPECT_LT((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

TEST(SimPoseOnTerrain, ClimbingGivesNegativePitchAndLeftSideUpGivesPositiveRoll) {
  const World world(Terrain::plane({0.2, 0.0}));
  const EulerZYX up = eulerFromRotation(poseOnTerrain(world, robot(), 0.0, 0.0, 0.0).linear());
  EXPECT_NEAR(up.pitch_rad, -std::atan(0.2), 1e-12);
  EXPECT_NEAR(up.roll_rad, 0.0, 1e-12);
  // Facing -y, the robot's left is +x: uphill.
  const EulerZYX across = eulerFromRotation(poseOnTerrain(world, robot(), 0.0, 0.0, -M_PI / 2).linear());
  EXPECT_NEAR(across.pitch_rad, 0.0, 1e-12);
  EXPECT_NEAR(across.roll_rad, std::atan(0.2), 1e-12);
}

TEST(SimPoseOnTerrain, MatchesAnIndependentFootprintPlaneFitOnHills) {
  const World world = hillyWorld(12);
  const RobotGeometry g = robot();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(0.0, 15.0), uy(-3.0, 5.0), uyaw(-M_PI, M_PI);
  for (int i = 0; i < 200; ++i) {
    const double x = ux(rng), y = uy(rng), yaw = uyaw(rng);
    const Eigen::Isometry3d T = poseOnTerrain(world, g, x, y, yaw);
    const Eigen::Vector3d c = fitFootprintPlane(world.terrain(), g, x, y, yaw, 3);
    const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), l(-std::sin(yaw), std::cos(yaw));
    const Eigen::Vector3d normal =
        (Eigen::Vector3d::UnitZ() - c(1) * Eigen::Vector3d(f.x(), f.y(), 0) - c(2) * Eigen::Vector3d(l.x(), l.y(), 0))
            .normalized();
    EXPECT_LT((T.linear().col(2) - normal).norm(), 1e-10);
    EXPECT_NEAR(T.translation().z(), c(0), 1e-10);
    // A finer contact grid changes the plane only by curvature effects over the footprint.
    const Eigen::Vector3d fine = fitFootprintPlane(world.terrain(), g, x, y, yaw, 11);
    const double k = localCurvature(world.terrain(), x, y);
    const double extent = std::hypot(g.footprint_length_m, 0.5 * g.footprint_width_m);
    EXPECT_NEAR(fine(1), c(1), k * extent);
    EXPECT_NEAR(fine(2), c(2), k * extent);
  }
}

TEST(SimPoseOnTerrain, BaseLiesOnTheTerrainWithinFootprintCurvature) {
  const World world = hillyWorld(2);
  const RobotGeometry g = robot();
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> ux(0.0, 15.0), uy(-3.0, 5.0), uyaw(-M_PI, M_PI);
  const double extent2 = g.footprint_length_m * g.footprint_length_m + 0.25 * g.footprint_width_m * g.footprint_width_m;
  for (int i = 0; i < 200; ++i) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Isometry3d T = poseOnTerrain(world, g, x, y, uyaw(rng));
    // A plane fitted to a surface of curvature k deviates from it by at most ~ k r^2 / 2 at each of the
    // fitted points; the least-squares weights of the base point sum to 1 in absolute value at most ~2.
    const double tolerance = localCurvature(world.terrain(), x, y) * extent2 + 1e-9;
    EXPECT_NEAR(T.translation().z(), world.terrain().smoothHeight(x, y), tolerance);
    EXPECT_NEAR(T.translation().z(), world.terrain().height(x, y), tolerance + world.terrain().grassAmplitudeBound());
  }
}

}  // namespace
}  // namespace tilam::sim
