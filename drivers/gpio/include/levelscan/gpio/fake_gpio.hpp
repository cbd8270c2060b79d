#pragma once
/// Fixed-capacity fakes of the GPIO interfaces for tests and host runs. The trigger is driven
/// like a wire (electrical level), so edge selection and active-low are exercised exactly as in
/// the libgpiod backend; the status output records every set() with its time. No heap.
#include <array>
#include <cstddef>
#include <cstdint>

#include "levelscan/bus/clock.hpp"
#include "levelscan/gpio/gpio.hpp"

namespace levelscan::gpio {

/// A trigger line driven by the test. Starts electrically low.
class FakeTriggerInput final : public TriggerInput {
 public:
  /// Edges queued before read_event() must take them; more are dropped and counted, as the
  /// kernel's event FIFO would.
  static constexpr std::size_t kEventCapacity = 64;

  explicit FakeTriggerInput(const bus::Clock& clock, TriggerConfig config = {});

  /// Drives the line electrically; a change makes an edge, queued if it is selected.
  void set_physical_level(bool high);
  /// Drives the line to its logical level (active-low applied).
  void set_active(bool active) { set_physical_level(active != config_.active_low); }
  /// While true, read_event() and read_level() fail with kUnavailable (a lost device).
  void set_failing(bool failing) { failing_ = failing; }

  /// Edges waiting to be read.
  std::size_t pending() const { return count_; }
  /// The electrical level last driven.
  bool physical_level() const { return high_; }

 private:
  Status do_read_event(GpioEdgeEvent& out) override;
  Status do_read_level(bool& active) override;
  int do_poll_fd() const override { return -1; }
  const char* do_last_error() const override { return failing_ ? "fake trigger failing" : ""; }

  const bus::Clock& clock_;
  TriggerConfig config_;
  bool high_ = false;
  bool failing_ = false;
  std::array<GpioEdgeEvent, kEventCapacity> events_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
};

/// A status output that remembers what it showed and when.
class FakeStatusOutput final : public StatusOutput {
 public:
  /// Most recent set() calls kept; older ones are overwritten and counted.
  static constexpr std::size_t kHistoryCapacity = 256;

  /// One successful set().
  struct Record {
    StatusLevel level = StatusLevel::kIdle;
    StatusLines lines{};  ///< logical line levels shown
    std::uint64_t t_us = 0;
  };

  /// Two lines (busy, result-ready) unless `two_lines` is false (busy only).
  explicit FakeStatusOutput(const bus::Clock& clock, bool two_lines = true)
      : clock_(clock), two_lines_(two_lines) {}

  /// While true, set() fails with kUnavailable (a lost device).
  void set_failing(bool failing) { failing_ = failing; }

  /// The logical line levels now shown.
  StatusLines lines() const { return lines_; }
  /// Records kept, at most kHistoryCapacity.
  std::size_t history_size() const { return count_; }
  /// Records overwritten because the history was full.
  std::uint64_t history_overwritten() const { return overwritten_; }
  /// The i-th kept record, oldest first; i < history_size().
  const Record& history(std::size_t i) const { return history_[(head_ + i) % kHistoryCapacity]; }
  /// Forgets the history.
  void clear_history() { head_ = count_ = 0; }

 private:
  Status do_write(StatusLevel level, StatusLines lines) override;
  bool do_has_ready_line() const override { return two_lines_; }
  const char* do_last_error() const override { return failing_ ? "fake status failing" : ""; }

  const bus::Clock& clock_;
  bool two_lines_;
  bool failing_ = false;
  StatusLines lines_{};
  std::array<Record, kHistoryCapacity> history_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::uint64_t overwritten_ = 0;
};

}  // namespace levelscan::gpio
