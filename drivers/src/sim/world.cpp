#include "tilam/drivers/sim/world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace tilam::sim {
namespace {

bool finite2(const Eigen::Vector2d& v) { return v.allFinite(); }

// Ray marching over the height field (see World::castRay).
constexpr double kBandEntry_m = 1e-3;      // switch from envelope steps to surface steps this close to the band
constexpr double kMinStep_m = 2e-3;        // smallest step inside the grass band ...
constexpr double kMinStepPerRange = 5e-4;  // ... growing with the distance travelled
constexpr double kBisectionTolerance_m = 1e-5;
constexpr int kMaxMarchSteps = 200000;  // a safety net; sane rays need a few dozen

// The entry distance t > 0 of a ray into a closed vertical cylinder, if before t_best; sets the normal.
bool intersectTrunk(const Tree& tree, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t_best,
                    Eigen::Vector3d& normal) {
  const double ox = o.x() - tree.position_W.x(), oy = o.y() - tree.position_W.y();
  const double r = tree.trunk_radius_m;
  bool hit = false;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > 1e-18) {
    const double b = ox * d.x() + oy * d.y();
    const double c = ox * ox + oy * oy - r * r;
    const double disc = b * b - a * c;
    if (c > 0.0 && disc >= 0.0) {  // c > 0: the origin is outside the infinite cylinder
      const double t = (-b - std::sqrt(disc)) / a;
      const double z = o.z() + t * d.z();
      if (t > 0.0 && t < t_best && z >= tree.trunk_bottom_z_m && z <= tree.trunk_top_z_m) {
        t_best = t;
        normal = Eigen::Vector3d(ox + t * d.x(), oy + t * d.y(), 0.0) / r;
        hit = true;
      }
    }
  }
  if (std::abs(d.z()) > 1e-18) {  // the cap facing the ray
    const bool from_above = d.z() < 0.0;
    const double cap_z = from_above ? tree.trunk_top_z_m : tree.trunk_bottom_z_m;
    const double t = (cap_z - o.z()) / d.z();
    if (t > 0.0 && t < t_best) {
      const double px = ox + t * d.x(), py = oy + t * d.y();
      if (px * px + py * py <= r * r) {
        t_best = t;
        normal = Eigen::Vector3d(0.0, 0.0, from_above ? 1.0 : -1.0);
        hit = true;
      }
    }
  }
  return hit;
}

// The entry distance into an axis-aligned ellipsoid: |(p - c) / radii| = 1.
bool intersectCrown(const Tree& tree, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t_best,
                    Eigen::Vector3d& normal) {
  const Eigen::Vector3d& radii = tree.crown_radii_m;
  if (!(radii.minCoeff() > 0.0)) return false;
  const Eigen::Vector3d os = (o - tree.crown_centre_W).cwiseQuotient(radii);
  const Eigen::Vector3d ds = d.cwiseQuotient(radii);
  const double a = ds.squaredNorm();
  const double b = os.dot(ds);
  const double c = os.squaredNorm() - 1.0;
  if (c <= 0.0) return false;  // origin inside
  const double disc = b * b - a * c;
  if (disc < 0.0) return false;
  const double t = (-b - std::sqrt(disc)) / a;
  if (!(t > 0.0 && t < t_best)) return false;
  t_best = t;
  const Eigen::Vector3d p = o + t * d - tree.crown_centre_W;
  normal = p.cwiseQuotient(radii.cwiseProduct(radii)).normalized();
  return true;
}

// Slab test against the wall box in its own frame.
bool intersectWall(const Wall& wall, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t_best,
                   Eigen::Vector3d& normal) {
  const double c = std::cos(wall.yaw_rad), s = std::sin(wall.yaw_rad);
  const Eigen::Vector3d rel = o - wall.centre_W;
  // R^T with R = Rz(yaw).
  const Eigen::Vector3d ob(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
  const Eigen::Vector3d db(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  double t_enter = -std::numeric_limits<double>::infinity();
  double t_exit = std::numeric_limits<double>::infinity();
  int enter_axis = -1;
  double enter_sign = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double h = wall.half_size_m[i];
    if (std::abs(db[i]) < 1e-18) {
      if (ob[i] < -h || ob[i] > h) return false;
      continue;
    }
    double t0 = (-h - ob[i]) / db[i];
    double t1 = (h - ob[i]) / db[i];
    double sign = -1.0;  // entering through the -h face
    if (t0 > t1) {
      std::swap(t0, t1);
      sign = 1.0;
    }
    if (t0 > t_enter) {
      t_enter = t0;
      enter_axis = i;
      enter_sign = sign;
    }
    t_exit = std::min(t_exit, t1);
  }
  if (enter_axis < 0 || t_enter > t_exit || !(t_enter > 0.0) || !(t_enter < t_best)) return false;
  t_best = t_enter;
  Eigen::Vector3d nb = Eigen::Vector3d::Zero();
  nb[enter_axis] = enter_sign;
  normal = Eigen::Vector3d(c * nb.x() - s * nb.y(), s * nb.x() + c * nb.y(), nb.z());
  return true;
}

}  // namespace

