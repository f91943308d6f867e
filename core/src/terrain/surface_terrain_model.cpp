#include "tilam/core/terrain/surface_terrain_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <Eigen/LU>

#include "../settings_check.h"
#include "local_fit.h"
#include "tilam/core/rotation.h"

namespace tilam {
namespace {

using terrain_detail::fitLocal;
using terrain_detail::LocalFit;
using terrain_detail::LocalFitOptions;
using terrain_detail::LocalFitScratch;
using terrain_detail::PointBuckets;

// Growth of the fit radius per attempt when a node is filled.
constexpr double kFillRadiusGrowth = 1.5;

std::string fieldError(const char* field, double value, const char* expected) {
  return core_detail::fieldError("surface terrain settings", field, value, expected);
}

using core_detail::isNonNegative;
using core_detail::isPositive;

// The cubic Hermite basis on [0, 1] and its first and second derivatives, ordered as the weights of
// (value at 0, value at 1, derivative at 0, derivative at 1).
struct HermiteBasis {
  double v[4], d[4], dd[4];
};

HermiteBasis hermiteBasis(double t) {
  const double t2 = t * t, t3 = t2 * t;
  return HermiteBasis{{2 * t3 - 3 * t2 + 1, -2 * t3 + 3 * t2, t3 - 2 * t2 + t, t3 - t2},
                      {6 * t2 - 6 * t, -6 * t2 + 6 * t, 3 * t2 - 4 * t + 1, 3 * t2 - 2 * t},
                      {12 * t - 6, -12 * t + 6, 6 * t - 4, 6 * t - 2}};
}

}  // namespace

const char* toString(TerrainNodeState state) {
  switch (state) {
    case TerrainNodeState::Uncovered:
      return "uncovered";
    case TerrainNodeState::Measured:
      return "measured";
    case TerrainNodeState::Filled:
      return "filled";
  }
  return "?";
}

Status SurfaceTerrainSettings::validate() const {
  if (!isPositive(cell_size_m)) return Error(fieldError("cell_size_m", cell_size_m, "a positive number of metres"));
  if (!isPositive(fit_radius_m)) return Error(fieldError("fit_radius_m", fit_radius_m, "a positive number of metres"));
  if (fit_degree != 1 && fit_degree != 2)
    return Error(fieldError("fit_degree", fit_degree, "1 (plane) or 2 (quadratic)"));
  const int unknowns = fit_degree == 1 ? 3 : 6;
  if (min_points_per_fit < unknowns)
    return Error(fieldError(
        "min_points_per_fit", min_points_per_fit,
        fit_degree == 1 ? "at least 3 (a plane has 3 unknowns)" : "at least 6 (a quadratic has 6 unknowns)"));
  // The weighted standard deviation of points spread evenly over the kernel is R / sqrt(8) = 0.35 R.
  if (!(min_fit_spread_fraction >= 0.0 && min_fit_spread_fraction <= 0.3))
    return Error(fieldError("min_fit_spread_fraction", min_fit_spread_fraction, "a fraction in [0, 0.3]"));
  if (robust_iterations < 0 || robust_iterations > 10)
    return Error(fieldError("robust_iterations", robust_iterations, "an integer in [0, 10]"));
  if (!isPositive(robust_scale_floor_m))
    return Error(fieldError("robust_scale_floor_m", robust_scale_floor_m, "a positive number of metres"));
  if (!isNonNegative(max_fill_distance_m))
    return Error(fieldError("max_fill_distance_m", max_fill_distance_m, "a non-negative number of metres"));
  if (!isNonNegative(fill_slope_sigma_rad))
    return Error(fieldError("fill_slope_sigma_rad", fill_slope_sigma_rad, "a non-negative number of radians"));
  if (!std::isfinite(base_height_above_ground_m))
    return Error(fieldError("base_height_above_ground_m", base_height_above_ground_m, "a finite number of metres"));
  if (max_grid_nodes < 4)
    return Error(fieldError("max_grid_nodes", static_cast<double>(max_grid_nodes), "at least 4 (2 x 2 nodes)"));
  return Status::ok();
}

Status SurfaceTerrainGrid::validate() const {
  if (nx < 2 || ny < 2)
    return Error("surface terrain grid: " + std::to_string(nx) + " x " + std::to_string(ny) +
                 " nodes, expected at least 2 x 2");
  if (!isPositive(cell_size_m)) return Error("surface terrain grid: cell_size_m must be a positive number of metres");
  if (!origin_W.allFinite()) return Error("surface terrain grid: origin_W has non-finite coordinates");
  const std::size_t n = size();
  const auto checkSize = [n](std::size_t actual, const char* name) -> Status {
    if (actual != n)
      return Error(std::string("surface terrain grid: ") + name + " has " + std::to_string(actual) +
                   " values, expected nx * ny = " + std::to_string(n));
    return Status::ok();
  };
  TILAM_RETURN_IF_ERROR(checkSize(height_m.size(), "height_m"));
  TILAM_RETURN_IF_ERROR(checkSize(state.size(), "state"));
  TILAM_RETURN_IF_ERROR(checkSize(fit_rms_m.size(), "fit_rms_m"));
  TILAM_RETURN_IF_ERROR(checkSize(point_count.size(), "point_count"));
  TILAM_RETURN_IF_ERROR(checkSize(height_sigma_m.size(), "height_sigma_m"));
  TILAM_RETURN_IF_ERROR(checkSize(slope_sigma_rad.size(), "slope_sigma_rad"));
  for (std::size_t k = 0; k < n; ++k) {
    const std::string where = "surface terrain grid: node (" + std::to_string(k % static_cast<std::size_t>(nx)) + ", " +
                              std::to_string(k / static_cast<std::size_t>(nx)) + ")";
    if (static_cast<int>(state[k]) > static_cast<int>(TerrainNodeState::Filled))
      return Error(where + ": unknown state " + std::to_string(static_cast<int>(state[k])));
    if (!std::isfinite(height_m[k])) return Error(where + ": non-finite height");
    if (!isNonNegative(fit_rms_m[k])) return Error(where + ": fit_rms_m must be a non-negative number");
    if (!isNonNegative(height_sigma_m[k])) return Error(where + ": height_sigma_m must be a non-negative number");
    if (!isNonNegative(slope_sigma_rad[k])) return Error(where + ": slope_sigma_rad must be a non-negative number");
  }
  return Status::ok();
}

Result<SurfaceTerrainModel> SurfaceTerrainModel::build(const PointCloud& ground_W, const RobotGeometry& robot,
                                                       const SurfaceTerrainSettings& settings) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  if (Status s = robot.validate(); !s) return s.error().withContext("surface terrain");
  if (Status s = ground_W.validate(); !s) return s.error().withContext("surface terrain: ground cloud");
  if (ground_W.empty()) return Error("surface terrain: the ground cloud is empty");
  if (ground_W.size() > std::numeric_limits<std::uint32_t>::max())
    return Error("surface terrain: more than 2^32 ground points");

