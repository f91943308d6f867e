#pragma once
// Internal: a surface terrain grid as an OpenCV image, and OpenCV's encoders as Results. Shared by the terrain
// store's PNG images (terrain_store.cpp) and the height TIFF (terrain_export.cpp). Not installed.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tilam/core/result.h"
#include "tilam/core/terrain/surface_terrain_model.h"

namespace tilam::io_detail {

/// The grid as an image with north up: image row r is grid row j = ny - 1 - r, column c is i. Every pixel
/// starts as `background`; `pixel(i, j)` gives the std::optional<Pixel> of node (i, j) (nullopt keeps the
/// background). Pixel is the cv::Mat element type of `cv_type` (std::uint16_t for CV_16UC1, ...).
template <class Pixel, class PixelOf>
cv::Mat northUpImage(const SurfaceTerrainGrid& grid, int cv_type, const cv::Scalar& background, PixelOf pixel) {
  cv::Mat image(grid.ny, grid.nx, cv_type, background);
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const std::optional<Pixel> value = pixel(i, j);
      if (value) image.at<Pixel>(grid.ny - 1 - j, i) = *value;
    }
  }
  return image;
}

/// The bytes of `image` encoded by cv::imencode for `extension` (".png", ".tiff"); `format` ("PNG") and `path`
/// name the image in errors.
inline Result<std::string> encodeImage(const cv::Mat& image, const std::string& extension, const char* format,
                                       const std::filesystem::path& path,
                                       const std::vector<int>& params = std::vector<int>()) {
  std::vector<std::uint8_t> bytes;
  try {
    if (!cv::imencode(extension, image, bytes, params))
      return Error(path.string() + ": OpenCV could not encode the " + format + " image");
  } catch (const cv::Exception& e) {
    return Error(path.string() + ": OpenCV could not encode the " + format + " image: " + e.what());
  }
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace tilam::io_detail
