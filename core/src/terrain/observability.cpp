#include "tilam/core/terrain/observability.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

namespace tilam {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double sigmaOfInformation(double information) {
  return information > kNegligibleInformation ? 1.0 / std::sqrt(information) : kInf;
}

std::optional<HeadingInformationRange> alongInformationOverHeadings(const TerrainModel& model,
                                                                    const Eigen::Vector2d& xy_W,
                                                                    const EkfSettings& settings, int headings) {
  // The footprint's attitude depends on the heading (pitch is the slope along it), so the along-track information
  // does too.
  std::optional<HeadingInformationRange> range;
  for (int h = 0; h < headings; ++h) {
    const std::optional<TerrainObservability> o = terrainObservability(model, xy_W, M_PI * h / headings, settings);
    if (!o) continue;
    if (!range) range = HeadingInformationRange{o->along_information, o->along_information};
    range->worst = std::min(range->worst, o->along_information);
    range->best = std::max(range->best, o->along_information);
  }
  return range;
}

TerrainObservability decomposeInformation(const Eigen::Matrix2d& information, double yaw_rad) {
  TerrainObservability o;
  o.information = 0.5 * (information + information.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(o.information);
  // Round-off can leave a tiny negative eigenvalue on a rank-deficient matrix; information is never negative.
  o.eigenvalues = eigen.eigenvalues().cwiseMax(0.0);
  o.eigenvectors = eigen.eigenvectors();
  const Eigen::Vector2d h(std::cos(yaw_rad), std::sin(yaw_rad));
  const Eigen::Vector2d l(-h.y(), h.x());
  o.along_information = std::max(0.0, h.dot(o.information * h));
  o.across_information = std::max(0.0, l.dot(o.information * l));
  o.along_sigma_m = sigmaOfInformation(o.along_information);
  o.across_sigma_m = sigmaOfInformation(o.across_information);
  // (I^-1)_hh = (l^T I l) / det I. "Singular" relative to the largest eigenvalue, so the test is scale-free.
  const double det = o.eigenvalues[0] * o.eigenvalues[1];
  if (o.eigenvalues[0] > kNegligibleInformation && o.eigenvalues[0] > 1e-12 * o.eigenvalues[1] && det > 0.0)
    o.along_marginal_sigma_m = std::sqrt(o.across_information / det);
  return o;
}

std::optional<TerrainObservability> terrainObservability(const TerrainModel& model, const Eigen::Vector2d& xy_W,
                                                         double yaw_rad, const EkfSettings& settings) {
  // The EKF's own constraint at a state on the terrain: its rows, Jacobian columns x, y and noise are those the
  // filter applies, so this is the information of the filter's constraint and nothing else.
  EkfState s = EkfState::Zero();
  s[kStateX] = xy_W.x();
  s[kStateY] = xy_W.y();
  s[kStateYaw] = yaw_rad;
  s[kStateScale] = 1.0;
  const std::optional<TerrainPrediction> p = model.predict(Eigen::Vector3d(xy_W.x(), xy_W.y(), 0.0), yaw_rad);
  if (!p) return std::nullopt;
  s[kStateZ] = p->has_height ? p->z_m : 0.0;
  s[kStatePitch] = p->attitude.pitch_rad;
  s[kStateRoll] = p->attitude.roll_rad;
  const std::optional<PoseEkf::TerrainConstraint> c = PoseEkf::terrainConstraint(s, model, settings);
  if (!c) return std::nullopt;
  // Pitch and roll only (see the header for why not the yaw and height rows).
  const Eigen::Matrix2d J = c->attitudeJacobianXy();
  return decomposeInformation(J.transpose() * c->attitudeNoise().inverse() * J, yaw_rad);
}

HeadingFunction nearestPoseHeading(const Trajectory& trajectory) {
  std::vector<Eigen::Vector3d> poses;  // x, y, yaw
  poses.reserve(trajectory.size());
  for (const StampedPose& p : trajectory)
    poses.emplace_back(p.T_W_B.translation().x(), p.T_W_B.translation().y(),
                       eulerFromRotation(p.T_W_B.linear()).yaw_rad);
  return [poses = std::move(poses)](const Eigen::Vector2d& xy) {
    double best = kInf, yaw = 0.0;
    for (const Eigen::Vector3d& p : poses) {
      const double d2 = (p.head<2>() - xy).squaredNorm();
      if (d2 < best) {
        best = d2;
        yaw = p.z();
      }
    }
    return yaw;
  };
}

ObservabilityMap observabilityMap(const SurfaceTerrainModel& model, const HeadingFunction& heading,
                                  const EkfSettings& settings, int headings_sampled) {
  const SurfaceTerrainGrid& g = model.grid();
  ObservabilityMap m;
  m.origin_W = g.origin_W;
  m.cell_size_m = g.cell_size_m;
  m.nx = g.nx;
  m.ny = g.ny;
  m.headings_sampled = std::max(1, headings_sampled);
  const std::size_t n = m.size();
  for (std::vector<double>* v : {&m.heading_rad, &m.along_information, &m.across_information, &m.min_eigenvalue,
                                 &m.worst_along_information, &m.best_along_information})
    v->assign(n, kNaN);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      const Eigen::Vector2d xy = g.nodePosition(i, j);
      const double yaw = heading ? heading(xy) : 0.0;
      const std::optional<TerrainObservability> o = terrainObservability(model, xy, yaw, settings);
      if (!o) continue;
      m.heading_rad[k] = yaw;
      m.along_information[k] = o->along_information;
      m.across_information[k] = o->across_information;
      m.min_eigenvalue[k] = o->eigenvalues[0];
      if (const auto range = alongInformationOverHeadings(model, xy, settings, m.headings_sampled)) {
        m.worst_along_information[k] = range->worst;
        m.best_along_information[k] = range->best;
      }
    }
  }
  return m;
}

}  // namespace tilam
