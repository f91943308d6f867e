#include "json_document.h"

#include <algorithm>
#include <iterator>
#include <vector>

namespace tilam::io_detail {
namespace {

// An input iterator over the text that publishes how many characters the parser has consumed. When the
// parser reports a value it has consumed the value's last character, or for a number the character that
// ended it; counting the newlines before the last consumed character therefore gives the value's line.
class CountingIterator {
 public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  CountingIterator(const char* p, const char* base, std::size_t* consumed) : p_(p), base_(base), consumed_(consumed) {}
  reference operator*() const { return *p_; }
  CountingIterator& operator++() {
    ++p_;
    *consumed_ = static_cast<std::size_t>(p_ - base_);
    return *this;
  }
  CountingIterator operator++(int) {
    CountingIterator before = *this;
    ++*this;
    return before;
  }
  bool operator==(const CountingIterator& other) const { return p_ == other.p_; }
  bool operator!=(const CountingIterator& other) const { return p_ != other.p_; }

 private:
  const char* p_;
  const char* base_;
  std::size_t* consumed_;
};

// Builds the DOM (like nlohmann's own DOM parser) and records the line of every value by path.
class LineTrackingSax {
 public:
  using json = nlohmann::json;

  LineTrackingSax(std::string_view text, const std::size_t* consumed, json& root,
                  std::unordered_map<std::string, std::size_t>& lines)
      : text_(text), consumed_(consumed), root_(root), lines_(lines) {}

  bool null() { return add(nullptr); }
  bool boolean(bool v) { return add(v); }
  bool number_integer(json::number_integer_t v) { return add(v); }
  bool number_unsigned(json::number_unsigned_t v) { return add(v); }
  bool number_float(json::number_float_t v, const json::string_t& /*text*/) { return add(v); }
  bool string(json::string_t& v) { return add(std::move(v)); }
  bool binary(json::binary_t& /*v*/) { return false; }  // JSON text has no binary values
  bool start_object(std::size_t /*size*/) { return add(json::object(), true); }
  bool start_array(std::size_t /*size*/) { return add(json::array(), true); }
  bool end_object() { return pop(); }
  bool end_array() { return pop(); }
  bool key(json::string_t& k) {
    const Frame& top = stack_.back();
    if (top.value->contains(k)) {
      error_line_ = currentLine();
      error_ = "duplicate key '" + k + "' in " + (top.path.empty() ? std::string("the top-level object") : top.path);
      return false;
    }
    key_ = std::move(k);
    return true;
  }
  bool parse_error(std::size_t position, const std::string& /*last_token*/, const nlohmann::json::exception& ex) {
    error_position_ = position;
    error_ = ex.what();
    return false;
  }

  const std::string& error() const { return error_; }
  std::size_t errorLine() const { return error_line_; }
  std::size_t errorPosition() const { return error_position_; }

 private:
  struct Frame {
    json* value;
    std::string path;
  };

