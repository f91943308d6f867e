// tilam-inspector's screenshot mode, run as a subprocess as a user would: every view of a simulated session
// renders a PNG of the requested size with content in it, a single cloud file renders, and bad input,
// bad arguments and unwritable outputs give the documented exit codes and messages. Rendering needs an X
// display: run under xvfb-run -a -s "-screen 0 1280x1024x24"; without DISPLAY the rendering tests fail.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <QImage>
#include <QRect>
#include <QRgb>
#include <QSize>
#include <QString>

#include "command_run.h"
#include "tilam/io/cloud_readers.h"

namespace {

namespace fs = std::filesystem;
using tilam::PointCloud;

using tilam::test::caseDir;
using tilam::test::CommandRun;
using tilam::test::quoted;
using tilam::test::scratch;
using tilam::test::slurp;

CommandRun inspector(const std::string& args, const std::string& env_prefix = "") {
  return tilam::test::runCommand(TILAM_INSPECTOR, args, env_prefix);
}

// The line of stderr with the inspector's own error message ("tilam-inspector: ..."); empty if none. Qt and
// VTK may print their own warnings around it.
std::string errorLine(const std::string& err) {
  std::istringstream lines(err);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind("tilam-inspector: ", 0) == 0) return line;
  return {};
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// `text` with every occurrence of `path` cut out: what a message says beyond naming its input (whose name
// holds the case's name, which may contain the very words looked for).
std::string without(std::string text, const fs::path& path) {
  const std::string p = path.string();
  for (std::size_t at = text.find(p); at != std::string::npos; at = text.find(p, at)) text.erase(at, p.size());
  return text;
}

// ---------------------------------------------------------------------------------------------------------
// Pixels. The views are drawn over a dark blue-grey gradient, RGB (23,26,33) at the bottom to (56,64,79) at
// the top: no channel above 80, saturation (max-min)/max about 0.3. A pixel with a bright channel or a
// strong hue is drawn content.

bool isContent(QRgb p) {
  const int r = qRed(p), g = qGreen(p), b = qBlue(p);
  const int hi = std::max({r, g, b}), lo = std::min({r, g, b});
  return hi > 120 || (hi > 20 && hi - lo > 0.6 * hi);
}
// palette::kGround (60,200,75) and kNonGround (225,50,45); blue < 130 keeps kMergeTarget out of green.
bool isGroundGreen(QRgb p) { return qGreen(p) > 150 && qRed(p) < 110 && qBlue(p) < 130; }
bool isNonGroundRed(QRgb p) { return qRed(p) > 180 && qGreen(p) < 90; }
// palette::kMergeSource (255,140,0) and kMergeTarget (70,160,255), with room for blending at point edges.
bool isMergeOrange(QRgb p) { return qRed(p) > 200 && qGreen(p) > 90 && qGreen(p) < 190 && qBlue(p) < 60; }
bool isMergeBlue(QRgb p) { return qBlue(p) > 200 && qRed(p) < 120 && qGreen(p) > 110 && qGreen(p) < 210; }

// Pixels of `image` inside `area` for which `test` holds.
template <class Test>
int countPixels(const QImage& image, Test test, const QRect& area) {
  int n = 0;
  for (int y = area.top(); y <= area.bottom(); ++y)
    for (int x = area.left(); x <= area.right(); ++x) n += test(image.pixel(x, y)) ? 1 : 0;
  return n;
}
template <class Test>
int countPixels(const QImage& image, Test test) {
  return countPixels(image, test, image.rect());
}

// At least 0.3 % of the pixels of an area are drawn content.
int minContentPixels(const QRect& area) { return area.width() * area.height() * 3 / 1000; }

constexpr const char* kViews[] = {"scan", "ground", "terrain", "trajectory", "merge", "map"};

constexpr int kWidth = 320, kHeight = 200;
const std::string kSize = "--size " + std::to_string(kWidth) + "x" + std::to_string(kHeight);

// The caption (top left, 16 px lines) and the legend (bottom right, a 22 px line per entry) are drawn in the
// colours of the layers they name, so a colour check counts only the rows between them: a render large
// enough for that band to hold most of the scene, and the band's left and right halves (the two viewports
// of a merge).
constexpr int kBandWidth = 960, kBandHeight = 600, kCaptionRows = 110, kLegendRows = 160;
const std::string kBandSize = "--size " + std::to_string(kBandWidth) + "x" + std::to_string(kBandHeight);
const QRect kBand(0, kCaptionRows, kBandWidth, kBandHeight - kCaptionRows - kLegendRows);
const QRect kBandLeft(0, kCaptionRows, kBandWidth / 2, kBand.height());
const QRect kBandRight(kBandWidth / 2, kCaptionRows, kBandWidth / 2, kBand.height());

QImage readPng(const fs::path& png) { return QImage(QString::fromStdString(png.string())); }

// The files in `dir` named like the temp file of an atomic write (".<stem>.tmp-XXXXXX.<ext>", atomic_file.h):
// empty after every write, finished or failed.
std::vector<std::string> tempFiles(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename().string().find(".tmp") != std::string::npos)
      names.push_back(entry.path().filename().string());
  return names;
}

