#pragma once
// Golden-image comparison for the rendering tests: a rendered PNG against a reviewed one committed in
// tests/widgets/golden/ (README.md there says how to regenerate them).

#include <cstddef>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <QImage>

namespace tilam::golden {

/// How two images differ. Compared over width x height, the larger of the two sizes in each direction: a pixel
/// that one image does not have counts as differing.
struct ImageDiff {
  int width = 0, height = 0;
  std::size_t pixels_over_tolerance = 0;  ///< pixels where some RGB channel differs by more than the tolerance
  int max_channel_diff = 0;               ///< largest RGB channel difference (255 where a pixel is missing)
  bool size_mismatch = false;
};

/// Compares per pixel: a pixel differs when any RGB channel differs by more than `channel_tolerance` (alpha
/// is ignored).
ImageDiff compareImages(const QImage& actual, const QImage& golden, int channel_tolerance);

/// The diff picture: the golden dimmed (faded towards white), differing pixels (as compareImages counts them)
/// pure red; the size of ImageDiff's comparison.
QImage diffImage(const QImage& actual, const QImage& golden, int channel_tolerance);

/// What the environment asks of matchesGolden: compare (the default), update the goldens, or neither.
struct GoldenMode {
  bool update = false;  ///< TILAM_UPDATE_GOLDENS=1: copy the actual over the golden
  std::string refusal;  ///< non-empty: the request is refused (update asked for on CI); the test fails with it
};

/// The mode for the values of TILAM_UPDATE_GOLDENS and CI (null: unset). Updating turns every golden test into
/// a pass, so it is refused when CI is set to anything non-empty (CI services set CI=true).
GoldenMode goldenModeFrom(const char* update_goldens, const char* ci);

/// The test helper: compares `actual_png` with tests/widgets/golden/<name>.png (the source folder, compile
/// definition TILAM_GOLDEN_DIR); passes when pixels_over_tolerance <= max_pixels and the sizes match. On
/// failure writes <actual>-diff.png (differing pixels red over a dimmed golden) next to the actual and returns
/// a failure naming both files and the counts. When the environment variable TILAM_UPDATE_GOLDENS=1 is set,
/// copies the actual over the golden instead and succeeds (with a message), unless CI is set too: then it
/// fails, saying why, and writes nothing.
::testing::AssertionResult matchesGolden(const std::filesystem::path& actual_png, const std::string& name,
                                         int channel_tolerance = 8, std::size_t max_pixels = 200);

/// matchesGolden against <golden_dir>/<name>.png; `update` in place of TILAM_UPDATE_GOLDENS (the helper's own
/// tests use a temp folder and never the environment).
::testing::AssertionResult matchesGoldenIn(const std::filesystem::path& golden_dir,
                                           const std::filesystem::path& actual_png, const std::string& name,
                                           int channel_tolerance, std::size_t max_pixels, bool update);

/// The path of the diff image written for `actual_png`: "out/chart.png" -> "out/chart-diff.png".
std::filesystem::path diffPathFor(const std::filesystem::path& actual_png);

}  // namespace tilam::golden
