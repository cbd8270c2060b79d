#pragma once
/// The narrow GPIO interfaces the firmware talks to: a trigger input delivering timestamped
/// edges, and a status output (busy / result ready). Backends: libgpiod (Linux) and
/// fixed-capacity fakes. Which edge starts or closes a scan is firmware logic, not ours.
#include <cstdint>

#include "levelscan/core/status.hpp"

namespace levelscan::gpio {

/// A logical edge: kRising means the line became active (after active-low inversion).
enum class Edge : std::uint8_t { kRising, kFalling };

/// Which logical edges a trigger input reports.
enum class EdgeSelect : std::uint8_t { kRising, kFalling, kBoth };

/// One edge on a trigger input, timed on the injected clock.
struct GpioEdgeEvent {
  Edge edge = Edge::kRising;
  std::uint64_t t_us = 0;
};

/// How a trigger line is read.
struct TriggerConfig {
  EdgeSelect edges = EdgeSelect::kBoth;  ///< logical edges to report
  bool active_low = false;               ///< the line is active when electrically low
};

/// True when `select` includes `edge`.
constexpr bool edge_selected(EdgeSelect select, Edge edge) {
  return select == EdgeSelect::kBoth || (select == EdgeSelect::kRising) == (edge == Edge::kRising);
}

/// The electrical edges to request so that `logical` edges are seen (active-low swaps them).
constexpr EdgeSelect physical_edges(EdgeSelect logical, bool active_low) {
  if (!active_low || logical == EdgeSelect::kBoth) return logical;
  return logical == EdgeSelect::kRising ? EdgeSelect::kFalling : EdgeSelect::kRising;
}

/// The logical edge of an electrical edge.
constexpr Edge logical_edge(Edge physical, bool active_low) {
  if (!active_low) return physical;
  return physical == Edge::kRising ? Edge::kFalling : Edge::kRising;
}

/// What a trigger input saw since open.
struct TriggerCounters {
  std::uint64_t events = 0;       ///< edges delivered by read_event()
  std::uint64_t rising = 0;       ///< of which rising (logical)
  std::uint64_t falling = 0;      ///< of which falling (logical)
  std::uint64_t dropped = 0;      ///< edges lost before we read them (queue full, seqno gap)
  std::uint64_t read_errors = 0;  ///< failed reads of the event fd or the level
};

/// An input line whose edges start or close scans.
class TriggerInput {
 public:
  virtual ~TriggerInput() = default;

  /// Takes the next selected edge. kWouldBlock when none is waiting; kUnavailable on a
  /// device error (counted; the firmware may keep polling).
  Status read_event(GpioEdgeEvent& out);

  /// The line's current logical level (true = active).
  Status read_level(bool& active);

  /// The fd to poll for POLLIN; -1 when no poll is needed (fakes).
  int poll_fd() const { return do_poll_fd(); }

  /// The counters since open.
  const TriggerCounters& counters() const { return counters_; }

  /// A human-readable description of the last failure, "" when none.
  const char* last_error() const { return do_last_error(); }

 protected:
  TriggerInput() = default;
  TriggerInput(const TriggerInput&) = default;
  TriggerInput& operator=(const TriggerInput&) = default;
  /// For backends that count what only they can see (drops).
  TriggerCounters& mutable_counters() { return counters_; }

 private:
  virtual Status do_read_event(GpioEdgeEvent& out) = 0;
  virtual Status do_read_level(bool& active) = 0;
  virtual int do_poll_fd() const = 0;
  virtual const char* do_last_error() const { return ""; }

  TriggerCounters counters_{};
};

/// What the status output shows. Two lines, busy and result-ready:
///   kIdle  busy=0 ready=0   nothing to report (after open)
///   kBusy  busy=1 ready=0   a scan is being assembled or analysed
///   kReady busy=0 ready=1   results of the last scan are on the bus
///   kFault busy=1 ready=1   the last scan failed (dropped, invalid); results say why
/// With only the busy line configured, it is high for kBusy and low otherwise.
enum class StatusLevel : std::uint8_t { kIdle, kBusy, kReady, kFault };

/// A stable short name for logs and reports.
constexpr const char* to_string(StatusLevel level) {
  switch (level) {
    case StatusLevel::kIdle:
      return "idle";
    case StatusLevel::kBusy:
      return "busy";
    case StatusLevel::kReady:
      return "ready";
    case StatusLevel::kFault:
      return "fault";
  }
  return "unknown";
}

/// Logical levels of the two status lines (before active-low inversion).
struct StatusLines {
  bool busy = false;
  bool ready = false;
};

/// The table above. With `two_lines` false, `ready` is unused and `busy` is level == kBusy.
constexpr StatusLines status_lines(StatusLevel level, bool two_lines) {
  if (!two_lines) return StatusLines{level == StatusLevel::kBusy, false};
  return StatusLines{level == StatusLevel::kBusy || level == StatusLevel::kFault,
                     level == StatusLevel::kReady || level == StatusLevel::kFault};
}

/// What a status output did since open.
struct StatusCounters {
  std::uint64_t writes = 0;    ///< successful set() calls
  std::uint64_t changes = 0;   ///< of which changed the level
  std::uint64_t failures = 0;  ///< set() calls the device refused
};

/// Output lines telling a PLC or operator what the scanner is doing.
class StatusOutput {
 public:
  virtual ~StatusOutput() = default;

  /// Drives the lines for `level` (see StatusLevel). kUnavailable on a device error
  /// (counted); level() then keeps the last level that was shown.
  Status set(StatusLevel level);

  /// The level last shown successfully (kIdle after open).
  StatusLevel level() const { return level_; }

  /// True when the result-ready line is configured (two-line mode).
  bool has_ready_line() const { return do_has_ready_line(); }

  /// The counters since open.
  const StatusCounters& counters() const { return counters_; }

  /// A human-readable description of the last failure, "" when none.
  const char* last_error() const { return do_last_error(); }

 protected:
  StatusOutput() = default;
  StatusOutput(const StatusOutput&) = default;
  StatusOutput& operator=(const StatusOutput&) = default;

 private:
  virtual Status do_write(StatusLevel level, StatusLines lines) = 0;
  virtual bool do_has_ready_line() const = 0;
  virtual const char* do_last_error() const { return ""; }

  StatusLevel level_ = StatusLevel::kIdle;
  StatusCounters counters_{};
};

}  // namespace levelscan::gpio
