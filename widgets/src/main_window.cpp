#include "tilam/widgets/main_window.h"

#include <QAction>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QCoreApplication>
#include <QDateTime>
#include <QDialog>
#include <QDialogButtonBox>
#include <QDir>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QElapsedTimer>
#include <QFileInfo>
#include <QFormLayout>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPlainTextEdit>
#include <QProgressBar>
#include <QProgressDialog>
#include <QPushButton>
#include <QSettings>
#include <QSpinBox>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTime>
#include <QTimer>
#include <QToolBar>
#include <QTreeWidget>
#include <QUrl>

#include "tilam/core/pipeline/terrain_profile.h"
#include "tilam/foxglove/topics.h"
#include "tilam/inspector/live_model.h"
#include "tilam/io/session_store.h"
#include "tilam/widgets/export_controller.h"
#include "tilam/widgets/live_controller.h"
#include "tilam/widgets/merge_controller.h"
#include "tilam/widgets/merge_panel.h"
#include "tilam/widgets/parameters_panel.h"
#include "tilam/widgets/profile_chart.h"
#include "tilam/widgets/scene_builder.h"
#include "tilam/widgets/scene_view.h"
#include "tilam/widgets/session_controller.h"
#include "tilam/widgets/task_runner.h"

namespace tilam::widgets {

using inspector::CameraPreset;
using inspector::ColorMode;
using inspector::interactiveMapScene;
using inspector::kInspectorMethods;
using inspector::mergeScenes;
using inspector::Scene;
using inspector::TerrainColoring;
using inspector::terrainSnapshotAt;
using inspector::ViewKind;
using inspector::ViewRequest;

namespace {

// What a tree item stands for.
enum ItemRole { kViewRole = Qt::UserRole, kScanRole, kMethodRole };

// A trajectory's profile as plotted: every 0.1 m, and at most ~400 samples (about 2 px apart in a docked chart),
// so that a long run's lines stay as cheap to lay out and draw as a short one's.
// Runs `change` on `widget` with its updates off: a progress bar's new value and a status bar's new message are
// repainted at once (QWidget::repaint), and with the 3D view's GL widget in the window each such repaint
// composes the whole window (~15-20 ms under software rendering; a task's progress reports every 50 ms). Turned
// back on, the widget is repainted with the window's next paint.
template <typename Change>
void withoutRepaint(QWidget* widget, Change&& change) {
  widget->setUpdatesEnabled(false);
  change();
  widget->setUpdatesEnabled(true);
}

std::vector<TerrainProfileSample> plottedProfile(const Trajectory& trajectory, const TerrainModel* model) {
  return terrainProfile(trajectory, model, std::max(0.1, pathLength(trajectory) / 400.0));
}

}  // namespace

MainWindow::MainWindow(QWidget* parent)
    : QMainWindow(parent),
      view_(new SceneView(this)),
      tasks_(new TaskRunner(this)),
      live_(new LiveController(this)),
      scene_builder_(new SceneBuilder(this)) {
  setWindowTitle(tr("TILAM Inspector"));
  setCentralWidget(view_);
  setAcceptDrops(true);
  buildDocks();
  buildControllers();
  buildMenus();
  view_->setPointSize(static_cast<float>(point_size_->value()));  // the view keeps it for every scene

  progress_ = new QProgressBar;
  progress_->setRange(0, 1000);
  progress_->setMaximumWidth(260);
  progress_->hide();
  cancel_ = new QPushButton(tr("Cancel"));
  cancel_->hide();
  pick_label_ = new QLabel;
  link_label_ = new QLabel;
  link_label_->hide();
  statusBar()->addPermanentWidget(link_label_);
  statusBar()->addPermanentWidget(pick_label_);
  statusBar()->addPermanentWidget(progress_);
  statusBar()->addPermanentWidget(cancel_);
  connect(cancel_, &QPushButton::clicked, tasks_, &TaskRunner::cancel);
  connect(tasks_, &TaskRunner::started, this, [this](const QString& title) {
    withoutRepaint(progress_, [&] { progress_->setValue(0); });
    progress_->setFormat(title + QStringLiteral(" %p%"));
    progress_->show();
    cancel_->show();
    parameters_->setRunEnabled(false);
    refreshMergePanel();
    log(title + QStringLiteral("…"));
  });
  connect(tasks_, &TaskRunner::progressed, this, [this](double fraction, const QString& step) {
    withoutRepaint(progress_, [&] { progress_->setValue(static_cast<int>(1000.0 * fraction)); });
    showStatus(step);
  });
  connect(tasks_, &TaskRunner::finished, this, [this](const QString& title, bool cancelled) {
    progress_->hide();
    cancel_->hide();
    parameters_->setRunEnabled(true);
    refreshMergePanel();
    if (cancelled) log(title + tr(": cancelled"));
    showStatus(cancelled ? tr("%1: cancelled").arg(title) : tr("%1: done").arg(title), 5000);
    emit taskFinished(title, cancelled);
  });
  connect(view_, &SceneView::pointPicked, this, [this](double x, double y, double z) {
    pick_label_->setText(tr("picked x %1  y %2  z %3 m").arg(x, 0, 'f', 3).arg(y, 0, 'f', 3).arg(z, 0, 'f', 3));
  });
  connect(view_, &SceneView::distanceMeasured, this, [this](double d) {
    log(tr("distance: %1 m").arg(d, 0, 'f', 3));
    showStatus(tr("distance %1 m").arg(d, 0, 'f', 3));
  });

  link_timer_ = new QTimer(this);
  link_timer_->setInterval(500);
  connect(link_timer_, &QTimer::timeout, this, [this] { link_label_->setText(linkText()); });

  QSettings settings;
  restoreGeometry(settings.value(QStringLiteral("window/geometry")).toByteArray());
  restoreState(settings.value(QStringLiteral("window/state")).toByteArray());
  refreshMergePanel();
  showStatus(tr("Open a session directory or a cloud file (File ▸ Open, or drop it here)"));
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
  QDockWidget* parameters_dock =
      dock(tr("Parameters"), QStringLiteral("parameters"), parameters_, Qt::RightDockWidgetArea);

  merge_panel_ = new MergePanel;
  connect(merge_panel_, &MergePanel::nextRequested, this, &MainWindow::mergeNextScan);
  connect(merge_panel_, &MergePanel::pairRequested, this, &MainWindow::mergeScans);
  connect(merge_panel_, &MergePanel::acceptRequested, this, [this] { acceptMerge(false); });
  connect(merge_panel_, &MergePanel::rejectRequested, this, &MainWindow::rejectMerge);
  connect(merge_panel_, &MergePanel::undoRequested, this, &MainWindow::undoMerge);
  QDockWidget* merge_dock = dock(tr("Merge"), QStringLiteral("merge"), merge_panel_, Qt::RightDockWidgetArea);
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
  for (LocalizationMethod m : kInspectorMethods) method_box_->addItem(q(toString(m)), static_cast<int>(m));
  color_box_ = new QComboBox;
  for (ColorMode c : {ColorMode::Class, ColorMode::Height, ColorMode::Intensity, ColorMode::ScanIndex})
    color_box_->addItem(q(toString(c)), static_cast<int>(c));
  // The Terrain view's surface: slope, or the predicted along-track sigma of one terrain constraint
  // (docs/method.md §Observability).
  terrain_box_ = new QComboBox;
  terrain_box_->setObjectName(QStringLiteral("terrain-coloring"));
  terrain_box_->addItem(tr("slope"), static_cast<int>(TerrainColoring::Slope));
  terrain_box_->addItem(tr("σ of a constraint"), static_cast<int>(TerrainColoring::Sigma));
  terrain_box_->setToolTip(
      tr("Terrain view: colour the model by slope, or by the predicted along-track 1σ of one terrain constraint"));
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
  bar->addWidget(new QLabel(tr(" Terrain ")));
  bar->addWidget(terrain_box_);
  bar->addWidget(new QLabel(tr(" Points ")));
  bar->addWidget(point_size_);
  connect(view_box_, QOverload<int>::of(&QComboBox::activated), this,
          [this](int) { showView(static_cast<ViewKind>(view_box_->currentData().toInt()), model_.view().scan); });
  connect(method_box_, QOverload<int>::of(&QComboBox::activated), this,
          [this](int) { showView(model_.view().view, model_.view().scan); });
  connect(color_box_, QOverload<int>::of(&QComboBox::activated), this, [this](int) {
    view_->setCloudColorMode(currentColorMode());
    if (live_mode_) live_->setView(live_->view(), currentColorMode());
  });
  connect(terrain_box_, QOverload<int>::of(&QComboBox::activated), this, [this](int) {
    if (!live_mode_ && model_.view().view == ViewKind::Terrain) showView(ViewKind::Terrain, model_.view().scan);
  });
  connect(point_size_, QOverload<double>::of(&QDoubleSpinBox::valueChanged), this,
          [this](double v) { view_->setPointSize(static_cast<float>(v)); });
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  file->addAction(
      tr("&Open Session…"), this, [this] { session_->chooseAndOpen(true, this); }, QKeySequence::Open);
  file->addAction(
      tr("Open &Cloud File…"), this, [this] { session_->chooseAndOpen(false, this); },
      QKeySequence(tr("Ctrl+Shift+O")));
  session_->setRecentMenu(file->addMenu(tr("Open &Recent")));
  file->addSeparator();
  file->addAction(tr("&Capture…"), this, &MainWindow::chooseAndCapture, QKeySequence(tr("Ctrl+Shift+C")));
  file->addSeparator();
  QMenu* exports = file->addMenu(tr("&Export"));
  exports->addAction(
      tr("&Map (PCD, PLY, XYZ)…"), this, [this] { export_->chooseAndExport(QStringLiteral("map"), this); },
      QKeySequence(tr("Ctrl+E")));
  exports->addAction(tr("&Trajectory (TUM, KITTI, CSV)…"), this,
                     [this] { export_->chooseAndExport(QStringLiteral("trajectory"), this); });
  exports->addAction(tr("Terrain &model (JSON + PNG, TIFF)…"), this,
                     [this] { export_->chooseAndExport(QStringLiteral("terrain"), this); });
  exports->addAction(tr("&Report (Markdown + PNG)…"), this,
                     [this] { export_->chooseAndExport(QStringLiteral("report"), this); });
  exports->addAction(
      tr("&Screenshot (PNG)…"), this, [this] { export_->chooseAndExport(QStringLiteral("screenshot"), this); },
      QKeySequence(tr("Ctrl+Shift+S")));
  file->addSeparator();
  file->addAction(tr("&Quit"), qApp, &QApplication::closeAllWindows, QKeySequence::Quit);

  QMenu* view = menuBar()->addMenu(tr("&View"));
  int key = 1;
  for (ViewKind v :
       {ViewKind::Scan, ViewKind::Ground, ViewKind::Terrain, ViewKind::Trajectory, ViewKind::Merge, ViewKind::Map}) {
    view->addAction(
        tr("Show %1").arg(q(toString(v))), this, [this, v] { showView(v, model_.view().scan); },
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
    showStatus(on ? tr("Measure: click two points") : tr("Click a point to see its coordinates"));
  });

  QMenu* merge = menuBar()->addMenu(tr("&Merge"));
  merge->addAction(tr("&Next scan into the map"), this, &MainWindow::mergeNextScan, QKeySequence(tr("Ctrl+M")));
  merge->addAction(
      tr("&Accept"), this, [this] { acceptMerge(false); }, QKeySequence(tr("Ctrl+Return")));
  merge->addAction(tr("&Reject"), this, &MainWindow::rejectMerge, QKeySequence(tr("Ctrl+Backspace")));
  merge->addAction(tr("&Undo last merge"), this, &MainWindow::undoMerge, QKeySequence::Undo);
  merge->addAction(tr("Re-&run the methods"), session_, &SessionController::rerun, QKeySequence(tr("Ctrl+R")));
  merge->addAction(tr("&Cancel running work"), tasks_, &TaskRunner::cancel, QKeySequence(tr("Esc")));

  QMenu* robot = menuBar()->addMenu(tr("&Robot"));
  robot->addAction(tr("&Connect to robot…"), this, &MainWindow::chooseAndConnect, QKeySequence(tr("Ctrl+K")));
  disconnect_action_ = robot->addAction(tr("&Disconnect"), this, &MainWindow::disconnectFromRobot);
  robot->addSeparator();
  scan_now_action_ = robot->addAction(tr("&Scan now"), this, &MainWindow::scanNow, QKeySequence(tr("Ctrl+Shift+K")));
  scan_now_action_->setToolTip(tr("The robot's next scan is used, whatever the scan spacing says"));
  merge_now_action_ = robot->addAction(tr("&Merge now"), this, &MainWindow::mergeNow, QKeySequence(tr("Ctrl+Shift+M")));
  merge_now_action_->setToolTip(tr("The robot merges its newest scan into the map now (ICP)"));
  robot->addSeparator();
  open_recording_action_ = robot->addAction(tr("&Open the recorded session"), this, &MainWindow::openRecordedSession);
  auto_open_action_ = robot->addAction(tr("Open the recording when the run &ends"));
  auto_open_action_->setCheckable(true);
  auto_open_action_->setChecked(QSettings().value(QStringLiteral("robot/auto_open"), true).toBool());
  connect(auto_open_action_, &QAction::triggered, this,
          [](bool on) { QSettings().setValue(QStringLiteral("robot/auto_open"), on); });
  auto* robot_bar = addToolBar(tr("Robot"));
  robot_bar->setObjectName(QStringLiteral("robot-toolbar"));
  robot_bar->addAction(scan_now_action_);
  robot_bar->addAction(merge_now_action_);
  refreshLiveActions();

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About"), this, [this] {
    QMessageBox::about(this, tr("About TILAM Inspector"),
                       tr("<b>TILAM Inspector %1</b><p>Terrain-inclination-aided localization and mapping: "
                          "review scans, ground split, terrain models, trajectories and ICP merges.</p>")
                           .arg(QApplication::applicationVersion()));
  });
}

