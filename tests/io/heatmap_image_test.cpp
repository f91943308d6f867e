// The heat map of tilam study: its colour map and its text, read back with libpng.
#include "tilam/io/heatmap_image.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "../app/png_read.h"

namespace {

namespace fs = std::filesystem;
using tilam::divergingColour;
using tilam::HeatmapCell;
using tilam::HeatmapSpec;
using tilam::Rgb8Pixel;

TEST(HeatmapColour, RatioOneIsWhiteBelowIsBluishAboveIsReddish) {
  EXPECT_EQ(divergingColour(1.0, 2.0), (Rgb8Pixel{255, 255, 255}));
  for (double r : {0.9, 0.7, 0.5, 0.2}) {
    const Rgb8Pixel c = divergingColour(r, 2.0);
    EXPECT_GT(c[2], c[0]) << r;  // more blue than red
  }
  for (double r : {1.1, 1.4, 2.0, 5.0}) {
    const Rgb8Pixel c = divergingColour(r, 2.0);
    EXPECT_GT(c[0], c[2]) << r;  // more red than blue
  }
  // Saturated beyond the limit and its inverse.
  EXPECT_EQ(divergingColour(2.0, 2.0), divergingColour(10.0, 2.0));
  EXPECT_EQ(divergingColour(0.5, 2.0), divergingColour(0.01, 2.0));
  // Darker the further from 1.
  const auto sum = [](const Rgb8Pixel& p) { return p[0] + p[1] + p[2]; };
  EXPECT_GT(sum(divergingColour(1.2, 4.0)), sum(divergingColour(3.0, 4.0)));
  EXPECT_GT(sum(divergingColour(0.8, 4.0)), sum(divergingColour(0.3, 4.0)));
}

HeatmapSpec twoByThree() {
  HeatmapSpec spec;
  spec.title = "TILAM vs icp-slam";
  spec.subtitle = "test";
  spec.x_label = "slip";
  spec.y_label = "relief";
  spec.colour_bar_label = "ratio";
  spec.column_labels = {"0.03", "0.10", "0.20"};
  spec.row_labels = {"K = 1", "K = 3"};
  for (int r = 0; r < 2; ++r) {
    std::vector<HeatmapCell> row;
    for (int c = 0; c < 3; ++c) {
      HeatmapCell cell;
      cell.ratio = r == 0 && c == 0 ? 1.0 : 0.5 + 0.4 * (r * 3 + c);
      cell.text = "1.00";
      cell.subtext = "± 0.05";
      row.push_back(cell);
    }
    spec.cells.push_back(row);
  }
  return spec;
}

TEST(HeatmapImage, HasTheDocumentedSizeAndCellColours) {
  HeatmapSpec spec = twoByThree();
  spec.cells[0][0].text.clear();  // an untexted white cell
  spec.cells[0][0].subtext.clear();
  const tilam::Result<tilam::HeatmapImage> image = tilam::renderHeatmap(spec);
  ASSERT_TRUE(image) << image.message();
  EXPECT_EQ(image->width, tilam::heatmapWidth(3));
  EXPECT_EQ(image->height, tilam::heatmapHeight(2));
  const int cw = tilam::heatmapCellWidth(3), ch = tilam::heatmapCellHeight(2);
  const auto centre = [&](int r, int c) {
    return image->at(tilam::kHeatmapTop + r * ch + ch / 2, tilam::kHeatmapLeft + c * cw + 8);
  };
  EXPECT_EQ(centre(0, 0), (Rgb8Pixel{255, 255, 255}));                          // ratio 1
  EXPECT_EQ(centre(0, 1), divergingColour(0.9, image->limit_ratio));            // 0.9
  EXPECT_EQ(centre(1, 2), divergingColour(0.5 + 0.4 * 5, image->limit_ratio));  // 2.5
  EXPECT_GE(image->limit_ratio, 2.5);
}

TEST(HeatmapImage, TextIsDrawnInsideTheCellsWithTheDefaultFont) {
  ASSERT_TRUE(tilam::findHeatmapFont("")) << "DejaVu Sans (fonts-dejavu-core) is needed";
  const HeatmapSpec spec = twoByThree();
  const tilam::Result<tilam::HeatmapImage> image = tilam::renderHeatmap(spec);
  ASSERT_TRUE(image) << image.message();
  EXPECT_TRUE(image->text_drawn) << image->font_note;
  // The white cell (ratio 1) gets dark text: dark pixels inside it, and only near its middle.
  const int cw = tilam::heatmapCellWidth(3), ch = tilam::heatmapCellHeight(2);
  int dark = 0;
  for (int y = tilam::kHeatmapTop + 5; y < tilam::kHeatmapTop + ch - 5; ++y)
    for (int x = tilam::kHeatmapLeft + 5; x < tilam::kHeatmapLeft + cw - 5; ++x) {
      const Rgb8Pixel p = image->at(y, x);
      if (p[0] < 80 && p[1] < 80 && p[2] < 80) ++dark;
    }
  EXPECT_GT(dark, 40);
  // Without a font: the same picture without text, and no failure.
  HeatmapSpec no_font = spec;
  no_font.font_path = "/nonexistent/font.ttf";
  const tilam::Result<tilam::HeatmapImage> plain = tilam::renderHeatmap(no_font);
  ASSERT_TRUE(plain) << plain.message();
  EXPECT_FALSE(plain->text_drawn);
  EXPECT_NE(plain->font_note.find("/nonexistent/font.ttf"), std::string::npos) << plain->font_note;
  int plain_dark = 0;
  for (int y = tilam::kHeatmapTop + 5; y < tilam::kHeatmapTop + ch - 5; ++y)
    for (int x = tilam::kHeatmapLeft + 5; x < tilam::kHeatmapLeft + cw - 5; ++x) {
      const Rgb8Pixel p = plain->at(y, x);
      if (p[0] < 80 && p[1] < 80 && p[2] < 80) ++plain_dark;
    }
  EXPECT_EQ(plain_dark, 0);
}

TEST(HeatmapImage, PngReadsBackPixelForPixel) {
  const tilam::Result<tilam::HeatmapImage> image = tilam::renderHeatmap(twoByThree());
  ASSERT_TRUE(image) << image.message();
  const fs::path dir = fs::path(TILAM_TEST_OUTPUT_DIR) / "heatmap";
  fs::create_directories(dir);
  ASSERT_TRUE(tilam::writeHeatmapPng(dir / "h.png", *image));
  const std::optional<tilam::test::RgbImage> back = tilam::test::readPngRgb(dir / "h.png");
  ASSERT_TRUE(back);
  ASSERT_EQ(back->width, image->width);
  ASSERT_EQ(back->height, image->height);
  for (int y = 0; y < image->height; y += 7)
    for (int x = 0; x < image->width; x += 7) {
      const auto p = back->at(y, x);
      ASSERT_EQ((Rgb8Pixel{p[0], p[1], p[2]}), image->at(y, x)) << y << "," << x;
    }
}

TEST(HeatmapImage, MismatchedCellsAreAnError) {
  HeatmapSpec spec = twoByThree();
  spec.cells[1].pop_back();
  EXPECT_FALSE(tilam::renderHeatmap(spec));
  spec.row_labels.clear();
  spec.cells.clear();
  EXPECT_FALSE(tilam::renderHeatmap(spec));
}

}  // namespace
