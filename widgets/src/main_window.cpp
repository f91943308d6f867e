#include "tilam/widgets/main_window.h"

#include <algorithm>

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGridLayout>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSpinBox>
#include <QStatusBar>
#include <QTime>
#include <QToolBar>
#include <QTreeWidget>
#include <QUrl>
#include <QVBoxLayout>

#include "tilam/core/pipeline/report.h"
#include "tilam/core/pipeline/terrain_profile.h"
#include "tilam/io/atomic_file.h"
#include "tilam/io/cloud_readers.h"
#include "tilam/io/results_store.h"
#include "tilam/io/terrain_export.h"
#include "tilam/io/terrain_store.h"
#include "tilam/io/trajectory_export.h"
#include "tilam/widgets/parameters_panel.h"
#include "tilam/widgets/profile_chart.h"
#include "tilam/widgets/scene_view.h"
#include "tilam/widgets/task_runner.h"

namespace tilam::widgets {
namespace {

constexpr int kMaxRecent = 8;
constexpr LocalizationMethod kMethods[] = {LocalizationMethod::Tilam, LocalizationMethod::IcpSlam,
                                           LocalizationMethod::Odometry};

// What a tree item stands for.
enum ItemRole { kViewRole = Qt::UserRole, kScanRole, kMethodRole };

QString q(const std::string& s) { return QString::fromStdString(s); }

}  // namespace

MainWindow::MainWindow(QWidget* parent)
    : QMainWindow(parent), view_(new SceneView(this)), tasks_(new TaskRunner(this)) {
  setWindowTitle(tr("TILAM Inspector"));
  setCentralWidget(view_);
  setAcceptDrops(true);
  buildDocks();
  buildMenus();

  progress_ = new QProgressBar;
  progress_->setRange(0, 1000);
  progress_->setMaximumWidth(260);
  progress_->hide();
  cancel_ = new QPushButton(tr("Cancel"));
  cancel_->hide();
  pick_label_ = new QLabel;
  statusBar()->addPermanentWidget(pick_label_);
  statusBar()->addPermanentWidget(progress_);
  statusBar()->addPermanentWidget(cancel_);
  connect(cancel_, &QPushButton::clicked, tasks_, &TaskRunner::cancel);
  connect(tasks_, &TaskRunner::started, this, [this](const QString& title) {
    progress_->setValue(0);
    progress_->setFormat(title + QStringLiteral(" %p%"));
    progress_->show();
    cancel_->show();
    parameters_->setRunEnabled(false);
    refreshMergeButtons();
    log(title + QStringLiteral("…"));
  });
  connect(tasks_, &TaskRunner::progressed, this, [this](double fraction, const QString& step) {
    progress_->setValue(static_cast<int>(1000.0 * fraction));
    statusBar()->showMessage(step);
  });
  connect(tasks_, &TaskRunner::finished, this, [this](const QString& title, bool cancelled) {
    progress_->hide();
    cancel_->hide();
    parameters_->setRunEnabled(true);
    refreshMergeButtons();
    if (cancelled) log(title + tr(": cancelled"));
    statusBar()->showMessage(cancelled ? tr("%1: cancelled").arg(title) : tr("%1: done").arg(title), 5000);
    emit taskFinished(title, cancelled);
  });
  connect(view_, &SceneView::pointPicked, this, [this](double x, double y, double z) {
    pick_label_->setText(tr("picked x %1  y %2  z %3 m").arg(x, 0, 'f', 3).arg(y, 0, 'f', 3).arg(z, 0, 'f', 3));
  });
  connect(view_, &SceneView::distanceMeasured, this, [this](double d) {
    log(tr("distance: %1 m").arg(d, 0, 'f', 3));
    statusBar()->showMessage(tr("distance %1 m").arg(d, 0, 'f', 3));
  });

  QSettings settings;
  restoreGeometry(settings.value(QStringLiteral("window/geometry")).toByteArray());
  restoreState(settings.value(QStringLiteral("window/state")).toByteArray());
  rebuildRecentMenu();
  refreshMergeButtons();
  statusBar()->showMessage(tr("Open a session directory or a cloud file (File ▸ Open, or drop it here)"));
}

MainWindow::~MainWindow() = default;

void MainWindow::buildDocks() {
  const auto dock = [this](const QString& title, const QString& name, QWidget* content, Qt::DockWidgetArea area) {
    auto* d = new QDockWidget(title, this);
    d->setObjectName(name);
    d->setWidget(content);
    addDockWidget(area, d);
    return d;
  };
  tree_ = new QTreeWidget;
  tree_->setHeaderHidden(true);
  connect(tree_, &QTreeWidget::itemActivated, this, [this](QTreeWidgetItem* item) {
    if (!item->data(0, kViewRole).isValid()) return;
    const auto view = static_cast<ViewKind>(item->data(0, kViewRole).toInt());
    if (item->data(0, kMethodRole).isValid())
      method_box_->setCurrentIndex(method_box_->findData(item->data(0, kMethodRole)));
    if (view == ViewKind::Map && item->data(0, kScanRole).toInt() == -2) {
      showInteractiveMap();
      return;
    }
    showView(view, item->data(0, kScanRole).isValid() ? item->data(0, kScanRole).toInt() : -1);
  });
  connect(tree_, &QTreeWidget::itemClicked, tree_, &QTreeWidget::itemActivated);
  QDockWidget* tree_dock = dock(tr("Session"), QStringLiteral("session"), tree_, Qt::LeftDockWidgetArea);

  layers_ = new QListWidget;
  connect(layers_, &QListWidget::itemChanged, this, [this](QListWidgetItem* item) {
    view_->setLayerVisible(item->text().toStdString(), item->checkState() == Qt::Checked);
  });
  QDockWidget* layer_dock = dock(tr("Layers"), QStringLiteral("layers"), layers_, Qt::LeftDockWidgetArea);
  splitDockWidget(tree_dock, layer_dock, Qt::Vertical);

  parameters_ = new ParametersPanel;
  connect(parameters_, &ParametersPanel::rerunRequested, this, &MainWindow::rerun);
  QDockWidget* parameters_dock =
      dock(tr("Parameters"), QStringLiteral("parameters"), parameters_, Qt::RightDockWidgetArea);

  auto* merge = new QWidget;
  auto* grid = new QGridLayout(merge);
  merge_next_ = new QPushButton(tr("Next scan into the map"));
  merge_next_->setToolTip(tr("ICP of the smallest unmerged scan against the interactive map (Ctrl+M)"));
  merge_source_ = new QSpinBox;
  merge_target_ = new QSpinBox;
  merge_target_->setMinimum(-1);
  merge_target_->setSpecialValueText(tr("map"));
  merge_pair_ = new QPushButton(tr("Merge scan into target"));
  accept_ = new QPushButton(tr("Accept"));
  reject_ = new QPushButton(tr("Reject"));
  undo_ = new QPushButton(tr("Undo last merge"));
  merge_quality_ = new QLabel(tr("No merge pending."));
  merge_quality_->setWordWrap(true);
  grid->addWidget(merge_next_, 0, 0, 1, 4);
  grid->addWidget(new QLabel(tr("Scan")), 1, 0);
  grid->addWidget(merge_source_, 1, 1);
  grid->addWidget(new QLabel(tr("into")), 1, 2);
  grid->addWidget(merge_target_, 1, 3);
  grid->addWidget(merge_pair_, 2, 0, 1, 4);
  grid->addWidget(merge_quality_, 3, 0, 1, 4);
  grid->addWidget(accept_, 4, 0, 1, 2);
  grid->addWidget(reject_, 4, 2, 1, 2);
  grid->addWidget(undo_, 5, 0, 1, 4);
  grid->setRowStretch(6, 1);
  connect(merge_next_, &QPushButton::clicked, this, &MainWindow::mergeNextScan);
  connect(merge_pair_, &QPushButton::clicked, this,
          [this] { mergeScans(merge_source_->value(), merge_target_->value()); });
  connect(accept_, &QPushButton::clicked, this, [this] { acceptMerge(false); });
  connect(reject_, &QPushButton::clicked, this, &MainWindow::rejectMerge);
  connect(undo_, &QPushButton::clicked, this, &MainWindow::undoMerge);
  QDockWidget* merge_dock = dock(tr("Merge"), QStringLiteral("merge"), merge, Qt::RightDockWidgetArea);
  splitDockWidget(parameters_dock, merge_dock, Qt::Vertical);

  profile_ = new ProfileChart;
  profile_->setMinimumHeight(320);
  QDockWidget* profile_dock =
      dock(tr("Pitch and roll along the path"), QStringLiteral("profile"), profile_, Qt::BottomDockWidgetArea);
  log_ = new QPlainTextEdit;
  log_->setReadOnly(true);
  log_->setMaximumBlockCount(2000);
  QDockWidget* log_dock = dock(tr("Log"), QStringLiteral("log"), log_, Qt::BottomDockWidgetArea);
  resizeDocks({profile_dock, log_dock}, {900, 300}, Qt::Horizontal);
  resizeDocks({profile_dock}, {260}, Qt::Vertical);

  auto* bar = addToolBar(tr("View"));
  bar->setObjectName(QStringLiteral("view-toolbar"));
  view_box_ = new QComboBox;
  for (ViewKind v :
       {ViewKind::Scan, ViewKind::Ground, ViewKind::Terrain, ViewKind::Trajectory, ViewKind::Merge, ViewKind::Map})
    view_box_->addItem(q(toString(v)), static_cast<int>(v));
  method_box_ = new QComboBox;
  for (LocalizationMethod m : kMethods) method_box_->addItem(q(toString(m)), static_cast<int>(m));
  color_box_ = new QComboBox;
  for (ColorMode c : {ColorMode::Class, ColorMode::Height, ColorMode::Intensity, ColorMode::ScanIndex})
    color_box_->addItem(q(toString(c)), static_cast<int>(c));
  point_size_ = new QDoubleSpinBox;
  point_size_->setRange(1.0, 10.0);
  point_size_->setValue(2.0);
  point_size_->setSuffix(tr(" px"));
  bar->addWidget(new QLabel(tr(" View ")));
  bar->addWidget(view_box_);
  bar->addWidget(new QLabel(tr(" Method ")));
  bar->addWidget(method_box_);
  bar->addWidget(new QLabel(tr(" Colour ")));
  bar->addWidget(color_box_);
  bar->addWidget(new QLabel(tr(" Points ")));
  bar->addWidget(point_size_);
  connect(view_box_, QOverload<int>::of(&QComboBox::activated), this,
          [this](int) { showView(static_cast<ViewKind>(view_box_->currentData().toInt()), current_.scan); });
  connect(method_box_, QOverload<int>::of(&QComboBox::activated), this,
          [this](int) { showView(current_.view, current_.scan); });
  connect(color_box_, QOverload<int>::of(&QComboBox::activated), this,
          [this](int) { view_->setCloudColorMode(currentColorMode()); });
  connect(point_size_, QOverload<double>::of(&QDoubleSpinBox::valueChanged), this,
          [this](double v) { view_->setPointSize(static_cast<float>(v)); });
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(
      tr("&Open Session…"), this, [this] { chooseAndOpen(true); }, QKeySequence::Open);
  file->addAction(
      tr("Open &Cloud File…"), this, [this] { chooseAndOpen(false); }, QKeySequence(tr("Ctrl+Shift+O")));
  recent_menu_ = file->addMenu(tr("Open &Recent"));
  file->addSeparator();
  QMenu* exports = file->addMenu(tr("&Export"));
  exports->addAction(
      tr("&Map (PCD, PLY, XYZ)…"), this, [this] { chooseAndExport(QStringLiteral("map")); },
      QKeySequence(tr("Ctrl+E")));
  exports->addAction(tr("&Trajectory (TUM, KITTI, CSV)…"), this,
                     [this] { chooseAndExport(QStringLiteral("trajectory")); });
  exports->addAction(tr("Terrain &model (JSON + PNG, TIFF)…"), this,
                     [this] { chooseAndExport(QStringLiteral("terrain")); });
  exports->addAction(tr("&Report (Markdown + PNG)…"), this, [this] { chooseAndExport(QStringLiteral("report")); });
  exports->addAction(
      tr("&Screenshot (PNG)…"), this, [this] { chooseAndExport(QStringLiteral("screenshot")); },
      QKeySequence(tr("Ctrl+Shift+S")));
  file->addSeparator();
  file->addAction(tr("&Quit"), qApp, &QApplication::closeAllWindows, QKeySequence::Quit);

  QMenu* view = menuBar()->addMenu(tr("&View"));
  int key = 1;
  for (ViewKind v :
       {ViewKind::Scan, ViewKind::Ground, ViewKind::Terrain, ViewKind::Trajectory, ViewKind::Merge, ViewKind::Map}) {
    view->addAction(
        tr("Show %1").arg(q(toString(v))), this, [this, v] { showView(v, current_.scan); },
        QKeySequence(QStringLiteral("Ctrl+%1").arg(key++)));
  }
  view->addSeparator();
  const std::pair<CameraPreset, const char*> presets[] = {{CameraPreset::Top, "Alt+T"},
                                                          {CameraPreset::Side, "Alt+S"},
                                                          {CameraPreset::ThreeQuarter, "Alt+V"},
                                                          {CameraPreset::FollowPath, "Alt+F"}};
  for (const auto& [preset, shortcut] : presets) {
    view->addAction(
        tr("Camera: %1").arg(q(toString(preset))), this, [this, p = preset] { view_->setCameraPreset(p); },
        QKeySequence(QString::fromLatin1(shortcut)));
  }
  QAction* measure = view->addAction(tr("&Measure distance"));
  measure->setCheckable(true);
  measure->setShortcut(QKeySequence(tr("Ctrl+D")));
  connect(measure, &QAction::toggled, this, [this](bool on) {
    view_->setMeasureMode(on);
    statusBar()->showMessage(on ? tr("Measure: click two points") : tr("Click a point to see its coordinates"));
  });

  QMenu* merge = menuBar()->addMenu(tr("&Merge"));
  merge->addAction(tr("&Next scan into the map"), this, &MainWindow::mergeNextScan, QKeySequence(tr("Ctrl+M")));
  merge->addAction(
      tr("&Accept"), this, [this] { acceptMerge(false); }, QKeySequence(tr("Ctrl+Return")));
  merge->addAction(tr("&Reject"), this, &MainWindow::rejectMerge, QKeySequence(tr("Ctrl+Backspace")));
  merge->addAction(tr("&Undo last merge"), this, &MainWindow::undoMerge, QKeySequence::Undo);
  merge->addAction(tr("Re-&run the methods"), this, &MainWindow::rerun, QKeySequence(tr("Ctrl+R")));
  merge->addAction(tr("&Cancel running work"), tasks_, &TaskRunner::cancel, QKeySequence(tr("Esc")));

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About"), this, [this] {
    QMessageBox::about(this, tr("About TILAM Inspector"),
                       tr("<b>TILAM Inspector %1</b><p>Terrain-inclination-aided localization and mapping: "
                          "review scans, ground split, terrain models, trajectories and ICP merges.</p>")
                           .arg(QApplication::applicationVersion()));
  });
}