void MainWindow::buildControllers() {
  session_ = new SessionController(model_, *tasks_, *parameters_, this);
  merge_ = new MergeController(model_, *tasks_, *parameters_, this);
  export_ = new ExportController(
      model_, *tasks_, *view_, *profile_, [this] { return currentMethod(); }, this);
  for (Controller* c : std::initializer_list<Controller*>{session_, merge_, export_}) {
    connect(c, &Controller::errorRaised, this, &MainWindow::showError);
    connect(c, &Controller::taskFailed, this, &MainWindow::taskFailed);
    connect(c, &Controller::logged, this, &MainWindow::log);
    connect(c, &Controller::statusMessage, this, [this](const QString& m) { showStatus(m); });
  }
  connect(parameters_, &ParametersPanel::rerunRequested, session_, &SessionController::rerun);
  connect(session_, &SessionController::opened, this, &MainWindow::documentShown);
  connect(session_, &SessionController::rerunDone, this, [this] {
    rebuildTree();
    showView(model_.view().view, model_.view().scan);
    log(tr("re-run done"));
  });
  connect(live_, &LiveController::scenesReady, this, [this](std::vector<Scene> scenes, bool first) {
    if (!live_mode_) return;
    showScenes(std::move(scenes), !first);
    // The plot in an event-loop turn of its own: with the view's update in the same turn the thread was held
    // for both (an input event waits for the whole turn).
    QTimer::singleShot(1, this, &MainWindow::refreshLiveProfile);
    emit viewShown();
  });
  connect(live_, &LiveController::logged, this, &MainWindow::log);
  connect(live_, &LiveController::linkChanged, this, [this](live::LinkState state, const QString& message) {
    if (state == live::LinkState::Connected)
      log(tr("connected to %1").arg(live_->url()));
    else if (state == live::LinkState::Disconnected)
      log(tr("link to %1 lost: %2; reconnecting").arg(live_->url(), message));
    link_label_->setText(linkText());
    refreshLiveActions();
  });
  connect(live_, &LiveController::serviceReplied, this, [this](const QString& name, bool ok, const QString& m) {
    log(tr("%1: %2").arg(name, ok ? m : tr("failed: %1").arg(m)));
    showStatus(ok ? m : tr("%1 failed: %2").arg(name, m), 8000);
    emit serviceReplied(name, ok, m);
  });
  connect(live_, &LiveController::runEnded, this, [this](const QString& state, const QString& record_dir) {
    const bool here =
        !record_dir.isEmpty() && QFileInfo(QDir(record_dir).filePath(QStringLiteral("session.json"))).isFile();
    recording_ = here ? record_dir : QString();
    log(tr("the robot's run %1").arg(state) + (record_dir.isEmpty() ? tr("; it did not record")
                                               : here
                                                   ? tr("; its recording: %1").arg(record_dir)
                                                   : tr("; its recording %1 is not on this machine").arg(record_dir)));
    refreshLiveActions();
    link_label_->setText(linkText());
    emit robotRunEnded(state);
    // A capture's session opens when its process has exited (captureFinished), whatever the setting.
    if (here && auto_open_action_->isChecked() && !capture_->running()) openRecordedSession();
  });
  capture_ = new CaptureController(this);
  connect(capture_, &CaptureController::listening, this, [this](quint16 port) {
    live::LiveClientSettings client;
    client.host = "127.0.0.1";
    client.port = port;
    connectToRobot(client);
  });
  connect(capture_, &CaptureController::progress, this, [this](const QString& line, int scans) {
    log(line);
    if (!capture_progress_) return;
    capture_progress_->setLabelText(line);
    if (capture_progress_->maximum() > 0) capture_progress_->setValue(std::min(scans, capture_progress_->maximum()));
  });
  connect(capture_, &CaptureController::finished, this, [this](int exit_code, const QString& message) {
    if (capture_progress_) {
      capture_progress_->hide();
      capture_progress_->deleteLater();
      capture_progress_ = nullptr;
    }
    if (live_mode_) disconnectFromRobot();
    const Result<SessionManifest> manifest = readSessionManifest(capture_out_.toStdString());
    const bool recorded = manifest && !manifest->scans.empty();
    log(tr("capture ended (exit code %1): %2").arg(exit_code).arg(message));
    emit captureFinished(exit_code, message);
    if (exit_code != 0) showError(tr("The capture failed"), message);
    if (recorded) {
      recording_ = capture_out_;
      openPath(capture_out_);
    }
  });
  connect(merge_, &MergeController::changed, this, &MainWindow::refreshMergePanel);
  connect(merge_, &MergeController::mapChanged, this, &MainWindow::showInteractiveMap);
  connect(merge_, &MergeController::proposed, this, [this] {
    ++view_generation_;
    view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(ViewKind::Merge)));
    showScenes(mergeScenes(*model_.merge().pending()));
  });
}

