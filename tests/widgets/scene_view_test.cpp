#include "tilam/widgets/scene_view.h"

#include "widgets_test_env.h"

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <vector>

#include <QVTKOpenGLNativeWidget.h>
#include <gtest/gtest.h>
#include <QApplication>
#include <QEventLoop>
#include <QImage>
#include <QSurfaceFormat>

namespace tilam::widgets {
namespace {

using inspector::CameraPreset;
using inspector::CloudLayer;
using inspector::ColorMode;
using inspector::Scene;

namespace fs = std::filesystem;

class SceneViewTest : public ::testing::Test {
 protected:
  // Every case fails (never skips) without a display: a rendering test that does not render is no test.
  void SetUp() override {
    ASSERT_TRUE(widgets_test::ensureApplication()) << "rendering tests need an X display: run under xvfb-run";
  }
};

// A 4 m x 4 m ground patch (label Ground) with a 2 m column (NonGround) standing in its middle.
PointCloud groundAndColumn() {
  PointCloud cloud;
  for (int i = 0; i <= 80; ++i) {
    for (int j = 0; j <= 80; ++j) {
      cloud.points.emplace_back(1000.0 + 0.05 * i - 2.0, 2000.0 + 0.05 * j - 2.0, 50.0);
      cloud.label.push_back(PointLabel::Ground);
    }
  }
  for (int k = 0; k <= 100; ++k) {
    for (int a = 0; a < 36; ++a) {
      const double t = a * M_PI / 18.0;
      cloud.points.emplace_back(1000.0 + 0.25 * std::cos(t), 2000.0 + 0.25 * std::sin(t), 50.0 + 0.02 * k);
      cloud.label.push_back(PointLabel::NonGround);
    }
  }
  return cloud;
}

struct PixelCounts {
  int green = 0, red = 0, other = 0;
};

PixelCounts countClassPixels(const QImage& image) {
  PixelCounts counts;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const QColor c = image.pixelColor(x, y);
      if (c.green() > 150 && c.red() < 110 && c.blue() < 120)
        ++counts.green;
      else if (c.red() > 180 && c.green() < 90 && c.blue() < 90)
        ++counts.red;
      else
        ++counts.other;
    }
  }
  return counts;
}

TEST_F(SceneViewTest, ScreenshotShowsGroundGreenAndObstacleRedAtLargeCoordinates) {
  SceneView view;
  view.setFixedSize(320, 240);
  view.show();
  view.setCloud(groundAndColumn(), ColorMode::Class);
  QApplication::processEvents();

  const fs::path dir = TILAM_TEST_OUTPUT_DIR;
  fs::create_directories(dir);
  const fs::path png = dir / "ground_and_column.png";
  ASSERT_TRUE(view.saveScreenshot(png));

  QImage image(QString::fromStdString(png.string()));
  ASSERT_FALSE(image.isNull()) << png;
  EXPECT_EQ(image.width(), 320);
  EXPECT_EQ(image.height(), 240);
  const PixelCounts counts = countClassPixels(image);
  const int total = image.width() * image.height();
  // The patch fills a good part of the view, the column a visible sliver, the background the rest.
  EXPECT_GT(counts.green, total / 10) << "green " << counts.green << " of " << total;
  EXPECT_GT(counts.red, total / 200) << "red " << counts.red << " of " << total;
  EXPECT_GT(counts.other, total / 10) << "background " << counts.other << " of " << total;
}

TEST_F(SceneViewTest, ScreenshotIntoMissingDirectoryFailsAndNamesThePath) {
  SceneView view;
  view.setFixedSize(64, 48);
  view.show();
  view.setCloud(groundAndColumn(), ColorMode::Height);
  const fs::path png = fs::path(TILAM_TEST_OUTPUT_DIR) / "no-such-dir" / "shot.png";
  const Status s = view.saveScreenshot(png);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(png.string()), std::string::npos);
  EXPECT_FALSE(fs::exists(png));
}

