#pragma once
// Internal: a JSON document that remembers the line of every value, so that type errors can say
// "session.json:12: robot.footprint_width_m: expected a number, found string \"abc\"" although
// nlohmann::json keeps no positions. Not part of the public API.

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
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

// The members of one JSON object; every accessor names the object's path in its errors.
/// How formatJson lays out a document: scalars, empty values and arrays of scalars go on one line; so do
/// objects whose one-line text fits inline_object_max_chars and, whatever their length, such objects inside
/// arrays (records).
struct JsonLayout {
  std::size_t inline_object_max_chars = 120;
  /// Objects may hold arrays of scalars and still go on one line (else only scalars).
  bool inline_objects_with_arrays = false;
  /// Arrays of strings longer than inline_object_max_chars get one string per line.
  bool split_long_string_arrays = false;
};

/// Two-space indented text of `j` in `layout`, with a final newline. Same document, same bytes.
std::string formatJson(const nlohmann::ordered_json& j, const JsonLayout& layout);

class ObjectReader {
 public:
  ObjectReader(const JsonDocument& doc, const nlohmann::json& object, std::string path)
      : doc_(doc), object_(object), path_(std::move(path)) {}

  const std::string& path() const { return path_; }
  /// "file:line: " of this object.
  std::string at() const { return doc_.at(path_); }
  std::string childPath(const char* key) const { return JsonDocument::child(path_, key); }
  Status onlyKeys(std::initializer_list<const char*> keys) const { return doc_.onlyKeys(object_, path_, keys); }
  Result<const nlohmann::json*> member(const char* key) const { return doc_.member(object_, path_, key); }

  Status number(const char* key, double& out) const {
    auto v = member(key);
    if (!v) return v.error();
    return doc_.number(**v, childPath(key), out);
  }
  Status integer(const char* key, std::int64_t min, std::int64_t max, std::int64_t& out) const {
    auto v = member(key);
    if (!v) return v.error();
    return doc_.integer(**v, childPath(key), min, max, out);
  }
  Status integer(const char* key, int& out) const {
    std::int64_t v = 0;
    TILAM_RETURN_IF_ERROR(integer(key, std::numeric_limits<int>::min(), std::numeric_limits<int>::max(), v));
    out = static_cast<int>(v);
    return Status::ok();
  }
  Status unsignedInteger(const char* key, std::uint64_t& out) const {
    auto v = member(key);
    if (!v) return v.error();
    return doc_.unsignedInteger(**v, childPath(key), out);
  }
  Status string(const char* key, std::string& out) const {
    auto v = member(key);
    if (!v) return v.error();
    return doc_.string(**v, childPath(key), out);
  }
  Status boolean(const char* key, bool& out) const {
    auto v = member(key);
    if (!v) return v.error();
    if (!(*v)->is_boolean())
      return Error(doc_.at(childPath(key)) + childPath(key) + ": expected true or false, found " +
                   JsonDocument::describe(**v));
    out = (*v)->get<bool>();
    return Status::ok();
  }
  Status exactString(const char* key, const char* expected) const {
    std::string value;
    TILAM_RETURN_IF_ERROR(string(key, value));
    if (value != expected)
      return Error(doc_.at(childPath(key)) + childPath(key) + ": expected \"" + expected + "\", found " +
                   JsonDocument::describe(nlohmann::json(value)));
    return Status::ok();
  }
  Result<ObjectReader> object(const char* key) const {
    auto v = member(key);
    if (!v) return v.error();
    TILAM_RETURN_IF_ERROR(doc_.expectObject(**v, childPath(key)));
    return ObjectReader(doc_, **v, childPath(key));
  }
  /// An array of n numbers.
  Status numbers(const char* key, std::size_t n, double* out) const {
    auto v = member(key);
    if (!v) return v.error();
    const std::string path = childPath(key);
    TILAM_RETURN_IF_ERROR(doc_.expectArray(**v, path, n));
    for (std::size_t k = 0; k < n; ++k)
      TILAM_RETURN_IF_ERROR(doc_.number((**v)[k], JsonDocument::element(path, k), out[k]));
    return Status::ok();
  }

 private:
  const JsonDocument& doc_;
  const nlohmann::json& object_;
  std::string path_;
};

}  // namespace tilam::io_detail