  // The grid: the points' x-y bounding box grown by the fill distance, node (0, 0) at its lower-left corner.
  Eigen::Vector2d lo = ground_W.points.front().head<2>(), hi = lo;
  for (const Eigen::Vector3d& p : ground_W.points) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const double c = settings.cell_size_m;
  const double margin = settings.max_fill_distance_m;
  const Eigen::Vector2d extent = (hi - lo).array() + 2.0 * margin;
  const double nx_d = std::max(2.0, std::ceil(extent.x() / c) + 1.0);
  const double ny_d = std::max(2.0, std::ceil(extent.y() / c) + 1.0);
  if (nx_d * ny_d > static_cast<double>(settings.max_grid_nodes) ||
      std::max(nx_d, ny_d) > static_cast<double>(std::numeric_limits<int>::max())) {
    std::ostringstream s;
    s << "surface terrain: the ground points span " << hi.x() - lo.x() << " m x " << hi.y() - lo.y() << " m: a grid of "
      << nx_d << " x " << ny_d << " nodes of " << c << " m exceeds max_grid_nodes = " << settings.max_grid_nodes;
    return Error(s.str());
  }

  SurfaceTerrainGrid grid;
  grid.origin_W = lo.array() - margin;
  grid.cell_size_m = c;
  grid.nx = static_cast<int>(nx_d);
  grid.ny = static_cast<int>(ny_d);
  const std::size_t n = grid.size();
  grid.height_m.assign(n, 0.0);
  grid.state.assign(n, TerrainNodeState::Uncovered);
  grid.fit_rms_m.assign(n, 0.0);
  grid.point_count.assign(n, 0);
  grid.height_sigma_m.assign(n, 0.0);
  grid.slope_sigma_rad.assign(n, 0.0);

