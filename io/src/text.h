#pragma once
// Internal helpers shared by the text formats of io/ (CSV logs, TUM, PCD headers): strict number parsing,
// shortest round-trip number formatting and line splitting. Not installed; not part of the public API.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tilam::io_detail {

/// The whole of `text` as a double (std::from_chars, general format); nullopt if any character is left over
/// or the text is empty. "nan" and "inf" parse: callers reject non-finite values with their own message.
std::optional<double> parseDouble(std::string_view text);

/// The whole of `text` as a decimal integer; nullopt on trailing characters, a sign where none fits, or
/// overflow.
std::optional<std::int64_t> parseInt64(std::string_view text);
std::optional<std::uint64_t> parseUint64(std::string_view text);

/// Appends the shortest decimal text that reads back as exactly `value` (std::to_chars).
void appendDouble(std::string& out, double value);

/// `text` made printable for an error message: quoted, control and non-ASCII bytes as '?', at most
/// `max_chars` characters (then "...").
std::string quoted(std::string_view text, std::size_t max_chars = 40);

/// Splits `line` at runs of spaces and tabs; no empty tokens.
std::vector<std::string_view> splitWhitespace(std::string_view line);

/// Iterates over the lines of a text: '\n' ends a line, a '\r' before it is dropped, the last line may lack
/// the '\n'. Line numbers start at 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text, std::size_t start = 0) : text_(text), pos_(start) {}
  /// The next line and its number; false at the end of the text.
  bool next(std::string_view& line);
  std::size_t lineNumber() const noexcept { return line_number_; }
  /// Byte offset just after the line returned last (the start of the next one).
  std::size_t offset() const noexcept { return pos_; }
  /// Sets the number of the line returned last (to continue counting after a header).
  void setLineNumber(std::size_t n) noexcept { line_number_ = n; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_number_ = 0;
};

/// "source:line: " -- the prefix of every message about a place in a text file.
std::string at(std::string_view source, std::size_t line);

}  // namespace tilam::io_detail
