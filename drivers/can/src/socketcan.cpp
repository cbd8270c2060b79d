#include "levelscan/can/socketcan.hpp"

#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <ctime>

namespace levelscan::can {
namespace {

/// The default receive-time clock when the caller injects none.
class MonotonicClock final : public bus::Clock {
 private:
  std::uint64_t do_now_us() const override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
           static_cast<std::uint64_t>(ts.tv_nsec / 1000);
  }
};

const MonotonicClock kMonotonicClock;

std::int64_t realtime_now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

template <std::size_t N>
void format_error(std::array<char, N>& buf, const char* what, const char* ifname, int err) {
  if (err != 0) {
    std::snprintf(buf.data(), N, "%s%s%s: %s (errno %d)", ifname, ifname[0] != '\0' ? ": " : "",
                  what, std::strerror(err), err);
  } else {
    std::snprintf(buf.data(), N, "%s%s%s", ifname, ifname[0] != '\0' ? ": " : "", what);
  }
}

/// An open() failure: fills `why` and returns `status`.
Status fail(OpenError* why, Status status, const char* what, const char* ifname, int err) {
  if (why != nullptr) {
    why->sys_errno = err;
    format_error(why->text, what, ifname, err);
  }
  return status;
}

int set_int_option(int fd, int level, int name, int value) {
  return setsockopt(fd, level, name, &value, sizeof value);
}

/// Fills `ifr` with `ifname` and runs one SIOCGIF* ioctl; returns 0 or errno.
int interface_ioctl(int fd, unsigned long request, const char* ifname, ifreq& ifr) {
  ifr = ifreq{};
  std::strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
  return ioctl(fd, request, &ifr) == 0 ? 0 : errno;
}

}  // namespace

SocketCan::~SocketCan() { close_fd(); }

SocketCan::SocketCan(SocketCan&& other) noexcept
    : CanBus(other),
      fd_(other.fd_),
      mtu_(other.mtu_),
      fd_enabled_(other.fd_enabled_),
      kernel_timestamps_(other.kernel_timestamps_),
      clock_(other.clock_),
      time_mapper_(other.time_mapper_),
      last_drop_count_(other.last_drop_count_),
      ifname_(other.ifname_),
      last_error_(other.last_error_) {
  other.fd_ = -1;
}

SocketCan& SocketCan::operator=(SocketCan&& other) noexcept {
  if (this != &other) {
    close_fd();
    CanBus::operator=(other);
    fd_ = other.fd_;
    mtu_ = other.mtu_;
    fd_enabled_ = other.fd_enabled_;
    kernel_timestamps_ = other.kernel_timestamps_;
    clock_ = other.clock_;
    time_mapper_ = other.time_mapper_;
    last_drop_count_ = other.last_drop_count_;
    ifname_ = other.ifname_;
    last_error_ = other.last_error_;
    other.fd_ = -1;
  }
  return *this;
}

void SocketCan::close_fd() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void SocketCan::set_last_error(const char* what, int err) {
  format_error(last_error_, what, ifname_.data(), err);
}

