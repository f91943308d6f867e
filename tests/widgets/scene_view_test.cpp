#include "tilam/widgets/cloud_view.h"

#include <cstdlib>
#include <filesystem>
#include <memory>

#include <QVTKOpenGLNativeWidget.h>
#include <gtest/gtest.h>
#include <QApplication>
#include <QImage>
#include <QSurfaceFormat>

namespace tilam::widgets {
namespace {

namespace fs = std::filesystem;

class CloudViewTest : public ::testing::Test {
 protected:
  // Every case fails (never skips) without a display: a rendering test that does not render is no test.
  void SetUp() override {
    ASSERT_NE(std::getenv("DISPLAY"), nullptr) << "rendering tests need an X display: run under xvfb-run";
    if (!app_) {
      QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
      static int argc = 1;
      static char name[] = "widgets_tests";
      static char* argv[] = {name, nullptr};
      app_ = std::make_unique<QApplication>(argc, argv);
    }
  }
  static void TearDownTestSuite() { app_.reset(); }

  static inline std::unique_ptr<QApplication> app_;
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

TEST_F(CloudViewTest, ScreenshotShowsGroundGreenAndObstacleRedAtLargeCoordinates) {
  CloudView view;
  view.setFixedSize(320, 240);
  view.show();
  view.setCloud(groundAndColumn(), ColorMode::Label);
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

TEST_F(CloudViewTest, ScreenshotIntoMissingDirectoryFailsAndNamesThePath) {
  CloudView view;
  view.setFixedSize(64, 48);
  view.show();
  view.setCloud(groundAndColumn(), ColorMode::Height);
  const fs::path png = fs::path(TILAM_TEST_OUTPUT_DIR) / "no-such-dir" / "shot.png";
  const Status s = view.saveScreenshot(png);
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(png.string()), std::string::npos);
  EXPECT_FALSE(fs::exists(png));
}

}  // namespace
}  // namespace tilam::widgets
