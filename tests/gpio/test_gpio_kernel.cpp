// The libgpiod backend against a real kernel and a gpio-sim chip: run in the VM rig with
//   LEVELSCAN_TEST_GPIO_CHIP_LABEL   the chip's label
//   LEVELSCAN_TEST_GPIO_TRIGGER_LINE name of the input line (driven through sim_gpioN/pull)
//   LEVELSCAN_TEST_GPIO_STATUS_LINE  name of the busy output line (read through sim_gpioN/value)
//   LEVELSCAN_TEST_GPIO_SYSFS        /sys/devices/platform/<dev>/<chip> of that gpio-sim bank
//   LEVELSCAN_TEST_GPIO_READY_LINE   optional: a second output for the two-line status tests
// Without them every test is skipped.
#include <gtest/gtest.h>
#include <poll.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>

#include "alloc_counter.hpp"
#include "levelscan/gpio/gpiod.hpp"

namespace levelscan::gpio {
namespace {

class SteadyClock final : public bus::Clock {
  std::uint64_t do_now_us() const override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1000000u +
           static_cast<std::uint64_t>(ts.tv_nsec / 1000);
  }
};

const char* env(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && v[0] != '\0' ? v : nullptr;
}
const char* chip_label() { return env("LEVELSCAN_TEST_GPIO_CHIP_LABEL"); }
const char* trigger_line() { return env("LEVELSCAN_TEST_GPIO_TRIGGER_LINE"); }
const char* status_line() { return env("LEVELSCAN_TEST_GPIO_STATUS_LINE"); }
const char* ready_line() { return env("LEVELSCAN_TEST_GPIO_READY_LINE"); }
const char* sim_sysfs() { return env("LEVELSCAN_TEST_GPIO_SYSFS"); }

bool sim_write(unsigned offset, const char* file, const char* text) {
  const std::string path =
      std::string(sim_sysfs()) + "/sim_gpio" + std::to_string(offset) + "/" + file;
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  const bool ok = std::fputs(text, f) >= 0;
  return std::fclose(f) == 0 && ok;
}

/// Drives the simulated input electrically high (pull-up) or low (pull-down).
bool pull(unsigned offset, bool high) {
  return sim_write(offset, "pull", high ? "pull-up" : "pull-down");
}

/// The simulated line's electrical value: '0', '1', or '?' when unreadable.
char sim_value(unsigned offset) {
  const std::string path =
      std::string(sim_sysfs()) + "/sim_gpio" + std::to_string(offset) + "/value";
  std::FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) return '?';
  const int c = std::fgetc(f);
  std::fclose(f);
  return c == '0' || c == '1' ? static_cast<char>(c) : '?';
}

/// Reads one event, waiting up to `timeout_ms`.
Status read_within(TriggerInput& in, GpioEdgeEvent& ev, int timeout_ms = 2000) {
  Status s = in.read_event(ev);
  if (s != Status::kWouldBlock) return s;
  pollfd p{in.poll_fd(), POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) return Status::kWouldBlock;
  return in.read_event(ev);
}

void drain(TriggerInput& in) {
  GpioEdgeEvent ev;
  while (read_within(in, ev, 100) == Status::kOk) {
  }
}

class GpioKernel : public ::testing::Test {
 protected:
  void SetUp() override {
    if (chip_label() == nullptr || trigger_line() == nullptr || status_line() == nullptr ||
        sim_sysfs() == nullptr) {
      GTEST_SKIP() << "LEVELSCAN_TEST_GPIO_CHIP_LABEL, _TRIGGER_LINE, _STATUS_LINE and _SYSFS "
                      "are not all set: this kernel test needs a gpio-sim chip (run it in the "
                      "VM rig)";
    }
  }

  GpiodTriggerInput open_trigger(TriggerConfig config) {
    GpiodTriggerOptions o;
    o.chip_label = chip_label();
    o.line_name = trigger_line();
    o.config = config;
    o.clock = &clock_;
    OpenError why;
    Result<GpiodTriggerInput> r = GpiodTriggerInput::open(o, &why);
    EXPECT_EQ(r.status(), Status::kOk) << why.c_str();
    return std::move(r).value();
  }

  /// Opens the trigger with the line first pulled low and no stale events.
  GpiodTriggerInput open_quiet_trigger(TriggerConfig config) {
    GpiodTriggerInput in = open_trigger(config);
    if (in.is_open()) {
      EXPECT_TRUE(pull(in.line_offset(), false));
      drain(in);
    }
    return in;
  }

  SteadyClock clock_;
};