  // Line of the character consumed last but one (see CountingIterator), counted incrementally.
  std::size_t currentLine() {
    const std::size_t end = std::min(*consumed_ > 0 ? *consumed_ - 1 : 0, text_.size());
    if (end > counted_) {
      line_ += static_cast<std::size_t>(std::count(text_.begin() + static_cast<std::ptrdiff_t>(counted_),
                                                   text_.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
      counted_ = end;
    }
    return line_;
  }

  bool add(json&& value, bool container = false) {
    const std::size_t line = currentLine();
    json* slot = nullptr;
    std::string path;
    if (stack_.empty()) {
      root_ = std::move(value);
      slot = &root_;
    } else {
      Frame& top = stack_.back();
      if (top.value->is_object()) {
        path = JsonDocument::child(top.path, key_);
        slot = &((*top.value)[key_] = std::move(value));
      } else {
        path = JsonDocument::element(top.path, top.value->size());
        top.value->push_back(std::move(value));
        slot = &top.value->back();
      }
    }
    lines_[path] = line;
    if (container) stack_.push_back(Frame{slot, std::move(path)});
    return true;
  }

  bool pop() {
    stack_.pop_back();
    return true;
  }

  std::string_view text_;
  const std::size_t* consumed_;
  json& root_;
  std::unordered_map<std::string, std::size_t>& lines_;
  std::vector<Frame> stack_;
  std::string key_;
  std::size_t counted_ = 0;
  std::size_t line_ = 1;
  std::string error_;
  std::size_t error_line_ = 0;
  std::size_t error_position_ = 0;
};

// nlohmann's message without "[json.exception.parse_error.101] parse error at line 3, column 5: ".
std::string stripNlohmannPrefix(std::string message) {
  if (!message.empty() && message.front() == '[') {
    const std::size_t close = message.find("] ");
    if (close != std::string::npos) message.erase(0, close + 2);
  }
  if (message.rfind("parse error", 0) == 0) {
    const std::size_t colon = message.find(": ");
    if (colon != std::string::npos) message.erase(0, colon + 2);
  }
  return message;
}

}  // namespace

Result<JsonDocument> JsonDocument::parse(std::string_view text, std::string_view source) {
  JsonDocument doc;
  doc.source_ = std::string(source);
  std::size_t consumed = 0;
  LineTrackingSax sax(text, &consumed, doc.root_, doc.lines_);
  bool ok = false;
  try {
    ok = nlohmann::json::sax_parse(CountingIterator(text.data(), text.data(), &consumed),
                                   CountingIterator(text.data() + text.size(), text.data(), &consumed), &sax,
                                   nlohmann::json::input_format_t::json, /*strict=*/true);
  } catch (const nlohmann::json::exception& e) {
    return Error(doc.source_ + ": " + stripNlohmannPrefix(e.what()));
  }
  if (ok) return doc;
  if (sax.errorLine() != 0) return Error(doc.source_ + ":" + std::to_string(sax.errorLine()) + ": " + sax.error());
  // The parser counts the character that failed (or the end of input) in `position`: it is character
  // position - 1, 0-based. Line and column are 1-based.
  const std::size_t index = std::min(sax.errorPosition() > 0 ? sax.errorPosition() - 1 : 0, text.size());
  const std::string_view before = text.substr(0, index);
  const std::size_t line = 1 + static_cast<std::size_t>(std::count(before.begin(), before.end(), '\n'));
  const std::size_t last_newline = before.rfind('\n');
  const std::size_t column = last_newline == std::string_view::npos ? index + 1 : index - last_newline;
  return Error(doc.source_ + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
               stripNlohmannPrefix(sax.error()));
}

std::string JsonDocument::at(const std::string& path) const {
  const auto it = lines_.find(path);
  if (it == lines_.end()) return source_ + ": ";
  return source_ + ":" + std::to_string(it->second) + ": ";
}

std::string JsonDocument::child(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string JsonDocument::element(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

std::string JsonDocument::describe(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::string: {
      std::string text = value.dump();
      if (text.size() > 42) text = text.substr(0, 40) + "...\"";
      return "string " + text;
    }
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
    case nlohmann::json::value_t::number_float:
      return "number " + value.dump();
    case nlohmann::json::value_t::boolean:
      return "boolean " + value.dump();
    case nlohmann::json::value_t::null:
      return "null";
    case nlohmann::json::value_t::object:
      return "an object";
    case nlohmann::json::value_t::array:
      return "an array";
    default:
      return "an unsupported value";
  }
}

namespace {
std::string label(const std::string& path) { return path.empty() ? std::string() : path + ": "; }
}  // namespace

Result<const nlohmann::json*> JsonDocument::member(const nlohmann::json& object, const std::string& path,
                                                   const char* key) const {
  const auto it = object.find(key);
  if (it == object.end()) return Error(at(path) + label(path) + "missing key '" + key + "'");
  return &*it;
}

Status JsonDocument::expectObject(const nlohmann::json& value, const std::string& path) const {
  if (!value.is_object()) return Error(at(path) + label(path) + "expected an object, found " + describe(value));
  return Status::ok();
}

Status JsonDocument::expectArray(const nlohmann::json& value, const std::string& path, std::size_t size_or_zero) const {
  if (!value.is_array()) return Error(at(path) + label(path) + "expected an array, found " + describe(value));
  if (size_or_zero != 0 && value.size() != size_or_zero)
    return Error(at(path) + label(path) + "expected an array of " + std::to_string(size_or_zero) + " values, found " +
                 std::to_string(value.size()));
  return Status::ok();
}

Status JsonDocument::onlyKeys(const nlohmann::json& object, const std::string& path,
                              std::initializer_list<const char*> keys) const {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; })) {
      std::string known;
      for (const char* k : keys) known += std::string(known.empty() ? "" : ", ") + k;
      const std::string where = child(path, it.key());
      return Error(at(where) + "unknown key '" + it.key() + "'" + (path.empty() ? std::string() : " in " + path) +
                   " (known: " + known + ")");
    }
  }
  return Status::ok();
}

