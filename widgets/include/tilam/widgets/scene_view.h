#pragma once
// A VTK 3D view of point clouds inside a Qt widget.

#include <filesystem>
#include <memory>

#include <QWidget>

#include "tilam/core/point_cloud.h"
#include "tilam/core/result.h"

class QVTKOpenGLNativeWidget;

namespace tilam::widgets {

/// How points are coloured.
enum class ColorMode {
  Label,   ///< ground green, non-ground red, unknown grey (paper Fig. 3)
  Height,  ///< by z, blue (low) to yellow (high)
};

/// A 3D view of one point cloud. GUI thread only.
class CloudView : public QWidget {
  Q_OBJECT

 public:
  explicit CloudView(QWidget* parent = nullptr);
  ~CloudView() override;

  /// Shows `cloud` (world frame, metres) in place of what was shown. Coordinates are shifted by the cloud's
  /// centroid before they are handed to VTK (single precision), so large outdoor coordinates stay exact.
  void setCloud(const PointCloud& cloud, ColorMode mode);
  /// Points the camera at the cloud from above and behind (a 3/4 view).
  void resetCamera();
  /// Renders the view now and writes it as PNG (atomically: temp file, then rename).
  [[nodiscard]] Status saveScreenshot(const std::filesystem::path& png);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tilam::widgets
