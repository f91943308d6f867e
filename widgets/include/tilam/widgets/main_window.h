#pragma once
// The inspector's main window: session tree, 3D view, parameters, merge workflow, profile plot, log, export.

#include <memory>
#include <optional>

#include <QMainWindow>
#include <QString>

#include "tilam/core/pipeline/map_builder.h"
#include "tilam/inspector/inspector_model.h"

class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QPlainTextEdit;
class QProgressBar;
class QPushButton;
class QTreeWidget;

namespace tilam::widgets {

class ExportController;
class MergeController;
class MergePanel;
class ParametersPanel;
class ProfileChart;
class SceneView;
class SessionController;
class TaskRunner;

/// The main window. Wires the model (inspector::InspectorModel), its controllers (session, merge, export) and the
/// views; it decides nothing itself. Opening, re-running, merging and exporting run on the TaskRunner's worker
/// thread; the GUI thread only builds scenes and renders. GUI thread only.
class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  explicit MainWindow(QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Opens a session directory or a cloud file in the background, then runs the three methods on a session.
  /// A failure shows an error dialog and keeps what was open.
  void openPath(const QString& path);
  /// Shows a view of the open document (scan < 0: the view's default).
  void showView(inspector::ViewKind view, int scan = -1);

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
  TaskRunner* tasks() const { return tasks_; }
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
  void showInteractiveMap();
  void showScenes(std::vector<inspector::Scene> scenes);
  void showError(const QString& title, const QString& message);
  /// A background task's error: a dialog, unless the operator cancelled the task (then a log line).
  void taskFailed(const QString& title, const QString& message);
  void log(const QString& line);
  LocalizationMethod currentMethod() const;
  inspector::ColorMode currentColorMode() const;

  inspector::InspectorModel model_;
  SceneView* view_ = nullptr;
  TaskRunner* tasks_ = nullptr;
  ParametersPanel* parameters_ = nullptr;
  ProfileChart* profile_ = nullptr;
  MergePanel* merge_panel_ = nullptr;
  SessionController* session_ = nullptr;
  MergeController* merge_ = nullptr;
  ExportController* export_ = nullptr;
  QTreeWidget* tree_ = nullptr;
  QListWidget* layers_ = nullptr;
  QPlainTextEdit* log_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QLabel* pick_label_ = nullptr;
  QComboBox* view_box_ = nullptr;
  QComboBox* method_box_ = nullptr;
  QComboBox* color_box_ = nullptr;
  QDoubleSpinBox* point_size_ = nullptr;
  QString last_error_;
};

}  // namespace tilam::widgets