// A rendering test needs a display; without one it fails rather than skips, so that a suite run outside
// xvfb-run cannot pass by rendering nothing.
class InspectorDisplay : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::getenv("DISPLAY") != nullptr)
        << "tilam-inspector renders through X: run the tests under xvfb-run -a -s \"-screen 0 1280x1024x24\"";
  }
};

// ---------------------------------------------------------------------------------------------------------
// A simulated session, made once per process on first use in a directory of the process's own (ctest runs
// the cases in parallel processes) and removed when the process's tests end.

fs::path sessionDir() {
  return fs::path(TILAM_TEST_OUTPUT_DIR) / ("session-paper-seed1-pid" + std::to_string(::getpid()));
}

const CommandRun& simulation() {
  static const CommandRun r = [] {
    fs::create_directories(sessionDir().parent_path());
    // Shared by the process's cases: its messages stay in the returned run, shown by any case if it failed.
    return tilam::test::runCommand(TILAM_CLI,
                                   "simulate --scenario paper --seed 1 --out " + quoted(sessionDir()) + " --force");
  }();
  return r;
}

class RemoveSimulatedSession : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(sessionDir()); }
};
[[maybe_unused]] ::testing::Environment* const kRemoveSession =
    ::testing::AddGlobalTestEnvironment(new RemoveSimulatedSession);

class InspectorSession : public InspectorDisplay {
 protected:
  void SetUp() override {
    InspectorDisplay::SetUp();
    if (HasFatalFailure()) return;
    ASSERT_EQ(simulation().exit_code, 0) << simulation().err;
  }
  // Renders `view` of the session at `size` ("--size WxH") to a PNG in the case directory.
  fs::path render(const std::string& view, const std::string& size = kSize) {
    const fs::path png = scratch("render") / (view + ".png");
    const CommandRun r =
        inspector(quoted(sessionDir()) + " --view " + view + " " + size + " --screenshot " + quoted(png));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return png;
  }
};

class EveryView : public InspectorSession, public ::testing::WithParamInterface<const char*> {};

TEST_P(EveryView, RendersAPngOfTheRequestedSizeWithContent) {
  const fs::path png = render(GetParam());
  ASSERT_TRUE(fs::exists(png)) << png;
  const QImage image = readPng(png);
  ASSERT_FALSE(image.isNull()) << png << " is not a readable PNG";
  EXPECT_EQ(image.width(), kWidth);
  EXPECT_EQ(image.height(), kHeight);
  EXPECT_GE(countPixels(image, isContent), minContentPixels(image.rect())) << png << " is (nearly) blank";
  EXPECT_EQ(tempFiles(png.parent_path()), std::vector<std::string>{});
}

INSTANTIATE_TEST_SUITE_P(Views, EveryView, ::testing::ValuesIn(kViews),
                         [](const ::testing::TestParamInfo<const char*>& info) { return std::string(info.param); });

TEST_F(InspectorSession, GroundViewShowsGreenGroundAndRedNonGround) {
  const fs::path png = render("ground", kBandSize);
  const QImage image = readPng(png);
  ASSERT_EQ(image.size(), QSize(kBandWidth, kBandHeight)) << png;
  EXPECT_GE(countPixels(image, isGroundGreen, kBand), minContentPixels(kBand)) << png << ": no ground (green)";
  EXPECT_GE(countPixels(image, isNonGroundRed, kBand), minContentPixels(kBand)) << png << ": no non-ground (red)";
}