Status JsonDocument::number(const nlohmann::json& value, const std::string& path, double& out) const {
  if (!value.is_number()) return Error(at(path) + label(path) + "expected a number, found " + describe(value));
  out = value.get<double>();
  return Status::ok();
}

Status JsonDocument::integer(const nlohmann::json& value, const std::string& path, std::int64_t min, std::int64_t max,
                             std::int64_t& out) const {
  const bool in_range = (value.is_number_integer() && !value.is_number_unsigned() && value.get<std::int64_t>() >= min &&
                         value.get<std::int64_t>() <= max) ||
                        (value.is_number_unsigned() && value.get<std::uint64_t>() <= static_cast<std::uint64_t>(max));
  if (!in_range)
    return Error(at(path) + label(path) + "expected an integer in [" + std::to_string(min) + ", " +
                 std::to_string(max) + "], found " + describe(value));
  out = value.is_number_unsigned() ? static_cast<std::int64_t>(value.get<std::uint64_t>()) : value.get<std::int64_t>();
  return Status::ok();
}

Status JsonDocument::unsignedInteger(const nlohmann::json& value, const std::string& path, std::uint64_t& out) const {
  if (value.is_number_unsigned()) {
    out = value.get<std::uint64_t>();
    return Status::ok();
  }
  if (value.is_number_integer() && value.get<std::int64_t>() >= 0) {
    out = static_cast<std::uint64_t>(value.get<std::int64_t>());
    return Status::ok();
  }
  return Error(at(path) + label(path) + "expected a non-negative integer, found " + describe(value));
}

Status JsonDocument::string(const nlohmann::json& value, const std::string& path, std::string& out) const {
  if (!value.is_string()) return Error(at(path) + label(path) + "expected a string, found " + describe(value));
  out = value.get<std::string>();
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------------------
// formatJson

namespace {

using nlohmann::ordered_json;

bool isScalar(const ordered_json& j) { return !j.is_object() && !j.is_array(); }

bool allScalar(const ordered_json& j) {
  return std::all_of(j.begin(), j.end(), [](const ordered_json& e) { return isScalar(e); });
}

// Scalars and arrays of scalars only (a record with coordinates).
bool flat(const ordered_json& j) {
  return std::all_of(j.begin(), j.end(),
                     [](const ordered_json& e) { return isScalar(e) || (e.is_array() && allScalar(e)); });
}

std::string inlineText(const ordered_json& j) {
  if (isScalar(j)) return j.dump();
  std::string out = j.is_object() ? "{" : "[";
  bool first = true;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!first) out += ", ";
    first = false;
    if (j.is_object()) out += nlohmann::json(it.key()).dump() + ": ";
    out += inlineText(*it);
  }
  return out + (j.is_object() ? "}" : "]");
}

void print(const ordered_json& j, const JsonLayout& layout, int depth, bool in_array, std::string& out) {
  const bool long_strings = layout.split_long_string_arrays && j.is_array() && !j.empty() && j.front().is_string() &&
                            inlineText(j).size() > layout.inline_object_max_chars;
  const bool inline_object = j.is_object() && (layout.inline_objects_with_arrays ? flat(j) : allScalar(j)) &&
                             (in_array || inlineText(j).size() <= layout.inline_object_max_chars);
  if (isScalar(j) || j.empty() || (j.is_array() && allScalar(j) && !long_strings) || inline_object) {
    out += inlineText(j);
    return;
  }
  const std::string indent(2 * (depth + 1), ' ');
  out += j.is_object() ? "{\n" : "[\n";
  bool first = true;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!first) out += ",\n";
    first = false;
    out += indent;
    if (j.is_object()) out += nlohmann::json(it.key()).dump() + ": ";
    print(*it, layout, depth + 1, j.is_array(), out);
  }
  out += "\n" + std::string(2 * depth, ' ') + (j.is_object() ? "}" : "]");
}

}  // namespace

std::string formatJson(const nlohmann::ordered_json& j, const JsonLayout& layout) {
  std::string out;
  print(j, layout, 0, false, out);
  return out + "\n";
}

}  // namespace tilam::io_detail