void MainWindow::openPath(const QString& path) { session_->openPath(path); }

void MainWindow::connectToRobot(const live::LiveClientSettings& settings) {
  if (Status s = live_->connectTo(settings); !s) return showError(tr("Cannot connect to the robot"), q(s.message()));
  recording_.clear();
  statusBar()->clearMessage();
  setLiveMode(true);
  setWindowTitle(tr("TILAM Inspector — robot %1").arg(live_->url()));
  const ViewKind view = model_.view().view == ViewKind::Merge ? ViewKind::Map : model_.view().view;
  view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(view)));
  live_->setView(view, std::nullopt);
}

void MainWindow::chooseAndConnect() {
  QDialog dialog(this);
  dialog.setWindowTitle(tr("Connect to robot"));
  auto* form = new QFormLayout(&dialog);
  QSettings settings;
  auto* host = new QLineEdit(settings.value(QStringLiteral("robot/host"), QStringLiteral("127.0.0.1")).toString());
  auto* port = new QSpinBox;
  port->setRange(1, 65535);
  port->setValue(settings.value(QStringLiteral("robot/port"), 8765).toInt());
  auto* token = new QLineEdit;
  token->setEchoMode(QLineEdit::Password);
  token->setPlaceholderText(tr("the robot's --token (none on loopback)"));
  form->addRow(tr("Host"), host);
  form->addRow(tr("Port"), port);
  form->addRow(tr("Token"), token);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  buttons->button(QDialogButtonBox::Ok)->setText(tr("Connect"));
  connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  form->addRow(buttons);
  if (dialog.exec() != QDialog::Accepted) return;
  settings.setValue(QStringLiteral("robot/host"), host->text().trimmed());  // never the token
  settings.setValue(QStringLiteral("robot/port"), port->value());
  live::LiveClientSettings client;
  client.host = host->text().trimmed().toStdString();
  client.port = static_cast<std::uint16_t>(port->value());
  client.token = token->text().toStdString();
  connectToRobot(client);
}

