#pragma once
// What the main window's controllers share: the model they act on, the worker they run jobs on, and the signals
// through which the window shows their outcome.

#include <QObject>
#include <QString>

#include "tilam/inspector/inspector_model.h"
#include "tilam/widgets/task_runner.h"

namespace tilam::widgets {

/// Base of SessionController, MergeController and ExportController. GUI thread only.
class Controller : public QObject {
  Q_OBJECT

 public:
  Controller(inspector::InspectorModel& model, TaskRunner& tasks, QObject* parent = nullptr);

 signals:
  /// An operation was refused or failed: the window shows a dialog.
  void errorRaised(const QString& title, const QString& message);
  /// A background job failed: a dialog, unless the operator cancelled it.
  void taskFailed(const QString& title, const QString& message);
  /// A line for the log.
  void logged(const QString& line);
  /// A transient status-bar message.
  void statusMessage(const QString& message);

 protected:
  /// Starts a job on the worker unless one runs (then says so on the status bar and returns false).
  bool start(const QString& title, TaskRunner::Job job);
  void refuse(const inspector::Refusal& refusal);

  inspector::InspectorModel& model_;
  TaskRunner& tasks_;
};

/// std::string to QString.
inline QString q(const std::string& s) { return QString::fromStdString(s); }

}  // namespace tilam::widgets