bool MainWindow::startTask(const QString& title, std::function<std::function<void()>(const ProgressCallback&)> job) {
  if (tasks_->start(title, std::move(job))) return true;
  statusBar()->showMessage(tr("Busy: wait for the running work or cancel it (Esc)"));
  return false;
}

void MainWindow::openPath(const QString& path) {
  const PipelineSettings settings = parameters_->settings();
  startTask(tr("Opening %1").arg(QFileInfo(path).fileName()), [this, path, settings](const ProgressCallback& progress) {
    Result<InspectorDocument> doc = openDocument(path.toStdString(), settings.ground,
                                                 [&](double f, std::string_view s) { return progress(0.5 * f, s); });
    if (!doc)
      return std::function<void()>(
          [this, path, e = doc.message()] { taskFailed(tr("Cannot open %1").arg(path), q(e)); });
    auto shared = std::make_shared<const InspectorDocument>(std::move(*doc));
    MethodRuns runs;
    if (shared->isSession()) {
      int k = 0;
      for (LocalizationMethod m : kMethods) {
        PipelineSettings s = settings;
        s.method = m;
        const double base = 0.5 + k++ / 6.0;
        Result<std::shared_ptr<const PipelineResult>> r = runMethod(*shared, s, [&](double f, std::string_view step) {
          return progress(base + f / 6.0, std::string(toString(m)) + ": " + std::string(step));
        });
        if (!r)
          return std::function<void()>(
              [this, path, e = r.message()] { taskFailed(tr("Cannot process %1").arg(path), q(e)); });
        runs[m] = *r;
      }
    }
    return std::function<void()>([this, path, shared, runs] {
      document_ = shared;
      runs_ = runs;
      builder_.reset();
      pending_.reset();
      setWindowTitle(tr("TILAM Inspector — %1").arg(QFileInfo(path).fileName()));
      addRecent(path);
      rebuildTree();
      log(q(shared->description));
      for (const auto& [m, r] : runs_)
        log(tr("%1: %2 poses, map %3 points, %4 s")
                .arg(q(toString(m)))
                .arg(r->trajectory.size())
                .arg(r->map_W.size())
                .arg(r->total_s, 0, 'f', 2));
      merge_source_->setRange(0, static_cast<int>(shared->numScans()) - 1);
      merge_target_->setRange(-1, static_cast<int>(shared->numScans()) - 1);
      merge_target_->setValue(-1);
      merge_source_->setValue(std::min(1, static_cast<int>(shared->numScans()) - 1));
      showView(shared->isSession() ? ViewKind::Map : ViewKind::Ground, -1);
      emit documentOpened();
    });
  });
}

