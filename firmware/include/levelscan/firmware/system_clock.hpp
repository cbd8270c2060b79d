#pragma once
/// The Linux clocks behind bus::Clock: CLOCK_MONOTONIC for the poll loop (and the SocketCAN and
/// libgpiod backends' default time base), CLOCK_REALTIME for candump log timestamps.
#include <cstdint>

#include "levelscan/bus/clock.hpp"

namespace levelscan::firmware {

/// CLOCK_MONOTONIC in microseconds: the same time base timerfd and the drivers use.
class MonotonicClock final : public bus::Clock {
 private:
  std::uint64_t do_now_us() const override;
};

/// Wall-clock microseconds since the epoch (what candump writes in its logs).
std::uint64_t realtime_now_us();

}  // namespace levelscan::firmware
