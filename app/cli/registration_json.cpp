#include "cli/registration_json.h"

#include <iomanip>
#include <sstream>

#include "tilam/core/rotation.h"

namespace tilam::cli {

nlohmann::ordered_json matrixJson(const Eigen::Isometry3d& T) {
  nlohmann::ordered_json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({T(r, 0), T(r, 1), T(r, 2), T(r, 3)});
  return rows;
}

PoseError poseError(const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b) {
  const Eigen::Matrix4d delta = T_a.matrix().inverse() * T_b.matrix();
  const Eigen::Matrix3d R = delta.topLeftCorner<3, 3>();
  // atan2 of the sine (from the skew part) and cosine (from the trace): well conditioned near 0 and pi.
  const Eigen::Vector3d axis(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  const double angle = std::atan2(0.5 * axis.norm(), 0.5 * (R.trace() - 1.0));
  return {delta.topRightCorner<3, 1>().norm(), angle * 180.0 / M_PI};
}

nlohmann::ordered_json poseErrorJson(const PoseError& e) {
  return {{"translation_m", e.translation_m}, {"rotation_deg", e.rotation_deg}};
}

nlohmann::ordered_json registrationResultJson(const RegistrationResult& r) {
  nlohmann::ordered_json information = nlohmann::json::array();
  for (int i = 0; i < 6; ++i) {
    nlohmann::ordered_json row = nlohmann::json::array();
    for (int k = 0; k < 6; ++k) row.push_back(r.information(i, k));
    information.push_back(row);
  }
  return {{"T_target_source", matrixJson(r.T_target_source)},
          {"accepted", r.accepted},
          {"rejection_reason", r.rejection_reason},
          {"converged", r.converged},
          {"iterations", r.iterations},
          {"num_source_points", r.num_source_points},
          {"num_target_points", r.num_target_points},
          {"num_inliers", r.num_inliers},
          {"inlier_ratio", r.inlier_ratio},
          {"rms_m", r.rms_m},
          {"final_cost", r.final_cost},
          {"information_order", "rotation (rad), translation (m); right perturbation in the source frame"},
          {"information", information},
          {"information_ratio", r.information_ratio},
          {"preprocess_s", r.preprocess_s},
          {"optimize_s", r.optimize_s}};
}

std::string describeRegistration(const RegistrationResult& r) {
  std::ostringstream s;
  s << std::fixed;
  const Eigen::Matrix4d M = r.T_target_source.matrix();
  s << "T_target_source\n";
  for (int i = 0; i < 4; ++i) {
    s << "  ";
    for (int k = 0; k < 4; ++k) s << std::setw(12) << std::setprecision(6) << M(i, k);
    s << "\n";
  }
  const EulerZYX e = eulerFromRotation(r.T_target_source.linear());
  const Eigen::Vector3d t = r.T_target_source.translation();
  s << std::setprecision(4) << "pose          x " << t.x() << " m, y " << t.y() << " m, z " << t.z() << " m, roll "
    << e.roll_rad * kRadToDeg << " deg, pitch " << e.pitch_rad * kRadToDeg << " deg, yaw " << e.yaw_rad * kRadToDeg
    << " deg\n";
  s << "quality       " << (r.converged ? "converged" : "NOT converged") << " in " << r.iterations
    << " iterations, inliers " << r.num_inliers << "/" << r.num_source_points << " (" << std::setprecision(1)
    << 100.0 * r.inlier_ratio << "%), RMS " << std::setprecision(4) << r.rms_m << " m\n";
  s << "gate          " << (r.accepted ? "accepted" : "REJECTED: " + r.rejection_reason) << "\n";
  s << std::setprecision(1) << "time          " << 1e3 * (r.preprocess_s + r.optimize_s) << " ms (preprocess "
    << 1e3 * r.preprocess_s << ", optimize " << 1e3 * r.optimize_s << ")\n";
  return s.str();
}

}  // namespace tilam::cli