void MainWindow::disconnectFromRobot() {
  live_->disconnectFromRobot();
  refreshLiveActions();
  link_label_->setText(linkText());
}

QString MainWindow::robotExecutable() const {
  if (!robot_executable_.isEmpty()) return robot_executable_;
  const QString beside = QDir(QCoreApplication::applicationDirPath()).filePath(QStringLiteral("tilam-robot"));
  if (QFileInfo(beside).isExecutable()) return beside;
  const QString on_path = QStandardPaths::findExecutable(QStringLiteral("tilam-robot"));
  return on_path.isEmpty() ? beside : on_path;
}

void MainWindow::startCapture(const CaptureRequest& request) {
  if (capture_->running()) return showError(tr("Cannot capture"), tr("A capture is already running."));
  QString error;
  if (!capture_->start(request, robotExecutable(), &error)) return showError(tr("Cannot capture"), error);
  capture_out_ = QFileInfo(request.out).absoluteFilePath();
  log(tr("capture into %1 from %2")
          .arg(capture_out_, request.emulated ? tr("the emulated robot of %1").arg(request.scenario)
                                              : tr("the devices on %1, %2, %3, %4")
                                                    .arg(request.lms, request.turntable, request.imu, request.odom)));
  delete capture_progress_;
  capture_progress_ = new QProgressDialog(tr("Starting the capture…"), tr("Stop the capture"), 0,
                                          request.scans > 0 ? request.scans : 0, this);
  capture_progress_->setWindowTitle(tr("Capture"));
  capture_progress_->setWindowModality(Qt::NonModal);
  capture_progress_->setMinimumDuration(0);
  capture_progress_->setAutoClose(false);
  capture_progress_->setAutoReset(false);
  capture_progress_->setValue(0);
  connect(capture_progress_, &QProgressDialog::canceled, this, &MainWindow::cancelCapture);
  capture_progress_->show();
}

