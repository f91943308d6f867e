#pragma once
// Random outdoor worlds around a path, deterministic from a seed.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "tilam/core/result.h"
#include "tilam/drivers/sim/world.h"

namespace tilam::sim {

/// How generateWorld builds a world. The default is the paper's site: a grassy incline of about 10 deg with
/// gentle hills on it, trees around the path, no wall.
struct WorldConfig {
  // Terrain: an inclined plane plus Gaussian hills, then grass roughness.
  double incline_deg = 10.0;          ///< slope of the underlying plane
  double incline_azimuth_deg = 30.0;  ///< direction of steepest ascent, counter-clockwise from +x
  int num_hills = 6;
  /// Largest slope the hills add to the plane over the tree area (the gradients are vector sums, so the
  /// total slope there stays within incline_deg -/+ about hill_slope_deg). 0: no hills.
  double hill_slope_deg = 4.5;
  /// Multiplies the hills' heights after that scaling (`tilam simulate --relief`): K times the hills' slopes
  /// and so K times the change of the inclination along the path, the terrain's information on position. The
  /// plane's incline, which tells nothing of position, stays.
  double relief = 1.0;
  double hill_sigma_min_m = 2.5;  ///< Gaussian width range of the hills
  double hill_sigma_max_m = 5.0;
  /// Bound of |grass height| (metres); the grass RMS is grass_amplitude_m / sqrt(2 num_grass_waves). 0: none.
  double grass_amplitude_m = 0.02;
  int num_grass_waves = 8;
  double grass_wavelength_min_m = 0.1;
  double grass_wavelength_max_m = 0.5;

  // Trees, placed uniformly in the path's bounding box grown by tree_area_margin_m, away from the path.
  int num_trees = 16;
  double tree_area_margin_m = 4.0;
  double tree_clearance_m = 1.5;  ///< minimum distance from a trunk's surface to the path polyline
  double tree_spacing_m = 2.5;    ///< minimum distance between two trunk axes
  double trunk_radius_min_m = 0.1;
  double trunk_radius_max_m = 0.25;
  double crown_radius_min_m = 1.0;  ///< horizontal semi-axes of the crown ellipsoid
  double crown_radius_max_m = 2.0;
  double crown_half_height_min_m = 0.8;  ///< vertical semi-axis of the crown
  double crown_half_height_max_m = 1.5;
  double crown_clearance_m = 1.8;  ///< lowest point of a crown above the ground at its trunk, at least

  // An optional wall along the far (left) side of the tree area, parallel to the path's start-end chord.
  bool with_wall = false;
  double wall_length_m = 8.0;
  double wall_height_m = 2.5;
  double wall_thickness_m = 0.25;

  [[nodiscard]] Status validate() const;
};

/// Generates the world for `config` around the polyline `path_W` (at least one point), deterministic in
/// (config, seed). The terrain's offset makes h_s(path_W.front()) = 0 (the world origin is at the start).
/// Hills: random centres, widths and signs, scaled so that their largest added slope over the tree area is
/// hill_slope_deg. Grass: num_grass_waves plane waves of equal amplitude, random directions and phases,
/// wavelengths log-uniform in the range. An Error when the config is invalid or the trees do not fit.
Result<World> generateWorld(const WorldConfig& config, std::uint64_t seed, const std::vector<Eigen::Vector2d>& path_W);

}  // namespace tilam::sim
