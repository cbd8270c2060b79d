#pragma once
/// Time comes in through a Clock: monotonic microseconds. Tests and replay never sleep.
#include <cstdint>

namespace levelscan::bus {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Monotonic time in microseconds since an arbitrary epoch.
  std::uint64_t now_us() const { return do_now_us(); }

 private:
  virtual std::uint64_t do_now_us() const = 0;
};

/// A clock that only moves when told to (tests, as-fast-as-possible replay).
class ManualClock final : public Clock {
 public:
  explicit ManualClock(std::uint64_t start_us = 0) : t_us_(start_us) {}
  void set_us(std::uint64_t t_us) { t_us_ = t_us; }
  void advance_us(std::uint64_t dt_us) { t_us_ += dt_us; }

 private:
  std::uint64_t do_now_us() const override { return t_us_; }
  std::uint64_t t_us_;
};

}  // namespace levelscan::bus
