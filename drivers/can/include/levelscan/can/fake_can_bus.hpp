#pragma once
/// A fixed-capacity CanBus for tests and host runs: frames injected on the RX side arrive
/// stamped by the injected Clock, sent frames are captured with their send time, and the
/// failure modes of a real bus (full TX queue, RX overflow, bad reads, link down, error frames)
/// can be switched on. No heap; capacities come from FixedFakeCanBus<kRx, kTx>.
#include <array>
#include <cstddef>
#include <cstdint>

#include "levelscan/bus/clock.hpp"
#include "levelscan/can/can_bus.hpp"

namespace levelscan::can {

/// A frame and the time it was received or sent, in microseconds on the injected clock.
struct TimedCanFrame {
  bus::CanFrame frame{};
  std::uint64_t t_us = 0;
};

/// The fake with its capacities erased; create a FixedFakeCanBus and pass this around.
class FakeCanBus : public CanBus {
 public:
  /// set_tx_space() value meaning "the TX queue never fills" (the default).
  static constexpr std::size_t kUnlimited = static_cast<std::size_t>(-1);

  /// One RX queue slot (public only so FixedFakeCanBus can size its storage).
  struct RxSlot {
    TimedCanFrame timed{};
    bool bad_read = false;
  };

  FakeCanBus(const FakeCanBus&) = delete;
  FakeCanBus& operator=(const FakeCanBus&) = delete;

  /// A frame arrives now. Filtered-out data frames are discarded (counted in rx_filtered());
  /// a full RX queue drops it and counts rx_dropped_overflow, as the kernel would
  /// (kResourceExhausted); kInvalidArgument for a malformed frame; kUnavailable when down.
  Status inject(const bus::CanFrame& frame);

  /// The next read finds a datagram of the wrong size: receive() counts rx_bad_size.
  Status inject_bad_read();

  /// send() accepts this many more frames, then returns kWouldBlock (kUnlimited: never).
  void set_tx_space(std::size_t frames) { tx_space_ = frames; }

  /// Takes the link down (the next receive() reports it once, every send() fails, injected
  /// frames are lost) or brings it back up.
  void set_link_up(bool up);

  /// Frames waiting to be received.
  std::size_t rx_pending() const { return rx_count_; }
  /// Data frames the filters discarded at injection.
  std::uint64_t rx_filtered() const { return rx_filtered_; }
  /// Sent frames captured so far (oldest first), up to the TX capacity.
  std::size_t tx_count() const { return tx_count_; }
  /// The i-th captured frame, i < tx_count().
  const TimedCanFrame& tx(std::size_t i) const { return tx_[(tx_head_ + i) % tx_.size()]; }
  /// Removes the oldest captured frame; kWouldBlock when none.
  Status pop_tx(TimedCanFrame& out);
  /// Forgets every captured frame.
  void clear_tx() { tx_head_ = tx_count_ = 0; }
  /// The filters last set.
  Span<const CanFilter> filters() const { return {filters_.data(), filter_count_}; }

 protected:
  FakeCanBus(const bus::Clock& clock, bool fd_enabled, Span<RxSlot> rx, Span<TimedCanFrame> tx);

 private:
  Status do_send(const bus::CanFrame& frame) override;
  Status do_receive(bus::CanFrame& out, std::uint64_t& t_us) override;
  int do_poll_fd() const override { return -1; }
  bool do_fd_enabled() const override { return fd_enabled_; }
  Status do_set_filters(Span<const CanFilter> filters) override;
  const char* do_last_error() const override { return last_error_; }
  Status push_rx(const RxSlot& slot);

  const bus::Clock& clock_;
  bool fd_enabled_;
  Span<RxSlot> rx_;
  Span<TimedCanFrame> tx_;
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  std::size_t tx_head_ = 0;
  std::size_t tx_count_ = 0;
  std::size_t tx_space_ = kUnlimited;
  std::uint64_t rx_filtered_ = 0;
  bool link_up_ = true;
  bool net_down_pending_ = false;
  const char* last_error_ = "";
  std::array<CanFilter, kMaxFilters> filters_{};
  std::size_t filter_count_ = 0;
};

/// Storage for FixedFakeCanBus, a base so it is constructed before FakeCanBus sees it.
template <std::size_t kRxCapacity, std::size_t kTxCapacity>
struct FakeCanBusStorage {
  std::array<FakeCanBus::RxSlot, kRxCapacity> rx_storage{};
  std::array<TimedCanFrame, kTxCapacity> tx_storage{};
};

/// A FakeCanBus owning room for kRxCapacity queued RX frames and kTxCapacity captured TX frames.
template <std::size_t kRxCapacity, std::size_t kTxCapacity>
class FixedFakeCanBus final : private FakeCanBusStorage<kRxCapacity, kTxCapacity>,
                              public FakeCanBus {
  static_assert(kRxCapacity > 0 && kTxCapacity > 0, "fake bus capacities must be positive");
  using Storage = FakeCanBusStorage<kRxCapacity, kTxCapacity>;

 public:
  /// An FD-capable bus unless `fd_enabled` is false; accepts every frame until filters are set.
  explicit FixedFakeCanBus(const bus::Clock& clock, bool fd_enabled = true)
      : Storage(),
        FakeCanBus(clock, fd_enabled, Span<RxSlot>(Storage::rx_storage.data(), kRxCapacity),
                   Span<TimedCanFrame>(Storage::tx_storage.data(), kTxCapacity)) {}
};

}  // namespace levelscan::can
