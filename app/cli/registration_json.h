#pragma once
// How the command line shows a RegistrationResult and compares transforms (merge and the benches share it).

#include <string>

#include <nlohmann/json.hpp>

#include "tilam/core/registration/registration.h"

namespace tilam::cli {

/// The 4x4 matrix as nested JSON arrays, row-major.
nlohmann::ordered_json matrixJson(const Eigen::Isometry3d& T);

/// Every field of the result.
nlohmann::ordered_json registrationResultJson(const RegistrationResult& r);

/// Translation (metres) and rotation (degrees) of T_a^-1 T_b.
struct PoseError {
  double translation_m = 0.0;
  double rotation_deg = 0.0;
};
PoseError poseError(const Eigen::Isometry3d& T_a, const Eigen::Isometry3d& T_b);

/// {"translation_m": ..., "rotation_deg": ...}.
nlohmann::ordered_json poseErrorJson(const PoseError& e);

/// A few human-readable lines: the transform, its pose form and the quality numbers.
std::string describeRegistration(const RegistrationResult& r);

}  // namespace tilam::cli
