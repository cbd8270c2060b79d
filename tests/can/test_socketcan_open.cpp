// The real backend on a machine that may lack CAN: open fails with a clear value, never a crash.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "levelscan/can/socketcan.hpp"

namespace levelscan::can {
namespace {

bool kernel_has_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

TEST(SocketCanOpen, Vcan0FailsCleanlyWithoutACanKernel) {
  OpenError why;
  Result<SocketCan> r = SocketCan::open("vcan0", SocketCanOptions{}, &why);
  if (kernel_has_can()) {
    // A CAN kernel without vcan0 says not found; with vcan0 the open works.
    EXPECT_TRUE(r.ok() || r.status() == Status::kNotFound) << why.c_str();
    return;
  }
  ASSERT_EQ(r.status(), Status::kUnavailable);
  EXPECT_EQ(why.sys_errno, EAFNOSUPPORT);
  EXPECT_NE(std::strstr(why.c_str(), "no SocketCAN"), nullptr) << why.c_str();
  EXPECT_NE(std::strstr(why.c_str(), "vcan0"), nullptr) << why.c_str();
  EXPECT_FALSE(r.value().is_open());
}

TEST(SocketCanOpen, BadNamesAndOptionsAreInvalidArgument) {
  OpenError why;
  EXPECT_EQ(SocketCan::open(nullptr, {}, &why).status(), Status::kInvalidArgument);
  EXPECT_STRNE(why.c_str(), "");
  EXPECT_EQ(SocketCan::open("", {}, &why).status(), Status::kInvalidArgument);
  EXPECT_EQ(SocketCan::open("a_name_longer_than_ifnamsiz", {}, &why).status(),
            Status::kInvalidArgument);
  SocketCanOptions bad;
  bad.rcvbuf_bytes = -1;
  EXPECT_EQ(SocketCan::open("vcan0", bad, &why).status(), Status::kInvalidArgument);
  bad = SocketCanOptions{};
  bad.error_mask = 0x400;
  EXPECT_EQ(SocketCan::open("vcan0", bad).status(), Status::kInvalidArgument);  // no `why`: fine
}

TEST(SocketCanOpen, AClosedBusFailsEveryCallAsUnavailable) {
  SocketCan closed;
  CanBus& bus = closed;
  bus::CanFrame f;
  std::uint64_t t = 0;
  EXPECT_EQ(bus.send(f), Status::kUnavailable);
  EXPECT_EQ(bus.receive(f, t), Status::kUnavailable);
  EXPECT_EQ(bus.accept_all(), Status::kUnavailable);
  EXPECT_EQ(bus.poll_fd(), -1);
  EXPECT_FALSE(bus.fd_enabled());
  EXPECT_EQ(bus.counters().tx_failed, 1u);
  EXPECT_EQ(bus.counters().rx_failed, 1u);
  SocketCan moved(std::move(closed));
  EXPECT_FALSE(moved.is_open());
}

}  // namespace
}  // namespace levelscan::can