void MainWindow::cancelCapture() {
  if (!capture_->running()) return;
  if (capture_progress_) capture_progress_->setLabelText(tr("Stopping after the current step…"));
  capture_->cancel();
}

void MainWindow::chooseAndCapture() {
  QDialog dialog(this);
  dialog.setWindowTitle(tr("Capture"));
  auto* form = new QFormLayout(&dialog);
  QSettings settings;
  auto* source = new QComboBox;
  source->addItem(tr("Emulated robot"), true);
  source->addItem(tr("Devices on serial ports"), false);
  source->setCurrentIndex(settings.value(QStringLiteral("capture/emulated"), true).toBool() ? 0 : 1);
  auto* scenario = new QComboBox;
  for (const char* name : {"paper-tilam", "paper"}) scenario->addItem(QString::fromLatin1(name));
  auto port = [&](const char* key, const char* fallback) {
    auto* edit = new QLineEdit(
        settings.value(QStringLiteral("capture/") + QLatin1String(key), QLatin1String(fallback)).toString());
    return edit;
  };
  QLineEdit* lms = port("lms", "/dev/ttyUSB0");
  QLineEdit* turntable = port("turntable", "/dev/ttyUSB1");
  QLineEdit* imu = port("imu", "/dev/ttyUSB2");
  QLineEdit* odom = port("odom", "/dev/ttyS0");
  auto* out = new QLineEdit(QDir::home().filePath(
      QStringLiteral("capture-") + QDateTime::currentDateTime().toString(QStringLiteral("yyyyMMdd-HHmmss"))));
  auto* every = new QDoubleSpinBox;
  every->setRange(0.0, 1000.0);
  every->setDecimals(2);
  every->setSuffix(tr(" m"));
  every->setSpecialValueText(tr("when the robot stops"));
  every->setValue(settings.value(QStringLiteral("capture/every_m"), 6.0).toDouble());
  auto* scans = new QSpinBox;
  scans->setRange(0, 100000);
  scans->setSpecialValueText(tr("until stopped"));
  scans->setValue(settings.value(QStringLiteral("capture/scans"), 3).toInt());
  form->addRow(tr("Source"), source);
  form->addRow(tr("Scenario (emulated)"), scenario);
  form->addRow(tr("LMS200 port"), lms);
  form->addRow(tr("Turntable port"), turntable);
  form->addRow(tr("IMU port"), imu);
  form->addRow(tr("Odometry port"), odom);
  form->addRow(tr("Scan every"), every);
  form->addRow(tr("Scans"), scans);
  form->addRow(tr("Session directory"), out);
  auto sync = [&] {
    const bool emulated = source->currentData().toBool();
    scenario->setEnabled(emulated);
    for (QLineEdit* e : {lms, turntable, imu, odom}) e->setEnabled(!emulated);
  };
  connect(source, QOverload<int>::of(&QComboBox::currentIndexChanged), &dialog, sync);
  sync();
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel);
  buttons->button(QDialogButtonBox::Ok)->setText(tr("Capture"));
  connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
  connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  form->addRow(buttons);
  if (dialog.exec() != QDialog::Accepted) return;
  CaptureRequest request;
  request.emulated = source->currentData().toBool();
  request.scenario = scenario->currentText();
  request.lms = lms->text().trimmed();
  request.turntable = turntable->text().trimmed();
  request.imu = imu->text().trimmed();
  request.odom = odom->text().trimmed();
  request.out = out->text().trimmed();
  request.scan_on_stop = every->value() == 0.0;
  request.scan_every_m = every->value();
  request.scans = scans->value();
  settings.setValue(QStringLiteral("capture/emulated"), request.emulated);
  settings.setValue(QStringLiteral("capture/lms"), request.lms);
  settings.setValue(QStringLiteral("capture/turntable"), request.turntable);
  settings.setValue(QStringLiteral("capture/imu"), request.imu);
  settings.setValue(QStringLiteral("capture/odom"), request.odom);
  settings.setValue(QStringLiteral("capture/every_m"), request.scan_every_m);
  settings.setValue(QStringLiteral("capture/scans"), request.scans);
  startCapture(request);
}

