#include "tilam/core/trajectory.h"

#include <algorithm>

namespace tilam {

std::optional<Eigen::Isometry3d> interpolatePose(const Trajectory& trajectory, double t_s) {
  if (trajectory.empty() || t_s < trajectory.front().t_s || t_s > trajectory.back().t_s) return std::nullopt;
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), t_s,
                                      [](const StampedPose& p, double t) { return p.t_s < t; });
  if (after->t_s == t_s || after == trajectory.begin()) return after->T_W_B;
  const StampedPose& a = *(after - 1);
  const StampedPose& b = *after;
  const double s = (t_s - a.t_s) / (b.t_s - a.t_s);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(a.T_W_B.linear()).slerp(s, Eigen::Quaterniond(b.T_W_B.linear())).toRotationMatrix();
  T.translation() = (1.0 - s) * a.T_W_B.translation() + s * b.T_W_B.translation();
  return T;
}

double pathLength(const Trajectory& trajectory) {
  double length = 0.0;
  for (std::size_t i = 1; i < trajectory.size(); ++i)
    length += (trajectory[i].T_W_B.translation() - trajectory[i - 1].T_W_B.translation()).norm();
  return length;
}

}  // namespace tilam