std::string_view toString(SurfaceClass surface) {
  switch (surface) {
    case SurfaceClass::Ground:
      return "ground";
    case SurfaceClass::Trunk:
      return "trunk";
    case SurfaceClass::Crown:
      return "crown";
    case SurfaceClass::Wall:
      return "wall";
  }
  throw std::invalid_argument("toString: unknown SurfaceClass");
}

// ---------------------------------------------------------------------------------------------------------
// Terrain

Terrain::Terrain(double offset_m, const Eigen::Vector2d& incline, std::vector<GaussianHill> hills,
                 std::vector<GrassWave> grass)
    : offset_m_(offset_m), incline_(incline), hills_(std::move(hills)), grass_(std::move(grass)) {
  if (!std::isfinite(offset_m_) || !finite2(incline_))
    throw std::invalid_argument("Terrain: offset and incline must be finite");
  smooth_slope_bound_ = incline_.norm();
  hill_inv_two_sigma2_.reserve(hills_.size());
  for (std::size_t i = 0; i < hills_.size(); ++i) {
    const GaussianHill& hill = hills_[i];
    if (!finite2(hill.centre_W) || !std::isfinite(hill.height_m) || !std::isfinite(hill.sigma_m) ||
        !(hill.sigma_m > 0.0))
      throw std::invalid_argument("Terrain: hill " + std::to_string(i) + " needs finite values and sigma_m > 0");
    hill_inv_two_sigma2_.push_back(1.0 / (2.0 * hill.sigma_m * hill.sigma_m));
    // max over r of |a r / s^2 exp(-r^2 / 2 s^2)| is at r = s: |a| / s * exp(-1/2).
    smooth_slope_bound_ += std::abs(hill.height_m) / hill.sigma_m * std::exp(-0.5);
  }
  for (std::size_t i = 0; i < grass_.size(); ++i) {
    const GrassWave& wave = grass_[i];
    if (!finite2(wave.wavevector_rad_m) || !std::isfinite(wave.amplitude_m) || !std::isfinite(wave.phase_rad) ||
        wave.amplitude_m < 0.0)
      throw std::invalid_argument("Terrain: grass wave " + std::to_string(i) +
                                  " needs finite values and amplitude_m >= 0");
    grass_amplitude_bound_ += wave.amplitude_m;
    grass_slope_bound_ += wave.amplitude_m * wave.wavevector_rad_m.norm();
  }
}

Terrain Terrain::plane(const Eigen::Vector2d& incline, double offset_m) { return Terrain(offset_m, incline, {}, {}); }

double Terrain::smoothHeight(double x_m, double y_m) const {
  double h = offset_m_ + incline_.x() * x_m + incline_.y() * y_m;
  for (std::size_t i = 0; i < hills_.size(); ++i) {
    const double dx = x_m - hills_[i].centre_W.x(), dy = y_m - hills_[i].centre_W.y();
    h += hills_[i].height_m * std::exp(-(dx * dx + dy * dy) * hill_inv_two_sigma2_[i]);
  }
  return h;
}

Eigen::Vector2d Terrain::smoothGradient(double x_m, double y_m) const {
  Eigen::Vector2d g = incline_;
  for (std::size_t i = 0; i < hills_.size(); ++i) {
    const double dx = x_m - hills_[i].centre_W.x(), dy = y_m - hills_[i].centre_W.y();
    const double k = hill_inv_two_sigma2_[i];
    const double e = hills_[i].height_m * std::exp(-(dx * dx + dy * dy) * k);
    g.x() -= 2.0 * k * dx * e;
    g.y() -= 2.0 * k * dy * e;
  }
  return g;
}

