#pragma once
// The exports: the model's export jobs run on the worker, the figures of a report and screenshots drawn here.

#include <functional>

#include "tilam/widgets/controller.h"

class QWidget;

namespace tilam::widgets {

class ProfileChart;
class SceneView;

/// Runs the model's export jobs (atomic writes: a failure leaves an existing file as it was) and says what was
/// written. GUI thread only.
class ExportController : public Controller {
  Q_OBJECT

 public:
  /// `current_method` says which run the window shows; `view` and `profile` draw the report's figures.
  ExportController(inspector::InspectorModel& model, TaskRunner& tasks, SceneView& view, ProfileChart& profile,
                   std::function<LocalizationMethod()> current_method, QObject* parent = nullptr);

  void exportMap(const QString& path);         ///< .pcd (with a `ground` field), .ply, .xyz, .csv
  void exportTrajectory(const QString& path);  ///< .tum, .kitti, .csv
  void exportTerrain(const QString& path);     ///< .json (+ height and slope PNG), and .tif for surface models
  void exportReport(const QString& path);      ///< .md, with the profile plot and the view as PNG next to it
  void exportScreenshot(const QString& path);  ///< .png of the view, written at once
  /// Asks for a file name for `what` ("map", "trajectory", "terrain", "report", "screenshot") and exports.
  void chooseAndExport(const QString& what, QWidget* dialog_parent);

 private:
  /// Runs a job the model made, or shows why it made none.
  void run(std::variant<inspector::ExportJob, inspector::Refusal> prepared);

  SceneView& view_;
  ProfileChart& profile_;
  std::function<LocalizationMethod()> current_method_;
};

}  // namespace tilam::widgets
