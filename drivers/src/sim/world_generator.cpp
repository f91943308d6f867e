#include "tilam/drivers/sim/world_generator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "noise.h"
#include "tilam/core/rotation.h"

namespace tilam::sim {
namespace {

Status requireRange(const char* what, double value, double lo, double hi) {
  if (!std::isfinite(value) || value < lo || value > hi)
    return Error(std::string("world.") + what + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "], is " + std::to_string(value));
  return Status::ok();
}

Status requireCount(const char* what, int value, int lo, int hi) {
  if (value < lo || value > hi)
    return Error(std::string("world.") + what + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "], is " + std::to_string(value));
  return Status::ok();
}

double distanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double u = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + u * ab)).norm();
}

double distanceToPolyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& path) {
  if (path.size() == 1) return (p - path.front()).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) best = std::min(best, distanceToSegment(p, path[i], path[i + 1]));
  return best;
}

// Distance from p to the wall's x-y rectangle (0 inside).
double distanceToWall(const Eigen::Vector2d& p, const Wall& wall) {
  const double c = std::cos(wall.yaw_rad), s = std::sin(wall.yaw_rad);
  const Eigen::Vector2d rel = p - wall.centre_W.head<2>();
  const Eigen::Vector2d local(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y());
  const Eigen::Vector2d outside = (local.cwiseAbs() - wall.half_size_m.head<2>()).cwiseMax(0.0);
  return outside.norm();
}

struct Box2 {
  Eigen::Vector2d min;
  Eigen::Vector2d max;
};

Box2 boundingBox(const std::vector<Eigen::Vector2d>& path, double margin) {
  Box2 box{path.front(), path.front()};
  for (const Eigen::Vector2d& p : path) {
    box.min = box.min.cwiseMin(p);
    box.max = box.max.cwiseMax(p);
  }
  box.min.array() -= margin;
  box.max.array() += margin;
  return box;
}

}  // namespace

Status WorldConfig::validate() const {
  TILAM_RETURN_IF_ERROR(requireRange("incline_deg", incline_deg, 0.0, 45.0));
  TILAM_RETURN_IF_ERROR(requireRange("incline_azimuth_deg", incline_azimuth_deg, -360.0, 360.0));
  TILAM_RETURN_IF_ERROR(requireCount("num_hills", num_hills, 0, 100));
  TILAM_RETURN_IF_ERROR(requireRange("hill_slope_deg", hill_slope_deg, 0.0, 30.0));
  TILAM_RETURN_IF_ERROR(requireRange("relief", relief, 0.0, 10.0));
  TILAM_RETURN_IF_ERROR(requireRange("hill_sigma_min_m", hill_sigma_min_m, 0.1, 1000.0));
  TILAM_RETURN_IF_ERROR(requireRange("hill_sigma_max_m", hill_sigma_max_m, hill_sigma_min_m, 1000.0));
  TILAM_RETURN_IF_ERROR(requireRange("grass_amplitude_m", grass_amplitude_m, 0.0, 0.2));
  TILAM_RETURN_IF_ERROR(requireCount("num_grass_waves", num_grass_waves, 0, 64));
  TILAM_RETURN_IF_ERROR(requireRange("grass_wavelength_min_m", grass_wavelength_min_m, 0.01, 100.0));
  TILAM_RETURN_IF_ERROR(requireRange("grass_wavelength_max_m", grass_wavelength_max_m, grass_wavelength_min_m, 100.0));
  TILAM_RETURN_IF_ERROR(requireCount("num_trees", num_trees, 0, 10000));
  TILAM_RETURN_IF_ERROR(requireRange("tree_area_margin_m", tree_area_margin_m, 0.0, 1000.0));
  TILAM_RETURN_IF_ERROR(requireRange("tree_clearance_m", tree_clearance_m, 0.0, 100.0));
  TILAM_RETURN_IF_ERROR(requireRange("tree_spacing_m", tree_spacing_m, 0.0, 100.0));
  TILAM_RETURN_IF_ERROR(requireRange("trunk_radius_min_m", trunk_radius_min_m, 0.01, 5.0));
  TILAM_RETURN_IF_ERROR(requireRange("trunk_radius_max_m", trunk_radius_max_m, trunk_radius_min_m, 5.0));
  TILAM_RETURN_IF_ERROR(requireRange("crown_radius_min_m", crown_radius_min_m, 0.05, 50.0));
  TILAM_RETURN_IF_ERROR(requireRange("crown_radius_max_m", crown_radius_max_m, crown_radius_min_m, 50.0));
  TILAM_RETURN_IF_ERROR(requireRange("crown_half_height_min_m", crown_half_height_min_m, 0.05, 50.0));
  TILAM_RETURN_IF_ERROR(
      requireRange("crown_half_height_max_m", crown_half_height_max_m, crown_half_height_min_m, 50.0));
  TILAM_RETURN_IF_ERROR(requireRange("crown_clearance_m", crown_clearance_m, 0.0, 100.0));
  TILAM_RETURN_IF_ERROR(requireRange("wall_length_m", wall_length_m, 0.01, 1000.0));
  TILAM_RETURN_IF_ERROR(requireRange("wall_height_m", wall_height_m, 0.01, 100.0));
  TILAM_RETURN_IF_ERROR(requireRange("wall_thickness_m", wall_thickness_m, 0.01, 100.0));
  return Status::ok();
}