void MainWindow::rerun() {
  if (!document_ || !document_->isSession()) return;
  const PipelineSettings settings = parameters_->settings();
  if (Status s = settings.validate(); !s) return showError(tr("Invalid parameters"), q(s.message()));
  auto doc = document_;
  startTask(tr("Re-running the methods"), [this, doc, settings](const ProgressCallback& progress) {
    MethodRuns runs;
    int k = 0;
    for (LocalizationMethod m : kMethods) {
      PipelineSettings s = settings;
      s.method = m;
      const double base = k++ / 3.0;
      Result<std::shared_ptr<const PipelineResult>> r =
          runMethod(*doc, s, [&](double f, std::string_view step) { return progress(base + f / 3.0, step); });
      if (!r) return std::function<void()>([this, e = r.message()] { taskFailed(tr("Re-run failed"), q(e)); });
      runs[m] = *r;
    }
    return std::function<void()>([this, runs] {
      runs_ = runs;
      rebuildTree();
      showView(current_.view, current_.scan);
      log(tr("re-run done"));
    });
  });
}

const PipelineResult* MainWindow::run(LocalizationMethod method) const {
  auto it = runs_.find(method);
  return it == runs_.end() ? nullptr : it->second.get();
}

LocalizationMethod MainWindow::currentMethod() const {
  return static_cast<LocalizationMethod>(method_box_->currentData().toInt());
}

