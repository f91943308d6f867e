#include "tilam/widgets/profile_chart.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include <QBuffer>
#include <QByteArray>
#include <QCoreApplication>
#include <QEvent>
#include <QFontMetricsF>
#include <QGraphicsLayout>
#include <QImage>
#include <QPainter>
#include <QPen>
#include <QTimer>
#include <QVBoxLayout>
#include <QtCharts/QChart>
#include <QtCharts/QChartView>
#include <QtCharts/QLegend>
#include <QtCharts/QLegendMarker>
#include <QtCharts/QLineSeries>
#include <QtCharts/QValueAxis>

#include "tilam/io/atomic_file.h"

namespace tilam::widgets {

namespace {

using QtCharts::QChart;
using QtCharts::QChartView;
using QtCharts::QLineSeries;
using QtCharts::QValueAxis;

constexpr double kPenWidthPx = 2.0;
// Colour-blind-safe and distinct on white (Okabe & Ito's palette), for series without a colour.
constexpr std::array<QRgb, 7> kPalette = {0x0072B2, 0xD55E00, 0x009E73, 0xCC79A7, 0xE69F00, 0x56B4E9, 0x000000};

// Lowest and highest value seen, for an axis range.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
};

// How long after the pitch chart showProfiles updates the roll chart.
constexpr int kRollAfter_ms = 60;

// Outer padding of each chart; the left one grows to align the plot areas (ProfileChart::alignPlotAreas).
const QMargins kMargins(4, 4, 8, 4);

QValueAxis* makeAxis(const QString& title) {
  auto* axis = new QValueAxis;
  axis->setTitleText(title);
  axis->setTickType(QValueAxis::TicksDynamic);
  axis->setTickAnchor(0.0);
  return axis;
}

// A chart with one x (distance) and one y axis, white, with tight margins.
QChart* makeChart(const QString& y_title, bool x_title) {
  auto* chart = new QChart;
  chart->setBackgroundRoundness(0.0);
  chart->setMargins(kMargins);
  chart->layout()->setContentsMargins(0, 0, 0, 0);
  chart->addAxis(makeAxis(x_title ? QStringLiteral("distance along the path [m]") : QString()), Qt::AlignBottom);
  chart->addAxis(makeAxis(y_title), Qt::AlignLeft);
  return chart;
}

QValueAxis* xAxis(QChart* chart) { return static_cast<QValueAxis*>(chart->axes(Qt::Horizontal).front()); }
QValueAxis* yAxis(QChart* chart) { return static_cast<QValueAxis*>(chart->axes(Qt::Vertical).front()); }

// Adds `series` to `chart` on its axes; `in_legend` false hides its legend entry (continuations of a line).
void addSeries(QChart* chart, QLineSeries* series, bool in_legend) {
  chart->addSeries(series);
  series->attachAxis(xAxis(chart));
  series->attachAxis(yAxis(chart));
  if (!in_legend)
    for (auto* marker : chart->legend()->markers(series)) marker->setVisible(false);
}

QLineSeries* makeLine(const QString& name, const QColor& color, Qt::PenStyle style) {
  auto* series = new QLineSeries;
  series->setName(name);
  QPen pen(color);
  pen.setWidthF(kPenWidthPx);
  pen.setStyle(style);
  series->setPen(pen);
  return series;
}

// 1, 2 or 5 times a power of ten, about span / 6: five to eight labelled ticks.
double niceStep(double span) {
  const double raw = span / 4.0;  // about 4 ticks: more crowd a docked chart, and Qt elides the labels
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double normalised = raw / magnitude;
  return magnitude * (normalised <= 1.0 ? 1.0 : normalised <= 2.0 ? 2.0 : normalised <= 5.0 ? 5.0 : 10.0);
}

// [lo, hi] with ticks every niceStep, anchored at 0, labelled with as many decimals as the step needs.
void setAxisRange(QValueAxis* axis, double lo, double hi) {
  const double step = niceStep(hi - lo);
  // Each call lays the ticks out at once: with the old interval over a much wider new range (a live profile
  // growing from a few centimetres to metres) that was 30,000 ticks and 9 s. One tick over either range first.
  axis->setTickInterval(std::max(hi - lo, axis->max() - axis->min()));
  axis->setRange(lo, hi);
  axis->setTickInterval(step);
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  axis->setLabelFormat(QStringLiteral("%.") + QString::number(decimals) + QStringLiteral("f"));
}

// The y range: the data with a little room, never thinner than 1 deg (a flat run is not a line on the frame),
// out to whole ticks.
void fitY(QValueAxis* axis, const Range& range) {
  double lo = range.empty() ? -1.0 : range.lo;
  double hi = range.empty() ? 1.0 : range.hi;
  const double pad = std::max(0.05 * (hi - lo), 0.5 * std::max(0.0, 1.0 - (hi - lo)));
  lo -= pad;
  hi += pad;
  const double step = niceStep(hi - lo);
  setAxisRange(axis, std::floor(lo / step) * step, std::ceil(hi / step) * step);
}

// The widest tick label of `chart`'s y axis, in its labels' font. Qt Charts lays a label out as rich text, whose
// width differs from the text's advance by the same amount in both charts.
double yLabelWidth(QChart* chart) {
  const QValueAxis* axis = yAxis(chart);
  const QFontMetricsF metrics(axis->labelsFont());
  const QByteArray format = axis->labelFormat().toLatin1();
  const double step = axis->tickInterval();
  const double first = std::ceil(axis->min() / step - 1e-9);  // in steps: ticks are anchored at 0
  const double last = std::floor(axis->max() / step + 1e-9);
  double widest = 0.0;
  for (double k = first; k <= last; k += 1.0)
    widest = std::max(widest, metrics.horizontalAdvance(QString::asprintf(format.constData(), k * step)));
  return widest;
}

}  // namespace