// The pixel at the middle of the view shows the patch: the picked point must be one of the cloud's points,
// in world coordinates of UTM size, to float rounding of the shifted coordinates (micrometres).
TEST_F(SceneViewTest, PickReturnsTheCloudPointInWorldCoordinatesAtUtmScale) {
  PointCloud cloud = groundAndColumn();
  for (auto& p : cloud.points) p += Eigen::Vector3d(500000.0, 4000000.0, 100.0);
  SceneView view;
  view.setFixedSize(320, 240);
  view.show();
  view.setCloud(cloud, ColorMode::Class);
  view.setCameraPreset(CameraPreset::Top);
  QApplication::processEvents();
  std::optional<Eigen::Vector3d> picked = view.pickPoint(160, 120);
  ASSERT_TRUE(picked);
  double nearest = std::numeric_limits<double>::infinity();
  for (const auto& p : cloud.points) nearest = std::min(nearest, (p - *picked).norm());
  EXPECT_LT(nearest, 1e-5) << "picked " << picked->transpose();
  EXPECT_GT(picked->x(), 500990.0);
  EXPECT_FALSE(view.pickPoint(2, 2)) << "a background pixel picks nothing";
}

TEST_F(SceneViewTest, MeasureModeReportsTheDistanceBetweenTwoPicks) {
  SceneView view;
  view.setFixedSize(320, 240);
  view.show();
  view.setCloud(groundAndColumn(), ColorMode::Class);
  view.setCameraPreset(CameraPreset::Top);
  QApplication::processEvents();
  std::vector<double> distances;
  QObject::connect(&view, &SceneView::distanceMeasured, [&](double d) { distances.push_back(d); });
  view.setMeasureMode(true);
  const std::optional<Eigen::Vector3d> a = view.pickPoint(100, 120);
  const std::optional<Eigen::Vector3d> b = view.pickPoint(220, 120);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(distances.size(), 1u);
  EXPECT_NEAR(distances.front(), (*a - *b).norm(), 1e-12);
  EXPECT_GT(distances.front(), 1.0);
}

TEST_F(SceneViewTest, HiddenLayerLeavesNoPixels) {
  Scene scene;
  const PointCloud cloud = groundAndColumn();
  CloudLayer ground, column;
  ground.name = "ground";
  column.name = "column";
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    CloudLayer& layer = cloud.label[i] == PointLabel::Ground ? ground : column;
    layer.cloud.points.push_back(cloud.points[i]);
  }
  ground.color_mode = column.color_mode = ColorMode::Fixed;
  ground.color = inspector::palette::kGround;
  column.color = inspector::palette::kNonGround;
  scene.clouds = {ground, column};
  SceneView view;
  view.setFixedSize(320, 240);
  view.show();
  view.setScene(scene);
  QApplication::processEvents();
  const fs::path dir = TILAM_TEST_OUTPUT_DIR;
  fs::create_directories(dir);
  ASSERT_TRUE(view.saveScreenshot(dir / "layers-both.png"));
  view.setLayerVisible("column", false);
  EXPECT_FALSE(view.isLayerVisible("column"));
  ASSERT_TRUE(view.saveScreenshot(dir / "layers-ground-only.png"));
  const PixelCounts both = countClassPixels(QImage(QString::fromStdString((dir / "layers-both.png").string())));
  const PixelCounts one = countClassPixels(QImage(QString::fromStdString((dir / "layers-ground-only.png").string())));
  EXPECT_GT(both.red, 100);
  EXPECT_EQ(one.red, 0);
  EXPECT_GE(one.green, both.green) << "the column no longer hides ground behind it";
}

// Above the octree threshold the moving budget is drawn while the camera moves: fewer lit pixels, same place.
TEST_F(SceneViewTest, InteractiveLodDrawsTheDecimatedCopy) {
  PointCloud cloud;
  for (int i = 0; i < 1500; ++i)
    for (int j = 0; j < 1500; ++j) cloud.points.emplace_back(0.01 * i, 0.01 * j, 0.0);
  cloud.label.assign(cloud.size(), PointLabel::Ground);
  SceneView view;
  view.setFixedSize(320, 240);
  view.show();
  view.setLodThreshold(1'000'000);
  view.setCloud(cloud, ColorMode::Class);
  view.setPointSize(1.0f);
  view.setCameraPreset(CameraPreset::Top);
  QApplication::processEvents();
  const fs::path dir = TILAM_TEST_OUTPUT_DIR;
  ASSERT_TRUE(view.saveScreenshot(dir / "lod-full.png"));
  view.setInteractiveLod(true);
  ASSERT_TRUE(view.saveScreenshot(dir / "lod-on.png"));
  const PixelCounts full = countClassPixels(QImage(QString::fromStdString((dir / "lod-full.png").string())));
  const PixelCounts lod = countClassPixels(QImage(QString::fromStdString((dir / "lod-on.png").string())));
  EXPECT_GT(full.green, 10000);
  EXPECT_GT(lod.green, 1000) << "the LOD copy is drawn";
  EXPECT_LE(lod.green, full.green);
}

