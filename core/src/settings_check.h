#pragma once
// Internal: the field checks of the pipeline's settings structs (EkfSettings, PipelineSettings). Not public API.

#include <cmath>
#include <string>

#include "tilam/core/result.h"

namespace tilam::core_detail {

/// An Error naming `name` unless value is finite and > 0.
inline Status requirePositive(const char* name, double value) {
  if (!std::isfinite(value) || !(value > 0.0))
    return Error(std::string(name) + " must be finite and > 0, is " + std::to_string(value));
  return Status::ok();
}

/// An Error naming `name` unless value is finite and >= 0.
inline Status requireNonNegative(const char* name, double value) {
  if (!std::isfinite(value) || value < 0.0)
    return Error(std::string(name) + " must be finite and >= 0, is " + std::to_string(value));
  return Status::ok();
}

}  // namespace tilam::core_detail
