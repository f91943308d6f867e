// Ground separation on simulated LMS200 turntable scans, whose labels are the ray caster's truth: trunks at a
// slope change, the paper scenario's seeds, slope settings and a wall, scan lines against pseudo scan lines.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/core/ground/ground_filter.h"
#include "tilam/drivers/sim/laser.h"
#include "tilam/drivers/sim/simulator.h"

namespace tilam {
namespace {

// A scan in the world frame at its true pose, as the pipeline hands it to the filter.
struct WorldScan {
  PointCloud cloud_W;
  Eigen::Vector3d sensor_W;
  Eigen::Vector3d seed_W;
};

std::vector<WorldScan> worldScans(const Session& session) {
  std::vector<WorldScan> scans;
  for (std::size_t k = 0; k < session.scans.size(); ++k) {
    const std::optional<Eigen::Isometry3d> T_W_B = groundTruthScanPose(session, k);
    EXPECT_TRUE(T_W_B.has_value()) << "scan " << k;
    if (!T_W_B) continue;
    const Eigen::Isometry3d T_W_L = *T_W_B * session.manifest.robot.T_B_L;
    scans.push_back({transformed(session.scans[k].cloud_L, T_W_L), T_W_L.translation(), T_W_B->translation()});
  }
  return scans;
}

GroundScore classifyAndScore(const WorldScan& scan, const GroundFilterSettings& settings = {}) {
  Result<std::vector<PointLabel>> labels = classifyGround(scan.cloud_W, scan.sensor_W, scan.seed_W, settings);
  EXPECT_TRUE(labels.isOk()) << labels.message();
  if (!labels) return {};
  return scoreGround(*labels, scan.cloud_W.label);
}

TEST(GroundFilter, TreeTrunkRightAfterSlopeChangeIsNotGround) {
  // Flat ground that turns into a 20 deg hillside (the flank of a wide hill) 3-4 m ahead of the laser, with one
  // trunk where the slope starts to change and one where it is steepest. The laser stands on the flat part.
  const sim::GaussianHill hill{Eigen::Vector2d(7.5, 0.0), 1.2, 2.0};  // steepest (0.36) at x = 5.5
  const sim::Terrain terrain(0.0, Eigen::Vector2d::Zero(), {hill}, {});
  std::vector<sim::Tree> trees(2);
  trees[0].position_W = Eigen::Vector2d(4.0, -0.4);
  trees[1].position_W = Eigen::Vector2d(5.5, 1.2);
  for (sim::Tree& tree : trees) {
    tree.trunk_radius_m = 0.15;
    tree.trunk_bottom_z_m = -0.5;
    tree.trunk_top_z_m = 4.0;
    tree.crown_centre_W = Eigen::Vector3d(tree.position_W.x(), tree.position_W.y(), 4.5);
    tree.crown_radii_m = Eigen::Vector3d(1.0, 1.0, 0.8);
  }
  const sim::World world(terrain, trees);
  const Eigen::Vector3d seed_W(0.0, 0.0, terrain.height(0.0, 0.0));
  const Eigen::Isometry3d T_W_L(Eigen::Translation3d(seed_W + Eigen::Vector3d(0.0, 0.0, 0.5)));
  const Scan scan = sim::simulateScan(world, LaserSensor{}, sim::LaserReturnModel{}, T_W_L, 11, 0);
  const PointCloud cloud_W = transformed(scan.cloud_L, T_W_L);
  ASSERT_TRUE(cloud_W.hasLine());

  Result<std::vector<PointLabel>> labels = classifyGround(cloud_W, T_W_L.translation(), seed_W, GroundFilterSettings{});
  ASSERT_TRUE(labels.isOk()) << labels.message();
  std::size_t trunk_points = 0, trunk_as_ground = 0;
  for (std::size_t i = 0; i < cloud_W.size(); ++i) {
    const Eigen::Vector3d& p = cloud_W.points[i];
    if (cloud_W.label[i] != PointLabel::NonGround) continue;
    // Above its foot (10 cm, twice the 5 cm of limit_slope * min_run_m) no trunk or crown point is ground.
    const double above_terrain_m = p.z() - terrain.height(p.x(), p.y());
    if (above_terrain_m < 0.1) continue;
    ++trunk_points;
    if ((*labels)[i] == PointLabel::Ground) ++trunk_as_ground;
  }
  EXPECT_GT(trunk_points, 500u);
  EXPECT_EQ(trunk_as_ground, 0u) << "of " << trunk_points;
  const GroundScore s = scoreGround(*labels, cloud_W.label);
  EXPECT_GE(s.precision, 0.97);
  EXPECT_GE(s.recall, 0.97);  // the hillside, also behind the trunks, stays ground
}

void expectEveryScanAbove097(const sim::SimulatorConfig& config) {
  Result<Session> session = sim::simulate(config);
  ASSERT_TRUE(session.isOk()) << session.message();
  const std::vector<WorldScan> scans = worldScans(*session);
  ASSERT_FALSE(scans.empty());
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const GroundScore s = classifyAndScore(scans[k]);
    EXPECT_GE(s.precision, 0.97) << "scan " << k;
    EXPECT_GE(s.recall, 0.97) << "scan " << k;
    std::cout << "scan " << k << ": precision " << s.precision << ", recall " << s.recall << " (" << s.scored
              << " points)\n";
  }
}

class GroundFilterSeed : public ::testing::TestWithParam<int> {};

TEST_P(GroundFilterSeed, PaperScenarioScansReachPrecisionAndRecallOf097) {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", static_cast<std::uint64_t>(GetParam()));
  ASSERT_TRUE(config.isOk()) << config.message();
  expectEveryScanAbove097(*config);
}

INSTANTIATE_TEST_SUITE_P(GroundFilter, GroundFilterSeed, ::testing::Values(1, 2, 3, 4, 5),
                         [](const ::testing::TestParamInfo<int>& info) { return "Seed" + std::to_string(info.param); });

struct Slopes {
  double incline_deg;
  double hill_slope_deg;
  bool with_wall;
};

class GroundFilterSlopes : public ::testing::TestWithParam<Slopes> {};

TEST_P(GroundFilterSlopes, ScansReachPrecisionAndRecallOf097) {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", 1);
  ASSERT_TRUE(config.isOk()) << config.message();
  config->world.incline_deg = GetParam().incline_deg;
  config->world.hill_slope_deg = GetParam().hill_slope_deg;
  config->world.with_wall = GetParam().with_wall;
  config->scan_spacing_m = 7.5;  // scans at 0, 7.5 and 15 m of the path
  expectEveryScanAbove097(*config);
}

std::vector<Slopes> slopeSettings() {
  std::vector<Slopes> settings;
  for (const double incline : {0.0, 5.0, 10.0, 15.0})
    for (const double hill : {0.0, 3.0, 6.0}) settings.push_back({incline, hill, false});
  settings.push_back({10.0, 4.5, true});
  return settings;
}

INSTANTIATE_TEST_SUITE_P(GroundFilter, GroundFilterSlopes, ::testing::ValuesIn(slopeSettings()),
                         [](const ::testing::TestParamInfo<Slopes>& info) {
                           std::ostringstream name;
                           name << "Incline" << info.param.incline_deg << "Hill" << info.param.hill_slope_deg
                                << (info.param.with_wall ? "Wall" : "");
                           std::string text = name.str();
                           std::replace(text.begin(), text.end(), '.', 'p');  // test names are identifiers
                           return text;
                         });

TEST(GroundFilter, PseudoScanLinesAgreeWithScanLinesOnASimulatedScan) {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", 2);
  ASSERT_TRUE(config.isOk()) << config.message();
  config->scan_spacing_m = 100.0;  // the first scan only
  Result<Session> session = sim::simulate(*config);
  ASSERT_TRUE(session.isOk()) << session.message();
  const std::vector<WorldScan> scans = worldScans(*session);
  ASSERT_EQ(scans.size(), 1u);
  WorldScan pseudo = scans[0];
  pseudo.cloud_W.line.clear();
  const auto labels = [](const WorldScan& s) {
    return classifyGround(s.cloud_W, s.sensor_W, s.seed_W, GroundFilterSettings{});
  };
  Result<std::vector<PointLabel>> a = labels(scans[0]), b = labels(pseudo);
  ASSERT_TRUE(a.isOk() && b.isOk());
  std::size_t same = 0;
  for (std::size_t i = 0; i < a->size(); ++i) same += (*a)[i] == (*b)[i];
  // The turntable's fans are 0.5 deg apart, so each 1 deg bin holds about two of them (and the robot's tilt
  // bends them slightly): close, not identical.
  EXPECT_GE(static_cast<double>(same) / static_cast<double>(a->size()), 0.98);
  const GroundScore s = scoreGround(*b, pseudo.cloud_W.label);
  EXPECT_GE(s.precision, 0.97);
  EXPECT_GE(s.recall, 0.97);
}

}  // namespace
}  // namespace tilam
