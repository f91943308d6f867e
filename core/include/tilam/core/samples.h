#pragma once
// Proprioceptive samples: IMU and wheel odometry.

#include <vector>

#include "tilam/core/rotation.h"

namespace tilam {

/// One IMU sample: attitude of the base in the world (convention of rotation.h) and body angular rates.
struct ImuSample {
  double t_s = 0.0;
  EulerZYX attitude;                                       ///< yaw, pitch, roll, radians
  Eigen::Vector3d rate_B_rad_s = Eigen::Vector3d::Zero();  ///< (wx, wy, wz) about the base axes
};

/// One wheel-encoder sample: forward speed of the base along x_B.
struct OdometrySample {
  double t_s = 0.0;
  double speed_m_s = 0.0;
};

}  // namespace tilam
