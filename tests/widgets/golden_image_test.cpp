// The golden-image helper itself: compareImages on constructed images, and matchesGoldenIn's failure report
// and update mode in a temp folder (never the committed goldens).

#include "golden_image.h"

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include <gtest/gtest.h>
#include <QColor>
#include <QImage>

namespace tilam::golden {
namespace {

namespace fs = std::filesystem;

// A 64 x 48 image with a gradient, so that no two neighbouring rows are alike.
QImage gradient() {
  QImage image(64, 48, QImage::Format_RGB32);
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) image.setPixel(x, y, qRgb(40 + 2 * x, 60 + 3 * y, 120));
  return image;
}

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::path(TILAM_TEST_OUTPUT_DIR) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void save(const QImage& image, const fs::path& png) {
  ASSERT_TRUE(image.save(QString::fromStdString(png.string()), "PNG")) << png;
}

TEST(CompareImages, IdenticalImagesDifferNowhere) {
  const ImageDiff diff = compareImages(gradient(), gradient(), 0);
  EXPECT_EQ(diff.width, 64);
  EXPECT_EQ(diff.height, 48);
  EXPECT_EQ(diff.pixels_over_tolerance, 0u);
  EXPECT_EQ(diff.max_channel_diff, 0);
  EXPECT_FALSE(diff.size_mismatch);
}

TEST(CompareImages, OneChannelOfOnePixelOverTheToleranceCountsOnce) {
  QImage changed = gradient();
  const QRgb p = changed.pixel(10, 20);
  changed.setPixel(10, 20, qRgb(qRed(p), qGreen(p) + 9, qBlue(p)));
  const ImageDiff over = compareImages(changed, gradient(), 8);
  EXPECT_EQ(over.pixels_over_tolerance, 1u);
  EXPECT_EQ(over.max_channel_diff, 9);
  // At the tolerance a pixel does not differ.
  changed.setPixel(10, 20, qRgb(qRed(p), qGreen(p), qBlue(p) - 8));
  const ImageDiff at = compareImages(changed, gradient(), 8);
  EXPECT_EQ(at.pixels_over_tolerance, 0u);
  EXPECT_EQ(at.max_channel_diff, 8);
}

TEST(CompareImages, FortyPercentBrighterEverywhereCountsEveryPixel) {
  const QImage golden = gradient();
  QImage brighter = golden;
  for (int y = 0; y < brighter.height(); ++y)
    for (int x = 0; x < brighter.width(); ++x) {
      const QRgb p = golden.pixel(x, y);
      brighter.setPixel(x, y,
                        qRgb(std::min(255, qRed(p) * 14 / 10), std::min(255, qGreen(p) * 14 / 10),
                             std::min(255, qBlue(p) * 14 / 10)));
    }
  const ImageDiff diff = compareImages(brighter, golden, 8);
  EXPECT_EQ(diff.pixels_over_tolerance, 64u * 48u);
  EXPECT_EQ(diff.max_channel_diff, 72);  // green of row 40, the largest below the clamp: 180 -> 252
}

TEST(CompareImages, SizeMismatchIsFlaggedAndTheMissingPixelsDiffer) {
  const QImage golden = gradient();
  const QImage cropped = golden.copy(0, 0, 60, 48);
  const ImageDiff diff = compareImages(cropped, golden, 8);
  EXPECT_TRUE(diff.size_mismatch);
  EXPECT_EQ(diff.width, 64);
  EXPECT_EQ(diff.height, 48);
  EXPECT_EQ(diff.pixels_over_tolerance, 4u * 48u);  // the four missing columns; the rest is equal
  EXPECT_EQ(diff.max_channel_diff, 255);
}

TEST(CompareImages, AlphaIsIgnored) {
  QImage translucent = gradient().convertToFormat(QImage::Format_ARGB32);
  for (int y = 0; y < translucent.height(); ++y)
    for (int x = 0; x < translucent.width(); ++x) {
      const QRgb p = translucent.pixel(x, y);
      translucent.setPixel(x, y, qRgba(qRed(p), qGreen(p), qBlue(p), 10));
    }
  EXPECT_EQ(compareImages(translucent, gradient(), 0).pixels_over_tolerance, 0u);
}

TEST(MatchesGolden, EqualImagePassesAndWritesNoDiff) {
  const fs::path dir = freshDir("golden-equal");
  save(gradient(), dir / "ramp.png");
  save(gradient(), dir / "actual.png");
  EXPECT_TRUE(matchesGoldenIn(dir, dir / "actual.png", "ramp", 8, 0, false));
  EXPECT_FALSE(fs::exists(dir / "actual-diff.png"));
}

TEST(MatchesGolden, FailureNamesBothFilesAndCountsAndWritesTheDiffImage) {
  const fs::path dir = freshDir("golden-failure");
  const QImage golden = gradient();
  QImage actual = golden;
  for (int x = 5; x < 15; ++x) actual.setPixel(x, 7, qRgb(0, 0, 0));  // 10 pixels far off
  save(golden, dir / "ramp.png");
  save(actual, dir / "actual.png");

  // 10 differing pixels pass with max_pixels 10 and fail with 9.
  EXPECT_TRUE(matchesGoldenIn(dir, dir / "actual.png", "ramp", 8, 10, false));
  const ::testing::AssertionResult result = matchesGoldenIn(dir, dir / "actual.png", "ramp", 8, 9, false);
  ASSERT_FALSE(result);
  const std::string message = result.message();
  EXPECT_NE(message.find((dir / "actual.png").string()), std::string::npos) << message;
  EXPECT_NE(message.find((dir / "ramp.png").string()), std::string::npos) << message;
  EXPECT_NE(message.find("10 of 3072 pixels"), std::string::npos) << message;
  EXPECT_NE(message.find((dir / "actual-diff.png").string()), std::string::npos) << message;

  // The diff: the changed pixels red, the others the golden faded towards white.
  const QImage diff(QString::fromStdString((dir / "actual-diff.png").string()));
  ASSERT_FALSE(diff.isNull());
  ASSERT_EQ(diff.size(), golden.size());
  int red = 0;
  for (int y = 0; y < diff.height(); ++y)
    for (int x = 0; x < diff.width(); ++x) {
      const QRgb d = diff.pixel(x, y);
      if (d == qRgb(255, 0, 0)) {
        ++red;
        EXPECT_TRUE(y == 7 && x >= 5 && x < 15) << x << ", " << y;
      } else {
        const QRgb g = golden.pixel(x, y);
        EXPECT_GE(qRed(d), qRed(g));
        EXPECT_GE(qGreen(d), qGreen(g));
        EXPECT_GE(qBlue(d), qBlue(g));
      }
    }
  EXPECT_EQ(red, 10);
  // The golden is untouched.
  EXPECT_EQ(compareImages(QImage(QString::fromStdString((dir / "ramp.png").string())), golden, 0).pixels_over_tolerance,
            0u);
}

TEST(MatchesGolden, SizeMismatchFailsWhateverTheAllowance) {
  const fs::path dir = freshDir("golden-size");
  save(gradient(), dir / "ramp.png");
  save(gradient().copy(0, 0, 64, 40), dir / "actual.png");
  const ::testing::AssertionResult result = matchesGoldenIn(dir, dir / "actual.png", "ramp", 8, 100000, false);
  ASSERT_FALSE(result);
  EXPECT_NE(std::string(result.message()).find("sizes differ"), std::string::npos) << result.message();
  EXPECT_TRUE(fs::exists(dir / "actual-diff.png"));
}

TEST(MatchesGolden, MissingGoldenFailsAndSaysHowToCreateIt) {
  const fs::path dir = freshDir("golden-missing");
  save(gradient(), dir / "actual.png");
  const ::testing::AssertionResult result = matchesGoldenIn(dir, dir / "actual.png", "nothing", 8, 200, false);
  ASSERT_FALSE(result);
  EXPECT_NE(std::string(result.message()).find("TILAM_UPDATE_GOLDENS=1"), std::string::npos) << result.message();
}

TEST(MatchesGolden, UpdateCopiesTheActualOverTheGolden) {
  const fs::path dir = freshDir("golden-update");
  QImage actual = gradient();
  actual.setPixel(0, 0, qRgb(0, 0, 0));
  save(gradient(), dir / "ramp.png");
  save(actual, dir / "actual.png");
  const ::testing::AssertionResult result = matchesGoldenIn(dir, dir / "actual.png", "ramp", 0, 0, true);
  EXPECT_TRUE(result);
  EXPECT_NE(std::string(result.message()).find("updated golden"), std::string::npos);
  EXPECT_TRUE(matchesGoldenIn(dir, dir / "actual.png", "ramp", 0, 0, false));
  EXPECT_FALSE(fs::exists(dir / "actual-diff.png"));
}

TEST(GoldenMode, UpdateOnlyWithTheFlagAndNeverOnCi) {
  EXPECT_FALSE(goldenModeFrom(nullptr, nullptr).update);
  EXPECT_FALSE(goldenModeFrom("0", nullptr).update);
  EXPECT_FALSE(goldenModeFrom("yes", nullptr).update);
  EXPECT_TRUE(goldenModeFrom("1", nullptr).update);
  EXPECT_TRUE(goldenModeFrom("1", "").update) << "an empty CI is not set";
  EXPECT_TRUE(goldenModeFrom(nullptr, nullptr).refusal.empty());
  EXPECT_TRUE(goldenModeFrom(nullptr, "true").refusal.empty()) << "comparing on CI is what CI is for";
  const GoldenMode on_ci = goldenModeFrom("1", "true");
  EXPECT_FALSE(on_ci.update);
  EXPECT_NE(on_ci.refusal.find("TILAM_UPDATE_GOLDENS=1 is refused because CI is set (CI=true)"), std::string::npos)
      << on_ci.refusal;
}

// Sets an environment variable for the scope of the object, then restores what was there.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_.c_str(), old_->c_str(), 1);
    else
      ::unsetenv(name_.c_str());
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  std::string name_;
  std::optional<std::string> old_;
};

// The real helper with the real environment: with TILAM_UPDATE_GOLDENS=1 and CI set it fails with the refusal
// and writes no golden (a name no golden has, so a regression would show as a new file in the source tree).
TEST(MatchesGolden, UpdateIsRefusedWhenCiIsSet) {
  const fs::path dir = freshDir("golden-refused");
  save(gradient(), dir / "actual.png");
  const std::string name = "refused-update-probe";
  const fs::path golden = fs::path(TILAM_GOLDEN_DIR) / (name + ".png");
  ASSERT_FALSE(fs::exists(golden)) << golden;
  ::testing::AssertionResult result = ::testing::AssertionSuccess();
  {
    const ScopedEnv update("TILAM_UPDATE_GOLDENS", "1");
    const ScopedEnv ci("CI", "true");
    result = matchesGolden(dir / "actual.png", name);
  }
  const bool written = fs::exists(golden);
  fs::remove(golden);  // never leave a probe in the source tree
  EXPECT_FALSE(result) << "updating on CI passed: " << result.message();
  EXPECT_NE(std::string(result.message()).find("refused because CI is set"), std::string::npos) << result.message();
  EXPECT_FALSE(written) << golden << " was written on CI";
}

}  // namespace
}  // namespace tilam::golden
