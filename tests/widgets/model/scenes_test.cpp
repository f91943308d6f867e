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
#include <Eigen/Eigenvalues>

#include "model_test_env.h"
#include "real_data.h"
#include "tilam/core/terrain/observability.h"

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

// Oracle: observabilityMap (core, terrain/observability.h) on the same model with the run's heading, computed
// here: the surface's vertex k is the grid's node k (terrainMesh), its value 1 / sqrt(h^T I h) there.
TEST(ScenesTest, SigmaColouringIsOneConstraintsAlongTrackSigmaAtEachNode) {
  const PipelineResult& run = *inspector_test::runs().at(LocalizationMethod::Tilam);
  ASSERT_FALSE(run.terrain_models.empty());
  const TerrainSnapshot& snapshot = run.terrain_models.front();
  ASSERT_TRUE(snapshot.surface);
  const Scene scene = terrainScene(snapshot, {}, run.trajectory, TerrainColoring::Sigma, run.settings.ekf);
  ASSERT_EQ(scene.surfaces.size(), 1u);
  const SurfaceLayer& surface = scene.surfaces.front();
  EXPECT_TRUE(surface.log_scale);
  EXPECT_EQ(surface.value_min, kSigmaColorMinM);
  EXPECT_EQ(surface.value_max, kSigmaColorMaxM);
  EXPECT_EQ(surface.value_title, "sigma (m, log)");
  EXPECT_NE(surface.legend.find("predicted along-track 1-sigma of one terrain constraint"), std::string::npos);
  const ObservabilityMap map =
      observabilityMap(*snapshot.surface, nearestPoseHeading(run.trajectory), run.settings.ekf);
  ASSERT_EQ(surface.values.size(), map.size());
  std::size_t finite = 0, covered = 0;
  for (std::size_t k = 0; k < map.size(); ++k) {
    const double information = map.along_information[k];
    covered += !std::isnan(information);
    if (std::isnan(information) || information <= 1e-12) {
      EXPECT_TRUE(std::isnan(surface.values[k])) << k << ": " << surface.values[k];
      continue;
    }
    ++finite;
    EXPECT_NEAR(surface.values[k], 1.0 / std::sqrt(information), 1e-12 * surface.values[k]) << k;
  }
  // The paper scenario's hills: most of the footprint-covered nodes tell something along track.
  EXPECT_GT(covered, map.size() / 4);
  EXPECT_GT(finite, covered / 2) << finite << " of " << covered;
  // buildView's Terrain view with --terrain-color sigma is this scene.
  ViewRequest request{ViewKind::Terrain, snapshot.scan_index, LocalizationMethod::Tilam, {}};
  request.terrain_coloring = TerrainColoring::Sigma;
  Result<std::vector<Scene>> built = buildView(inspector_test::document(), inspector_test::runs(), request);
  ASSERT_TRUE(built) << built.message();
  const std::vector<double>& shown = built->front().surfaces.front().values;
  ASSERT_EQ(shown.size(), surface.values.size());
  for (std::size_t k = 0; k < shown.size(); ++k)
    EXPECT_TRUE(shown[k] == surface.values[k] || (std::isnan(shown[k]) && std::isnan(surface.values[k]))) << k;
}

// Without a path there is no heading: the worst one, observabilityMap's worst_along_information, and the colour
// bar says so.
TEST(ScenesTest, SigmaColouringWithoutAPathIsTheWorstHeadings) {
  const PipelineResult& run = *inspector_test::runs().at(LocalizationMethod::Tilam);
  const TerrainSnapshot& snapshot = run.terrain_models.front();
  const Scene scene = terrainScene(snapshot, {}, {}, TerrainColoring::Sigma, run.settings.ekf);
  const SurfaceLayer& surface = scene.surfaces.front();
  EXPECT_EQ(surface.value_title, "worst sigma (m, log)");
  bool said = false;
  for (const std::string& note : scene.notes) said = said || note.find("(worst heading)") != std::string::npos;
  EXPECT_TRUE(said) << "no caption line says the heading is the worst";
  const ObservabilityMap map = observabilityMap(*snapshot.surface, {}, run.settings.ekf);
  ASSERT_EQ(surface.values.size(), map.size());
  std::size_t finite = 0;
  for (std::size_t k = 0; k < map.size(); ++k) {
    const double information = map.worst_along_information[k];
    if (std::isnan(information) || information <= 1e-12) {
      EXPECT_TRUE(std::isnan(surface.values[k])) << k;
    } else {
      ++finite;
      EXPECT_NEAR(surface.values[k], 1.0 / std::sqrt(information), 1e-12 * surface.values[k]) << k;
    }
  }
  EXPECT_GT(finite, 0u);
}