ColorMode MainWindow::currentColorMode() const { return static_cast<ColorMode>(color_box_->currentData().toInt()); }

void MainWindow::rebuildTree() {
  tree_->clear();
  if (!document_) return;
  const auto item = [](QTreeWidgetItem* parent, const QString& text, std::optional<ViewKind> view, int scan = -1,
                       std::optional<LocalizationMethod> method = std::nullopt) {
    auto* it = new QTreeWidgetItem(parent, QStringList(text));
    if (view) it->setData(0, kViewRole, static_cast<int>(*view));
    if (scan != -1) it->setData(0, kScanRole, scan);
    if (method) it->setData(0, kMethodRole, static_cast<int>(*method));
    return it;
  };
  auto* root = new QTreeWidgetItem(tree_, QStringList(QFileInfo(q(document_->path.string())).fileName()));
  auto* scans = item(root, tr("Scans (%1)").arg(document_->numScans()), std::nullopt);
  for (std::size_t i = 0; i < document_->numScans(); ++i) {
    const std::size_t points =
        document_->isSession() ? document_->session->scans[i].cloud_L.size() : document_->cloud.size();
    item(scans, tr("scan %1 — %2 points").arg(i).arg(points), ViewKind::Ground, static_cast<int>(i));
  }
  if (document_->isSession()) {
    auto* trajectories = item(root, tr("Trajectories"), ViewKind::Trajectory);
    for (const auto& [m, r] : runs_) item(trajectories, q(toString(m)), ViewKind::Trajectory, -1, m);
    if (const PipelineResult* tilam = run(LocalizationMethod::Tilam)) {
      auto* terrain = item(root, tr("Terrain models"), std::nullopt);
      for (const TerrainSnapshot& t : tilam->terrain_models)
        item(terrain, tr("scan %1 (%2)").arg(t.scan_index).arg(q(std::string(t.model().kind()))), ViewKind::Terrain,
             t.scan_index, LocalizationMethod::Tilam);
    }
    auto* maps = item(root, tr("Maps"), std::nullopt);
    for (const auto& [m, r] : runs_)
      item(maps, tr("%1 — %2 points").arg(q(toString(m))).arg(r->map_W.size()), ViewKind::Map, -1, m);
    item(maps, tr("interactive map"), ViewKind::Map, -2);
  } else {
    item(root, tr("Terrain model"), ViewKind::Terrain);
    item(root, tr("Cloud"), ViewKind::Map);
  }
  tree_->expandAll();
}

