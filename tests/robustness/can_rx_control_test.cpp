// Regression tests for fuzz findings in the SocketCAN receive path (fuzz target can_kernel).
// The control buffer is a heap block of exactly msg_controllen bytes, as the fuzzer had it, so a
// read past it is also an ASan report under scripts/sanitize.sh.
#include <gtest/gtest.h>
#include <linux/can/raw.h>
#include <sys/socket.h>

#include <cstdint>
#include <cstring>
#include <ctime>
#include <limits>
#include <memory>

#include "levelscan/can/socketcan_codec.hpp"

namespace levelscan::can::socketcan {
namespace {

/// One control message whose header claims `claimed_payload` bytes, in a buffer holding only
/// `held_payload` of them.
struct LyingControl {
  std::size_t size;
  std::unique_ptr<unsigned char[]> bytes;
  msghdr msg{};

  LyingControl(int type, std::size_t claimed_payload, std::size_t held_payload,
               const void* payload)
      : size(CMSG_LEN(0) + held_payload), bytes(new unsigned char[size]()) {
    cmsghdr h{};
    h.cmsg_len = CMSG_LEN(claimed_payload);
    h.cmsg_level = SOL_SOCKET;
    h.cmsg_type = type;
    std::memcpy(bytes.get(), &h, sizeof h);
    std::memcpy(bytes.get() + CMSG_LEN(0), payload, held_payload);
    msg.msg_control = bytes.get();
    msg.msg_controllen = size;
  }
};

// Found by fuzz_can_kernel: cmsg_len beyond msg_controllen made parse_rx_control copy a whole
// timespec from past the end of the buffer (heap-buffer-overflow, socketcan_codec.cpp).
TEST(RobustRxControl, CmsgLenBeyondTheBufferIsTruncatedNotRead) {
  const timespec ts{1700000000, 5};
  LyingControl c(SCM_TIMESTAMPNS, sizeof ts, 4, &ts);
  const RxControl rc = parse_rx_control(c.msg);
  EXPECT_TRUE(rc.truncated);
  EXPECT_FALSE(rc.has_timestamp);
}

TEST(RobustRxControl, DropCountClaimingMoreThanHeld) {
  const std::uint32_t drops = 7;
  LyingControl c(SO_RXQ_OVFL, sizeof drops, 2, &drops);
  const RxControl rc = parse_rx_control(c.msg);
  EXPECT_TRUE(rc.truncated);
  EXPECT_FALSE(rc.has_drop_count);
}

TEST(RobustRxControl, WellFormedTimestampStillRead) {
  const timespec ts{1700000000, 5};
  LyingControl c(SCM_TIMESTAMPNS, sizeof ts, sizeof ts, &ts);
  const RxControl rc = parse_rx_control(c.msg);
  EXPECT_FALSE(rc.truncated);
  ASSERT_TRUE(rc.has_timestamp);
  EXPECT_EQ(rc.timestamp_ns, 1700000000LL * 1000000000LL + 5);
}

// A corrupt timestamp must not overflow int64 (signed overflow is UB): it saturates.
TEST(RobustRxControl, HugeTimestampSaturates) {
  const timespec ts{std::numeric_limits<time_t>::max(), 999999999};
  LyingControl c(SCM_TIMESTAMPNS, sizeof ts, sizeof ts, &ts);
  const RxControl rc = parse_rx_control(c.msg);
  ASSERT_TRUE(rc.has_timestamp);
  EXPECT_GT(rc.timestamp_ns, 0);
  const timespec neg{std::numeric_limits<time_t>::min(), -1};
  LyingControl n(SCM_TIMESTAMPNS, sizeof neg, sizeof neg, &neg);
  const RxControl rn = parse_rx_control(n.msg);
  ASSERT_TRUE(rn.has_timestamp);
  EXPECT_LT(rn.timestamp_ns, 0);
  const timeval tv{std::numeric_limits<time_t>::max(), std::numeric_limits<suseconds_t>::max()};
  LyingControl t(SCM_TIMESTAMP, sizeof tv, sizeof tv, &tv);
  const RxControl rt = parse_rx_control(t.msg);
  ASSERT_TRUE(rt.has_timestamp);
  EXPECT_GT(rt.timestamp_ns, 0);
}

}  // namespace
}  // namespace levelscan::can::socketcan