TEST_F(GpioKernel, BothEdgesArriveInOrderWithClockTimes) {
  GpiodTriggerInput in = open_quiet_trigger({EdgeSelect::kBoth, false});
  ASSERT_TRUE(in.is_open());
  GpioEdgeEvent ev;
  EXPECT_EQ(in.read_event(ev), Status::kWouldBlock);
  const std::uint64_t t0 = clock_.now_us();
  ASSERT_TRUE(pull(in.line_offset(), true));
  ASSERT_EQ(read_within(in, ev), Status::kOk) << in.last_error();
  const std::uint64_t t1 = clock_.now_us();
  EXPECT_EQ(ev.edge, Edge::kRising);
  EXPECT_GE(ev.t_us + 1000, t0);  // 1 ms slack for reading two clocks apart
  EXPECT_LE(ev.t_us, t1);
  bool active = false;
  ASSERT_EQ(in.read_level(active), Status::kOk);
  EXPECT_TRUE(active);
  const std::uint64_t rise_us = ev.t_us;
  ASSERT_TRUE(pull(in.line_offset(), false));
  ASSERT_EQ(read_within(in, ev), Status::kOk);
  EXPECT_EQ(ev.edge, Edge::kFalling);
  EXPECT_GE(ev.t_us, rise_us);
  ASSERT_EQ(in.read_level(active), Status::kOk);
  EXPECT_FALSE(active);
  EXPECT_EQ(read_within(in, ev, 100), Status::kWouldBlock);
  EXPECT_EQ(in.counters().rising, 1u);
  EXPECT_EQ(in.counters().falling, 1u);
}

TEST_F(GpioKernel, RisingOnlyIgnoresFallingEdges) {
  GpiodTriggerInput in = open_quiet_trigger({EdgeSelect::kRising, false});
  ASSERT_TRUE(in.is_open());
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(pull(in.line_offset(), true));
    GpioEdgeEvent ev;
    ASSERT_EQ(read_within(in, ev), Status::kOk);
    EXPECT_EQ(ev.edge, Edge::kRising);
    ASSERT_TRUE(pull(in.line_offset(), false));
    EXPECT_EQ(read_within(in, ev, 100), Status::kWouldBlock);
  }
  EXPECT_EQ(in.counters().events, 3u);
}

TEST_F(GpioKernel, ActiveLowInvertsLevelsAndEdges) {
  // Logical rising on an active-low line is the electrical falling edge.
  GpiodTriggerInput in = open_quiet_trigger({EdgeSelect::kRising, true});
  ASSERT_TRUE(in.is_open());
  bool active = false;
  ASSERT_EQ(in.read_level(active), Status::kOk);
  EXPECT_TRUE(active);                        // pulled low = active
  ASSERT_TRUE(pull(in.line_offset(), true));  // logical falling: not selected
  GpioEdgeEvent ev;
  EXPECT_EQ(read_within(in, ev, 100), Status::kWouldBlock);
  ASSERT_EQ(in.read_level(active), Status::kOk);
  EXPECT_FALSE(active);
  ASSERT_TRUE(pull(in.line_offset(), false));  // logical rising
  ASSERT_EQ(read_within(in, ev), Status::kOk);
  EXPECT_EQ(ev.edge, Edge::kRising);
}

