#pragma once
/// Errors as values: every fallible call in levelscan returns a Status or a Result<T>.
#include <cstdint>
#include <utility>

namespace levelscan {

enum class [[nodiscard]] Status : std::uint8_t {
  kOk = 0,
  kInvalidArgument,    ///< a parameter is out of its documented domain
  kOutOfRange,         ///< input lies outside what the configured capacities can represent
  kResourceExhausted,  ///< a fixed capacity (points, pixels, planes, levels) was reached
  kDataLoss,           ///< input was corrupt or incomplete (CRC, gaps, truncation)
  kUnavailable,        ///< a device or resource cannot be used right now
  kWouldBlock,         ///< non-blocking I/O has nothing to do now; retry after poll
  kNotFound,           ///< a named thing (device, line, file) does not exist
};

/// A short stable name, for logs, JSON and CAN status reporting.
constexpr const char* to_string(Status s) {
  switch (s) {
    case Status::kOk: return "ok";
    case Status::kInvalidArgument: return "invalid_argument";
    case Status::kOutOfRange: return "out_of_range";
    case Status::kResourceExhausted: return "resource_exhausted";
    case Status::kDataLoss: return "data_loss";
    case Status::kUnavailable: return "unavailable";
    case Status::kWouldBlock: return "would_block";
    case Status::kNotFound: return "not_found";
  }
  return "unknown";
}

/// A value or the Status that explains why there is none. T must be default-constructible.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)), status_(Status::kOk) {}  // NOLINT(google-explicit-constructor)
  Result(Status status) : value_(), status_(status) {}                 // NOLINT(google-explicit-constructor)
  bool ok() const { return status_ == Status::kOk; }
  Status status() const { return status_; }
  const T& value() const& { return value_; }
  T& value() & { return value_; }
  T&& value() && { return std::move(value_); }
  const T& operator*() const { return value_; }
  T& operator*() { return value_; }
  const T* operator->() const { return &value_; }
  T* operator->() { return &value_; }

 private:
  T value_;
  Status status_;
};

}  // namespace levelscan

/// Return early with the Status of `expr` unless it is kOk.
#define LEVELSCAN_TRY(expr)                                      \
  do {                                                           \
    const ::levelscan::Status levelscan_try_status_ = (expr);    \
    if (levelscan_try_status_ != ::levelscan::Status::kOk) {     \
      return levelscan_try_status_;                              \
    }                                                            \
  } while (false)
