#include "tilam/widgets/session_controller.h"

#include <variant>

#include <QFileDialog>
#include <QFileInfo>
#include <QMenu>
#include <QSettings>

#include "tilam/widgets/parameters_panel.h"

namespace tilam::widgets {

SessionController::SessionController(inspector::InspectorModel& model, TaskRunner& tasks,
                                     const ParametersPanel& parameters, QObject* parent)
    : Controller(model, tasks, parent), parameters_(parameters) {}

void SessionController::openPath(const QString& path) {
  const PipelineSettings settings = parameters_.settings();
  start(tr("Opening %1").arg(QFileInfo(path).fileName()), [this, path, settings](const ProgressCallback& progress) {
    auto outcome = inspector::openAndRun(path.toStdString(), settings, progress);
    return TaskRunner::Continuation([this, path, outcome = std::move(outcome)]() mutable {
      if (const auto* refusal = std::get_if<inspector::Refusal>(&outcome))
        return emit taskFailed(q(refusal->title), q(refusal->message));
      model_.open(std::get<inspector::OpenedDocument>(std::move(outcome)));
      addRecent(path);
      emit opened(path);
      // Which runs came from results/<variant>/ and which ran (and why): Re-run runs all three regardless.
      if (const std::string line = inspector::describeOrigins(model_.origins()); !line.empty()) emit logged(q(line));
    });
  });
}

void SessionController::rerun() {
  auto prepared = model_.prepareRerun(parameters_.settings());
  if (const auto* refusal = std::get_if<inspector::Refusal>(&prepared)) {
    // Without a session there is nothing to re-run: the shortcut does nothing, as the menu entry always did.
    if (model_.document() && model_.document()->isSession()) refuse(*refusal);
    return;
  }
  auto doc = std::get<std::shared_ptr<const inspector::InspectorDocument>>(prepared);
  start(tr("Re-running the methods"), [this, doc, settings = parameters_.settings()](const ProgressCallback& progress) {
    Result<inspector::MethodRuns> runs = inspector::runInspectorMethods(*doc, settings, progress);
    return TaskRunner::Continuation([this, runs = std::move(runs)] {
      if (!runs) return emit taskFailed(tr("Re-run failed"), q(runs.message()));
      model_.setRuns(*runs);
      emit rerunDone();
    });
  });
}

void SessionController::chooseAndOpen(bool directory, QWidget* dialog_parent) {
  QSettings settings;
  const QString dir = settings.value(QStringLiteral("open/dir")).toString();
  const QString path =
      directory ? QFileDialog::getExistingDirectory(dialog_parent, tr("Open Session"), dir)
                : QFileDialog::getOpenFileName(dialog_parent, tr("Open Cloud File"), dir,
                                               tr("Point clouds (*.pcd *.ply *.bin *.3d *.csv *.xyz *.txt)"));
  if (path.isEmpty()) return;
  settings.setValue(QStringLiteral("open/dir"), QFileInfo(path).absolutePath());
  openPath(path);
}

QStringList SessionController::recentFiles() { return QSettings().value(QStringLiteral("recent")).toStringList(); }

void SessionController::setRecentMenu(QMenu* menu) {
  recent_menu_ = menu;
  rebuildRecentMenu();
}

void SessionController::addRecent(const QString& path) {
  QStringList recent = recentFiles();
  const QString absolute = QFileInfo(path).absoluteFilePath();
  recent.removeAll(absolute);
  recent.prepend(absolute);
  while (recent.size() > kMaxRecent) recent.removeLast();
  QSettings().setValue(QStringLiteral("recent"), recent);
  rebuildRecentMenu();
}

void SessionController::rebuildRecentMenu() {
  if (!recent_menu_) return;
  recent_menu_->clear();
  const QStringList recent = recentFiles();
  for (const QString& path : recent) recent_menu_->addAction(path, this, [this, path] { openPath(path); });
  recent_menu_->setEnabled(!recent.isEmpty());
}

}  // namespace tilam::widgets
