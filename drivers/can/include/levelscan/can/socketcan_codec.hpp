#pragma once
/// The pure half of the SocketCAN backend: kernel frame <-> CanFrame, receive filters, recvmsg
/// control messages (timestamps, SO_RXQ_OVFL drop counts), errno classification and time
/// mapping. No syscalls, so every case is unit-tested on machines without a CAN kernel.
#include <linux/can.h>
#include <sys/socket.h>

#include <array>
#include <cstddef>
#include <cstdint>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/can/can_bus.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan::can::socketcan {

/// What a read of one datagram turned out to be.
enum class RxVerdict : std::uint8_t {
  kFrame,      ///< a valid classic, FD or error frame
  kBadSize,    ///< byte count not exactly CAN_MTU or CANFD_MTU (or truncated): rx_bad_size
  kMalformed,  ///< right size, invalid content (len beyond 8/64, FD remote): rx_malformed
};

/// Translates `nbytes` read from a CAN_RAW socket into `out`.
///   nbytes == CAN_MTU (16)   -> classic frame; can_dlc must be <= 8
///   nbytes == CANFD_MTU (72) -> FD frame; len must be a valid FD length; BRS/ESI kept
///   CAN_ERR_FLAG in can_id   -> error frame: error = true, id = error classes (classic size)
///   CAN_EFF_FLAG             -> extended, 29-bit id; else 11-bit id (other bits: kMalformed)
///   CAN_RTR_FLAG             -> remote (classic only; on FD: kMalformed)
///   any other size, or `truncated` (MSG_TRUNC) -> kBadSize
RxVerdict decode_kernel_frame(const void* bytes, std::size_t nbytes, bool truncated,
                              bus::CanFrame& out);

/// Fills `out` (classic frames use the first CAN_MTU bytes, struct can_frame layout) and
/// `nbytes` for write(). kInvalidArgument for frames check_frame_for_send() refuses.
Status encode_kernel_frame(const bus::CanFrame& frame, bool fd_enabled, canfd_frame& out,
                           std::size_t& nbytes);

/// The kernel form of one of our filters (EFF bit always in the mask, RTR never).
can_filter to_kernel_filter(const CanFilter& filter);

/// Kernel filters for CAN_RAW_FILTER, fixed capacity.
struct KernelFilters {
  std::array<can_filter, kMaxFilters> filters{};
  std::size_t count = 0;
};

/// kResourceExhausted beyond kMaxFilters, kInvalidArgument for a filter check_filter() refuses.
Status to_kernel_filters(Span<const CanFilter> in, KernelFilters& out);

/// What the control messages of one recvmsg() carried.
struct RxControl {
  bool has_timestamp = false;
  std::int64_t timestamp_ns = 0;  ///< CLOCK_REALTIME (SCM_TIMESTAMPNS, or SCM_TIMESTAMP)
  bool has_drop_count = false;
  std::uint32_t drop_count = 0;  ///< SO_RXQ_OVFL: the socket's cumulative drop count
  bool truncated = false;        ///< MSG_CTRUNC, or a control message too short to read
};

/// Parses the control buffer of `msg` (after recvmsg). Unknown messages are skipped.
RxControl parse_rx_control(const msghdr& msg);

/// Frames dropped between two cumulative SO_RXQ_OVFL readings (the kernel counter wraps at 2^32).
constexpr std::uint32_t drops_since(std::uint32_t previous, std::uint32_t now) {
  return now - previous;
}

/// True when an interface of this MTU carries FD frames (CANFD_MTU; CAN XL MTUs carry FD too).
constexpr bool interface_supports_fd(int mtu) { return mtu >= static_cast<int>(CANFD_MTU); }

/// send()/write() errno: ENOBUFS/EAGAIN -> kWouldBlock, ENETDOWN -> kUnavailable,
/// EINVAL/EMSGSIZE -> kInvalidArgument, anything else -> kUnavailable.
Status classify_send_errno(int err);

/// recvmsg() errno: EAGAIN/EINTR -> kWouldBlock, anything else (ENETDOWN...) -> kUnavailable.
Status classify_recv_errno(int err);

/// socket()/ioctl()/bind() errno at open: no CAN in the kernel (EAFNOSUPPORT,
/// EPROTONOSUPPORT) and permission problems -> kUnavailable; no such device -> kNotFound.
Status classify_open_errno(int err);

/// Maps kernel timestamps onto the injected clock: a frame stamped `age` before the kernel
/// clock's `source_now` gets `clock_now - age`. Results never go backwards, so a stepped
/// CLOCK_REALTIME cannot reorder frames.
class KernelTimeMapper {
 public:
  /// The injected-clock time of an event stamped `event_ns` on a source clock reading
  /// `source_now_ns` now, while the injected clock reads `clock_now_us`.
  std::uint64_t map(std::int64_t event_ns, std::int64_t source_now_ns, std::uint64_t clock_now_us);
  /// For frames without a kernel timestamp: now, kept monotonic.
  std::uint64_t map_now(std::uint64_t clock_now_us);

 private:
  std::uint64_t last_us_ = 0;
};

}  // namespace levelscan::can::socketcan
