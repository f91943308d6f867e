// The views as scenes (no display needed): what each holds, checked against the document and the runs.
#include "tilam/inspector/scenes.h"

#include "tilam/inspector/cloud_colors.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "model_test_env.h"

namespace tilam::inspector {
namespace {

// Oracle: the simulator's true class of every point (`true_ground`, the session scan's labels) and its pose.
TEST(ScenesTest, GroundViewShowsTheScanAtItsTruePoseWithTheTrueClasses) {
  Result<std::vector<Scene>> scenes = buildView(inspector_test::document(), inspector_test::runs(),
                                                {ViewKind::Ground, 3, LocalizationMethod::Tilam, {}});
  ASSERT_TRUE(scenes) << scenes.message();
  ASSERT_EQ(scenes->size(), 1u);
  const Scene& scene = scenes->front();
  EXPECT_EQ(scene.clouds.at(0).color_mode, ColorMode::Class);
  const PointCloud& shown = scene.clouds.at(0).cloud;
  const Session& session = *inspector_test::document().session;
  const PointCloud& scan_L = session.scans[3].cloud_L;
  const std::vector<PointLabel>& truth = scan_L.label;
  ASSERT_EQ(shown.size(), scan_L.size());
  ASSERT_EQ(shown.label.size(), shown.size());
  ASSERT_EQ(truth.size(), scan_L.size()) << "the simulator labels every point";

  // Where: each point at the simulator's pose of the scan.
  const Eigen::Isometry3d T_W_L = *groundTruthScanPose(session, 3) * session.manifest.robot.T_B_L;
  for (std::size_t i = 0; i < shown.size(); ++i)
    ASSERT_LT((shown.points[i].cast<double>() - T_W_L * scan_L.points[i].cast<double>()).norm(), 1e-4) << i;

  // What: the classes against the true ones (measured on this scan: precision 0.9959, recall 1.0000).
  std::size_t tp = 0, fp = 0, fn = 0, ground = 0, non_ground = 0;
  for (std::size_t i = 0; i < shown.size(); ++i) {
    if (truth[i] == PointLabel::Unknown) continue;
    const bool predicted = shown.label[i] == PointLabel::Ground, actual = truth[i] == PointLabel::Ground;
    tp += predicted && actual;
    fp += predicted && !actual;
    fn += !predicted && actual;
    ground += actual;
    non_ground += !actual;
  }
  ASSERT_GT(ground, shown.size() / 2) << "the scan is mostly terrain";
  ASSERT_GT(non_ground, 100u) << "and has trees";
  const double precision = static_cast<double>(tp) / static_cast<double>(tp + fp);
  const double recall = static_cast<double>(tp) / static_cast<double>(tp + fn);
  EXPECT_GE(precision, 0.993);
  EXPECT_GE(recall, 0.998);
  // The caption's score is that one.
  char expected[96];
  std::snprintf(expected, sizeof(expected), "against the true classes: precision %.3f, recall %.3f", precision, recall);
  EXPECT_NE(std::find(scene.notes.begin(), scene.notes.end(), std::string(expected)), scene.notes.end())
      << "no note \"" << expected << "\"";
}

TEST(ScenesTest, TrajectoryViewHasEveryMethodTheTruthAndEveryMarker) {
  Result<std::vector<Scene>> scenes = buildView(inspector_test::document(), inspector_test::runs(),
                                                {ViewKind::Trajectory, -1, LocalizationMethod::Tilam, {}});
  ASSERT_TRUE(scenes) << scenes.message();
  const Scene& scene = scenes->front();
  std::set<std::string> names;
  for (const PolylineLayer& l : scene.polylines) names.insert(l.name);
  EXPECT_EQ(names,
            (std::set<std::string>{"trajectory tilam", "trajectory icp-slam", "trajectory odometry", "ground truth"}));
  for (const PolylineLayer& l : scene.polylines)
    EXPECT_EQ(l.dashed, l.name == "trajectory icp-slam" || l.name == "trajectory odometry");
  ASSERT_EQ(scene.markers.size(), 1u);
  EXPECT_EQ(scene.markers.front().points.size(), inspector_test::document().session->markers.size());
  EXPECT_EQ(scene.camera, CameraPreset::Top);
}

TEST(ScenesTest, PaperTerrainModelBecomesOneTrianglePerPaperTriangle) {
  PipelineSettings settings;
  settings.terrain = TerrainModelKind::Paper;
  Result<std::shared_ptr<const PipelineResult>> run = runMethod(inspector_test::document(), settings);
  ASSERT_TRUE(run) << run.message();
  ASSERT_FALSE((*run)->terrain_models.empty());
  const TerrainSnapshot& snapshot = (*run)->terrain_models.front();
  ASSERT_TRUE(snapshot.paper);
  const Scene scene = terrainScene(snapshot, {}, (*run)->trajectory);
  ASSERT_EQ(scene.surfaces.size(), 1u);
  const SurfaceLayer& surface = scene.surfaces.front();
  EXPECT_EQ(surface.triangles.size(), snapshot.paper->triangles().size());
  EXPECT_EQ(surface.vertices.size(), 3 * surface.triangles.size());
  // The slope of each triangle is the angle of its normal from vertical: the paper scenario's 6-12 deg hills.
  for (double v : surface.values) {
    EXPECT_GE(v, 0.0);
    EXPECT_LT(v, 25.0);
  }
}

TEST(ScenesTest, SurfaceTerrainHasTwoTrianglesPerCoveredCell) {
  const TerrainSnapshot& snapshot = inspector_test::runs().at(LocalizationMethod::Tilam)->terrain_models.front();
  ASSERT_TRUE(snapshot.surface);
  const SurfaceTerrainGrid& grid = snapshot.surface->grid();
  std::size_t cells = 0;
  for (int j = 0; j + 1 < grid.ny; ++j)
    for (int i = 0; i + 1 < grid.nx; ++i) {
      bool all = true;
      for (auto [a, b] : {std::pair{i, j}, {i + 1, j}, {i, j + 1}, {i + 1, j + 1}})
        all = all && grid.state[grid.index(a, b)] != TerrainNodeState::Uncovered;
      cells += all;
    }
  const Scene scene = terrainScene(snapshot, {}, {});
  EXPECT_EQ(scene.surfaces.front().triangles.size(), 2 * cells);
  EXPECT_EQ(scene.surfaces.front().vertices.size(), grid.size());
}

TEST(ScenesTest, MergeViewShowsTheSourceBeforeAndAfterOverTheSameTarget) {
  Result<std::vector<Scene>> scenes = buildView(inspector_test::document(), inspector_test::runs(),
                                                {ViewKind::Merge, 1, LocalizationMethod::IcpSlam, {}});
  ASSERT_TRUE(scenes) << scenes.message();
  ASSERT_EQ(scenes->size(), 2u);
  const Scene& before = (*scenes)[0];
  const Scene& after = (*scenes)[1];
  EXPECT_EQ(before.clouds.at(0).cloud.points, after.clouds.at(0).cloud.points) << "the target does not move";
  EXPECT_EQ(before.clouds.at(1).cloud.size(), after.clouds.at(1).cloud.size());
  EXPECT_NE(before.clouds.at(1).cloud.points, after.clouds.at(1).cloud.points) << "ICP moved the source";
}

TEST(ScenesTest, ViewsADocumentCannotShowAreErrors) {
  InspectorDocument cloud;
  cloud.path = "cloud.pcd";
  for (int i = 0; i < 100; ++i) cloud.cloud.points.emplace_back(0.1 * i, 0.0, 0.0);
  cloud.cloud.label.assign(100, PointLabel::Ground);
  for (ViewKind v : {ViewKind::Trajectory, ViewKind::Merge}) {
    Result<std::vector<Scene>> scenes = buildView(cloud, {}, {v, -1, LocalizationMethod::Tilam, {}});
    ASSERT_FALSE(scenes);
    EXPECT_NE(scenes.message().find("session"), std::string::npos) << scenes.message();
  }
  Result<std::vector<Scene>> beyond = buildView(inspector_test::document(), inspector_test::runs(),
                                                {ViewKind::Scan, 99, LocalizationMethod::Tilam, {}});
  ASSERT_FALSE(beyond);
  EXPECT_NE(beyond.message().find("no scan 99"), std::string::npos) << beyond.message();
  Result<std::vector<Scene>> first = buildView(inspector_test::document(), inspector_test::runs(),
                                               {ViewKind::Merge, 0, LocalizationMethod::Tilam, {}});
  ASSERT_FALSE(first);
  EXPECT_NE(first.message().find("scan 0 starts the map"), std::string::npos) << first.message();
}

TEST(ColorCloud, FallsBackToHeightWithoutTheAttributeAndRampsOverTheRange) {
  PointCloud cloud;
  for (int i = 0; i <= 10; ++i) cloud.points.emplace_back(0.0, 0.0, i);
  const CloudColors byClass = colorCloud(cloud, ColorMode::Class, {});
  EXPECT_EQ(byClass.mode_used, ColorMode::Height);
  ASSERT_TRUE(byClass.ramp);
  EXPECT_EQ(byClass.ramp->lo, 0.0);
  EXPECT_EQ(byClass.ramp->hi, 10.0);
  EXPECT_EQ(byClass.rgb.front(), palette::ramp(0.0));
  EXPECT_EQ(byClass.rgb.back(), palette::ramp(1.0));
  cloud.line = {0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 11};
  const CloudColors byScan = colorCloud(cloud, ColorMode::ScanIndex, {});
  EXPECT_EQ(byScan.rgb[2], palette::category(1));
  EXPECT_EQ(byScan.rgb[10], palette::category(1)) << "the palette cycles after 10";
}

// A cloud file without classes is split on opening with the method `tilam ground --method auto` picks, and the
// ground view's caption says which: the synthetic map (here 100,000 points over the same 200 m x 200 m,
// all ground) is a map, a KITTI scan is a scan.
TEST(ScenesTest, CloudFileCaptionSaysWhichGroundMethodSplitIt) {
  const std::filesystem::path dir = std::filesystem::path(TILAM_TEST_OUTPUT_DIR) / "ground-method";
  std::filesystem::create_directories(dir);
  const std::filesystem::path map_file = dir / "synthetic-map.xyz";
  {
    std::ofstream xyz(map_file);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(-100.0, 100.0);
    for (int i = 0; i < 100000; ++i) {
      const double x = u(rng), y = u(rng);
      xyz << x << " " << y << " " << 0.05 * x + 0.3 * std::sin(y / 7.0) << "\n";
    }
  }
  const std::filesystem::path kitti =
      std::filesystem::path(TILAM_TEST_DATA_DIR) / "kitti00-semantickitti-6frames" / "000000.bin";
  for (const auto& [file, method] : {std::pair{map_file, "map method"}, std::pair{kitti, "scan method"}}) {
    Result<InspectorDocument> doc = openDocument(file);
    ASSERT_TRUE(doc) << doc.message();
    Result<std::vector<Scene>> scenes = buildView(*doc, {}, {ViewKind::Ground, 0, LocalizationMethod::Tilam, {}});
    ASSERT_TRUE(scenes) << scenes.message();
    const std::string& title = scenes->front().title;
    EXPECT_NE(title.find(method), std::string::npos) << title;
    EXPECT_NE(title.find("detected"), std::string::npos) << title;
    if (file == map_file) {
      const std::vector<PointLabel>& labels = scenes->front().clouds.at(0).cloud.label;
      EXPECT_EQ(std::count(labels.begin(), labels.end(), PointLabel::Ground), 100000) << title;
    }
  }
}

}  // namespace
}  // namespace tilam::inspector
