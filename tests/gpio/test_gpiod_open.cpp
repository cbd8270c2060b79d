// The libgpiod backend where the hardware is missing: clear error values, never a crash.
#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>

#include "levelscan/gpio/gpiod.hpp"

namespace levelscan::gpio {
namespace {

TEST(GpiodOpen, MissingChipLabelIsNotFound) {
  OpenError why;
  GpiodTriggerOptions t;
  t.chip_label = "levelscan-no-such-chip";
  t.line_name = "trigger";
  Result<GpiodTriggerInput> in = GpiodTriggerInput::open(t, &why);
  ASSERT_EQ(in.status(), Status::kNotFound) << why.c_str();
  EXPECT_EQ(why.sys_errno, ENOENT);
  EXPECT_NE(std::strstr(why.c_str(), "levelscan-no-such-chip"), nullptr) << why.c_str();
  EXPECT_FALSE(in.value().is_open());

  GpiodStatusOptions s;
  s.chip_label = "levelscan-no-such-chip";
  s.busy_line = "busy";
  s.ready_line = "ready";
  Result<GpiodStatusOutput> out = GpiodStatusOutput::open(s, &why);
  ASSERT_EQ(out.status(), Status::kNotFound) << why.c_str();
  EXPECT_NE(std::strstr(why.c_str(), "no GPIO chip"), nullptr) << why.c_str();
}

TEST(GpiodOpen, MissingNamesAreInvalidArgument) {
  OpenError why;
  GpiodTriggerOptions t;
  EXPECT_EQ(GpiodTriggerInput::open(t, &why).status(), Status::kInvalidArgument);
  EXPECT_STRNE(why.c_str(), "");
  t.chip_label = "chip";
  EXPECT_EQ(GpiodTriggerInput::open(t, &why).status(), Status::kInvalidArgument);
  EXPECT_NE(std::strstr(why.c_str(), "trigger"), nullptr) << why.c_str();
  t.line_name = "";
  EXPECT_EQ(GpiodTriggerInput::open(t).status(), Status::kInvalidArgument);
  GpiodStatusOptions s;
  s.chip_label = "chip";
  EXPECT_EQ(GpiodStatusOutput::open(s, &why).status(), Status::kInvalidArgument);
  s.busy_line = "busy";
  s.ready_line = "";
  EXPECT_EQ(GpiodStatusOutput::open(s, &why).status(), Status::kInvalidArgument);
  s.ready_line = "busy";
  EXPECT_EQ(GpiodStatusOutput::open(s, &why).status(), Status::kInvalidArgument);
  EXPECT_NE(std::strstr(why.c_str(), "same line"), nullptr) << why.c_str();
}

TEST(GpiodOpen, ClosedObjectsFailEveryCallAsUnavailable) {
  GpiodTriggerInput in;
  TriggerInput& trigger = in;
  GpioEdgeEvent ev;
  bool level = false;
  EXPECT_EQ(trigger.read_event(ev), Status::kUnavailable);
  EXPECT_EQ(trigger.read_level(level), Status::kUnavailable);
  EXPECT_EQ(trigger.poll_fd(), -1);
  EXPECT_EQ(trigger.counters().read_errors, 2u);
  GpiodStatusOutput out;
  StatusOutput& status = out;
  EXPECT_EQ(status.set(StatusLevel::kBusy), Status::kUnavailable);
  EXPECT_EQ(status.level(), StatusLevel::kIdle);
  GpiodTriggerInput moved(std::move(in));
  EXPECT_FALSE(moved.is_open());
  EXPECT_TRUE(gpiod_api_version() == 1 || gpiod_api_version() == 2);
}

TEST(MapEventTime, AgeOntoInjectedClockMonotonic) {
  EXPECT_EQ(map_event_time_us(1'000'000, 1'500'000, 10'000, 0), 9'500u);
  EXPECT_EQ(map_event_time_us(1'000'000, 1'000'000, 10'000, 0), 10'000u);
  EXPECT_EQ(map_event_time_us(2'000'000, 1'000'000, 10'000, 0), 10'000u);     // future: age 0
  EXPECT_EQ(map_event_time_us(1'000'000, 1'500'000, 10'000, 9'800), 9'800u);  // never backwards
  EXPECT_EQ(map_event_time_us(0, 50'000'000, 100, 0), 0u);  // older than the clock's epoch
}

}  // namespace
}  // namespace levelscan::gpio
