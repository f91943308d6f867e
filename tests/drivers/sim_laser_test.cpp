#include <algorithm>
#include <cmath>
#include <optional>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "tilam/core/scan.h"
#include "tilam/drivers/sim/laser.h"
#include "tilam/drivers/sim/path.h"
#include "tilam/drivers/sim/robot_on_terrain.h"
#include "tilam/drivers/sim/world_generator.h"

namespace tilam::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

World siteWithWall() {
  WorldConfig config;
  config.with_wall = true;
  Result<World> world = generateWorld(config, 17, PlannedPath(15.0, 0.0, 25.0 * kDeg).waypoints(0.1));
  EXPECT_TRUE(world.isOk());
  return std::move(world).value();
}

Eigen::Isometry3d laserPoseAt(const World& world, double x, double y, double yaw) {
  RobotGeometry g;
  g.T_B_L.translation() = Eigen::Vector3d(0.075, 0.0, 0.5);
  return poseOnTerrain(world, g, x, y, yaw) * g.T_B_L;
}

LaserSensor noiseFree() {
  LaserSensor laser;
  laser.range_noise_m = 0.0;
  laser.range_resolution_m = 0.0;
  return laser;
}

bool onGround(const World& world, const Eigen::Vector3d& p, double tol) {
  return std::abs(p.z() - world.terrain().height(p.x(), p.y())) < tol;
}

// Which trunk, crown or wall surface p lies on (within tol), if any.
std::optional<SurfaceClass> onObject(const World& world, const Eigen::Vector3d& p, double tol) {
  for (const Tree& tree : world.trees()) {
    const double radial = (p.head<2>() - tree.position_W).norm();
    const bool on_side = std::abs(radial - tree.trunk_radius_m) < tol && p.z() >= tree.trunk_bottom_z_m - tol &&
                         p.z() <= tree.trunk_top_z_m + tol;
    const bool on_cap = radial <= tree.trunk_radius_m + tol && (std::abs(p.z() - tree.trunk_top_z_m) < tol);
    if (on_side || on_cap) return SurfaceClass::Trunk;
    // Ellipsoid: |q| = 1 with q = (p - c) / r; the distance to the surface is about ||q| - 1| * min radius.
    const double q = (p - tree.crown_centre_W).cwiseQuotient(tree.crown_radii_m).norm();
    if (std::abs(q - 1.0) * tree.crown_radii_m.minCoeff() < tol) return SurfaceClass::Crown;
  }
  if (const std::optional<Wall>& wall = world.wall()) {
    const Eigen::Vector3d local = Eigen::AngleAxisd(-wall->yaw_rad, Eigen::Vector3d::UnitZ()) * (p - wall->centre_W);
    const Eigen::Vector3d excess = local.cwiseAbs() - wall->half_size_m;
    if (std::abs(excess.maxCoeff()) < tol) return SurfaceClass::Wall;
  }
  return std::nullopt;
}

// The surface p lies on, the ground first.
std::optional<SurfaceClass> surfaceAt(const World& world, const Eigen::Vector3d& p, double tol) {
  if (onGround(world, p, tol)) return SurfaceClass::Ground;
  return onObject(world, p, tol);
}

TEST(SimLaser, CountsAndDurationFollowTheSensorSettings) {
  LaserSensor laser;  // 0..180 by 0.5 deg, -50..30 by 0.5 deg, 37.5 lines/s
  EXPECT_EQ(turntableLineCount(laser), 361);
  EXPECT_EQ(beamCount(laser), 161);
  EXPECT_NEAR(scanDuration(laser), 361 / 37.5, 1e-12);
  laser.turntable_step_deg = 1.0;
  laser.beam_step_deg = 0.25;
  EXPECT_EQ(turntableLineCount(laser), 181);
  EXPECT_EQ(beamCount(laser), 321);
}

