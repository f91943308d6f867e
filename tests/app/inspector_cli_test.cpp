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
// the top: no channel above 80, saturation (max-min)/max about 0.3. A view is checked by its own colours
// (widgets/model/src/cloud_colors.cpp, the palette in tilam/inspector/scene.h) where its geometry is drawn, not by
// bright pixels anywhere: the caption and the legend alone give those (they use the layers' colours too).

// The largest channel difference between `p` and (r, g, b).
int channelDistance(QRgb p, int r, int g, int b) {
  return std::max({std::abs(qRed(p) - r), std::abs(qGreen(p) - g), std::abs(qBlue(p) - b)});
}
// palette::ramp: viridis through (68,1,84), (33,145,140), (253,231,37), linear in between; t in [0, 1].
QRgb viridis(double t) {
  const int lo[3] = {68, 1, 84}, mid[3] = {33, 145, 140}, hi[3] = {253, 231, 37};
  const int* a = t < 0.5 ? lo : mid;
  const int* b = t < 0.5 ? mid : hi;
  const double s = t < 0.5 ? 2.0 * t : 2.0 * t - 1.0;
  const auto c = [&](int i) { return static_cast<int>(a[i] + s * (b[i] - a[i]) + 0.5); };
  return qRgb(c(0), c(1), c(2));
}
// A colour of the viridis ramp, as points are drawn (unlit): within 10 of one of 129 samples.
bool isViridis(QRgb p) {
  for (int k = 0; k <= 128; ++k) {
    const QRgb c = viridis(k / 128.0);
    if (channelDistance(p, qRed(c), qGreen(c), qBlue(c)) <= 10) return true;
  }
  return false;
}
// `p` is (r, g, b) under some shading: a multiple k of it with k in [0.35, 1.4], within 16 per channel, and
// brighter than the background (a channel above 90).
bool isShadeOf(QRgb p, int r, int g, int b) {
  if (std::max({qRed(p), qGreen(p), qBlue(p)}) <= 90) return false;
  const double dot = qRed(p) * r + qGreen(p) * g + qBlue(p) * b, norm = r * r + g * g + b * b;
  const double k = dot / norm;
  if (k < 0.35 || k > 1.4) return false;
  return std::max({std::abs(qRed(p) - k * r), std::abs(qGreen(p) - k * g), std::abs(qBlue(p) - k * b)}) <= 16.0;
}
// A lit surface coloured by the viridis ramp (the terrain model's slope).
bool isShadedViridis(QRgb p) {
  for (int k = 8; k <= 128; ++k) {  // t < 1/16 is too dark to tell from the background
    const QRgb c = viridis(k / 128.0);
    if (isShadeOf(p, qRed(c), qGreen(c), qBlue(c))) return true;
  }
  return false;
}
// palette::kGround (60,200,75) and kNonGround (225,50,45); blue < 130 keeps kMergeTarget out of green.
bool isGroundGreen(QRgb p) { return qGreen(p) > 150 && qRed(p) < 110 && qBlue(p) < 130; }
bool isNonGroundRed(QRgb p) { return qRed(p) > 180 && qGreen(p) < 90; }
// palette::kMergeSource (255,140,0) and kMergeTarget (70,160,255), with room for blending at point edges.
bool isMergeOrange(QRgb p) { return qRed(p) > 200 && qGreen(p) > 90 && qGreen(p) < 190 && qBlue(p) < 60; }
bool isMergeBlue(QRgb p) { return qBlue(p) > 200 && qRed(p) < 120 && qGreen(p) > 110 && qGreen(p) < 210; }
// The terrain view's ground points (235,235,235); the trajectory view's TILAM line palette::kTilam
// (40,140,255) and markers palette::kMarker (255,220,0), both lit tubes, and its map non-ground (150,75,70).
bool isTerrainGroundPoint(QRgb p) { return channelDistance(p, 235, 235, 235) <= 10; }
bool isTilamBlue(QRgb p) { return isShadeOf(p, 40, 140, 255); }
bool isMarkerYellow(QRgb p) { return isShadeOf(p, 255, 220, 0); }
bool isMapNonGround(QRgb p) { return channelDistance(p, 150, 75, 70) <= 10; }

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
// The band without its left 120 columns, where a ramp's colour bar is drawn (2-10 % of the width, at most
// 90 px, in the lower half): only the geometry is there.
constexpr int kColorBarColumns = 120;
const QRect kGeometry(kColorBarColumns, kCaptionRows, kBandWidth - kColorBarColumns, kBand.height());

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

// What a view draws in its own colours, and how many pixels of the geometry area at least.
struct ViewColour {
  const char* what;
  bool (*test)(QRgb);
  int min_pixels;
};
struct ViewColours {
  const char* view;
  std::vector<ViewColour> colours;
};