double Terrain::grassHeight(double x_m, double y_m) const {
  double h = 0.0;
  for (const GrassWave& w : grass_)
    h += w.amplitude_m * std::sin(w.wavevector_rad_m.x() * x_m + w.wavevector_rad_m.y() * y_m + w.phase_rad);
  return h;
}

Eigen::Vector2d Terrain::grassGradient(double x_m, double y_m) const {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (const GrassWave& w : grass_)
    g += w.amplitude_m * std::cos(w.wavevector_rad_m.x() * x_m + w.wavevector_rad_m.y() * y_m + w.phase_rad) *
         w.wavevector_rad_m;
  return g;
}

double Terrain::height(double x_m, double y_m) const { return smoothHeight(x_m, y_m) + grassHeight(x_m, y_m); }

Eigen::Vector2d Terrain::gradient(double x_m, double y_m) const {
  return smoothGradient(x_m, y_m) + grassGradient(x_m, y_m);
}

// ---------------------------------------------------------------------------------------------------------
// World

World::World(Terrain terrain, std::vector<Tree> trees, std::optional<Wall> wall)
    : terrain_(std::move(terrain)), trees_(std::move(trees)), wall_(std::move(wall)) {
  tree_bounds_.reserve(trees_.size());
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    const Tree& t = trees_[i];
    const std::string where = "World: tree " + std::to_string(i);
    if (!finite2(t.position_W) || !t.crown_centre_W.allFinite() || !t.crown_radii_m.allFinite() ||
        !std::isfinite(t.trunk_radius_m) || !std::isfinite(t.trunk_bottom_z_m) || !std::isfinite(t.trunk_top_z_m))
      throw std::invalid_argument(where + " has non-finite values");
    if (!(t.trunk_radius_m > 0.0) || !(t.trunk_top_z_m > t.trunk_bottom_z_m))
      throw std::invalid_argument(where + " needs trunk_radius_m > 0 and trunk_top_z_m > trunk_bottom_z_m");
    const bool no_crown = t.crown_radii_m.isZero(0.0);
    if (!no_crown && !(t.crown_radii_m.minCoeff() > 0.0))
      throw std::invalid_argument(where + ": crown radii must all be positive, or all zero for no crown");
    double radius = t.trunk_radius_m;
    if (!no_crown)
      radius = std::max(radius, (t.crown_centre_W.head<2>() - t.position_W).norm() +
                                    std::max(t.crown_radii_m.x(), t.crown_radii_m.y()));
    tree_bounds_.push_back({t.position_W, radius});
  }
  if (wall_ && (!wall_->centre_W.allFinite() || !std::isfinite(wall_->yaw_rad) || !wall_->half_size_m.allFinite() ||
                !(wall_->half_size_m.minCoeff() > 0.0)))
    throw std::invalid_argument("World: the wall needs finite values and positive half sizes");
}

std::optional<Hit> World::castRay(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& direction_W,
                                  double max_range_m) const {
  if (!origin_W.allFinite() || !direction_W.allFinite() || std::abs(direction_W.norm() - 1.0) > 1e-6)
    throw std::invalid_argument("World::castRay: the origin must be finite and the direction a unit vector");
  if (!(max_range_m >= 0.0) || std::isnan(max_range_m))
    throw std::invalid_argument("World::castRay: max_range_m must be >= 0");

  const Eigen::Vector3d& o = origin_W;
  const Eigen::Vector3d& d = direction_W;
  double t_best = max_range_m;
  Hit hit;
  bool found = false;

  // Trees: a 2D test of the ray's x-y projection against each tree's bounding circle, then the primitives.
  const double a_xy = d.x() * d.x() + d.y() * d.y();
  for (std::size_t i = 0; i < trees_.size(); ++i) {
    const TreeBounds& bounds = tree_bounds_[i];
    const double ox = o.x() - bounds.centre_W.x(), oy = o.y() - bounds.centre_W.y();
    double t_closest = 0.0;
    if (a_xy > 1e-18) t_closest = std::clamp(-(ox * d.x() + oy * d.y()) / a_xy, 0.0, t_best);
    const double cx = ox + t_closest * d.x(), cy = oy + t_closest * d.y();
    if (cx * cx + cy * cy > bounds.radius_m * bounds.radius_m) continue;
    Eigen::Vector3d normal;
    if (intersectTrunk(trees_[i], o, d, t_best, normal)) {
      found = true;
      hit.surface = SurfaceClass::Trunk;
      hit.object_index = static_cast<int>(i);
      hit.normal_W = normal;
    }
    if (intersectCrown(trees_[i], o, d, t_best, normal)) {
      found = true;
      hit.surface = SurfaceClass::Crown;
      hit.object_index = static_cast<int>(i);
      hit.normal_W = normal;
    }
  }
  if (wall_) {
    Eigen::Vector3d normal;
    if (intersectWall(*wall_, o, d, t_best, normal)) {
      found = true;
      hit.surface = SurfaceClass::Wall;
      hit.object_index = -1;
      hit.normal_W = normal;
    }
  }

  // The terrain, only up to the nearest object.
  if (const std::optional<double> t_ground = castTerrain(o, d, t_best)) {
    found = true;
    t_best = *t_ground;
    hit.surface = SurfaceClass::Ground;
    hit.object_index = -1;
    const Eigen::Vector3d p = o + t_best * d;
    const Eigen::Vector2d g = terrain_.gradient(p.x(), p.y());
    hit.normal_W = Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
  }
  if (!found) return std::nullopt;
  hit.range_m = t_best;
  hit.point_W = o + t_best * d;
  return hit;
}