void MainWindow::showScenes(std::vector<Scene> scenes) {
  if (scenes.size() == 2)
    view_->setSplitScenes(std::move(scenes[0]), std::move(scenes[1]));
  else
    view_->setScene(std::move(scenes.front()));
  view_->setPointSize(static_cast<float>(point_size_->value()));
  refreshLayers();
}

void MainWindow::showView(ViewKind view, int scan) {
  if (!document_) return;
  ViewRequest request;
  request.view = view;
  request.scan = scan;
  request.method = currentMethod();
  view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(view)));
  showing_interactive_map_ = false;
  if (view == ViewKind::Merge) {
    // ICP: in the background, like any merge.
    const int source = scan >= 1 ? scan : -1;
    if (source < 0) return mergeNextScan();
    return mergeScans(source, -1);
  }
  Result<std::vector<Scene>> scenes = buildView(*document_, runs_, request, parameters_->settings());
  if (!scenes) return showError(tr("Cannot show the %1 view").arg(q(toString(view))), q(scenes.message()));
  current_ = request;
  showScenes(std::move(*scenes));
  refreshProfile(scan);
}

void MainWindow::refreshLayers() {
  const QSignalBlocker block(layers_);
  layers_->clear();
  std::vector<std::string> names;
  for (const Scene& s : view_->scenes()) {
    for (const auto& l : s.clouds) names.push_back(l.name);
    for (const auto& l : s.surfaces) names.push_back(l.name);
    for (const auto& l : s.polylines) names.push_back(l.name);
    for (const auto& l : s.markers) names.push_back(l.name);
  }
  for (const std::string& name : names) {
    if (!layers_->findItems(q(name), Qt::MatchExactly).isEmpty()) continue;
    auto* it = new QListWidgetItem(q(name), layers_);
    it->setFlags(it->flags() | Qt::ItemIsUserCheckable);
    it->setCheckState(view_->isLayerVisible(name) ? Qt::Checked : Qt::Unchecked);
  }
}

