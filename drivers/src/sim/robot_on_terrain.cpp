#include "tilam/drivers/sim/robot_on_terrain.h"

#include <cmath>

namespace tilam::sim {

Eigen::Isometry3d poseOnTerrain(const World& world, const RobotGeometry& geometry, double x_m, double y_m,
                                double yaw_rad) {
  const Terrain& terrain = world.terrain();
  const double l = geometry.footprint_length_m, w = geometry.footprint_width_m;
  const Eigen::Vector2d forward(std::cos(yaw_rad), std::sin(yaw_rad));
  const Eigen::Vector2d left(-forward.y(), forward.x());

  // Least squares z = c0 + c1 u + c2 v over the 3 x 3 footprint grid.
  Eigen::Matrix<double, 9, 3> A;
  Eigen::Matrix<double, 9, 1> z;
  int row = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j, ++row) {
      const double u = 0.5 * l * i, v = 0.5 * w * (j - 1);
      const Eigen::Vector2d p = Eigen::Vector2d(x_m, y_m) + u * forward + v * left;
      A.row(row) << 1.0, u, v;
      z(row) = terrain.smoothHeight(p.x(), p.y());
    }
  }
  const Eigen::Vector3d c = (A.transpose() * A).ldlt().solve(A.transpose() * z);

  const Eigen::Vector3d x_B = Eigen::Vector3d(forward.x(), forward.y(), c(1)).normalized();
  const Eigen::Vector3d z_B = (Eigen::Vector3d(0.0, 0.0, 1.0) - c(1) * Eigen::Vector3d(forward.x(), forward.y(), 0.0) -
                               c(2) * Eigen::Vector3d(left.x(), left.y(), 0.0))
                                  .normalized();
  Eigen::Isometry3d T_W_B = Eigen::Isometry3d::Identity();
  T_W_B.linear().col(0) = x_B;
  T_W_B.linear().col(1) = z_B.cross(x_B);
  T_W_B.linear().col(2) = z_B;
  T_W_B.translation() = Eigen::Vector3d(x_m, y_m, c(0));
  return T_W_B;
}

}  // namespace tilam::sim
