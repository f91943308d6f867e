#pragma once
// The inspector's main window: session tree, 3D view, parameters, merge workflow, profile plot, log, export.

#include <cstdint>
#include <memory>
#include <optional>

#include <QElapsedTimer>
#include <QMainWindow>
#include <QString>

#include "tilam/core/pipeline/map_builder.h"
#include "tilam/core/trajectory.h"
#include "tilam/inspector/inspector_model.h"
#include "tilam/live/live_client.h"
#include "tilam/widgets/capture_controller.h"

class QAction;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QPlainTextEdit;
class QProgressBar;
class QProgressDialog;
class QPushButton;
class QTimer;
class QTreeWidget;

namespace tilam::widgets {

class ExportController;
class LiveController;
class MergeController;
class MergePanel;
class ParametersPanel;
class ProfileChart;
class SceneBuilder;
class SceneView;
class SessionController;
class TaskRunner;

/// The main window. Wires the model (inspector::InspectorModel), its controllers (session, merge, export, live)
/// and the views; it decides nothing itself. Opening, re-running, merging and exporting run on the TaskRunner's
/// worker thread, the views' scenes are built on a SceneBuilder's; the GUI thread swaps them in and renders.
/// Live mode (connectToRobot) shows a robot's stream in the same views until it disconnects or a document is
/// opened. GUI thread only.
class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Opens a session directory or a cloud file in the background, then runs the three methods on a session.
  /// A failure shows an error dialog and keeps what was open.
  void openPath(const QString& path);
  /// Shows a view of the open document (scan < 0: the view's default), or of the robot in live mode. The scenes
  /// are built in the background: viewShown follows.
  void showView(inspector::ViewKind view, int scan = -1);

  // Live mode.
  /// Connects to a robot (tilam-robot or any server of its topics) and shows its map; reconnects by itself.
  /// A bad setting shows an error.
  void connectToRobot(const live::LiveClientSettings& settings);
  /// Asks for host, port and token, then connects.
  void chooseAndConnect();
  void disconnectFromRobot();

  // Capture (File ▸ Capture…): tilam-robot captures from the devices (or their emulation) in its own process and
  // the live mode shows it; the recorded session opens when the capture ends.
  /// Starts a capture and watches it; an error dialog when tilam-robot cannot start.
  void startCapture(const CaptureRequest& request);
  /// Asks for the source (four ports, or emulated), the session directory and the trigger, then starts.
  void chooseAndCapture();
  /// Ends the running capture after its current step (the scans so far are kept and the session opens).
  void cancelCapture();
  CaptureController* captureController() const { return capture_; }
  /// The robot's executable the capture runs: set here, else tilam-robot beside this program, else on the PATH.
  QString robotExecutable() const;
  void setRobotExecutable(const QString& path) { robot_executable_ = path; }

  /// The robot's services: take the next scan whatever the spacing; merge the newest scan into the map now.
  void scanNow();
  void mergeNow();
  /// Opens the session the robot recorded (when it is on this machine).
  void openRecordedSession();
  /// Whether the recording opens by itself when the robot's run ends (Robot menu; the operator's choice is kept
  /// in the settings, this call's is not).
  void setOpenRecordingWhenRunEnds(bool on);
  bool liveMode() const { return live_mode_; }
  LiveController* live() const { return live_; }
  /// The text of the robot's link in the status bar.
  QString linkText() const;

  // The merge workflow (the Merge panel's buttons call these).
  /// Proposes the smallest unmerged scan against the interactive map (started from the TILAM run).
  void mergeNextScan();
  /// Proposes scan `source` against scan `target` (target < 0: the interactive map).
  void mergeScans(int source, int target);
  /// Commits the pending proposal (asks before forcing one the quality gate rejected, unless `force`).
  void acceptMerge(bool force = false);
  void rejectMerge();
  /// Takes back the last accepted merge.
  void undoMerge();

  // Exports, written atomically in the background; a failure leaves an existing file as it was.
  void exportMap(const QString& path);         ///< .pcd (with a `ground` field), .ply, .xyz, .csv
  void exportTrajectory(const QString& path);  ///< .tum, .kitti, .csv
  void exportTerrain(const QString& path);     ///< .json (+ height and slope PNG), and .tif for surface models
  void exportReport(const QString& path);      ///< .md, with the profile plot and the view as PNG next to it