void MainWindow::refreshProfile(int scan) {
  std::vector<ProfileSeries> series;
  const PipelineResult* tilam = run(LocalizationMethod::Tilam);
  const TerrainSnapshot* snapshot = tilam ? terrainSnapshotAt(*tilam, scan) : nullptr;
  const TerrainModel* model = snapshot ? &snapshot->model() : nullptr;
  for (const auto& [m, r] : runs_) {
    ProfileSeries s;
    s.name = q(toString(m));
    s.samples = terrainProfile(r->trajectory, m == LocalizationMethod::Tilam ? model : nullptr);
    s.dashed = m != LocalizationMethod::Tilam;
    series.push_back(std::move(s));
  }
  if (document_ && document_->isSession() && !document_->session->ground_truth.empty()) {
    ProfileSeries truth;
    truth.name = tr("ground truth");
    truth.samples = terrainProfile(document_->session->ground_truth, nullptr);
    truth.dashed = true;
    truth.color = QColor(90, 90, 90);
    series.push_back(std::move(truth));
  }
  profile_->setProfiles(series);
}

void MainWindow::refreshMergeButtons() {
  const bool idle = !tasks_->busy();
  const bool session = document_ && document_->isSession() && document_->numScans() > 1;
  merge_next_->setEnabled(idle && session && !pending_);
  merge_pair_->setEnabled(idle && session && !pending_);
  accept_->setEnabled(idle && pending_.has_value());
  reject_->setEnabled(idle && pending_.has_value());
  undo_->setEnabled(idle && !pending_ && builder_ && builder_->undoDepth() > 0);
}

void MainWindow::mergeNextScan() {
  if (!document_ || !document_->isSession()) return showError(tr("Nothing to merge"), tr("Open a session first."));
  if (builder_ && !builder_->nextUnmergedScan())
    return showError(tr("Nothing to merge"), tr("Every scan is in the interactive map."));
  mergeScans(-1, -1);
}

void MainWindow::mergeScans(int source, int target) {
  if (!document_ || !document_->isSession()) return showError(tr("Nothing to merge"), tr("Open a session first."));
  if (pending_) return showError(tr("A merge is pending"), tr("Accept or reject the pending merge first."));
  const PipelineResult* tilam = run(LocalizationMethod::Tilam);
  if (!tilam) return showError(tr("Nothing to merge"), tr("The session has no TILAM run to start the map from."));
  const PipelineSettings settings = parameters_->settings();
  auto doc = document_;
  auto start_run = runs_.at(LocalizationMethod::Tilam);
  std::optional<MapBuilder> builder = builder_;
  startTask(
      tr("ICP merge"), [this, doc, start_run, builder, settings, source, target](const ProgressCallback& progress) {
        std::optional<MapBuilder> b = builder;
        if (!b) {
          // The interactive map starts as the TILAM run's first scan; every other scan at its pose before ICP.
          Result<MapBuilder> created = mapBuilderFromRun(doc->session, *start_run, 1, settings, progress);
          if (!created)
            return std::function<void()>([this, e = created.message()] { taskFailed(tr("Merge failed"), q(e)); });
          b = std::move(*created);
        }
        int from = source;
        if (from < 0) {
          const std::optional<int> next = b->nextUnmergedScan();
          if (!next)
            return std::function<void()>([this] { showError(tr("Nothing to merge"), tr("Every scan is merged.")); });
          from = *next;
        }
        Result<MergeProposal> proposal = b->propose(from, target, progress);
        if (!proposal)
          return std::function<void()>([this, e = proposal.message()] { taskFailed(tr("Merge failed"), q(e)); });
        return std::function<void()>([this, b, p = std::move(*proposal)] {
          builder_ = b;
          pending_ = p;
          const RegistrationResult& r = p.registration;
          merge_quality_->setText(tr("Scan %1 into %2: %3, %4 iterations, RMS %5 m, inliers %6 %, %7")
                                      .arg(p.source_scan)
                                      .arg(p.target_scan < 0 ? tr("the map") : tr("scan %1").arg(p.target_scan))
                                      .arg(r.converged ? tr("converged") : tr("not converged"))
                                      .arg(r.iterations)
                                      .arg(r.rms_m, 0, 'f', 3)
                                      .arg(100.0 * r.inlier_ratio, 0, 'f', 1)
                                      .arg(r.accepted ? tr("accepted by the quality gate")
                                                      : tr("rejected: %1").arg(q(r.rejection_reason))));
          log(merge_quality_->text());
          current_.view = ViewKind::Merge;
          current_.scan = p.source_scan;
          view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(ViewKind::Merge)));
          showScenes(mergeScenes(p));
          refreshMergeButtons();
        });
      });
}

void MainWindow::acceptMerge(bool force) {
  if (!pending_ || !builder_) return;
  if (!pending_->registration.accepted && !force) {
    const auto answer = QMessageBox::question(this, tr("Accept a rejected merge?"),
                                              tr("The quality gate rejected this registration (%1). Accept it anyway?")
                                                  .arg(q(pending_->registration.rejection_reason)));
    if (answer != QMessageBox::Yes) return;
    force = true;
  }
  // accept() re-deduplicates the map: in the background, so the GUI stays responsive on large maps.
  MapBuilder builder = *builder_;
  MergeProposal proposal = *pending_;
  startTask(tr("Accepting the merge"), [this, builder, proposal, force](const ProgressCallback&) mutable {
    Status s = builder.accept(proposal, force);
    return std::function<void()>([this, builder, s, scan = proposal.source_scan] {
      if (!s) return showError(tr("Cannot accept the merge"), q(s.message()));
      builder_ = builder;
      pending_.reset();
      merge_quality_->setText(tr("Scan %1 merged. %2 scans in the map.").arg(scan).arg(builder.mergedScans().size()));
      log(merge_quality_->text());
      showInteractiveMap();
    });
  });
}

