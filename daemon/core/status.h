#pragma once
// One error policy for the whole code base: functions that can fail on outside input
// return Status or Result<T> with a message that names the offending key/field/value
// and what is accepted. Nothing on the frame path throws.
#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace polar {

class [[nodiscard]] Status {
public:
  Status() = default;
  static Status error(std::string message) { return Status(std::move(message)); }

  bool ok() const { return !message_.has_value(); }
  explicit operator bool() const { return ok(); }
  const std::string &message() const {
    static const std::string empty;
    return message_ ? *message_ : empty;
  }

private:
  explicit Status(std::string message) : message_(std::move(message)) {}
  std::optional<std::string> message_;
};

template <typename T> class [[nodiscard]] Result {
public:
  Result(T value) : value_(std::move(value)) {}
  Result(Status error) : value_(std::move(error)) {}

  bool ok() const { return std::holds_alternative<T>(value_); }
  explicit operator bool() const { return ok(); }
  T &value() & { return std::get<T>(value_); }
  const T &value() const & { return std::get<T>(value_); }
  T &&value() && { return std::get<T>(std::move(value_)); }
  T *operator->() { return &value(); }
  const T *operator->() const { return &value(); }
  T &operator*() { return value(); }
  const T &operator*() const { return value(); }
  Status status() const { return ok() ? Status() : std::get<Status>(value_); }
  const std::string &message() const {
    static const std::string empty;
    return ok() ? empty : std::get<Status>(value_).message();
  }

private:
  std::variant<T, Status> value_;
};

} // namespace polar
