// The terrain-inclination models (docs/method.md §Terrain models) against closed forms: a rigid footprint on planes,
// the 3 x 3 least-squares footprint on an analytic surface (implemented here from the formula), finite differences for
// every derivative, and the paper's eq. 6-9 on planes.

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <iostream>
#include <random>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"
#include "tilam/core/terrain/paper_terrain_model.h"
#include "tilam/core/terrain/surface_terrain_model.h"
#include "tilam/core/terrain/terrain_mesh.h"

namespace tilam {
namespace {

constexpr double kDeg = M_PI / 180.0;

using HeightFn = std::function<double(double, double)>;

/// n points uniform over [lo, hi]² with z = h(x, y) + Gaussian noise; `keep` may drop some.
PointCloud sampleSurface(
    const HeightFn& h, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, std::size_t n, double noise_m,
    std::uint32_t seed, const std::function<bool(double, double)>& keep = [](double, double) { return true; }) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y());
  std::normal_distribution<double> noise(0.0, noise_m > 0.0 ? noise_m : 1.0);
  PointCloud cloud;
  cloud.points.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double x = ux(rng), y = uy(rng);
    const double e = noise_m > 0.0 ? noise(rng) : 0.0;
    if (keep(x, y)) cloud.points.emplace_back(x, y, h(x, y) + e);
  }
  return cloud;
}

/// A plane z = offset + g . (x, y).
struct Plane {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  double offset_m = 0.0;
  double operator()(double x, double y) const { return offset_m + g.dot(Eigen::Vector2d(x, y)); }
};

Plane randomPlane(std::mt19937& rng, double max_incline_deg) {
  std::uniform_real_distribution<double> incline(0.0, max_incline_deg * kDeg), azimuth(-M_PI, M_PI), off(-2.0, 2.0);
  const double a = azimuth(rng);
  Plane p;
  p.g = std::tan(incline(rng)) * Eigen::Vector2d(std::cos(a), std::sin(a));
  p.offset_m = off(rng);
  return p;
}

/// The rigid footprint on a plane in closed form: the plane through the contacts is the plane itself, so
/// c1 = g . forward, c2 = g . left, and (robot_on_terrain.cpp) pitch = -atan(c1), roll = atan(c2 cos(pitch)).
struct Attitude {
  double pitch = 0.0, roll = 0.0, z = 0.0;
};
Attitude rigidOnPlane(const Plane& plane, double x, double y, double yaw) {
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), left(-std::sin(yaw), std::cos(yaw));
  Attitude a;
  a.pitch = -std::atan(plane.g.dot(f));
  a.roll = std::atan(plane.g.dot(left) * std::cos(a.pitch));
  a.z = plane(x, y);
  return a;
}

/// The simulator's contact model written out from its description: least squares z = c0 + c1 u + c2 v through
/// h at u in {0, l/2, l}, v in {-w/2, 0, w/2}, solved through the normal equations of the 9 x 3 system.
Attitude footprintReference(const HeightFn& h, double x, double y, double yaw, double l, double w) {
  const Eigen::Vector2d f(std::cos(yaw), std::sin(yaw)), left(-std::sin(yaw), std::cos(yaw));
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (double u : {0.0, 0.5 * l, l}) {
    for (double v : {-0.5 * w, 0.0, 0.5 * w}) {
      const Eigen::Vector2d p = Eigen::Vector2d(x, y) + u * f + v * left;
      const Eigen::Vector3d row(1.0, u, v);
      N += row * row.transpose();
      b += row * h(p.x(), p.y());
    }
  }
  const Eigen::Vector3d c = N.inverse() * b;
  Attitude a;
  a.pitch = -std::atan(c[1]);
  a.roll = std::atan(c[2] * std::cos(a.pitch));
  a.z = c[0];
  return a;
}

/// z = a sin(x / L) cos(y / L) + g . (x, y): smooth, with curvature and third derivatives of known bounds.
struct WavySurface {
  double a = 0.45, L = 3.0;
  Eigen::Vector2d g = Eigen::Vector2d(0.12, -0.08);
  double operator()(double x, double y) const { return a * std::sin(x / L) * std::cos(y / L) + g.x() * x + g.y() * y; }
};

RobotGeometry robot() { return RobotGeometry{}; }

// A pose well inside [lo + margin, hi - margin]².
struct Pose {
  double x, y, yaw;
};
std::vector<Pose> randomPoses(std::size_t n, double lo, double hi, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi), yaw(-M_PI, M_PI);
  std::vector<Pose> poses(n);
  for (Pose& p : poses) p = Pose{u(rng), u(rng), yaw(rng)};
  return poses;
}

// ---------------------------------------------------------------------------------------------------------
// Surface model on planes

TEST(SurfaceTerrain, NoiseFreePlaneGivesTheRigidFootprintExactly) {
  // Plane fits and the Hermite interpolant reproduce a plane exactly: only rounding remains.
  std::mt19937 rng(11);
  for (int trial = 0; trial < 4; ++trial) {
    const Plane plane = randomPlane(rng, 20.0);
    const PointCloud cloud = sampleSurface(plane, {-5, -5}, {5, 5}, 8000, 0.0, 100 + trial);
    const auto model = SurfaceTerrainModel::build(cloud, robot(), SurfaceTerrainSettings{});
    ASSERT_TRUE(model) << model.message();
    for (const Pose& p : randomPoses(50, -3.5, 3.5, 200 + trial)) {
      const auto pred = model->predict({p.x, p.y, 0.0}, p.yaw);
      ASSERT_TRUE(pred.has_value());
      const Attitude expected = rigidOnPlane(plane, p.x, p.y, p.yaw);
      EXPECT_NEAR(pred->attitude.pitch_rad, expected.pitch, 1e-9);
      EXPECT_NEAR(pred->attitude.roll_rad, expected.roll, 1e-9);
      EXPECT_NEAR(pred->z_m, expected.z, 1e-9);
      EXPECT_TRUE(pred->has_height);
      EXPECT_FALSE(pred->has_yaw);
      // The body z axis of the predicted attitude is the plane's normal.
      const Eigen::Matrix3d R = rotationFromEuler({p.yaw, pred->attitude.pitch_rad, pred->attitude.roll_rad});
      EXPECT_TRUE(R.col(2).isApprox(Eigen::Vector3d(-plane.g.x(), -plane.g.y(), 1.0).normalized(), 1e-9));
    }
  }
}

