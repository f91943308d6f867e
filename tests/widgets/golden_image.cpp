#include "golden_image.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>
#include <string_view>

#include <QBuffer>
#include <QByteArray>
#include <QColor>

#include "tilam/io/atomic_file.h"

namespace tilam::golden {

namespace fs = std::filesystem;

namespace {

// The largest RGB channel difference at (x, y) of the compared area; 255 where one image has no pixel.
int channelDiff(const QImage& a, const QImage& b, int x, int y) {
  if (x >= a.width() || y >= a.height() || x >= b.width() || y >= b.height()) return 255;
  const QRgb p = a.pixel(x, y), q = b.pixel(x, y);
  return std::max({std::abs(qRed(p) - qRed(q)), std::abs(qGreen(p) - qGreen(q)), std::abs(qBlue(p) - qBlue(q))});
}

QImage load(const fs::path& png) { return QImage(QString::fromStdString(png.string())); }

::testing::AssertionResult writePng(const QImage& image, const fs::path& png) {
  QByteArray bytes;
  QBuffer buffer(&bytes);
  if (!buffer.open(QIODevice::WriteOnly) || !image.save(&buffer, "PNG"))
    return ::testing::AssertionFailure() << png.string() << ": cannot encode PNG";
  const Status written =
      writeFileAtomically(png, std::string_view(bytes.constData(), static_cast<std::size_t>(bytes.size())));
  if (!written) return ::testing::AssertionFailure() << written.message();
  return ::testing::AssertionSuccess();
}

}  // namespace

ImageDiff compareImages(const QImage& actual, const QImage& golden, int channel_tolerance) {
  ImageDiff diff;
  diff.width = std::max(actual.width(), golden.width());
  diff.height = std::max(actual.height(), golden.height());
  diff.size_mismatch = actual.size() != golden.size();
  for (int y = 0; y < diff.height; ++y) {
    for (int x = 0; x < diff.width; ++x) {
      const int d = channelDiff(actual, golden, x, y);
      diff.max_channel_diff = std::max(diff.max_channel_diff, d);
      if (d > channel_tolerance) ++diff.pixels_over_tolerance;
    }
  }
  return diff;
}

QImage diffImage(const QImage& actual, const QImage& golden, int channel_tolerance) {
  const int width = std::max(actual.width(), golden.width());
  const int height = std::max(actual.height(), golden.height());
  QImage out(width, height, QImage::Format_RGB32);
  out.fill(Qt::white);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool in_golden = x < golden.width() && y < golden.height();
      if (!in_golden || channelDiff(actual, golden, x, y) > channel_tolerance) {
        out.setPixel(x, y, qRgb(255, 0, 0));
      } else {
        // A quarter of the golden's contrast: the picture stays readable under the red.
        const QRgb g = golden.pixel(x, y);
        const auto fade = [](int c) { return 255 - (255 - c) / 4; };
        out.setPixel(x, y, qRgb(fade(qRed(g)), fade(qGreen(g)), fade(qBlue(g))));
      }
    }
  }
  return out;
}

fs::path diffPathFor(const fs::path& actual_png) {
  return actual_png.parent_path() / (actual_png.stem().string() + "-diff.png");
}

::testing::AssertionResult matchesGoldenIn(const fs::path& golden_dir, const fs::path& actual_png,
                                           const std::string& name, int channel_tolerance, std::size_t max_pixels,
                                           bool update) {
  const fs::path golden_png = golden_dir / (name + ".png");
  const QImage actual = load(actual_png);
  if (actual.isNull()) return ::testing::AssertionFailure() << actual_png.string() << ": cannot read the image";

  if (update) {
    // The actual's bytes, not a re-encoding: the golden is exactly the file the test wrote.
    const Result<std::string> bytes = readWholeFile(actual_png);
    if (!bytes) return ::testing::AssertionFailure() << bytes.message();
    if (const Status written = writeFileAtomically(golden_png, *bytes); !written)
      return ::testing::AssertionFailure() << written.message();
    return ::testing::AssertionSuccess() << "updated golden " << golden_png.string() << " from " << actual_png.string();
  }

  const QImage golden = load(golden_png);
  if (golden.isNull())
    return ::testing::AssertionFailure() << golden_png.string() << ": cannot read the golden (missing? create it "
                                         << "with TILAM_UPDATE_GOLDENS=1, see tests/widgets/golden/README.md); "
                                         << "actual " << actual_png.string();
  const ImageDiff diff = compareImages(actual, golden, channel_tolerance);
  if (!diff.size_mismatch && diff.pixels_over_tolerance <= max_pixels) return ::testing::AssertionSuccess();

  const fs::path diff_png = diffPathFor(actual_png);
  std::ostringstream message;
  message << actual_png.string() << " differs from golden " << golden_png.string() << ": " << diff.pixels_over_tolerance
          << " of " << diff.width * diff.height << " pixels over the tolerance of " << channel_tolerance << " (at most "
          << max_pixels << " allowed), largest channel difference " << diff.max_channel_diff;
  if (diff.size_mismatch)
    message << "; sizes differ: actual " << actual.width() << " x " << actual.height() << ", golden " << golden.width()
            << " x " << golden.height();
  if (const auto written = writePng(diffImage(actual, golden, channel_tolerance), diff_png); written)
    message << "; diff image " << diff_png.string();
  else
    message << "; the diff image could not be written: " << written.message();
  return ::testing::AssertionFailure() << message.str();
}

GoldenMode goldenModeFrom(const char* update_goldens, const char* ci) {
  GoldenMode mode;
  mode.update = update_goldens != nullptr && std::strcmp(update_goldens, "1") == 0;
  if (mode.update && ci != nullptr && *ci != '\0') {
    mode.update = false;
    mode.refusal = std::string("TILAM_UPDATE_GOLDENS=1 is refused because CI is set (CI=") + ci +
                   "): updating would turn every golden test into a pass. Regenerate the goldens with CI "
                   "unset and review them before committing (tests/widgets/golden/README.md).";
  }
  return mode;
}

::testing::AssertionResult matchesGolden(const fs::path& actual_png, const std::string& name, int channel_tolerance,
                                         std::size_t max_pixels) {
  const GoldenMode mode = goldenModeFrom(std::getenv("TILAM_UPDATE_GOLDENS"), std::getenv("CI"));
  if (!mode.refusal.empty()) return ::testing::AssertionFailure() << mode.refusal;
  auto result = matchesGoldenIn(TILAM_GOLDEN_DIR, actual_png, name, channel_tolerance, max_pixels, mode.update);
  // An updated golden is worth a line in the log (an AssertionSuccess's message is not shown).
  if (mode.update && result) std::cout << "[golden] " << result.message() << '\n';
  return result;
}

}  // namespace tilam::golden
