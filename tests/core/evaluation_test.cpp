// Accuracy measures against hand-computed values on constructed trajectories.
#include "tilam/core/pipeline/evaluation.h"

#include <cmath>

#include <gtest/gtest.h>

namespace tilam {
namespace {

// A straight run along x at 0.1 m/s, sampled at 10 Hz, shifted by `offset` after `t_shift`.
Trajectory straight(double duration_s, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero(), double t_shift = 0.0) {
  Trajectory out;
  for (int k = 0; k <= static_cast<int>(std::lround(duration_s * 10.0)); ++k) {
    const double t = 0.1 * k;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.1 * t, 0.0, 0.0) + (t >= t_shift ? offset : Eigen::Vector3d::Zero());
    out.push_back({t, T});
  }
  return out;
}

TEST(Evaluation, ErrorStatsAreThePopulationMoments) {
  const ErrorStats s = errorStats({1.0, 2.0, 3.0, -2.0});
  EXPECT_DOUBLE_EQ(s.mean_m, 1.0);
  EXPECT_DOUBLE_EQ(s.variance_m2, (0.0 + 1.0 + 4.0 + 9.0) / 4.0);
  EXPECT_DOUBLE_EQ(s.std_m, std::sqrt(3.5));
  EXPECT_DOUBLE_EQ(s.rms_m, std::sqrt((1.0 + 4.0 + 9.0 + 4.0) / 4.0));
  EXPECT_DOUBLE_EQ(s.max_abs_m, 3.0);
  EXPECT_EQ(errorStats({}).mean_m, 0.0);
}

TEST(Evaluation, MarkerErrorsAreEstimateMinusTruthAtTheMarkerTimes) {
  const Trajectory estimate = straight(20.0, Eigen::Vector3d(0.03, -0.04, 0.0), 10.0);
  std::vector<Marker> markers;
  for (double t : {5.0, 12.0, 15.0, 30.0}) markers.push_back({t, Eigen::Vector3d(0.1 * t, 0.0, 0.0)});
  const MarkerErrors e = markerErrors(estimate, markers);
  EXPECT_EQ(e.num_markers, 4u);
  ASSERT_EQ(e.num_scored, 3u);  // t = 30 s is past the estimate
  EXPECT_NEAR(e.error_m[0].norm(), 0.0, 1e-12);
  EXPECT_NEAR((e.error_m[1] - Eigen::Vector3d(0.03, -0.04, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(e.x.mean_m, 0.02, 1e-12);
  EXPECT_NEAR(e.y.mean_m, -0.08 / 3.0, 1e-12);
  EXPECT_NEAR(e.d.mean_m, 0.1 / 3.0, 1e-12);
  EXPECT_NEAR(e.d.variance_m2, (2.0 * std::pow(0.05 - 0.1 / 3.0, 2) + std::pow(0.1 / 3.0, 2)) / 3.0, 1e-12);
}

TEST(Evaluation, AteAndRpeOfAConstantOffsetAndOfAStep) {
  const Trajectory truth = straight(100.0);
  // A constant offset: ATE = |offset| everywhere, RPE = 0.
  const TrajectoryErrors constant = trajectoryErrors(straight(100.0, Eigen::Vector3d(0.0, 0.05, 0.0)), truth, 1.0);
  EXPECT_EQ(constant.num_poses, truth.size());
  EXPECT_NEAR(constant.ate.mean_m, 0.05, 1e-12);
  EXPECT_NEAR(constant.rpe.max_abs_m, 0.0, 1e-12);
  // A 0.1 m jump at t = 50 s. Segments of 0.995 m end 100 samples (10 s, 1 m) later, since the path grows by
  // 1 cm a sample; the 100 that start in [40, 50) s span the jump and see 0.1 m, the other 801 see 0.
  const TrajectoryErrors step = trajectoryErrors(straight(100.0, Eigen::Vector3d(0.1, 0.0, 0.0), 50.0), truth, 0.995);
  EXPECT_NEAR(step.rpe.max_abs_m, 0.1, 1e-12);
  ASSERT_EQ(step.num_segments, 901u);
  EXPECT_NEAR(step.rpe.mean_m, 0.1 * 100.0 / 901.0, 1e-9);
}

TEST(Evaluation, ConvergencePeriodIsWhenThePerturbedRunStaysClose) {
  const Trajectory nominal = straight(60.0);
  // Error decays as 0.2 exp(-(t - 10) / 2) after t = 10 s: below 0.02 m from t = 10 + 2 ln 10 = 14.605 s.
  Trajectory perturbed = nominal;
  for (StampedPose& p : perturbed) p.T_W_B.translation().y() += 0.2 * std::exp(-std::max(0.0, p.t_s - 10.0) / 2.0);
  const double period = convergencePeriod(perturbed, nominal, 10.0, 0.02);
  EXPECT_NEAR(period, 4.7, 1e-9);  // first 10 Hz sample after 14.605 s is 14.7 s
  EXPECT_EQ(convergencePeriod(nominal, nominal, 10.0, 0.02), 0.0);
  Trajectory never = nominal;
  for (StampedPose& p : never) p.T_W_B.translation().z() += 0.5;
  EXPECT_EQ(convergencePeriod(never, nominal, 10.0, 0.02), -1.0);
}

}  // namespace
}  // namespace tilam