  const PointBuckets buckets(ground_W.points, c);
  LocalFitOptions options;
  options.radius_m = settings.fit_radius_m;
  options.min_points = static_cast<std::size_t>(settings.min_points_per_fit);
  // Absolute, from the base radius: a fill fit may extrapolate from points on one side of the node.
  options.min_spread_m = settings.min_fit_spread_fraction * settings.fit_radius_m;
  options.robust_iterations = settings.robust_iterations;
  options.robust_scale_floor_m = settings.robust_scale_floor_m;
  options.quadratic = settings.fit_degree == 2;
  const double R = settings.fit_radius_m;
  const double R_max = R + settings.max_fill_distance_m;

  tbb::parallel_for(tbb::blocked_range<int>(0, grid.ny), [&](const tbb::blocked_range<int>& rows) {
    std::vector<Eigen::Vector3d> local;
    LocalFitScratch scratch;
    for (int j = rows.begin(); j < rows.end(); ++j) {
      for (int i = 0; i < grid.nx; ++i) {
        const std::size_t k = grid.index(i, j);
        const Eigen::Vector2d centre = grid.nodePosition(i, j);
        local.clear();
        buckets.gather(centre, R, local);
        LocalFitOptions o = options;
        LocalFit fit = fitLocal(local, o, scratch);
        grid.point_count[k] = static_cast<std::uint32_t>(fit.count);
        if (fit.ok()) {
          grid.state[k] = TerrainNodeState::Measured;
        } else {
          // Fill: the same fit over growing radii, while the node is within max_fill_distance_m of a point.
          const double nearest = buckets.nearestWithin(centre, settings.max_fill_distance_m);
          if (!(nearest <= settings.max_fill_distance_m)) continue;
          local.clear();
          buckets.gather(centre, R_max, local);
          // The first radius reaches fit_radius_m past the nearest point; smaller ones cannot succeed often.
          for (double r = std::max(R * kFillRadiusGrowth, nearest + R);; r *= kFillRadiusGrowth) {
            o.radius_m = std::min(r, R_max);
            fit = fitLocal(local, o, scratch);
            if (fit.ok() || o.radius_m >= R_max) break;
          }
          if (!fit.ok()) continue;
          grid.state[k] = TerrainNodeState::Filled;
          grid.point_count[k] = static_cast<std::uint32_t>(fit.count);
          const double extra_h = settings.fill_slope_sigma_rad * nearest;
          fit.height_sigma_m = std::hypot(fit.height_sigma_m, extra_h);
          fit.slope_sigma_rad = std::hypot(fit.slope_sigma_rad, settings.fill_slope_sigma_rad);
        }
        grid.height_m[k] = fit.height_m;
        grid.fit_rms_m[k] = fit.rms_m;
        grid.height_sigma_m[k] = fit.height_sigma_m;
        grid.slope_sigma_rad[k] = fit.slope_sigma_rad;
      }
    }
  });

  SurfaceTerrainModel model(std::move(grid), robot, settings);
  bool any_cell = false;
  for (int j = 0; j + 1 < model.grid_.ny && !any_cell; ++j)
    for (int i = 0; i + 1 < model.grid_.nx && !any_cell; ++i)
      any_cell = model.isCovered(i, j) && model.isCovered(i + 1, j) && model.isCovered(i, j + 1) &&
                 model.isCovered(i + 1, j + 1);
  if (!any_cell) {
    std::ostringstream s;
    s << "surface terrain: " << ground_W.size() << " ground points cover no grid cell (a node needs "
      << settings.min_points_per_fit << " points within " << R << " m, spread in both directions)";
    return Error(s.str());
  }
  return model;
}

Result<SurfaceTerrainModel> SurfaceTerrainModel::fromGrid(SurfaceTerrainGrid grid, const RobotGeometry& robot,
                                                          const SurfaceTerrainSettings& settings) {
  TILAM_RETURN_IF_ERROR(settings.validate());
  if (Status s = robot.validate(); !s) return s.error().withContext("surface terrain");
  TILAM_RETURN_IF_ERROR(grid.validate());
  if (grid.cell_size_m != settings.cell_size_m) {
    std::ostringstream s;
    s << "surface terrain: the grid's cell size " << grid.cell_size_m
      << " m differs from settings.cell_size_m = " << settings.cell_size_m << " m";
    return Error(s.str());
  }
  return SurfaceTerrainModel(std::move(grid), robot, settings);
}

