#pragma once
// The JSON Schema subset that Foxglove's viewers parse, as a check for the tests: what tilam-robot advertises for
// its JSON channels and services must stay inside it, and what it sends must fit the schema it advertised.
//
// Foxglove Studio turns a channel's JSON schema into message definitions (its parseJsonSchema, in
// @foxglove/mcap-support) and drops the channel ("Failed to parse channel schema") when it meets anything it does
// not handle. What it reads: "type" (one string; the root and every nested object "object", with "properties"),
// "properties", "items" (of an array; an array of arrays is refused), "contentEncoding" ("base64" on a string) and
// a "oneOf" of numeric constants. A "type" given as an array (["number", "null"]) or as "null", an object
// without "properties" and an array without "items" are refused. Everything else it ignores.
//
// The subset checked here is that, narrowed to what a schema needs to say what the viewer shows: an object is
// {"type": "object", "properties": {...}, "required": [...]}, an array {"type": "array", "items": {...}}, a
// value {"type": "string" | "number" | "integer" | "boolean"} ("contentEncoding": "base64" on a string property);
// "description" and "title" anywhere. Any other keyword (additionalProperties, enum, oneOf, $ref, format, ...)
// is refused: a viewer would ignore it, so a schema must not rely on it. Unknown values are left out of a
// message, so a message never holds null.

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tilam::live::test {

/// What is outside the subset in `schema`, one line per problem naming its place ("properties.eta_s.type:
/// ..."); empty when the schema is inside it.
std::vector<std::string> foxgloveSchemaProblems(const nlohmann::json& schema);
/// The same for schema text as advertised (not JSON is a problem too).
std::vector<std::string> foxgloveSchemaProblems(const std::string& schema_text);

/// Where `message` does not fit `schema` (which must be inside the subset): a value of another type, a null, a
/// required field missing, a field the schema does not list. Empty when it fits.
std::vector<std::string> messageProblems(const nlohmann::json& schema, const nlohmann::json& message);

/// The problems joined by "; " (for a test's failure message).
std::string joined(const std::vector<std::string>& problems);

}  // namespace tilam::live::test
