#pragma once
// Internal: the field checks of core's settings structs. Not public API.

#include <cmath>
#include <sstream>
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

/// Finite and > 0; finite and >= 0.
inline bool isPositive(double v) { return std::isfinite(v) && v > 0.0; }
inline bool isNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

/// "<settings>: <field> = <value>, expected <expected>", the terrain settings' wording.
inline std::string fieldError(const char* settings, const char* field, double value, const char* expected) {
  std::ostringstream s;
  s << settings << ": " << field << " = " << value << ", expected " << expected;
  return s.str();
}

}  // namespace tilam::core_detail