SurfaceTerrainModel::SurfaceTerrainModel(SurfaceTerrainGrid grid, const RobotGeometry& robot,
                                         const SurfaceTerrainSettings& settings)
    : grid_(std::move(grid)), settings_(settings), robot_(robot) {
  computeNodeDerivatives();
  // The footprint samples of the simulator's contact model and their least-squares operator.
  const double l = robot_.footprint_length_m, w = robot_.footprint_width_m;
  Eigen::Matrix<double, 9, 3> A;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const int k = 3 * i + j;
      footprint_uv_.row(k) << 0.5 * l * i, 0.5 * w * (j - 1);
      A.row(k) << 1.0, footprint_uv_(k, 0), footprint_uv_(k, 1);
    }
  }
  footprint_ls_ = (A.transpose() * A).inverse() * A.transpose();
}

bool SurfaceTerrainModel::isCovered(int i, int j) const {
  return i >= 0 && j >= 0 && i < grid_.nx && j < grid_.ny &&
         grid_.state[grid_.index(i, j)] != TerrainNodeState::Uncovered;
}

void SurfaceTerrainModel::computeNodeDerivatives() {
  hermite_.assign(grid_.size(), Eigen::Vector4d::Zero());
  // Finite difference of `value(node)` along (di, dj) at covered node (i, j): central when both neighbours are
  // covered, one-sided next to an uncovered one, 0 for an isolated node. Per node, so the interpolant is C1.
  const auto difference = [this](int i, int j, int di, int dj, int component) {
    const bool minus = isCovered(i - di, j - dj), plus = isCovered(i + di, j + dj);
    const auto value = [&](int a, int b) { return hermite_[grid_.index(a, b)][component]; };
    if (minus && plus) return 0.5 * (value(i + di, j + dj) - value(i - di, j - dj));
    if (plus) return value(i + di, j + dj) - value(i, j);
    if (minus) return value(i, j) - value(i - di, j - dj);
    return 0.0;
  };
  for (std::size_t k = 0; k < grid_.size(); ++k)
    if (grid_.state[k] != TerrainNodeState::Uncovered) hermite_[k][0] = grid_.height_m[k];
  for (int j = 0; j < grid_.ny; ++j) {
    for (int i = 0; i < grid_.nx; ++i) {
      if (!isCovered(i, j)) continue;
      Eigen::Vector4d& h = hermite_[grid_.index(i, j)];
      h[1] = difference(i, j, 1, 0, 0);
      h[2] = difference(i, j, 0, 1, 0);
    }
  }
  // The cross derivative: the j-difference of the i-derivatives (Catmull-Rom's tensor product).
  for (int j = 0; j < grid_.ny; ++j)
    for (int i = 0; i < grid_.nx; ++i)
      if (isCovered(i, j)) hermite_[grid_.index(i, j)][3] = difference(i, j, 0, 1, 1);
}

std::optional<SurfaceTerrainModel::Cell> SurfaceTerrainModel::locate(double x_m, double y_m) const {
  const double u = (x_m - grid_.origin_W.x()) / grid_.cell_size_m;
  const double v = (y_m - grid_.origin_W.y()) / grid_.cell_size_m;
  if (!(u >= 0.0 && v >= 0.0 && u <= grid_.nx - 1 && v <= grid_.ny - 1)) return std::nullopt;
  Cell cell;
  cell.i = std::min(static_cast<int>(u), grid_.nx - 2);
  cell.j = std::min(static_cast<int>(v), grid_.ny - 2);
  cell.t = u - cell.i;
  cell.s = v - cell.j;
  if (!isCovered(cell.i, cell.j) || !isCovered(cell.i + 1, cell.j) || !isCovered(cell.i, cell.j + 1) ||
      !isCovered(cell.i + 1, cell.j + 1))
    return std::nullopt;
  return cell;
}