TEST(SimLaser, NoiseFreeReturnsLieOnWorldSurfacesAndLabelsAreTrue) {
  const World world = siteWithWall();
  const Eigen::Isometry3d T_W_L = laserPoseAt(world, 6.0, 1.9, 0.3);
  const Scan scan = simulateScan(world, noiseFree(), LaserReturnModel{0.0, 0.0}, T_W_L, 1, 0);
  ASSERT_GT(scan.cloud_L.size(), 20000u);
  ASSERT_EQ(scan.cloud_L.label.size(), scan.cloud_L.size());
  std::size_t counts[4] = {0, 0, 0, 0};
  std::size_t on_both = 0;
  for (std::size_t i = 0; i < scan.cloud_L.size(); ++i) {
    const Eigen::Vector3d p_W = T_W_L * scan.cloud_L.points[i];
    const bool ground = onGround(world, p_W, 1e-4);
    const std::optional<SurfaceClass> object = onObject(world, p_W, 1e-4);
    ASSERT_TRUE(ground || object) << "point " << i << " at " << p_W.transpose() << " is on no surface";
    on_both += ground && object;
    if (scan.cloud_L.label[i] == PointLabel::Ground) {
      EXPECT_TRUE(ground) << "ground-labelled point " << i << " is off the terrain";
      ++counts[0];
    } else {
      ASSERT_EQ(scan.cloud_L.label[i], PointLabel::NonGround);
      ASSERT_TRUE(object) << "non-ground point " << i << " is on no trunk, crown or wall";
      ++counts[static_cast<int>(*object)];
    }
  }
  // Only where a trunk or the wall meets the grass can a point be on both.
  EXPECT_LT(on_both, 10u);
  EXPECT_GT(counts[0], 10000u);
  EXPECT_GT(counts[1], 50u);
  EXPECT_GT(counts[2], 50u);
  EXPECT_GT(counts[3], 50u);
}

TEST(SimLaser, RangeResidualAlongTheRayMatchesTheNoiseSigma) {
  const World world = siteWithWall();
  const Eigen::Isometry3d T_W_L = laserPoseAt(world, 3.0, 0.5, 0.2);
  LaserSensor laser;
  laser.range_noise_m = 0.02;
  laser.range_resolution_m = 0.001;
  const Scan scan = simulateScan(world, laser, LaserReturnModel{}, T_W_L, 4, 2);
  ASSERT_GT(scan.raw.measurements.size(), 20000u);
  double sum = 0.0, sum2 = 0.0;
  for (const RawMeasurement& m : scan.raw.measurements) {
    const Eigen::Vector3d d_W =
        (T_W_L.linear() * laserPointFromRaw(1.0, m.beam_rad, m.turntable_rad, laser.convention)).normalized();
    const std::optional<Hit> truth = world.castRay(T_W_L.translation(), d_W, 100.0);
    ASSERT_TRUE(truth);
    const double residual = m.range_m - truth->range_m;
    sum += residual;
    sum2 += residual * residual;
  }
  const double n = static_cast<double>(scan.raw.measurements.size());
  const double rms = std::sqrt(sum2 / n);
  const double expected = std::sqrt(laser.range_noise_m * laser.range_noise_m + 1e-6 / 12.0);  // + quantisation
  EXPECT_NEAR(rms, expected, 0.2 * expected);
  EXPECT_NEAR(sum / n, 0.0, 5.0 * expected / std::sqrt(n));
}

TEST(SimLaser, RangesAreQuantisedWithinLimitsAndInScanOrder) {
  const World world = siteWithWall();
  LaserSensor laser;
  laser.range_max_m = 8.0;
  const Scan scan = simulateScan(world, laser, LaserReturnModel{}, laserPoseAt(world, 0.0, 0.0, 0.0), 3, 0);
  ASSERT_FALSE(scan.raw.measurements.empty());
  EXPECT_EQ(scan.raw.convention, laser.convention);
  int previous_line = 0;
  for (std::size_t i = 0; i < scan.raw.measurements.size(); ++i) {
    const RawMeasurement& m = scan.raw.measurements[i];
    EXPECT_GE(m.range_m, laser.range_min_m);
    EXPECT_LE(m.range_m, laser.range_max_m);
    EXPECT_NEAR(m.range_m / laser.range_resolution_m, std::round(m.range_m / laser.range_resolution_m), 1e-6);
    EXPECT_GE(m.line, previous_line);
    EXPECT_NEAR(m.turntable_rad, (laser.turntable_min_deg + m.line * laser.turntable_step_deg) * kDeg, 1e-12);
    previous_line = m.line;
    EXPECT_EQ(scan.cloud_L.points[i], laserPointFromRaw(m.range_m, m.beam_rad, m.turntable_rad, scan.raw.convention));
    EXPECT_EQ(scan.cloud_L.line[i], m.line);
    EXPECT_EQ(scan.cloud_L.intensity[i], m.intensity);
  }
}

