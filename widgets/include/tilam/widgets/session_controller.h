#pragma once
// Opening sessions and cloud files, re-running the methods, and the recent files.

#include <QStringList>

#include "tilam/widgets/controller.h"

class QMenu;
class QWidget;

namespace tilam::widgets {

class ParametersPanel;

/// Opens documents and re-runs the methods on the worker (inspector::openAndRun, runInspectorMethods) with the
/// parameters panel's settings, puts the outcome into the model, and keeps the recent-files list (QSettings
/// "recent", newest first). Opening a processed session takes its stored results and logs which runs came from
/// disk and which ran ("opened stored results (tilam, icp-slam, odometry) written ..."); Re-run always runs the
/// three methods. GUI thread only.
class SessionController : public Controller {
  Q_OBJECT

 public:
  SessionController(inspector::InspectorModel& model, TaskRunner& tasks, const ParametersPanel& parameters,
                    QObject* parent = nullptr);

  /// Opens `path` in the background; a failure keeps what was open (errorRaised/taskFailed).
  void openPath(const QString& path);
  /// Re-runs the methods on the open session with the panel's parameters.
  void rerun();
  /// Asks for a session directory (or a cloud file) and opens it.
  void chooseAndOpen(bool directory, QWidget* dialog_parent);

  /// The recent files, newest first, at most kMaxRecent.
  static QStringList recentFiles();
  static constexpr int kMaxRecent = 8;
  /// Fills `menu` with the recent files, now and whenever a document opens.
  void setRecentMenu(QMenu* menu);

 signals:
  /// The model holds a newly opened document (`path` as given).
  void opened(const QString& path);
  /// The model holds the runs of a re-run.
  void rerunDone();

 private:
  void addRecent(const QString& path);
  void rebuildRecentMenu();

  const ParametersPanel& parameters_;
  QMenu* recent_menu_ = nullptr;
};

}  // namespace tilam::widgets