SurfaceSample SurfaceTerrainModel::evaluate(const Cell& cell, bool second) const {
  const HermiteBasis bt = hermiteBasis(cell.t), bs = hermiteBasis(cell.s);
  const Eigen::Vector4d* corner[2][2] = {
      {&hermite_[grid_.index(cell.i, cell.j)], &hermite_[grid_.index(cell.i, cell.j + 1)]},
      {&hermite_[grid_.index(cell.i + 1, cell.j)], &hermite_[grid_.index(cell.i + 1, cell.j + 1)]}};
  // Bicubic Hermite patch: sum over the corners (a, b) of value, d/di, d/dj and d²/di dj, each times the
  // product of the matching basis functions in t and s.
  const auto patch = [&](const double* wt, const double* ws) {
    double f = 0.0;
    for (int a = 0; a < 2; ++a) {
      for (int b = 0; b < 2; ++b) {
        const Eigen::Vector4d& h = *corner[a][b];
        f += wt[a] * ws[b] * h[0] + wt[2 + a] * ws[b] * h[1] + wt[a] * ws[2 + b] * h[2] + wt[2 + a] * ws[2 + b] * h[3];
      }
    }
    return f;
  };
  const double inv_c = 1.0 / grid_.cell_size_m;
  SurfaceSample out;
  out.height_m = patch(bt.v, bs.v);
  out.gradient = Eigen::Vector2d(patch(bt.d, bs.v), patch(bt.v, bs.d)) * inv_c;
  if (second) {
    const double hts = patch(bt.d, bs.d);
    out.hessian << patch(bt.dd, bs.v), hts, hts, patch(bt.v, bs.dd);
    out.hessian *= inv_c * inv_c;
  }
  const auto bilinear = [&](const std::vector<double>& node) {
    const double t = cell.t, s = cell.s;
    return (1 - t) * (1 - s) * node[grid_.index(cell.i, cell.j)] + t * (1 - s) * node[grid_.index(cell.i + 1, cell.j)] +
           (1 - t) * s * node[grid_.index(cell.i, cell.j + 1)] + t * s * node[grid_.index(cell.i + 1, cell.j + 1)];
  };
  out.height_sigma_m = bilinear(grid_.height_sigma_m);
  out.slope_sigma_rad = bilinear(grid_.slope_sigma_rad);
  return out;
}

bool SurfaceTerrainModel::covers(double x_m, double y_m) const { return locate(x_m, y_m).has_value(); }

std::optional<double> SurfaceTerrainModel::height(double x_m, double y_m) const {
  const auto cell = locate(x_m, y_m);
  if (!cell) return std::nullopt;
  return evaluate(*cell, false).height_m;
}

std::optional<Eigen::Vector2d> SurfaceTerrainModel::gradient(double x_m, double y_m) const {
  const auto cell = locate(x_m, y_m);
  if (!cell) return std::nullopt;
  return evaluate(*cell, false).gradient;
}

std::optional<Eigen::Matrix2d> SurfaceTerrainModel::hessian(double x_m, double y_m) const {
  const auto cell = locate(x_m, y_m);
  if (!cell) return std::nullopt;
  return evaluate(*cell, true).hessian;
}

std::optional<SurfaceSample> SurfaceTerrainModel::sample(double x_m, double y_m) const {
  const auto cell = locate(x_m, y_m);
  if (!cell) return std::nullopt;
  return evaluate(*cell, true);
}

std::optional<Eigen::Vector3d> SurfaceTerrainModel::normal(double x_m, double y_m) const {
  const auto g = gradient(x_m, y_m);
  if (!g) return std::nullopt;
  return Eigen::Vector3d(-g->x(), -g->y(), 1.0).normalized();
}

std::optional<Eigen::Matrix<double, 3, 2>> SurfaceTerrainModel::normalJacobian(double x_m, double y_m) const {
  const auto s = sample(x_m, y_m);
  if (!s) return std::nullopt;
  // n = m / |m| with m = (-zx, -zy, 1): dn = (I - n n^T) dm / |m|, dm/dx = -(zxx, zxy, 0), dm/dy = -(zxy, zyy, 0).
  const Eigen::Vector3d m(-s->gradient.x(), -s->gradient.y(), 1.0);
  const double norm = m.norm();
  const Eigen::Vector3d n = m / norm;
  const Eigen::Matrix3d P = (Eigen::Matrix3d::Identity() - n * n.transpose()) / norm;
  Eigen::Matrix<double, 3, 2> dm;
  dm << -s->hessian(0, 0), -s->hessian(0, 1), -s->hessian(1, 0), -s->hessian(1, 1), 0.0, 0.0;
  return Eigen::Matrix<double, 3, 2>(P * dm);
}

