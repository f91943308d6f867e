#pragma once
// The error policy of TILAM, in one place.
//
// * Expected failures -- a bad file, a CRC error, an ICP run that did not converge -- are returned values:
//   functions return `Status` or `Result<T>`, and the `Error` names the input, the place in it (file and
//   line, or byte offset) and what was expected there.
// * Broken preconditions (a programming error by the caller) throw std::invalid_argument or
//   std::logic_error.
// * Library code never prints, never exits and never aborts; only app/ talks to the user.

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

namespace tilam {

/// An expected failure, with a message that names the input and the place, e.g.
/// "session.json:12: expected a number for 'length_m', found a string".
class Error {
 public:
  explicit Error(std::string message) : message_(std::move(message)) {}
  const std::string& message() const noexcept { return message_; }
  /// The same error with `context` put in front ("context: message").
  Error withContext(const std::string& context) const { return Error(context + ": " + message_); }

 private:
  std::string message_;
};

/// Success, or an Error.
class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(Error error) : error_(std::move(error)) {}  // NOLINT(google-explicit-constructor): return Error{...}
  static Status ok() { return Status(); }

  bool isOk() const noexcept { return !error_.has_value(); }
  explicit operator bool() const noexcept { return isOk(); }
  /// The error; throws std::logic_error when the status is ok.
  const Error& error() const {
    if (!error_) throw std::logic_error("Status::error() called on an ok status");
    return *error_;
  }
  const std::string& message() const { return error().message(); }

 private:
  std::optional<Error> error_;
};

/// A value of type T, or an Error.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : data_(std::move(value)) {}      // NOLINT(google-explicit-constructor)
  Result(Error error) : data_(std::move(error)) {}  // NOLINT(google-explicit-constructor)

  bool isOk() const noexcept { return std::holds_alternative<T>(data_); }
  explicit operator bool() const noexcept { return isOk(); }

  /// The value; throws std::logic_error when this holds an error.
  const T& value() const& { return std::get<T>(checked()); }
  T& value() & { return std::get<T>(checked()); }
  T&& value() && { return std::get<T>(std::move(checked())); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  /// The error; throws std::logic_error when this holds a value.
  const Error& error() const {
    if (isOk()) throw std::logic_error("Result::error() called on a value");
    return std::get<Error>(data_);
  }
  const std::string& message() const { return error().message(); }
  /// The error as a Status (for propagation); throws when this holds a value.
  Status status() const { return isOk() ? Status() : Status(error()); }

 private:
  const std::variant<T, Error>& checked() const {
    if (!isOk()) throw std::logic_error("Result::value() called on an error: " + std::get<Error>(data_).message());
    return data_;
  }
  std::variant<T, Error>& checked() {
    if (!isOk()) throw std::logic_error("Result::value() called on an error: " + std::get<Error>(data_).message());
    return data_;
  }

  std::variant<T, Error> data_;
};

}  // namespace tilam

/// Returns the Status of `expr` (a Status, or anything with operator bool and conversion to Status) from
/// the enclosing function when it is an error.
#define TILAM_RETURN_IF_ERROR(expr)                    \
  do {                                                 \
    if (auto tilam_status_ = (expr); !tilam_status_) { \
      return tilam_status_.error();                    \
    }                                                  \
  } while (false)
