#pragma once
// The offline fixed-interval smoother of the pose EKF (`tilam process --smooth`; docs/method.md §Estimator
// upgrades): Rauch-Tung-Striebel over the filter's record of one run. The filter's estimate at time t uses the
// measurements up to t; the smoothed one uses every measurement of the run, so the ICP merge at the end of an
// interval corrects the whole interval, not only the pose after it. A review tool wants the latter; the robot,
// which must act now, has only the former.
//
// For the EKF's linearisation x_{k+1} ~ f(x_k) with Jacobian F_{k+1} at the filtered x_k:
//     C_k = P_k F_{k+1}^T (P^-_{k+1})^-1
//     xs_k = x_k + C_k (xs_{k+1} - x^-_{k+1})
//     Ps_k = P_k + C_k (Ps_{k+1} - P^-_{k+1}) C_k^T
// with angle differences wrapped. States with zero predicted variance (the odometry scale when it is not
// estimated) are inactive: they keep their filtered values and the gain is computed over the others.

#include <vector>

#include "tilam/core/localization/ekf.h"

namespace tilam {

/// One tick of the filter as the smoother needs it.
struct FilterStep {
  double t_s = 0.0;
  EkfCovariance jacobian = EkfCovariance::Identity();  ///< F of the prediction into this tick (I at the first)
  EkfState predicted = EkfState::Zero();               ///< the state after the prediction, before the updates
  EkfCovariance predicted_covariance = EkfCovariance::Zero();
  EkfState filtered = EkfState::Zero();  ///< after the tick's updates (IMU attitude, terrain, ICP)
  EkfCovariance filtered_covariance = EkfCovariance::Zero();
};

/// A smoothed state.
struct SmoothedStep {
  double t_s = 0.0;
  EkfState state = EkfState::Zero();
  EkfCovariance covariance = EkfCovariance::Zero();
};

/// Rauch-Tung-Striebel over `steps` (in time order). The last smoothed step is the last filtered one.
std::vector<SmoothedStep> smoothFixedInterval(const std::vector<FilterStep>& steps);

}  // namespace tilam
