#pragma once
// Rigid transforms as text files: a 4x4 matrix, row-major, whitespace- or comma-separated, as written by
// small_gicp, fast_gicp, CloudCompare and `tilam merge --out`.

#include <filesystem>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "tilam/core/result.h"

namespace tilam {

/// Parses 16 numbers (4 rows of 4; '#' starts a comment) into a rigid transform. The last row must be
/// 0 0 0 1 and the rotation orthonormal to 1e-4 (files often keep 6 digits); the rotation is then
/// re-orthonormalised. `source` names the text in messages.
Result<Eigen::Isometry3d> parseTransform(std::string_view text, std::string_view source);

/// Reads a transform file (parseTransform).
Result<Eigen::Isometry3d> readTransformFile(const std::filesystem::path& path);

/// The 4x4 matrix as text, one row per line, shortest exact numbers.
std::string formatTransform(const Eigen::Isometry3d& T);

/// Writes formatTransform(T) atomically.
[[nodiscard]] Status writeTransformFile(const std::filesystem::path& path, const Eigen::Isometry3d& T);

/// A rotation near-orthonormal to `tolerance` made exactly orthonormal (nearest rotation, via SVD); an Error
/// when it is not a rotation within the tolerance (reflection, scale, NaN). `what` names it in messages.
Result<Eigen::Matrix3d> nearestRotation(const Eigen::Matrix3d& R, double tolerance, std::string_view what);

}  // namespace tilam
