// The SocketCAN backend against a real kernel: run in a VM with a vcan interface named by
// LEVELSCAN_TEST_CAN_IFACE (e.g. `ip link add dev vcan0 type vcan; ip link set vcan0 mtu 72 up`).
// Without that variable every test is skipped.
#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "alloc_counter.hpp"
#include "levelscan/can/socketcan.hpp"

namespace levelscan::can {
namespace {

class SteadyClock final : public bus::Clock {
  std::uint64_t do_now_us() const override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
           static_cast<std::uint64_t>(ts.tv_nsec / 1000);
  }
};

const char* can_iface() { return std::getenv("LEVELSCAN_TEST_CAN_IFACE"); }

#define SKIP_WITHOUT_CAN_IFACE()                                                               \
  do {                                                                                         \
    if (can_iface() == nullptr || can_iface()[0] == '\0') {                                    \
      GTEST_SKIP() << "LEVELSCAN_TEST_CAN_IFACE is not set: this kernel test needs a vcan "    \
                      "interface (run it in the VM rig, e.g. LEVELSCAN_TEST_CAN_IFACE=vcan0)"; \
    }                                                                                          \
  } while (false)

/// Waits up to `timeout_ms` for `events` on the bus fd.
bool wait_for(const CanBus& bus, short events, int timeout_ms) {
  pollfd p{bus.poll_fd(), events, 0};
  return ::poll(&p, 1, timeout_ms) > 0 && (p.revents & events) != 0;
}

/// Receives one frame, waiting up to `timeout_ms`; kWouldBlock if none arrived.
Status receive_within(CanBus& bus, bus::CanFrame& f, std::uint64_t& t_us, int timeout_ms = 500) {
  Status s = bus.receive(f, t_us);
  if (s != Status::kWouldBlock) return s;
  if (!wait_for(bus, POLLIN, timeout_ms)) return Status::kWouldBlock;
  return bus.receive(f, t_us);
}

/// Sends, waiting for POLLOUT while the TX queue is full.
Status send_blocking(CanBus& bus, const bus::CanFrame& f) {
  for (int tries = 0; tries < 1000; ++tries) {
    const Status s = bus.send(f);
    if (s != Status::kWouldBlock) return s;
    wait_for(bus, POLLOUT, 10);
  }
  return Status::kWouldBlock;
}

/// Frames sitting in the socket are read and dropped.
void drain(CanBus& bus) {
  bus::CanFrame f;
  std::uint64_t t = 0;
  while (receive_within(bus, f, t, 20) != Status::kWouldBlock) {
  }
}

bus::CanFrame make_frame(std::uint32_t id, std::uint8_t len, bool extended = false,
                         bool fd = false) {
  bus::CanFrame f;
  f.id = id;
  f.len = len;
  f.extended = extended;
  f.fd = fd;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(id * 3 + i);
  return f;
}

void expect_same(const bus::CanFrame& a, const bus::CanFrame& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.len, b.len);
  EXPECT_EQ(a.extended, b.extended);
  EXPECT_EQ(a.fd, b.fd);
  EXPECT_EQ(a.brs, b.brs);
  EXPECT_EQ(a.esi, b.esi);
  EXPECT_EQ(a.remote, b.remote);
  EXPECT_EQ(a.error, b.error);
  EXPECT_EQ(a.data, b.data);
}

class CanKernel : public ::testing::Test {
 protected:
  void SetUp() override {
    SKIP_WITHOUT_CAN_IFACE();
    opts_.clock = &clock_;
    tx_ = open_bus(opts_);
    rx_ = open_bus(opts_);
    ASSERT_TRUE(tx_.is_open() && rx_.is_open());
  }

  SocketCan open_bus(const SocketCanOptions& o) {
    OpenError why;
    Result<SocketCan> r = SocketCan::open(can_iface(), o, &why);
    EXPECT_EQ(r.status(), Status::kOk) << why.c_str();
    return std::move(r).value();
  }

  SteadyClock clock_;
  SocketCanOptions opts_;
  SocketCan tx_;
  SocketCan rx_;
};