Result<World> generateWorld(const WorldConfig& config, std::uint64_t seed, const std::vector<Eigen::Vector2d>& path_W) {
  TILAM_RETURN_IF_ERROR(config.validate());
  if (path_W.empty()) return Error("generateWorld: the path has no points");
  for (const Eigen::Vector2d& p : path_W)
    if (!p.allFinite()) return Error("generateWorld: the path has a non-finite point");

  // Separate generators per part, so that e.g. changing the number of trees leaves the terrain alone.
  detail::SplitMix64 rng_hills(detail::mix64(seed ^ 0x68696C6C73ULL));  // "hills"
  detail::SplitMix64 rng_grass(detail::mix64(seed ^ 0x6772617373ULL));  // "grass"
  detail::SplitMix64 rng_trees(detail::mix64(seed ^ 0x7472656573ULL));  // "trees"

  const Box2 tree_area = boundingBox(path_W, config.tree_area_margin_m);

  // The incline and the hills.
  const double incline_az = config.incline_azimuth_deg * kDegToRad;
  const Eigen::Vector2d incline =
      std::tan(config.incline_deg * kDegToRad) * Eigen::Vector2d(std::cos(incline_az), std::sin(incline_az));
  std::vector<GaussianHill> hills;
  if (config.hill_slope_deg > 0.0) {
    const Box2 hill_area = boundingBox(path_W, config.tree_area_margin_m + config.hill_sigma_max_m);
    for (int i = 0; i < config.num_hills; ++i) {
      GaussianHill hill;
      hill.centre_W.x() = rng_hills.uniform(hill_area.min.x(), hill_area.max.x());
      hill.centre_W.y() = rng_hills.uniform(hill_area.min.y(), hill_area.max.y());
      hill.sigma_m = rng_hills.uniform(config.hill_sigma_min_m, config.hill_sigma_max_m);
      const double sign = rng_hills.uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0;
      hill.height_m = sign * rng_hills.uniform(0.5, 1.0);
      hills.push_back(hill);
    }
    // Scale to the requested largest added slope, measured on a 0.25 m grid over the tree area.
    const Terrain unscaled(0.0, Eigen::Vector2d::Zero(), hills, {});
    double max_slope = 0.0;
    constexpr double kGrid_m = 0.25;
    for (double x = tree_area.min.x(); x <= tree_area.max.x(); x += kGrid_m)
      for (double y = tree_area.min.y(); y <= tree_area.max.y(); y += kGrid_m)
        max_slope = std::max(max_slope, unscaled.smoothGradient(x, y).norm());
    if (max_slope > 0.0) {
      const double scale = config.relief * std::tan(config.hill_slope_deg * kDegToRad) / max_slope;
      for (GaussianHill& hill : hills) hill.height_m *= scale;
    } else {
      hills.clear();
    }
  }

  // Grass.
  std::vector<GrassWave> grass;
  if (config.grass_amplitude_m > 0.0) {
    const double log_min = std::log(config.grass_wavelength_min_m), log_max = std::log(config.grass_wavelength_max_m);
    for (int i = 0; i < config.num_grass_waves; ++i) {
      GrassWave wave;
      const double wavelength = std::exp(rng_grass.uniform(log_min, log_max));
      const double direction = rng_grass.uniform(0.0, 2.0 * M_PI);
      wave.wavevector_rad_m = (2.0 * M_PI / wavelength) * Eigen::Vector2d(std::cos(direction), std::sin(direction));
      wave.phase_rad = rng_grass.uniform(0.0, 2.0 * M_PI);
      wave.amplitude_m = config.grass_amplitude_m / config.num_grass_waves;
      grass.push_back(wave);
    }
  }

  // The origin of W is at the start of the path: h_s(start) = 0.
  const Terrain zero_offset(0.0, incline, hills, {});
  const double offset = -zero_offset.smoothHeight(path_W.front().x(), path_W.front().y());
  Terrain terrain(offset, incline, std::move(hills), std::move(grass));

  // The wall, along the left side of the tree area, parallel to the start-end chord.
  std::optional<Wall> wall;
  if (config.with_wall) {
    Eigen::Vector2d along = path_W.back() - path_W.front();
    along = along.norm() > 1e-9 ? along.normalized() : Eigen::Vector2d::UnitX();
    const Eigen::Vector2d left(-along.y(), along.x());
    double max_left = 0.0;
    for (const Eigen::Vector2d& p : path_W) max_left = std::max(max_left, (p - path_W.front()).dot(left));
    const Eigen::Vector2d mid = 0.5 * (path_W.front() + path_W.back());
    const Eigen::Vector2d centre =
        mid + left * (max_left - (mid - path_W.front()).dot(left) + config.tree_area_margin_m);
    Wall w;
    w.yaw_rad = std::atan2(along.y(), along.x());
    // From below the lowest ground under the wall to wall_height_m above the highest.
    double z_lo = std::numeric_limits<double>::infinity(), z_hi = -z_lo;
    const double half_len = 0.5 * config.wall_length_m, half_thick = 0.5 * config.wall_thickness_m;
    for (int i = 0; i <= 40; ++i) {
      for (int j = -1; j <= 1; ++j) {
        const Eigen::Vector2d p = centre + along * (half_len * (i / 20.0 - 1.0)) + left * (half_thick * j);
        const double h = terrain.smoothHeight(p.x(), p.y());
        z_lo = std::min(z_lo, h);
        z_hi = std::max(z_hi, h);
      }
    }
    z_lo -= 0.5 + terrain.grassAmplitudeBound();
    z_hi += config.wall_height_m;
    w.centre_W = Eigen::Vector3d(centre.x(), centre.y(), 0.5 * (z_lo + z_hi));
    w.half_size_m = Eigen::Vector3d(half_len, half_thick, 0.5 * (z_hi - z_lo));
    wall = w;
  }

  // Trees by rejection sampling.
  std::vector<Tree> trees;
  const int max_attempts = 2000 + 1000 * config.num_trees;
  for (int attempt = 0; attempt < max_attempts && static_cast<int>(trees.size()) < config.num_trees; ++attempt) {
    const Eigen::Vector2d p(rng_trees.uniform(tree_area.min.x(), tree_area.max.x()),
                            rng_trees.uniform(tree_area.min.y(), tree_area.max.y()));
    const double r = rng_trees.uniform(config.trunk_radius_min_m, config.trunk_radius_max_m);
    const double crown_rx = rng_trees.uniform(config.crown_radius_min_m, config.crown_radius_max_m);
    const double crown_ry = rng_trees.uniform(config.crown_radius_min_m, config.crown_radius_max_m);
    const double crown_rz = rng_trees.uniform(config.crown_half_height_min_m, config.crown_half_height_max_m);
    const double crown_lift = rng_trees.uniform(0.0, 1.0);
    if (distanceToPolyline(p, path_W) - r < config.tree_clearance_m) continue;
    if (wall && distanceToWall(p, *wall) - r < 1.0) continue;
    const bool crowded = std::any_of(trees.begin(), trees.end(),
                                     [&](const Tree& t) { return (t.position_W - p).norm() < config.tree_spacing_m; });
    if (crowded) continue;
    Tree tree;
    tree.position_W = p;
    tree.trunk_radius_m = r;
    const double ground = terrain.smoothHeight(p.x(), p.y());
    // Buried deeper than the ground can drop across the trunk.
    tree.trunk_bottom_z_m = ground - 0.5 - r * terrain.smoothSlopeBound() - terrain.grassAmplitudeBound();
    tree.crown_radii_m = Eigen::Vector3d(crown_rx, crown_ry, crown_rz);
    tree.crown_centre_W = Eigen::Vector3d(p.x(), p.y(), ground + config.crown_clearance_m + crown_rz + crown_lift);
    tree.trunk_top_z_m = tree.crown_centre_W.z();  // the trunk reaches into the crown
    trees.push_back(tree);
  }
  if (static_cast<int>(trees.size()) < config.num_trees)
    return Error("generateWorld: could place only " + std::to_string(trees.size()) + " of " +
                 std::to_string(config.num_trees) + " trees; lower num_trees, tree_spacing_m or tree_clearance_m");

  return World(std::move(terrain), std::move(trees), wall);
}

}  // namespace tilam::sim