Result<SocketCan> SocketCan::open(const char* ifname, const SocketCanOptions& options,
                                  OpenError* why) {
  if (why != nullptr) *why = OpenError{};
  if (ifname == nullptr || ifname[0] == '\0') {
    return fail(why, Status::kInvalidArgument, "no CAN interface name given", "", 0);
  }
  if (std::strlen(ifname) >= IFNAMSIZ) {
    return fail(why, Status::kInvalidArgument, "interface name longer than IFNAMSIZ-1", "", 0);
  }
  if (options.rcvbuf_bytes < 0 || options.sndbuf_bytes < 0 ||
      (options.error_mask & ~err::kAllClasses) != 0) {
    return fail(why, Status::kInvalidArgument, "bad SocketCanOptions (buffer size or error mask)",
                ifname, 0);
  }

  SocketCan bus;
  std::strncpy(bus.ifname_.data(), ifname, bus.ifname_.size() - 1);
  bus.clock_ = options.clock != nullptr ? options.clock : &kMonotonicClock;
  bus.kernel_timestamps_ = options.kernel_timestamps;

  bus.fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (bus.fd_ < 0) {
    const int e = errno;
    const char* what = (e == EAFNOSUPPORT || e == EPROTONOSUPPORT)
                           ? "socket(PF_CAN, CAN_RAW) failed: this kernel has no SocketCAN "
                             "(load the can and can_raw modules)"
                           : "socket(PF_CAN, CAN_RAW) failed";
    return fail(why, Status::kUnavailable, what, ifname, e);
  }

  ifreq ifr{};
  if (const int e = interface_ioctl(bus.fd_, SIOCGIFINDEX, ifname, ifr); e != 0) {
    return fail(why, socketcan::classify_open_errno(e), "no such network interface", ifname, e);
  }
  const int ifindex = ifr.ifr_ifindex;
  if (const int e = interface_ioctl(bus.fd_, SIOCGIFHWADDR, ifname, ifr); e != 0) {
    return fail(why, socketcan::classify_open_errno(e), "SIOCGIFHWADDR failed", ifname, e);
  }
  if (ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    return fail(why, Status::kInvalidArgument, "not a CAN interface", ifname, 0);
  }
  if (const int e = interface_ioctl(bus.fd_, SIOCGIFMTU, ifname, ifr); e != 0) {
    return fail(why, socketcan::classify_open_errno(e), "SIOCGIFMTU failed", ifname, e);
  }
  bus.mtu_ = ifr.ifr_mtu;

  if (options.enable_fd && socketcan::interface_supports_fd(bus.mtu_)) {
    bus.fd_enabled_ = set_int_option(bus.fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, 1) == 0;
  }
  if (options.require_fd && !bus.fd_enabled_) {
    return fail(why, Status::kUnavailable,
                "CAN FD required but unavailable (set the interface MTU to 72, or enable_fd)",
                ifname, 0);
  }
  const can_err_mask_t err_mask = options.error_mask;
  if (setsockopt(bus.fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
    return fail(why, Status::kUnavailable, "CAN_RAW_ERR_FILTER failed", ifname, errno);
  }
  if (set_int_option(bus.fd_, SOL_SOCKET, SO_RXQ_OVFL, 1) != 0) {
    return fail(why, Status::kUnavailable, "SO_RXQ_OVFL failed", ifname, errno);
  }
  if (options.kernel_timestamps && set_int_option(bus.fd_, SOL_SOCKET, SO_TIMESTAMPNS, 1) != 0) {
    return fail(why, Status::kUnavailable, "SO_TIMESTAMPNS failed", ifname, errno);
  }
  if (options.rcvbuf_bytes > 0 &&
      set_int_option(bus.fd_, SOL_SOCKET, SO_RCVBUF, options.rcvbuf_bytes) != 0) {
    return fail(why, Status::kUnavailable, "SO_RCVBUF failed", ifname, errno);
  }
  if (options.sndbuf_bytes > 0 &&
      set_int_option(bus.fd_, SOL_SOCKET, SO_SNDBUF, options.sndbuf_bytes) != 0) {
    return fail(why, Status::kUnavailable, "SO_SNDBUF failed", ifname, errno);
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(bus.fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    return fail(why, socketcan::classify_open_errno(e), "bind failed", ifname, e);
  }
  return bus;
}

Status SocketCan::do_send(const bus::CanFrame& frame) {
  if (fd_ < 0) return Status::kUnavailable;
  canfd_frame k{};
  std::size_t nbytes = 0;
  LEVELSCAN_TRY(socketcan::encode_kernel_frame(frame, fd_enabled_, k, nbytes));
  const ssize_t n = ::send(fd_, &k, nbytes, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(nbytes)) return Status::kOk;
  if (n >= 0) {
    set_last_error("short write to CAN socket", 0);
    return Status::kUnavailable;
  }
  const int e = errno;
  const Status s = socketcan::classify_send_errno(e);
  if (s == Status::kWouldBlock) return s;
  if (e == ENETDOWN) ++mutable_counters().net_down;
  set_last_error("send failed", e);
  return s;
}

Status SocketCan::do_receive(bus::CanFrame& out, std::uint64_t& t_us) {
  if (fd_ < 0) return Status::kUnavailable;
  canfd_frame k{};
  iovec iov{&k, sizeof k};
  // Room for a timestamp (up to 16 bytes) and the drop counter, each with its header.
  alignas(cmsghdr) unsigned char control[CMSG_SPACE(16) + CMSG_SPACE(sizeof(std::uint32_t)) + 32];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    const int e = errno;
    const Status s = socketcan::classify_recv_errno(e);
    if (s == Status::kWouldBlock) return s;
    if (e == ENETDOWN) ++mutable_counters().net_down;
    set_last_error("receive failed", e);
    return s;
  }
  const socketcan::RxControl ctl = socketcan::parse_rx_control(msg);
  if (ctl.has_drop_count) {
    mutable_counters().rx_dropped_overflow +=
        socketcan::drops_since(last_drop_count_, ctl.drop_count);
    last_drop_count_ = ctl.drop_count;
  }
  const socketcan::RxVerdict v = socketcan::decode_kernel_frame(
      &k, static_cast<std::size_t>(n), (msg.msg_flags & MSG_TRUNC) != 0, out);
  if (v == socketcan::RxVerdict::kBadSize) {
    ++mutable_counters().rx_bad_size;
    return Status::kDataLoss;
  }
  if (v == socketcan::RxVerdict::kMalformed) {
    ++mutable_counters().rx_malformed;
    return Status::kDataLoss;
  }
  const std::uint64_t clock_now_us = clock_->now_us();
  t_us = kernel_timestamps_ && ctl.has_timestamp
             ? time_mapper_.map(ctl.timestamp_ns, realtime_now_ns(), clock_now_us)
             : time_mapper_.map_now(clock_now_us);
  return Status::kOk;
}

Status SocketCan::do_set_filters(Span<const CanFilter> filters) {
  if (fd_ < 0) return Status::kUnavailable;
  socketcan::KernelFilters k;
  LEVELSCAN_TRY(socketcan::to_kernel_filters(filters, k));
  const auto bytes = static_cast<socklen_t>(k.count * sizeof(can_filter));
  if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.count > 0 ? k.filters.data() : nullptr,
                 bytes) != 0) {
    set_last_error("CAN_RAW_FILTER failed", errno);
    return Status::kUnavailable;
  }
  return Status::kOk;
}

}  // namespace levelscan::can