TEST_F(CanKernel, ClassicFramesCrossTwoSockets) {
  for (std::uint8_t len = 0; len <= 8; ++len) {
    for (bool ext : {false, true}) {
      const bus::CanFrame sent = make_frame(ext ? 0x1ABC0000u + len : 0x100u + len, len, ext);
      ASSERT_EQ(send_blocking(tx_, sent), Status::kOk) << tx_.last_error();
      bus::CanFrame got;
      std::uint64_t t = 0;
      ASSERT_EQ(receive_within(rx_, got, t), Status::kOk) << rx_.last_error();
      expect_same(got, sent);
    }
  }
  bus::CanFrame remote = make_frame(0x7FF, 0);
  remote.remote = true;
  remote.len = 5;
  ASSERT_EQ(send_blocking(tx_, remote), Status::kOk);
  bus::CanFrame got;
  std::uint64_t t = 0;
  ASSERT_EQ(receive_within(rx_, got, t), Status::kOk);
  expect_same(got, remote);
  EXPECT_EQ(rx_.counters().rx_frames, 19u);
  EXPECT_EQ(rx_.counters().rx_bad_size + rx_.counters().rx_malformed, 0u);
  EXPECT_EQ(tx_.counters().tx_frames, 19u);
  bus::CanFrame none;
  EXPECT_EQ(tx_.receive(none, t), Status::kWouldBlock);  // own frames are not echoed back
}

TEST_F(CanKernel, FdFramesCrossTwoSocketsAndStayOffClassicSockets) {
  if (!tx_.fd_enabled()) {
    GTEST_SKIP() << can_iface() << " has MTU " << tx_.mtu() << ", not 72: set `ip link set "
                 << can_iface() << " mtu 72` for FD";
  }
  SocketCanOptions classic_opts = opts_;
  classic_opts.enable_fd = false;
  SocketCan classic = open_bus(classic_opts);
  ASSERT_TRUE(classic.is_open());
  EXPECT_FALSE(classic.fd_enabled());
  const std::uint8_t lens[] = {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t len : lens) {
    bus::CanFrame sent = make_frame(0x300u + len, len, len % 2 == 0, true);
    sent.brs = len >= 12;
    sent.esi = len == 64;
    ASSERT_EQ(send_blocking(tx_, sent), Status::kOk) << tx_.last_error();
    bus::CanFrame got;
    std::uint64_t t = 0;
    ASSERT_EQ(receive_within(rx_, got, t), Status::kOk) << rx_.last_error();
    expect_same(got, sent);
  }
  EXPECT_EQ(classic.send(make_frame(0x1, 12, false, true)), Status::kInvalidArgument);
  bus::CanFrame got;
  std::uint64_t t = 0;
  EXPECT_EQ(receive_within(classic, got, t, 50), Status::kWouldBlock);  // FD never reached it
  EXPECT_EQ(classic.counters().rx_bad_size, 0u);
  ASSERT_EQ(send_blocking(tx_, make_frame(0x55, 8)), Status::kOk);  // classic still does
  ASSERT_EQ(receive_within(classic, got, t), Status::kOk);
  EXPECT_EQ(got.id, 0x55u);
}

TEST_F(CanKernel, ReceiveFiltersSelectFrames) {
  const CanFilter filters[] = {{0x123, 0x7FF, false}, {0x1000000, 0x1FFFF000, true}};
  ASSERT_EQ(rx_.set_filters(Span<const CanFilter>(filters, 2)), Status::kOk) << rx_.last_error();
  const bus::CanFrame sent[] = {make_frame(0x123, 1), make_frame(0x124, 1),
                                make_frame(0x123, 1, true), make_frame(0x1000ABC, 2, true),
                                make_frame(0x1001ABC, 2, true)};
  for (const bus::CanFrame& f : sent) ASSERT_EQ(send_blocking(tx_, f), Status::kOk);
  bus::CanFrame got;
  std::uint64_t t = 0;
  ASSERT_EQ(receive_within(rx_, got, t), Status::kOk);
  expect_same(got, sent[0]);
  ASSERT_EQ(receive_within(rx_, got, t), Status::kOk);
  expect_same(got, sent[3]);
  EXPECT_EQ(receive_within(rx_, got, t, 50), Status::kWouldBlock);

  ASSERT_EQ(rx_.set_filters(Span<const CanFilter>()), Status::kOk);
  ASSERT_EQ(send_blocking(tx_, sent[0]), Status::kOk);
  EXPECT_EQ(receive_within(rx_, got, t, 50), Status::kWouldBlock);

  ASSERT_EQ(rx_.accept_all(), Status::kOk);
  for (const bus::CanFrame& f : sent) ASSERT_EQ(send_blocking(tx_, f), Status::kOk);
  for (const bus::CanFrame& f : sent) {
    ASSERT_EQ(receive_within(rx_, got, t), Status::kOk);
    expect_same(got, f);
  }
}