  SceneView* sceneView() const { return view_; }
  ProfileChart* profileChart() const { return profile_; }
  TaskRunner* tasks() const { return tasks_; }
  /// Builds the file views' scenes (busy() until the view shows them).
  SceneBuilder* sceneBuilder() const { return scene_builder_; }
  const inspector::InspectorModel& model() const { return model_; }
  const inspector::InspectorDocument* document() const { return model_.document(); }
  const std::optional<MapBuilder>& interactiveMap() const { return model_.merge().builder(); }
  const std::optional<MergeProposal>& pendingMerge() const { return model_.merge().pending(); }
  /// The message of the last error dialog (empty if none).
  const QString& lastError() const { return last_error_; }

 signals:
  void documentOpened();
  /// A background task finished: its continuation ran (the view shows its outcome).
  void taskFinished(const QString& title, bool cancelled);
  void errorShown(const QString& message);
  /// The view shows the scenes of the last showView (or of the newest live update).
  void viewShown();
  /// The robot's run ended (after the log line and before the recording opens).
  void robotRunEnded(const QString& state);
  /// A capture ended: its process exited with `exit_code` (0: the capture ended normally or was cancelled).
  void captureFinished(int exit_code, const QString& message);
  /// A robot's service replied (Scan now, Merge now).
  void serviceReplied(const QString& name, bool ok, const QString& message);

 protected:
  void closeEvent(QCloseEvent* event) override;
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;

 private:
  void buildMenus();
  void buildDocks();
  void buildControllers();
  void documentShown(const QString& path);
  void rebuildTree();
  void refreshLayers();
  void refreshProfile(int scan);
  void refreshMergePanel();
  /// The status bar's message (statusBar()->showMessage, without its immediate repaint).
  void showStatus(const QString& message, int timeout_ms = 0);
  void showInteractiveMap();
  /// keep_camera: the camera stays where it is (live updates of one view).
  void showScenes(std::vector<inspector::Scene> scenes, bool keep_camera = false);
  void setLiveMode(bool on);
  void refreshLiveProfile();
  void refreshLiveActions();
  void showError(const QString& title, const QString& message);
  /// A background task's error: a dialog, unless the operator cancelled the task (then a log line).
  void taskFailed(const QString& title, const QString& message);
  void log(const QString& line);
  LocalizationMethod currentMethod() const;
  inspector::ColorMode currentColorMode() const;
  inspector::TerrainColoring currentTerrainColoring() const;

  inspector::InspectorModel model_;
  SceneView* view_ = nullptr;
  TaskRunner* tasks_ = nullptr;
  ParametersPanel* parameters_ = nullptr;
  ProfileChart* profile_ = nullptr;
  MergePanel* merge_panel_ = nullptr;
  SessionController* session_ = nullptr;
  MergeController* merge_ = nullptr;
  ExportController* export_ = nullptr;
  LiveController* live_ = nullptr;
  CaptureController* capture_ = nullptr;
  QProgressDialog* capture_progress_ = nullptr;
  QString capture_out_;
  QString robot_executable_;
  SceneBuilder* scene_builder_ = nullptr;
  std::uint64_t view_generation_ = 0;  // a file view's scenes are shown only if no newer view was asked for
  bool live_mode_ = false;
  QString recording_;                                      // the robot's recording, when it is on this machine
  std::shared_ptr<const Trajectory> live_profile_source_;  // the trajectory the profile plot shows
  QElapsedTimer live_profile_clock_;                       // since the profile plot was last redrawn
  QLabel* link_label_ = nullptr;
  QTimer* link_timer_ = nullptr;
  QAction* disconnect_action_ = nullptr;
  QAction* scan_now_action_ = nullptr;
  QAction* merge_now_action_ = nullptr;
  QAction* open_recording_action_ = nullptr;
  QAction* auto_open_action_ = nullptr;
  QTreeWidget* tree_ = nullptr;
  QListWidget* layers_ = nullptr;
  QPlainTextEdit* log_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QLabel* pick_label_ = nullptr;
  QComboBox* view_box_ = nullptr;
  QComboBox* method_box_ = nullptr;
  QComboBox* color_box_ = nullptr;
  QComboBox* terrain_box_ = nullptr;  // the Terrain view's surface colours (objectName "terrain-coloring")
  QDoubleSpinBox* point_size_ = nullptr;
  QString last_error_;
};

}  // namespace tilam::widgets