// Minimums: about a third of what each view draws at 960 x 600 (measured on the seed-1 session: scan 23,434
// viridis; ground 13,773 green, 9,661 red; terrain 63,832 shaded viridis, 6,670 grey; trajectory 297 blue,
// 371 yellow, 9,306 brown; merge 18,055 orange, 15,137 blue; map 32,145 green, 9,482 red).
const ViewColours kViewColours[] = {
    {"scan", {{"points by height (viridis)", isViridis, 8000}}},
    {"ground", {{"ground (green)", isGroundGreen, 4500}, {"non-ground (red)", isNonGroundRed, 3000}}},
    {"terrain",
     {{"the model by slope (shaded viridis)", isShadedViridis, 20000},
      {"its ground points (light grey)", isTerrainGroundPoint, 2000}}},
    {"trajectory",
     {{"TILAM's trajectory (blue)", isTilamBlue, 100},
      {"the markers (yellow)", isMarkerYellow, 120},
      {"the map's non-ground points (brown)", isMapNonGround, 3000}}},
    {"merge", {{"the scan (orange)", isMergeOrange, 6000}, {"the map (blue)", isMergeBlue, 5000}}},
    {"map", {{"ground (green)", isGroundGreen, 10000}, {"non-ground (red)", isNonGroundRed, 3000}}},
};

void PrintTo(const ViewColours& v, std::ostream* os) { *os << v.view; }

class EveryView : public InspectorSession, public ::testing::WithParamInterface<ViewColours> {};

TEST_P(EveryView, RendersAPngOfTheRequestedSizeInTheViewsColours) {
  const fs::path png = render(GetParam().view, kBandSize);
  ASSERT_TRUE(fs::exists(png)) << png;
  const QImage image = readPng(png);
  ASSERT_FALSE(image.isNull()) << png << " is not a readable PNG";
  ASSERT_EQ(image.size(), QSize(kBandWidth, kBandHeight)) << png;
  for (const ViewColour& colour : GetParam().colours)
    EXPECT_GE(countPixels(image, colour.test, kGeometry), colour.min_pixels)
        << png << ": too little of " << colour.what << " where the geometry is";
  EXPECT_EQ(tempFiles(png.parent_path()), std::vector<std::string>{});
}

INSTANTIATE_TEST_SUITE_P(Views, EveryView, ::testing::ValuesIn(kViewColours),
                         [](const ::testing::TestParamInfo<ViewColours>& info) {
                           return std::string(info.param.view);
                         });

TEST_F(InspectorSession, SmallRenderHasTheRequestedSize) {
  const fs::path png = render("map", kSize);
  const QImage image = readPng(png);
  ASSERT_FALSE(image.isNull()) << png;
  EXPECT_EQ(image.size(), QSize(kWidth, kHeight));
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

// --terrain-color sigma reaches the view: the same terrain view by slope and by sigma differs over much of the
// model (the scene-level oracle and pixel checks are in tests/widgets; this is the option's path through).
TEST_F(InspectorSession, TerrainColorSigmaRecoloursTheModel) {
  const fs::path slope = render("terrain", kBandSize);
  const fs::path sigma = slope.parent_path() / "terrain-sigma.png";
  const CommandRun r = inspector(quoted(sessionDir()) + " --view terrain --terrain-color sigma " + kBandSize +
                                 " --screenshot " + quoted(sigma));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const QImage a = readPng(slope), b = readPng(sigma);
  ASSERT_EQ(a.size(), b.size());
  int changed = 0;
  for (int y = kGeometry.top(); y <= kGeometry.bottom(); ++y)
    for (int x = kGeometry.left(); x <= kGeometry.right(); ++x)
      changed += channelDistance(a.pixel(x, y), qRed(b.pixel(x, y)), qGreen(b.pixel(x, y)), qBlue(b.pixel(x, y))) > 24;
  // Minimums: about a third of what was measured on the seed-1 session at 960 x 600 (57,065 pixels changed,
  // 51,641 of the sigma render shaded viridis).
  EXPECT_GT(changed, 19000) << slope << " and " << sigma << " look alike";
  EXPECT_GE(countPixels(b, isShadedViridis, kGeometry), 17000) << sigma << ": the model is not drawn";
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

// The grid is ground (green) and the post non-ground (red), split on opening, in both views (measured: 31,935
// green and 507 red pixels).
TEST_F(InspectorCloud, GroundAndMapViewsOfACloudFileShowItsSplit) {
  for (const std::string view : {"ground", "map"}) {
    const fs::path png = dir_ / (view + ".png");
    const CommandRun r =
        inspector(quoted(cloud_) + " --view " + view + " " + kBandSize + " --screenshot " + quoted(png));
    EXPECT_EQ(r.exit_code, 0) << view << ": " << r.err;
    const QImage image = readPng(png);
    ASSERT_FALSE(image.isNull()) << png;
    ASSERT_EQ(image.size(), QSize(kBandWidth, kBandHeight)) << view;
    EXPECT_GE(countPixels(image, isGroundGreen, kGeometry), 10000) << png << ": the grid is not green";
    EXPECT_GE(countPixels(image, isNonGroundRed, kGeometry), 150) << png << ": the post is not red";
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
  // The window's 3D view draws the cloud in one of the point colours (by class or by height), not just chrome.
  const auto isPointColour = [](QRgb p) { return isGroundGreen(p) || isNonGroundRed(p) || isViridis(p); };
  EXPECT_GE(countPixels(image, isPointColour), minContentPixels(image.rect())) << png << " shows no points";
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

TEST(InspectorArguments, UnknownTerrainColorExitsTwoNamingItAndTheChoices) {
  const CommandRun r =
      inspector("some.pcd --view terrain --terrain-color height --screenshot " + quoted(caseDir() / "out.png"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--terrain-color")) << r.err;
  EXPECT_TRUE(contains(r.err, "'height'")) << r.err;
  EXPECT_TRUE(contains(r.err, "slope or sigma")) << r.err;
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
