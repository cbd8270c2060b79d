#pragma once
/// Recorded traffic onto the CanBus interface: the firmware's --replay path. A FrameSource yields
/// timed frames (from a candump log, from memory, or through a FaultInjector); ReplayCanBus hands
/// them to the firmware's receive() either as fast as possible, moving a ManualClock to each
/// frame's recorded time (so timeouts and heartbeats run on recorded time), or with the recorded
/// timing against a real clock. Nothing allocates per frame.
#include <array>
#include <cstddef>
#include <cstdint>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/bus/clock.hpp"
#include "levelscan/can/can_bus.hpp"
#include "levelscan/can/fake_can_bus.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/sim/candump.hpp"

namespace levelscan::sim {

/// A stream of timed frames.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  /// kOk with the next frame; kOutOfRange at the end; kDataLoss for bad input (error() says
  /// what and where; the source then stays at kDataLoss).
  Status next(can::TimedCanFrame& out) { return do_next(out); }
  /// The last failure, "" when none.
  const char* error() const { return do_error(); }

 protected:
  FrameSource() = default;
  FrameSource(const FrameSource&) = default;
  FrameSource& operator=(const FrameSource&) = default;

 private:
  virtual Status do_next(can::TimedCanFrame& out) = 0;
  virtual const char* do_error() const { return ""; }
};

/// Frames from memory (tests, benchmarks); the span must outlive the source.
class SpanFrameSource final : public FrameSource {
 public:
  explicit SpanFrameSource(Span<const can::TimedCanFrame> frames) : frames_(frames) {}
  /// Starts again from the first frame.
  void rewind() { next_ = 0; }

 private:
  Status do_next(can::TimedCanFrame& out) override;
  Span<const can::TimedCanFrame> frames_;
  std::size_t next_ = 0;
};

/// Frames from a candump -l log, read line by line with a fixed buffer.
class LogFrameSource final : public FrameSource {
 public:
  /// kNotFound when the file cannot be opened (error() names it).
  Status open(const char* path);
  /// The interface named by the first record ("" before it is read).
  const char* interface_name() const { return interface_.data(); }
  std::size_t line_number() const { return reader_.line_number(); }

 private:
  Status do_next(can::TimedCanFrame& out) override;
  const char* do_error() const override { return error_.data(); }
  LogReader reader_;
  bool failed_ = false;
  std::array<char, kMaxInterfaceLen + 1> interface_{};
  std::array<char, 400> error_{};
};

/// Reads a whole log once to check every line: kOk (records counted), kNotFound (cannot open),
/// kDataLoss at the first bad line, with "FILE: line N: what" in error[0..cap).
Status check_log(const char* path, std::size_t& records, char* error, std::size_t cap);

/// How ReplayCanBus paces its frames.
enum class Pacing : std::uint8_t {
  kAsFastAsPossible,  ///< every frame at once; the ManualClock jumps to its recorded time
  kRecorded,          ///< each frame when its recorded offset from the first has passed
};

/// A CanBus whose receive side plays a FrameSource and whose send side accepts everything
/// (what the firmware sends is seen through its TxObserver, e.g. for --emit).
class ReplayCanBus final : public can::CanBus {
 public:
  /// As fast as possible: receive() moves `clock` to each frame's time (never backwards).
  ReplayCanBus(FrameSource& source, bus::ManualClock& clock);
  /// With the recorded timing against `clock`: a frame is due at its offset from the first frame
  /// after the first receive(); it arrives stamped with the clock's time.
  ReplayCanBus(FrameSource& source, const bus::Clock& clock, Pacing pacing);

  /// Reads the first frame ahead (so the clock can start at the recording's start); kOk, or the
  /// source's status (kOutOfRange: an empty recording).
  Status prime();
  /// The recorded time of the next frame; UINT64_MAX when none is waiting.
  std::uint64_t next_recorded_us() const { return has_pending_ ? pending_.t_us : kNoTime; }
  /// kRecorded: the clock time the next frame is due; UINT64_MAX when none is waiting.
  std::uint64_t next_due_us() const;
  /// True when the source has ended (or failed) and every frame was delivered.
  bool finished() const { return done_ && !has_pending_; }
  /// kOk, or kDataLoss when the source failed (source().error() says why).
  Status source_status() const { return source_status_; }
  const FrameSource& source() const { return source_; }
  /// Frames delivered to receive() / discarded by the filters.
  std::uint64_t delivered() const { return delivered_; }
  std::uint64_t filtered() const { return filtered_; }

  static constexpr std::uint64_t kNoTime = ~std::uint64_t{0};

 private:
  Status do_send(const bus::CanFrame& frame) override;
  Status do_receive(bus::CanFrame& out, std::uint64_t& t_us) override;
  int do_poll_fd() const override { return -1; }
  bool do_fd_enabled() const override { return true; }
  Status do_set_filters(Span<const can::CanFilter> filters) override;
  const char* do_last_error() const override { return source_.error(); }
  void load();

  FrameSource& source_;
  const bus::Clock& clock_;
  bus::ManualClock* manual_ = nullptr;
  Pacing pacing_;
  can::TimedCanFrame pending_{};
  bool has_pending_ = false;
  bool done_ = false;
  Status source_status_ = Status::kOk;
  bool have_offset_ = false;
  std::int64_t offset_us_ = 0;  // clock time - recorded time (kRecorded)
  std::array<can::CanFilter, can::kMaxFilters> filters_{};
  std::size_t filter_count_ = 0;
  bool accept_all_ = true;
  std::uint64_t delivered_ = 0;
  std::uint64_t filtered_ = 0;
};

}  // namespace levelscan::sim
