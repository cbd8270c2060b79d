#include "levelscan/can/socketcan_codec.hpp"

#include <linux/can/error.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <limits>

namespace levelscan::can::socketcan {
namespace {

static_assert(CAN_MTU == 16 && CANFD_MTU == 72, "unexpected SocketCAN frame sizes");
static_assert(sizeof(canfd_frame) == CANFD_MTU, "canfd_frame must be CANFD_MTU bytes");
static_assert(err::kTxTimeout == CAN_ERR_TX_TIMEOUT && err::kLostArb == CAN_ERR_LOSTARB &&
                  err::kCrtl == CAN_ERR_CRTL && err::kProt == CAN_ERR_PROT &&
                  err::kTrx == CAN_ERR_TRX && err::kAck == CAN_ERR_ACK &&
                  err::kBusOff == CAN_ERR_BUSOFF && err::kBusError == CAN_ERR_BUSERROR &&
                  err::kRestarted == CAN_ERR_RESTARTED && err::kCnt == CAN_ERR_CNT,
              "error classes must match linux/can/error.h");
static_assert(err::kCrtlRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW &&
                  err::kCrtlTxOverflow == CAN_ERR_CRTL_TX_OVERFLOW &&
                  err::kCrtlRxWarning == CAN_ERR_CRTL_RX_WARNING &&
                  err::kCrtlTxWarning == CAN_ERR_CRTL_TX_WARNING &&
                  err::kCrtlRxPassive == CAN_ERR_CRTL_RX_PASSIVE &&
                  err::kCrtlTxPassive == CAN_ERR_CRTL_TX_PASSIVE &&
                  err::kCrtlActive == CAN_ERR_CRTL_ACTIVE,
              "controller status bits must match linux/can/error.h");

constexpr std::uint8_t kFdFlagsKnown = CANFD_BRS | CANFD_ESI | 0x04;  // 0x04: CANFD_FDF (5.14+)

RxVerdict decode_classic(const canfd_frame& k, bus::CanFrame& out) {
  if (k.len > bus::kClassicMaxLen) return RxVerdict::kMalformed;
  if ((k.can_id & CAN_ERR_FLAG) != 0) {
    out.error = true;
    out.id = k.can_id & CAN_ERR_MASK;
    out.len = k.len;
    std::memcpy(out.data.data(), k.data, k.len);
    return RxVerdict::kFrame;
  }
  out.remote = (k.can_id & CAN_RTR_FLAG) != 0;
  out.len = k.len;
  if (!out.remote) std::memcpy(out.data.data(), k.data, k.len);
  return RxVerdict::kFrame;
}

RxVerdict decode_fd(const canfd_frame& k, bus::CanFrame& out) {
  if ((k.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) != 0) return RxVerdict::kMalformed;
  if (k.len > bus::kFdMaxLen || !bus::is_valid_fd_len(k.len)) return RxVerdict::kMalformed;
  if ((k.flags & ~kFdFlagsKnown) != 0) return RxVerdict::kMalformed;
  out.fd = true;
  out.brs = (k.flags & CANFD_BRS) != 0;
  out.esi = (k.flags & CANFD_ESI) != 0;
  out.len = k.len;
  std::memcpy(out.data.data(), k.data, k.len);
  return RxVerdict::kFrame;
}

/// Nanoseconds of a kernel time, saturated: a corrupt control message must not overflow.
std::int64_t timespec_ns(std::int64_t sec, std::int64_t nsec) {
  constexpr std::int64_t kNsPerSec = 1000000000LL;
  constexpr std::int64_t kMaxSec = std::numeric_limits<std::int64_t>::max() / kNsPerSec - 1;
  return std::clamp(sec, -kMaxSec, kMaxSec) * kNsPerSec + std::clamp<std::int64_t>(nsec, 0, kNsPerSec - 1);
}

}  // namespace

RxVerdict decode_kernel_frame(const void* bytes, std::size_t nbytes, bool truncated,
                              bus::CanFrame& out) {
  out = bus::CanFrame{};
  if (truncated || bytes == nullptr || (nbytes != CAN_MTU && nbytes != CANFD_MTU)) {
    return RxVerdict::kBadSize;
  }
  canfd_frame k{};
  std::memcpy(&k, bytes, nbytes);
  const bool is_error = (k.can_id & CAN_ERR_FLAG) != 0;
  if (!is_error) {
    out.extended = (k.can_id & CAN_EFF_FLAG) != 0;
    const std::uint32_t raw_id = k.can_id & CAN_EFF_MASK;
    if (!out.extended && (raw_id & ~CAN_SFF_MASK) != 0) {
      out = bus::CanFrame{};
      return RxVerdict::kMalformed;
    }
    out.id = raw_id;
  }
  const RxVerdict v = nbytes == CAN_MTU ? decode_classic(k, out) : decode_fd(k, out);
  if (v != RxVerdict::kFrame) out = bus::CanFrame{};
  return v;
}

Status encode_kernel_frame(const bus::CanFrame& frame, bool fd_enabled, canfd_frame& out,
                           std::size_t& nbytes) {
  LEVELSCAN_TRY(check_frame_for_send(frame, fd_enabled));
  out = canfd_frame{};
  out.can_id = frame.id;
  if (frame.extended) out.can_id |= CAN_EFF_FLAG;
  if (frame.remote) out.can_id |= CAN_RTR_FLAG;
  out.len = frame.len;
  if (frame.fd) {
    if (frame.brs) out.flags = static_cast<std::uint8_t>(out.flags | CANFD_BRS);
    if (frame.esi) out.flags = static_cast<std::uint8_t>(out.flags | CANFD_ESI);
  }
  if (!frame.remote) std::memcpy(out.data, frame.data.data(), frame.len);
  nbytes = frame.fd ? CANFD_MTU : CAN_MTU;
  return Status::kOk;
}

can_filter to_kernel_filter(const CanFilter& filter) {
  can_filter k{};
  k.can_id = filter.id | (filter.extended ? CAN_EFF_FLAG : 0u);
  k.can_mask = filter.mask | CAN_EFF_FLAG;
  return k;
}

Status to_kernel_filters(Span<const CanFilter> in, KernelFilters& out) {
  out.count = 0;
  if (in.size() > out.filters.size()) return Status::kResourceExhausted;
  for (const CanFilter& f : in) {
    LEVELSCAN_TRY(check_filter(f));
    out.filters[out.count++] = to_kernel_filter(f);
  }
  return Status::kOk;
}

RxControl parse_rx_control(const msghdr& msg) {
  RxControl rc;
  rc.truncated = (msg.msg_flags & MSG_CTRUNC) != 0;
  if (msg.msg_control == nullptr) return rc;
  msghdr m = msg;  // the CMSG macros take a non-const msghdr
  const auto* const end = static_cast<const unsigned char*>(msg.msg_control) + msg.msg_controllen;
  for (cmsghdr* c = CMSG_FIRSTHDR(&m); c != nullptr; c = CMSG_NXTHDR(&m, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    std::size_t payload = c->cmsg_len >= CMSG_LEN(0) ? c->cmsg_len - CMSG_LEN(0) : 0;
    const unsigned char* data = CMSG_DATA(c);
    // CMSG_FIRSTHDR/NXTHDR check only that the header fits: a cmsg_len claiming more than the
    // buffer holds is read no further than the buffer (and reported as truncated).
    const std::size_t room = data < end ? static_cast<std::size_t>(end - data) : 0;
    if (payload > room) {
      payload = room;
      rc.truncated = true;
    }
    if (c->cmsg_type == SO_RXQ_OVFL) {
      if (payload < sizeof(std::uint32_t)) {
        rc.truncated = true;
        continue;
      }
      std::memcpy(&rc.drop_count, data, sizeof(std::uint32_t));
      rc.has_drop_count = true;
    } else if (c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      if (payload < sizeof ts) {
        rc.truncated = true;
        continue;
      }
      std::memcpy(&ts, data, sizeof ts);
      rc.timestamp_ns = timespec_ns(ts.tv_sec, ts.tv_nsec);
      rc.has_timestamp = true;
    } else if (c->cmsg_type == SCM_TIMESTAMP) {
      timeval tv{};
      if (payload < sizeof tv) {
        rc.truncated = true;
        continue;
      }
      std::memcpy(&tv, data, sizeof tv);
      rc.timestamp_ns = timespec_ns(tv.tv_sec, std::clamp<std::int64_t>(tv.tv_usec, 0, 999999) * 1000);
      rc.has_timestamp = true;
    }
#if defined(SO_TIMESTAMPNS_NEW)
    else if (SO_TIMESTAMPNS_NEW != SCM_TIMESTAMPNS && c->cmsg_type == SO_TIMESTAMPNS_NEW) {
      std::int64_t ts[2] = {0, 0};  // struct __kernel_timespec
      if (payload < sizeof ts) {
        rc.truncated = true;
        continue;
      }
      std::memcpy(ts, data, sizeof ts);
      rc.timestamp_ns = timespec_ns(ts[0], ts[1]);
      rc.has_timestamp = true;
    }
#endif
  }
  return rc;
}

Status classify_send_errno(int err) {
  switch (err) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
    case ENOBUFS:
      return Status::kWouldBlock;
    case EINVAL:
    case EMSGSIZE:
      return Status::kInvalidArgument;
    default:
      return Status::kUnavailable;  // ENETDOWN, EBADF, ...
  }
}

Status classify_recv_errno(int err) {
  switch (err) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
    case EINTR:
      return Status::kWouldBlock;
    default:
      return Status::kUnavailable;  // ENETDOWN, EBADF, ...
  }
}

Status classify_open_errno(int err) {
  switch (err) {
    case ENODEV:
    case ENXIO:
    case ENOENT:
      return Status::kNotFound;
    case EINVAL:
      return Status::kInvalidArgument;
    default:
      return Status::kUnavailable;  // EAFNOSUPPORT, EPROTONOSUPPORT, EPERM, EMFILE...
  }
}

std::uint64_t KernelTimeMapper::map(std::int64_t event_ns, std::int64_t source_now_ns,
                                    std::uint64_t clock_now_us) {
  const std::int64_t age_ns = source_now_ns > event_ns ? source_now_ns - event_ns : 0;
  const auto age_us = static_cast<std::uint64_t>(age_ns / 1000);
  const std::uint64_t t_us = clock_now_us > age_us ? clock_now_us - age_us : 0;
  last_us_ = t_us > last_us_ ? t_us : last_us_;
  return last_us_;
}

std::uint64_t KernelTimeMapper::map_now(std::uint64_t clock_now_us) {
  last_us_ = clock_now_us > last_us_ ? clock_now_us : last_us_;
  return last_us_;
}

}  // namespace levelscan::can::socketcan
