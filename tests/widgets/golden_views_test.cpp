// Every inspector view of a small fixed session, rendered offscreen and compared per pixel with a reviewed
// golden image (tests/widgets/golden/README.md says how to regenerate them).
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <QImage>

#include "golden_image.h"
#include "tilam/inspector/scenes.h"
#include "tilam/widgets/scene_view.h"
#include "widgets_test_env.h"

namespace tilam::widgets {
namespace {

using inspector::ColorMode;
using inspector::Scene;
using inspector::ViewKind;
using inspector::ViewRequest;

namespace fs = std::filesystem;

constexpr int kWidth = 640, kHeight = 400;

class GoldenViews : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(widgets_test::ensureApplication()) << "rendering tests need an X display: run under xvfb-run";
  }

  // Renders `request` to <output>/<name>.png and compares it with golden/<name>.png.
  static ::testing::AssertionResult rendersLikeGolden(const ViewRequest& request, const std::string& name) {
    Result<std::vector<Scene>> scenes = buildView(widgets_test::document(), widgets_test::runs(), request);
    if (!scenes) return ::testing::AssertionFailure() << scenes.message();
    const fs::path out = fs::path(TILAM_TEST_OUTPUT_DIR) / "golden-views";
    fs::create_directories(out);
    const fs::path png = out / (name + ".png");
    if (Status s = renderScenesToPng(std::move(*scenes), kWidth, kHeight, png); !s)
      return ::testing::AssertionFailure() << s.message();
    const QImage image(QString::fromStdString(png.string()));
    if (image.width() != kWidth || image.height() != kHeight)
      return ::testing::AssertionFailure() << png << " is " << image.width() << "x" << image.height();
    return golden::matchesGolden(png, name);
  }
};

TEST_F(GoldenViews, ScanColouredByHeight) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Scan, 0, LocalizationMethod::Tilam, std::nullopt}, "view-scan"));
}

TEST_F(GoldenViews, GroundSplitGreenAndRed) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Ground, 2, LocalizationMethod::Tilam, std::nullopt}, "view-ground"));
}

TEST_F(GoldenViews, TerrainModelBySlope) {
  EXPECT_TRUE(rendersLikeGolden({ViewKind::Terrain, 0, LocalizationMethod::Tilam, std::nullopt}, "view-terrain"));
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
