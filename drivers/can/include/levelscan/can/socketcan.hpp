#pragma once
/// The Linux SocketCAN backend of CanBus: one non-blocking CAN_RAW socket bound to an interface,
/// FD frames when the interface allows, filters, error frames, SO_RXQ_OVFL drop counting and
/// kernel receive timestamps. The factory never throws; nothing allocates after open.
#include <array>
#include <cstdint>

#include "levelscan/bus/clock.hpp"
#include "levelscan/can/can_bus.hpp"
#include "levelscan/can/can_error.hpp"
#include "levelscan/can/socketcan_codec.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan::can {

/// Error classes subscribed by default: everything about the controller's health, but not
/// kBusError and kLostArb, which can flood a noisy bus.
inline constexpr std::uint32_t kDefaultErrorMask = err::kTxTimeout | err::kCrtl | err::kProt |
                                                   err::kTrx | err::kAck | err::kBusOff |
                                                   err::kRestarted | err::kCnt;

/// How SocketCan::open configures the socket.
struct SocketCanOptions {
  bool enable_fd = true;                         ///< use CAN FD when the interface MTU is CANFD_MTU
  bool require_fd = false;                       ///< fail (kUnavailable) when FD cannot be enabled
  std::uint32_t error_mask = kDefaultErrorMask;  ///< CAN_RAW_ERR_FILTER classes (err::k*)
  int rcvbuf_bytes = 0;                          ///< SO_RCVBUF, 0 keeps the kernel default
  int sndbuf_bytes = 0;                          ///< SO_SNDBUF, 0 keeps the kernel default
  bool kernel_timestamps = true;      ///< SO_TIMESTAMPNS; false stamps frames at read time
  const bus::Clock* clock = nullptr;  ///< receive times; nullptr uses CLOCK_MONOTONIC
};

/// Why an open failed, for the user: the errno and a sentence naming the step and the fix.
struct OpenError {
  int sys_errno = 0;
  std::array<char, 192> text{};
  /// The message, "" when open succeeded.
  const char* c_str() const { return text.data(); }
};

/// A CanBus on a SocketCAN interface (can0, vcan0...). Movable, not copyable.
class SocketCan final : public CanBus {
 public:
  /// A closed bus (every call fails with kUnavailable); use open().
  SocketCan() = default;
  ~SocketCan() override;
  SocketCan(SocketCan&& other) noexcept;
  SocketCan& operator=(SocketCan&& other) noexcept;
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  /// Opens `ifname`. kInvalidArgument (bad name, not a CAN interface, bad options),
  /// kNotFound (no such interface), kUnavailable (kernel without CAN: EAFNOSUPPORT;
  /// permission; FD required but absent). `why`, when given, says what failed.
  static Result<SocketCan> open(const char* ifname, const SocketCanOptions& options = {},
                                OpenError* why = nullptr);

  /// True after a successful open.
  bool is_open() const { return fd_ >= 0; }
  /// The interface name given to open().
  const char* interface_name() const { return ifname_.data(); }
  /// The interface MTU at open: CAN_MTU (16) classic, CANFD_MTU (72) FD.
  int mtu() const { return mtu_; }

 private:
  Status do_send(const bus::CanFrame& frame) override;
  Status do_receive(bus::CanFrame& out, std::uint64_t& t_us) override;
  int do_poll_fd() const override { return fd_; }
  bool do_fd_enabled() const override { return fd_enabled_; }
  Status do_set_filters(Span<const CanFilter> filters) override;
  const char* do_last_error() const override { return last_error_.data(); }
  void set_last_error(const char* what, int err);
  void close_fd();

  int fd_ = -1;
  int mtu_ = 0;
  bool fd_enabled_ = false;
  bool kernel_timestamps_ = true;
  const bus::Clock* clock_ = nullptr;
  socketcan::KernelTimeMapper time_mapper_{};
  std::uint32_t last_drop_count_ = 0;
  std::array<char, 16> ifname_{};
  std::array<char, 192> last_error_{};
};

}  // namespace levelscan::can