TEST(SurfaceTerrain, NoisyPlanesMatchTheRigidFootprintWithinFiveHundredthsOfADegree) {
  // Random inclines up to 15 deg and azimuths, 200 points/m², 1 mm Gaussian noise. A node fit of radius 2 m
  // averages ~2500 points (height standard error ~0.05 mm), and neighbouring nodes share most of them, so the
  // surface's slope errors are ~1e-4 rad (0.006 deg): the footprint is exact on a plane up to that noise.
  std::mt19937 rng(12);
  double max_angle = 0.0, max_z = 0.0, sum2 = 0.0, sum_sigma = 0.0;
  int samples = 0;
  for (int trial = 0; trial < 6; ++trial) {
    const Plane plane = randomPlane(rng, 15.0);
    const PointCloud cloud = sampleSurface(plane, {-5, -5}, {5, 5}, 20000, 0.001, 300 + trial);
    const auto model = SurfaceTerrainModel::build(cloud, robot(), SurfaceTerrainSettings{});
    ASSERT_TRUE(model) << model.message();
    for (const Pose& p : randomPoses(100, -3.5, 3.5, 400 + trial)) {
      const auto pred = model->predict({p.x, p.y, 0.0}, p.yaw);
      ASSERT_TRUE(pred.has_value());
      const Attitude expected = rigidOnPlane(plane, p.x, p.y, p.yaw);
      const double e_pitch = pred->attitude.pitch_rad - expected.pitch,
                   e_roll = pred->attitude.roll_rad - expected.roll;
      max_angle = std::max({max_angle, std::abs(e_pitch), std::abs(e_roll)});
      max_z = std::max(max_z, std::abs(pred->z_m - expected.z));
      sum2 += e_pitch * e_pitch + e_roll * e_roll;
      sum_sigma += 2.0 * pred->sigma[1];
      samples += 2;
      EXPECT_GT(pred->sigma[1], 0.0);
      EXPECT_GT(pred->sigma[3], 0.0);
    }
  }
  const double rms = std::sqrt(sum2 / samples), mean_sigma = sum_sigma / samples;
  std::cout << "noisy planes: max |pitch/roll error| = " << max_angle / kDeg << " deg (rms " << rms / kDeg
            << " deg, mean predicted sigma " << mean_sigma / kDeg << " deg), max |z error| = " << max_z << " m\n";
  EXPECT_LT(max_angle, 0.05 * kDeg);
  EXPECT_LT(max_z, 0.001);
  // The predicted sigma is the right order of magnitude.
  EXPECT_GT(mean_sigma, rms / 3.0);
  EXPECT_LT(mean_sigma, rms * 3.0);
}

TEST(SurfaceTerrain, MisclassifiedPointsDoNotPullTheSurface) {
  // 2 % of the points scattered 0.2-1 m above the ground, and a trunk foot: 60 points up to 1.5 m high in a
  // 0.15 m disc (1.4 times the ground's density there). Tukey's weights (scale ~1.5 mm: c ~ 7 mm) give them
  // weight 0: the model equals the one without them to well under the noise, and matches the plane.
  const Plane plane{Eigen::Vector2d(0.15, 0.05), 0.3};
  const PointCloud clean = sampleSurface(plane, {-5, -5}, {5, 5}, 20000, 0.001, 7);
  PointCloud cloud = clean;
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-5, 5), up(0.2, 1.0), disc(0.0, 1.0), trunk_z(0.0, 1.5);
  for (int k = 0; k < 400; ++k) {
    const double x = u(rng), y = u(rng);
    cloud.points.emplace_back(x, y, plane(x, y) + up(rng));
  }
  for (int k = 0; k < 60; ++k) {
    const double r = 0.15 * std::sqrt(disc(rng)), a = 2 * M_PI * disc(rng);
    const double x = 1.0 + r * std::cos(a), y = 1.0 + r * std::sin(a);
    cloud.points.emplace_back(x, y, plane(x, y) + trunk_z(rng));
  }
  const auto model = SurfaceTerrainModel::build(cloud, robot(), SurfaceTerrainSettings{});
  const auto reference = SurfaceTerrainModel::build(clean, robot(), SurfaceTerrainSettings{});
  ASSERT_TRUE(model && reference);
  double max_angle = 0.0, max_change = 0.0, max_z = 0.0;
  std::vector<Pose> poses = randomPoses(200, -3.5, 3.5, 9);
  poses.push_back({0.9, 1.0, 0.0});  // standing on the trunk's foot
  for (const Pose& p : poses) {
    const auto pred = model->predict({p.x, p.y, 0.0}, p.yaw);
    const auto ref = reference->predict({p.x, p.y, 0.0}, p.yaw);
    ASSERT_TRUE(pred && ref);
    const Attitude expected = rigidOnPlane(plane, p.x, p.y, p.yaw);
    max_angle = std::max({max_angle, std::abs(pred->attitude.pitch_rad - expected.pitch),
                          std::abs(pred->attitude.roll_rad - expected.roll)});
    max_change = std::max({max_change, std::abs(pred->attitude.pitch_rad - ref->attitude.pitch_rad),
                           std::abs(pred->attitude.roll_rad - ref->attitude.roll_rad)});
    max_z = std::max(max_z, std::abs(pred->z_m - expected.z));
  }
  const auto at_trunk = model->height(1.0, 1.0);
  ASSERT_TRUE(at_trunk.has_value());
  std::cout << "outliers: max |pitch/roll error| = " << max_angle / kDeg << " deg (change from the clean cloud "
            << max_change / kDeg << " deg), max |z error| = " << max_z << " m, at the trunk "
            << *at_trunk - plane(1.0, 1.0) << " m\n";
  EXPECT_LT(max_angle, 0.05 * kDeg);
  EXPECT_LT(max_change, 0.01 * kDeg);
  EXPECT_LT(max_z, 0.001);
  EXPECT_NEAR(*at_trunk, plane(1.0, 1.0), 0.001);
}

// ---------------------------------------------------------------------------------------------------------
// Surface model on an analytic surface

/// The local fit as a filter, in the dense limit of a uniform design: the fitted height at the centre of the
/// plane wave cos(k . x) (|k| = k), for the biweight kernel w = (1 - r²/R²)² of radius R. The fit's intercept
/// is sum l(x_i) z_i with the equivalent kernel l: degree 1, l = w / int w (under a symmetric kernel the
/// linear terms are orthogonal to 1); degree 2, l = w (alpha + beta r²) with int l = 1 and int l x² = 0 (so
/// that quadratics are reproduced; xy and the odd terms vanish by symmetry). The transfer is int l cos(k x).
/// Computed by polar midpoint quadrature from these definitions (not from the model's code).
double fitTransfer(double k, double R, int degree) {
  const int nr = 400, na = 400;
  double W0 = 0, W2 = 0, W4 = 0, W22 = 0, C0 = 0, C2 = 0;
  for (int ir = 0; ir < nr; ++ir) {
    const double r = (ir + 0.5) / nr * R;
    const double q = 1.0 - r * r / (R * R);
    for (int ia = 0; ia < na; ++ia) {
      const double a = (ia + 0.5) / na * 2.0 * M_PI;
      const double x = r * std::cos(a), y = r * std::sin(a);
      const double w = q * q * r;  // times the area element r dr da (constant factors cancel)
      W0 += w;
      W2 += w * x * x;
      W4 += w * x * x * x * x;
      W22 += w * x * x * y * y;
      C0 += w * std::cos(k * x);
      C2 += w * r * r * std::cos(k * x);
    }
  }
  if (degree == 1) return C0 / W0;
  // alpha W0 + 2 beta W2 = 1,  alpha W2 + beta (W4 + W22) = 0.
  const double beta = 1.0 / (2.0 * W2 - (W4 + W22) * W0 / W2);
  const double alpha = -beta * (W4 + W22) / W2;
  return alpha * C0 + beta * C2;
}

