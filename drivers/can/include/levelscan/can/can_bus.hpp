#pragma once
/// The narrow CAN interface the firmware talks to: non-blocking send/receive, receive filters,
/// a pollable fd, and counters instead of logs. Backends: SocketCan (Linux), FakeCanBus (tests).
#include <cstddef>
#include <cstdint>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/can/can_error.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan::can {

/// Most filters a bus accepts in one set_filters() call (fixed so no backend needs a heap).
inline constexpr std::size_t kMaxFilters = 32;

/// Accepts a data frame when `(frame.id & mask) == (id & mask)` and its extended flag equals
/// `extended`. Remote frames match like data frames. Error frames bypass filters.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

/// True when `filter` accepts `frame` (see CanFilter). Error frames always pass.
bool filter_accepts(const CanFilter& filter, const bus::CanFrame& frame);

/// True when any filter in `filters` accepts `frame`; an empty list accepts nothing.
bool filters_accept(Span<const CanFilter> filters, const bus::CanFrame& frame);

/// kOk when `filter` is well formed: id and mask fit 11 bits (standard) or 29 bits (extended).
Status check_filter(const CanFilter& filter);

/// kOk when `frame` can be transmitted: a data or remote frame, id fits its format, classic
/// len <= 8, FD len one of the FD lengths, FD only on an FD bus, no FD remote, no error frames.
Status check_frame_for_send(const bus::CanFrame& frame, bool fd_enabled);

/// What happened on the bus, since open. Monotonic; wraps only after 2^64 events.
struct CanCounters {
  std::uint64_t rx_frames = 0;               ///< data/remote frames handed to the caller
  std::uint64_t tx_frames = 0;               ///< frames accepted by the backend for transmission
  std::uint64_t tx_would_block = 0;          ///< send() found the TX queue full (ENOBUFS/EAGAIN)
  std::uint64_t tx_rejected = 0;             ///< send() refused a malformed frame
  std::uint64_t tx_failed = 0;               ///< send() failed otherwise (e.g. link down)
  std::uint64_t rx_dropped_overflow = 0;     ///< frames lost before we read them (SO_RXQ_OVFL)
  std::uint64_t rx_bad_size = 0;             ///< reads that were not exactly CAN_MTU or CANFD_MTU
  std::uint64_t rx_malformed = 0;            ///< right size but invalid content (len, flags)
  std::uint64_t rx_failed = 0;               ///< receive() failed otherwise (e.g. link down)
  std::uint64_t net_down = 0;                ///< ENETDOWN seen on send or receive
  std::uint64_t error_frames = 0;            ///< error frames received (any class)
  std::uint64_t bus_off = 0;                 ///< bus-off events
  std::uint64_t controller_problems = 0;     ///< kCrtl error frames
  std::uint64_t controller_rx_overflow = 0;  ///< controller lost RX frames (kCrtlRxOverflow)
  std::uint64_t controller_tx_overflow = 0;  ///< controller TX buffer overflow
  std::uint64_t error_warning = 0;           ///< entries into error-warning
  std::uint64_t error_passive = 0;           ///< entries into error-passive
  std::uint64_t restarts = 0;                ///< controller restarted (after bus-off)
  std::uint64_t protocol_violations = 0;     ///< kProt error frames
  std::uint64_t transceiver_errors = 0;      ///< kTrx error frames
  std::uint64_t ack_errors = 0;              ///< no ACK on transmission
  std::uint64_t tx_timeouts = 0;             ///< driver TX timeouts
  std::uint64_t lost_arbitration = 0;        ///< lost arbitration reports
  std::uint64_t bus_errors = 0;              ///< generic bus error reports
  std::uint8_t tx_error_count = 0;           ///< last TX error counter reported (kCnt)
  std::uint8_t rx_error_count = 0;           ///< last RX error counter reported (kCnt)
};

/// Adds one decoded error frame to `counters` and returns the new error state.
CanErrorState account_error_frame(const ErrorFrameInfo& info, CanErrorState state,
                                  CanCounters& counters);

/// A CAN controller. Public calls are non-virtual: they check arguments and keep the counters,
/// then call the backend's private do_*(). Not thread-safe; one poll loop owns it.
class CanBus {
 public:
  virtual ~CanBus() = default;

  /// Queues `frame` for transmission. kWouldBlock when the TX queue is full (retry after
  /// POLLOUT), kInvalidArgument for a malformed frame, kUnavailable when the link is down.
  Status send(const bus::CanFrame& frame);

  /// Takes the next received frame (data, remote, or error frame with `error` set) and its
  /// receive time on the injected clock. kWouldBlock when none is waiting; kDataLoss when a
  /// bad read was counted (call again); kUnavailable when the link is down (counted, survivable).
  Status receive(bus::CanFrame& out, std::uint64_t& t_us);

  /// The fd to poll for POLLIN (and POLLOUT after kWouldBlock); -1 when no poll is needed.
  int poll_fd() const { return do_poll_fd(); }

  /// True when the bus carries CAN FD frames.
  bool fd_enabled() const { return do_fd_enabled(); }

  /// Replaces the receive filters; an empty span receives no data frames (error frames still
  /// arrive). kResourceExhausted beyond kMaxFilters, kInvalidArgument for a malformed filter.
  Status set_filters(Span<const CanFilter> filters);

  /// Accepts every data frame again (the state after open).
  Status accept_all();

  /// The counters since open.
  const CanCounters& counters() const { return counters_; }

  /// The controller's error state as last reported by error frames.
  CanErrorState error_state() const { return error_state_; }

  /// A human-readable description of the last failure, "" when none.
  const char* last_error() const { return do_last_error(); }

 protected:
  CanBus() = default;
  CanBus(const CanBus&) = default;
  CanBus& operator=(const CanBus&) = default;
  /// For backends that count what only they can see (overflow, bad sizes, ENETDOWN).
  CanCounters& mutable_counters() { return counters_; }

 private:
  virtual Status do_send(const bus::CanFrame& frame) = 0;
  virtual Status do_receive(bus::CanFrame& out, std::uint64_t& t_us) = 0;
  virtual int do_poll_fd() const = 0;
  virtual bool do_fd_enabled() const = 0;
  virtual Status do_set_filters(Span<const CanFilter> filters) = 0;
  virtual const char* do_last_error() const { return ""; }

  CanCounters counters_{};
  CanErrorState error_state_ = CanErrorState::kErrorActive;
};

}  // namespace levelscan::can
