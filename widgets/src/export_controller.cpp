#include "tilam/widgets/export_controller.h"

#include <filesystem>
#include <utility>
#include <variant>

#include <QFileDialog>
#include <QFileInfo>
#include <QSettings>
#include <QSize>

#include "tilam/widgets/profile_chart.h"
#include "tilam/widgets/scene_view.h"

namespace tilam::widgets {

ExportController::ExportController(inspector::InspectorModel& model, TaskRunner& tasks, SceneView& view,
                                   ProfileChart& profile, std::function<LocalizationMethod()> current_method,
                                   QObject* parent)
    : Controller(model, tasks, parent), view_(view), profile_(profile), current_method_(std::move(current_method)) {}

void ExportController::run(std::variant<inspector::ExportJob, inspector::Refusal> prepared) {
  if (const auto* refusal = std::get_if<inspector::Refusal>(&prepared)) return refuse(*refusal);
  inspector::ExportJob job = std::get<inspector::ExportJob>(std::move(prepared));
  start(q(job.title), [this, job](const ProgressCallback& progress) {
    Status s = job.run(progress);
    return TaskRunner::Continuation([this, s, done = job.done_message] {
      if (!s) return emit errorRaised(tr("Export failed"), q(s.message()));
      emit logged(q(done));
    });
  });
}

void ExportController::exportMap(const QString& path) { run(model_.mapExport(path.toStdString(), current_method_())); }

void ExportController::exportTrajectory(const QString& path) {
  run(model_.trajectoryExport(path.toStdString(), current_method_()));
}

void ExportController::exportTerrain(const QString& path) { run(model_.terrainExport(path.toStdString())); }

void ExportController::exportReport(const QString& path) {
  const LocalizationMethod method = current_method_();
  if (!model_.canExportReport(method)) return run(model_.reportExport(path.toStdString(), method, {}, {}));
  // The plots are drawn here (widgets live on the GUI thread); the text is written in the background.
  const std::filesystem::path md = path.toStdString();
  const std::filesystem::path stem = std::filesystem::path(md).replace_extension();
  const std::filesystem::path profile_png = stem.string() + "-profile.png";
  const std::filesystem::path view_png = stem.string() + "-view.png";
  if (Status s = profile_.saveImage(profile_png, QSize(1200, 700)); !s)
    return emit errorRaised(tr("Export failed"), q(s.message()));
  if (Status s = view_.saveScreenshot(view_png); !s) return emit errorRaised(tr("Export failed"), q(s.message()));
  run(model_.reportExport(md, method, profile_png, view_png));
}

void ExportController::exportScreenshot(const QString& path) {
  if (Status s = view_.saveScreenshot(path.toStdString()); !s)
    return emit errorRaised(tr("Export failed"), q(s.message()));
  emit logged(tr("wrote %1").arg(path));
}

void ExportController::chooseAndExport(const QString& what, QWidget* dialog_parent) {
  QSettings settings;
  const QString dir = settings.value(QStringLiteral("export/dir")).toString();
  QString filter;
  if (what == QLatin1String("map")) filter = tr("Point clouds (*.pcd *.ply *.xyz *.csv)");
  if (what == QLatin1String("trajectory")) filter = tr("Trajectories (*.tum *.kitti *.csv)");
  if (what == QLatin1String("terrain")) filter = tr("Terrain model (*.json)");
  if (what == QLatin1String("report")) filter = tr("Markdown (*.md)");
  if (what == QLatin1String("screenshot")) filter = tr("PNG image (*.png)");
  const QString path = QFileDialog::getSaveFileName(dialog_parent, tr("Export %1").arg(what), dir, filter);
  if (path.isEmpty()) return;
  settings.setValue(QStringLiteral("export/dir"), QFileInfo(path).absolutePath());
  if (what == QLatin1String("map")) exportMap(path);
  if (what == QLatin1String("trajectory")) exportTrajectory(path);
  if (what == QLatin1String("terrain")) exportTerrain(path);
  if (what == QLatin1String("report")) exportReport(path);
  if (what == QLatin1String("screenshot")) exportScreenshot(path);
}

}  // namespace tilam::widgets
