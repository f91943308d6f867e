#pragma once
// Internal: a JSON document that remembers the line of every value, so that type errors can say
// "session.json:12: robot.footprint_width_m: expected a number, found string \"abc\"" although
// nlohmann::json keeps no positions. Not part of the public API.

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "tilam/core/result.h"

namespace tilam::io_detail {

/// A parsed document plus the line of each value, keyed by its path: "" for the root, "robot",
/// "robot.T_B_L[2][3]", "scans[0].file".
class JsonDocument {
 public:
  /// Parses `text`; syntax errors become "source:line:column: <nlohmann's reason>", duplicate keys are errors.
  static Result<JsonDocument> parse(std::string_view text, std::string_view source);

  const nlohmann::json& root() const noexcept { return root_; }
  const std::string& source() const noexcept { return source_; }
  /// "source:line: " for the value at `path`; "source: " if the path is unknown.
  std::string at(const std::string& path) const;

  /// Path of a member or an element below `parent`.
  static std::string child(const std::string& parent, std::string_view key);
  static std::string element(const std::string& parent, std::size_t index);

  // Typed access. Each returns an Error that names the place and what was found when the value (or member
  // `key` of the object `object` at `path`) is missing or of the wrong type.
  Result<const nlohmann::json*> member(const nlohmann::json& object, const std::string& path, const char* key) const;
  Status expectObject(const nlohmann::json& value, const std::string& path) const;
  Status expectArray(const nlohmann::json& value, const std::string& path, std::size_t size_or_zero = 0) const;
  Status onlyKeys(const nlohmann::json& object, const std::string& path, std::initializer_list<const char*> keys) const;
  Status number(const nlohmann::json& value, const std::string& path, double& out) const;
  Status integer(const nlohmann::json& value, const std::string& path, std::int64_t min, std::int64_t max,
                 std::int64_t& out) const;
  Status unsignedInteger(const nlohmann::json& value, const std::string& path, std::uint64_t& out) const;
  Status string(const nlohmann::json& value, const std::string& path, std::string& out) const;

  /// "string \"abc\"", "number 3.5", "boolean true", "null", "an object", "an array".
  static std::string describe(const nlohmann::json& value);

 private:
  nlohmann::json root_;
  std::unordered_map<std::string, std::size_t> lines_;
  std::string source_;
};

}  // namespace tilam::io_detail