// f(t) = z(t) - h(x(t), y(t)) along the ray; the first root with f going from > 0 to <= 0.
//
// Rate bound: -f'(t) = grad h . d_xy - d_z <= L |d_xy| - d_z, with L a Lipschitz constant of h. Far from the
// surface we march against the upper envelope h_s + A (A bounds |h_g|), which only needs the cheap smooth
// part: e(t) = z - h_s - A decreases no faster than L_s |d_xy| - d_z, so a step e / (L_s |d_xy| - d_z) never
// crosses the envelope, hence never the surface (sphere tracing over a height field). Inside the band we
// step by f / ((L_s + L_g) |d_xy| - d_z), but at least a minimum step (a few mm, growing with range); when
// a step ends below the surface we bisect. The minimum step can only skip a grass bump that the ray enters
// and leaves within it, i.e. one it clips by less than curvature * step^2 / 8 (well below 0.1 mm for the
// generated grass).
std::optional<double> World::castTerrain(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double max_range_m) const {
  const Terrain& T = terrain_;
  const double d_xy = std::hypot(d.x(), d.y());
  const double amplitude = T.grassAmplitudeBound();
  const double rate_smooth = T.smoothSlopeBound() * d_xy - d.z();
  const double rate_full = (T.smoothSlopeBound() + T.grassSlopeBound()) * d_xy - d.z();
  auto surfaceGap = [&](double t) {
    const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
    return o.z() + t * d.z() - T.height(x, y);
  };
  auto envelopeGap = [&](double t) {
    const double x = o.x() + t * d.x(), y = o.y() + t * d.y();
    return o.z() + t * d.z() - T.smoothHeight(x, y) - amplitude;
  };

  double t = 0.0;
  double f = surfaceGap(0.0);
  if (!(f > 0.0)) return std::nullopt;  // the origin is below the surface
  for (int step = 0; step < kMaxMarchSteps && t < max_range_m; ++step) {
    const double e = envelopeGap(t);
    if (e > kBandEntry_m) {
      if (!(rate_smooth > 0.0)) return std::nullopt;  // the ray rises faster than any slope: never reaches it
      t += e / rate_smooth;
      continue;
    }
    if (!(rate_full > 0.0)) return std::nullopt;
    f = surfaceGap(t);
    const double step_len = std::max(f / rate_full, kMinStep_m + kMinStepPerRange * t);
    const double t_next = std::min(t + step_len, max_range_m);
    const double f_next = surfaceGap(t_next);
    if (f_next <= 0.0) {
      double lo = t, hi = t_next, f_lo = f, f_hi = f_next;
      while (hi - lo > kBisectionTolerance_m) {
        const double mid = 0.5 * (lo + hi);
        const double f_mid = surfaceGap(mid);
        if (f_mid > 0.0) {
          lo = mid;
          f_lo = f_mid;
        } else {
          hi = mid;
          f_hi = f_mid;
        }
      }
      // A final secant step inside the tiny bracket.
      const double root = f_lo - f_hi > 0.0 ? lo + (hi - lo) * f_lo / (f_lo - f_hi) : hi;
      return std::clamp(root, lo, hi);
    }
    t = t_next;
  }
  return std::nullopt;
}

}  // namespace tilam::sim