void MainWindow::rejectMerge() {
  if (!pending_) return;
  log(tr("merge of scan %1 rejected").arg(pending_->source_scan));
  pending_.reset();
  merge_quality_->setText(tr("Merge rejected; the map is unchanged."));
  if (builder_) showInteractiveMap();
  refreshMergeButtons();
}

void MainWindow::undoMerge() {
  if (pending_ || !builder_ || tasks_->busy()) return;
  if (!builder_->undo()) return;
  merge_quality_->setText(tr("Last merge undone. %1 scans in the map.").arg(builder_->mergedScans().size()));
  log(merge_quality_->text());
  showInteractiveMap();
}

void MainWindow::showInteractiveMap() {
  if (!builder_) {
    if (document_ && document_->isSession()) log(tr("the interactive map starts with the first merge (Ctrl+M)"));
    return;
  }
  showing_interactive_map_ = true;
  current_.view = ViewKind::Map;
  view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(ViewKind::Map)));
  showScenes({interactiveMapScene(*builder_, currentColorMode())});
  refreshMergeButtons();
}

void MainWindow::exportMap(const QString& path) {
  PointCloud map;
  if (showing_interactive_map_ && builder_)
    map = builder_->map();
  else if (const PipelineResult* r = run(currentMethod()))
    map = r->map_W;
  else if (document_)
    map = document_->cloud;
  if (map.empty()) return showError(tr("Nothing to export"), tr("No map is open."));
  startTask(tr("Exporting the map"), [this, path, map = std::move(map)](const ProgressCallback&) {
    CloudWriteOptions options;
    options.label_field = LabelField::Ground;
    Status s = writePointCloud(path.toStdString(), map, options);
    return std::function<void()>([this, path, s, n = map.size()] {
      if (!s) return showError(tr("Export failed"), q(s.message()));
      log(tr("wrote %1 (%2 points)").arg(path).arg(n));
    });
  });
}

void MainWindow::exportTrajectory(const QString& path) {
  const PipelineResult* r = run(currentMethod());
  if (!r) return showError(tr("Nothing to export"), tr("No trajectory: open a session."));
  const std::optional<TrajectoryFormat> format = trajectoryFormatFromPath(path.toStdString());
  if (!format) return showError(tr("Export failed"), tr("%1: use .tum, .kitti or .csv").arg(path));
  startTask(tr("Exporting the trajectory"), [this, path, t = r->trajectory, f = *format](const ProgressCallback&) {
    Status s = writeTrajectory(path.toStdString(), t, f);
    return std::function<void()>([this, path, s] {
      if (!s) return showError(tr("Export failed"), q(s.message()));
      log(tr("wrote %1").arg(path));
    });
  });
}

void MainWindow::exportTerrain(const QString& path) {
  const PipelineResult* r = run(LocalizationMethod::Tilam);
  const TerrainSnapshot* at = r ? terrainSnapshotAt(*r, current_.scan) : nullptr;
  if (!at) return showError(tr("Nothing to export"), tr("No terrain model."));
  startTask(tr("Exporting the terrain model"), [this, path, snapshot = *at](const ProgressCallback&) {
    const std::filesystem::path json = path.toStdString();
    Status s = snapshot.surface ? writeTerrainModel(json, *snapshot.surface) : writeTerrainModel(json, *snapshot.paper);
    if (s && snapshot.surface) {
      std::filesystem::path tiff = json;
      s = writeTerrainHeightTiff(tiff.replace_extension(".tif"), *snapshot.surface);
    }
    return std::function<void()>([this, path, s] {
      if (!s) return showError(tr("Export failed"), q(s.message()));
      log(tr("wrote %1 with its images").arg(path));
    });
  });
}