struct ProfileChart::Impl {
  std::vector<ProfileSeries> profiles;
  std::uint64_t updates = 0;  // setProfiles calls: a pending roll update of showProfiles is dropped when older
  bool roll_pending = false;
  QChart* pitch = nullptr;  // owned by their views
  QChart* roll = nullptr;
  std::vector<QChartView*> views;  // pitch, roll
};

ProfileChart::ProfileChart(QWidget* parent) : QWidget(parent), impl_(std::make_unique<Impl>()) {
  impl_->pitch = makeChart(QStringLiteral("pitch [deg, + down]"), false);
  impl_->roll = makeChart(QStringLiteral("roll [deg, + left up]"), true);
  impl_->pitch->legend()->setAlignment(Qt::AlignTop);
  // Rectangle markers: Qt 5.15 sizes the legend's labels for rectangles, and with MarkerShapeFromSeries it
  // elides them to one letter. The dashes of the model lines show in the plot.
  impl_->pitch->legend()->setMarkerShape(QtCharts::QLegend::MarkerShapeRectangle);
  impl_->roll->legend()->hide();
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(0);
  // The pitch chart carries the legend: a little taller, so that both plot areas are about the same height.
  for (auto [chart, stretch] : {std::pair{impl_->pitch, 6}, std::pair{impl_->roll, 5}}) {
    auto* view = new QChartView(chart, this);
    view->setRenderHint(QPainter::Antialiasing);
    // Drawn when setProfiles says so (and when shown, resized or uncovered): a scene update of Qt Charts repaints
    // the whole window inside its own event (QGraphicsView dispatches the window's pending update request), and
    // with the 3D view's GL widget in the window that is ~20 ms a chart under software rendering, held together
    // with whatever else that pass of the event loop delivers.
    view->setViewportUpdateMode(QGraphicsView::NoViewportUpdate);
    layout->addWidget(view, stretch);
    impl_->views.push_back(view);
    // A chart lays itself (and its legend) out in a posted event after a change; the view draws after that.
    chart->installEventFilter(this);
    chart->legend()->installEventFilter(this);
  }
  setProfiles({});
}

