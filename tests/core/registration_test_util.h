#pragma once
// Fixtures shared by the registration tests: seeded random clouds and a synthetic structured scene.

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "tilam/core/point_cloud.h"

namespace tilam::test {

/// n points uniform in the cube [-half, half]^3.
inline std::vector<Eigen::Vector3d> uniformPoints(std::size_t n, double half, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half, half);
  std::vector<Eigen::Vector3d> out(n);
  for (auto& p : out) p = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return out;
}

/// A scene that constrains all six degrees of freedom: a ground plane, three walls, two spheres and a pole,
/// sampled uniformly by area (about `n` points) with Gaussian noise of sigma_m.
inline PointCloud structuredScene(std::size_t n, std::uint32_t seed, double sigma_m = 0.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  PointCloud cloud;
  cloud.points.reserve(n + 16);
  const auto add = [&](const Eigen::Vector3d& p) {
    cloud.points.push_back(p + sigma_m * Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
  };
  // Shares of the points: ground 40 %, walls 36 %, spheres 16 %, pole 8 %.
  const auto count = [n](double share) { return static_cast<std::size_t>(share * static_cast<double>(n)); };
  for (std::size_t i = 0; i < count(0.40); ++i) add({-10.0 + 20.0 * u(rng), -10.0 + 20.0 * u(rng), 0.0});
  for (std::size_t i = 0; i < count(0.14); ++i) add({10.0, -10.0 + 20.0 * u(rng), 3.0 * u(rng)});
  for (std::size_t i = 0; i < count(0.12); ++i) add({-10.0 + 14.0 * u(rng), 10.0, 2.5 * u(rng)});
  for (std::size_t i = 0; i < count(0.10); ++i) add({-6.0 + 10.0 * u(rng), -8.0, 0.5 + 1.5 * u(rng)});
  const auto sphere = [&](const Eigen::Vector3d& c, double r, std::size_t m) {
    for (std::size_t i = 0; i < m; ++i) {
      const double z = -1.0 + 2.0 * u(rng);
      const double phi = 2.0 * M_PI * u(rng);
      const double s = std::sqrt(1.0 - z * z);
      add(c + r * Eigen::Vector3d(s * std::cos(phi), s * std::sin(phi), z));
    }
  };
  sphere({3.0, 4.0, 1.0}, 1.0, count(0.09));
  sphere({-4.0, -2.0, 0.7}, 0.7, count(0.07));
  for (std::size_t i = 0; i < count(0.08); ++i) {
    const double phi = 2.0 * M_PI * u(rng);
    add({-1.0 + 0.3 * std::cos(phi), 6.0 + 0.3 * std::sin(phi), 4.0 * u(rng)});
  }
  return cloud;
}

/// A rigid transform from a translation and an axis-angle rotation (axis normalised here).
inline Eigen::Isometry3d makeRigid(const Eigen::Vector3d& t, const Eigen::Vector3d& axis, double angle_rad) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

/// Translation (m) and rotation (rad) of A^-1 B.
inline double translationError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return (A.inverse() * B).translation().norm();
}
inline double rotationError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return Eigen::AngleAxisd((A.inverse() * B).linear()).angle();
}

}  // namespace tilam::test
