// Proves the firmware loop allocates nothing once running: every allocation function of this
// binary is replaced by a counting one (tests/support/alloc_counter), and whole scans (good,
// broken, timed out, FD and classic), heartbeats, trigger edges, a stalled TX queue and the last
// heartbeat through the App on the fakes must count zero.
#include <gtest/gtest.h>

#include <vector>

#include "alloc_counter.hpp"
#include "levelscan/can/can_error.hpp"
#include "levelscan/firmware/throughput.hpp"
#include "support/rig.hpp"
#include "support/scan_frames.hpp"

namespace levelscan::fwtest {
namespace {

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

  const std::size_t before = test::allocation_count();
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
  const std::size_t allocations = test::allocation_count() - before;

  EXPECT_EQ(allocations, 0u);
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
