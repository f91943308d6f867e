// Every inspector view of a small fixed session, rendered offscreen and compared per pixel with a reviewed
// golden image (tests/widgets/golden/README.md says how to regenerate them); and the observability layers
// (the terrain coloured by sigma, TILAM's sigma band) checked by their pixels against renders without them.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <QImage>
#include <QPoint>

#include "golden_image.h"
#include "tilam/inspector/scenes.h"
#include "tilam/widgets/scene_view.h"
#include "widgets_test_env.h"

namespace tilam::widgets {
namespace {

using inspector::ColorMode;
using inspector::Scene;
using inspector::TerrainColoring;
using inspector::ViewKind;
using inspector::ViewRequest;

namespace fs = std::filesystem;

constexpr int kWidth = 640, kHeight = 400;

class GoldenViews : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(widgets_test::ensureApplication()) << "rendering tests need an X display: run under xvfb-run";
  }

  // Renders `scenes` to <output>/<name>.png; fails unless the PNG reads back at kWidth x kHeight.
  static ::testing::AssertionResult renders(std::vector<Scene> scenes, const std::string& name, QImage* image) {
    const fs::path out = fs::path(TILAM_TEST_OUTPUT_DIR) / "golden-views";
    fs::create_directories(out);
    const fs::path png = out / (name + ".png");
    if (Status s = renderScenesToPng(std::move(scenes), kWidth, kHeight, png); !s)
      return ::testing::AssertionFailure() << s.message();
    *image = QImage(QString::fromStdString(png.string()));
    if (image->width() != kWidth || image->height() != kHeight)
      return ::testing::AssertionFailure() << png << " is " << image->width() << "x" << image->height();
    return ::testing::AssertionSuccess();
  }

  // Renders `request` to <output>/<name>.png and compares it with golden/<name>.png.
  static ::testing::AssertionResult rendersLikeGolden(const ViewRequest& request, const std::string& name) {
    Result<std::vector<Scene>> scenes = buildView(widgets_test::document(), widgets_test::runs(), request);
    if (!scenes) return ::testing::AssertionFailure() << scenes.message();
    QImage image;
    if (auto rendered = renders(std::move(*scenes), name, &image); !rendered) return rendered;
    return golden::matchesGolden(fs::path(TILAM_TEST_OUTPUT_DIR) / "golden-views" / (name + ".png"), name);
  }
};

// The pixels of the scene area: below the caption (its last line ends at about row 100 for five lines at this
// size), above the legend (bottom right), right of the colour bar (the left 2-10 % of the width).
constexpr int kCaptionRows = 100, kColorBarColumns = 70;

// Pixels in the scene area where two renders differ by more than `tolerance` in some channel.
std::vector<QPoint> changedPixels(const QImage& a, const QImage& b, int tolerance, int legend_top) {
  std::vector<QPoint> out;
  for (int y = kCaptionRows; y < legend_top; ++y)
    for (int x = kColorBarColumns; x < a.width(); ++x) {
      const QRgb p = a.pixel(x, y), q = b.pixel(x, y);
      if (std::max({std::abs(qRed(p) - qRed(q)), std::abs(qGreen(p) - qGreen(q)), std::abs(qBlue(p) - qBlue(q))}) >
          tolerance)
        out.emplace_back(x, y);
    }
  return out;
}

// The background is a dark gradient, no channel above 80 (tests/app/inspector_cli_test.cpp): brighter is drawn.
bool isDrawn(QRgb p) { return std::max({qRed(p), qGreen(p), qBlue(p)}) > 90; }

TEST_F(GoldenViews, ScanColouredByHeight) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Scan, 0, LocalizationMethod::Tilam, std::nullopt}, "view-scan"));
}

TEST_F(GoldenViews, GroundSplitGreenAndRed) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Ground, 2, LocalizationMethod::Tilam, std::nullopt}, "view-ground"));
}

TEST_F(GoldenViews, TerrainModelBySlope) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Terrain, 0, LocalizationMethod::Tilam, std::nullopt}, "view-terrain"));
}

TEST_F(GoldenViews, TerrainModelBySigma) {
  ViewRequest request{ViewKind::Terrain, 0, LocalizationMethod::Tilam, std::nullopt};
  request.terrain_coloring = TerrainColoring::Sigma;
  EXPECT_TRUE(rendersLikeGolden(request, "view-terrain-sigma"));
}