ProfileChart::~ProfileChart() = default;

bool ProfileChart::eventFilter(QObject* watched, QEvent* event) {
  if (event->type() == QEvent::LayoutRequest) {
    // Before the layout runs: the update is posted for the next pass of the event loop, after it.
    for (QChartView* view : impl_->views)
      if (watched == view->chart() || watched == view->chart()->legend()) view->viewport()->update();
  }
  return QWidget::eventFilter(watched, event);
}

const std::vector<ProfileSeries>& ProfileChart::profiles() const { return impl_->profiles; }

void ProfileChart::showProfiles(const std::vector<ProfileSeries>& profiles) {
  setProfiles(profiles, Charts::Pitch);
  impl_->roll_pending = true;
  // The roll chart once the pitch chart is laid out, has updated its scene and is painted: Qt Charts spreads
  // that over two or three passes of the event loop (each pass delivers the events posted before it, with no
  // input or timer in between), and a roll update due sooner joined them in one ~60 ms stall.
  QTimer::singleShot(kRollAfter_ms, this, [this, profiles, update = impl_->updates] {
    if (impl_->updates != update) return;  // superseded
    setProfiles(profiles, Charts::Roll);
  });
}

bool ProfileChart::updating() const { return impl_->roll_pending; }

void ProfileChart::setProfiles(const std::vector<ProfileSeries>& profiles, Charts which) {
  ++impl_->updates;
  impl_->roll_pending = false;
  impl_->profiles = profiles;
  QChart* charts[] = {impl_->pitch, impl_->roll};
  const auto skip = [which](int q) { return (q == 0 && which == Charts::Roll) || (q == 1 && which == Charts::Pitch); };

  // The lines of each chart: per profile its measured line, then one line per stretch the model covered
  // (the first of those carries the legend entry).
  struct Line {
    QString name;
    QColor color;
    Qt::PenStyle style;
    bool in_legend;
    QVector<QPointF> points;
  };
  std::vector<Line> lines[2];
  Range x, y[2];
  for (std::size_t k = 0; k < profiles.size(); ++k) {
    const ProfileSeries& profile = profiles[k];
    const QColor color = profile.color.isValid() ? profile.color : QColor(kPalette[k % kPalette.size()]);
    const Qt::PenStyle measured_style = profile.dashed ? Qt::DashLine : Qt::SolidLine;
    const Qt::PenStyle model_style = profile.dashed ? Qt::DotLine : Qt::DashLine;
    const QString model_name = profile.name + QStringLiteral(" (model)");
    for (int q = 0; q < 2; ++q) {
      const auto measured = [q](const TerrainProfileSample& s) { return q == 0 ? s.pitch_deg : s.roll_deg; };
      const auto model = [q](const TerrainProfileSample& s) { return q == 0 ? s.model_pitch_deg : s.model_roll_deg; };
      Line& line = lines[q].emplace_back(Line{profile.name, color, measured_style, true, {}});
      line.points.reserve(static_cast<int>(profile.samples.size()));
      for (const TerrainProfileSample& s : profile.samples) {
        line.points.append(QPointF(s.distance_m, measured(s)));
        x.add(s.distance_m);
        y[q].add(measured(s));
      }
      bool in_stretch = false, first_stretch = true;
      for (const TerrainProfileSample& s : profile.samples) {
        const std::optional<double> value = model(s);
        if (!value) {
          in_stretch = false;
          continue;
        }
        if (!in_stretch) {
          lines[q].push_back(Line{model_name, color, model_style, first_stretch, {}});
          first_stretch = false;
        }
        in_stretch = true;
        lines[q].back().points.append(QPointF(s.distance_m, *value));
        y[q].add(*value);
      }
    }
  }

  for (int q = 0; q < 2; ++q) {
    if (skip(q)) continue;
    // The same lines as shown (a live profile growing): new points in place. Taking the series down and
    // making new ones rebuilt the legend and re-laid the chart (~30 ms a chart under software rendering).
    const QList<QtCharts::QAbstractSeries*> shown = charts[q]->series();
    bool same = shown.size() == static_cast<int>(lines[q].size());
    for (int i = 0; same && i < shown.size(); ++i) {
      const auto* series = qobject_cast<const QLineSeries*>(shown[i]);
      const Line& line = lines[q][static_cast<std::size_t>(i)];
      same = series && series->name() == line.name && series->pen().color() == line.color &&
             series->pen().style() == line.style;
    }
    if (same) {
      for (int i = 0; i < shown.size(); ++i)
        static_cast<QLineSeries*>(shown[i])->replace(lines[q][static_cast<std::size_t>(i)].points);
      continue;
    }
    charts[q]->removeAllSeries();
    for (const Line& line : lines[q]) {
      QLineSeries* series = makeLine(line.name, line.color, line.style);
      series->replace(line.points);  // all at once: appending point by point updated the scene per point
      addSeries(charts[q], series, line.in_legend);
    }
  }

  // Distance exactly over the data (from 0 for a run from its start), ticks at round distances; 1 m for a robot
  // that has not moved yet.
  const double x_lo = x.empty() ? 0.0 : std::min(0.0, x.lo);
  const double x_hi = x.empty() || x.hi - x_lo < 1e-3 ? x_lo + 1.0 : x.hi;
  for (int q = 0; q < 2; ++q) {
    if (skip(q)) continue;
    setAxisRange(xAxis(charts[q]), x_lo, x_hi);
    fitY(yAxis(charts[q]), y[q]);
  }
  alignPlotAreas();
  for (int q = 0; q < static_cast<int>(impl_->views.size()); ++q)
    if (!skip(q)) impl_->views[static_cast<std::size_t>(q)]->viewport()->update();  // with the window's next paint
  emit drawn(which);
}

