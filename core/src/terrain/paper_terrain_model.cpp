#include "tilam/core/terrain/paper_terrain_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "../settings_check.h"
#include "local_fit.h"

namespace tilam {
namespace {

using terrain_detail::fitLocal;
using terrain_detail::LocalFit;
using terrain_detail::LocalFitOptions;
using terrain_detail::LocalFitScratch;
using terrain_detail::PointBuckets;

// Path points closer than this are one point (a repeated waypoint has no direction).
constexpr double kMinSegmentM = 1e-9;
// Coordinates beyond this are an error (the point buckets span the cloud's bounding box).
constexpr double kMaxCoordinateM = 1e9;

std::string fieldError(const char* field, double value, const char* expected) {
  return core_detail::fieldError("paper terrain settings", field, value, expected);
}

using core_detail::isPositive;

// The x-y path parametrised by horizontal arc length.
class ArcLengthPath {
 public:
  explicit ArcLengthPath(const std::vector<Eigen::Vector2d>& path) {
    for (const Eigen::Vector2d& p : path) {
      if (!points_.empty() && (p - points_.back()).norm() < kMinSegmentM) continue;
      s_.push_back(points_.empty() ? 0.0 : s_.back() + (p - points_.back()).norm());
      points_.push_back(p);
    }
  }
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  Eigen::Vector2d at(double s) const {
    const auto it = std::upper_bound(s_.begin(), s_.end(), s);
    const std::size_t k = std::clamp<std::size_t>(static_cast<std::size_t>(it - s_.begin()), 1, s_.size() - 1);
    const double t = (s - s_[k - 1]) / (s_[k] - s_[k - 1]);
    return points_[k - 1] + std::clamp(t, 0.0, 1.0) * (points_[k] - points_[k - 1]);
  }

 private:
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> s_;
};

// Least-squares line value = intercept + slope * regressor (see the header: constant below min_std).
PaperLinearFit fitLine(const std::vector<double>& regressor, const std::vector<double>& value, double min_std) {
  PaperLinearFit fit;
  const std::size_t n = regressor.size();
  fit.count = n;
  fit.regressor_min = *std::min_element(regressor.begin(), regressor.end());
  fit.regressor_max = *std::max_element(regressor.begin(), regressor.end());
  double mr = 0.0, mv = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    mr += regressor[k];
    mv += value[k];
  }
  mr /= static_cast<double>(n);
  mv /= static_cast<double>(n);
  double srr = 0.0, srv = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    srr += (regressor[k] - mr) * (regressor[k] - mr);
    srv += (regressor[k] - mr) * (value[k] - mv);
  }
  fit.constant = !(std::sqrt(srr / static_cast<double>(n)) >= min_std) || !(srr > 0.0);
  fit.slope = fit.constant ? 0.0 : srv / srr;
  fit.intercept = mv - fit.slope * mr;
  double ssr = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const double r = value[k] - fit(regressor[k]);
    ssr += r * r;
  }
  const std::size_t dof = n - (fit.constant ? 1 : 2);
  fit.sigma = dof > 0 ? std::sqrt(ssr / static_cast<double>(dof)) : 0.0;
  return fit;
}

Status checkFit(const PaperLinearFit& fit, const char* name) {
  if (!std::isfinite(fit.slope) || !std::isfinite(fit.intercept) || !std::isfinite(fit.regressor_min) ||
      !std::isfinite(fit.regressor_max))
    return Error(std::string("paper terrain: ") + name + " has non-finite coefficients");
  if (!(std::isfinite(fit.sigma) && fit.sigma >= 0.0))
    return Error(std::string("paper terrain: ") + name + ".sigma must be a non-negative number");
  if (fit.constant && fit.slope != 0.0)
    return Error(std::string("paper terrain: ") + name + " is marked constant but has a slope");
  return Status::ok();
}

}  // namespace

Status PaperTerrainSettings::validate() const {
  if (!isPositive(step_m)) return Error(fieldError("step_m", step_m, "a positive number of metres"));
  if (!isPositive(corner_radius_m))
    return Error(fieldError("corner_radius_m", corner_radius_m, "a positive number of metres"));
  if (min_points_per_corner < 3)
    return Error(fieldError("min_points_per_corner", min_points_per_corner, "at least 3 (a plane has 3 unknowns)"));
  if (!(min_fit_spread_fraction >= 0.0 && min_fit_spread_fraction <= 0.3))
    return Error(fieldError("min_fit_spread_fraction", min_fit_spread_fraction, "a fraction in [0, 0.3]"));
  if (robust_iterations < 0 || robust_iterations > 10)
    return Error(fieldError("robust_iterations", robust_iterations, "an integer in [0, 10]"));
  if (!isPositive(robust_scale_floor_m))
    return Error(fieldError("robust_scale_floor_m", robust_scale_floor_m, "a positive number of metres"));
  if (min_triangles < 3) return Error(fieldError("min_triangles", min_triangles, "at least 3"));
  if (!(std::isfinite(min_regressor_std_m) && min_regressor_std_m >= 0.0))
    return Error(fieldError("min_regressor_std_m", min_regressor_std_m, "a non-negative number of metres"));
  if (!isPositive(max_distance_from_path_m))
    return Error(fieldError("max_distance_from_path_m", max_distance_from_path_m, "a positive number of metres"));
  if (!std::isfinite(base_height_above_ground_m))
    return Error(fieldError("base_height_above_ground_m", base_height_above_ground_m, "a finite number of metres"));
  return Status::ok();
}

