#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "tilam/drivers/sim/path.h"
#include "tilam/drivers/sim/world.h"
#include "tilam/drivers/sim/world_generator.h"

namespace tilam::sim {
namespace {

std::vector<Eigen::Vector2d> paperPath() { return PlannedPath(15.0, 0.0, 25.0 * M_PI / 180.0).waypoints(0.1); }

World generated(std::uint64_t seed, bool with_wall = false) {
  WorldConfig config;
  config.with_wall = with_wall;
  Result<World> world = generateWorld(config, seed, paperPath());
  EXPECT_TRUE(world.isOk()) << (world ? "" : world.message());
  return std::move(world).value();
}

// Brute-force oracle: which solid contains p (first match), if any.
std::optional<SurfaceClass> insideSolid(const World& world, const Eigen::Vector3d& p) {
  if (p.z() <= world.terrain().height(p.x(), p.y())) return SurfaceClass::Ground;
  for (const Tree& tree : world.trees()) {
    if ((p.head<2>() - tree.position_W).norm() <= tree.trunk_radius_m && p.z() >= tree.trunk_bottom_z_m &&
        p.z() <= tree.trunk_top_z_m)
      return SurfaceClass::Trunk;
    if ((p - tree.crown_centre_W).cwiseQuotient(tree.crown_radii_m).squaredNorm() <= 1.0) return SurfaceClass::Crown;
  }
  if (const std::optional<Wall>& wall = world.wall()) {
    const Eigen::Vector3d local = Eigen::AngleAxisd(-wall->yaw_rad, Eigen::Vector3d::UnitZ()) * (p - wall->centre_W);
    if ((local.cwiseAbs() - wall->half_size_m).maxCoeff() <= 0.0) return SurfaceClass::Wall;
  }
  return std::nullopt;
}

TEST(SimPath, CurvatureIsTheHeadingDerivativeAndMaxCurvatureItsLargestValue) {
  const PlannedPath path(15.0, 0.3, -25.0 * M_PI / 180.0);
  double largest = 0.0;
  for (int k = 0; k <= 15000; ++k) {
    const double s = 0.001 * k;
    largest = std::max(largest, std::abs(path.curvature(s)));
    if (k == 0 || k == 15000) continue;
    const double h = 1e-5;
    EXPECT_NEAR(path.curvature(s), (path.heading(s + h) - path.heading(s - h)) / (2.0 * h), 1e-7) << s;
  }
  EXPECT_LE(largest, path.maxCurvature() * (1.0 + 1e-12));
  EXPECT_NEAR(largest, path.maxCurvature(), 1e-9);
}

TEST(SimTerrain, GradientsMatchFiniteDifferences) {
  const World world = generated(7);
  const Terrain& terrain = world.terrain();
  ASSERT_FALSE(terrain.hills().empty());
  ASSERT_FALSE(terrain.grass().empty());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ux(-5.0, 20.0), uy(-6.0, 8.0);
  const double h = 1e-6;
  for (int i = 0; i < 200; ++i) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector2d fd_smooth((terrain.smoothHeight(x + h, y) - terrain.smoothHeight(x - h, y)) / (2 * h),
                                    (terrain.smoothHeight(x, y + h) - terrain.smoothHeight(x, y - h)) / (2 * h));
    const Eigen::Vector2d fd_grass((terrain.grassHeight(x + h, y) - terrain.grassHeight(x - h, y)) / (2 * h),
                                   (terrain.grassHeight(x, y + h) - terrain.grassHeight(x, y - h)) / (2 * h));
    EXPECT_LT((terrain.smoothGradient(x, y) - fd_smooth).norm(), 1e-7);
    EXPECT_LT((terrain.grassGradient(x, y) - fd_grass).norm(), 1e-7);
    EXPECT_LT((terrain.gradient(x, y) - fd_smooth - fd_grass).norm(), 2e-7);
    EXPECT_DOUBLE_EQ(terrain.height(x, y), terrain.smoothHeight(x, y) + terrain.grassHeight(x, y));
  }
}

TEST(SimTerrain, BoundsHoldEverywhereSampled) {
  const World world = generated(3);
  const Terrain& terrain = world.terrain();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-40.0, 50.0);
  for (int i = 0; i < 20000; ++i) {
    const double x = u(rng), y = u(rng);
    EXPECT_LE(terrain.smoothGradient(x, y).norm(), terrain.smoothSlopeBound());
    EXPECT_LE(std::abs(terrain.grassHeight(x, y)), terrain.grassAmplitudeBound());
    EXPECT_LE(terrain.grassGradient(x, y).norm(), terrain.grassSlopeBound());
  }
  // Grass is roughness of a centimetre or two.
  EXPECT_GE(terrain.grassAmplitudeBound(), 0.01);
  EXPECT_LE(terrain.grassAmplitudeBound(), 0.02);
}

