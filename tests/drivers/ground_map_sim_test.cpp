// Ground split of merged maps of simulated scans (map_ground.h, ground_split.h): each scan of a simulated
// session put in the world at its ground-truth pose with its true_ground labels, the scans concatenated (a
// map from another tool: no scan lines, no sensor). Scored against the ray caster's classes; the detector must
// call each single scan a scan and each merged map a map.
#include <algorithm>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/core/ground/ground_split.h"
#include "tilam/core/ground/map_ground.h"
#include "tilam/drivers/sim/simulator.h"

namespace tilam {
namespace {

struct SimulatedMap {
  std::vector<PointCloud> scans_L;                           // each scan in its laser frame, as a scan file holds it
  PointCloud map_W;                                          // all scans at their true poses, labels = true_ground
  Eigen::Isometry3d T_W_L0 = Eigen::Isometry3d::Identity();  // the first scan's laser pose
};

SimulatedMap simulatedMap(const sim::SimulatorConfig& config) {
  SimulatedMap m;
  Result<Session> session = sim::simulate(config);
  EXPECT_TRUE(session.isOk()) << session.message();
  if (!session) return m;
  for (std::size_t k = 0; k < session->scans.size(); ++k) {
    const std::optional<Eigen::Isometry3d> T_W_B = groundTruthScanPose(*session, k);
    EXPECT_TRUE(T_W_B.has_value()) << "scan " << k;
    if (!T_W_B) continue;
    const Eigen::Isometry3d T_W_L = *T_W_B * session->manifest.robot.T_B_L;
    if (k == 0) m.T_W_L0 = T_W_L;
    const PointCloud& scan = session->scans[k].cloud_L;
    m.scans_L.push_back(scan);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      m.map_W.points.push_back(T_W_L * scan.points[i]);
      m.map_W.label.push_back(scan.label[i]);
    }
  }
  return m;
}

sim::SimulatorConfig paperConfig(std::uint64_t seed) {
  Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", seed);
  EXPECT_TRUE(config.isOk()) << config.message();
  return config.isOk() ? *config : sim::SimulatorConfig{};
}

class GroundMapSeed : public ::testing::TestWithParam<int> {};

TEST_P(GroundMapSeed, MergedPaperScansAreAMapAndTheMapMethodFindsTheirTrueGround) {
  const SimulatedMap m = simulatedMap(paperConfig(static_cast<std::uint64_t>(GetParam())));
  ASSERT_EQ(m.scans_L.size(), 6u);
  // Each scan alone, in its own laser frame, is a scan.
  for (std::size_t k = 0; k < m.scans_L.size(); ++k) {
    Result<CloudKindEvidence> e = detectCloudKind(m.scans_L[k]);
    ASSERT_TRUE(e.isOk()) << e.message();
    EXPECT_EQ(e->kind, CloudKind::Scan) << "scan " << k << ": " << e->behind_fraction;
    std::cout << "seed " << GetParam() << " scan " << k << ": " << 100.0 * e->behind_fraction << " % behind\n";
  }
  // The merged map is a map, in the world frame (origin on the ground at the start) and in the first scan's
  // laser frame (origin where a sensor was). Measured over seeds 1-5, behind: single scans 0 %, the maps
  // 38-71 % in the world frame and 1.36-4.25 % in the laser frame; KITTI scans 0.14-0.16 % (ground_tests); the
  // threshold is 0.5 %.
  for (const bool laser_frame : {false, true}) {
    const PointCloud map = laser_frame ? transformed(m.map_W, m.T_W_L0.inverse()) : m.map_W;
    Result<CloudKindEvidence> e = detectCloudKind(map);
    ASSERT_TRUE(e.isOk()) << e.message();
    EXPECT_EQ(e->kind, CloudKind::Map) << (laser_frame ? "laser frame" : "world frame") << ": " << e->behind_fraction;
    std::cout << "seed " << GetParam() << " merged map, " << (laser_frame ? "first laser frame" : "world frame") << ": "
              << 100.0 * e->behind_fraction << " % behind\n";
  }
  Result<GroundSplit> split = splitGround(m.map_W);
  ASSERT_TRUE(split.isOk()) << split.message();
  EXPECT_EQ(split->method, CloudKind::Map);
  const GroundScore s = scoreGround(split->labels, m.map_W.label);
  std::cout << "seed " << GetParam() << " merged map (" << m.map_W.size() << " points): precision " << s.precision
            << ", recall " << s.recall << "\n";
  // Measured over seeds 1-5: precision 0.9874-0.9919 (the errors: trunk feet within the band), recall
  // 0.99982-1; the bounds leave a margin of about 0.007 and 0.002 below the worst seed.
  EXPECT_GE(s.precision, 0.98);
  EXPECT_GE(s.recall, 0.998);
}

INSTANTIATE_TEST_SUITE_P(GroundMap, GroundMapSeed, ::testing::Values(1, 2, 3, 4, 5),
                         [](const ::testing::TestParamInfo<int>& info) { return "Seed" + std::to_string(info.param); });

TEST(GroundMap, WallAndTreesOnAMergedMapStayNonGround) {
  sim::SimulatorConfig config = paperConfig(1);
  config.world.with_wall = true;
  const SimulatedMap m = simulatedMap(config);
  Result<sim::Simulator> simulator = sim::Simulator::create(config);
  ASSERT_TRUE(simulator.isOk()) << simulator.message();
  const sim::Terrain& terrain = simulator->world().terrain();
  Result<std::vector<PointLabel>> labels = classifyGroundInMap(m.map_W);
  ASSERT_TRUE(labels.isOk()) << labels.message();
  // A trunk, crown or wall point higher above the terrain than the widest band (limit_dz_m + a cell's rise at
  // the steepest slope the surface keeps, limit_slope) is never ground.
  const MapGroundSettings s;
  const double band_m = s.limit_dz_m + s.limit_slope * s.cell_size_m;
  std::size_t high = 0, high_as_ground = 0;
  for (std::size_t i = 0; i < m.map_W.size(); ++i) {
    if (m.map_W.label[i] != PointLabel::NonGround) continue;
    const Eigen::Vector3d& p = m.map_W.points[i];
    if (p.z() - terrain.height(p.x(), p.y()) <= band_m) continue;
    ++high;
    high_as_ground += (*labels)[i] == PointLabel::Ground;
  }
  EXPECT_GT(high, 10000u);
  EXPECT_EQ(high_as_ground, 0u) << "of " << high;
  const GroundScore score = scoreGround(*labels, m.map_W.label);
  std::cout << "merged map with a wall: precision " << score.precision << ", recall " << score.recall << "\n";
  // Measured: precision 0.9827, recall 1 (seed 1 with the wall); bounds with the margin of the seeds' test.
  EXPECT_GE(score.precision, 0.975);
  EXPECT_GE(score.recall, 0.998);
}

}  // namespace
}  // namespace tilam