// Noise-free dense samples of z = a sin(x/L) cos(y/L) + g . p (slopes up to ~16 deg), for the plane fit of
// radius 0.5 m on 0.25 m cells and for the defaults (quadratic, 2 m, 0.5 m cells). What remains is the
// model's own error, bounded from its two smoothing steps. The wave h~ is the sum of two plane waves with
// |k| = sqrt(2) / L, and |grad h~| <= a / L:
//  * the node heights are the linear part plus T h~, T = fitTransfer(|k|, R, degree) (the plane fit's
//    T ~ 1 - R²/(8 L²): its height bias is (R²/16) lap(h)), so the surface's slope is off by |1 - T| a / L;
//  * Catmull-Rom derivatives on a cell c damp a wave of wavenumber 1/L per axis by (c/L)²/6 at the nodes, and
//    the Hermite interpolation between them adds as much again: (c/L)²/3 in all.
// The footprint plane is linear in the heights, so its slope error is at most the surface's (atan and the
// roll formula have derivatives <= 1); its z error is the height error |1 - T| a. Tolerance: 1.5 x those
// bounds (the random design is only statistically uniform) plus 0.2 mm for z.
void expectFootprintWithinTheFilterBound(const SurfaceTerrainSettings& settings, double half_extent_m,
                                         std::size_t points, std::uint32_t seed) {
  const WavySurface h;
  const double R = settings.fit_radius_m, c = settings.cell_size_m, L = h.L;
  const double T = fitTransfer(std::sqrt(2.0) / L, R, settings.fit_degree);
  const double angle_tol = 1.5 * (std::abs(1.0 - T) + c * c / (3 * L * L)) * h.a / L;
  const double z_tol = 1.5 * std::abs(1.0 - T) * h.a + 2e-4;
  const Eigen::Vector2d lo(-half_extent_m, -half_extent_m), hi(half_extent_m, half_extent_m);
  const PointCloud cloud = sampleSurface(h, lo, hi, points, 0.0, seed);
  const auto model = SurfaceTerrainModel::build(cloud, robot(), settings);
  ASSERT_TRUE(model) << model.message();
  const RobotGeometry r = robot();
  double max_angle = 0.0, max_z = 0.0;
  // Poses whose nodes' fits lie inside the data: the filter view holds away from the edges.
  const double margin = R + 2.0 * c + r.footprint_width_m;
  for (const Pose& p : randomPoses(300, -half_extent_m + margin, half_extent_m - margin, seed + 1)) {
    const auto pred = model->predict({p.x, p.y, 0.0}, p.yaw);
    ASSERT_TRUE(pred.has_value());
    const Attitude expected = footprintReference(h, p.x, p.y, p.yaw, r.footprint_length_m, r.footprint_width_m);
    max_angle = std::max({max_angle, std::abs(pred->attitude.pitch_rad - expected.pitch),
                          std::abs(pred->attitude.roll_rad - expected.roll)});
    max_z = std::max(max_z, std::abs(pred->z_m - expected.z));
  }
  std::cout << "analytic surface (degree " << settings.fit_degree << ", R " << R << " m, cell " << c << " m): transfer "
            << T << ", max |pitch/roll error| = " << max_angle / kDeg << " deg (bound " << angle_tol / kDeg
            << "), max |z error| = " << max_z << " m (bound " << z_tol << ")\n";
  EXPECT_LT(max_angle, angle_tol);
  EXPECT_LT(max_z, z_tol);
}

TEST(SurfaceTerrain, AnalyticSurfaceMatchesTheFootprintOnTheTrueHeights) {
  expectFootprintWithinTheFilterBound(SurfaceTerrainSettings{}, 8.0, 40000, 21);
}

TEST(SurfaceTerrain, AnalyticSurfaceWithSmallPlaneFitsMatchesTheFootprintOnTheTrueHeights) {
  SurfaceTerrainSettings settings;
  settings.fit_degree = 1;
  settings.fit_radius_m = 0.5;
  settings.cell_size_m = 0.25;
  settings.min_points_per_fit = 8;
  expectFootprintWithinTheFilterBound(settings, 6.0, 80000, 23);
}