void ProfileChart::alignPlotAreas() {
  // Each chart places its plot area after its y labels, which differ in width between the charts: the chart with
  // the narrower labels gets the difference as extra left margin. From the labels, not from the laid-out plot
  // areas: a margin also moves the x labels, which can move the plot area again, and feedback from it never
  // settled (the charts laid themselves out again and again, ~20 ms a pass).
  QChart* charts[] = {impl_->pitch, impl_->roll};
  const double widths[] = {yLabelWidth(charts[0]), yLabelWidth(charts[1])};
  const double widest = std::max(widths[0], widths[1]);
  for (int k = 0; k < 2; ++k) {
    QMargins margins = kMargins;
    margins.setLeft(kMargins.left() + static_cast<int>(std::lround(widest - widths[k])));
    if (margins != charts[k]->margins()) charts[k]->setMargins(margins);
  }
}

Status ProfileChart::saveImage(const std::filesystem::path& png, QSize size) const {
  if (size.isEmpty())
    throw std::invalid_argument("ProfileChart::saveImage: empty size " + std::to_string(size.width()) + " x " +
                                std::to_string(size.height()));
  // A copy off screen: the widget on screen keeps its size.
  ProfileChart offscreen;
  offscreen.setProfiles(impl_->profiles);
  offscreen.setAttribute(Qt::WA_DontShowOnScreen);
  offscreen.resize(size);
  offscreen.show();
  // Layout, and the posted relayouts of the charts' items.
  for (int pass = 0; pass < 3; ++pass) QCoreApplication::sendPostedEvents();

  QImage image(size, QImage::Format_RGB32);
  image.fill(Qt::white);
  offscreen.render(&image);

  QByteArray bytes;
  QBuffer buffer(&bytes);
  if (!buffer.open(QIODevice::WriteOnly) || !image.save(&buffer, "PNG"))
    return Error(png.string() + ": cannot encode the profile chart as PNG");
  return writeFileAtomically(png, std::string_view(bytes.constData(), static_cast<std::size_t>(bytes.size())));
}

}  // namespace tilam::widgets