void MainWindow::scanNow() { live_->callService(QString::fromLatin1(foxglove::topics::kScanNowService)); }

void MainWindow::mergeNow() { live_->callService(QString::fromLatin1(foxglove::topics::kMergeNowService)); }

void MainWindow::openRecordedSession() {
  if (recording_.isEmpty()) return showStatus(tr("No recording of the robot on this machine"), 5000);
  openPath(recording_);
}

QString MainWindow::linkText() const { return live_->statusLine(); }

void MainWindow::setOpenRecordingWhenRunEnds(bool on) { auto_open_action_->setChecked(on); }

void MainWindow::setLiveMode(bool on) {
  live_mode_ = on;
  // The robot runs with its own parameters and merges by itself (Merge now asks it to).
  parameters_->setEnabled(!on);
  merge_panel_->setEnabled(!on);
  method_box_->setEnabled(!on);
  live_profile_source_.reset();
  live_profile_clock_.invalidate();
  if (on) profile_->setProfiles({});
  link_label_->setVisible(on);
  if (on)
    link_timer_->start();
  else
    link_timer_->stop();
  ++view_generation_;  // a file view still building is not shown
  refreshLiveActions();
  if (on) {
    tree_->clear();
    auto* root = new QTreeWidgetItem(tree_, QStringList(tr("robot %1").arg(live_->url())));
    for (const auto& [view, text] : {std::pair{ViewKind::Map, tr("Live map")},
                                     {ViewKind::Ground, tr("Newest scan")},
                                     {ViewKind::Terrain, tr("Newest terrain model")},
                                     {ViewKind::Trajectory, tr("Trajectory")}}) {
      auto* it = new QTreeWidgetItem(root, QStringList(text));
      it->setData(0, kViewRole, static_cast<int>(view));
    }
    tree_->expandAll();
  }
}

void MainWindow::refreshLiveActions() {
  const bool linked = live_->connected();
  disconnect_action_->setEnabled(linked);
  scan_now_action_->setEnabled(linked);
  merge_now_action_->setEnabled(linked);
  open_recording_action_->setEnabled(!recording_.isEmpty());
}

