#pragma once
// How the command line shows a RegistrationResult (merge and bench share it).

#include <string>

#include <nlohmann/json.hpp>

#include "tilam/core/registration/registration.h"

namespace tilam::cli {

/// The 4x4 matrix as nested JSON arrays, row-major.
nlohmann::ordered_json matrixJson(const Eigen::Isometry3d& T);

/// Every field of the result.
nlohmann::ordered_json registrationResultJson(const RegistrationResult& r);

/// A few human-readable lines: the transform, its pose form and the quality numbers.
std::string describeRegistration(const RegistrationResult& r);

}  // namespace tilam::cli
