#include "tilam/core/robot.h"

#include <cmath>
#include <string>

namespace tilam {

Status RobotGeometry::validate() const {
  if (!(footprint_length_m > 0.0) || !std::isfinite(footprint_length_m))
    return Error("robot: footprint_length_m must be a positive number of metres, is " +
                 std::to_string(footprint_length_m));
  if (!(footprint_width_m > 0.0) || !std::isfinite(footprint_width_m))
    return Error("robot: footprint_width_m must be a positive number of metres, is " +
                 std::to_string(footprint_width_m));
  if (!T_B_L.matrix().allFinite()) return Error("robot: T_B_L has non-finite entries");
  const Eigen::Matrix3d R = T_B_L.linear();
  if (!(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() < 0.0)
    return Error("robot: the rotation of T_B_L is not a proper rotation");
  return Status::ok();
}

}  // namespace tilam