void MainWindow::documentShown(const QString& path) {
  if (live_mode_) {
    live_->disconnectFromRobot();
    setLiveMode(false);
  }
  const inspector::InspectorDocument& doc = *model_.document();
  setWindowTitle(tr("TILAM Inspector — %1").arg(QFileInfo(path).fileName()));
  rebuildTree();
  log(q(doc.description));
  for (const auto& [m, r] : model_.runs())
    log(tr("%1: %2 poses, map %3 points, %4 s")
            .arg(q(toString(m)))
            .arg(r->trajectory.size())
            .arg(r->map_W.size())
            .arg(r->total_s, 0, 'f', 2));
  merge_panel_->setNumScans(static_cast<int>(doc.numScans()));
  refreshMergePanel();
  showView(doc.isSession() ? ViewKind::Map : ViewKind::Ground, -1);
  emit documentOpened();
}

LocalizationMethod MainWindow::currentMethod() const {
  return static_cast<LocalizationMethod>(method_box_->currentData().toInt());
}

ColorMode MainWindow::currentColorMode() const { return static_cast<ColorMode>(color_box_->currentData().toInt()); }

TerrainColoring MainWindow::currentTerrainColoring() const {
  return static_cast<TerrainColoring>(terrain_box_->currentData().toInt());
}

void MainWindow::rebuildTree() {
  tree_->clear();
  if (!model_.document()) return;
  const inspector::InspectorDocument& doc = *model_.document();
  const auto item = [](QTreeWidgetItem* parent, const QString& text, std::optional<ViewKind> view, int scan = -1,
                       std::optional<LocalizationMethod> method = std::nullopt) {
    auto* it = new QTreeWidgetItem(parent, QStringList(text));
    if (view) it->setData(0, kViewRole, static_cast<int>(*view));
    if (scan != -1) it->setData(0, kScanRole, scan);
    if (method) it->setData(0, kMethodRole, static_cast<int>(*method));
    return it;
  };
  auto* root = new QTreeWidgetItem(tree_, QStringList(QFileInfo(q(doc.path.string())).fileName()));
  auto* scans = item(root, tr("Scans (%1)").arg(doc.numScans()), std::nullopt);
  for (std::size_t i = 0; i < doc.numScans(); ++i) {
    const std::size_t points = doc.isSession() ? doc.session->scans[i].cloud_L.size() : doc.cloud.size();
    item(scans, tr("scan %1 — %2 points").arg(i).arg(points), ViewKind::Ground, static_cast<int>(i));
  }
  if (doc.isSession()) {
    auto* trajectories = item(root, tr("Trajectories"), ViewKind::Trajectory);
    for (const auto& [m, r] : model_.runs()) item(trajectories, q(toString(m)), ViewKind::Trajectory, -1, m);
    if (const PipelineResult* tilam = model_.run(LocalizationMethod::Tilam)) {
      auto* terrain = item(root, tr("Terrain models"), std::nullopt);
      for (const TerrainSnapshot& t : tilam->terrain_models)
        item(terrain, tr("scan %1 (%2)").arg(t.scan_index).arg(q(std::string(t.model().kind()))), ViewKind::Terrain,
             t.scan_index, LocalizationMethod::Tilam);
    }
    auto* maps = item(root, tr("Maps"), std::nullopt);
    for (const auto& [m, r] : model_.runs())
      item(maps, tr("%1 — %2 points").arg(q(toString(m))).arg(r->map_W.size()), ViewKind::Map, -1, m);
    item(maps, tr("interactive map"), ViewKind::Map, -2);
  } else {
    item(root, tr("Terrain model"), ViewKind::Terrain);
    item(root, tr("Cloud"), ViewKind::Map);
  }
  tree_->expandAll();
}

void MainWindow::showScenes(std::vector<Scene> scenes, bool keep_camera) {
  if (scenes.size() == 2)
    view_->setSplitScenes(std::move(scenes[0]), std::move(scenes[1]));
  else if (keep_camera)
    view_->updateScene(std::move(scenes.front()));
  else
    view_->setScene(std::move(scenes.front()));
  refreshLayers();
}

