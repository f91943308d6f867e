#include "tilam/core/pipeline/evaluation.h"

#include <algorithm>
#include <cmath>
#include <optional>

namespace tilam {

ErrorStats errorStats(const std::vector<double>& values) {
  ErrorStats s;
  if (values.empty()) return s;
  const double n = static_cast<double>(values.size());
  double sum = 0.0, sum_sq = 0.0;
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
    s.max_abs_m = std::max(s.max_abs_m, std::abs(v));
  }
  s.mean_m = sum / n;
  double centred = 0.0;
  for (double v : values) centred += (v - s.mean_m) * (v - s.mean_m);
  s.variance_m2 = centred / n;
  s.std_m = std::sqrt(s.variance_m2);
  s.rms_m = std::sqrt(sum_sq / n);
  return s;
}

MarkerErrors markerErrors(const Trajectory& estimate, const std::vector<Marker>& markers) {
  MarkerErrors out;
  out.num_markers = markers.size();
  std::vector<double> ex, ey, ez, ed;
  for (const Marker& marker : markers) {
    const std::optional<Eigen::Isometry3d> pose = interpolatePose(estimate, marker.t_s);
    if (!pose) continue;
    const Eigen::Vector3d e = pose->translation() - marker.position_W;
    out.t_s.push_back(marker.t_s);
    out.error_m.push_back(e);
    ex.push_back(e.x());
    ey.push_back(e.y());
    ez.push_back(e.z());
    ed.push_back(e.norm());
  }
  out.num_scored = out.t_s.size();
  out.x = errorStats(ex);
  out.y = errorStats(ey);
  out.z = errorStats(ez);
  out.d = errorStats(ed);
  return out;
}

TrajectoryErrors trajectoryErrors(const Trajectory& estimate, const Trajectory& truth, double rpe_distance_m) {
  TrajectoryErrors out;
  out.rpe_distance_m = rpe_distance_m;
  std::vector<Eigen::Vector3d> est, tru;
  for (const StampedPose& t : truth) {
    const std::optional<Eigen::Isometry3d> pose = interpolatePose(estimate, t.t_s);
    if (!pose) continue;
    est.push_back(pose->translation());
    tru.push_back(t.T_W_B.translation());
  }
  out.num_poses = est.size();
  std::vector<double> ate;
  for (std::size_t i = 0; i < est.size(); ++i) ate.push_back((est[i] - tru[i]).norm());
  out.ate = errorStats(ate);

  // Cumulative ground-truth path length, then a two-pointer walk for the segments.
  std::vector<double> along(tru.size(), 0.0);
  for (std::size_t i = 1; i < tru.size(); ++i) along[i] = along[i - 1] + (tru[i] - tru[i - 1]).norm();
  std::vector<double> rpe;
  std::size_t j = 0;
  for (std::size_t i = 0; i < tru.size(); ++i) {
    j = std::max(j, i);
    while (j < tru.size() && along[j] - along[i] < rpe_distance_m) ++j;
    if (j >= tru.size()) break;
    rpe.push_back(((est[j] - est[i]) - (tru[j] - tru[i])).norm());
  }
  out.num_segments = rpe.size();
  out.rpe = errorStats(rpe);
  return out;
}

double convergencePeriod(const Trajectory& perturbed, const Trajectory& nominal, double t_start_s, double threshold_m) {
  // The last time at or after t_start_s at which the runs are farther apart than the threshold.
  std::optional<double> last_outside;
  bool any = false;
  for (const StampedPose& p : perturbed) {
    if (p.t_s < t_start_s) continue;
    const std::optional<Eigen::Isometry3d> q = interpolatePose(nominal, p.t_s);
    if (!q) continue;
    any = true;
    if ((p.T_W_B.translation() - q->translation()).norm() > threshold_m) last_outside = p.t_s;
  }
  if (!any) return -1.0;
  if (!last_outside) return 0.0;
  // Still outside at the very end: it never converged.
  if (*last_outside >= perturbed.back().t_s) return -1.0;
  // The first sample after last_outside is inside.
  const auto it = std::upper_bound(perturbed.begin(), perturbed.end(), *last_outside,
                                   [](double t, const StampedPose& p) { return t < p.t_s; });
  return it->t_s - t_start_s;
}

}  // namespace tilam