TEST(SurfaceTerrain, PredictJacobianMatchesCentralDifferences) {
  const WavySurface h;
  const auto model = SurfaceTerrainModel::build(sampleSurface(h, {-6, -6}, {6, 6}, 15000, 0.003, 31), robot(),
                                                SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const double step = 1e-6;
  int checked = 0;
  for (const Pose& p : randomPoses(300, -4.5, 4.5, 32)) {
    const auto pred = model->predict({p.x, p.y, 0.0}, p.yaw);
    ASSERT_TRUE(pred.has_value());
    const auto values = [](const TerrainPrediction& t) {
      return Eigen::Vector4d(t.attitude.yaw_rad, t.attitude.pitch_rad, t.attitude.roll_rad, t.z_m);
    };
    // Columns x, y, z, yaw; the yaw row is not predicted (compare pitch, roll, z).
    const Eigen::Vector4d deltas[4] = {{step, 0, 0, 0}, {0, step, 0, 0}, {0, 0, step, 0}, {0, 0, 0, step}};
    for (int col = 0; col < 4; ++col) {
      const Eigen::Vector4d& d = deltas[col];
      const auto plus = model->predict({p.x + d[0], p.y + d[1], d[2]}, p.yaw + d[3]);
      const auto minus = model->predict({p.x - d[0], p.y - d[1], -d[2]}, p.yaw - d[3]);
      ASSERT_TRUE(plus && minus);
      const Eigen::Vector4d fd = (values(*plus) - values(*minus)) / (2 * step);
      for (int row = 1; row < 4; ++row)
        EXPECT_NEAR(pred->jacobian(row, col), fd[row], 1e-6) << "row " << row << " col " << col;
    }
    EXPECT_EQ(pred->jacobian.row(0).norm(), 0.0);
    EXPECT_EQ(pred->jacobian.col(2).norm(), 0.0);
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

TEST(SurfaceTerrain, GradientHessianAndNormalMatchFiniteDifferences) {
  const WavySurface h;
  const auto model = SurfaceTerrainModel::build(sampleSurface(h, {-6, -6}, {6, 6}, 15000, 0.003, 41), robot(),
                                                SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const SurfaceTerrainGrid& grid = model->grid();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-4.5, 4.5);
  const double step = 1e-6;
  for (int k = 0; k < 300; ++k) {
    double x = u(rng), y = u(rng);
    // Keep the second differences inside one cell: the Hessian is continuous only within a cell.
    const auto inCell = [&](double v, double origin) {
      const double t = (v - origin) / grid.cell_size_m;
      return t - std::floor(t);
    };
    if (inCell(x, grid.origin_W.x()) < 0.01 || inCell(x, grid.origin_W.x()) > 0.99 ||
        inCell(y, grid.origin_W.y()) < 0.01 || inCell(y, grid.origin_W.y()) > 0.99)
      continue;
    const auto g = model->gradient(x, y);
    const auto H = model->hessian(x, y);
    const auto n = model->normal(x, y);
    const auto dn = model->normalJacobian(x, y);
    ASSERT_TRUE(g && H && n && dn);
    const double hx = (*model->height(x + step, y) - *model->height(x - step, y)) / (2 * step);
    const double hy = (*model->height(x, y + step) - *model->height(x, y - step)) / (2 * step);
    EXPECT_NEAR(g->x(), hx, 1e-7);
    EXPECT_NEAR(g->y(), hy, 1e-7);
    const Eigen::Vector2d gx = (*model->gradient(x + step, y) - *model->gradient(x - step, y)) / (2 * step);
    const Eigen::Vector2d gy = (*model->gradient(x, y + step) - *model->gradient(x, y - step)) / (2 * step);
    EXPECT_NEAR((*H)(0, 0), gx.x(), 1e-5);
    EXPECT_NEAR((*H)(1, 0), gx.y(), 1e-5);
    EXPECT_NEAR((*H)(0, 1), gy.x(), 1e-5);
    EXPECT_NEAR((*H)(1, 1), gy.y(), 1e-5);
    EXPECT_TRUE(n->isApprox(Eigen::Vector3d(-hx, -hy, 1.0).normalized(), 1e-7));
    const Eigen::Vector3d nx = (*model->normal(x + step, y) - *model->normal(x - step, y)) / (2 * step);
    const Eigen::Vector3d ny = (*model->normal(x, y + step) - *model->normal(x, y - step)) / (2 * step);
    EXPECT_LT((dn->col(0) - nx).norm(), 1e-5);
    EXPECT_LT((dn->col(1) - ny).norm(), 1e-5);
  }
}

TEST(SurfaceTerrain, HeightAndGradientAreContinuousAcrossCellEdges) {
  // C1: approaching a node line from both sides gives the same height and gradient (to O(eps)).
  const WavySurface h;
  const auto model = SurfaceTerrainModel::build(sampleSurface(h, {-6, -6}, {6, 6}, 15000, 0.003, 51), robot(),
                                                SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const SurfaceTerrainGrid& grid = model->grid();
  const double eps = 1e-9;
  for (int k = -8; k < 8; ++k) {
    const double x = grid.nodePosition(grid.nx / 2 + k, 0).x();
    const double y = grid.nodePosition(0, grid.ny / 2 + k).y();
    for (double other : {-1.37, 0.11, 2.93}) {
      // Across the node line x = const, and across y = const.
      EXPECT_NEAR(*model->height(x - eps, other), *model->height(x + eps, other), 1e-8);
      EXPECT_LT((*model->gradient(x - eps, other) - *model->gradient(x + eps, other)).norm(), 1e-6) << "x = " << x;
      EXPECT_NEAR(*model->height(other, y - eps), *model->height(other, y + eps), 1e-8);
      EXPECT_LT((*model->gradient(other, y - eps) - *model->gradient(other, y + eps)).norm(), 1e-6) << "y = " << y;
    }
  }
}

// ---------------------------------------------------------------------------------------------------------
// Holes, coverage, sigmas

TEST(SurfaceTerrain, HoleIsFilledFlaggedAndOnThePlane) {
  // A hole wider than the fit radius, within the fill distance.
  const Plane plane{Eigen::Vector2d(0.17, -0.09), 1.0};
  const Eigen::Vector2d hole(1.0, 0.5);
  const double hole_r = 2.8;
  const PointCloud cloud = sampleSurface(plane, {-8, -8}, {8, 8}, 30000, 0.002, 61, [&](double x, double y) {
    return (Eigen::Vector2d(x, y) - hole).norm() > hole_r;
  });
  const SurfaceTerrainSettings settings;
  const auto model = SurfaceTerrainModel::build(cloud, robot(), settings);
  ASSERT_TRUE(model) << model.message();
  const SurfaceTerrainGrid& grid = model->grid();
  double measured_sigma = 0.0, filled_sigma = 0.0;
  int filled = 0;
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const std::size_t k = grid.index(i, j);
      const double d = (grid.nodePosition(i, j) - hole).norm();
      // Nodes deeper in the hole than the fit radius have no points within it: filled.
      if (d < hole_r - settings.fit_radius_m - 1e-9) {
        EXPECT_EQ(grid.state[k], TerrainNodeState::Filled) << i << ", " << j;
        EXPECT_NEAR(grid.height_m[k], plane(grid.nodePosition(i, j).x(), grid.nodePosition(i, j).y()), 0.003);
        filled_sigma = std::max(filled_sigma, grid.height_sigma_m[k]);
        ++filled;
      } else if (d > hole_r + settings.fit_radius_m && std::abs(grid.nodePosition(i, j).x()) < 6 &&
                 std::abs(grid.nodePosition(i, j).y()) < 6) {
        EXPECT_EQ(grid.state[k], TerrainNodeState::Measured) << i << ", " << j;
        measured_sigma = std::max(measured_sigma, grid.height_sigma_m[k]);
      }
    }
  }
  EXPECT_GE(filled, 5);
  EXPECT_GT(filled_sigma, measured_sigma);
  EXPECT_EQ(model->countNodes(TerrainNodeState::Filled) >= static_cast<std::size_t>(filled), true);
  // The robot standing in the hole: covered, and on the plane.
  const auto pred = model->predict({hole.x() - 0.07, hole.y(), 0.0}, 0.3);
  ASSERT_TRUE(pred.has_value());
  const Attitude expected = rigidOnPlane(plane, hole.x() - 0.07, hole.y(), 0.3);
  EXPECT_NEAR(pred->attitude.pitch_rad, expected.pitch, 0.1 * kDeg);
  EXPECT_NEAR(pred->attitude.roll_rad, expected.roll, 0.1 * kDeg);
  EXPECT_NEAR(pred->z_m, expected.z, 0.003);
  // Filled nodes carry the fill slope sigma.
  EXPECT_GE(pred->sigma[1], settings.fill_slope_sigma_rad * 0.99);
}

TEST(SurfaceTerrain, FarFromTheDataNothingIsCovered) {
  const Plane plane{Eigen::Vector2d(0.1, 0.0), 0.0};
  const PointCloud cloud = sampleSurface(plane, {0, 0}, {4, 4}, 8000, 0.002, 71);
  const SurfaceTerrainSettings settings;
  const auto model = SurfaceTerrainModel::build(cloud, robot(), settings);
  ASSERT_TRUE(model) << model.message();
  EXPECT_FALSE(model->predict({20.0, 2.0, 0.0}, 0.0).has_value());
  EXPECT_FALSE(model->predict({2.0, -50.0, 0.0}, 1.0).has_value());
  EXPECT_FALSE(model->height(4.0 + settings.max_fill_distance_m + 0.3, 2.0).has_value());
  EXPECT_FALSE(model->gradient(-settings.max_fill_distance_m - 0.3, 2.0).has_value());
  EXPECT_FALSE(model->covers(std::nan(""), 1.0));
  EXPECT_TRUE(model->predict({2.0, 2.0, 0.0}, 0.5).has_value());
  // Nodes beyond the fill distance of every point are uncovered; edge nodes within it are filled.
  const SurfaceTerrainGrid& grid = model->grid();
  std::size_t uncovered = 0;
  for (int j = 0; j < grid.ny; ++j) {
    for (int i = 0; i < grid.nx; ++i) {
      const Eigen::Vector2d p = grid.nodePosition(i, j);
      const Eigen::Vector2d nearest = p.cwiseMax(Eigen::Vector2d(0, 0)).cwiseMin(Eigen::Vector2d(4, 4));
      if ((p - nearest).norm() > settings.max_fill_distance_m + 0.05) {
        EXPECT_EQ(grid.state[grid.index(i, j)], TerrainNodeState::Uncovered);
        EXPECT_TRUE(std::isnan(model->nodeSlopeDeg(i, j)));
        ++uncovered;
      }
    }
  }
  EXPECT_GT(uncovered, 0u);
  EXPECT_EQ(model->countNodes(TerrainNodeState::Uncovered) >= uncovered, true);
  // Extrapolated edge: 0.5 m outside the data the plane continues.
  const auto edge = model->height(4.5, 2.0);
  ASSERT_TRUE(edge.has_value());
  EXPECT_NEAR(*edge, plane(4.5, 2.0), 0.005);
}

TEST(SurfaceTerrain, NodeSlopesAreTheInclineInDegrees) {
  const Plane plane{Eigen::Vector2d(std::tan(12 * kDeg), 0.0), 0.0};
  const auto model = SurfaceTerrainModel::build(sampleSurface(plane, {0, 0}, {4, 4}, 8000, 0.0, 81), robot(),
                                                SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const SurfaceTerrainGrid& grid = model->grid();
  const std::vector<double> slopes = model->nodeSlopesDeg();
  ASSERT_EQ(slopes.size(), grid.size());
  for (std::size_t k = 0; k < grid.size(); ++k)
    if (grid.state[k] != TerrainNodeState::Uncovered) {
      EXPECT_NEAR(slopes[k], 12.0, 1e-6);
    }
}

TEST(TerrainMesh, SurfaceMeshLiesOnThePlaneAndCoversOnlyCoveredCells) {
  const Plane plane{Eigen::Vector2d(std::tan(8 * kDeg), std::tan(3 * kDeg)), 0.4};
  const auto model = SurfaceTerrainModel::build(sampleSurface(plane, {0, 0}, {4, 4}, 8000, 0.0, 83), robot(),
                                                SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const SurfaceTerrainGrid& grid = model->grid();
  const TerrainMesh mesh = terrainMesh(*model);
  ASSERT_EQ(mesh.vertices_W.size(), grid.size());
  ASSERT_EQ(mesh.slope_deg.size(), grid.size());
  const double incline_deg = std::atan(plane.g.norm()) / kDeg;
  std::size_t covered_cells = 0;
  for (int j = 0; j + 1 < grid.ny; ++j)
    for (int i = 0; i + 1 < grid.nx; ++i) {
      bool all = true;
      for (auto [di, dj] : {std::pair{0, 0}, {1, 0}, {0, 1}, {1, 1}})
        all = all && grid.state[grid.index(i + di, j + dj)] != TerrainNodeState::Uncovered;
      covered_cells += all;
    }
  EXPECT_EQ(mesh.triangles.size(), 2 * covered_cells);
  for (const auto& t : mesh.triangles)
    for (int v : t) {
      ASSERT_GE(v, 0);
      ASSERT_LT(static_cast<std::size_t>(v), mesh.vertices_W.size());
      const Eigen::Vector3d& p = mesh.vertices_W[v];
      EXPECT_NEAR(p.z(), plane(p.x(), p.y()), 1e-6);
      EXPECT_NEAR(mesh.slope_deg[v], incline_deg, 1e-6);
    }
}

TEST(TerrainMesh, VertexSlopesFromTheMeshAloneMatchThePlaneAndThePaperTriangles) {
  // A plane's mesh: every vertex has the plane's inclination, whatever the winding of each triangle.
  const double incline_deg = 12.0;
  const double g = std::tan(incline_deg * kDeg);
  std::vector<Eigen::Vector3d> vertices;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 5; ++i) vertices.emplace_back(0.5 * i, 0.5 * j, g * (0.6 * 0.5 * i + 0.8 * 0.5 * j));
  std::vector<std::array<int, 3>> triangles;
  for (int j = 0; j + 1 < 4; ++j)
    for (int i = 0; i + 1 < 5; ++i) {
      const int a = j * 5 + i, b = a + 1, c = a + 6, d = a + 5;
      triangles.push_back({a, b, c});
      triangles.push_back({a, d, c});  // wound the other way
    }
  vertices.emplace_back(9.0, 9.0, 9.0);  // in no triangle
  const std::vector<double> slopes = meshVertexSlopesDeg(vertices, triangles);
  ASSERT_EQ(slopes.size(), vertices.size());
  for (std::size_t v = 0; v + 1 < vertices.size(); ++v) EXPECT_NEAR(slopes[v], incline_deg, 1e-9) << v;
  EXPECT_EQ(slopes.back(), 0.0);

  // The paper model's mesh shares no vertices: each vertex gets its own triangle's slope, as terrainMesh says.
  std::vector<Eigen::Vector3d> tri = {{0, 0, 0}, {1, 0, 0.2}, {0, 1, 0.5}, {2, 0, 0}, {3, 0, 0}, {2, 1, 0}};
  const std::vector<double> own = meshVertexSlopesDeg(tri, {{0, 1, 2}, {3, 4, 5}});
  const double expected = std::acos(1.0 / Eigen::Vector3d(-0.2, -0.5, 1.0).norm()) / kDeg;
  for (int v = 0; v < 3; ++v) EXPECT_NEAR(own[v], expected, 1e-9);
  for (int v = 3; v < 6; ++v) EXPECT_NEAR(own[v], 0.0, 1e-9);
  EXPECT_THROW((void)meshVertexSlopesDeg(tri, {{0, 1, 6}}), std::out_of_range);
}

TEST(SurfaceTerrain, FromGridReproducesTheBuiltModel) {
  const WavySurface h;
  const auto model = SurfaceTerrainModel::build(sampleSurface(h, {-3, -3}, {3, 3}, 10000, 0.003, 91), robot(),
                                                SurfaceTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const auto copy = SurfaceTerrainModel::fromGrid(model->grid(), model->robot(), model->settings());
  ASSERT_TRUE(copy) << copy.message();
  for (const Pose& p : randomPoses(50, -2.5, 2.5, 92)) {
    const auto a = model->predict({p.x, p.y, 0}, p.yaw), b = copy->predict({p.x, p.y, 0}, p.yaw);
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->attitude.pitch_rad, b->attitude.pitch_rad);
    EXPECT_EQ(a->attitude.roll_rad, b->attitude.roll_rad);
    EXPECT_EQ(a->z_m, b->z_m);
    EXPECT_EQ(a->jacobian, b->jacobian);
    EXPECT_EQ(a->sigma, b->sigma);
  }
  SurfaceTerrainGrid bad = model->grid();
  bad.height_m.pop_back();
  EXPECT_FALSE(SurfaceTerrainModel::fromGrid(bad, robot(), model->settings()));
  bad = model->grid();
  bad.height_sigma_m[3] = -1.0;
  EXPECT_FALSE(SurfaceTerrainModel::fromGrid(bad, robot(), model->settings()));
  bad = model->grid();
  bad.nx = 1;
  EXPECT_FALSE(SurfaceTerrainModel::fromGrid(bad, robot(), model->settings()));
  SurfaceTerrainSettings other = model->settings();
  other.cell_size_m = 0.25;
  EXPECT_FALSE(SurfaceTerrainModel::fromGrid(model->grid(), robot(), other));
}

TEST(SurfaceTerrain, BaseHeightIsAddedToZ) {
  const Plane plane{Eigen::Vector2d(0.05, 0.1), 0.0};
  SurfaceTerrainSettings settings;
  settings.base_height_above_ground_m = 0.2;
  const auto model = SurfaceTerrainModel::build(sampleSurface(plane, {0, 0}, {4, 4}, 8000, 0.0, 95), robot(), settings);
  ASSERT_TRUE(model) << model.message();
  const auto pred = model->predict({2, 2, 0}, 0.0);
  ASSERT_TRUE(pred.has_value());
  EXPECT_NEAR(pred->z_m, plane(2, 2) + 0.2, 1e-9);
}

// ---------------------------------------------------------------------------------------------------------
// Bad input

TEST(SurfaceTerrain, BadSettingsAndInputsAreErrors) {
  const PointCloud cloud = sampleSurface(Plane{}, {0, 0}, {2, 2}, 2000, 0.0, 1);
  const auto fails = [&](const SurfaceTerrainSettings& s, const char* field) {
    const auto r = SurfaceTerrainModel::build(cloud, robot(), s);
    ASSERT_FALSE(r) << field;
    EXPECT_NE(r.message().find(field), std::string::npos) << r.message();
  };
  SurfaceTerrainSettings s;
  s.cell_size_m = 0.0;
  fails(s, "cell_size_m");
  s = {};
  s.fit_radius_m = -1.0;
  fails(s, "fit_radius_m");
  s = {};
  s.min_points_per_fit = 5;
  fails(s, "min_points_per_fit");
  s = {};
  s.fit_degree = 3;
  fails(s, "fit_degree");
  s = {};
  s.min_fit_spread_fraction = 0.5;
  fails(s, "min_fit_spread_fraction");
  s = {};
  s.robust_iterations = -1;
  fails(s, "robust_iterations");
  s = {};
  s.robust_scale_floor_m = 0.0;
  fails(s, "robust_scale_floor_m");
  s = {};
  s.max_fill_distance_m = std::nan("");
  fails(s, "max_fill_distance_m");
  s = {};
  s.fill_slope_sigma_rad = -0.1;
  fails(s, "fill_slope_sigma_rad");
  s = {};
  s.base_height_above_ground_m = INFINITY;
  fails(s, "base_height_above_ground_m");
  s = {};
  s.max_grid_nodes = 1;
  fails(s, "max_grid_nodes");

  EXPECT_FALSE(SurfaceTerrainModel::build(PointCloud{}, robot(), SurfaceTerrainSettings{}));
  PointCloud nan_cloud = cloud;
  nan_cloud.points[5].z() = std::nan("");
  EXPECT_FALSE(SurfaceTerrainModel::build(nan_cloud, robot(), SurfaceTerrainSettings{}));
  RobotGeometry bad_robot;
  bad_robot.footprint_width_m = 0.0;
  EXPECT_FALSE(SurfaceTerrainModel::build(cloud, bad_robot, SurfaceTerrainSettings{}));
  // A stray point kilometres away would need a huge grid.
  PointCloud stray = cloud;
  stray.points.emplace_back(5000.0, 5000.0, 0.0);
  const auto huge = SurfaceTerrainModel::build(stray, robot(), SurfaceTerrainSettings{});
  ASSERT_FALSE(huge);
  EXPECT_NE(huge.message().find("max_grid_nodes"), std::string::npos) << huge.message();
  // Too few points anywhere for a fit.
  PointCloud sparse;
  sparse.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_FALSE(SurfaceTerrainModel::build(sparse, robot(), SurfaceTerrainSettings{}));
}

// ---------------------------------------------------------------------------------------------------------
// Paper model

/// A polyline through `points` parametrised by arc length (the test's own, for the expected triangles).
Eigen::Vector2d pointAt(const std::vector<Eigen::Vector2d>& path, double s) {
  for (std::size_t k = 1; k < path.size(); ++k) {
    const double len = (path[k] - path[k - 1]).norm();
    if (s <= len || k + 1 == path.size()) return path[k - 1] + std::min(s / len, 1.0) * (path[k] - path[k - 1]);
    s -= len;
  }
  return path.back();
}

double pathLength(const std::vector<Eigen::Vector2d>& path) {
  double length = 0.0;
  for (std::size_t k = 1; k < path.size(); ++k) length += (path[k] - path[k - 1]).norm();
  return length;
}

/// Least-squares line of y on x: (slope, intercept).
std::pair<double, double> lineFit(const std::vector<double>& x, const std::vector<double>& y) {
  Eigen::MatrixXd A(x.size(), 2);
  Eigen::VectorXd b(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    A.row(static_cast<Eigen::Index>(k)) << x[k], 1.0;
    b[static_cast<Eigen::Index>(k)] = y[k];
  }
  const Eigen::Vector2d c = A.colPivHouseholderQr().solve(b);
  return {c[0], c[1]};
}

TEST(PaperTerrain, TiltedPlaneStraightPathGivesTheRigidAttitude) {
  // On a plane, eq. 6 gives alpha = atan(c1) = -pitch and eq. 7 (with C on the 3D perpendicular) gives
  // phi = asin(c2 / sqrt(1 + c1² + c2²)) = atan(c2 cos(pitch)) = roll; the triangle frame is the body frame.
  std::mt19937 rng(101);
  for (int trial = 0; trial < 5; ++trial) {
    const Plane plane = randomPlane(rng, 15.0);
    const double heading = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
    const std::vector<Eigen::Vector2d> path = {-3.0 * dir, 3.0 * dir};
    const PointCloud cloud = sampleSurface(plane, {-4, -4}, {4, 4}, 30000, 0.0, 110 + trial);
    const auto model = PaperTerrainModel::build(cloud, path, robot(), PaperTerrainSettings{});
    ASSERT_TRUE(model) << model.message();
    const Attitude expected = rigidOnPlane(plane, 0.0, 0.0, heading);
    // Every triangle: 6 m / 0.15 m steps, A within the path.
    EXPECT_EQ(model->triangles().size(), static_cast<std::size_t>(std::floor((6.0 - 0.15) / 0.15 + 1e-9)) + 1);
    for (const PaperTriangle& t : model->triangles()) {
      EXPECT_NEAR(t.alpha_rad, -expected.pitch, 1e-9);
      EXPECT_NEAR(t.phi_rad, expected.roll, 1e-9);
      EXPECT_NEAR(wrapAngle(t.theta_rad - heading), 0.0, 1e-12);
      EXPECT_NEAR((t.A_W - t.B_W).head<2>().norm(), 0.15, 1e-9);
      EXPECT_NEAR((t.C_W - t.B_W).norm(), 0.19, 1e-9);
      EXPECT_NEAR((t.C_W - t.B_W).dot(t.A_W - t.B_W), 0.0, 1e-9);
      const Eigen::Matrix3d R = rotationFromEuler({t.theta_rad, -t.alpha_rad, t.phi_rad});
      EXPECT_TRUE(R.col(0).isApprox((t.A_W - t.B_W).normalized(), 1e-9));
      EXPECT_TRUE(R.col(1).isApprox((t.C_W - t.B_W).normalized(), 1e-9));
      EXPECT_NEAR(t.B_W.z(), plane(t.B_W.x(), t.B_W.y()), 1e-9);
    }
    // The three lines: constants (zero slope) at the closed-form angles.
    EXPECT_NEAR(model->h1().slope, 0.0, 1e-9);
    EXPECT_NEAR(model->h2().slope, 0.0, 1e-9);
    EXPECT_NEAR(model->h3().slope, 0.0, 1e-9);
    EXPECT_LT(model->h2().sigma, 1e-9);
    const auto pred = model->predict({0.3 * dir.x(), 0.3 * dir.y(), plane(0.3 * dir.x(), 0.3 * dir.y())}, 0.0);
    ASSERT_TRUE(pred.has_value());
    EXPECT_TRUE(pred->has_yaw);
    EXPECT_FALSE(pred->has_height);
    EXPECT_NEAR(wrapAngle(pred->attitude.yaw_rad - heading), 0.0, 1e-9);
    EXPECT_NEAR(pred->attitude.pitch_rad, expected.pitch, 1e-9);
    EXPECT_NEAR(pred->attitude.roll_rad, expected.roll, 1e-9);
  }
}

TEST(PaperTerrain, NoisyPlaneStaysCloseToTheClosedForm) {
  const Plane plane{Eigen::Vector2d(0.15, -0.12), 0.5};
  const double heading = 0.6;
  const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
  const PointCloud cloud = sampleSurface(plane, {-4, -4}, {4, 4}, 40000, 0.002, 121);
  const auto model = PaperTerrainModel::build(cloud, {-3.0 * dir, 3.0 * dir}, robot(), PaperTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  const Attitude expected = rigidOnPlane(plane, 0.0, 0.0, heading);
  // A corner fit averages ~490 points within 0.5 m (n_eff ~ 270 under the kernel: 0.12 mm); over |BC| = 0.19 m
  // that is ~0.04 deg per triangle, and the worst of the 39 triangles stays within ~4 sigma.
  double max_angle = 0.0;
  for (const PaperTriangle& t : model->triangles())
    max_angle = std::max({max_angle, std::abs(t.alpha_rad + expected.pitch), std::abs(t.phi_rad - expected.roll)});
  const auto pred = model->predict({0, 0, plane(0, 0)}, heading);
  ASSERT_TRUE(pred.has_value());
  std::cout << "paper, noisy plane: max triangle angle error " << max_angle / kDeg << " deg, prediction "
            << (pred->attitude.pitch_rad - expected.pitch) / kDeg << " / "
            << (pred->attitude.roll_rad - expected.roll) / kDeg << " deg\n";
  EXPECT_LT(max_angle, 0.15 * kDeg);
  EXPECT_NEAR(pred->attitude.pitch_rad, expected.pitch, 0.1 * kDeg);
  EXPECT_NEAR(pred->attitude.roll_rad, expected.roll, 0.1 * kDeg);
  EXPECT_GT(pred->sigma[1], 0.0);
}

TEST(PaperTerrain, CurvedPathLinesAreTheLeastSquaresFitsOfTheTriangleAngles) {
  // A quarter circle over a plane: heading, and with it alpha and phi, change along the path, so all three
  // lines have slopes. Expected: per triangle from the closed form, then least squares here.
  const Plane plane{Eigen::Vector2d(0.12, 0.07), -0.4};
  std::vector<Eigen::Vector2d> path;
  for (int k = 0; k <= 40; ++k) {
    const double a = -M_PI / 2 + (M_PI / 2) * k / 40.0;
    path.emplace_back(5.0 * std::cos(a) - 2.5, 5.0 * std::sin(a) + 2.5);
  }
  const PointCloud cloud = sampleSurface(plane, {-3.5, -3.5}, {3.5, 3.5}, 40000, 0.0, 131);
  PaperTerrainSettings settings;
  const auto model = PaperTerrainModel::build(cloud, path, robot(), settings);
  ASSERT_TRUE(model) << model.message();
  const double l = 0.15;
  std::vector<double> x, y, z, theta, alpha, phi;
  double previous_theta = 0.0;
  for (double s = 0.0; s + l <= pathLength(path) + 1e-9; s += settings.step_m) {
    const Eigen::Vector2d b = pointAt(path, s), a = pointAt(path, s + l);
    double th = std::atan2(a.y() - b.y(), a.x() - b.x());
    if (!theta.empty()) th = previous_theta + wrapAngle(th - previous_theta);
    previous_theta = th;
    const Attitude att = rigidOnPlane(plane, b.x(), b.y(), th);
    x.push_back(b.x());
    y.push_back(b.y());
    z.push_back(plane(b.x(), b.y()));
    theta.push_back(th);
    alpha.push_back(-att.pitch);
    phi.push_back(att.roll);
  }
  ASSERT_EQ(model->triangles().size(), x.size());
  const auto [s1, i1] = lineFit(x, theta);
  const auto [s2, i2] = lineFit(y, alpha);
  const auto [s3, i3] = lineFit(z, phi);
  EXPECT_NEAR(model->h1().slope, s1, 1e-8);
  EXPECT_NEAR(model->h1().intercept, i1, 1e-8);
  EXPECT_NEAR(model->h2().slope, s2, 1e-8);
  EXPECT_NEAR(model->h2().intercept, i2, 1e-8);
  EXPECT_NEAR(model->h3().slope, s3, 1e-8);
  EXPECT_NEAR(model->h3().intercept, i3, 1e-8);
  EXPECT_GT(std::abs(s1), 0.01);
  EXPECT_FALSE(model->h1().constant || model->h2().constant || model->h3().constant);
  // predict: the lines at the query, and their slopes in the Jacobian.
  const Eigen::Vector3d q(x[10], y[10], z[10]);
  const auto pred = model->predict(q, 0.0);
  ASSERT_TRUE(pred.has_value());
  EXPECT_NEAR(pred->attitude.yaw_rad, wrapAngle(i1 + s1 * q.x()), 1e-8);
  EXPECT_NEAR(pred->attitude.pitch_rad, -(i2 + s2 * q.y()), 1e-8);
  EXPECT_NEAR(pred->attitude.roll_rad, i3 + s3 * q.z(), 1e-8);
  EXPECT_NEAR(pred->jacobian(0, 0), s1, 1e-8);
  EXPECT_NEAR(pred->jacobian(1, 1), -s2, 1e-8);
  EXPECT_NEAR(pred->jacobian(2, 2), s3, 1e-8);
  Eigen::Matrix4d others = pred->jacobian;
  others(0, 0) = others(1, 1) = others(2, 2) = 0.0;
  EXPECT_EQ(others.norm(), 0.0);
}

TEST(PaperTerrain, OnlyThePathPartWithGroundPointsCounts) {
  // Ground points only for x in [-4, 1]; the path runs from x = -3 to x = 5.
  const Plane plane{Eigen::Vector2d(0.1, 0.0), 0.0};
  const PointCloud cloud = sampleSurface(plane, {-4, -2}, {1, 2}, 20000, 0.0, 141);
  const auto model = PaperTerrainModel::build(cloud, {{-3, 0}, {5, 0}}, robot(), PaperTerrainSettings{});
  ASSERT_TRUE(model) << model.message();
  EXPECT_LT(model->triangles().size(), 8.0 / 0.15);
  EXPECT_GT(model->triangles().size(), 3.5 / 0.15);
  for (const PaperTriangle& t : model->triangles()) EXPECT_LT(t.A_W.x(), 1.0 + 0.25);
  // The straight path along x: y does not vary, so alpha = h2(y) is a constant; theta = h1(x) too.
  EXPECT_TRUE(model->h2().constant);
  EXPECT_NEAR(model->h2().intercept, std::atan(0.1), 1e-9);
  // Off the covered path part: nothing.
  EXPECT_FALSE(model->predict({4.0, 0.0, 0.0}, 0.0).has_value());
  EXPECT_FALSE(model->predict({-1.0, 3.0, 0.0}, 0.0).has_value());
  EXPECT_TRUE(model->predict({-1.0, 0.5, 0.0}, 0.0).has_value());
}

TEST(PaperTerrain, BadSettingsAndInputsAreErrors) {
  const PointCloud cloud = sampleSurface(Plane{}, {-2, -2}, {2, 2}, 5000, 0.0, 151);
  const std::vector<Eigen::Vector2d> path = {{-1, 0}, {1, 0}};
  const auto fails = [&](const PaperTerrainSettings& s, const char* field) {
    const auto r = PaperTerrainModel::build(cloud, path, robot(), s);
    ASSERT_FALSE(r) << field;
    EXPECT_NE(r.message().find(field), std::string::npos) << r.message();
  };
  PaperTerrainSettings s;
  s.step_m = 0.0;
  fails(s, "step_m");
  s = {};
  s.corner_radius_m = -0.1;
  fails(s, "corner_radius_m");
  s = {};
  s.min_points_per_corner = 1;
  fails(s, "min_points_per_corner");
  s = {};
  s.min_triangles = 2;
  fails(s, "min_triangles");
  s = {};
  s.min_regressor_std_m = -1.0;
  fails(s, "min_regressor_std_m");
  s = {};
  s.max_distance_from_path_m = 0.0;
  fails(s, "max_distance_from_path_m");
  s = {};
  s.robust_iterations = 11;
  fails(s, "robust_iterations");
  EXPECT_FALSE(PaperTerrainModel::build(PointCloud{}, path, robot(), PaperTerrainSettings{}));
  EXPECT_FALSE(PaperTerrainModel::build(cloud, {{0, 0}}, robot(), PaperTerrainSettings{}));
  EXPECT_FALSE(PaperTerrainModel::build(cloud, {{0, 0}, {0.1, 0}}, robot(), PaperTerrainSettings{}));
  EXPECT_FALSE(PaperTerrainModel::build(cloud, {{0, 0}, {0, 0}, {0, 0}}, robot(), PaperTerrainSettings{}));
  EXPECT_FALSE(PaperTerrainModel::build(cloud, {{0, 0}, {std::nan(""), 1}}, robot(), PaperTerrainSettings{}));
  const auto far = PaperTerrainModel::build(cloud, {{10, 10}, {20, 10}}, robot(), PaperTerrainSettings{});
  ASSERT_FALSE(far);
  EXPECT_NE(far.message().find("min_triangles"), std::string::npos) << far.message();
  // fromParts checks what it is given.
  const auto good = PaperTerrainModel::build(cloud, path, robot(), PaperTerrainSettings{});
  ASSERT_TRUE(good) << good.message();
  PaperLinearFit bad = good->h2();
  bad.sigma = -1.0;
  EXPECT_FALSE(PaperTerrainModel::fromParts(good->triangles(), good->h1(), bad, good->h3(), robot(), {}));
  EXPECT_FALSE(PaperTerrainModel::fromParts({}, good->h1(), good->h2(), good->h3(), robot(), {}));
  EXPECT_TRUE(PaperTerrainModel::fromParts(good->triangles(), good->h1(), good->h2(), good->h3(), robot(), {}));
}

}  // namespace
}  // namespace tilam