// A 100 m x 100 m field of `n` random points (seeded) with 50 posts 3 m high: ground green, posts red.
PointCloud randomField(std::size_t n) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 10 == 0) {
      const int post = static_cast<int>(i / 10 % 50);
      const double a = 6.283185307179586 * u(rng);
      cloud.points.emplace_back(10.0 + 16.0 * (post % 7) + 0.4 * std::cos(a),
                                5.0 + 13.0 * (post / 7) + 0.4 * std::sin(a), 3.0 * u(rng));
      cloud.label.push_back(PointLabel::NonGround);
    } else {
      const double x = 100.0 * u(rng), y = 100.0 * u(rng);
      cloud.points.emplace_back(x, y, 0.3 * std::sin(0.2 * x));
      cloud.label.push_back(PointLabel::Ground);
    }
  }
  return cloud;
}

// Fraction of pixels where any channel differs by more than 24/255.
double differingFraction(const QImage& a, const QImage& b) {
  EXPECT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const QColor p = a.pixelColor(x, y), q = b.pixelColor(x, y);
      differ += std::abs(p.red() - q.red()) > 24 || std::abs(p.green() - q.green()) > 24 ||
                std::abs(p.blue() - q.blue()) > 24;
    }
  return static_cast<double>(differ) / (static_cast<double>(a.width()) * a.height());
}

