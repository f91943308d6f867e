#include "tilam/widgets/parameters_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QPushButton>
#include <QVBoxLayout>

#include "tilam/core/rotation.h"

namespace tilam::widgets {
namespace {

QDoubleSpinBox* spin(double lo, double hi, double step, int decimals, const QString& suffix, const QString& tip) {
  auto* box = new QDoubleSpinBox;
  box->setRange(lo, hi);
  box->setSingleStep(step);
  box->setDecimals(decimals);
  box->setSuffix(suffix);
  box->setToolTip(tip);
  return box;
}

// A spin box keeps its value rounded to its decimals, as Qt rounds it (0.004 rad shows as 0.23 deg, which is
// 0.004014 rad). While `box` still holds what `given` (in the box's unit, `given * unit` in the settings' unit)
// rounds to, the exact `given` stands; a value the user changed is taken as shown.
double fieldValue(const QDoubleSpinBox* box, double given, double unit = 1.0) {
  const double shown_of_given = QString::number(given / unit, 'f', box->decimals()).toDouble();
  return box->value() == shown_of_given ? given : box->value() * unit;
}

}  // namespace

ParametersPanel::ParametersPanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);

  auto* ground = new QGroupBox(tr("Ground separation (eq. 4-5)"));
  auto* ground_form = new QFormLayout(ground);
  limit_dz_ = spin(0.01, 2.0, 0.05, 2, tr(" m"), tr("Largest height step to the last ground point"));
  limit_slope_ = spin(0.05, 3.0, 0.05, 2, QString(), tr("Largest slope (rise over run) to the last ground point"));
  ground_form->addRow(tr("Height step"), limit_dz_);
  ground_form->addRow(tr("Slope"), limit_slope_);
  layout->addWidget(ground);

  auto* terrain = new QGroupBox(tr("Terrain model and EKF"));
  auto* terrain_form = new QFormLayout(terrain);
  terrain_ = new QComboBox;
  terrain_->addItem(tr("surface (fitted grid)"), static_cast<int>(TerrainModelKind::Surface));
  terrain_->addItem(tr("paper (triangles, eq. 6-9)"), static_cast<int>(TerrainModelKind::Paper));
  terrain_update_ = new QCheckBox(tr("terrain constraint on"));
  terrain_spacing_ = spin(0.05, 10.0, 0.1, 2, tr(" m"), tr("Travel between two terrain updates of the EKF"));
  angle_floor_deg_ = spin(0.01, 5.0, 0.05, 2, tr(" deg"), tr("Smallest 1-sigma of the model's pitch and roll"));
  terrain_form->addRow(tr("Model"), terrain_);
  terrain_form->addRow(QString(), terrain_update_);
  terrain_form->addRow(tr("Update every"), terrain_spacing_);
  terrain_form->addRow(tr("Model angle sigma"), angle_floor_deg_);
  noise_from_session_ = new QCheckBox(tr("sensor noise from the session"));
  noise_from_session_->setToolTip(tr("Use the IMU and encoder sigmas recorded in session.json"));
  attitude_noise_deg_ = spin(0.001, 5.0, 0.05, 3, tr(" deg"), tr("IMU attitude noise, 1 sigma"));
  slip_ = spin(0.0, 0.5, 0.01, 3, QString(), tr("Wheel slip, 1 sigma, fraction of the speed"));
  terrain_form->addRow(QString(), noise_from_session_);
  terrain_form->addRow(tr("IMU attitude sigma"), attitude_noise_deg_);
  terrain_form->addRow(tr("Wheel slip"), slip_);
  const auto own_noise = [this](bool from_session) {
    attitude_noise_deg_->setEnabled(!from_session);
    slip_->setEnabled(!from_session);
  };
  connect(noise_from_session_, &QCheckBox::toggled, this, own_noise);
  layout->addWidget(terrain);

  auto* icp = new QGroupBox(tr("ICP"));
  auto* icp_form = new QFormLayout(icp);
  metric_ = new QComboBox;
  metric_->addItem(QStringLiteral("GICP"), static_cast<int>(RegistrationMetric::Gicp));
  metric_->addItem(tr("point-to-plane"), static_cast<int>(RegistrationMetric::PointToPlane));
  metric_->addItem(tr("point-to-point"), static_cast<int>(RegistrationMetric::PointToPoint));
  voxel_ = spin(0.0, 2.0, 0.05, 2, tr(" m"), tr("Voxel edge of the reduction before ICP (0: none)"));
  max_corr_ = spin(0.05, 10.0, 0.1, 2, tr(" m"), tr("Pairs farther apart are not used"));
  icp_form->addRow(tr("Metric"), metric_);
  icp_form->addRow(tr("Voxel"), voxel_);
  icp_form->addRow(tr("Max. distance"), max_corr_);
  layout->addWidget(icp);

  rerun_ = new QPushButton(tr("Re-run"));
  rerun_->setToolTip(tr("Run TILAM, ICP-SLAM and odometry again with these settings (Ctrl+R)"));
  connect(rerun_, &QPushButton::clicked, this, &ParametersPanel::rerunRequested);
  layout->addWidget(rerun_);
  layout->addStretch(1);
  setSettings(PipelineSettings{});
}

