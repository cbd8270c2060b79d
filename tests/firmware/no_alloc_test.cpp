// Proves the firmware loop allocates nothing once running: every allocation function of this
// binary is replaced by a counting one, and whole scans (good, broken, timed out, FD and
// classic), heartbeats, trigger edges, a stalled TX queue and the last heartbeat through the App
// on the fakes must count zero.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "levelscan/can/can_error.hpp"
#include "levelscan/firmware/throughput.hpp"
#include "support/rig.hpp"
#include "support/scan_frames.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void __libc_free(void*);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  note();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) { __libc_free(p); }
void* operator new(std::size_t n) {
  note();
  void* p = __libc_malloc(n ? n : 1);
  if (!p) std::abort();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return __libc_malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

namespace levelscan::fwtest {
namespace {

TEST(NoAllocation, CountingWorks) {
  g_allocations = 0;
  g_counting = true;
  auto* v = new std::vector<int>(10);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);  // the counter can fail
}

TEST(NoAllocation, WholeScansThroughTheLoopAllocateNothing) {
  firmware::FirmwareConfig cfg;
  cfg.heartbeat_period_us = 50'000;
  cfg.capacities.max_points = 64 * 1024;
  Rig rig(cfg, /*with_trigger=*/true);
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  // Everything the test feeds is made before counting starts.
  std::vector<std::vector<can::TimedCanFrame>> scans;
  std::uint64_t t = 2'000'000;
  for (int i = 0; i < 8; ++i) {
    const std::vector<float> pts = scene_points(60 + static_cast<std::uint64_t>(i), i % 4, 0.035);
    scans.push_back(encode_scan(pc, static_cast<std::uint16_t>(i), pts, i % 2 == 1, t, 60).frames);
    t = scans.back().back().t_us + 20'000;
  }
  scans[2][300].frame.data[4] ^= 0x40;                  // CRC mismatch
  scans[3].erase(scans[3].begin() + 200);               // index gap
  scans[5].resize(scans[5].size() / 2);                 // times out
  scans[6].insert(scans[6].begin() + 40, {can::make_error_frame(can::err::kBusOff), scans[6][40].t_us});
  rig.sent.reserve(1u << 18);
  std::vector<can::TimedCanFrame> again = scans[0];  // fed once more at the end, later in time
  for (can::TimedCanFrame& f : again) f.t_us += 10'000'000;

  g_allocations = 0;
  g_counting = true;
  for (std::size_t i = 0; i < scans.size(); ++i) {
    rig.trigger.set_physical_level(i % 2 == 0);  // a rising edge before every other scan
    if (i == 7) rig.bus->set_tx_space(0);         // the last results wait for the bus
    rig.feed(scans[i]);
    if (i == 5) rig.idle_us(400'000, 5'000);
  }
  rig.bus->set_tx_space(can::FakeCanBus::kUnlimited);
  rig.idle_us(200'000, 5'000);
  const Status finished = rig.app->finish();
  rig.collect();
  const firmware::FeedReport fed = firmware::feed_frames(*rig.app, again);
  g_counting = false;

  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(finished, Status::kOk);
  // And it did the work: published some, dropped the broken ones, ignored the unarmed ones.
  const firmware::FirmwareCounters& c = rig.app->counters();
  EXPECT_GE(c.scans_published, 2u);
  EXPECT_GE(rig.app->assembler_counters().scans_dropped, 2u);
  EXPECT_GT(c.heartbeats, 5u);
  EXPECT_GT(c.tx_would_block, 0u);
  EXPECT_EQ(fed.scans_completed, 1u);
  EXPECT_GT(rig.sent.size(), 50u);
}

}  // namespace
}  // namespace levelscan::fwtest
