#pragma once
// Rigid transforms and the one Euler convention used throughout TILAM (docs/method.md §Conventions).
//
// Convention: intrinsic Z-Y'-X'' (yaw, pitch, roll), right-handed rotations about the axes of a
// forward-left-up body frame (REP-103):
//
//     R_W_B = Rz(yaw) * Ry(pitch) * Rx(roll)
//
// Pitch sign: positive pitch turns the nose DOWN (a right-handed rotation about +y_B, which points left).
// A robot climbing a slope therefore has negative pitch. The paper's pitch α is nose-up-positive:
// α_paper = -pitch. Its matrix A of eq. 10 is R_W_B with that sign (and the two typos of docs/method.md §Errata).
//
// Transforms are Eigen::Isometry3d named by frames: T_W_B maps base coordinates into world coordinates.

#include <Eigen/Geometry>

namespace tilam {

/// Degrees to radians and back: angle_rad = angle_deg * kDegToRad. The one definition for the whole code.
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

/// Yaw, pitch, roll in radians in the convention above.
struct EulerZYX {
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
};

/// Wraps an angle to (-pi, pi].
double wrapAngle(double angle_rad);

/// R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rotationFromEuler(const EulerZYX& euler);

/// The inverse of rotationFromEuler, with pitch in [-pi/2, pi/2] and yaw, roll in (-pi, pi].
/// At gimbal lock (|pitch| = pi/2) roll is set to 0 and yaw absorbs the remaining rotation.
EulerZYX eulerFromRotation(const Eigen::Matrix3d& R);

/// A rigid transform from a translation and Euler angles.
Eigen::Isometry3d makeTransform(const Eigen::Vector3d& translation, const EulerZYX& euler);

/// The matrix E with (yaw_dot, pitch_dot, roll_dot) = E * (wx, wy, wz), where w is the angular velocity in
/// the body frame. Rows are in state order (yaw, pitch, roll), as the paper's matrix B of eq. 10 should be.
/// Singular at |pitch| = pi/2 (the caller must keep away from it).
Eigen::Matrix3d eulerRatesFromBodyRates(const EulerZYX& euler);

}  // namespace tilam
