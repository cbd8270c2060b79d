// FakeCanBus through the CanBus interface: what the firmware and sim tests will rely on.
#include <gtest/gtest.h>

#include <array>

#include "alloc_counter.hpp"
#include "levelscan/bus/clock.hpp"
#include "levelscan/can/fake_can_bus.hpp"

namespace levelscan::can {
namespace {

bus::CanFrame frame(std::uint32_t id, std::uint8_t len = 1, bool fd = false) {
  bus::CanFrame f;
  f.id = id;
  f.len = len;
  f.fd = fd;
  for (std::uint8_t i = 0; i < len; ++i) f.data[i] = static_cast<std::uint8_t>(id + i);
  return f;
}

TEST(FakeCanBus, InjectedFramesArriveInOrderWithInjectionTime) {
  bus::ManualClock clock(1000);
  FixedFakeCanBus<8, 8> fake(clock);
  CanBus& bus = fake;
  EXPECT_EQ(bus.poll_fd(), -1);
  EXPECT_TRUE(bus.fd_enabled());
  ASSERT_EQ(fake.inject(frame(0x10)), Status::kOk);
  clock.advance_us(50);
  ASSERT_EQ(fake.inject(frame(0x11, 64, true)), Status::kOk);
  clock.advance_us(50);
  bus::CanFrame out;
  std::uint64_t t_us = 0;
  ASSERT_EQ(bus.receive(out, t_us), Status::kOk);
  EXPECT_EQ(out.id, 0x10u);
  EXPECT_EQ(t_us, 1000u);
  ASSERT_EQ(bus.receive(out, t_us), Status::kOk);
  EXPECT_EQ(out.id, 0x11u);
  EXPECT_TRUE(out.fd);
  EXPECT_EQ(out.len, 64);
  EXPECT_EQ(out.data[63], static_cast<std::uint8_t>(0x11 + 63));
  EXPECT_EQ(t_us, 1050u);
  EXPECT_EQ(bus.receive(out, t_us), Status::kWouldBlock);
  EXPECT_EQ(bus.counters().rx_frames, 2u);
}

TEST(FakeCanBus, SentFramesAreCapturedWithSendTime) {
  bus::ManualClock clock(7);
  FixedFakeCanBus<4, 4> fake(clock);
  CanBus& bus = fake;
  ASSERT_EQ(bus.send(frame(0x200, 8)), Status::kOk);
  clock.advance_us(3);
  ASSERT_EQ(bus.send(frame(0x201, 2)), Status::kOk);
  ASSERT_EQ(fake.tx_count(), 2u);
  EXPECT_EQ(fake.tx(0).frame.id, 0x200u);
  EXPECT_EQ(fake.tx(0).t_us, 7u);
  EXPECT_EQ(fake.tx(1).t_us, 10u);
  TimedCanFrame popped;
  ASSERT_EQ(fake.pop_tx(popped), Status::kOk);
  EXPECT_EQ(popped.frame.id, 0x200u);
  EXPECT_EQ(fake.tx_count(), 1u);
  EXPECT_EQ(fake.tx(0).frame.id, 0x201u);
  fake.clear_tx();
  EXPECT_EQ(fake.pop_tx(popped), Status::kWouldBlock);
  EXPECT_EQ(bus.counters().tx_frames, 2u);
}

TEST(FakeCanBus, FullTxQueueIsWouldBlockAndCounted) {
  bus::ManualClock clock;
  FixedFakeCanBus<4, 4> fake(clock);
  CanBus& bus = fake;
  fake.set_tx_space(2);
  EXPECT_EQ(bus.send(frame(1)), Status::kOk);
  EXPECT_EQ(bus.send(frame(2)), Status::kOk);
  EXPECT_EQ(bus.send(frame(3)), Status::kWouldBlock);
  EXPECT_EQ(bus.send(frame(3)), Status::kWouldBlock);
  fake.set_tx_space(FakeCanBus::kUnlimited);
  EXPECT_EQ(bus.send(frame(3)), Status::kOk);
  EXPECT_EQ(bus.send(frame(4)), Status::kOk);
  // The capture buffer (capacity 4) is now full: also a full TX queue, not an error.
  EXPECT_EQ(bus.send(frame(5)), Status::kWouldBlock);
  EXPECT_EQ(bus.counters().tx_frames, 4u);
  EXPECT_EQ(bus.counters().tx_would_block, 3u);
  EXPECT_EQ(bus.counters().tx_failed, 0u);
  TimedCanFrame popped;
  ASSERT_EQ(fake.pop_tx(popped), Status::kOk);
  EXPECT_EQ(bus.send(frame(5)), Status::kOk);
  EXPECT_EQ(fake.tx(3).frame.id, 5u);  // ring wrapped, order kept
}

TEST(FakeCanBus, MalformedSendsAreRejectedAndCounted) {
  bus::ManualClock clock;
  FixedFakeCanBus<4, 4> classic(clock, /*fd_enabled=*/false);
  CanBus& bus = classic;
  EXPECT_FALSE(bus.fd_enabled());
  EXPECT_EQ(bus.send(frame(1, 12, true)), Status::kInvalidArgument);  // FD on a classic bus
  EXPECT_EQ(bus.send(frame(1, 9)), Status::kInvalidArgument);
  EXPECT_EQ(bus.send(frame(0x800)), Status::kInvalidArgument);
  EXPECT_EQ(bus.send(make_error_frame(err::kBusOff)), Status::kInvalidArgument);
  EXPECT_EQ(bus.counters().tx_rejected, 4u);
  EXPECT_EQ(classic.tx_count(), 0u);
  EXPECT_EQ(classic.inject(frame(1, 12, true)), Status::kInvalidArgument);
  EXPECT_EQ(classic.rx_pending(), 0u);
}

TEST(FakeCanBus, RxOverflowDropsAndCounts) {
  bus::ManualClock clock;
  FixedFakeCanBus<3, 1> fake(clock);
  for (std::uint32_t i = 0; i < 3; ++i) EXPECT_EQ(fake.inject(frame(i)), Status::kOk);
  EXPECT_EQ(fake.inject(frame(3)), Status::kResourceExhausted);
  EXPECT_EQ(fake.inject(frame(4)), Status::kResourceExhausted);
  EXPECT_EQ(fake.counters().rx_dropped_overflow, 2u);
  bus::CanFrame out;
  std::uint64_t t = 0;
  ASSERT_EQ(fake.receive(out, t), Status::kOk);
  EXPECT_EQ(out.id, 0u);
  EXPECT_EQ(fake.inject(frame(5)), Status::kOk);  // room again; ring wraps
  std::uint32_t ids[3] = {};
  for (auto& id : ids) {
    ASSERT_EQ(fake.receive(out, t), Status::kOk);
    id = out.id;
  }
  EXPECT_EQ(ids[0], 1u);
  EXPECT_EQ(ids[1], 2u);
  EXPECT_EQ(ids[2], 5u);
}

TEST(FakeCanBus, FiltersApplyAtArrival) {
  bus::ManualClock clock;
  FixedFakeCanBus<8, 1> fake(clock);
  CanBus& bus = fake;
  const std::array<CanFilter, 1> only_0x100{CanFilter{0x100, 0x7F0, false}};
  ASSERT_EQ(bus.set_filters(only_0x100), Status::kOk);
  EXPECT_EQ(fake.filters().size(), 1u);
  EXPECT_EQ(fake.inject(frame(0x105)), Status::kOk);
  EXPECT_EQ(fake.inject(frame(0x110)), Status::kOk);                 // filtered out, not an error
  EXPECT_EQ(fake.inject(make_error_frame(err::kAck)), Status::kOk);  // error frames bypass
  EXPECT_EQ(fake.rx_pending(), 2u);
  EXPECT_EQ(fake.rx_filtered(), 1u);
  ASSERT_EQ(bus.set_filters(Span<const CanFilter>()), Status::kOk);
  EXPECT_EQ(fake.inject(frame(0x105)), Status::kOk);
  EXPECT_EQ(fake.rx_pending(), 2u);
  ASSERT_EQ(bus.accept_all(), Status::kOk);
  bus::CanFrame ext = frame(0x1234567);
  ext.extended = true;
  EXPECT_EQ(fake.inject(ext), Status::kOk);
  EXPECT_EQ(fake.inject(frame(0x7FF)), Status::kOk);
  EXPECT_EQ(fake.rx_pending(), 4u);
}

TEST(FakeCanBus, SetFiltersRejectsTooManyAndMalformed) {
  bus::ManualClock clock;
  FixedFakeCanBus<1, 1> fake(clock);
  CanBus& bus = fake;
  std::array<CanFilter, kMaxFilters + 1> many{};
  EXPECT_EQ(bus.set_filters(many), Status::kResourceExhausted);
  EXPECT_EQ(bus.set_filters(Span<const CanFilter>(many.data(), kMaxFilters)), Status::kOk);
  const std::array<CanFilter, 1> bad{CanFilter{0x800, 0x7FF, false}};
  EXPECT_EQ(bus.set_filters(bad), Status::kInvalidArgument);
  EXPECT_EQ(fake.filters().size(), kMaxFilters);  // a refused call keeps the old filters
}

TEST(FakeCanBus, ErrorFramesAreDeliveredAndDriveStateAndCounters) {
  bus::ManualClock clock;
  FixedFakeCanBus<8, 1> fake(clock);
  CanBus& bus = fake;
  ASSERT_EQ(fake.inject(make_error_frame(err::kCrtl, err::kCrtlRxPassive)), Status::kOk);
  ASSERT_EQ(fake.inject(make_error_frame(err::kBusOff)), Status::kOk);
  ASSERT_EQ(fake.inject(make_error_frame(err::kRestarted)), Status::kOk);
  bus::CanFrame out;
  std::uint64_t t = 0;
  ASSERT_EQ(bus.receive(out, t), Status::kOk);
  EXPECT_TRUE(out.error);
  EXPECT_EQ(bus.error_state(), CanErrorState::kErrorPassive);
  ASSERT_EQ(bus.receive(out, t), Status::kOk);
  EXPECT_EQ(bus.error_state(), CanErrorState::kBusOff);
  ASSERT_EQ(bus.receive(out, t), Status::kOk);
  EXPECT_EQ(bus.error_state(), CanErrorState::kErrorActive);
  EXPECT_EQ(bus.counters().error_frames, 3u);
  EXPECT_EQ(bus.counters().bus_off, 1u);
  EXPECT_EQ(bus.counters().controller_problems, 1u);
  EXPECT_EQ(bus.counters().restarts, 1u);
  EXPECT_EQ(bus.counters().rx_frames, 0u);  // error frames are not data frames
  bus::CanFrame too_long = make_error_frame(err::kAck);
  too_long.len = 9;
  EXPECT_EQ(fake.inject(too_long), Status::kInvalidArgument);
}

TEST(FakeCanBus, BadReadsAreCountedDataLossThenReceivingContinues) {
  bus::ManualClock clock;
  FixedFakeCanBus<4, 1> fake(clock);
  ASSERT_EQ(fake.inject_bad_read(), Status::kOk);
  ASSERT_EQ(fake.inject(frame(9)), Status::kOk);
  bus::CanFrame out;
  std::uint64_t t = 0;
  EXPECT_EQ(fake.receive(out, t), Status::kDataLoss);
  EXPECT_EQ(fake.counters().rx_bad_size, 1u);
  EXPECT_STRNE(fake.last_error(), "");
  ASSERT_EQ(fake.receive(out, t), Status::kOk);
  EXPECT_EQ(out.id, 9u);
  EXPECT_EQ(fake.counters().rx_failed, 0u);
}

TEST(FakeCanBus, LinkDownIsReportedOnceOnReceiveAndOnEverySend) {
  bus::ManualClock clock;
  FixedFakeCanBus<4, 4> fake(clock);
  CanBus& bus = fake;
  ASSERT_EQ(fake.inject(frame(1)), Status::kOk);
  fake.set_link_up(false);
  bus::CanFrame out;
  std::uint64_t t = 0;
  EXPECT_EQ(bus.receive(out, t), Status::kUnavailable);
  EXPECT_STRNE(bus.last_error(), "");
  ASSERT_EQ(bus.receive(out, t), Status::kOk);  // frames queued before the link went down stay
  EXPECT_EQ(bus.receive(out, t), Status::kWouldBlock);
  EXPECT_EQ(fake.inject(frame(2)), Status::kUnavailable);
  EXPECT_EQ(bus.send(frame(3)), Status::kUnavailable);
  EXPECT_EQ(bus.send(frame(3)), Status::kUnavailable);
  EXPECT_EQ(bus.counters().net_down, 3u);
  EXPECT_EQ(bus.counters().tx_failed, 2u);
  EXPECT_EQ(bus.counters().rx_failed, 1u);
  fake.set_link_up(true);
  EXPECT_EQ(bus.send(frame(3)), Status::kOk);
  EXPECT_EQ(fake.inject(frame(4)), Status::kOk);
  EXPECT_EQ(bus.receive(out, t), Status::kOk);
}

TEST(FakeCanBus, SendAndReceiveDoNotAllocate) {
  bus::ManualClock clock;
  FixedFakeCanBus<64, 64> fake(clock);
  CanBus& bus = fake;
  bus::CanFrame out;
  std::uint64_t t = 0;
  const std::size_t before = test::allocation_count();
  for (int round = 0; round < 100; ++round) {
    for (std::uint32_t i = 0; i < 32; ++i) {
      (void)fake.inject(frame(i, 8));
      (void)bus.send(frame(i, 64, true));
    }
    while (bus.receive(out, t) == Status::kOk) {
    }
    fake.clear_tx();
  }
  EXPECT_EQ(test::allocation_count(), before);
  EXPECT_EQ(bus.counters().rx_frames, 3200u);
  EXPECT_EQ(bus.counters().tx_frames, 3200u);
}

}  // namespace
}  // namespace levelscan::can
