// The pitch/roll chart rendered off screen: the series' colour is on the picture (and absent without the
// series), the widget on screen keeps its size, a bad path is an error, and the whole picture against a golden.

#include "tilam/widgets/profile_chart.h"

#include <cmath>
#include <filesystem>
#include <ostream>
#include <vector>

#include <gtest/gtest.h>
#include <QApplication>
#include <QColor>
#include <QCoreApplication>
#include <QGuiApplication>
#include <QImage>
#include <QPixmap>
#include <QScreen>
#include <QTest>
#include <QtCharts/QChart>
#include <QtCharts/QChartView>
#include <QtCharts/QLineSeries>

#include "golden_image.h"
#include "widgets_test_env.h"

namespace tilam::widgets {
namespace {

namespace fs = std::filesystem;

class ProfileChartTest : public ::testing::Test {
 protected:
  // Fails (never skips) without a display: a rendering test that does not render is no test.
  void SetUp() override {
    ASSERT_TRUE(widgets_test::ensureApplication()) << "rendering tests need an X display: run under xvfb-run";
  }

  static fs::path outputDir() {
    const fs::path dir = TILAM_TEST_OUTPUT_DIR;
    fs::create_directories(dir);
    return dir;
  }
};

using GoldenProfileChart = ProfileChartTest;

// 12 m of a climb and a descent, with a model that covers the first 8 m and predicts 0.5 deg more pitch.
std::vector<TerrainProfileSample> climb() {
  std::vector<TerrainProfileSample> samples;
  for (int k = 0; k <= 120; ++k) {
    TerrainProfileSample s;
    s.distance_m = 0.1 * k;
    s.pitch_deg = -8.0 * std::sin(s.distance_m / 2.0);
    s.roll_deg = 3.0 * std::cos(s.distance_m / 1.5);
    if (s.distance_m < 8.0) {
      s.model_pitch_deg = s.pitch_deg + 0.5;
      s.model_roll_deg = s.roll_deg - 0.3;
    }
    samples.push_back(s);
  }
  return samples;
}

// Pixels within 40 per channel of `color` (the antialiased core of a 2 px line).
int countNear(const QImage& image, const QColor& color) {
  int n = 0;
  for (int y = 0; y < image.height(); ++y)
    for (int x = 0; x < image.width(); ++x) {
      const QColor c = image.pixelColor(x, y);
      if (std::abs(c.red() - color.red()) <= 40 && std::abs(c.green() - color.green()) <= 40 &&
          std::abs(c.blue() - color.blue()) <= 40)
        ++n;
    }
  return n;
}

const QColor kMagenta(220, 0, 180);
const QColor kTeal(0, 150, 140);

QImage load(const fs::path& png) { return QImage(QString::fromStdString(png.string())); }

TEST_F(ProfileChartTest, SavedImageShowsTheSeriesInItsColour) {
  ProfileChart chart;
  chart.setProfiles({ProfileSeries{"run", climb(), false, kMagenta}});
  const fs::path png = outputDir() / "profile_chart_magenta.png";
  const Status saved = chart.saveImage(png, QSize(800, 600));
  ASSERT_TRUE(saved) << saved.message();
  const QImage image = load(png);
  ASSERT_FALSE(image.isNull()) << png;
  EXPECT_EQ(image.size(), QSize(800, 600));
  // Measured and model lines in both charts, ~700 px long and 2 px wide each: well above 0.2 % of the picture.
  const int total = image.width() * image.height();
  const int magenta = countNear(image, kMagenta);
  EXPECT_GT(magenta, total / 500) << magenta << " of " << total;
  EXPECT_LT(magenta, total / 10) << magenta << " of " << total;

  // The same profile in another colour: no magenta at all (the colour came from the series).
  chart.setProfiles({ProfileSeries{"run", climb(), false, kTeal}});
  const fs::path teal_png = outputDir() / "profile_chart_teal.png";
  ASSERT_TRUE(chart.saveImage(teal_png, QSize(800, 600)));
  const QImage teal = load(teal_png);
  EXPECT_EQ(countNear(teal, kMagenta), 0);
  EXPECT_GT(countNear(teal, kTeal), total / 500);
}

TEST_F(ProfileChartTest, SeriesWithoutColourGetDistinctPaletteColours) {
  ProfileChart chart;
  std::vector<TerrainProfileSample> other = climb();
  for (TerrainProfileSample& s : other) s.pitch_deg += 2.0;
  chart.setProfiles({ProfileSeries{"a", climb(), false, {}}, ProfileSeries{"b", other, true, {}}});
  const fs::path png = outputDir() / "profile_chart_palette.png";
  ASSERT_TRUE(chart.saveImage(png, QSize(640, 480)));
  const QImage image = load(png);
  // The palette's first two colours (profile_chart.cpp): blue and vermillion.
  const int total = image.width() * image.height();
  EXPECT_GT(countNear(image, QColor(0x00, 0x72, 0xB2)), total / 1000);
  EXPECT_GT(countNear(image, QColor(0xD5, 0x5E, 0x00)), total / 1000);
}

TEST_F(ProfileChartTest, SavingLeavesTheWidgetOnScreenAlone) {
  ProfileChart chart;
  chart.resize(300, 200);
  chart.show();
  chart.setProfiles({ProfileSeries{"run", climb(), false, kMagenta}});
  QApplication::processEvents();
  ASSERT_TRUE(chart.saveImage(outputDir() / "profile_chart_large.png", QSize(1000, 700)));
  EXPECT_EQ(chart.size(), QSize(300, 200));
  EXPECT_EQ(load(outputDir() / "profile_chart_large.png").size(), QSize(1000, 700));
  EXPECT_EQ(chart.profiles().size(), 1u);
}

// Oracle: the chart built anew. A live profile grows and is redrawn in place (its series take the new points),
// one chart at a time: the picture is the one of a chart that was given the whole profile at once.
TEST_F(ProfileChartTest, GrowingProfileRedrawnInPlaceLooksLikeOneDrawnAnew) {
  const std::vector<TerrainProfileSample> all = climb();
  const std::vector<TerrainProfileSample> half(all.begin(), all.begin() + 60);  // 6 m: the model covers it all
  ProfileChart grown;
  grown.setProfiles({ProfileSeries{"run", half, false, kMagenta}});
  ASSERT_TRUE(grown.saveImage(outputDir() / "profile_chart_half.png", QSize(800, 600)));
  grown.setProfiles({ProfileSeries{"run", all, false, kMagenta}}, ProfileChart::Charts::Pitch);
  grown.setProfiles({ProfileSeries{"run", all, false, kMagenta}}, ProfileChart::Charts::Roll);
  ProfileChart fresh;
  fresh.setProfiles({ProfileSeries{"run", all, false, kMagenta}});
  ASSERT_TRUE(grown.saveImage(outputDir() / "profile_chart_grown.png", QSize(800, 600)));
  ASSERT_TRUE(fresh.saveImage(outputDir() / "profile_chart_fresh.png", QSize(800, 600)));
  const QImage a = load(outputDir() / "profile_chart_grown.png"), b = load(outputDir() / "profile_chart_fresh.png");
  const QImage h = load(outputDir() / "profile_chart_half.png");
  ASSERT_EQ(a.size(), b.size());
  int differ = 0, differ_half = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      differ += a.pixel(x, y) != b.pixel(x, y);
      differ_half += h.pixel(x, y) != b.pixel(x, y);
    }
  EXPECT_EQ(differ, 0) << "pixels unlike the chart drawn anew";
  EXPECT_GT(differ_half, 1000) << "the half profile looks different: the comparison can fail";
}

// Oracle: a laid-out chart is at rest, and its two plot areas share their left and right edges (a distance is at
// one x in both). The left edges were aligned by feedback from the laid-out plot areas; where a margin moved the
// x labels as well, that never settled: the charts laid themselves out again and again, ~20 ms a pass, for as
// long as the window was open (found by `--bench gui-latency` during a live run).
TEST_F(ProfileChartTest, ChartsComeToRestWithAlignedPlotAreas) {
  const auto settle = [] {
    for (int pass = 0; pass < 40; ++pass) {
      QCoreApplication::sendPostedEvents();
      QCoreApplication::processEvents();
    }
  };
  // Attitudes from hundredths of a degree to a hundred degrees, of either sign: y labels of different widths.
  struct Case {
    double pitch_scale, pitch_offset, roll_scale, roll_offset, length_m;
    QSize size;
  };
  const Case cases[] = {{0.8, 0.0, 2.5, -0.4, 9.4, QSize(900, 260)},
                        {8.0, 0.0, 3.0, 0.0, 12.0, QSize(800, 600)},
                        {0.05, 0.0, 25.0, -30.0, 140.0, QSize(900, 260)},
                        {12.0, 100.0, 0.2, 0.0, 3.0, QSize(400, 300)},
                        {1.5, -0.5, 1.5, 0.5, 57.3, QSize(1280, 320)},
                        // A live run's first trajectory: the robot has not moved yet.
                        {0.0, -7.7, 0.0, 3.2, 0.0, QSize(956, 320)}};
  for (const Case& c : cases) {
    std::vector<TerrainProfileSample> samples;
    for (int k = 0; k <= 300; ++k) {
      TerrainProfileSample s;
      s.distance_m = c.length_m * k / 300.0;
      s.pitch_deg = c.pitch_offset + c.pitch_scale * std::sin(s.distance_m / 2.0);
      s.roll_deg = c.roll_offset + c.roll_scale * std::cos(s.distance_m / 1.5);
      samples.push_back(s);
    }
    ProfileChart chart;
    chart.setAttribute(Qt::WA_DontShowOnScreen);
    chart.resize(c.size);
    chart.show();
    settle();
    // As a live view updates it: one chart per event-loop turn.
    chart.setProfiles({ProfileSeries{"EKF (live)", samples, false, kMagenta}}, ProfileChart::Charts::Pitch);
    QCoreApplication::processEvents();
    chart.setProfiles({ProfileSeries{"EKF (live)", samples, false, kMagenta}}, ProfileChart::Charts::Roll);
    settle();
    const QList<QtCharts::QChartView*> views = chart.findChildren<QtCharts::QChartView*>();
    ASSERT_EQ(views.size(), 2);
    int relayouts = 0;
    for (QtCharts::QChartView* view : views)
      QObject::connect(view->chart(), &QtCharts::QChart::plotAreaChanged, [&relayouts] { ++relayouts; });
    settle();
    const std::string where = "pitch x" + std::to_string(c.pitch_scale) + ", roll x" + std::to_string(c.roll_scale) +
                              ", " + std::to_string(c.size.width()) + " x " + std::to_string(c.size.height()) + " px";
    EXPECT_EQ(relayouts, 0) << where << ": the charts kept laying themselves out";
    const QRectF pitch = views[0]->chart()->plotArea(), roll = views[1]->chart()->plotArea();
    EXPECT_GT(pitch.width(), 0.5 * c.size.width()) << where;
    EXPECT_NEAR(pitch.left(), roll.left(), 1.0) << where;
    EXPECT_NEAR(pitch.right(), roll.right(), 1.0) << where;
  }
}

// One drawing of a ProfileChart: which charts, and the points of both charts' first lines right after it.
struct Drawing {
  ProfileChart::Charts which;
  int pitch, roll;
  bool operator==(const Drawing& o) const { return which == o.which && pitch == o.pitch && roll == o.roll; }
};

std::ostream& operator<<(std::ostream& os, const Drawing& d) {
  const char* names[] = {"Both", "Pitch", "Roll"};
  return os << names[static_cast<int>(d.which)] << " (pitch " << d.pitch << ", roll " << d.roll << " points)";
}

// Oracle: the charts' own series, and what the chart says it drew (drawn()). showProfiles draws the pitch chart
// at once and the roll chart on a later event-loop turn; a newer call drops a roll update still waiting. Every wait
// is for the event itself (the roll update done), bounded only against a chart that never draws.
TEST_F(ProfileChartTest, ShowProfilesDrawsRollOnALaterTurnAndANewerCallSupersedesIt) {
  ProfileChart chart;
  const QList<QtCharts::QChartView*> views = chart.findChildren<QtCharts::QChartView*>();
  ASSERT_EQ(views.size(), 2);
  const auto points = [&](int k) {  // of the chart's first line; -1 without lines
    const QList<QtCharts::QAbstractSeries*> lines = views[k]->chart()->series();
    return lines.isEmpty() ? -1 : static_cast<QtCharts::QLineSeries*>(lines.front())->count();
  };
  std::vector<Drawing> drawings;
  QObject::connect(&chart, &ProfileChart::drawn, [&](ProfileChart::Charts which) {
    drawings.push_back({which, points(0), points(1)});
  });
  const auto rollDone = [&] { return QTest::qWaitFor([&] { return !chart.updating(); }, 30'000); };
  using C = ProfileChart::Charts;

  const std::vector<TerrainProfileSample> samples = climb();
  const int n = static_cast<int>(samples.size());
  chart.showProfiles({ProfileSeries{"run", samples, false, kMagenta}});
  EXPECT_TRUE(chart.updating());
  EXPECT_EQ(points(0), n);
  EXPECT_EQ(points(1), -1) << "the roll chart was drawn in the same turn";
  EXPECT_EQ(chart.profiles().size(), 1u);
  ASSERT_TRUE(rollDone()) << "the roll chart was never drawn";
  EXPECT_EQ(points(1), n);
  EXPECT_EQ(drawings, (std::vector<Drawing>{{C::Pitch, n, -1}, {C::Roll, n, n}}));

  // A roll update superseded by setProfiles, then a third call whose roll update comes after the superseded
  // one's turn (single-shot timers of one interval fire in the order they were started): by the time it is
  // drawn, the superseded update has had its turn, and it must not have drawn anything.
  drawings.clear();
  chart.showProfiles({ProfileSeries{"run", {samples.begin(), samples.begin() + 10}, false, kMagenta}});
  chart.setProfiles({});
  EXPECT_FALSE(chart.updating());
  EXPECT_EQ(points(0), -1);
  EXPECT_EQ(points(1), -1);
  chart.showProfiles({ProfileSeries{"run", {samples.begin(), samples.begin() + 20}, false, kMagenta}});
  ASSERT_TRUE(rollDone()) << "the roll chart was never drawn";
  EXPECT_EQ(points(1), 20);
  EXPECT_EQ(drawings,
            (std::vector<Drawing>{{C::Pitch, 10, n}, {C::Both, -1, -1}, {C::Pitch, 20, -1}, {C::Roll, 20, 20}}))
      << "a superseded roll update was drawn";
}

// Oracle: the pixels on the screen (the X server's, not a fresh render of the widget). The chart views draw
// only when told (a scene update of Qt Charts forced a whole-window repaint in its own event, ~20 ms a chart
// under software rendering): new profiles must still reach the screen, in both charts.
TEST_F(ProfileChartTest, NewProfilesReachTheScreen) {
  ProfileChart chart;
  chart.resize(800, 500);
  chart.show();
  ASSERT_TRUE(QTest::qWaitForWindowExposed(&chart, 10'000));
  const auto onScreen = [&] {
    for (int pass = 0; pass < 20; ++pass) {
      QApplication::processEvents();
      QTest::qWait(5);
    }
    return QGuiApplication::primaryScreen()->grabWindow(chart.winId()).toImage();
  };
  const auto halves = [&](const QImage& image, const QColor& color) {  // pixels of `color` in the top, bottom half
    const QImage top = image.copy(0, 0, image.width(), image.height() / 2);
    const QImage bottom = image.copy(0, image.height() / 2, image.width(), image.height() - image.height() / 2);
    return std::pair{countNear(top, color), countNear(bottom, color)};
  };
  chart.showProfiles({ProfileSeries{"run", climb(), false, kMagenta}});
  const QImage first = onScreen();
  ASSERT_FALSE(chart.updating());
  const auto [magenta_top, magenta_bottom] = halves(first, kMagenta);
  EXPECT_GT(magenta_top, 200) << "the pitch line is not on the screen";
  EXPECT_GT(magenta_bottom, 200) << "the roll line is not on the screen";

  chart.showProfiles({ProfileSeries{"run", climb(), false, kTeal}});
  const QImage second = onScreen();
  const auto [teal_top, teal_bottom] = halves(second, kTeal);
  const auto [old_top, old_bottom] = halves(second, kMagenta);
  EXPECT_GT(teal_top, 200) << "the new pitch line did not reach the screen";
  EXPECT_GT(teal_bottom, 200) << "the new roll line did not reach the screen";
  EXPECT_LT(old_top + old_bottom, 20) << "the old lines are still on the screen";

  // The whole picture, axes and labels too, is what the widget draws now: a profile twice as long (new ticks
  // and labels on the distance axes) shown as a live view shows it.
  std::vector<TerrainProfileSample> longer = climb();
  for (TerrainProfileSample s : climb()) {
    s.distance_m += 12.1;
    longer.push_back(s);
  }
  chart.showProfiles({ProfileSeries{"run", longer, false, kTeal}});
  const QImage screen = onScreen().convertToFormat(QImage::Format_RGB32);
  const QImage drawn = chart.grab().toImage().convertToFormat(QImage::Format_RGB32);
  ASSERT_EQ(screen.size(), drawn.size());
  int differ = 0;
  for (int y = 0; y < screen.height(); ++y)
    for (int x = 0; x < screen.width(); ++x) differ += screen.pixel(x, y) != drawn.pixel(x, y);
  if (differ > 0) {
    screen.save(QString::fromStdString((outputDir() / "profile_chart_screen.png").string()));
    drawn.save(QString::fromStdString((outputDir() / "profile_chart_drawn.png").string()));
  }
  EXPECT_EQ(differ, 0) << "pixels on the screen unlike the widget's own drawing (profile_chart_screen.png, "
                          "profile_chart_drawn.png)";
}

TEST_F(ProfileChartTest, EmptyChartRenders) {
  ProfileChart chart;
  const fs::path png = outputDir() / "profile_chart_empty.png";
  ASSERT_TRUE(chart.saveImage(png, QSize(400, 300)));
  EXPECT_EQ(load(png).size(), QSize(400, 300));
}

TEST_F(ProfileChartTest, SavingIntoAMissingDirectoryFailsAndNamesThePath) {
  ProfileChart chart;
  chart.setProfiles({ProfileSeries{"run", climb(), false, kMagenta}});
  const fs::path png = outputDir() / "no-such-dir" / "chart.png";
  const Status saved = chart.saveImage(png, QSize(400, 300));
  ASSERT_FALSE(saved);
  EXPECT_NE(saved.message().find(png.string()), std::string::npos) << saved.message();
  EXPECT_FALSE(fs::exists(png));
  EXPECT_THROW((void)chart.saveImage(outputDir() / "chart.png", QSize(0, 300)), std::invalid_argument);
}

TEST_F(GoldenProfileChart, ClimbWithAModelGapAndAReferenceRun) {
  ProfileChart chart;
  std::vector<TerrainProfileSample> reference = climb();
  for (TerrainProfileSample& s : reference) {
    s.pitch_deg *= 0.8;
    s.roll_deg += 1.0;
    s.model_pitch_deg.reset();
    s.model_roll_deg.reset();
  }
  chart.setProfiles({ProfileSeries{"TILAM", climb(), false, QColor(0x00, 0x72, 0xB2)},
                     ProfileSeries{"ground truth", reference, true, QColor(0x33, 0x33, 0x33)}});
  const fs::path png = outputDir() / "profile_chart.png";
  ASSERT_TRUE(chart.saveImage(png, QSize(800, 600)));
  EXPECT_TRUE(golden::matchesGolden(png, "profile_chart"));
}

}  // namespace
}  // namespace tilam::widgets
