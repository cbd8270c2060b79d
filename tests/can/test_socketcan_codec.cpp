// The pure SocketCAN translation: every size, flag and error class, without a CAN kernel.
#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "levelscan/can/socketcan_codec.hpp"

namespace levelscan::can::socketcan {
namespace {

canfd_frame kernel(canid_t id, std::uint8_t len, std::uint8_t flags = 0) {
  canfd_frame k{};
  k.can_id = id;
  k.len = len;
  k.flags = flags;
  for (std::uint8_t i = 0; i < 64; ++i) k.data[i] = static_cast<std::uint8_t>(0xA0 + i);
  return k;
}

TEST(DecodeKernelFrame, ClassicEveryLength) {
  for (std::uint8_t len = 0; len <= 8; ++len) {
    const canfd_frame k = kernel(0x123, len);
    bus::CanFrame f;
    ASSERT_EQ(decode_kernel_frame(&k, CAN_MTU, false, f), RxVerdict::kFrame);
    EXPECT_EQ(f.id, 0x123u);
    EXPECT_EQ(f.len, len);
    EXPECT_FALSE(f.fd || f.extended || f.remote || f.error || f.brs || f.esi);
    for (std::uint8_t i = 0; i < len; ++i) EXPECT_EQ(f.data[i], 0xA0 + i);
    for (std::size_t i = len; i < f.data.size(); ++i) EXPECT_EQ(f.data[i], 0) << i;
  }
}

TEST(DecodeKernelFrame, ClassicLenBeyondEightIsMalformed) {
  for (int len = 9; len <= 255; ++len) {
    const canfd_frame k = kernel(0x1, static_cast<std::uint8_t>(len));
    bus::CanFrame f;
    f.id = 77;
    EXPECT_EQ(decode_kernel_frame(&k, CAN_MTU, false, f), RxVerdict::kMalformed) << len;
    EXPECT_EQ(f.id, 0u);  // out is reset, never half-filled
  }
}

TEST(DecodeKernelFrame, ExtendedAndRemote) {
  canfd_frame k = kernel(0x1ABCDEF0u | CAN_EFF_FLAG, 4);
  bus::CanFrame f;
  ASSERT_EQ(decode_kernel_frame(&k, CAN_MTU, false, f), RxVerdict::kFrame);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x1ABCDEF0u);
  k = kernel(0x7FF | CAN_RTR_FLAG, 3);
  ASSERT_EQ(decode_kernel_frame(&k, CAN_MTU, false, f), RxVerdict::kFrame);
  EXPECT_TRUE(f.remote);
  EXPECT_EQ(f.len, 3);
  EXPECT_EQ(f.data[0], 0);  // a remote frame carries no payload
  k = kernel(0x800, 1);     // standard frame with bits beyond 11
  EXPECT_EQ(decode_kernel_frame(&k, CAN_MTU, false, f), RxVerdict::kMalformed);
}

TEST(DecodeKernelFrame, FdEveryLengthAndFlag) {
  for (int len = 0; len <= 80; ++len) {
    const auto l = static_cast<std::uint8_t>(len);
    const canfd_frame k = kernel(0x321, l, CANFD_BRS);
    bus::CanFrame f;
    const RxVerdict v = decode_kernel_frame(&k, CANFD_MTU, false, f);
    if (len <= 64 && bus::is_valid_fd_len(l)) {
      ASSERT_EQ(v, RxVerdict::kFrame) << len;
      EXPECT_TRUE(f.fd);
      EXPECT_TRUE(f.brs);
      EXPECT_FALSE(f.esi);
      EXPECT_EQ(f.len, l);
      if (len > 0) {
        EXPECT_EQ(f.data[l - 1u], 0xA0 + l - 1);
      }
    } else {
      EXPECT_EQ(v, RxVerdict::kMalformed) << len;
    }
  }
  canfd_frame k = kernel(0x5 | CAN_EFF_FLAG, 64, CANFD_ESI | 0x04 /* CANFD_FDF */);
  bus::CanFrame f;
  ASSERT_EQ(decode_kernel_frame(&k, CANFD_MTU, false, f), RxVerdict::kFrame);
  EXPECT_TRUE(f.esi);
  EXPECT_FALSE(f.brs);
  EXPECT_TRUE(f.extended);
  k = kernel(0x5, 8, 0x80);  // unknown FD flag
  EXPECT_EQ(decode_kernel_frame(&k, CANFD_MTU, false, f), RxVerdict::kMalformed);
  k = kernel(0x5 | CAN_RTR_FLAG, 8);  // FD has no remote frames
  EXPECT_EQ(decode_kernel_frame(&k, CANFD_MTU, false, f), RxVerdict::kMalformed);
  k = kernel(CAN_ERR_FLAG | CAN_ERR_BUSOFF, 8);  // error frames are classic-sized
  EXPECT_EQ(decode_kernel_frame(&k, CANFD_MTU, false, f), RxVerdict::kMalformed);
}

TEST(DecodeKernelFrame, EveryWrongSizeIsBadSize) {
  const canfd_frame k = kernel(0x1, 1);
  std::array<unsigned char, 80> bytes{};
  std::memcpy(bytes.data(), &k, sizeof k);
  for (std::size_t n = 0; n <= bytes.size(); ++n) {
    bus::CanFrame f;
    const RxVerdict v = decode_kernel_frame(bytes.data(), n, false, f);
    if (n == CAN_MTU || n == CANFD_MTU) {
      EXPECT_EQ(v, RxVerdict::kFrame) << n;
    } else {
      EXPECT_EQ(v, RxVerdict::kBadSize) << n;
    }
  }
  bus::CanFrame f;
  EXPECT_EQ(decode_kernel_frame(&k, CAN_MTU, /*truncated=*/true, f), RxVerdict::kBadSize);
  EXPECT_EQ(decode_kernel_frame(nullptr, CAN_MTU, false, f), RxVerdict::kBadSize);
}

TEST(DecodeKernelFrame, ErrorFramesKeepClassesAndData) {
  canfd_frame k{};
  k.can_id = CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_BUSOFF;
  k.len = CAN_ERR_DLC;
  k.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  bus::CanFrame f;
  ASSERT_EQ(decode_kernel_frame(&k, CAN_MTU, false, f), RxVerdict::kFrame);
  EXPECT_TRUE(f.error);
  EXPECT_FALSE(f.extended);
  EXPECT_EQ(f.id, static_cast<std::uint32_t>(CAN_ERR_CRTL | CAN_ERR_BUSOFF));
  const ErrorFrameInfo info = decode_error_frame(f);
  EXPECT_EQ(info.controller, CAN_ERR_CRTL_RX_OVERFLOW);
  k.len = 9;
  EXPECT_EQ(decode_kernel_frame(&k, CAN_MTU, false, f), RxVerdict::kMalformed);
}

TEST(EncodeKernelFrame, RoundTripsEveryKind) {
  std::array<bus::CanFrame, 6> frames{};
  frames[0].id = 0x7FF;
  frames[0].len = 8;
  frames[1].id = 0x1FFFFFFF;
  frames[1].extended = true;
  frames[1].len = 0;
  frames[2].id = 0x42;
  frames[2].remote = true;
  frames[2].len = 4;
  frames[3].id = 0x43;
  frames[3].fd = true;
  frames[3].brs = true;
  frames[3].len = 64;
  frames[4].id = 0x44;
  frames[4].fd = true;
  frames[4].esi = true;
  frames[4].extended = true;
  frames[4].len = 12;
  frames[5].id = 0x45;
  frames[5].fd = true;
  frames[5].len = 0;
  for (bus::CanFrame& f : frames) {
    if (!f.remote) {
      for (std::uint8_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(i * 7 + 1);
    }
    canfd_frame k{};
    std::size_t n = 0;
    ASSERT_EQ(encode_kernel_frame(f, true, k, n), Status::kOk);
    EXPECT_EQ(n, f.fd ? CANFD_MTU : CAN_MTU);
    if (!f.fd) {
      EXPECT_EQ(k.flags, 0);  // struct can_frame's __pad must be zero
    }
    bus::CanFrame back;
    ASSERT_EQ(decode_kernel_frame(&k, n, false, back), RxVerdict::kFrame);
    EXPECT_EQ(back.id, f.id);
    EXPECT_EQ(back.len, f.len);
    EXPECT_EQ(back.extended, f.extended);
    EXPECT_EQ(back.remote, f.remote);
    EXPECT_EQ(back.fd, f.fd);
    EXPECT_EQ(back.brs, f.brs);
    EXPECT_EQ(back.esi, f.esi);
    EXPECT_EQ(back.data, f.data);
  }
}

TEST(EncodeKernelFrame, RefusesWhatCannotBeSent) {
  canfd_frame k{};
  std::size_t n = 99;
  bus::CanFrame fd;
  fd.fd = true;
  fd.len = 8;
  EXPECT_EQ(encode_kernel_frame(fd, false, k, n), Status::kInvalidArgument);
  fd.len = 13;
  EXPECT_EQ(encode_kernel_frame(fd, true, k, n), Status::kInvalidArgument);
  bus::CanFrame err_frame = make_error_frame(err::kBusOff);
  EXPECT_EQ(encode_kernel_frame(err_frame, true, k, n), Status::kInvalidArgument);
  EXPECT_EQ(n, 99u);
}

TEST(KernelFilters, TranslationAndLimits) {
  const can_filter s = to_kernel_filter({0x123, 0x7FF, false});
  EXPECT_EQ(s.can_id, 0x123u);
  EXPECT_EQ(s.can_mask, 0x7FFu | CAN_EFF_FLAG);
  const can_filter e = to_kernel_filter({0x123, 0x1FFFFFFF, true});
  EXPECT_EQ(e.can_id, 0x123u | CAN_EFF_FLAG);
  EXPECT_EQ(e.can_mask, 0x1FFFFFFFu | CAN_EFF_FLAG);
  EXPECT_EQ(e.can_mask & CAN_RTR_FLAG, 0u);  // remote frames match like data frames
  KernelFilters out;
  std::array<CanFilter, kMaxFilters + 1> many{};
  EXPECT_EQ(to_kernel_filters(many, out), Status::kResourceExhausted);
  EXPECT_EQ(to_kernel_filters(Span<const CanFilter>(many.data(), kMaxFilters), out), Status::kOk);
  EXPECT_EQ(out.count, kMaxFilters);
  const std::array<CanFilter, 2> bad{CanFilter{0x1, 0x7FF, false}, CanFilter{0x800, 0, false}};
  EXPECT_EQ(to_kernel_filters(bad, out), Status::kInvalidArgument);
  EXPECT_EQ(to_kernel_filters(Span<const CanFilter>(), out), Status::kOk);
  EXPECT_EQ(out.count, 0u);
}

// Builds a control buffer as the kernel would, message by message.
class ControlBuffer {
 public:
  ControlBuffer() {
    msg_.msg_control = buf_.data();
    msg_.msg_controllen = buf_.size();
  }
  template <typename T>
  void add(int level, int type, const T& payload, std::size_t claimed_len = sizeof(T)) {
    cmsghdr* c = used_ == 0 ? CMSG_FIRSTHDR(&msg_) : next_;
    ASSERT_NE(c, nullptr);
    c->cmsg_level = level;
    c->cmsg_type = type;
    c->cmsg_len = CMSG_LEN(claimed_len);
    std::memcpy(CMSG_DATA(c), &payload, sizeof(T));
    used_ += CMSG_SPACE(sizeof(T));
    msg_.msg_controllen = used_;
    next_ = reinterpret_cast<cmsghdr*>(buf_.data() + used_);
  }
  msghdr& msg() { return msg_; }

 private:
  alignas(cmsghdr) std::array<unsigned char, 256> buf_{};
  msghdr msg_{};
  std::size_t used_ = 0;
  cmsghdr* next_ = nullptr;
};

TEST(ParseRxControl, TimestampNsAndDropCount) {
  ControlBuffer cb;
  const timespec ts{1700000000, 123456789};
  cb.add(SOL_SOCKET, SCM_TIMESTAMPNS, ts);
  const std::uint32_t drops = 42;
  cb.add(SOL_SOCKET, SO_RXQ_OVFL, drops);
  const RxControl rc = parse_rx_control(cb.msg());
  EXPECT_TRUE(rc.has_timestamp);
  EXPECT_EQ(rc.timestamp_ns, 1700000000LL * 1000000000LL + 123456789LL);
  EXPECT_TRUE(rc.has_drop_count);
  EXPECT_EQ(rc.drop_count, 42u);
  EXPECT_FALSE(rc.truncated);
}

TEST(ParseRxControl, MicrosecondTimestampUnknownAndForeignMessages) {
  ControlBuffer cb;
  const int junk = 7;
  cb.add(SOL_SOCKET, 9999, junk);          // unknown type: skipped
  cb.add(SOL_CAN_RAW, SO_RXQ_OVFL, junk);  // other level with a colliding type: skipped
  const timeval tv{5, 250};
  cb.add(SOL_SOCKET, SCM_TIMESTAMP, tv);
  const RxControl rc = parse_rx_control(cb.msg());
  EXPECT_TRUE(rc.has_timestamp);
  EXPECT_EQ(rc.timestamp_ns, 5000000000LL + 250000LL);
  EXPECT_FALSE(rc.has_drop_count);
}

TEST(ParseRxControl, ShortMessagesAreFlaggedNotRead) {
  ControlBuffer cb;
  const std::uint32_t drops = 5;
  cb.add(SOL_SOCKET, SO_RXQ_OVFL, drops, /*claimed_len=*/2);
  const RxControl rc = parse_rx_control(cb.msg());
  EXPECT_FALSE(rc.has_drop_count);
  EXPECT_TRUE(rc.truncated);
  msghdr empty{};
  const RxControl none = parse_rx_control(empty);
  EXPECT_FALSE(none.has_timestamp || none.has_drop_count || none.truncated);
  msghdr ctrunc{};
  ctrunc.msg_flags = MSG_CTRUNC;
  EXPECT_TRUE(parse_rx_control(ctrunc).truncated);
}

TEST(DropsSince, HandlesWrap) {
  EXPECT_EQ(drops_since(0, 0), 0u);
  EXPECT_EQ(drops_since(10, 15), 5u);
  EXPECT_EQ(drops_since(0xFFFFFFFEu, 3), 5u);
}

TEST(InterfaceSupportsFd, ByMtu) {
  EXPECT_FALSE(interface_supports_fd(CAN_MTU));
  EXPECT_TRUE(interface_supports_fd(CANFD_MTU));
  EXPECT_TRUE(interface_supports_fd(2060));  // CAN XL interfaces carry FD as well
  EXPECT_FALSE(interface_supports_fd(0));
}

TEST(ClassifyErrno, SendReceiveOpen) {
  EXPECT_EQ(classify_send_errno(ENOBUFS), Status::kWouldBlock);
  EXPECT_EQ(classify_send_errno(EAGAIN), Status::kWouldBlock);
  EXPECT_EQ(classify_send_errno(EWOULDBLOCK), Status::kWouldBlock);
  EXPECT_EQ(classify_send_errno(ENETDOWN), Status::kUnavailable);
  EXPECT_EQ(classify_send_errno(EINVAL), Status::kInvalidArgument);
  EXPECT_EQ(classify_send_errno(EMSGSIZE), Status::kInvalidArgument);
  EXPECT_EQ(classify_send_errno(EBADF), Status::kUnavailable);
  EXPECT_EQ(classify_recv_errno(EAGAIN), Status::kWouldBlock);
  EXPECT_EQ(classify_recv_errno(EINTR), Status::kWouldBlock);
  EXPECT_EQ(classify_recv_errno(ENETDOWN), Status::kUnavailable);
  EXPECT_EQ(classify_open_errno(EAFNOSUPPORT), Status::kUnavailable);
  EXPECT_EQ(classify_open_errno(EPROTONOSUPPORT), Status::kUnavailable);
  EXPECT_EQ(classify_open_errno(EPERM), Status::kUnavailable);
  EXPECT_EQ(classify_open_errno(ENODEV), Status::kNotFound);
  EXPECT_EQ(classify_open_errno(EINVAL), Status::kInvalidArgument);
}

TEST(KernelTimeMapper, MapsAgeOntoInjectedClockAndNeverGoesBack) {
  KernelTimeMapper m;
  // Stamped 300 us ago on the kernel clock; the injected clock reads 10'000 us.
  EXPECT_EQ(m.map(1'000'000'000, 1'000'300'000, 10'000), 9'700u);
  // A later frame that is older than the last one (CLOCK_REALTIME stepped) is clamped.
  EXPECT_EQ(m.map(1'000'000'000, 1'000'900'000, 10'100), 9'700u);
  // A timestamp in the future of the source clock counts as age zero.
  EXPECT_EQ(m.map(2'000'000'000, 1'000'000'000, 10'200), 10'200u);
  EXPECT_EQ(m.map_now(10'100), 10'200u);
  EXPECT_EQ(m.map_now(10'500), 10'500u);
  KernelTimeMapper fresh;
  EXPECT_EQ(fresh.map(0, 5'000'000'000, 100), 0u);  // older than the clock's epoch: clamps at 0
}

}  // namespace
}  // namespace levelscan::can::socketcan
