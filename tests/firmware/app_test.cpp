// The firmware loop on fakes (FakeCanBus, fake trigger and status, ManualClock): good scans give
// exactly the direct analysis; every malformed case is dropped whole, counted, reported on the
// bus, and the next good scan is right; trigger and status lines over time; a stalled or dead bus.
#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "levelscan/can/can_error.hpp"
#include "levelscan/firmware/app.hpp"
#include "levelscan/firmware/throughput.hpp"
#include "levelscan/protocol/codec.hpp"
#include "support/rig.hpp"
#include "support/scan_frames.hpp"

namespace levelscan::fwtest {
namespace {

using firmware::FirmwareConfig;
using gpio::StatusLevel;
using protocol::DropReason;

constexpr double kSpacing = 0.035;  // small scans (a few thousand points): fast tests

/// Generated scenes, made once per test binary.
const std::vector<float>& scene(int door, std::uint64_t seed = 11) {
  static std::map<std::pair<int, std::uint64_t>, std::vector<float>> cache;
  auto it = cache.find({door, seed});
  if (it == cache.end()) it = cache.emplace(std::make_pair(door, seed), scene_points(seed, door, kSpacing)).first;
  return it->second;
}

const Reference& reference(int door, std::uint64_t seed = 11) {
  static std::map<std::pair<int, std::uint64_t>, Reference> cache;
  auto it = cache.find({door, seed});
  if (it == cache.end()) it = cache.emplace(std::make_pair(door, seed), reference_analysis(scene(door, seed))).first;
  return it->second;
}

std::vector<can::TimedCanFrame> frames_of(const protocol::ProtocolConfig& cfg, std::uint16_t seq,
                                          int door, bool fd, std::uint64_t t0_us) {
  return encode_scan(cfg, seq, scene(door), fd, t0_us, fd ? 40 : 130).frames;
}

std::vector<StatusLevel> levels(const gpio::FakeStatusOutput& s) {
  std::vector<StatusLevel> v;
  for (std::size_t i = 0; i < s.history_size(); ++i) v.push_back(s.history(i).level);
  return v;
}

TEST(Scenes, AreRealScansWithWallAndDoor) {
  for (int door = 0; door < 4; ++door) {
    EXPECT_GT(scene(door).size() / 3, 2000u) << door;
    EXPECT_EQ(reference(door).status, Status::kOk);
    EXPECT_TRUE(reference(door).result.wall.found) << door;
  }
  // Recessed leaf and opening are found at this spacing; a flush leaf's 3 cm frame gap is finer
  // than the 3.5 cm sampling, so it is not (the firmware must still carry exactly that).
  EXPECT_EQ(reference(0).result.door.kind, DoorKind::kNone);
  EXPECT_EQ(reference(1).result.door.kind, DoorKind::kLeaf);
  EXPECT_EQ(reference(3).result.door.kind, DoorKind::kOpening);
}

TEST(App, GoodScansCarryExactlyTheDirectAnalysis) {
  for (const bool fd : {false, true}) {
    Rig rig;
    ASSERT_EQ(rig.start(), Status::kOk);
    std::uint64_t t = rig.clock.now_us() + 1000;
    for (std::uint16_t seq = 0; seq < 4; ++seq) {
      const auto frames = frames_of(rig.app->config().protocol, seq, seq, fd, t);
      rig.feed(frames);
      t = frames.back().t_us + 50'000;
    }
    const Outputs out = decode_outputs(rig.app->config().protocol, rig.sent);
    EXPECT_EQ(out.undecodable, 0u);
    EXPECT_EQ(out.out_of_order, 0u);
    ASSERT_EQ(out.scans.size(), 4u);
    for (std::uint16_t seq = 0; seq < 4; ++seq) {
      const ScanOutcome* o = out.published(seq);
      ASSERT_NE(o, nullptr) << seq;
      EXPECT_EQ(compare(*o, reference(seq)), "") << "fd " << fd << " scan " << seq;
      EXPECT_EQ(o->details.size(), o->rows.size());
      EXPECT_EQ(o->extents.size(), o->rows.size());
    }
    EXPECT_EQ(rig.app->counters().scans_published, 4u);
    EXPECT_EQ(rig.app->assembler_counters().scans_completed, 4u);
    EXPECT_EQ(rig.app->counters().points_analysed,
              (scene(0).size() + scene(1).size() + scene(2).size() + scene(3).size()) / 3);
    // Per scan: busy from its start, ready once its results are out.
    const std::vector<StatusLevel> want = {StatusLevel::kIdle, StatusLevel::kBusy,
                                           StatusLevel::kReady, StatusLevel::kBusy,
                                           StatusLevel::kReady, StatusLevel::kBusy,
                                           StatusLevel::kReady, StatusLevel::kBusy,
                                           StatusLevel::kReady};
    EXPECT_EQ(levels(rig.status), want);
    EXPECT_EQ(rig.status.lines().ready, true);
    EXPECT_EQ(rig.status.lines().busy, false);
  }
}

TEST(App, ResultFramesFollowTheScanEndWithinTheSameStep) {
  FirmwareConfig cfg;
  cfg.heartbeat_period_us = 0;
  Rig rig(cfg);
  ASSERT_EQ(rig.start(), Status::kOk);
  const auto frames = frames_of(rig.app->config().protocol, 7, 2, false, 2'000'000);
  std::vector<can::TimedCanFrame> head(frames.begin(), frames.end() - 1);
  rig.feed(head);
  EXPECT_TRUE(rig.sent.empty());
  EXPECT_EQ(rig.app->node_state(), protocol::NodeState::kReceiving);
  EXPECT_EQ(rig.app->status_level(), StatusLevel::kBusy);
  rig.feed({frames.back()});
  const Outputs out = decode_outputs(rig.app->config().protocol, rig.sent);
  ASSERT_EQ(out.scans.size(), 1u);
  EXPECT_EQ(compare(out.scans[0], reference(2)), "");
  // All sent at the ScanEnd's time: the firmware never waits for a timer to answer.
  for (const auto& f : rig.sent) EXPECT_EQ(f.t_us, frames.back().t_us);
  EXPECT_EQ(rig.app->node_state(), protocol::NodeState::kIdle);
}

/// One broken scan, then a good one: the broken one must be reported with `reason`, the good one
/// must be exactly right, and the counters must say so.
struct BrokenCase {
  const char* name;
  DropReason reason;
  // Turns a good scan's frames into the broken stream (may append frames of its own).
  void (*breaker)(std::vector<can::TimedCanFrame>& frames, const protocol::ProtocolConfig& cfg);
  bool needs_idle = false;  // the drop shows only when time passes (timeout)
};

void drop_one_point(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig&) {
  f.erase(f.begin() + 100);
}
void duplicate_one_point(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig&) {
  f.insert(f.begin() + 100, f[100]);
}
void swap_two_points(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig&) {
  std::swap(f[100].frame, f[101].frame);
}
void bad_crc(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig&) {
  f[200].frame.data[2] = static_cast<std::uint8_t>(f[200].frame.data[2] ^ 0x01);
}
void restart_mid_scan(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig& cfg) {
  // The rangefinder starts the next scan (seq 99) half way: this one is dropped [kRestart]; the
  // new one never finishes either (it is cut by the good scan's ScanStart after it: kRestart).
  protocol::ScanStart s;
  s.scan_seq = 99;
  s.point_count = 10;
  const std::size_t half = f.size() / 2;
  f.resize(half);
  f.push_back(can::TimedCanFrame{protocol::encode_scan_start(cfg, s), f.back().t_us + 100});
}
void wrong_length(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig&) {
  f[150].frame.len = 7;
}
void count_mismatch(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig& cfg) {
  protocol::ScanEnd e = *protocol::decode_scan_end(f.back().frame);
  e.point_count += 1;
  f.back().frame = protocol::encode_scan_end(cfg, e);
}
void seq_mismatch(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig& cfg) {
  protocol::ScanEnd e = *protocol::decode_scan_end(f.back().frame);
  e.scan_seq_lo = static_cast<std::uint8_t>(e.scan_seq_lo + 1);
  f.back().frame = protocol::encode_scan_end(cfg, e);
}
void unsupported(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig& cfg) {
  protocol::ScanStart s = *protocol::decode_scan_start(f.front().frame);
  s.protocol_version = 9;
  f.front().frame = protocol::encode_scan_start(cfg, s);
}
void over_capacity(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig& cfg) {
  protocol::ScanStart s = *protocol::decode_scan_start(f.front().frame);
  s.point_count = protocol::kMaxPointCount;
  f.front().frame = protocol::encode_scan_start(cfg, s);
}
void stops_half_way(std::vector<can::TimedCanFrame>& f, const protocol::ProtocolConfig&) {
  f.resize(f.size() / 2);
}

class BrokenScan : public ::testing::TestWithParam<BrokenCase> {};

TEST_P(BrokenScan, IsDroppedCountedReportedAndTheNextGoodScanIsRight) {
  const BrokenCase& c = GetParam();
  FirmwareConfig cfg;
  cfg.capacities.max_points = 64 * 1024;
  cfg.heartbeat_period_us = 0;
  Rig rig(cfg);
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  std::vector<can::TimedCanFrame> broken = frames_of(pc, 5, 2, false, 2'000'000);
  c.breaker(broken, pc);
  rig.feed(broken);
  if (c.needs_idle) {
    EXPECT_EQ(rig.app->next_deadline_us(), broken.back().t_us + cfg.scan_timeout_us + 1);
    rig.idle_us(cfg.scan_timeout_us + 10'000);
  }
  const auto good = frames_of(pc, 6, 3, false, rig.clock.now_us() + 10'000);
  rig.feed(good);
  ASSERT_EQ(rig.app->finish(), Status::kOk);
  rig.collect();

  const Outputs out = decode_outputs(pc, rig.sent);
  EXPECT_EQ(out.undecodable, 0u);
  ASSERT_GE(out.scans.size(), 2u);
  EXPECT_TRUE(out.scans[0].dropped) << c.name;
  EXPECT_EQ(out.scans[0].reason, c.reason) << c.name;
  EXPECT_EQ(out.scans[0].summary.scan_status, Status::kDataLoss);
  EXPECT_EQ(out.scans[0].seq, 5) << c.name;
  EXPECT_EQ(out.published(5), nullptr) << "a broken scan must never be published";
  const ScanOutcome* next = out.published(6);
  ASSERT_NE(next, nullptr) << c.name;
  EXPECT_EQ(compare(*next, reference(3)), "") << c.name;
  const std::uint32_t drops = out.dropped_count();
  EXPECT_EQ(rig.app->assembler_counters().scans_dropped, drops);
  EXPECT_EQ(rig.app->assembler_counters().dropped(c.reason), c.reason == DropReason::kRestart ? 2u : 1u);
  EXPECT_EQ(rig.app->counters().scans_reported_dropped, drops);
  // The last heartbeat tells the same.
  EXPECT_EQ(out.last_heartbeat.scans_dropped, drops);
  EXPECT_EQ(out.last_heartbeat.scans_completed, 1u);
  const protocol::HeartbeatCounters hb = rig.app->heartbeat_counters();
  EXPECT_EQ(out.last_heartbeat.crc_mismatch, hb.crc_mismatch);
  EXPECT_EQ(out.last_heartbeat.drop_index_gap, hb.drop_index_gap);
  EXPECT_EQ(out.last_heartbeat.drop_timeout, hb.drop_timeout);
  EXPECT_EQ(out.last_heartbeat.drop_malformed, hb.drop_malformed);
  // Status: busy, fault (the broken scan), busy, ready (the good one).
  const std::vector<StatusLevel> l = levels(rig.status);
  ASSERT_GE(l.size(), 3u);
  EXPECT_NE(std::find(l.begin(), l.end(), StatusLevel::kFault), l.end()) << c.name;
  EXPECT_EQ(l.back(), StatusLevel::kReady) << c.name;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BrokenScan,
    ::testing::Values(BrokenCase{"gap", DropReason::kIndexGap, drop_one_point},
                      BrokenCase{"repeat", DropReason::kIndexRepeat, duplicate_one_point},
                      BrokenCase{"reorder", DropReason::kIndexGap, swap_two_points},
                      BrokenCase{"crc", DropReason::kCrcMismatch, bad_crc},
                      BrokenCase{"restart", DropReason::kRestart, restart_mid_scan},
                      BrokenCase{"length", DropReason::kMalformedFrame, wrong_length},
                      BrokenCase{"count", DropReason::kCountMismatch, count_mismatch},
                      BrokenCase{"seq", DropReason::kSeqMismatch, seq_mismatch},
                      BrokenCase{"version", DropReason::kUnsupported, unsupported},
                      BrokenCase{"capacity", DropReason::kOverCapacity, over_capacity},
                      BrokenCase{"timeout", DropReason::kTimeout, stops_half_way, true}),
    [](const ::testing::TestParamInfo<BrokenCase>& i) { return std::string(i.param.name); });

TEST(App, GarbageBetweenAndDuringScansIsCountedAndHarmless) {
  Rig rig;
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  std::vector<can::TimedCanFrame> frames;
  std::uint32_t rng = 12345;
  const auto next = [&rng]() { return rng = rng * 1664525u + 1013904223u; };
  std::uint64_t t = 2'000'000;
  // Garbage on our input ids outside a scan (stray or malformed), foreign ids, remote frames.
  for (int i = 0; i < 300; ++i) {
    bus::CanFrame f;
    const std::uint32_t r = next();
    f.id = (r & 1) ? 0x300u + ((r >> 1) & 3u) : (r >> 4) & 0x7FFu;
    f.len = static_cast<std::uint8_t>((r >> 16) % 9);
    for (std::uint8_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(next() >> 24);
    if (f.id == 0x300u) f.id = 0x302u;  // a ScanStart out of garbage would (rightly) start a scan
    frames.push_back({f, t += 100});
  }
  const auto good = frames_of(pc, 1, 1, false, t + 1000);
  frames.insert(frames.end(), good.begin(), good.end());
  // Error frames in the middle of a scan do not touch it.
  const auto good2 = frames_of(pc, 2, 2, false, frames.back().t_us + 1000);
  std::vector<can::TimedCanFrame> with_errors = good2;
  with_errors.insert(with_errors.begin() + 50,
                     {can::make_error_frame(can::err::kCrtl, can::err::kCrtlRxWarning), good2[50].t_us});
  with_errors.insert(with_errors.begin() + 500,
                     {can::make_error_frame(can::err::kProt), good2[500].t_us});
  frames.insert(frames.end(), with_errors.begin(), with_errors.end());
  rig.feed(frames);
  const Outputs out = decode_outputs(pc, rig.sent);
  ASSERT_NE(out.published(1), nullptr);
  ASSERT_NE(out.published(2), nullptr);
  EXPECT_EQ(compare(*out.published(1), reference(1)), "");
  EXPECT_EQ(compare(*out.published(2), reference(2)), "");
  EXPECT_EQ(out.dropped_count(), 0u);
  const protocol::AssemblerCounters& a = rig.app->assembler_counters();
  EXPECT_GT(a.frames_stray + a.frames_malformed, 0u);
  EXPECT_EQ(rig.bus->rx_filtered() > 0, true) << "foreign ids are filtered by the bus";
  EXPECT_EQ(rig.bus->counters().error_frames, 2u);
  EXPECT_TRUE(out.published(2)->summary.flags.bus_errors_seen);
  EXPECT_FALSE(out.published(1)->summary.flags.bus_errors_seen);
}

TEST(App, TriggerStartModeArmsForTheNextScanOnly) {
  Rig rig(FirmwareConfig{}, /*with_trigger=*/true);
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  // A scan before any edge: assembled, not published.
  auto a = frames_of(pc, 1, 2, true, 2'000'000);
  rig.feed(a);
  EXPECT_EQ(rig.app->counters().scans_ignored, 1u);
  EXPECT_EQ(decode_outputs(pc, rig.sent).scans.size(), 0u);
  // A scan that starts before the edge and ends after it: not the measurement asked for.
  auto b = frames_of(pc, 2, 2, true, rig.clock.now_us() + 10'000);
  std::vector<can::TimedCanFrame> b1(b.begin(), b.begin() + 10), b2(b.begin() + 10, b.end());
  rig.feed(b1);
  rig.clock.advance_us(100);
  rig.trigger.set_physical_level(true);  // rising edge: arm
  rig.run();
  EXPECT_TRUE(rig.app->armed());
  EXPECT_EQ(rig.app->status_level(), StatusLevel::kBusy);
  rig.feed(b2);
  EXPECT_EQ(rig.app->counters().scans_ignored, 2u);
  EXPECT_TRUE(rig.app->armed());
  // The next scan is published, once.
  auto c = frames_of(pc, 3, 3, true, rig.clock.now_us() + 10'000);
  rig.feed(c);
  EXPECT_FALSE(rig.app->armed());
  auto d = frames_of(pc, 4, 1, true, rig.clock.now_us() + 10'000);
  rig.feed(d);
  rig.trigger.set_physical_level(false);  // falling: not selected (rising only)
  rig.run();
  EXPECT_FALSE(rig.app->armed());
  const Outputs out = decode_outputs(pc, rig.sent);
  ASSERT_EQ(out.scans.size(), 1u);
  ASSERT_NE(out.published(3), nullptr);
  EXPECT_EQ(compare(*out.published(3), reference(3)), "");
  EXPECT_EQ(rig.app->counters().scans_ignored, 3u);
  EXPECT_EQ(rig.app->counters().trigger_edges, 1u);
  const std::vector<StatusLevel> want = {StatusLevel::kIdle, StatusLevel::kBusy, StatusLevel::kReady};
  EXPECT_EQ(levels(rig.status), want);
  // The line's levels over time: busy exactly from the edge to the results, ready after.
  ASSERT_EQ(rig.status.history_size(), 3u);
  EXPECT_LT(rig.status.history(1).t_us, c.front().t_us);
  EXPECT_EQ(rig.status.history(2).t_us, c.back().t_us);
  EXPECT_TRUE(rig.status.history(1).lines.busy);
  EXPECT_FALSE(rig.status.history(1).lines.ready);
  EXPECT_FALSE(rig.status.history(2).lines.busy);
  EXPECT_TRUE(rig.status.history(2).lines.ready);
}

TEST(App, TriggerBothEdgesArmEachTime) {
  FirmwareConfig cfg;
  Rig rig(cfg, true, true, gpio::TriggerConfig{gpio::EdgeSelect::kBoth, false});
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  rig.trigger.set_physical_level(true);
  rig.run();
  rig.feed(frames_of(pc, 1, 0, true, rig.clock.now_us() + 1000));
  rig.trigger.set_physical_level(false);
  rig.run();
  rig.feed(frames_of(pc, 2, 1, true, rig.clock.now_us() + 1000));
  const Outputs out = decode_outputs(pc, rig.sent);
  EXPECT_EQ(out.published_count(), 2u);
  EXPECT_EQ(rig.app->counters().trigger_edges, 2u);
}

TEST(App, TriggerCloseModePublishesTheLastScanBeforeTheEdge) {
  FirmwareConfig cfg;
  cfg.trigger_action = firmware::TriggerAction::kClose;
  Rig rig(cfg, true);
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  rig.trigger.set_physical_level(true);  // an edge with nothing analysed yet
  rig.run();
  EXPECT_EQ(rig.app->counters().trigger_idle_edges, 1u);
  rig.trigger.set_physical_level(false);
  rig.feed(frames_of(pc, 1, 1, true, rig.clock.now_us() + 1000));
  rig.feed(frames_of(pc, 2, 2, true, rig.clock.now_us() + 1000));
  EXPECT_EQ(decode_outputs(pc, rig.sent).scans.size(), 0u) << "nothing before the edge";
  EXPECT_EQ(rig.app->counters().scans_superseded, 1u);
  rig.clock.advance_us(5000);
  rig.trigger.set_physical_level(true);
  rig.run();
  const Outputs out = decode_outputs(pc, rig.sent);
  ASSERT_EQ(out.scans.size(), 1u);
  ASSERT_NE(out.published(2), nullptr);
  EXPECT_EQ(compare(*out.published(2), reference(2)), "");
  EXPECT_EQ(rig.status.lines().ready, true);
  const std::vector<StatusLevel> want = {StatusLevel::kIdle,  StatusLevel::kBusy,
                                         StatusLevel::kIdle,  StatusLevel::kBusy,
                                         StatusLevel::kIdle,  StatusLevel::kReady};
  EXPECT_EQ(levels(rig.status), want);
  // A second edge: nothing new to publish.
  rig.trigger.set_physical_level(false);
  rig.trigger.set_physical_level(true);
  rig.run();
  EXPECT_EQ(decode_outputs(pc, rig.sent).scans.size(), 1u);
  EXPECT_EQ(rig.app->counters().trigger_idle_edges, 2u);
}

TEST(App, AFullTxQueueDefersResultsAndLosesNone) {
  Rig rig;
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  rig.bus->set_tx_space(0);
  rig.sent.clear();  // the boot heartbeat
  rig.feed(frames_of(pc, 1, 3, false, 2'000'000));
  EXPECT_TRUE(rig.sent.empty());
  EXPECT_TRUE(rig.app->wants_pollout());
  EXPECT_GT(rig.app->tx_pending(), 4u);
  EXPECT_EQ(rig.app->status_level(), StatusLevel::kBusy) << "ready only once the results are out";
  rig.clock.advance_us(3000);
  rig.bus->set_tx_space(can::FakeCanBus::kUnlimited);
  rig.run();
  EXPECT_FALSE(rig.app->wants_pollout());
  EXPECT_EQ(rig.app->status_level(), StatusLevel::kReady);
  const Outputs out = decode_outputs(pc, rig.sent);
  ASSERT_NE(out.published(1), nullptr);
  EXPECT_EQ(compare(*out.published(1), reference(3)), "");
  EXPECT_EQ(rig.app->counters().tx_dropped, 0u);
  EXPECT_GT(rig.app->counters().tx_would_block, 0u);
  EXPECT_EQ(rig.app->counters().last_latency_us, 3000u) << "latency measured to the last frame";
}

TEST(App, ResultsPilingUpOnAStalledBusAreTruncatedAndCountedNotStalled) {
  FirmwareConfig cfg;
  cfg.max_published_planes = 8;
  cfg.heartbeat_period_us = 0;
  Rig rig(cfg);
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  rig.bus->set_tx_space(0);
  for (std::uint16_t s = 1; s <= 4; ++s) rig.feed(frames_of(pc, s, 2, true, rig.clock.now_us() + 1000));
  EXPECT_EQ(rig.app->assembler_counters().scans_completed, 4u) << "reception never stalls";
  rig.bus->set_tx_space(can::FakeCanBus::kUnlimited);
  rig.run();
  const Outputs out = decode_outputs(pc, rig.sent);
  EXPECT_EQ(out.undecodable, 0u);
  EXPECT_GE(out.scans.size(), 1u);
  const firmware::FirmwareCounters& c = rig.app->counters();
  EXPECT_GT(c.tx_dropped + c.planes_truncated, 0u);
  for (const ScanOutcome& o : out.scans) {
    EXPECT_FALSE(o.dropped);
    if (o.rows.size() < o.summary.plane_count) {
      EXPECT_TRUE(o.summary.flags.planes_truncated);
    }
  }
}

TEST(App, LinkDownIsCountedAndSurvived) {
  Rig rig;
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  const auto frames = frames_of(pc, 1, 0, false, 2'000'000);
  std::vector<can::TimedCanFrame> head(frames.begin(), frames.end() - 1);
  rig.feed(head);
  rig.bus->set_link_up(false);
  rig.feed({frames.back()});  // lost while down
  rig.run();
  EXPECT_GT(rig.app->counters().rx_errors, 0u);
  rig.bus->set_link_up(true);
  rig.idle_us(300'000);  // the scan times out
  rig.feed(frames_of(pc, 2, 0, false, rig.clock.now_us() + 1000));
  const Outputs out = decode_outputs(pc, rig.sent);
  ASSERT_NE(out.published(2), nullptr);
  EXPECT_EQ(compare(*out.published(2), reference(0)), "");
  ASSERT_FALSE(out.scans.empty());
  EXPECT_TRUE(out.scans[0].dropped);
  EXPECT_EQ(out.scans[0].reason, DropReason::kTimeout);
}

TEST(App, SendsFailingWhileTheLinkIsDownAreDroppedAndCounted) {
  Rig rig;
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  const auto frames = frames_of(pc, 1, 0, false, 2'000'000);
  std::vector<can::TimedCanFrame> head(frames.begin(), frames.end() - 1);
  rig.feed(head);
  // The ScanEnd is received, then the link goes down before the results go out.
  (void)rig.bus->inject(frames.back().frame);
  rig.app->handle_frame(frames.back().frame, frames.back().t_us);
  rig.bus->set_link_up(false);
  rig.run();
  EXPECT_GT(rig.app->counters().tx_dropped, 4u);
  EXPECT_EQ(rig.app->tx_pending(), 0u) << "never retried forever";
}

TEST(App, HeartbeatsRunOnTheClockWithEveryPage) {
  FirmwareConfig cfg;
  cfg.heartbeat_period_us = 100'000;
  Rig rig(cfg);
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  ASSERT_EQ(rig.sent.size(), 6u) << "a boot heartbeat at start";
  EXPECT_EQ(protocol::decode_heartbeat(rig.sent[0].frame)->state, protocol::NodeState::kBoot);
  EXPECT_EQ(rig.app->next_deadline_us(), rig.clock.now_us() + 100'000);
  rig.idle_us(1'000'000);
  const Outputs out = decode_outputs(pc, rig.sent);
  EXPECT_EQ(out.heartbeat_frames, 66u);
  EXPECT_EQ(out.last_state, protocol::NodeState::kIdle);
  for (std::size_t i = 0; i < rig.sent.size(); ++i) {
    const auto hb = protocol::decode_heartbeat(rig.sent[i].frame);
    ASSERT_TRUE(hb.ok());
    EXPECT_EQ(hb->page, i % 6);
    EXPECT_EQ(hb->alive_counter, static_cast<std::uint8_t>(i));
  }
  for (std::size_t i = 6; i < rig.sent.size(); i += 6) {
    EXPECT_EQ(rig.sent[i].t_us - rig.sent[i - 6].t_us, 100'000u);
  }
  // While a scan is being received the state says so.
  const auto frames = frames_of(pc, 1, 0, false, rig.clock.now_us() + 1000);
  std::vector<can::TimedCanFrame> head(frames.begin(), frames.begin() + 1000);
  rig.feed(head);
  rig.idle_us(100'000, 10'000);
  EXPECT_EQ(decode_outputs(pc, rig.sent).last_state, protocol::NodeState::kReceiving);
}

TEST(App, BusOffIsReportedAndTheFirmwareKeepsGoing) {
  Rig rig;
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  rig.feed({{can::make_error_frame(can::err::kBusOff), 2'000'000}});
  EXPECT_EQ(rig.bus->error_state(), can::CanErrorState::kBusOff);
  EXPECT_EQ(rig.app->node_state(), protocol::NodeState::kFault);
  rig.feed({{can::make_error_frame(can::err::kRestarted), 2'100'000}});
  rig.feed(frames_of(pc, 1, 3, false, 2'200'000));
  EXPECT_EQ(rig.app->finish(), Status::kOk);
  rig.collect();
  const Outputs out = decode_outputs(pc, rig.sent);
  ASSERT_NE(out.published(1), nullptr);
  EXPECT_TRUE(out.published(1)->summary.flags.bus_errors_seen);
  EXPECT_EQ(compare(*out.published(1), reference(3)), "");
  EXPECT_EQ(out.last_heartbeat.bus_errors, 2u);
  EXPECT_EQ(out.last_state, protocol::NodeState::kIdle);
}

TEST(App, DeterministicModeReproducesTheFramesExactly) {
  std::vector<can::TimedCanFrame> sent[2];
  for (auto& s : sent) {
    FirmwareConfig cfg;
    cfg.deterministic = true;
    Rig rig(cfg);
    ASSERT_EQ(rig.start(), Status::kOk);
    rig.feed(frames_of(rig.app->config().protocol, 1, 2, true, 2'000'000));
    rig.feed(frames_of(rig.app->config().protocol, 2, 3, false, 3'000'000));
    s = rig.sent;
  }
  ASSERT_EQ(sent[0].size(), sent[1].size());
  for (std::size_t i = 0; i < sent[0].size(); ++i) {
    EXPECT_EQ(sent[0][i].t_us, sent[1][i].t_us);
    EXPECT_EQ(std::memcmp(sent[0][i].frame.data.data(), sent[1][i].frame.data.data(), 8), 0);
  }
}

TEST(App, NodeIdAndBaseIdMoveEveryMessage) {
  FirmwareConfig cfg;
  cfg.protocol.base_id = 0x400;
  cfg.protocol.node_id = 3;
  Rig rig(cfg);
  ASSERT_EQ(rig.start(), Status::kOk);
  const protocol::ProtocolConfig& pc = rig.app->config().protocol;
  // Frames for node 0 are not ours.
  rig.feed(frames_of(protocol::ProtocolConfig{}, 1, 0, false, 2'000'000));
  EXPECT_EQ(decode_outputs(pc, rig.sent).scans.size(), 0u);
  rig.feed(frames_of(pc, 2, 0, false, rig.clock.now_us() + 1000));
  const Outputs out = decode_outputs(pc, rig.sent);
  ASSERT_NE(out.published(2), nullptr);
  for (const auto& f : rig.sent) {
    EXPECT_GE(f.frame.id, 0x400u + 3u * 0x20u);
    EXPECT_LT(f.frame.id, 0x400u + 4u * 0x20u);
  }
}

TEST(App, RefusesABadConfiguration) {
  FirmwareConfig cfg;
  cfg.protocol.base_id = 0x7F0;
  cfg.protocol.node_id = 5;
  {
    Rig rig(cfg);
    EXPECT_EQ(rig.app->config_status(), Status::kInvalidArgument);
    EXPECT_EQ(rig.app->start(), Status::kInvalidArgument);
    EXPECT_EQ(rig.app->step().frames, 0u);
  }
  FirmwareConfig zero_timeout;
  zero_timeout.scan_timeout_us = 0;
  EXPECT_EQ(firmware::validate(zero_timeout), Status::kInvalidArgument);
  FirmwareConfig bad_caps;
  bad_caps.capacities.max_points = 0;
  EXPECT_EQ(firmware::validate(bad_caps), Status::kInvalidArgument);
  FirmwareConfig bad_scan;
  bad_scan.forward.scan.lvlS_m = -1;
  EXPECT_EQ(firmware::validate(bad_scan), Status::kInvalidArgument);
  FirmwareConfig many_planes;
  many_planes.max_published_planes = 5000;
  EXPECT_EQ(firmware::validate(many_planes), Status::kInvalidArgument);
  EXPECT_EQ(firmware::validate(FirmwareConfig{}), Status::kOk);
}

TEST(Throughput, FeedFramesCountsWhatWentThrough) {
  bus::ManualClock clock(1'000'000);
  firmware::DiscardingCanBus bus;
  FirmwareConfig cfg;
  cfg.capacities.max_points = 64 * 1024;
  firmware::App app(cfg, bus, clock);
  ASSERT_EQ(app.start(), Status::kOk);
  std::vector<can::TimedCanFrame> frames = frames_of(cfg.protocol, 1, 2, true, 2'000'000);
  auto more = frames_of(cfg.protocol, 2, 3, false, frames.back().t_us + 1000);
  frames.insert(frames.end(), more.begin(), more.end());
  const firmware::FeedReport r = firmware::feed_frames(app, frames);
  EXPECT_EQ(r.frames, frames.size());
  EXPECT_EQ(r.scans_completed, 2u);
  EXPECT_EQ(r.scans_dropped, 0u);
  EXPECT_EQ(r.scans_published, 2u);
  EXPECT_EQ(r.points_analysed, (scene(2).size() + scene(3).size()) / 3);
  EXPECT_EQ(r.frames_sent, bus.counters().tx_frames - 6u) << "all but the boot heartbeat";
}

}  // namespace
}  // namespace levelscan::fwtest