PipelineSettings ParametersPanel::settings() const {
  PipelineSettings s = base_;
  s.ground.limit_dz_m = fieldValue(limit_dz_, base_.ground.limit_dz_m);
  s.ground.limit_slope = fieldValue(limit_slope_, base_.ground.limit_slope);
  s.terrain = static_cast<TerrainModelKind>(terrain_->currentData().toInt());
  s.terrain_update = terrain_update_->isChecked();
  s.ekf.terrain_update_spacing_m = fieldValue(terrain_spacing_, base_.ekf.terrain_update_spacing_m);
  s.ekf.terrain_min_angle_sigma_rad = fieldValue(angle_floor_deg_, base_.ekf.terrain_min_angle_sigma_rad, kDegToRad);
  s.ekf_noise_from_session = noise_from_session_->isChecked();
  s.ekf.attitude_noise_rad = fieldValue(attitude_noise_deg_, base_.ekf.attitude_noise_rad, kDegToRad);
  s.ekf.slip_fraction = fieldValue(slip_, base_.ekf.slip_fraction);
  s.registration.metric = static_cast<RegistrationMetric>(metric_->currentData().toInt());
  s.registration.voxel_size_m = fieldValue(voxel_, base_.registration.voxel_size_m);
  s.registration.max_correspondence_m = fieldValue(max_corr_, base_.registration.max_correspondence_m);
  return s;
}

void ParametersPanel::setSettings(const PipelineSettings& s) {
  base_ = s;
  limit_dz_->setValue(s.ground.limit_dz_m);
  limit_slope_->setValue(s.ground.limit_slope);
  terrain_->setCurrentIndex(terrain_->findData(static_cast<int>(s.terrain)));
  terrain_update_->setChecked(s.terrain_update);
  terrain_spacing_->setValue(s.ekf.terrain_update_spacing_m);
  angle_floor_deg_->setValue(s.ekf.terrain_min_angle_sigma_rad / kDegToRad);
  noise_from_session_->setChecked(s.ekf_noise_from_session);
  attitude_noise_deg_->setValue(s.ekf.attitude_noise_rad / kDegToRad);
  slip_->setValue(s.ekf.slip_fraction);
  attitude_noise_deg_->setEnabled(!s.ekf_noise_from_session);
  slip_->setEnabled(!s.ekf_noise_from_session);
  metric_->setCurrentIndex(metric_->findData(static_cast<int>(s.registration.metric)));
  voxel_->setValue(s.registration.voxel_size_m);
  max_corr_->setValue(s.registration.max_correspondence_m);
}

void ParametersPanel::setRunEnabled(bool enabled) { rerun_->setEnabled(enabled); }

}  // namespace tilam::widgets
