#include "tilam/core/rotation.h"

#include <cmath>

namespace tilam {

double wrapAngle(double angle_rad) {
  double a = std::remainder(angle_rad, 2.0 * M_PI);  // [-pi, pi]
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

Eigen::Matrix3d rotationFromEuler(const EulerZYX& e) {
  return (Eigen::AngleAxisd(e.yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(e.pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(e.roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

EulerZYX eulerFromRotation(const Eigen::Matrix3d& R) {
  // R(2,0) = -sin(pitch), hypot(R(0,0), R(1,0)) = cos(pitch) >= 0; R(2,1)/R(2,2) = tan(roll);
  // R(1,0)/R(0,0) = tan(yaw). atan2 keeps pitch well conditioned near +-pi/2, where asin is not.
  EulerZYX e;
  const double cos_pitch = std::hypot(R(0, 0), R(1, 0));
  e.pitch_rad = std::atan2(-R(2, 0), cos_pitch);
  if (cos_pitch < 1e-10) {
    // Gimbal lock: only yaw -/+ roll is observable; put it all in yaw.
    e.roll_rad = 0.0;
    e.yaw_rad = std::atan2(-R(0, 1), R(1, 1));
  } else {
    e.roll_rad = std::atan2(R(2, 1), R(2, 2));
    e.yaw_rad = std::atan2(R(1, 0), R(0, 0));
  }
  e.yaw_rad = wrapAngle(e.yaw_rad);
  e.roll_rad = wrapAngle(e.roll_rad);
  return e;
}

Eigen::Isometry3d makeTransform(const Eigen::Vector3d& translation, const EulerZYX& euler) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = rotationFromEuler(euler);
  T.translation() = translation;
  return T;
}

Eigen::Matrix3d eulerRatesFromBodyRates(const EulerZYX& e) {
  const double sr = std::sin(e.roll_rad), cr = std::cos(e.roll_rad);
  const double cp = std::cos(e.pitch_rad), tp = std::tan(e.pitch_rad);
  Eigen::Matrix3d E;
  // Rows: yaw_dot, pitch_dot, roll_dot; columns: wx, wy, wz.
  E << 0.0, sr / cp, cr / cp,  //
      0.0, cr, -sr,            //
      1.0, sr * tp, cr * tp;
  return E;
}

}  // namespace tilam
