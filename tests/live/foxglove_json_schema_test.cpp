// The check of Foxglove's JSON Schema subset (foxglove_json_schema.h) on its own: it accepts what Foxglove's
// viewers parse and refuses the rest, naming the place; messages are checked against a schema.
#include "foxglove_json_schema.h"

#include <gtest/gtest.h>

#include <string>

#include <nlohmann/json.hpp>

namespace tilam::live::test {
namespace {

using nlohmann::json;

// True when one of `problems` contains `part`.
bool mentions(const std::vector<std::string>& problems, const std::string& part) {
  for (const std::string& p : problems) {
    if (p.find(part) != std::string::npos) return true;
  }
  return false;
}

json schemaWith(const std::string& name, json property) {
  return {{"type", "object"}, {"properties", {{"message", {{"type", "string"}}}, {name, std::move(property)}}}};
}

TEST(FoxgloveJsonSchema, AcceptsTheSubset) {
  const json schema = {
      {"type", "object"},
      {"title", "tilam.Example"},
      {"description", "every kind of field"},
      {"properties",
       {{"s", {{"type", "string"}, {"description", "text"}}},
        {"bytes", {{"type", "string"}, {"contentEncoding", "base64"}}},
        {"n", {{"type", "number"}}},
        {"i", {{"type", "integer"}}},
        {"b", {{"type", "boolean"}}},
        {"nested", {{"type", "object"}, {"properties", {{"x", {{"type", "number"}}}}}, {"required", {"x"}}}},
        {"empty", {{"type", "object"}, {"properties", json::object()}}},
        {"list", {{"type", "array"}, {"items", {{"type", "integer"}}}}},
        {"records",
         {{"type", "array"},
          {"items", {{"type", "object"}, {"properties", {{"name", {{"type", "string"}}}}}, {"required", {"name"}}}}}}}},
      {"required", {"s", "n"}}};
  EXPECT_EQ(joined(foxgloveSchemaProblems(schema)), "");
  EXPECT_EQ(joined(foxgloveSchemaProblems(schema.dump())), "");
}

// The schema tilam-robot advertised for /tilam/scan_now's response before issue 23: Foxglove refused it
// ("Unsupported type [\"number\",\"null\"] for eta_s").
TEST(FoxgloveJsonSchema, RefusesATypeListAsTheOldScanNowResponseHad) {
  const json old_scan_now = {
      {"type", "object"},
      {"properties",
       {{"message", {{"type", "string"}}},
        {"next_scan", {{"type", {"integer", "null"}}, {"description", "index of the scan that will be used"}}},
        {"eta_s", {{"type", {"number", "null"}}, {"description", "wall-clock seconds until it is taken"}}}}},
      {"required", {"message", "next_scan", "eta_s"}}};
  const std::vector<std::string> problems = foxgloveSchemaProblems(old_scan_now);
  EXPECT_TRUE(mentions(problems, "properties.eta_s.type: [\"number\",\"null\"] is not one type string"))
      << joined(problems);
  EXPECT_TRUE(mentions(problems, "properties.next_scan.type: [\"integer\",\"null\"]")) << joined(problems);
}

TEST(FoxgloveJsonSchema, RefusesWhatFoxgloveDoesNotParse) {
  const struct {
    json schema;
    std::string expected;
  } cases[] = {
      {schemaWith("x", {{"type", "null"}}), "properties.x.type: \"null\" is not one of"},
      {schemaWith("x", {{"type", "tuple"}}), "properties.x.type: \"tuple\" is not one of"},
      {schemaWith("x", {{"description", "no type"}}), "properties.x.type: missing"},
      {schemaWith("x", {{"type", "object"}}), "properties.x.properties: an object needs"},
      {schemaWith("x", {{"type", "array"}}), "properties.x.items: an array needs"},
      {schemaWith("x", {{"type", "array"}, {"items", {{"type", "array"}, {"items", {{"type", "number"}}}}}}),
       "properties.x.items.type: an array of arrays"},
      {schemaWith("x", {{"type", "array"}, {"items", {{"type", "string"}, {"contentEncoding", "base64"}}}}),
       "properties.x.items.contentEncoding: not in the subset"},
      {schemaWith("x", {{"type", "string"}, {"contentEncoding", "hex"}}), "properties.x.contentEncoding: \"hex\""},
      {schemaWith("x", {{"type", "array"}, {"items", {{"type", {"number", "null"}}}}}),
       "properties.x.items.type: [\"number\",\"null\"]"},
      {schemaWith("x", {{"type", "string"}, {"enum", {"a", "b"}}}), "properties.x.enum: not in the subset"},
      {schemaWith("x", {{"type", "integer"}, {"oneOf", {{{"const", 1}, {"title", "ONE"}}}}}),
       "properties.x.oneOf: not in the subset"},
      {schemaWith("x", {{"type", "number"}, {"description", 3}}), "properties.x.description: expected a string"},
      {{{"type", "object"}, {"properties", json::object()}, {"additionalProperties", false}},
       "additionalProperties: not in the subset"},
      {{{"type", "object"}, {"properties", {{"a", {{"type", "string"}}}}}, {"required", {"a", "b"}}},
       "required: \"b\" is not a property"},
      {{{"type", "object"}, {"properties", {{"a", {{"type", "string"}}}}}, {"required", "a"}},
       "required: expected an array"},
      {{{"type", "array"}, {"items", {{"type", "number"}}}}, "type: \"array\" at the root"},
      {{{"type", "object"}}, "properties: an object needs"},
      {json::array(), "the schema: a schema is a JSON object"},
  };
  for (const auto& c : cases) {
    const std::vector<std::string> problems = foxgloveSchemaProblems(c.schema);
    EXPECT_TRUE(mentions(problems, c.expected)) << c.schema.dump() << " -> " << joined(problems);
  }
  EXPECT_TRUE(mentions(foxgloveSchemaProblems(std::string("{\"type\": ")), "the schema is not JSON"));
}

TEST(FoxgloveJsonSchema, ChecksAMessageAgainstItsSchema) {
  const json schema = {
      {"type", "object"},
      {"properties",
       {{"message", {{"type", "string"}}},
        {"count", {{"type", "integer"}}},
        {"eta_s", {{"type", "number"}}},
        {"ok", {{"type", "boolean"}}},
        {"scans", {{"type", "array"}, {"items", {{"type", "integer"}}}}},
        {"newest", {{"type", "object"}, {"properties", {{"scan", {{"type", "integer"}}}}}, {"required", {"scan"}}}}}},
      {"required", {"message", "count"}}};
  EXPECT_EQ(joined(messageProblems(schema, json::parse(R"({"message": "m", "count": 3})"))), "");
  EXPECT_EQ(joined(messageProblems(schema, json::parse(R"({"message": "m", "count": 3, "eta_s": 2, "ok": true,
                                                            "scans": [1, 2], "newest": {"scan": 4}})"))),
            "");
  const struct {
    const char* message;
    const char* expected;
  } cases[] = {
      {R"({"message": "m", "count": 3, "eta_s": null})", "eta_s: null (a value the robot does not know is left out"},
      {R"({"message": "m"})", "count: required, missing"},
      {R"({"message": "m", "count": 1.5})", "count: 1.5 is not of type integer"},
      {R"({"message": "m", "count": 1, "eta_s": "soon"})", "eta_s: \"soon\" is not of type number"},
      {R"({"message": "m", "count": 1, "ok": 1})", "ok: 1 is not of type boolean"},
      {R"({"message": 7, "count": 1})", "message: 7 is not of type string"},
      {R"({"message": "m", "count": 1, "scans": [1, null]})", "scans[1]: null"},
      {R"({"message": "m", "count": 1, "scans": {"a": 1}})", "scans: {\"a\":1} is not of type array"},
      {R"({"message": "m", "count": 1, "newest": {}})", "newest.scan: required, missing"},
      {R"({"message": "m", "count": 1, "newest": {"scan": 1, "used": true}})", "newest.used: not in the schema"},
      {R"({"message": "m", "count": 1, "extra": 0})", "extra: not in the schema"},
      {R"([1, 2])", "the message: [1,2] is not of type object"},
  };
  for (const auto& c : cases) {
    const std::vector<std::string> problems = messageProblems(schema, json::parse(c.message));
    EXPECT_TRUE(mentions(problems, c.expected)) << c.message << " -> " << joined(problems);
  }
  // A schema outside the subset is refused before any message is checked against it.
  EXPECT_TRUE(mentions(messageProblems(schemaWith("eta_s", {{"type", {"number", "null"}}}),
                                       json::parse(R"({"message": "m", "eta_s": null})")),
                       "the schema is outside the subset"));
}

}  // namespace
}  // namespace tilam::live::test
