#pragma once
// The firmware on fakes: a ManualClock, a FakeCanBus, fake trigger and status, and the App; feed
// frames in at their recorded times, let time pass, collect what was sent.
#include <algorithm>
#include <memory>
#include <vector>

#include "levelscan/can/fake_can_bus.hpp"
#include "levelscan/firmware/app.hpp"
#include "levelscan/gpio/fake_gpio.hpp"

namespace levelscan::fwtest {

struct Rig {
  static constexpr std::size_t kRx = 2048, kTx = 8192;

  explicit Rig(firmware::FirmwareConfig cfg = {}, bool with_trigger = false,
               bool with_status = true, gpio::TriggerConfig trigger_cfg = {gpio::EdgeSelect::kRising, false})
      : clock(1'000'000),
        bus(std::make_unique<can::FixedFakeCanBus<kRx, kTx>>(clock, true)),
        trigger(clock, trigger_cfg),
        status(clock) {
    sent.reserve(1u << 16);
    app = std::make_unique<firmware::App>(cfg, *bus, clock, with_trigger ? &trigger : nullptr,
                                          with_status ? &status : nullptr);
  }

  Status start() {
    const Status s = app->start();
    collect();
    return s;
  }

  /// Moves every frame the fake captured into `sent`.
  void collect() {
    can::TimedCanFrame f;
    while (bus->pop_tx(f) == Status::kOk) sent.push_back(f);
  }

  /// Steps until the App has nothing left to receive, then collects.
  void run() {
    for (int i = 0; i < 100000; ++i) {
      const firmware::StepReport r = app->step();
      collect();
      if (!r.more_rx && bus->rx_pending() == 0) break;
    }
  }

  /// Each frame arrives at its time (the clock moves there, never back); the App runs every
  /// `batch` frames and at the end.
  void feed(const std::vector<can::TimedCanFrame>& frames, std::size_t batch = 64) {
    std::size_t n = 0;
    for (const can::TimedCanFrame& f : frames) {
      if (f.t_us > clock.now_us()) clock.set_us(f.t_us);
      (void)bus->inject(f.frame);
      if (++n % batch == 0) run();
    }
    run();
  }

  /// Time passes with no frames; the App runs at every ms in between (its timer would fire).
  void idle_us(std::uint64_t dt_us, std::uint64_t tick_us = 1000) {
    const std::uint64_t end = clock.now_us() + dt_us;
    while (clock.now_us() < end) {
      clock.set_us(std::min(end, clock.now_us() + tick_us));
      run();
    }
  }

  bus::ManualClock clock;
  std::unique_ptr<can::FixedFakeCanBus<kRx, kTx>> bus;
  gpio::FakeTriggerInput trigger;
  gpio::FakeStatusOutput status;
  std::unique_ptr<firmware::App> app;
  std::vector<can::TimedCanFrame> sent;
};

}  // namespace levelscan::fwtest