TEST_F(InspectorSession, MergeViewShowsTheScanOverTheMapBeforeAndAfterIcp) {
  const fs::path png = render("merge", kBandSize);
  const QImage image = readPng(png);
  ASSERT_EQ(image.size(), QSize(kBandWidth, kBandHeight)) << png;
  for (const QRect& half : {kBandLeft, kBandRight}) {
    const char* side = half == kBandLeft ? "left, before ICP" : "right, after ICP";
    EXPECT_GE(countPixels(image, isMergeOrange, half), minContentPixels(half)) << png << ": no scan (orange), " << side;
    EXPECT_GE(countPixels(image, isMergeBlue, half), minContentPixels(half)) << png << ": no map (blue), " << side;
  }
}

TEST_F(InspectorSession, ScanBeyondTheSessionExitsOneNamingTheScan) {
  const fs::path png = scratch("out") / "scan99.png";
  const CommandRun r =
      inspector(quoted(sessionDir()) + " --view scan --scan 99 " + kSize + " --screenshot " + quoted(png));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(without(errorLine(r.err), sessionDir()), "scan 99")) << r.err;
  EXPECT_FALSE(fs::exists(png));
}

// ---------------------------------------------------------------------------------------------------------
// A single cloud file: a 10 m x 10 m ground grid 1 m below the sensor and a 2 m post standing on it.

class InspectorCloud : public InspectorDisplay {
 protected:
  void SetUp() override {
    InspectorDisplay::SetUp();
    if (HasFatalFailure()) return;
    dir_ = scratch("cloud");
    cloud_ = dir_ / "grid_and_post.pcd";
    PointCloud cloud;
    for (int i = -50; i <= 50; ++i)
      for (int k = -50; k <= 50; ++k) cloud.points.emplace_back(0.1 * i, 0.1 * k, -1.0);
    for (int i = 1; i <= 100; ++i)
      for (int a = 0; a < 8; ++a) {
        const double angle = a * M_PI / 4.0;
        cloud.points.emplace_back(3.0 + 0.05 * std::cos(angle), 1.0 + 0.05 * std::sin(angle), -1.0 + 0.02 * i);
      }
    const tilam::Status written = tilam::writePointCloud(cloud_, cloud);
    ASSERT_TRUE(written) << written.message();
  }
  CommandRun render(const fs::path& input, const std::string& view, const fs::path& png) {
    return inspector(quoted(input) + " --view " + view + " " + kSize + " --screenshot " + quoted(png));
  }
  // A copy of the cloud file cut in half.
  fs::path truncatedCopy() const {
    const fs::path truncated = dir_ / "truncated.pcd";
    fs::copy_file(cloud_, truncated);
    fs::resize_file(truncated, fs::file_size(cloud_) / 2);
    return truncated;
  }
  fs::path dir_, cloud_;
};

TEST_F(InspectorCloud, GroundAndMapViewsOfACloudFileRender) {
  for (const std::string view : {"ground", "map"}) {
    const fs::path png = dir_ / (view + ".png");
    const CommandRun r = render(cloud_, view, png);
    EXPECT_EQ(r.exit_code, 0) << view << ": " << r.err;
    const QImage image = readPng(png);
    ASSERT_FALSE(image.isNull()) << png;
    EXPECT_EQ(image.size(), QSize(kWidth, kHeight)) << view;
    EXPECT_GE(countPixels(image, isContent), minContentPixels(image.rect())) << png << " is (nearly) blank";
  }
}

TEST_F(InspectorCloud, TrajectoryOfACloudFileExitsOneAskingForASession) {
  const fs::path png = dir_ / "trajectory.png";
  const CommandRun r = render(cloud_, "trajectory", png);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(errorLine(r.err), cloud_.string())) << r.err;
  EXPECT_TRUE(contains(without(errorLine(r.err), cloud_), "session")) << r.err;
  EXPECT_FALSE(fs::exists(png));
}