TEST_F(CanKernel, DropsAreCountedFromSoRxqOvfl) {
  SocketCanOptions small = opts_;
  small.rcvbuf_bytes = 1;  // the kernel raises it to its minimum: a few frames fit
  SocketCan slow = open_bus(small);
  ASSERT_TRUE(slow.is_open());
  constexpr std::uint32_t kFlood = 2000;
  for (std::uint32_t i = 0; i < kFlood; ++i) {
    ASSERT_EQ(send_blocking(tx_, make_frame(i & 0x7FF, 8)), Status::kOk);
  }
  bus::CanFrame got;
  std::uint64_t t = 0;
  std::uint64_t received = 0;
  while (receive_within(slow, got, t, 50) == Status::kOk) ++received;
  EXPECT_LT(received, kFlood) << "the small receive buffer should have overflowed";
  // The kernel reports drops on the next frame it queues: send one more.
  ASSERT_EQ(send_blocking(tx_, make_frame(0x7AB, 1)), Status::kOk);
  ASSERT_EQ(receive_within(slow, got, t), Status::kOk);
  ++received;
  EXPECT_EQ(got.id, 0x7ABu);
  EXPECT_EQ(received + slow.counters().rx_dropped_overflow, kFlood + 1u)
      << "received " << received << ", dropped " << slow.counters().rx_dropped_overflow;
  EXPECT_GT(slow.counters().rx_dropped_overflow, 0u);
  RecordProperty("rx_dropped_overflow", std::to_string(slow.counters().rx_dropped_overflow));
  std::printf("[   INFO   ] %llu of %u frames received, %llu counted as dropped\n",
              static_cast<unsigned long long>(received), kFlood + 1u,
              static_cast<unsigned long long>(slow.counters().rx_dropped_overflow));
}

TEST_F(CanKernel, FullTxQueueIsWouldBlockNotAnError) {
  SocketCanOptions small = opts_;
  small.sndbuf_bytes = 1;  // the kernel raises it to its minimum
  SocketCan flood = open_bus(small);
  ASSERT_TRUE(flood.is_open());
  constexpr std::uint64_t kFrames = 20000;
  std::uint64_t accepted = 0;
  std::uint64_t would_block = 0;
  int stalls = 0;
  while (accepted < kFrames && stalls < 1000) {
    const Status s = flood.send(make_frame(static_cast<std::uint32_t>(accepted & 0x7FF), 8));
    if (s == Status::kOk) {
      ++accepted;
    } else {
      ASSERT_EQ(s, Status::kWouldBlock) << flood.last_error();
      ++would_block;
      if (!wait_for(flood, POLLOUT, 100)) ++stalls;
    }
  }
  EXPECT_EQ(accepted, kFrames);
  EXPECT_EQ(flood.counters().tx_frames, kFrames);
  EXPECT_EQ(flood.counters().tx_would_block, would_block);
  EXPECT_EQ(flood.counters().tx_failed, 0u);
  // vcan hands frames on synchronously, so its queue may never fill; the count says if it did.
  RecordProperty("tx_would_block", std::to_string(would_block));
  std::printf("[   INFO   ] %llu frames sent, %llu sends found the TX queue full\n",
              static_cast<unsigned long long>(accepted),
              static_cast<unsigned long long>(would_block));
  drain(rx_);
}

TEST_F(CanKernel, TimestampsAreMonotonicAndOnTheInjectedClock) {
  const std::uint64_t before_us = clock_.now_us();
  for (std::uint32_t i = 0; i < 200; ++i)
    ASSERT_EQ(send_blocking(tx_, make_frame(i, 4)), Status::kOk);
  std::uint64_t last_us = 0;
  bus::CanFrame got;
  std::uint64_t t_us = 0;
  for (std::uint32_t i = 0; i < 200; ++i) {
    ASSERT_EQ(receive_within(rx_, got, t_us), Status::kOk);
    EXPECT_EQ(got.id, i);
    EXPECT_GE(t_us, last_us);
    EXPECT_GE(t_us + 2000, before_us);  // 2 ms slack for reading two clocks apart
    EXPECT_LE(t_us, clock_.now_us());
    last_us = t_us;
  }
}

TEST_F(CanKernel, SendAndReceiveDoNotAllocate) {
  bus::CanFrame got;
  std::uint64_t t = 0;
  const bus::CanFrame f = make_frame(0x42, 8);
  ASSERT_EQ(send_blocking(tx_, f), Status::kOk);  // warm up any lazy first-use paths
  ASSERT_EQ(receive_within(rx_, got, t), Status::kOk);
  const std::size_t before = test::allocation_count();
  for (int i = 0; i < 500; ++i) {
    (void)send_blocking(tx_, f);
    (void)receive_within(rx_, got, t);
  }
  EXPECT_EQ(test::allocation_count(), before);
  EXPECT_EQ(rx_.counters().rx_frames, 501u);
}