TEST(SimTerrain, PlaneHasConstantGradientAndNoGrass) {
  const Terrain plane = Terrain::plane({0.1, -0.2}, 0.5);
  EXPECT_NEAR(plane.height(2.0, 3.0), 0.5 + 0.2 - 0.6, 1e-15);
  EXPECT_EQ(plane.gradient(-7.0, 1.0), Eigen::Vector2d(0.1, -0.2));
  EXPECT_EQ(plane.grassHeight(1.0, 1.0), 0.0);
  EXPECT_NEAR(plane.smoothSlopeBound(), std::hypot(0.1, 0.2), 1e-15);
}

TEST(SimWorld, CastRayAgreesWithBruteForceMarching) {
  const World world = generated(21, /*with_wall=*/true);
  ASSERT_TRUE(world.wall().has_value());
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> ux(-3.0, 17.0), uy(-3.0, 6.0), uz(0.2, 2.5), u01(0.0, 1.0);
  constexpr double kStep = 1e-3, kMaxRange = 10.0;
  int rays = 0, hits = 0, classes_seen[4] = {0, 0, 0, 0};
  while (rays < 300) {
    const double x = ux(rng), y = uy(rng);
    const Eigen::Vector3d origin(x, y, world.terrain().height(x, y) + uz(rng));
    if (insideSolid(world, origin)) continue;
    // Mostly level and downward rays, some upward (into crowns).
    const double azimuth = 2.0 * M_PI * u01(rng), elevation = (-60.0 + 80.0 * u01(rng)) * M_PI / 180.0;
    const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                            std::sin(elevation));
    ++rays;
    std::optional<double> brute_t;
    std::optional<SurfaceClass> brute_class;
    for (double t = kStep; t <= kMaxRange; t += kStep) {
      if (const std::optional<SurfaceClass> c = insideSolid(world, origin + t * d)) {
        brute_t = t;
        brute_class = c;
        break;
      }
    }
    const std::optional<Hit> hit = world.castRay(origin, d, kMaxRange);
    ASSERT_EQ(hit.has_value(), brute_t.has_value())
        << "ray " << rays << " from " << origin.transpose() << " along " << d.transpose();
    if (!hit) continue;
    ++hits;
    ++classes_seen[static_cast<int>(hit->surface)];
    // The true crossing lies in (t - step, t] of the brute-force march.
    EXPECT_GT(hit->range_m, *brute_t - kStep - 1e-9) << "ray " << rays;
    EXPECT_LE(hit->range_m, *brute_t + 1e-9) << "ray " << rays;
    EXPECT_EQ(hit->surface, *brute_class) << "ray " << rays;
    EXPECT_LT((hit->point_W - (origin + hit->range_m * d)).norm(), 1e-12);
    EXPECT_NEAR(hit->normal_W.norm(), 1.0, 1e-12);
    EXPECT_LT(hit->normal_W.dot(d), 0.0) << "the normal faces the ray";
  }
  EXPECT_GT(hits, 150);
  for (int c = 0; c < 4; ++c) EXPECT_GT(classes_seen[c], 0) << "surface class " << c << " never hit";
}

TEST(SimWorld, CastRayHitsAnalyticShapesExactly) {
  Tree tree;
  tree.position_W = {5.0, 0.0};
  tree.trunk_radius_m = 0.2;
  tree.trunk_bottom_z_m = -1.0;
  tree.trunk_top_z_m = 3.0;
  tree.crown_centre_W = {5.0, 0.0, 4.0};
  tree.crown_radii_m = {1.5, 1.0, 0.8};
  Wall wall;
  wall.centre_W = {0.0, 8.0, 1.0};
  wall.yaw_rad = M_PI / 2;  // long side along y
  wall.half_size_m = {2.0, 0.5, 1.0};
  const World world(Terrain(), {tree}, wall);

  // Level ray at the trunk: range = distance to the axis minus the radius.
  std::optional<Hit> hit = world.castRay({0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, SurfaceClass::Trunk);
  EXPECT_EQ(hit->object_index, 0);
  EXPECT_NEAR(hit->range_m, 4.8, 1e-12);
  EXPECT_NEAR(hit->normal_W.x(), -1.0, 1e-12);
  // Vertical ray down onto the crown top, and onto flat ground.
  hit = world.castRay({5.0, 0.0, 10.0}, {0.0, 0.0, -1.0}, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, SurfaceClass::Crown);
  EXPECT_NEAR(hit->range_m, 10.0 - 4.8, 1e-12);
  hit = world.castRay({1.0, 1.0, 2.5}, {0.0, 0.0, -1.0}, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, SurfaceClass::Ground);
  EXPECT_NEAR(hit->range_m, 2.5, 1e-5);
  // The wall (rotated: its thickness is along x here): face at y = 8 - 2.
  hit = world.castRay({0.0, 0.0, 1.0}, {0.0, 1.0, 0.0}, 20.0);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, SurfaceClass::Wall);
  EXPECT_NEAR(hit->range_m, 6.0, 1e-12);
  EXPECT_NEAR(hit->normal_W.y(), -1.0, 1e-12);
  // Beyond the maximum range: nothing.
  EXPECT_FALSE(world.castRay({0.0, 0.0, 1.0}, {1.0, 0.0, 0.0}, 4.7));
}