Result<PaperTerrainModel> PaperTerrainModel::build(const PointCloud& ground_W,
                                                   const std::vector<Eigen::Vector2d>& path_W,
                                                   const RobotGeometry& robot, const PaperTerrainSettings& settings) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  if (Status s = robot.validate(); !s) return s.error().withContext("paper terrain");
  if (Status s = ground_W.validate(); !s) return s.error().withContext("paper terrain: ground cloud");
  if (ground_W.empty()) return Error("paper terrain: the ground cloud is empty");
  for (std::size_t k = 0; k < ground_W.size(); ++k)
    if (!(ground_W.points[k].head<2>().cwiseAbs().maxCoeff() <= kMaxCoordinateM))
      return Error("paper terrain: ground point " + std::to_string(k) + " is farther than 1e9 m from the origin");
  for (std::size_t k = 0; k < path_W.size(); ++k)
    if (!path_W[k].allFinite())
      return Error("paper terrain: planned path point " + std::to_string(k) + " is not finite");
  const ArcLengthPath path(path_W);
  const double l = robot.footprint_length_m, half_w = 0.5 * robot.footprint_width_m;
  if (path_W.size() < 2 || path.length() < l) {
    std::ostringstream s;
    s << "paper terrain: the planned path (" << path_W.size() << " points, " << path.length()
      << " m) is shorter than one triangle (l = " << l << " m)";
    return Error(s.str());
  }

  const PointBuckets buckets(ground_W.points, settings.corner_radius_m);
  LocalFitOptions options;
  options.radius_m = settings.corner_radius_m;
  options.min_points = static_cast<std::size_t>(settings.min_points_per_corner);
  options.min_spread_m = settings.min_fit_spread_fraction * settings.corner_radius_m;
  options.robust_iterations = settings.robust_iterations;
  options.robust_scale_floor_m = settings.robust_scale_floor_m;
  std::vector<Eigen::Vector3d> local;
  LocalFitScratch scratch;
  // The corner at x-y point p with its fitted ground height, or empty.
  const auto corner = [&](const Eigen::Vector2d& p) -> std::optional<Eigen::Vector3d> {
    local.clear();
    buckets.gather(p, settings.corner_radius_m, local);
    const LocalFit fit = fitLocal(local, options, scratch);
    if (!fit.ok()) return std::nullopt;
    return Eigen::Vector3d(p.x(), p.y(), fit.height_m);
  };

  std::vector<PaperTriangle> triangles;
  // Triangles at s = k step while A (at s + l) is still on the path (1e-9 m: a whole number of steps counts).
  for (std::size_t k = 0;; ++k) {
    const double s = static_cast<double>(k) * settings.step_m;
    if (s + l > path.length() + 1e-9) break;
    const Eigen::Vector2d b = path.at(s), a = path.at(std::min(s + l, path.length()));
    const Eigen::Vector2d ab = a - b;
    if (ab.norm() < kMinSegmentM) continue;
    const Eigen::Vector2d left = Eigen::Vector2d(-ab.y(), ab.x()).normalized();
    const auto B = corner(b), A = corner(a), C_horizontal = corner(b + half_w * left);
    if (!B || !A || !C_horizontal) continue;
    // Fig. 5: BC is perpendicular to AB on the terrain. Move C onto that perpendicular within the plane of the
    // triangle sampled at the horizontal perpendicular (see the header), and sample its height there.
    const Eigen::Vector3d x_hat = (*A - *B).normalized();
    const Eigen::Vector3d n_hat = x_hat.cross(*C_horizontal - *B).normalized();
    const Eigen::Vector3d y_hat = n_hat.cross(x_hat);
    const auto C = corner(B->head<2>() + half_w * y_hat.head<2>());
    if (!C) continue;

    PaperTriangle tri;
    tri.A_W = *A;
    tri.B_W = *B;
    tri.C_W = *C;
    tri.path_s_m = s;
    tri.theta_rad = std::atan2(ab.y(), ab.x());
    // eq. 8-9 (3D lengths), eq. 6, beta, eq. 7.
    const double BA = (*A - *B).norm(), BC = (*C - *B).norm();
    tri.alpha_rad = std::asin(std::clamp((A->z() - B->z()) / BA, -1.0, 1.0));
    const double beta = std::asin(std::clamp((C->z() - B->z()) / BC, -1.0, 1.0));
    tri.phi_rad = std::asin(std::clamp(std::sin(beta) / std::cos(tri.alpha_rad), -1.0, 1.0));
    triangles.push_back(tri);
  }
  if (triangles.size() < static_cast<std::size_t>(settings.min_triangles)) {
    std::ostringstream s;
    s << "paper terrain: " << triangles.size() << " of the path's triangles have ground points at all corners, "
      << "fewer than min_triangles = " << settings.min_triangles << " (corners need " << settings.min_points_per_corner
      << " points within " << settings.corner_radius_m << " m)";
    return Error(s.str());
  }
  // theta continuous along the path, so that the line does not jump at +-pi.
  for (std::size_t k = 1; k < triangles.size(); ++k)
    triangles[k].theta_rad =
        triangles[k - 1].theta_rad + wrapAngle(triangles[k].theta_rad - triangles[k - 1].theta_rad);

  std::vector<double> x, y, z, theta, alpha, phi;
  for (const PaperTriangle& t : triangles) {
    x.push_back(t.B_W.x());
    y.push_back(t.B_W.y());
    z.push_back(t.B_W.z() + settings.base_height_above_ground_m);
    theta.push_back(t.theta_rad);
    alpha.push_back(t.alpha_rad);
    phi.push_back(t.phi_rad);
  }
  const double min_std = settings.min_regressor_std_m;
  return PaperTerrainModel(std::move(triangles), fitLine(x, theta, min_std), fitLine(y, alpha, min_std),
                           fitLine(z, phi, min_std), robot, settings);
}