void MainWindow::exportReport(const QString& path) {
  const PipelineResult* r = run(currentMethod());
  if (!r || !document_) return showError(tr("Nothing to export"), tr("No run: open a session."));
  // The plots are drawn here (widgets live on the GUI thread); the text and files are written in the background.
  std::filesystem::path md = path.toStdString();
  const std::filesystem::path stem = std::filesystem::path(md).replace_extension();
  const std::filesystem::path profile_png = stem.string() + "-profile.png";
  const std::filesystem::path view_png = stem.string() + "-view.png";
  if (Status s = profile_->saveImage(profile_png, QSize(1200, 700)); !s)
    return showError(tr("Export failed"), q(s.message()));
  if (Status s = view_->saveScreenshot(view_png); !s) return showError(tr("Export failed"), q(s.message()));
  auto doc = document_;
  std::shared_ptr<const PipelineResult> result = runs_.at(currentMethod());
  startTask(tr("Exporting the report"), [this, path, md, doc, result, profile_png, view_png](const ProgressCallback&) {
    std::string text = formatReportMarkdown(makeReport(*doc->session, *result));
    text += "\n## Figures\n\n![Pitch and roll along the path](" + profile_png.filename().string() + ")\n\n![View](" +
            view_png.filename().string() + ")\n";
    Status s = writeFileAtomically(md, text);
    return std::function<void()>([this, path, s] {
      if (!s) return showError(tr("Export failed"), q(s.message()));
      log(tr("wrote %1 and its figures").arg(path));
    });
  });
}

void MainWindow::chooseAndExport(const QString& what) {
  QSettings settings;
  const QString dir = settings.value(QStringLiteral("export/dir")).toString();
  QString filter;
  if (what == QLatin1String("map")) filter = tr("Point clouds (*.pcd *.ply *.xyz *.csv)");
  if (what == QLatin1String("trajectory")) filter = tr("Trajectories (*.tum *.kitti *.csv)");
  if (what == QLatin1String("terrain")) filter = tr("Terrain model (*.json)");
  if (what == QLatin1String("report")) filter = tr("Markdown (*.md)");
  if (what == QLatin1String("screenshot")) filter = tr("PNG image (*.png)");
  const QString path = QFileDialog::getSaveFileName(this, tr("Export %1").arg(what), dir, filter);
  if (path.isEmpty()) return;
  settings.setValue(QStringLiteral("export/dir"), QFileInfo(path).absolutePath());
  if (what == QLatin1String("map")) exportMap(path);
  if (what == QLatin1String("trajectory")) exportTrajectory(path);
  if (what == QLatin1String("terrain")) exportTerrain(path);
  if (what == QLatin1String("report")) exportReport(path);
  if (what == QLatin1String("screenshot")) {
    if (Status s = view_->saveScreenshot(path.toStdString()); !s) return showError(tr("Export failed"), q(s.message()));
    log(tr("wrote %1").arg(path));
  }
}

void MainWindow::chooseAndOpen(bool directory) {
  QSettings settings;
  const QString dir = settings.value(QStringLiteral("open/dir")).toString();
  const QString path =
      directory ? QFileDialog::getExistingDirectory(this, tr("Open Session"), dir)
                : QFileDialog::getOpenFileName(this, tr("Open Cloud File"), dir,
                                               tr("Point clouds (*.pcd *.ply *.bin *.3d *.csv *.xyz *.txt)"));
  if (path.isEmpty()) return;
  settings.setValue(QStringLiteral("open/dir"), QFileInfo(path).absolutePath());
  openPath(path);
}

void MainWindow::addRecent(const QString& path) {
  QSettings settings;
  QStringList recent = settings.value(QStringLiteral("recent")).toStringList();
  const QString absolute = QFileInfo(path).absoluteFilePath();
  recent.removeAll(absolute);
  recent.prepend(absolute);
  while (recent.size() > kMaxRecent) recent.removeLast();
  settings.setValue(QStringLiteral("recent"), recent);
  rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
  recent_menu_->clear();
  const QStringList recent = QSettings().value(QStringLiteral("recent")).toStringList();
  for (const QString& path : recent) recent_menu_->addAction(path, this, [this, path] { openPath(path); });
  recent_menu_->setEnabled(!recent.isEmpty());
}

void MainWindow::taskFailed(const QString& title, const QString& message) {
  if (tasks_->cancelRequested()) return log(title + tr(": cancelled"));
  showError(title, message);
}

void MainWindow::showError(const QString& title, const QString& message) {
  last_error_ = message;
  log(title + QStringLiteral(": ") + message);
  auto* box = new QMessageBox(QMessageBox::Critical, title, message, QMessageBox::Ok, this);
  box->setAttribute(Qt::WA_DeleteOnClose);
  box->open();  // window-modal and non-blocking: background work and tests go on
  emit errorShown(message);
}

void MainWindow::log(const QString& line) {
  log_->appendPlainText(QTime::currentTime().toString(QStringLiteral("HH:mm:ss  ")) + line);
}

void MainWindow::closeEvent(QCloseEvent* event) {
  tasks_->cancel();
  QSettings settings;
  settings.setValue(QStringLiteral("window/geometry"), saveGeometry());
  settings.setValue(QStringLiteral("window/state"), saveState());
  QMainWindow::closeEvent(event);
}

void MainWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (event->mimeData()->hasUrls()) event->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* event) {
  const QList<QUrl> urls = event->mimeData()->urls();
  if (!urls.isEmpty() && urls.front().isLocalFile()) openPath(urls.front().toLocalFile());
}

}  // namespace tilam::widgets
