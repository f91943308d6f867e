#pragma once
// Internal: a surface terrain grid as a raster image, and its PNG and TIFF encodings (libpng, libtiff) as
// Results. Shared by the terrain store's PNG images (terrain_store.cpp) and the height TIFF
// (terrain_export.cpp). Not installed.

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tilam/core/result.h"
#include "tilam/core/terrain/surface_terrain_model.h"

namespace tilam::io_detail {

/// A row-major raster of `width` x `height` pixels, row 0 on top.
template <class Pixel>
struct Raster {
  int width = 0, height = 0;
  std::vector<Pixel> pixels;

  Raster(int w, int h, const Pixel& background)
      : width(w), height(h), pixels(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), background) {}
  Pixel& at(int row, int col) { return pixels[static_cast<std::size_t>(row) * width + col]; }
};

/// An 8-bit red, green, blue pixel.
using Rgb8 = std::array<std::uint8_t, 3>;

/// The grid as an image with north up: image row r is grid row j = ny - 1 - r, column c is i. Every pixel
/// starts as `background`; `pixel(i, j)` gives the std::optional<Pixel> of node (i, j) (nullopt keeps the
/// background).
template <class Pixel, class PixelOf>
Raster<Pixel> northUpImage(const SurfaceTerrainGrid& grid, const Pixel& background, PixelOf pixel) {
  Raster<Pixel> image(grid.nx, grid.ny, background);
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const std::optional<Pixel> value = pixel(i, j);
      if (value) image.at(grid.ny - 1 - j, i) = *value;
    }
  }
  return image;
}

/// PNG bytes of a 16-bit grey image (values written unchanged). `path` names the image in errors.
Result<std::string> encodePng(const Raster<std::uint16_t>& image, const std::filesystem::path& path);

/// PNG bytes of an 8-bit RGB image.
Result<std::string> encodePng(const Raster<Rgb8>& image, const std::filesystem::path& path);

/// Baseline TIFF bytes of a single-channel 32-bit IEEE float image (uncompressed, one strip per row).
Result<std::string> encodeFloatTiff(const Raster<float>& image, const std::filesystem::path& path);

}  // namespace tilam::io_detail