TEST_F(CanKernel, SubscribedErrorFramesUpdateCountersAndState) {
  // Inject error frames with a plain raw socket: our API refuses to send them, the kernel does not.
  const int raw = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  ASSERT_GE(raw, 0);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(if_nametoindex(can_iface()));
  ASSERT_EQ(::bind(raw, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  auto inject = [raw](canid_t classes, std::uint8_t d1) {
    can_frame k{};
    k.can_id = CAN_ERR_FLAG | classes;
    k.len = CAN_ERR_DLC;
    k.data[1] = d1;
    return ::write(raw, &k, sizeof k) == static_cast<ssize_t>(sizeof k);
  };
  ASSERT_TRUE(inject(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE)) << std::strerror(errno);
  ASSERT_TRUE(inject(CAN_ERR_LOSTARB, 0));  // not in kDefaultErrorMask: never delivered
  ASSERT_TRUE(inject(CAN_ERR_BUSOFF, 0));
  ::close(raw);
  bus::CanFrame got;
  std::uint64_t t = 0;
  ASSERT_EQ(receive_within(rx_, got, t), Status::kOk);
  EXPECT_TRUE(got.error);
  EXPECT_EQ(rx_.error_state(), CanErrorState::kErrorPassive);
  ASSERT_EQ(receive_within(rx_, got, t), Status::kOk);
  EXPECT_EQ(got.id, static_cast<std::uint32_t>(CAN_ERR_BUSOFF));
  EXPECT_EQ(rx_.error_state(), CanErrorState::kBusOff);
  EXPECT_EQ(receive_within(rx_, got, t, 50), Status::kWouldBlock);
  EXPECT_EQ(rx_.counters().error_frames, 2u);
  EXPECT_EQ(rx_.counters().bus_off, 1u);
  EXPECT_EQ(rx_.counters().error_passive, 1u);
  EXPECT_EQ(rx_.counters().lost_arbitration, 0u);
  EXPECT_EQ(rx_.counters().rx_frames, 0u);
}

/// Sets the interface up or down with SIOCSIFFLAGS; returns errno or 0.
int set_link(const char* ifname, bool up) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) return errno;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname, IFNAMSIZ - 1);
  int result = 0;
  if (ioctl(fd, SIOCGIFFLAGS, &ifr) != 0) {
    result = errno;
  } else {
    if (up) {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags | IFF_UP);
    } else {
      ifr.ifr_flags = static_cast<short>(ifr.ifr_flags & ~IFF_UP);
    }
    if (ioctl(fd, SIOCSIFFLAGS, &ifr) != 0) result = errno;
  }
  ::close(fd);
  return result;
}

TEST_F(CanKernel, LinkDownIsReportedAndSurvived) {
  const int e = set_link(can_iface(), false);
  if (e == EPERM || e == EACCES) GTEST_SKIP() << "needs CAP_NET_ADMIN to take the link down";
  ASSERT_EQ(e, 0) << std::strerror(e);
  struct Restore {
    ~Restore() { (void)set_link(can_iface(), true); }
  } restore;
  EXPECT_EQ(tx_.send(make_frame(0x1, 1)), Status::kUnavailable);
  EXPECT_GE(tx_.counters().net_down, 1u);
  EXPECT_NE(std::strstr(tx_.last_error(), "Network is down"), nullptr) << tx_.last_error();
  bus::CanFrame got;
  std::uint64_t t = 0;
  EXPECT_EQ(rx_.receive(got, t), Status::kUnavailable);  // ENETDOWN, reported once
  EXPECT_EQ(rx_.counters().net_down, 1u);
  EXPECT_EQ(rx_.receive(got, t), Status::kWouldBlock);
  ASSERT_EQ(set_link(can_iface(), true), 0);
  // Same sockets, back in business.
  drain(tx_);
  drain(rx_);
  ASSERT_EQ(send_blocking(tx_, make_frame(0x2, 2)), Status::kOk) << tx_.last_error();
  ASSERT_EQ(receive_within(rx_, got, t), Status::kOk) << rx_.last_error();
  EXPECT_EQ(got.id, 0x2u);
}

}  // namespace
}  // namespace levelscan::can
