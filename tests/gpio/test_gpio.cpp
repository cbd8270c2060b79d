// The GPIO interfaces' pure parts and fakes, and the libgpiod backend failing cleanly where
// there is no GPIO hardware.
#include <gtest/gtest.h>

#include <cstring>

#include "alloc_counter.hpp"
#include "levelscan/bus/clock.hpp"
#include "levelscan/gpio/fake_gpio.hpp"
#include "levelscan/gpio/gpio.hpp"

namespace levelscan::gpio {
namespace {

TEST(GpioEdges, SelectionTable) {
  EXPECT_TRUE(edge_selected(EdgeSelect::kBoth, Edge::kRising));
  EXPECT_TRUE(edge_selected(EdgeSelect::kBoth, Edge::kFalling));
  EXPECT_TRUE(edge_selected(EdgeSelect::kRising, Edge::kRising));
  EXPECT_FALSE(edge_selected(EdgeSelect::kRising, Edge::kFalling));
  EXPECT_TRUE(edge_selected(EdgeSelect::kFalling, Edge::kFalling));
  EXPECT_FALSE(edge_selected(EdgeSelect::kFalling, Edge::kRising));
}

TEST(GpioEdges, ActiveLowSwapsPhysicalAndLogical) {
  EXPECT_EQ(physical_edges(EdgeSelect::kRising, false), EdgeSelect::kRising);
  EXPECT_EQ(physical_edges(EdgeSelect::kRising, true), EdgeSelect::kFalling);
  EXPECT_EQ(physical_edges(EdgeSelect::kFalling, true), EdgeSelect::kRising);
  EXPECT_EQ(physical_edges(EdgeSelect::kBoth, true), EdgeSelect::kBoth);
  EXPECT_EQ(logical_edge(Edge::kRising, false), Edge::kRising);
  EXPECT_EQ(logical_edge(Edge::kRising, true), Edge::kFalling);
  EXPECT_EQ(logical_edge(Edge::kFalling, true), Edge::kRising);
  // Requesting physical_edges() and translating with logical_edge() yields exactly the selection.
  for (bool low : {false, true}) {
    for (EdgeSelect sel : {EdgeSelect::kRising, EdgeSelect::kFalling, EdgeSelect::kBoth}) {
      for (Edge phys : {Edge::kRising, Edge::kFalling}) {
        const bool requested = edge_selected(physical_edges(sel, low), phys);
        EXPECT_EQ(requested, edge_selected(sel, logical_edge(phys, low)));
      }
    }
  }
}

TEST(StatusLinesTable, TwoLinesAndOneLine) {
  const struct {
    StatusLevel level;
    bool busy2, ready2, busy1;
  } table[] = {{StatusLevel::kIdle, false, false, false},
               {StatusLevel::kBusy, true, false, true},
               {StatusLevel::kReady, false, true, false},
               {StatusLevel::kFault, true, true, false}};
  for (const auto& row : table) {
    const StatusLines two = status_lines(row.level, true);
    EXPECT_EQ(two.busy, row.busy2) << to_string(row.level);
    EXPECT_EQ(two.ready, row.ready2) << to_string(row.level);
    const StatusLines one = status_lines(row.level, false);
    EXPECT_EQ(one.busy, row.busy1) << to_string(row.level);
    EXPECT_FALSE(one.ready);
  }
  EXPECT_STREQ(to_string(StatusLevel::kFault), "fault");
}

TEST(FakeTriggerInput, BothEdgesWithClockTimes) {
  bus::ManualClock clock(100);
  FakeTriggerInput fake(clock);
  TriggerInput& in = fake;
  EXPECT_EQ(in.poll_fd(), -1);
  GpioEdgeEvent ev;
  EXPECT_EQ(in.read_event(ev), Status::kWouldBlock);
  fake.set_physical_level(true);
  clock.advance_us(20);
  fake.set_physical_level(true);  // no change, no edge
  fake.set_physical_level(false);
  ASSERT_EQ(in.read_event(ev), Status::kOk);
  EXPECT_EQ(ev.edge, Edge::kRising);
  EXPECT_EQ(ev.t_us, 100u);
  ASSERT_EQ(in.read_event(ev), Status::kOk);
  EXPECT_EQ(ev.edge, Edge::kFalling);
  EXPECT_EQ(ev.t_us, 120u);
  EXPECT_EQ(in.read_event(ev), Status::kWouldBlock);
  EXPECT_EQ(in.counters().events, 2u);
  EXPECT_EQ(in.counters().rising, 1u);
  EXPECT_EQ(in.counters().falling, 1u);
}

TEST(FakeTriggerInput, EdgeSelectionAndActiveLow) {
  bus::ManualClock clock;
  FakeTriggerInput rising_only(clock, TriggerConfig{EdgeSelect::kRising, false});
  for (int i = 0; i < 3; ++i) {
    rising_only.set_physical_level(true);
    rising_only.set_physical_level(false);
  }
  EXPECT_EQ(rising_only.pending(), 3u);

  // Active-low, logical rising only: the electrical falling edges.
  FakeTriggerInput low(clock, TriggerConfig{EdgeSelect::kRising, true});
  bool active = true;
  ASSERT_EQ(low.read_level(active), Status::kOk);
  EXPECT_TRUE(active);           // electrically low at start = active
  low.set_physical_level(true);  // logical falling: not selected
  ASSERT_EQ(low.read_level(active), Status::kOk);
  EXPECT_FALSE(active);
  EXPECT_EQ(low.pending(), 0u);
  low.set_physical_level(false);  // logical rising
  GpioEdgeEvent ev;
  ASSERT_EQ(low.read_event(ev), Status::kOk);
  EXPECT_EQ(ev.edge, Edge::kRising);
  low.set_active(false);
  low.set_active(true);
  EXPECT_FALSE(low.physical_level());
  EXPECT_EQ(low.pending(), 1u);
}

TEST(FakeTriggerInput, OverflowDropsNewEdgesAndCounts) {
  bus::ManualClock clock;
  FakeTriggerInput fake(clock);
  for (std::size_t i = 0; i < FakeTriggerInput::kEventCapacity + 10; ++i) {
    clock.advance_us(1);
    fake.set_physical_level(i % 2 == 0);
  }
  EXPECT_EQ(fake.pending(), FakeTriggerInput::kEventCapacity);
  EXPECT_EQ(fake.counters().dropped, 10u);
  GpioEdgeEvent ev;
  ASSERT_EQ(fake.read_event(ev), Status::kOk);
  EXPECT_EQ(ev.t_us, 1u);  // the oldest edges are kept, like the kernel's FIFO
}

TEST(FakeTriggerInput, FailuresAreCountedAndRecoverable) {
  bus::ManualClock clock;
  FakeTriggerInput fake(clock);
  fake.set_physical_level(true);
  fake.set_failing(true);
  GpioEdgeEvent ev;
  bool level = false;
  EXPECT_EQ(fake.read_event(ev), Status::kUnavailable);
  EXPECT_EQ(fake.read_level(level), Status::kUnavailable);
  EXPECT_STRNE(fake.last_error(), "");
  EXPECT_EQ(fake.counters().read_errors, 2u);
  fake.set_failing(false);
  EXPECT_EQ(fake.read_event(ev), Status::kOk);
  EXPECT_STREQ(fake.last_error(), "");
}

TEST(FakeStatusOutput, RecordsEverySetWithTime) {
  bus::ManualClock clock(5);
  FakeStatusOutput fake(clock);
  StatusOutput& out = fake;
  EXPECT_TRUE(out.has_ready_line());
  EXPECT_EQ(out.level(), StatusLevel::kIdle);
  ASSERT_EQ(out.set(StatusLevel::kBusy), Status::kOk);
  clock.advance_us(10);
  ASSERT_EQ(out.set(StatusLevel::kReady), Status::kOk);
  ASSERT_EQ(out.set(StatusLevel::kReady), Status::kOk);
  ASSERT_EQ(fake.history_size(), 3u);
  EXPECT_EQ(fake.history(0).level, StatusLevel::kBusy);
  EXPECT_TRUE(fake.history(0).lines.busy);
  EXPECT_EQ(fake.history(0).t_us, 5u);
  EXPECT_EQ(fake.history(1).level, StatusLevel::kReady);
  EXPECT_TRUE(fake.history(1).lines.ready);
  EXPECT_EQ(fake.history(1).t_us, 15u);
  EXPECT_EQ(out.counters().writes, 3u);
  EXPECT_EQ(out.counters().changes, 2u);
  EXPECT_TRUE(fake.lines().ready);
  EXPECT_FALSE(fake.lines().busy);
}

TEST(FakeStatusOutput, OneLineModeAndFailures) {
  bus::ManualClock clock;
  FakeStatusOutput fake(clock, /*two_lines=*/false);
  StatusOutput& out = fake;
  EXPECT_FALSE(out.has_ready_line());
  ASSERT_EQ(out.set(StatusLevel::kFault), Status::kOk);
  EXPECT_FALSE(fake.lines().busy);
  ASSERT_EQ(out.set(StatusLevel::kBusy), Status::kOk);
  EXPECT_TRUE(fake.lines().busy);
  fake.set_failing(true);
  EXPECT_EQ(out.set(StatusLevel::kReady), Status::kUnavailable);
  EXPECT_EQ(out.level(), StatusLevel::kBusy);  // keeps what is really shown
  EXPECT_EQ(out.counters().failures, 1u);
  EXPECT_EQ(out.set(static_cast<StatusLevel>(9)), Status::kInvalidArgument);
  fake.set_failing(false);
  EXPECT_EQ(fake.history_size(), 2u);
}

TEST(FakeStatusOutput, HistoryKeepsTheNewestAndCountsOverwrites) {
  bus::ManualClock clock;
  FakeStatusOutput fake(clock);
  const std::size_t n = FakeStatusOutput::kHistoryCapacity + 5;
  for (std::size_t i = 0; i < n; ++i) {
    clock.set_us(i);
    ASSERT_EQ(fake.set(i % 2 == 0 ? StatusLevel::kBusy : StatusLevel::kReady), Status::kOk);
  }
  EXPECT_EQ(fake.history_size(), FakeStatusOutput::kHistoryCapacity);
  EXPECT_EQ(fake.history_overwritten(), 5u);
  EXPECT_EQ(fake.history(0).t_us, 5u);
  EXPECT_EQ(fake.history(FakeStatusOutput::kHistoryCapacity - 1).t_us, n - 1);
  fake.clear_history();
  EXPECT_EQ(fake.history_size(), 0u);
}

TEST(GpioFakes, DoNotAllocate) {
  bus::ManualClock clock;
  FakeTriggerInput in(clock);
  FakeStatusOutput out(clock);
  GpioEdgeEvent ev;
  const std::size_t before = test::allocation_count();
  for (int i = 0; i < 10000; ++i) {
    in.set_physical_level(i % 2 == 0);
    (void)in.read_event(ev);
    (void)out.set(i % 3 == 0 ? StatusLevel::kBusy : StatusLevel::kReady);
  }
  EXPECT_EQ(test::allocation_count(), before);
  EXPECT_EQ(in.counters().events, 10000u);
}

}  // namespace
}  // namespace levelscan::gpio
