#include "tilam/core/localization/smoother.h"

#include <Eigen/Cholesky>

#include "tilam/core/rotation.h"

namespace tilam {
namespace {

// x - y with the yaw and roll differences wrapped (pitch stays within (-pi/2, pi/2)).
EkfState difference(const EkfState& x, const EkfState& y) {
  EkfState d = x - y;
  d[kStateYaw] = wrapAngle(d[kStateYaw]);
  d[kStateRoll] = wrapAngle(d[kStateRoll]);
  return d;
}

}  // namespace

std::vector<SmoothedStep> smoothFixedInterval(const std::vector<FilterStep>& steps) {
  std::vector<SmoothedStep> out(steps.size());
  if (steps.empty()) return out;
  const std::size_t last = steps.size() - 1;
  out[last] = {steps[last].t_s, steps[last].filtered, steps[last].filtered_covariance};
  for (std::size_t k = last; k-- > 0;) {
    const FilterStep& now = steps[k];
    const FilterStep& next = steps[k + 1];
    // The active states: those the prediction gives a variance.
    std::vector<int> active;
    for (int i = 0; i < kEkfStateSize; ++i)
      if (next.predicted_covariance(i, i) > 0.0) active.push_back(i);
    const int n = static_cast<int>(active.size());
    Eigen::MatrixXd Pp(n, n), cross(n, n);  // P^-_{k+1}; P_k F^T restricted
    const EkfCovariance PFt = now.filtered_covariance * next.jacobian.transpose();
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) {
        Pp(r, c) = next.predicted_covariance(active[r], active[c]);
        cross(r, c) = PFt(active[r], active[c]);
      }
    // C = cross Pp^-1, i.e. C^T = Pp^-1 cross^T (Pp symmetric).
    const Eigen::MatrixXd C = Pp.ldlt().solve(cross.transpose()).transpose();
    const EkfState dx = difference(out[k + 1].state, next.predicted);
    const EkfCovariance dP = out[k + 1].covariance - next.predicted_covariance;
    Eigen::VectorXd dx_a(n);
    Eigen::MatrixXd dP_a(n, n);
    for (int r = 0; r < n; ++r) {
      dx_a[r] = dx[active[r]];
      for (int c = 0; c < n; ++c) dP_a(r, c) = dP(active[r], active[c]);
    }
    const Eigen::VectorXd step = C * dx_a;
    const Eigen::MatrixXd correction = C * dP_a * C.transpose();
    SmoothedStep& s = out[k];
    s.t_s = now.t_s;
    s.state = now.filtered;
    s.covariance = now.filtered_covariance;
    for (int r = 0; r < n; ++r) {
      s.state[active[r]] += step[r];
      for (int c = 0; c < n; ++c) s.covariance(active[r], active[c]) += correction(r, c);
    }
    s.state[kStateYaw] = wrapAngle(s.state[kStateYaw]);
    s.state[kStateRoll] = wrapAngle(s.state[kStateRoll]);
    s.covariance = 0.5 * (s.covariance + s.covariance.transpose());
  }
  return out;
}

}  // namespace tilam
