#pragma once
// The simulated outdoor world (docs/method.md §Simulator): a smooth hilly terrain with grass roughness, trees (trunks
// with crowns), an optional wall, and fast ray casting against all of it. World frame W: x east, y north,
// z up, metres.

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace tilam::sim {

/// What a ray hit. Values are stable.
enum class SurfaceClass : std::uint8_t {
  Ground = 0,  ///< the terrain surface (grass top)
  Trunk = 1,   ///< a tree trunk
  Crown = 2,   ///< a tree crown
  Wall = 3,    ///< the wall box
};

/// "ground", "trunk", "crown", "wall".
std::string_view toString(SurfaceClass surface);

/// A smooth hill: height_m * exp(-|p - centre_W|^2 / (2 sigma_m^2)); height_m < 0 makes a hollow.
struct GaussianHill {
  Eigen::Vector2d centre_W = Eigen::Vector2d::Zero();  ///< metres
  double height_m = 0.0;
  double sigma_m = 1.0;  ///< > 0
};

/// One plane wave of the grass roughness: amplitude_m * sin(wavevector . p + phase_rad).
struct GrassWave {
  Eigen::Vector2d wavevector_rad_m = Eigen::Vector2d::Zero();  ///< 2 pi / wavelength along the wave direction
  double amplitude_m = 0.0;                                    ///< >= 0
  double phase_rad = 0.0;
};

/// The terrain as an analytic height field over the whole x-y plane.
///
/// Smooth part (the soil, what the wheels stand on):  h_s(p) = offset + incline . p + sum of hills.
/// Grass part (small, high-frequency roughness):      h_g(p) = sum of grass waves, |h_g| <= grassAmplitudeBound().
/// Visible surface (what the laser sees):             h(p) = h_s(p) + h_g(p).
///
/// The wheels ride on the soil under the compliant grass, so the robot's contact uses h_s only (see
/// poseOnTerrain); the laser sees h. Every function is exact (no tables) and thread-safe.
class Terrain {
 public:
  /// Flat ground at z = 0 without grass.
  Terrain() = default;
  /// Throws std::invalid_argument for non-finite values, a hill with sigma_m <= 0 or a negative grass amplitude.
  Terrain(double offset_m, const Eigen::Vector2d& incline, std::vector<GaussianHill> hills,
          std::vector<GrassWave> grass);
  /// The tilted plane z = offset_m + incline . (x, y): no hills, no grass.
  static Terrain plane(const Eigen::Vector2d& incline, double offset_m = 0.0);

  /// h_s(x, y), metres.
  double smoothHeight(double x_m, double y_m) const;
  /// (dh_s/dx, dh_s/dy), dimensionless.
  Eigen::Vector2d smoothGradient(double x_m, double y_m) const;
  /// h_g(x, y), metres.
  double grassHeight(double x_m, double y_m) const;
  /// (dh_g/dx, dh_g/dy).
  Eigen::Vector2d grassGradient(double x_m, double y_m) const;
  /// h = h_s + h_g, the surface the laser sees, metres.
  double height(double x_m, double y_m) const;
  /// Gradient of h.
  Eigen::Vector2d gradient(double x_m, double y_m) const;

  /// An upper bound of |smoothGradient| over the whole plane (Lipschitz constant of h_s).
  double smoothSlopeBound() const noexcept { return smooth_slope_bound_; }
  /// An upper bound of |grassHeight| (metres).
  double grassAmplitudeBound() const noexcept { return grass_amplitude_bound_; }
  /// An upper bound of |grassGradient| (Lipschitz constant of h_g).
  double grassSlopeBound() const noexcept { return grass_slope_bound_; }

  double offset_m() const noexcept { return offset_m_; }
  const Eigen::Vector2d& incline() const noexcept { return incline_; }
  const std::vector<GaussianHill>& hills() const noexcept { return hills_; }
  const std::vector<GrassWave>& grass() const noexcept { return grass_; }

 private:
  double offset_m_ = 0.0;
  Eigen::Vector2d incline_ = Eigen::Vector2d::Zero();
  std::vector<GaussianHill> hills_;
  std::vector<double> hill_inv_two_sigma2_;  // 1 / (2 sigma^2), parallel to hills_
  std::vector<GrassWave> grass_;
  double smooth_slope_bound_ = 0.0;
  double grass_amplitude_bound_ = 0.0;
  double grass_slope_bound_ = 0.0;
};

/// A tree: the trunk is a closed vertical cylinder, the crown an axis-aligned ellipsoid.
struct Tree {
  Eigen::Vector2d position_W = Eigen::Vector2d::Zero();  ///< trunk axis in x-y, metres
  double trunk_radius_m = 0.15;
  double trunk_bottom_z_m = -0.5;  ///< below the terrain, so that the trunk meets the ground on a slope
  double trunk_top_z_m = 3.0;
  Eigen::Vector3d crown_centre_W = Eigen::Vector3d(0.0, 0.0, 3.0);
  Eigen::Vector3d crown_radii_m = Eigen::Vector3d(1.5, 1.5, 1.0);  ///< semi-axes along x, y, z; all 0: no crown
};

/// A box (a wall or a building): axis-aligned in its own frame, which is W turned by yaw_rad about z.
struct Wall {
  Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  Eigen::Vector3d half_size_m = Eigen::Vector3d(4.0, 0.125, 1.5);  ///< half length, half thickness, half height
};

/// The first surface along a ray.
struct Hit {
  double range_m = 0.0;                                 ///< distance from the ray origin
  Eigen::Vector3d point_W = Eigen::Vector3d::Zero();    ///< origin + range * direction
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();  ///< unit outward normal of the surface hit
  SurfaceClass surface = SurfaceClass::Ground;
  int object_index = -1;  ///< index into trees() for Trunk/Crown, else -1
};

/// Terrain, trees and an optional wall. Immutable after construction; every member function is thread-safe.
class World {
 public:
  /// Flat ground, nothing on it.
  World() = default;
  /// Throws std::invalid_argument for a tree or wall with non-positive or non-finite sizes.
  explicit World(Terrain terrain, std::vector<Tree> trees = {}, std::optional<Wall> wall = std::nullopt);

  const Terrain& terrain() const noexcept { return terrain_; }
  const std::vector<Tree>& trees() const noexcept { return trees_; }
  const std::optional<Wall>& wall() const noexcept { return wall_; }

  /// The first surface hit by the ray origin_W + t * direction_W with 0 < t <= max_range_m, or empty.
  ///
  /// Terrain: marching with steps bounded by the Lipschitz constants of h_s and h_g (sphere tracing over a
  /// height field), at least a small minimum step inside the grass band, then bisection to 10 micrometres.
  /// Trees and wall: analytic ray-cylinder, ray-ellipsoid and ray-box intersections with a 2D bounding test
  /// per tree. Solids are seen from outside: a ray starting inside one (or below the terrain) does not hit it.
  /// Throws std::invalid_argument unless |direction_W| = 1 (to 1e-6) and max_range_m >= 0.
  std::optional<Hit> castRay(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& direction_W,
                             double max_range_m) const;

 private:
  struct TreeBounds {
    Eigen::Vector2d centre_W;
    double radius_m;
  };

  std::optional<double> castTerrain(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& direction_W,
                                    double max_range_m) const;

  Terrain terrain_;
  std::vector<Tree> trees_;
  std::vector<TreeBounds> tree_bounds_;  // x-y bounding circle of each tree, parallel to trees_
  std::optional<Wall> wall_;
};

}  // namespace tilam::sim
