#include "tilam/core/session.h"

#include <cmath>
#include <string>

namespace tilam {
namespace {

// An error unless lo <= value <= hi (and finite); `what` names the field, e.g. "laser.range_max_m".
Status requireInRange(const char* what, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi)
    return Error(std::string(what) + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], is " +
                 std::to_string(value));
  return Status::ok();
}

Status requirePositive(const char* what, double value) {
  if (!std::isfinite(value) || !(value > 0.0))
    return Error(std::string(what) + " must be a positive number, is " + std::to_string(value));
  return Status::ok();
}

}  // namespace

Status LaserSensor::validate() const {
  TILAM_RETURN_IF_ERROR(requirePositive("laser.range_max_m", range_max_m));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.range_min_m", range_min_m, 0.0, range_max_m));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.range_resolution_m", range_resolution_m, 0.0, 1.0));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.range_noise_m", range_noise_m, 0.0, 1.0));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.beam_min_deg", beam_min_deg, -90.0, 90.0));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.beam_max_deg", beam_max_deg, beam_min_deg, 90.0));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.beam_step_deg", beam_step_deg, 0.01, 10.0));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.turntable_min_deg", turntable_min_deg, -360.0, 360.0));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.turntable_max_deg", turntable_max_deg, turntable_min_deg, 360.0));
  TILAM_RETURN_IF_ERROR(requireInRange("laser.turntable_step_deg", turntable_step_deg, 0.01, 10.0));
  TILAM_RETURN_IF_ERROR(requirePositive("laser.line_rate_hz", line_rate_hz));
  return Status::ok();
}

Status ImuSensor::validate() const {
  TILAM_RETURN_IF_ERROR(requireInRange("imu.rate_hz", rate_hz, 0.1, 10000.0));
  TILAM_RETURN_IF_ERROR(requireInRange("imu.attitude_noise_rad", attitude_noise_rad, 0.0, 1.0));
  TILAM_RETURN_IF_ERROR(requireInRange("imu.rate_noise_rad_s", rate_noise_rad_s, 0.0, 1.0));
  TILAM_RETURN_IF_ERROR(requireInRange("imu.rate_bias_rad_s", rate_bias_rad_s, 0.0, 1.0));
  return Status::ok();
}

Status OdometrySensor::validate() const {
  TILAM_RETURN_IF_ERROR(requireInRange("odometry.rate_hz", rate_hz, 0.1, 10000.0));
  TILAM_RETURN_IF_ERROR(requireInRange("odometry.speed_noise_m_s", speed_noise_m_s, 0.0, 10.0));
  TILAM_RETURN_IF_ERROR(requireInRange("odometry.slip_fraction", slip_fraction, 0.0, 1.0));
  return Status::ok();
}

Status SessionManifest::validate() const {
  if (format_version != kSessionFormatVersion)
    return Error("format_version is " + std::to_string(format_version) + ", this build reads version " +
                 std::to_string(kSessionFormatVersion));
  TILAM_RETURN_IF_ERROR(robot.validate());
  TILAM_RETURN_IF_ERROR(laser.validate());
  TILAM_RETURN_IF_ERROR(imu.validate());
  TILAM_RETURN_IF_ERROR(odometry.validate());
  TILAM_RETURN_IF_ERROR(requireInRange("nominal_speed_m_s", nominal_speed_m_s, 0.0, 100.0));
  if (source.conditions) {
    TILAM_RETURN_IF_ERROR(requireInRange("source.conditions.relief", source.conditions->relief, 0.0, 100.0));
    if (source.conditions->slip_model != "constant" && source.conditions->slip_model != "slope")
      return Error("source.conditions.slip_model is '" + source.conditions->slip_model +
                   "', expected constant or slope");
  }
  for (std::size_t i = 0; i < planned_path_W.size(); ++i) {
    if (!planned_path_W[i].allFinite()) return Error("planned_path[" + std::to_string(i) + "] is not finite");
  }
  for (std::size_t i = 0; i < scans.size(); ++i) {
    const ScanRecord& s = scans[i];
    const std::string where = "scans[" + std::to_string(i) + "]";
    if (s.index != static_cast<int>(i))
      return Error(where + ".index is " + std::to_string(s.index) + ", expected " + std::to_string(i));
    if (!std::isfinite(s.t_s) || !std::isfinite(s.duration_s) || s.duration_s < 0.0)
      return Error(where + ": time_s and duration_s must be finite, duration non-negative");
    if (i > 0 && s.t_s < scans[i - 1].t_s + scans[i - 1].duration_s)
      return Error(where + ".time_s " + std::to_string(s.t_s) + " starts before the previous scan ends");
    if (s.file.empty()) return Error(where + ".file is empty");
    if (s.file.front() == '/' || s.file.find("..") != std::string::npos)
      return Error(where + ".file '" + s.file + "' must be a path inside the session directory");
  }
  return Status::ok();
}

std::optional<Eigen::Isometry3d> groundTruthScanPose(const Session& session, std::size_t index) {
  return interpolatePose(session.ground_truth, session.manifest.scans.at(index).t_s);
}

}  // namespace tilam
