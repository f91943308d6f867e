#pragma once
// A table of ratios as a heat map PNG (tilam study): rows x columns of cells, each coloured on a diverging,
// log-ratio colour map (blue below 1, white at 1, red above), with text in the cells, axis labels, a title and a
// colour bar. Text is drawn with FreeType from a TrueType font (DejaVu Sans by default); without a font the
// picture is drawn without text and HeatmapImage::text_drawn says so. Thread-safe (no shared state).
//
// Layout, in pixels: a left margin of kHeatmapLeft (row labels and the y-axis label), a top margin of kHeatmapTop
// (title and subtitle), cells of heatmapCellWidth(columns) x heatmapCellHeight(rows) (kHeatmapCellWidth x
// kHeatmapCellHeight, larger for small tables so that the labels fit), a bottom margin of kHeatmapBottom (column
// labels, x-axis label) and a right margin of kHeatmapRight (the colour bar): the image is
// heatmapWidth(columns) x heatmapHeight(rows).

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tilam/core/result.h"

namespace tilam {

inline constexpr int kHeatmapLeft = 130;
inline constexpr int kHeatmapTop = 76;
inline constexpr int kHeatmapCellWidth = 136;
inline constexpr int kHeatmapCellHeight = 84;
inline constexpr int kHeatmapBottom = 72;
inline constexpr int kHeatmapRight = 150;
inline constexpr int kHeatmapMinGridWidth = 560;
inline constexpr int kHeatmapMinGridHeight = 252;
inline constexpr int heatmapCellWidth(int columns) {
  return columns * kHeatmapCellWidth >= kHeatmapMinGridWidth ? kHeatmapCellWidth
                                                             : (kHeatmapMinGridWidth + columns - 1) / columns;
}
inline constexpr int heatmapCellHeight(int rows) {
  return rows * kHeatmapCellHeight >= kHeatmapMinGridHeight ? kHeatmapCellHeight
                                                            : (kHeatmapMinGridHeight + rows - 1) / rows;
}
inline constexpr int heatmapWidth(int columns) {
  return kHeatmapLeft + columns * heatmapCellWidth(columns) + kHeatmapRight;
}
inline constexpr int heatmapHeight(int rows) { return kHeatmapTop + rows * heatmapCellHeight(rows) + kHeatmapBottom; }

using Rgb8Pixel = std::array<std::uint8_t, 3>;

/// The diverging colour of `ratio` on a log scale that saturates at `limit_ratio` (> 1) and 1 / limit_ratio:
/// white (255, 255, 255) at 1, through light to dark blue towards 1 / limit_ratio, light to dark red towards
/// limit_ratio (ColorBrewer's RdBu anchors). A non-finite or non-positive ratio is mid grey.
Rgb8Pixel divergingColour(double ratio, double limit_ratio);

/// One cell: its ratio (nullopt: no value, drawn grey and hatched) and up to two lines of text.
struct HeatmapCell {
  std::optional<double> ratio;
  std::string text;       ///< first line, larger ("0.82")
  std::string subtext;    ///< second line ("± 0.05")
  bool outlined = false;  ///< a heavy black frame (e.g. "worse beyond the spread")
};

struct HeatmapSpec {
  std::string title;
  std::string subtitle;
  std::string x_label, y_label;  ///< below the columns; rotated, left of the rows
  std::string colour_bar_label;  ///< beside the colour bar, rotated
  std::vector<std::string> column_labels;
  std::vector<std::string> row_labels;          ///< top row first
  std::vector<std::vector<HeatmapCell>> cells;  ///< [row][column], row_labels.size() x column_labels.size()
  /// The colour map saturates at limit_ratio and its inverse; 0: the largest |log ratio| of the cells, at least
  /// 1.25, rounded up to one of 1.25, 1.5, 2, 3, 5, 10.
  double limit_ratio = 0.0;
  /// The TrueType font; empty: findHeatmapFont("").
  std::string font_path;
};

/// An 8-bit RGB image, row-major, row 0 on top.
struct HeatmapImage {
  int width = 0, height = 0;
  std::vector<Rgb8Pixel> pixels;
  bool text_drawn = false;
  std::string font_note;     ///< why there is no text (no font found, FreeType could not load it), or the font used
  double limit_ratio = 0.0;  ///< the colour map's saturation, as used
  const Rgb8Pixel& at(int row, int col) const { return pixels[static_cast<std::size_t>(row) * width + col]; }
};

/// The font file: `requested` when it is given and exists; otherwise the first of DejaVu Sans's usual Debian paths
/// (fonts-dejavu-core: /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf) and its places on other distributions.
/// nullopt when none exists. (Fontconfig is not asked: tilam's start-up stays lean.)
std::optional<std::filesystem::path> findHeatmapFont(const std::string& requested);

/// Draws the heat map. Errors: a spec whose cells do not match its labels, or an empty table.
Result<HeatmapImage> renderHeatmap(const HeatmapSpec& spec);

/// Writes the image as an RGB PNG, atomically.
[[nodiscard]] Status writeHeatmapPng(const std::filesystem::path& path, const HeatmapImage& image);

}  // namespace tilam