TEST(SimWorld, RaySteeperThanEverySlopeNeverReachesTheTerrain) {
  const World world(Terrain::plane({0.2, 0.0}));
  const Eigen::Vector3d up = Eigen::Vector3d(1.0, 0.0, 0.25).normalized();  // climbs faster than the slope
  EXPECT_FALSE(world.castRay({0.0, 0.0, 0.5}, up, 1000.0));
  const Eigen::Vector3d shallow = Eigen::Vector3d(1.0, 0.0, 0.1).normalized();  // the slope overtakes it
  const std::optional<Hit> hit = world.castRay({0.0, 0.0, 0.5}, shallow, 1000.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point_W.z(), 0.2 * hit->point_W.x(), 1e-6);
  EXPECT_NEAR(hit->point_W.x(), 0.5 / 0.1, 1e-4);  // 0.5 + 0.1 x = 0.2 x
}

TEST(SimWorld, CastRayRejectsANonUnitDirection) {
  const World world;
  EXPECT_THROW((void)world.castRay({0.0, 0.0, 1.0}, {0.0, 0.0, -2.0}, 10.0), std::invalid_argument);
  EXPECT_THROW((void)world.castRay({0.0, 0.0, 1.0}, {0.0, 0.0, -1.0}, -1.0), std::invalid_argument);
}

TEST(SimWorld, RejectsDegenerateTrees) {
  Tree tree;
  tree.trunk_radius_m = 0.0;
  EXPECT_THROW(World(Terrain(), {tree}), std::invalid_argument);
}

TEST(SimWorldGenerator, SameSeedGivesTheSameWorldOtherSeedsDiffer) {
  const World a = generated(5), b = generated(5), c = generated(6);
  ASSERT_EQ(a.trees().size(), b.trees().size());
  for (std::size_t i = 0; i < a.trees().size(); ++i) EXPECT_EQ(a.trees()[i].position_W, b.trees()[i].position_W);
  EXPECT_EQ(a.terrain().height(3.0, 4.0), b.terrain().height(3.0, 4.0));
  EXPECT_NE(a.terrain().height(3.0, 4.0), c.terrain().height(3.0, 4.0));
  EXPECT_NE(a.trees().front().position_W, c.trees().front().position_W);
}

TEST(SimWorldGenerator, TreesKeepClearOfThePathAndOfEachOther) {
  WorldConfig config;
  const std::vector<Eigen::Vector2d> path = paperPath();
  const World world = generated(8);
  ASSERT_EQ(static_cast<int>(world.trees().size()), config.num_trees);
  for (std::size_t i = 0; i < world.trees().size(); ++i) {
    const Tree& tree = world.trees()[i];
    double nearest = 1e9;
    for (const Eigen::Vector2d& p : path) nearest = std::min(nearest, (p - tree.position_W).norm());
    EXPECT_GE(nearest - tree.trunk_radius_m, config.tree_clearance_m - 0.01);  // polyline vs its vertices
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GE((world.trees()[j].position_W - tree.position_W).norm(), config.tree_spacing_m);
    // Trunks stand in the ground; crowns are high enough for the robot to pass under.
    const double ground = world.terrain().smoothHeight(tree.position_W.x(), tree.position_W.y());
    EXPECT_LT(tree.trunk_bottom_z_m, ground - 0.3);
    EXPECT_GE(tree.crown_centre_W.z() - tree.crown_radii_m.z(), ground + config.crown_clearance_m - 1e-9);
  }
}

TEST(SimWorldGenerator, WorldOriginIsAtTheStartOfThePath) {
  const World world = generated(4);
  EXPECT_NEAR(world.terrain().smoothHeight(0.0, 0.0), 0.0, 1e-12);
}

TEST(SimWorldGenerator, FlatConfigGivesAPureTiltedPlane) {
  WorldConfig config;
  config.incline_deg = 8.0;
  config.incline_azimuth_deg = 90.0;
  config.hill_slope_deg = 0.0;
  config.grass_amplitude_m = 0.0;
  config.num_trees = 0;
  const Result<World> world = generateWorld(config, 1, paperPath());
  ASSERT_TRUE(world);
  EXPECT_TRUE(world->terrain().hills().empty());
  EXPECT_TRUE(world->terrain().grass().empty());
  EXPECT_TRUE(world->trees().empty());
  EXPECT_NEAR(world->terrain().height(3.0, 2.0), 2.0 * std::tan(8.0 * M_PI / 180.0), 1e-12);
}

TEST(SimWorldGenerator, InvalidConfigAndImpossibleTreesAreErrors) {
  WorldConfig config;
  config.incline_deg = -1.0;
  Result<World> world = generateWorld(config, 1, paperPath());
  ASSERT_FALSE(world);
  EXPECT_NE(world.message().find("incline_deg"), std::string::npos);
  config = WorldConfig();
  config.num_trees = 500;  // cannot fit with 2.5 m spacing
  world = generateWorld(config, 1, paperPath());
  ASSERT_FALSE(world);
  EXPECT_NE(world.message().find("trees"), std::string::npos);
  EXPECT_FALSE(generateWorld(WorldConfig(), 1, {}));
}

}  // namespace
}  // namespace tilam::sim