// Oracle: the same view with every point drawn (unlimited budget, no spacing limit). The rest budget draws a
// third of the points and differs in 0.16 % of the pixels (measured); the bound of 1 % leaves room for other
// rasterizers. An absurd budget of 1 k points differs in 41 % (measured), so the comparison can fail.
TEST_F(SceneViewTest, OctreeLodLooksLikeEveryPointAndKeepsItsBudget) {
  const PointCloud cloud = randomField(600'000);
  SceneView view;
  view.setFixedSize(400, 300);
  view.show();
  SceneView::LodSettings lod;
  lod.octree_threshold_points = 100'000;
  lod.rest_budget_points = 200'000;
  lod.moving_budget_points = 50'000;
  view.setLodSettings(lod);
  view.setCloud(cloud, ColorMode::Class);
  ASSERT_TRUE(view.waitUntilBuilt(300.0));
  const fs::path dir = TILAM_TEST_OUTPUT_DIR;
  const auto shot = [&](const SceneView::LodSettings& s, const std::string& name) {
    view.setLodSettings(s);
    EXPECT_TRUE(view.saveScreenshot(dir / name));
    return QImage(QString::fromStdString((dir / name).string()));
  };
  SceneView::LodSettings every = lod;
  every.rest_budget_points = std::numeric_limits<std::size_t>::max();
  every.min_spacing_px = 0.0;
  const QImage all = shot(every, "octree-all.png");
  EXPECT_EQ(view.drawnPoints(), cloud.size()) << "every node drawn";
  const QImage rest = shot(lod, "octree-rest.png");
  EXPECT_LE(view.drawnPoints(), lod.rest_budget_points);
  EXPECT_GT(view.drawnPoints(), 1000u);
  view.setInteractiveLod(true);
  EXPECT_LE(view.drawnPoints(), lod.moving_budget_points);
  view.setInteractiveLod(false);
  SceneView::LodSettings tiny = lod;
  tiny.rest_budget_points = 1000;
  const QImage coarse = shot(tiny, "octree-1k.png");
  EXPECT_LE(view.drawnPoints(), 1000u);
  const double rest_diff = differingFraction(rest, all), coarse_diff = differingFraction(coarse, all);
  std::cout << "differing pixels: rest budget " << rest_diff << ", 1 k budget " << coarse_diff << "\n";
  EXPECT_LT(rest_diff, 0.01);
  EXPECT_GT(coarse_diff, 0.01) << "the comparison tells a broken LOD";
}

// Oracle: a one-shot frame of the same nodes. The rest budget drawn progressively (frames of a few thousand
// points, one per event-loop turn, each over the last one's colour and depth) is the same picture. Without the
// depth test restored between frames, ground drawn later covered nearer posts: 1-2 % of the pixels differed.
TEST_F(SceneViewTest, ProgressiveRefinementDrawsTheSameFrameAsOneShot) {
  SceneView view;
  view.setFixedSize(400, 300);
  view.show();
  SceneView::LodSettings lod;
  lod.octree_threshold_points = 100'000;
  lod.rest_budget_points = 400'000;
  lod.refine_points_per_frame = 5'000;
  view.setLodSettings(lod);
  view.setCloud(randomField(600'000), ColorMode::Class);
  ASSERT_TRUE(view.waitUntilBuilt(300.0));
  bool refined = false;
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(120)) {
    QApplication::processEvents(QEventLoop::AllEvents, 20);
    refined = refined || view.refining();
    if (refined && !view.refining()) break;
  }
  ASSERT_TRUE(refined) << "the rest budget was drawn progressively";
  ASSERT_FALSE(view.refining()) << "the refinement ended within 120 s";
  EXPECT_TRUE(view.warmedUp());
  const fs::path dir = TILAM_TEST_OUTPUT_DIR;
  ASSERT_TRUE(view.saveScreenshot(dir / "progressive.png", false));  // the frame as the refinement left it
  ASSERT_TRUE(view.saveScreenshot(dir / "one-shot.png"));
  const QImage progressive(QString::fromStdString((dir / "progressive.png").string()));
  const QImage one_shot(QString::fromStdString((dir / "one-shot.png").string()));
  const PixelCounts counts = countClassPixels(one_shot);
  EXPECT_GT(counts.red, 200) << "posts in view: the picture can show occlusion errors";
  EXPECT_LT(differingFraction(progressive, one_shot), 0.0005);

  // A camera preset's rest frame is drawn the same way (and so are layer toggles and point sizes).
  view.setCameraPreset(CameraPreset::Side);
  EXPECT_TRUE(view.refining()) << "the preset's frame is refined over the next event-loop turns";
  ASSERT_TRUE(view.waitUntilDrawn(120.0));
  ASSERT_TRUE(view.saveScreenshot(dir / "progressive-side.png", false));
  ASSERT_TRUE(view.saveScreenshot(dir / "one-shot-side.png"));
  EXPECT_LT(differingFraction(QImage(QString::fromStdString((dir / "progressive-side.png").string())),
                              QImage(QString::fromStdString((dir / "one-shot-side.png").string()))),
            0.0005);
}

// setScene returns before the scene is built; a newer scene supersedes one still building, and only the newer
// one is ever shown.
TEST_F(SceneViewTest, NewerSceneSupersedesOneStillBuilding) {
  SceneView view;
  view.setFixedSize(320, 240);
  view.show();
  view.setLodThreshold(100'000);
  view.setCloud(randomField(400'000), ColorMode::Class);
  view.setCloud(groundAndColumn(), ColorMode::Class);
  ASSERT_TRUE(view.waitUntilBuilt(300.0));
  QApplication::processEvents();
  EXPECT_FALSE(view.building());
  EXPECT_EQ(view.scenes().front().clouds.front().cloud.size(), groundAndColumn().size());
  EXPECT_EQ(view.drawnPoints(), groundAndColumn().size()) << "the small cloud is drawn whole, the large one never";
  const fs::path png = fs::path(TILAM_TEST_OUTPUT_DIR) / "superseded.png";
  ASSERT_TRUE(view.saveScreenshot(png));
  const PixelCounts counts = countClassPixels(QImage(QString::fromStdString(png.string())));
  EXPECT_GT(counts.red, 50) << "the column of the newer scene is shown";
}

}  // namespace
}  // namespace tilam::widgets