TEST_F(GpioKernel, ManyEdgesKeepMonotonicTimesAndDoNotAllocate) {
  GpiodTriggerInput in = open_quiet_trigger({EdgeSelect::kBoth, false});
  ASSERT_TRUE(in.is_open());
  std::uint64_t last_us = 0;
  std::size_t allocations = 0;
  for (int i = 0; i < 20; ++i) {
    ASSERT_TRUE(pull(in.line_offset(), i % 2 == 0));
    GpioEdgeEvent ev;
    const std::size_t before = test::allocation_count();
    const Status s = read_within(in, ev);
    allocations += test::allocation_count() - before;
    ASSERT_EQ(s, Status::kOk) << "edge " << i;
    EXPECT_EQ(ev.edge, i % 2 == 0 ? Edge::kRising : Edge::kFalling);
    EXPECT_GE(ev.t_us, last_us);
    last_us = ev.t_us;
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(in.counters().dropped, 0u);
}

TEST_F(GpioKernel, OneLineStatusShowsBusyOnly) {
  GpiodStatusOptions o;
  o.chip_label = chip_label();
  o.busy_line = status_line();
  OpenError why;
  Result<GpiodStatusOutput> r = GpiodStatusOutput::open(o, &why);
  ASSERT_EQ(r.status(), Status::kOk) << why.c_str();
  GpiodStatusOutput& out = r.value();
  EXPECT_FALSE(out.has_ready_line());
  const unsigned busy = out.busy_offset();
  EXPECT_EQ(sim_value(busy), '0');  // idle after open
  const struct {
    StatusLevel level;
    char busy;
  } steps[] = {{StatusLevel::kBusy, '1'},
               {StatusLevel::kReady, '0'},
               {StatusLevel::kBusy, '1'},
               {StatusLevel::kFault, '0'},
               {StatusLevel::kIdle, '0'}};
  for (const auto& step : steps) {
    const std::size_t before = test::allocation_count();
    ASSERT_EQ(out.set(step.level), Status::kOk) << out.last_error();
    EXPECT_EQ(test::allocation_count(), before);
    EXPECT_EQ(sim_value(busy), step.busy) << to_string(step.level);
  }
}

TEST_F(GpioKernel, ActiveLowStatusIsInverted) {
  GpiodStatusOptions o;
  o.chip_label = chip_label();
  o.busy_line = status_line();
  o.active_low = true;
  Result<GpiodStatusOutput> r = GpiodStatusOutput::open(o);
  ASSERT_EQ(r.status(), Status::kOk);
  EXPECT_EQ(sim_value(r->busy_offset()), '1');  // idle = inactive = electrically high
  ASSERT_EQ(r->set(StatusLevel::kBusy), Status::kOk);
  EXPECT_EQ(sim_value(r->busy_offset()), '0');
}

TEST_F(GpioKernel, TwoLineStatusFollowsTheTable) {
  if (ready_line() == nullptr) {
    GTEST_SKIP() << "LEVELSCAN_TEST_GPIO_READY_LINE is not set: two-line status not tested";
  }
  GpiodStatusOptions o;
  o.chip_label = chip_label();
  o.busy_line = status_line();
  o.ready_line = ready_line();
  OpenError why;
  Result<GpiodStatusOutput> r = GpiodStatusOutput::open(o, &why);
  ASSERT_EQ(r.status(), Status::kOk) << why.c_str();
  GpiodStatusOutput& out = r.value();
  ASSERT_TRUE(out.has_ready_line());
  const struct {
    StatusLevel level;
    char busy, ready;
  } steps[] = {{StatusLevel::kIdle, '0', '0'},
               {StatusLevel::kBusy, '1', '0'},
               {StatusLevel::kReady, '0', '1'},
               {StatusLevel::kFault, '1', '1'},
               {StatusLevel::kIdle, '0', '0'}};
  for (const auto& step : steps) {
    ASSERT_EQ(out.set(step.level), Status::kOk) << out.last_error();
    EXPECT_EQ(sim_value(out.busy_offset()), step.busy) << to_string(step.level);
    EXPECT_EQ(sim_value(out.ready_offset()), step.ready) << to_string(step.level);
  }
  EXPECT_EQ(out.counters().changes, 4u);
}

TEST_F(GpioKernel, WrongNamesAndBusyLinesFailCleanly) {
  OpenError why;
  GpiodTriggerOptions t;
  t.chip_label = chip_label();
  t.line_name = "levelscan-no-such-line";
  EXPECT_EQ(GpiodTriggerInput::open(t, &why).status(), Status::kNotFound) << why.c_str();
  EXPECT_NE(std::strstr(why.c_str(), "levelscan-no-such-line"), nullptr) << why.c_str();
  t.chip_label = "levelscan-no-such-chip";
  t.line_name = trigger_line();
  EXPECT_EQ(GpiodTriggerInput::open(t, &why).status(), Status::kNotFound) << why.c_str();

  GpiodTriggerInput held = open_trigger({EdgeSelect::kBoth, false});
  ASSERT_TRUE(held.is_open());
  t.chip_label = chip_label();
  EXPECT_EQ(GpiodTriggerInput::open(t, &why).status(), Status::kUnavailable);
  EXPECT_NE(std::strstr(why.c_str(), "in use"), nullptr) << why.c_str();
  GpiodStatusOptions s;
  s.chip_label = chip_label();
  s.busy_line = trigger_line();  // held as an input above
  EXPECT_EQ(GpiodStatusOutput::open(s, &why).status(), Status::kUnavailable) << why.c_str();
}

TEST_F(GpioKernel, ReleasedLinesCanBeRequestedAgain) {
  {
    GpiodTriggerInput first = open_trigger({EdgeSelect::kBoth, false});
    ASSERT_TRUE(first.is_open());
    GpiodTriggerInput moved(std::move(first));  // ownership moves, the line stays held once
    EXPECT_TRUE(moved.is_open());
    EXPECT_FALSE(
        first.is_open());  // NOLINT(bugprone-use-after-move): checking the moved-from state
  }
  GpiodTriggerInput again = open_trigger({EdgeSelect::kBoth, false});
  EXPECT_TRUE(again.is_open());
}

}  // namespace
}  // namespace levelscan::gpio