TEST(SimLaser, TheSessionConventionDecidesWhereTheTurntableLooks) {
  // Only a wall 3 m ahead (+x) of the laser; nothing else (flat ground far below the fan is cut by range).
  Wall wall;
  wall.centre_W = {3.25, 0.0, 0.0};
  wall.half_size_m = {0.25, 5.0, 3.0};
  const World world(Terrain::plane({0.0, 0.0}, -100.0), {}, wall);
  for (ScanAngleConvention convention : {ScanAngleConvention::PaperEquations, ScanAngleConvention::PaperText}) {
    LaserSensor laser = noiseFree();
    laser.convention = convention;
    const Scan scan = simulateScan(world, laser, LaserReturnModel{0.0, 0.0}, Eigen::Isometry3d::Identity(), 1, 0);
    ASSERT_FALSE(scan.cloud_L.empty());
    double mean_phi = 0.0, max_phi = 0.0;
    for (const RawMeasurement& m : scan.raw.measurements) {
      mean_phi += m.turntable_rad;
      max_phi = std::max(max_phi, m.turntable_rad);
    }
    mean_phi /= static_cast<double>(scan.raw.measurements.size());
    if (convention == ScanAngleConvention::PaperEquations) {
      // Eq. 2-3: phi = 90 deg looks along +x_L; the fan sweeps the wall symmetrically about it.
      EXPECT_NEAR(mean_phi, M_PI / 2, 0.01);
    } else {
      // The paper's text: phi = 0 looks along +x_L, so only phi < 90 deg reaches the wall.
      EXPECT_LT(max_phi, M_PI / 2);
    }
    for (const Eigen::Vector3d& p : scan.cloud_L.points) EXPECT_NEAR(p.x(), 3.0, 1e-6);
  }
}

TEST(SimLaser, BarkReflectsMoreThanGrass) {
  const World world = siteWithWall();
  const Eigen::Isometry3d T_W_L = laserPoseAt(world, 6.0, 1.9, 0.3);
  const Scan scan = simulateScan(world, noiseFree(), LaserReturnModel{}, T_W_L, 1, 0);
  double ground = 0.0, trunk = 0.0;
  int n_ground = 0, n_trunk = 0;
  for (std::size_t i = 0; i < scan.cloud_L.size(); ++i) {
    const std::optional<SurfaceClass> s = surfaceAt(world, T_W_L * scan.cloud_L.points[i], 1e-4);
    if (s == SurfaceClass::Ground) {
      ground += scan.cloud_L.intensity[i];
      ++n_ground;
    } else if (s == SurfaceClass::Trunk) {
      trunk += scan.cloud_L.intensity[i];
      ++n_trunk;
    }
  }
  ASSERT_GT(n_ground, 0);
  ASSERT_GT(n_trunk, 0);
  EXPECT_GT(trunk / n_trunk, ground / n_ground + 20.0);
  for (float v : scan.cloud_L.intensity) {
    EXPECT_GE(v, 0.0f);
    EXPECT_LE(v, 255.0f);
  }
}

TEST(SimLaser, ScanIsIdenticalOnOneThreadAndOnMany) {
  const World world = siteWithWall();
  const Eigen::Isometry3d T_W_L = laserPoseAt(world, 2.0, 0.3, 0.1);
  const LaserSensor laser;
  const LaserReturnModel model{0.01, 3.0};
  const Scan many = simulateScan(world, laser, model, T_W_L, 9, 1);
  Scan one;
  {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = simulateScan(world, laser, model, T_W_L, 9, 1);
  }
  ASSERT_EQ(many.raw.measurements.size(), one.raw.measurements.size());
  for (std::size_t i = 0; i < one.raw.measurements.size(); ++i) {
    EXPECT_EQ(many.raw.measurements[i].range_m, one.raw.measurements[i].range_m);
    EXPECT_EQ(many.raw.measurements[i].intensity, one.raw.measurements[i].intensity);
    EXPECT_EQ(many.cloud_L.label[i], one.cloud_L.label[i]);
  }
  // Another scan index draws other noise.
  const Scan other = simulateScan(world, laser, model, T_W_L, 9, 2);
  EXPECT_NE(other.raw.measurements.front().range_m + other.raw.measurements.back().range_m,
            many.raw.measurements.front().range_m + many.raw.measurements.back().range_m);
}

TEST(SimLaser, DropoutRemovesAboutThatFractionOfReturns) {
  const World world = siteWithWall();
  const Eigen::Isometry3d T_W_L = laserPoseAt(world, 2.0, 0.3, 0.1);
  const LaserSensor laser = noiseFree();
  const double all = static_cast<double>(simulateScan(world, laser, {0.0, 0.0}, T_W_L, 1, 0).cloud_L.size());
  const double kept = static_cast<double>(simulateScan(world, laser, {0.1, 0.0}, T_W_L, 1, 0).cloud_L.size());
  EXPECT_NEAR(kept / all, 0.9, 5.0 * std::sqrt(0.09 / all));
}

}  // namespace
}  // namespace tilam::sim
