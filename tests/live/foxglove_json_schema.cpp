#include "foxglove_json_schema.h"

#include <set>
#include <string>

namespace tilam::live::test {
namespace {

using nlohmann::json;

const std::set<std::string> kValueTypes = {"string", "number", "integer", "boolean"};

std::string at(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }
std::string place(const std::string& path) { return path.empty() ? "the schema" : path; }

// One schema node: the root (an object), a property, or an array's items (`item`: no arrays of arrays, no
// contentEncoding, as Foxglove refuses both there).
void checkNode(const json& s, const std::string& path, bool root, bool item, std::vector<std::string>& out) {
  if (!s.is_object()) {
    out.push_back(place(path) + ": a schema is a JSON object, got " + s.dump());
    return;
  }
  const auto type_it = s.find("type");
  if (type_it == s.end()) {
    out.push_back(at(path, "type") + ": missing (Foxglove needs one type string for every field)");
    return;
  }
  if (!type_it->is_string()) {
    out.push_back(at(path, "type") + ": " + type_it->dump() +
                  " is not one type string (Foxglove takes exactly one; an unknown value is left out, not null)");
    return;
  }
  const std::string type = *type_it;
  std::set<std::string> keywords = {"type", "description", "title"};
  if (root && type != "object") {
    out.push_back(at(path, "type") + ": \"" + type + "\" at the root; a message schema is an \"object\"");
    return;
  }
  if (type == "object") {
    keywords.insert({"properties", "required"});
    const auto properties = s.find("properties");
    if (properties == s.end() || !properties->is_object()) {
      out.push_back(at(path, "properties") + ": an object needs \"properties\" as a JSON object (Foxglove reads them)");
    } else {
      for (const auto& [name, property] : properties->items())
        checkNode(property, at(path, "properties." + name), false, false, out);
    }
    if (const auto required = s.find("required"); required != s.end()) {
      if (!required->is_array()) {
        out.push_back(at(path, "required") + ": expected an array of property names, got " + required->dump());
      } else {
        std::set<std::string> seen;
        for (const json& name : *required) {
          if (!name.is_string()) {
            out.push_back(at(path, "required") + ": " + name.dump() + " is not a property name");
          } else if (!seen.insert(name.get<std::string>()).second) {
            out.push_back(at(path, "required") + ": \"" + name.get<std::string>() + "\" is listed twice");
          } else if (properties == s.end() || !properties->is_object() ||
                     !properties->contains(name.get<std::string>())) {
            out.push_back(at(path, "required") + ": \"" + name.get<std::string>() + "\" is not a property");
          }
        }
      }
    }
  } else if (type == "array") {
    keywords.insert("items");
    if (item) out.push_back(at(path, "type") + ": an array of arrays (Foxglove refuses array items of type array)");
    const auto items = s.find("items");
    if (items == s.end()) {
      out.push_back(at(path, "items") + ": an array needs \"items\" (Foxglove reads their type)");
    } else {
      checkNode(*items, at(path, "items"), false, true, out);
    }
  } else if (kValueTypes.count(type) != 0) {
    if (type == "string" && !item) {
      keywords.insert("contentEncoding");
      if (const auto encoding = s.find("contentEncoding"); encoding != s.end() && *encoding != "base64")
        out.push_back(at(path, "contentEncoding") + ": " + encoding->dump() + "; Foxglove takes only \"base64\"");
    }
  } else {
    out.push_back(at(path, "type") + ": \"" + type +
                  "\" is not one of object, array, string, number, integer, boolean (Foxglove refuses it; an "
                  "unknown value is left out, not null)");
  }
  for (const auto& [keyword, value] : s.items()) {
    if (keywords.count(keyword) == 0) {
      out.push_back(at(path, keyword) + ": not in the subset Foxglove's viewers parse (type, properties, items, " +
                    "required, description, title" + (keywords.count("contentEncoding") ? ", contentEncoding" : "") +
                    ")");
    } else if ((keyword == "description" || keyword == "title") && !value.is_string()) {
      out.push_back(at(path, keyword) + ": expected a string, got " + value.dump());
    }
  }
}

std::string describe(const json& v) {
  const std::string text = v.dump();
  return text.size() <= 60 ? text : text.substr(0, 57) + "...";
}

void checkValue(const json& schema, const json& v, const std::string& path, std::vector<std::string>& out) {
  const std::string where = path.empty() ? "the message" : path;
  if (v.is_null()) {
    out.push_back(where + ": null (a value the robot does not know is left out, not sent as null)");
    return;
  }
  const std::string type = schema.value("type", "");
  const auto mismatch = [&] { out.push_back(where + ": " + describe(v) + " is not of type " + type); };
  if (type == "object") {
    if (!v.is_object()) return mismatch();
    const json& properties = schema.at("properties");
    for (const auto& [key, value] : v.items()) {
      const auto property = properties.find(key);
      if (property == properties.end()) {
        out.push_back(at(path, key) + ": not in the schema");
      } else {
        checkValue(*property, value, at(path, key), out);
      }
    }
    for (const json& name : schema.value("required", json::array())) {
      if (!v.contains(name.get<std::string>()))
        out.push_back(at(path, name.get<std::string>()) + ": required, missing");
    }
  } else if (type == "array") {
    if (!v.is_array()) return mismatch();
    for (std::size_t i = 0; i < v.size(); ++i)
      checkValue(schema.at("items"), v[i], path + "[" + std::to_string(i) + "]", out);
  } else if (type == "string") {
    if (!v.is_string()) mismatch();
  } else if (type == "number") {
    if (!v.is_number()) mismatch();
  } else if (type == "integer") {
    if (!v.is_number_integer()) mismatch();
  } else if (type == "boolean") {
    if (!v.is_boolean()) mismatch();
  } else {
    out.push_back(where + ": the schema's type " + schema.value("type", json()).dump() + " is outside the subset");
  }
}

}  // namespace

std::vector<std::string> foxgloveSchemaProblems(const nlohmann::json& schema) {
  std::vector<std::string> out;
  checkNode(schema, "", true, false, out);
  return out;
}

std::vector<std::string> foxgloveSchemaProblems(const std::string& schema_text) {
  const json schema = json::parse(schema_text, nullptr, false);
  if (schema.is_discarded()) return {"the schema is not JSON: " + describe(json(schema_text))};
  return foxgloveSchemaProblems(schema);
}

std::vector<std::string> messageProblems(const nlohmann::json& schema, const nlohmann::json& message) {
  std::vector<std::string> out;
  const std::vector<std::string> schema_problems = foxgloveSchemaProblems(schema);
  if (!schema_problems.empty()) return {"the schema is outside the subset: " + joined(schema_problems)};
  checkValue(schema, message, "", out);
  return out;
}

std::string joined(const std::vector<std::string>& problems) {
  std::string text;
  for (const std::string& p : problems) text += (text.empty() ? "" : "; ") + p;
  return text;
}

}  // namespace tilam::live::test