// A plane tells nothing along track (docs/method.md §Observability): every vertex has no value (grey), and the
// caption says so. A tilted plane, 0.1 m/m up along x, fitted from its points.
TEST(ScenesTest, SigmaColouringOfAPlaneIsNoInformationEverywhere) {
  PointCloud ground;
  for (int i = 0; i <= 120; ++i)
    for (int j = 0; j <= 120; ++j) {
      const double x = 0.05 * i, y = 0.05 * j;
      ground.points.emplace_back(x, y, 0.1 * x);
      ground.label.push_back(PointLabel::Ground);
    }
  Result<SurfaceTerrainModel> model = SurfaceTerrainModel::build(ground, RobotGeometry{}, SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  TerrainSnapshot snapshot;
  snapshot.surface = std::make_shared<const SurfaceTerrainModel>(std::move(*model));
  Trajectory path;
  for (int k = 0; k <= 10; ++k) {
    StampedPose p;
    p.t_s = k;
    p.T_W_B.translation() = Eigen::Vector3d(0.5 + 0.5 * k, 3.0, 0.0);
    path.push_back(p);
  }
  for (const Trajectory& heading_from : {path, Trajectory{}}) {
    const Scene scene = terrainScene(snapshot, ground, heading_from, TerrainColoring::Sigma, EkfSettings{});
    const SurfaceLayer& surface = scene.surfaces.front();
    ASSERT_FALSE(surface.values.empty());
    ASSERT_FALSE(surface.triangles.empty()) << "the plane is covered";
    for (double v : surface.values) EXPECT_TRUE(std::isnan(v)) << v;
    EXPECT_FALSE(surface.nan_legend.empty());
    bool said = false;
    for (const std::string& note : scene.notes) said = said || note.find("none anywhere") != std::string::npos;
    EXPECT_TRUE(said) << "no caption line says the terrain tells nothing";
  }
}

// The paper model has no grid: its triangles' corners are sampled with terrainObservability (the oracle here).
TEST(ScenesTest, SigmaColouringOfThePaperModelSamplesItsTrianglesCorners) {
  PipelineSettings settings;
  settings.terrain = TerrainModelKind::Paper;
  Result<std::shared_ptr<const PipelineResult>> run = runMethod(inspector_test::document(), settings);
  ASSERT_TRUE(run) << run.message();
  const TerrainSnapshot& snapshot = (*run)->terrain_models.front();
  ASSERT_TRUE(snapshot.paper);
  const EkfSettings& ekf = (*run)->settings.ekf;
  const Scene scene = terrainScene(snapshot, {}, (*run)->trajectory, TerrainColoring::Sigma, ekf);
  const SurfaceLayer& surface = scene.surfaces.front();
  ASSERT_EQ(surface.values.size(), surface.vertices.size());
  const HeadingFunction heading = nearestPoseHeading((*run)->trajectory);
  std::size_t finite = 0;
  for (std::size_t k = 0; k < surface.vertices.size(); ++k) {
    const Eigen::Vector2d xy = surface.vertices[k].head<2>();
    const std::optional<TerrainObservability> o = terrainObservability(*snapshot.paper, xy, heading(xy), ekf);
    if (!o || !(o->along_information > 1e-12)) {
      EXPECT_TRUE(std::isnan(surface.values[k])) << k;
    } else {
      ++finite;
      EXPECT_NEAR(surface.values[k], 1.0 / std::sqrt(o->along_information), 1e-12 * surface.values[k]) << k;
    }
  }
  EXPECT_GT(finite, surface.values.size() / 2);
}

// Oracles: the covariance of the pose each band point sits on (its largest eigenvalue by Eigen's solver), and
// the path's own direction there from the trajectory's poses about 0.25 m either side.
TEST(ScenesTest, TrajectoryViewHasTilamsSigmaBandOfItsCovariances) {
  Result<std::vector<Scene>> scenes = buildView(inspector_test::document(), inspector_test::runs(),
                                                {ViewKind::Trajectory, -1, LocalizationMethod::Tilam, {}});
  ASSERT_TRUE(scenes) << scenes.message();
  const Scene& scene = scenes->front();
  ASSERT_EQ(scene.bands.size(), 1u);
  const BandLayer& band = scene.bands.front();
  EXPECT_EQ(band.legend, "TILAM ±1 sigma (EKF)");
  const PipelineResult& run = *inspector_test::runs().at(LocalizationMethod::Tilam);
  const Trajectory& t = run.trajectory;
  ASSERT_EQ(run.position_covariance_xy_m2.size(), t.size());
  ASSERT_GE(band.centre.size(), 10u);
  ASSERT_EQ(band.half_width_m.size(), band.centre.size());
  ASSERT_EQ(band.left.size(), band.centre.size());
  ASSERT_EQ(band.right.size(), band.centre.size());
  // Decimated: a point about every kSigmaBandSpacingM of the path, from its first pose to its last.
  EXPECT_EQ(band.centre.front(), t.front().T_W_B.translation());
  EXPECT_EQ(band.centre.back(), t.back().T_W_B.translation());
  const double length = pathLength(t);
  EXPECT_LE(static_cast<double>(band.centre.size()), length / kSigmaBandSpacingM + 2.0);
  EXPECT_GE(static_cast<double>(band.centre.size()), 0.8 * length / kSigmaBandSpacingM);
  double widest = 0.0;
  std::size_t from = 0;
  for (std::size_t i = 0; i < band.centre.size(); ++i) {
    if (i + 1 < band.centre.size() && i > 0) {
      EXPECT_GE((band.centre[i] - band.centre[i - 1]).head<2>().norm(), kSigmaBandSpacingM) << i;
    }
    std::size_t k = from;
    while (k < t.size() && t[k].T_W_B.translation() != band.centre[i]) ++k;
    ASSERT_LT(k, t.size()) << "band point " << i << " is on no pose";
    from = k;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(run.position_covariance_xy_m2[k]);
    const double w = std::sqrt(eigen.eigenvalues()(1));
    EXPECT_NEAR(band.half_width_m[i], w, 1e-12) << i;
    widest = std::max(widest, w);
    const Eigen::Vector3d to_left = band.left[i] - band.centre[i];
    EXPECT_NEAR(to_left.norm(), w, 1e-9) << i;
    EXPECT_NEAR((band.centre[i] - band.right[i] - to_left).norm(), 0.0, 1e-9) << i << ": right mirrors left";
    EXPECT_EQ(to_left.z(), 0.0) << i;
    // On the path's normal, to its left: the path's direction from the poses ~0.25 m before and after.
    std::size_t a = k, b = k;
    while (a > 0 && (t[k].T_W_B.translation() - t[a].T_W_B.translation()).head<2>().norm() < 0.25) --a;
    while (b + 1 < t.size() && (t[b].T_W_B.translation() - t[k].T_W_B.translation()).head<2>().norm() < 0.25) ++b;
    const Eigen::Vector2d direction = (t[b].T_W_B.translation() - t[a].T_W_B.translation()).head<2>().normalized();
    if (w > 0.0) {
      const Eigen::Vector2d n = to_left.head<2>() / w;
      EXPECT_LT(std::abs(n.dot(direction)), 0.1) << i << ": not on the normal";
      EXPECT_GT(direction.x() * n.y() - direction.y() * n.x(), 0.9) << i << ": not to the left";
    }
  }
  EXPECT_GT(widest, 0.0);
  bool noted = false;
  for (const std::string& note : scene.notes) noted = noted || note.rfind(band.legend + ": half-width", 0) == 0;
  EXPECT_TRUE(noted);
  // A run without covariances has no band.
  PipelineResult bare = run;
  bare.position_covariance_xy_m2.clear();
  EXPECT_TRUE(sigmaBand(bare, LocalizationMethod::Tilam).centre.empty());
}

TEST(ScenesTest, TerrainColoringNamesRoundTrip) {
  for (TerrainColoring c : {TerrainColoring::Slope, TerrainColoring::Sigma})
    EXPECT_EQ(terrainColoringFromString(toString(c)), c);
  EXPECT_FALSE(terrainColoringFromString("height"));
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
// ground view's caption says which: the synthetic wavy map of `tilam bench ground` (here 100,000 points over the same
// 200 m x 200 m, all ground) is a map, a KITTI scan is a scan.
TEST(ScenesTest, CloudFileCaptionSaysWhichGroundMethodSplitIt) {
  TILAM_REQUIRE_REAL_DATA("kitti00-semantickitti-6frames");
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
  const std::filesystem::path kitti = test::realData("kitti00-semantickitti-6frames") / "000000.bin";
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