TEST_F(InspectorCloud, TruncatedPcdExitsOneNamingTheFile) {
  const fs::path truncated = truncatedCopy();
  const fs::path png = dir_ / "truncated.png";
  const CommandRun r = render(truncated, "map", png);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(errorLine(r.err), truncated.string())) << r.err;
  EXPECT_FALSE(fs::exists(png));
}

TEST_F(InspectorCloud, FailedRunLeavesAnExistingScreenshotByteIdentical) {
  const fs::path png = dir_ / "existing.png";
  ASSERT_EQ(render(cloud_, "map", png).exit_code, 0);
  const std::string before = slurp(png);
  ASSERT_FALSE(before.empty());
  const CommandRun r = render(truncatedCopy(), "map", png);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(slurp(png), before);
  EXPECT_EQ(tempFiles(dir_), std::vector<std::string>{});
}

TEST_F(InspectorCloud, WindowScreenshotIsAWholePngAndLeavesNoTempFile) {
  const fs::path png = dir_ / "window.png";
  const CommandRun r = inspector(quoted(cloud_) + " --window-screenshot " + quoted(png));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const QImage image = readPng(png);
  ASSERT_FALSE(image.isNull()) << png << " is not a readable PNG";
  EXPECT_GE(countPixels(image, isContent), minContentPixels(image.rect())) << png << " is (nearly) blank";
  EXPECT_EQ(tempFiles(dir_), std::vector<std::string>{});
}

TEST_F(InspectorCloud, WindowScreenshotIntoAMissingDirectoryExitsOneNamingThePath) {
  const fs::path png = dir_ / "no-such-dir" / "window.png";
  const CommandRun r = inspector(quoted(cloud_) + " --window-screenshot " + quoted(png));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(errorLine(r.err), png.string())) << r.err;
  EXPECT_FALSE(fs::exists(png.parent_path()));
}

TEST_F(InspectorCloud, ScreenshotIntoAMissingDirectoryExitsOneNamingThePath) {
  const fs::path png = dir_ / "no-such-dir" / "out.png";
  const CommandRun r = render(cloud_, "map", png);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(errorLine(r.err), png.string())) << r.err;
  EXPECT_FALSE(fs::exists(png.parent_path()));
}

// ---------------------------------------------------------------------------------------------------------
// Inputs that are not there.

TEST_F(InspectorDisplay, MissingPathExitsOneNamingIt) {
  const fs::path missing = scratch("missing") / "no-such-session";
  const CommandRun r =
      inspector(quoted(missing) + " --view map " + kSize + " --screenshot " + quoted(caseDir() / "out.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(errorLine(r.err), missing.string())) << r.err;
}

TEST_F(InspectorDisplay, DirectoryWithoutSessionJsonExitsOne) {
  const fs::path dir = scratch("not-a-session");
  const CommandRun r =
      inspector(quoted(dir) + " --view map " + kSize + " --screenshot " + quoted(caseDir() / "out.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(errorLine(r.err), dir.string())) << r.err;
  EXPECT_TRUE(contains(without(errorLine(r.err), dir), "session.json")) << r.err;
}

// ---------------------------------------------------------------------------------------------------------
// Arguments: checked before any display is needed.

TEST(InspectorArguments, HelpExitsZeroAndNamesEveryView) {
  const CommandRun r = inspector("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* view : kViews) EXPECT_TRUE(contains(r.out, view)) << view << " missing from\n" << r.out;
}

TEST(InspectorArguments, UnknownViewExitsTwo) {
  const CommandRun r = inspector("some.pcd --view nonsense --screenshot " + quoted(caseDir() / "out.png"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "nonsense")) << r.err;
}

TEST(InspectorArguments, ZeroSizeExitsTwo) {
  const CommandRun r = inspector("some.pcd --view map --size 0x5 --screenshot " + quoted(caseDir() / "out.png"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "0x5")) << r.err;
}

TEST(InspectorArguments, WithoutADisplayExitsOneNamingXvfbRun) {
  const CommandRun r = inspector("some.pcd --view map --screenshot " + quoted(caseDir() / "out.png"),
                                 "env -u DISPLAY -u WAYLAND_DISPLAY ");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_TRUE(contains(errorLine(r.err), "xvfb-run")) << r.err;
}

}  // namespace