void MainWindow::showView(ViewKind view, int scan) {
  if (live_mode_) {
    if (view == ViewKind::Merge) {
      showStatus(tr("The robot merges its scans itself: Robot ▸ Merge now asks it to"), 8000);
      view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(live_->view())));
      return;
    }
    view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(view)));
    live_->setView(view, std::nullopt);
    return;
  }
  if (!model_.document()) return;
  ViewRequest request;
  request.view = view;
  request.scan = scan;
  request.method = currentMethod();
  request.terrain_coloring = currentTerrainColoring();
  view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(view)));
  model_.setShowingInteractiveMap(false);
  // ICP: in the background, like any merge.
  if (view == ViewKind::Merge) return mergeScans(inspector::InspectorModel::mergeViewSource(scan), -1);
  // The scenes are built on the worker from shared, read-only handles: the GUI thread goes on meanwhile.
  const std::uint64_t generation = ++view_generation_;
  scene_builder_->request(
      [document = model_.sharedDocument(), runs = model_.runs(), request, settings = parameters_->settings()] {
        return buildView(*document, runs, request, settings);
      },
      [this, generation, request](SceneBuilder::Scenes scenes) {
        if (generation != view_generation_) return;  // a newer view was asked for
        if (!scenes)
          return showError(tr("Cannot show the %1 view").arg(q(toString(request.view))), q(scenes.message()));
        model_.setView(request);
        showScenes(std::move(*scenes));
        refreshProfile(request.scan);
        emit viewShown();
      });
}

void MainWindow::refreshLayers() {
  const QSignalBlocker block(layers_);
  layers_->clear();
  std::vector<std::string> names;
  for (const Scene& s : view_->scenes()) {
    for (const auto& l : s.clouds) names.push_back(l.name);
    for (const auto& l : s.surfaces) names.push_back(l.name);
    for (const auto& l : s.bands) names.push_back(l.name);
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
  const PipelineResult* tilam = model_.run(LocalizationMethod::Tilam);
  const TerrainSnapshot* snapshot = tilam ? terrainSnapshotAt(*tilam, scan) : nullptr;
  const TerrainModel* model = snapshot ? &snapshot->model() : nullptr;
  for (const auto& [m, r] : model_.runs()) {
    ProfileSeries s;
    s.name = q(toString(m));
    s.samples = plottedProfile(r->trajectory, m == LocalizationMethod::Tilam ? model : nullptr);
    s.dashed = m != LocalizationMethod::Tilam;
    series.push_back(std::move(s));
  }
  const inspector::InspectorDocument* doc = model_.document();
  if (doc && doc->isSession() && !doc->session->ground_truth.empty()) {
    ProfileSeries truth;
    truth.name = tr("ground truth");
    truth.samples = plottedProfile(doc->session->ground_truth, nullptr);
    truth.dashed = true;
    truth.color = QColor(90, 90, 90);
    series.push_back(std::move(truth));
  }
  profile_->showProfiles(series);
}

void MainWindow::refreshLiveProfile() {
  // The EKF's pitch and roll along the path so far, from the newest trajectory the robot sent: every 5 s and
  // at the end of the run (redrawing the chart is the expensive part).
  const inspector::LiveSnapshot snapshot = live_->snapshot();
  const std::shared_ptr<const Trajectory>& trajectory = snapshot.trajectory;
  if (!trajectory || trajectory->size() < 2 || trajectory == live_profile_source_) return;
  if (live_profile_clock_.isValid() && live_profile_clock_.elapsed() < 5000 && !snapshot.status.ended()) return;
  live_profile_clock_.start();
  live_profile_source_ = trajectory;
  ProfileSeries series;
  series.name = tr("EKF (live)");
  series.samples = plottedProfile(*trajectory, nullptr);
  profile_->showProfiles({series});
}

void MainWindow::showStatus(const QString& message, int timeout_ms) {
  withoutRepaint(statusBar(), [&] { statusBar()->showMessage(message, timeout_ms); });
}

void MainWindow::refreshMergePanel() {
  merge_panel_->setControls(model_.merge().controls(model_.document(), tasks_->busy()));
  merge_panel_->setStatusText(q(model_.merge().statusText()));
}

void MainWindow::mergeNextScan() { merge_->mergeNextScan(); }

void MainWindow::mergeScans(int source, int target) { merge_->mergeScans(source, target); }

void MainWindow::acceptMerge(bool force) { merge_->acceptMerge(force); }

void MainWindow::rejectMerge() { merge_->rejectMerge(); }

void MainWindow::undoMerge() { merge_->undoMerge(); }

void MainWindow::showInteractiveMap() {
  const std::optional<MapBuilder>& builder = model_.merge().builder();
  if (!builder) {
    if (model_.document() && model_.document()->isSession())
      log(tr("the interactive map starts with the first merge (Ctrl+M)"));
    return;
  }
  ++view_generation_;
  model_.setShowingInteractiveMap(true);
  ViewRequest view = model_.view();
  view.view = ViewKind::Map;
  model_.setView(view);
  view_box_->setCurrentIndex(view_box_->findData(static_cast<int>(ViewKind::Map)));
  showScenes({interactiveMapScene(*builder, currentColorMode())});
  refreshMergePanel();
}

void MainWindow::exportMap(const QString& path) { export_->exportMap(path); }

void MainWindow::exportTrajectory(const QString& path) { export_->exportTrajectory(path); }

void MainWindow::exportTerrain(const QString& path) { export_->exportTerrain(path); }

void MainWindow::exportReport(const QString& path) { export_->exportReport(path); }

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
  live_->disconnectFromRobot();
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
