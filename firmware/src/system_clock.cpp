#include "levelscan/firmware/system_clock.hpp"

#include <time.h>

namespace levelscan::firmware {
namespace {

std::uint64_t read_us(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec) / 1000u;
}

}  // namespace

std::uint64_t MonotonicClock::do_now_us() const { return read_us(CLOCK_MONOTONIC); }

std::uint64_t realtime_now_us() { return read_us(CLOCK_REALTIME); }

}  // namespace levelscan::firmware