std::optional<TerrainPrediction> SurfaceTerrainModel::predict(const Eigen::Vector3d& position_W, double yaw_rad) const {
  const Eigen::Vector2d xy = position_W.head<2>();
  const Eigen::Vector2d forward(std::cos(yaw_rad), std::sin(yaw_rad));
  const Eigen::Vector2d left(-forward.y(), forward.x());
  // Heights of the nine samples and their derivatives by x, y and yaw: a sample is at
  // xy + u forward(yaw) + v left(yaw), so d/dyaw of its position is u left - v forward.
  Eigen::Matrix<double, 9, 1> z, dz_dx, dz_dy, dz_dyaw;
  double height_sigma = 0.0, slope_sigma = 0.0;
  for (int k = 0; k < 9; ++k) {
    const double u = footprint_uv_(k, 0), v = footprint_uv_(k, 1);
    const Eigen::Vector2d p = xy + u * forward + v * left;
    const auto cell = locate(p.x(), p.y());
    if (!cell) return std::nullopt;
    const SurfaceSample s = evaluate(*cell, false);
    z[k] = s.height_m;
    dz_dx[k] = s.gradient.x();
    dz_dy[k] = s.gradient.y();
    dz_dyaw[k] = s.gradient.dot(u * left - v * forward);
    if (k == 4) {  // the footprint's centre (l/2, 0)
      height_sigma = s.height_sigma_m;
      slope_sigma = s.slope_sigma_rad;
    }
  }
  // The footprint plane z = c0 + c1 u + c2 v (least squares) and its derivatives.
  const Eigen::Vector3d c = footprint_ls_ * z;
  Eigen::Matrix<double, 3, 3> dc;  // columns: d/dx, d/dy, d/dyaw
  dc.col(0) = footprint_ls_ * dz_dx;
  dc.col(1) = footprint_ls_ * dz_dy;
  dc.col(2) = footprint_ls_ * dz_dyaw;

  // pitch = -atan(c1), roll = atan(c2 cos(pitch)) (robot_on_terrain.cpp), z = c0 + base height.
  const double pitch = -std::atan(c[1]);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double q = c[2] * cp;
  const double roll = std::atan(q);
  const Eigen::RowVector3d dpitch = -dc.row(1) / (1.0 + c[1] * c[1]);
  const Eigen::RowVector3d droll = (dc.row(2) * cp - c[2] * sp * dpitch) / (1.0 + q * q);

  TerrainPrediction out;
  out.has_yaw = false;
  out.has_height = true;
  out.attitude = EulerZYX{yaw_rad, pitch, roll};
  out.z_m = c[0] + settings_.base_height_above_ground_m;
  // Rows (yaw, pitch, roll, z), columns (x, y, z, yaw); the yaw row and the z column stay 0.
  const int column[3] = {0, 1, 3};
  for (int a = 0; a < 3; ++a) {
    out.jacobian(1, column[a]) = dpitch[a];
    out.jacobian(2, column[a]) = droll[a];
    out.jacobian(3, column[a]) = dc(0, a);
  }
  out.sigma = Eigen::Vector4d(0.0, slope_sigma, slope_sigma, height_sigma);
  return out;
}

double SurfaceTerrainModel::nodeSlopeDeg(int i, int j) const {
  if (!isCovered(i, j)) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector4d& h = hermite_[grid_.index(i, j)];
  return std::atan(std::hypot(h[1], h[2]) / grid_.cell_size_m) * kRadToDeg;
}

std::vector<double> SurfaceTerrainModel::nodeSlopesDeg() const {
  std::vector<double> out(grid_.size());
  for (int j = 0; j < grid_.ny; ++j)
    for (int i = 0; i < grid_.nx; ++i) out[grid_.index(i, j)] = nodeSlopeDeg(i, j);
  return out;
}

std::size_t SurfaceTerrainModel::countNodes(TerrainNodeState state) const {
  return static_cast<std::size_t>(std::count(grid_.state.begin(), grid_.state.end(), state));
}

}  // namespace tilam