Result<PaperTerrainModel> PaperTerrainModel::fromParts(std::vector<PaperTriangle> triangles, const PaperLinearFit& h1,
                                                       const PaperLinearFit& h2, const PaperLinearFit& h3,
                                                       const RobotGeometry& robot,
                                                       const PaperTerrainSettings& settings) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  if (Status s = robot.validate(); !s) return s.error().withContext("paper terrain");
  if (triangles.empty()) return Error("paper terrain: no triangles");
  for (std::size_t k = 0; k < triangles.size(); ++k) {
    const PaperTriangle& t = triangles[k];
    if (!t.A_W.allFinite() || !t.B_W.allFinite() || !t.C_W.allFinite() || !std::isfinite(t.path_s_m) ||
        !std::isfinite(t.theta_rad) || !std::isfinite(t.alpha_rad) || !std::isfinite(t.phi_rad))
      return Error("paper terrain: triangle " + std::to_string(k) + " has non-finite values");
  }
  TILAM_RETURN_IF_ERROR(checkFit(h1, "h1"));
  TILAM_RETURN_IF_ERROR(checkFit(h2, "h2"));
  TILAM_RETURN_IF_ERROR(checkFit(h3, "h3"));
  return PaperTerrainModel(std::move(triangles), h1, h2, h3, robot, settings);
}

PaperTerrainModel::PaperTerrainModel(std::vector<PaperTriangle> triangles, const PaperLinearFit& h1,
                                     const PaperLinearFit& h2, const PaperLinearFit& h3, const RobotGeometry& robot,
                                     const PaperTerrainSettings& settings)
    : triangles_(std::move(triangles)), h1_(h1), h2_(h2), h3_(h3), robot_(robot), settings_(settings) {}

std::optional<TerrainPrediction> PaperTerrainModel::predict(const Eigen::Vector3d& position_W,
                                                            double /*yaw_rad*/) const {
  const double max2 = settings_.max_distance_from_path_m * settings_.max_distance_from_path_m;
  const bool near_path = std::any_of(triangles_.begin(), triangles_.end(), [&](const PaperTriangle& t) {
    return (t.B_W.head<2>() - position_W.head<2>()).squaredNorm() <= max2;
  });
  if (!near_path) return std::nullopt;
  // eq. 11: (theta, alpha, phi) = (h1(x), h2(y), h3(z)); pitch = -alpha.
  TerrainPrediction out;
  out.has_yaw = true;
  out.has_height = false;
  out.attitude = EulerZYX{wrapAngle(h1_(position_W.x())), -h2_(position_W.y()), h3_(position_W.z())};
  out.jacobian(0, 0) = h1_.slope;
  out.jacobian(1, 1) = -h2_.slope;
  out.jacobian(2, 2) = h3_.slope;
  out.sigma = Eigen::Vector4d(h1_.sigma, h2_.sigma, h3_.sigma, 0.0);
  return out;
}

}  // namespace tilam