// The sigma colouring is drawn, and is not the slope colouring: the same model, camera and points rendered by
// slope and by sigma differ on a good part of the surface, the sigma render is not dark there, and its grey
// (no information, palette nan_color) shows where the scene says values are NaN.
TEST_F(GoldenViews, SigmaColouringRecoloursTheSurface) {
  ViewRequest request{ViewKind::Terrain, 0, LocalizationMethod::Tilam, std::nullopt};
  Result<std::vector<Scene>> slope = buildView(widgets_test::document(), widgets_test::runs(), request);
  request.terrain_coloring = TerrainColoring::Sigma;
  Result<std::vector<Scene>> sigma = buildView(widgets_test::document(), widgets_test::runs(), request);
  ASSERT_TRUE(slope && sigma);
  const std::vector<double>& values = sigma->front().surfaces.front().values;
  const auto nan = std::count_if(values.begin(), values.end(), [](double v) { return std::isnan(v); });
  ASSERT_GT(nan, 0) << "the session's model has uncovered footprints at its border";
  // No legend in either: the whole lower part is scene.
  for (auto* scenes : {&*slope, &*sigma}) scenes->front().show_legend = false;
  QImage by_slope, by_sigma;
  ASSERT_TRUE(renders(std::move(*slope), "terrain-by-slope", &by_slope));
  ASSERT_TRUE(renders(std::move(*sigma), "terrain-by-sigma", &by_sigma));
  int drawn = 0, grey = 0;
  for (int y = kCaptionRows; y < kHeight; ++y)
    for (int x = kColorBarColumns; x < kWidth; ++x) {
      const QRgb p = by_sigma.pixel(x, y);
      drawn += isDrawn(p);
      // nan_color (110, 110, 110) lit: equal channels, brighter than the background.
      grey += std::max({qRed(p), qGreen(p), qBlue(p)}) - std::min({qRed(p), qGreen(p), qBlue(p)}) <= 6 &&
              qRed(p) > 60 && qRed(p) < 170;
    }
  const std::vector<QPoint> changed = changedPixels(by_slope, by_sigma, 24, kHeight);
  // Minimums: about a third of what was measured at 640 x 400 (23,530 bright pixels, 27,506 changed, 885 grey;
  // 945 of the 1,650 vertices NaN, most of them off the covered cells).
  EXPECT_GT(drawn, 8000) << "the sigma render is dark where the surface is";
  EXPECT_GT(static_cast<int>(changed.size()), 9000) << "the sigma colouring looks like the slope colouring";
  EXPECT_GT(grey, 300) << "no grey where the constraint tells nothing";
}

// TILAM's +-1 sigma band is drawn around its trajectory: rendered with and without it (the same camera, which
// frames the band too), the pixels that change are the band's translucent blue over the background, next to
// the trajectory's own blue.
TEST_F(GoldenViews, SigmaBandIsDrawnAroundTheTilamTrajectory) {
  const ViewRequest request{ViewKind::Trajectory, -1, LocalizationMethod::Tilam, std::nullopt};
  Result<std::vector<Scene>> with = buildView(widgets_test::document(), widgets_test::runs(), request);
  ASSERT_TRUE(with) << with.message();
  ASSERT_EQ(with->front().bands.size(), 1u);
  std::vector<Scene> without = *with;
  // The band's corridor is framed in both (a thin invisible band keeps the camera).
  for (auto& w : without.front().bands) w.opacity = 0.0;
  for (auto* scenes : {&*with, &without}) scenes->front().show_legend = false;
  QImage banded, bare;
  ASSERT_TRUE(renders(std::move(*with), "trajectory-with-band", &banded));
  ASSERT_TRUE(renders(std::move(without), "trajectory-without-band", &bare));
  const std::vector<QPoint> changed = changedPixels(banded, bare, 12, kHeight);
  int bluer = 0, near_line = 0;
  for (const QPoint& at : changed) {
    const QRgb p = banded.pixel(at), q = bare.pixel(at);
    bluer += qBlue(p) - qBlue(q) > qRed(p) - qRed(q) + 10;
    // A TILAM-blue pixel (palette::kTilam (40, 140, 255), lit) within 12 px: the band hugs its trajectory.
    bool found = false;
    for (int dy = -12; dy <= 12 && !found; ++dy)
      for (int dx = -12; dx <= 12 && !found; ++dx) {
        const QPoint n(at.x() + dx, at.y() + dy);
        if (!bare.rect().contains(n)) continue;
        const QRgb c = bare.pixel(n);
        found = qBlue(c) > 170 && qBlue(c) > qRed(c) + 90 && qGreen(c) > 70 && qGreen(c) < 200;
      }
    near_line += found;
  }
  // Measured at 640 x 400: the band changes 899 pixels (sigma 0.005 .. 0.131 m on a 15 m path), every one bluer
  // and next to the line; the minimum is about a third.
  EXPECT_GT(changed.size(), 300u) << "the band is not visible";
  EXPECT_GT(bluer, static_cast<int>(0.9 * changed.size())) << "the band is not blue";
  EXPECT_GT(near_line, static_cast<int>(0.9 * changed.size())) << "the band is not around TILAM's trajectory";
}

TEST_F(GoldenViews, TrajectoriesFromAbove) {
  EXPECT_TRUE(
      rendersLikeGolden({ViewKind::Trajectory, -1, LocalizationMethod::Tilam, std::nullopt}, "view-trajectory"));
}

TEST_F(GoldenViews, MergeBeforeAndAfter) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Merge, -1, LocalizationMethod::IcpSlam, std::nullopt}, "view-merge"));
}

TEST_F(GoldenViews, MapByClass) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Map, -1, LocalizationMethod::Tilam, std::nullopt}, "view-map"));
}

TEST_F(GoldenViews, MapByScanIndex) {
  EXPECT_TRUE(
      rendersLikeGolden({ViewKind::Map, -1, LocalizationMethod::IcpSlam, ColorMode::ScanIndex}, "view-map-scan-index"));
}

}  // namespace
}  // namespace tilam::widgets
