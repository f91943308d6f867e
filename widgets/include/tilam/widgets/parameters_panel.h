#pragma once
// The parameters panel: the pipeline's main knobs (ground thresholds, terrain model, EKF noise, ICP) as
// form fields, and "Re-run".

#include <QWidget>

#include "tilam/core/pipeline/pipeline.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QPushButton;

namespace tilam::widgets {

/// Edits a PipelineSettings; the one place where its fields meet widgets. GUI thread only.
class ParametersPanel : public QWidget {
  Q_OBJECT

 public:
  explicit ParametersPanel(QWidget* parent = nullptr);
  /// The settings with the panel's values (every other field as given to setSettings()).
  PipelineSettings settings() const;
  void setSettings(const PipelineSettings& settings);
  /// Enables or disables "Re-run" (while work runs).
  void setRunEnabled(bool enabled);

 signals:
  /// "Re-run" was pressed.
  void rerunRequested();

 private:
  PipelineSettings base_;
  QDoubleSpinBox* limit_dz_ = nullptr;
  QDoubleSpinBox* limit_slope_ = nullptr;
  QComboBox* terrain_ = nullptr;
  QCheckBox* terrain_update_ = nullptr;
  QDoubleSpinBox* terrain_spacing_ = nullptr;
  QDoubleSpinBox* angle_floor_deg_ = nullptr;
  QCheckBox* noise_from_session_ = nullptr;
  QDoubleSpinBox* attitude_noise_deg_ = nullptr;
  QDoubleSpinBox* slip_ = nullptr;
  QComboBox* metric_ = nullptr;
  QDoubleSpinBox* voxel_ = nullptr;
  QDoubleSpinBox* max_corr_ = nullptr;
  QPushButton* rerun_ = nullptr;
};

}  // namespace tilam::widgets
