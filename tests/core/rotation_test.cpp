#include "tilam/core/rotation.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace tilam {
namespace {

constexpr double kDeg = M_PI / 180.0;

EulerZYX randomEuler(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), pitch(-1.5, 1.5), roll(-M_PI, M_PI);
  return {yaw(rng), pitch(rng), roll(rng)};
}

TEST(Rotation, MatchesAngleAxisProductZYX) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 200; ++i) {
    const EulerZYX e = randomEuler(rng);
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(e.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                                     Eigen::AngleAxisd(e.pitch_rad, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                     Eigen::AngleAxisd(e.roll_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
    EXPECT_TRUE(rotationFromEuler(e).isApprox(expected, 1e-12));
  }
}

TEST(Rotation, ErrataEntriesOfPaperMatrixA) {
  // docs/method.md §Errata: with the pitch sign of rotation.h, R(0,2) = c(yaw)s(pitch)c(roll) + s(yaw)s(roll) and
  // R(1,1) = s(yaw)s(pitch)s(roll) + c(yaw)c(roll); the paper's alpha is -pitch, so its row 3 is (s alpha, ...).
  const EulerZYX e{0.3, -0.2, 0.1};
  const Eigen::Matrix3d R = rotationFromEuler(e);
  const double cy = std::cos(e.yaw_rad), sy = std::sin(e.yaw_rad);
  const double sp = std::sin(e.pitch_rad);
  const double cr = std::cos(e.roll_rad), sr = std::sin(e.roll_rad);
  EXPECT_NEAR(R(0, 2), cy * sp * cr + sy * sr, 1e-15);
  EXPECT_NEAR(R(1, 1), sy * sp * sr + cy * cr, 1e-15);
  const double alpha_paper = -e.pitch_rad;
  EXPECT_NEAR(R(2, 0), std::sin(alpha_paper), 1e-15);
}

TEST(Rotation, PositivePitchTurnsNoseDown) {
  const Eigen::Vector3d nose = rotationFromEuler({0.0, 10.0 * kDeg, 0.0}) * Eigen::Vector3d::UnitX();
  EXPECT_LT(nose.z(), 0.0);
}

TEST(Rotation, EulerRoundTrip) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 500; ++i) {
    const EulerZYX e = randomEuler(rng);
    const EulerZYX back = eulerFromRotation(rotationFromEuler(e));
    EXPECT_NEAR(back.yaw_rad, e.yaw_rad, 1e-9);
    EXPECT_NEAR(back.pitch_rad, e.pitch_rad, 1e-9);
    EXPECT_NEAR(back.roll_rad, e.roll_rad, 1e-9);
  }
}

TEST(Rotation, GimbalLockStillReproducesTheRotation) {
  for (double pitch : {M_PI / 2.0, -M_PI / 2.0}) {
    const Eigen::Matrix3d R = rotationFromEuler({0.4, pitch, -0.7});
    EXPECT_TRUE(rotationFromEuler(eulerFromRotation(R)).isApprox(R, 1e-9));
  }
}

TEST(Rotation, DegreeRadianConstantsAgreeWithTheMathLibrary) {
  EXPECT_DOUBLE_EQ(90.0 * kDegToRad, std::acos(0.0));
  EXPECT_DOUBLE_EQ(180.0 * kDegToRad, std::atan2(0.0, -1.0));
  EXPECT_DOUBLE_EQ(std::atan(1.0) * kRadToDeg, 45.0);
  EXPECT_DOUBLE_EQ(kDegToRad * kRadToDeg, 1.0);
}

TEST(Rotation, WrapAngleIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrapAngle(M_PI), M_PI);
  EXPECT_DOUBLE_EQ(wrapAngle(-M_PI), M_PI);
  EXPECT_NEAR(wrapAngle(3.0 * M_PI + 0.1), -M_PI + 0.1, 1e-12);
  EXPECT_NEAR(wrapAngle(-0.25), -0.25, 1e-15);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> any(-100.0, 100.0);
  for (int i = 0; i < 1000; ++i) {
    const double a = any(rng), w = wrapAngle(a);
    EXPECT_GT(w, -M_PI);
    EXPECT_LE(w, M_PI);
    EXPECT_NEAR(std::remainder(a - w, 2.0 * M_PI), 0.0, 1e-9);
  }
}

TEST(Rotation, TransformRoundTripThroughInverse) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> t(-50.0, 50.0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Isometry3d T = makeTransform({t(rng), t(rng), t(rng)}, randomEuler(rng));
    const Eigen::Vector3d p(t(rng), t(rng), t(rng));
    EXPECT_TRUE((T.inverse() * (T * p)).isApprox(p, 1e-12));
    EXPECT_TRUE((T * T.inverse()).matrix().isApprox(Eigen::Matrix4d::Identity(), 1e-12));
  }
}

// Oracle: finite differences of the Euler angles along a body-frame rotation, R(t) = R0 * exp(t [w]x).
TEST(Rotation, EulerRatesMatchFiniteDifferences) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI), tilt(-1.2, 1.2), w(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const EulerZYX e{yaw(rng), tilt(rng), tilt(rng)};
    const Eigen::Vector3d omega(w(rng), w(rng), w(rng));
    const double h = 1e-6;
    const Eigen::Matrix3d R0 = rotationFromEuler(e);
    const auto at = [&](double t) {
      return eulerFromRotation(R0 * Eigen::AngleAxisd(t * omega.norm(), omega.normalized()).toRotationMatrix());
    };
    const EulerZYX plus = at(h), minus = at(-h);
    const Eigen::Vector3d numeric(wrapAngle(plus.yaw_rad - minus.yaw_rad) / (2 * h),
                                  wrapAngle(plus.pitch_rad - minus.pitch_rad) / (2 * h),
                                  wrapAngle(plus.roll_rad - minus.roll_rad) / (2 * h));
    EXPECT_TRUE((eulerRatesFromBodyRates(e) * omega).isApprox(numeric, 1e-5))
        << "analytic " << (eulerRatesFromBodyRates(e) * omega).transpose() << " numeric " << numeric.transpose();
  }
}

}  // namespace
}  // namespace tilam
