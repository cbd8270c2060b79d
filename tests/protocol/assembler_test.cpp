#include "levelscan/protocol/scan_assembler.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "alloc_counter.hpp"
#include "levelscan/protocol/codec.hpp"
#include "levelscan/protocol/crc32.hpp"

namespace lp = levelscan::protocol;
using levelscan::Status;
using levelscan::bus::CanFrame;
using Kind = lp::AssemblerEvent::Kind;

namespace {

const lp::ProtocolConfig kCfg{lp::kDefaultBaseId, 0, true, true, false};

std::vector<lp::PointMm> make_points(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> d(-32768, 32767);
  std::vector<lp::PointMm> pts(n);
  for (auto& p : pts) {
    p = {static_cast<std::int16_t>(d(rng)), static_cast<std::int16_t>(d(rng)),
         static_cast<std::int16_t>(d(rng))};
  }
  return pts;
}

std::uint32_t crc_of(const std::vector<lp::PointMm>& pts) {
  lp::Crc32 crc;
  for (const auto& p : pts) {
    std::uint8_t b[6];
    lp::point_bytes(p, b);
    crc.update(b, 6);
  }
  return crc.value();
}

/// What a rangefinder sends for one scan: start, points (classic or FD), end.
std::vector<CanFrame> scan_frames(const std::vector<lp::PointMm>& pts, std::uint16_t seq, bool fd,
                                  const lp::ProtocolConfig& cfg = kCfg) {
  std::vector<CanFrame> out;
  lp::ScanStart start;
  start.scan_seq = seq;
  start.point_count = static_cast<std::uint32_t>(pts.size());
  start.points_fd = fd;
  start.axis_hint = lp::AxisHint::kX;
  out.push_back(lp::encode_scan_start(cfg, start));
  if (fd) {
    for (std::size_t i = 0; i < pts.size(); i += lp::kPointsPerFdFrame) {
      lp::PointsFdFrame m;
      m.start_index = static_cast<std::uint32_t>(i);
      m.count = static_cast<std::uint8_t>(std::min<std::size_t>(10, pts.size() - i));
      for (std::uint8_t k = 0; k < m.count; ++k) m.points[k] = pts[i + k];
      out.push_back(*lp::encode_points_fd(cfg, m));
    }
  } else {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      out.push_back(lp::encode_points(cfg, {static_cast<std::uint16_t>(i & 0xFFFF), pts[i]}));
    }
  }
  out.push_back(lp::encode_scan_end(
      cfg, {static_cast<std::uint8_t>(seq & 0xFF), static_cast<std::uint32_t>(pts.size()),
            crc_of(pts)}));
  return out;
}

struct Feed {
  std::uint64_t t_us = 1000;
  int completed = 0;
  std::vector<lp::AssemblerEvent> drops;
  std::vector<lp::AssemblerEvent> all;
};

void feed(lp::ScanAssembler& a, const std::vector<CanFrame>& frames, Feed& f,
          std::uint64_t step_us = 100) {
  for (const CanFrame& fr : frames) {
    f.t_us += step_us;
    const lp::AssemblerEvents ev = a.consume(fr, f.t_us);
    for (std::uint8_t i = 0; i < ev.count; ++i) {
      f.all.push_back(ev.events[i]);
      if (ev.events[i].kind == Kind::kScanComplete) {
        ++f.completed;
      } else {
        f.drops.push_back(ev.events[i]);
      }
    }
  }
}

void expect_scan_is(const lp::ScanAssembler& a, const std::vector<lp::PointMm>& pts,
                    std::uint16_t seq) {
  const lp::ScanView v = a.scan();
  ASSERT_EQ(v.count, pts.size());
  EXPECT_EQ(v.scan_seq, seq);
  const levelscan::CloudView cloud = v.cloud();
  ASSERT_EQ(cloud.size(), pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    float want[3];
    lp::point_to_metres(pts[i], want);
    ASSERT_EQ(cloud.x(i), want[0]) << i;
    ASSERT_EQ(cloud.y(i), want[1]) << i;
    ASSERT_EQ(cloud.z(i), want[2]) << i;
  }
}

void expect_invariant(const lp::ScanAssembler& a) {
  const lp::AssemblerCounters& c = a.counters();
  EXPECT_EQ(c.scans_started, c.scans_completed + c.scans_dropped + (a.receiving() ? 1u : 0u));
  std::uint32_t by_reason = 0;
  for (std::uint32_t n : c.drops) by_reason += n;
  EXPECT_EQ(by_reason, c.scans_dropped);
}

/// Drop exactly one scan for `reason`, then the next good scan must come out right.
void expect_dropped_then_recovers(lp::ScanAssembler& a, const std::vector<CanFrame>& broken,
                                  lp::DropReason reason) {
  Feed f;
  feed(a, broken, f);
  ASSERT_EQ(f.drops.size(), 1u) << "one drop";
  EXPECT_EQ(f.drops[0].reason, reason) << lp::to_string(f.drops[0].reason);
  EXPECT_EQ(f.completed, 0);
  EXPECT_EQ(a.counters().dropped(reason), 1u);
  EXPECT_EQ(a.scan().count, 0u);
  const auto good = make_points(37, 99);
  Feed g;
  g.t_us = f.t_us;
  feed(a, scan_frames(good, 500, false), g);
  EXPECT_EQ(g.completed, 1);
  EXPECT_TRUE(g.drops.empty());
  expect_scan_is(a, good, 500);
  expect_invariant(a);
}

}  // namespace

TEST(ScanAssembler, ClassicScanComesOutWhole) {
  lp::StaticScanAssembler<1000> a(kCfg);
  ASSERT_EQ(a.status(), Status::kOk);
  const auto pts = make_points(250, 1);
  Feed f;
  feed(a, scan_frames(pts, 7, false), f);
  EXPECT_EQ(f.completed, 1);
  EXPECT_TRUE(f.drops.empty());
  ASSERT_EQ(f.all.size(), 1u);
  EXPECT_EQ(f.all[0].scan_seq, 7);
  EXPECT_EQ(f.all[0].points_received, 250u);
  expect_scan_is(a, pts, 7);
  EXPECT_EQ(a.scan().axis_hint, lp::AxisHint::kX);
  EXPECT_EQ(a.counters().frames_in, 252u);
  EXPECT_EQ(a.counters().scans_completed, 1u);
  EXPECT_FALSE(a.receiving());
  expect_invariant(a);
}

TEST(ScanAssembler, FdScanComesOutWhole) {
  lp::StaticScanAssembler<1000> a(kCfg);
  const auto pts = make_points(23, 2);  // frames of 10, 10, 3
  Feed f;
  feed(a, scan_frames(pts, 8, true), f);
  EXPECT_EQ(f.completed, 1);
  expect_scan_is(a, pts, 8);
  EXPECT_TRUE(a.scan().points_fd);
}

TEST(ScanAssembler, ClassicAndFdFramesMayMixInOneScan) {
  lp::StaticScanAssembler<100> a(kCfg);
  const auto pts = make_points(12, 3);
  auto frames = scan_frames(pts, 9, true);  // start, fd[0..9], fd[10..11], end
  // Replace the second FD frame by two classic ones.
  frames.erase(frames.begin() + 2);
  frames.insert(frames.begin() + 2, lp::encode_points(kCfg, {10, pts[10]}));
  frames.insert(frames.begin() + 3, lp::encode_points(kCfg, {11, pts[11]}));
  Feed f;
  feed(a, frames, f);
  EXPECT_EQ(f.completed, 1);
  expect_scan_is(a, pts, 9);
}

TEST(ScanAssembler, EmptyScanCompletes) {
  lp::StaticScanAssembler<10> a(kCfg);
  Feed f;
  feed(a, scan_frames({}, 1, false), f);
  EXPECT_EQ(f.completed, 1);
  EXPECT_EQ(a.scan().count, 0u);
}

TEST(ScanAssembler, ScanExactlyAtCapacityFits) {
  lp::StaticScanAssembler<25> a(kCfg);
  const auto pts = make_points(25, 4);
  Feed f;
  feed(a, scan_frames(pts, 1, true), f);
  EXPECT_EQ(f.completed, 1);
  expect_scan_is(a, pts, 1);
}

TEST(ScanAssembler, ClassicIndexWrapsAt65536) {
  static lp::StaticScanAssembler<70000> a(kCfg);
  const auto pts = make_points(70000, 5);
  Feed f;
  feed(a, scan_frames(pts, 2, false), f, 10);
  EXPECT_EQ(f.completed, 1);
  EXPECT_TRUE(f.drops.empty());
  expect_scan_is(a, pts, 2);
}

TEST(ScanAssembler, WrongLengthPointsFrameDropsTheScan) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(20, 6), 1, false);
  frames[5].len = 7;
  expect_dropped_then_recovers(a, frames, lp::DropReason::kMalformedFrame);
  EXPECT_EQ(a.counters().frames_malformed, 1u);
  EXPECT_EQ(a.counters().frames_stray, 16u) << "points 5..19 and the end are stray";
}

TEST(ScanAssembler, MalformedFdFrameDropsTheScan) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(20, 7), 1, true);
  frames[1].len = 48;  // 10 points need 64
  expect_dropped_then_recovers(a, frames, lp::DropReason::kMalformedFrame);
}

TEST(ScanAssembler, RemoteFrameWithOurIdDropsTheScan) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(5, 8), 1, false);
  CanFrame rtr = frames[2];
  rtr.remote = true;
  rtr.len = 0;
  frames.insert(frames.begin() + 2, rtr);
  expect_dropped_then_recovers(a, frames, lp::DropReason::kMalformedFrame);
}

TEST(ScanAssembler, MalformedScanEndDropsTheScan) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(5, 9), 1, false);
  frames.back().len = 4;
  expect_dropped_then_recovers(a, frames, lp::DropReason::kMalformedFrame);
}

TEST(ScanAssembler, UnknownIdsAndErrorFramesAreCountedAndDoNotBreakAScan) {
  lp::StaticScanAssembler<100> a(kCfg);
  const auto pts = make_points(30, 10);
  auto frames = scan_frames(pts, 3, false);
  CanFrame foreign;
  foreign.id = 0x123;
  foreign.len = 3;
  CanFrame own_output = lp::encode_summary(kCfg, {});
  CanFrame err;
  err.error = true;
  err.id = 0x4;
  err.len = 8;
  CanFrame ext_same_id = frames[3];
  ext_same_id.extended = true;
  frames.insert(frames.begin() + 3, foreign);
  frames.insert(frames.begin() + 6, own_output);
  frames.insert(frames.begin() + 9, err);
  frames.insert(frames.begin() + 12, ext_same_id);
  Feed f;
  feed(a, frames, f);
  EXPECT_EQ(f.completed, 1);
  expect_scan_is(a, pts, 3);
  EXPECT_EQ(a.counters().frames_unknown, 3u);
  EXPECT_EQ(a.counters().frames_bus_error, 1u);
  EXPECT_EQ(a.counters().frames_malformed, 0u);
}

TEST(ScanAssembler, LostFrameIsAGap) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(20, 11), 1, false);
  frames.erase(frames.begin() + 4);
  expect_dropped_then_recovers(a, frames, lp::DropReason::kIndexGap);
}

TEST(ScanAssembler, DuplicatedFrameIsARepeat) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(20, 12), 1, false);
  frames.insert(frames.begin() + 4, frames[4]);
  expect_dropped_then_recovers(a, frames, lp::DropReason::kIndexRepeat);
}

TEST(ScanAssembler, ReorderedFramesAreAGap) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(20, 13), 1, false);
  std::swap(frames[4], frames[5]);
  expect_dropped_then_recovers(a, frames, lp::DropReason::kIndexGap);
}

TEST(ScanAssembler, FdGapAndRepeat) {
  {
    lp::StaticScanAssembler<100> a(kCfg);
    auto frames = scan_frames(make_points(40, 14), 1, true);
    frames.erase(frames.begin() + 2);
    expect_dropped_then_recovers(a, frames, lp::DropReason::kIndexGap);
  }
  {
    lp::StaticScanAssembler<100> a(kCfg);
    auto frames = scan_frames(make_points(40, 15), 1, true);
    frames.insert(frames.begin() + 3, frames[2]);
    expect_dropped_then_recovers(a, frames, lp::DropReason::kIndexRepeat);
  }
  {
    lp::StaticScanAssembler<100> a(kCfg);
    auto frames = scan_frames(make_points(40, 16), 1, true);
    std::swap(frames[2], frames[3]);
    expect_dropped_then_recovers(a, frames, lp::DropReason::kIndexGap);
  }
}

TEST(ScanAssembler, NewScanMidScanDropsTheOldAndKeepsTheNew) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto first = scan_frames(make_points(20, 17), 1, false);
  first.resize(10);  // cut short
  const auto pts = make_points(15, 18);
  auto second = scan_frames(pts, 2, false);
  first.insert(first.end(), second.begin(), second.end());
  Feed f;
  feed(a, first, f);
  ASSERT_EQ(f.drops.size(), 1u);
  EXPECT_EQ(f.drops[0].reason, lp::DropReason::kRestart);
  EXPECT_EQ(f.drops[0].scan_seq, 1);
  EXPECT_EQ(f.drops[0].points_received, 9u);
  EXPECT_EQ(f.completed, 1);
  expect_scan_is(a, pts, 2);
  expect_invariant(a);
}

TEST(ScanAssembler, CorruptedPointIsACrcMismatch) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(20, 19), 1, false);
  frames[7].data[4] ^= 0x01;  // a y bit: the frame is still well-formed
  expect_dropped_then_recovers(a, frames, lp::DropReason::kCrcMismatch);
}

TEST(ScanAssembler, CorruptedCrcIsACrcMismatch) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto frames = scan_frames(make_points(20, 20), 1, true);
  frames.back().data[7] ^= 0x80;
  expect_dropped_then_recovers(a, frames, lp::DropReason::kCrcMismatch);
}

TEST(ScanAssembler, CountsThatDisagree) {
  {  // ScanEnd count differs from ScanStart's (and the points)
    lp::StaticScanAssembler<100> a(kCfg);
    auto frames = scan_frames(make_points(20, 21), 1, false);
    frames.back() = lp::encode_scan_end(kCfg, {1, 21, 0});
    expect_dropped_then_recovers(a, frames, lp::DropReason::kCountMismatch);
  }
  {  // ScanEnd arrives before all the points
    lp::StaticScanAssembler<100> a(kCfg);
    const auto pts = make_points(20, 22);
    auto frames = scan_frames(pts, 1, false);
    frames.erase(frames.begin() + 15, frames.end() - 1);
    expect_dropped_then_recovers(a, frames, lp::DropReason::kCountMismatch);
  }
  {  // more classic points than announced
    lp::StaticScanAssembler<100> a(kCfg);
    auto pts = make_points(20, 23);
    auto frames = scan_frames(pts, 1, false);
    frames.insert(frames.end() - 1, lp::encode_points(kCfg, {20, pts[0]}));
    expect_dropped_then_recovers(a, frames, lp::DropReason::kCountMismatch);
  }
  {  // an FD frame carrying more points than remain
    lp::StaticScanAssembler<100> a(kCfg);
    const auto pts = make_points(15, 24);
    auto frames = scan_frames(pts, 1, true);
    lp::ScanStart s;
    s.scan_seq = 1;
    s.point_count = 12;
    frames.front() = lp::encode_scan_start(kCfg, s);
    expect_dropped_then_recovers(a, frames, lp::DropReason::kCountMismatch);
  }
}

TEST(ScanAssembler, EndOfAnotherScanIsASeqMismatch) {
  lp::StaticScanAssembler<100> a(kCfg);
  const auto pts = make_points(20, 25);
  auto frames = scan_frames(pts, 0x0102, false);
  frames.back() = lp::encode_scan_end(kCfg, {0x03, 20, crc_of(pts)});
  expect_dropped_then_recovers(a, frames, lp::DropReason::kSeqMismatch);
}

TEST(ScanAssembler, TooManyPointsForCapacityIsRefusedAtTheStart) {
  lp::StaticScanAssembler<50> a(kCfg);
  auto frames = scan_frames(make_points(51, 26), 1, false);
  expect_dropped_then_recovers(a, frames, lp::DropReason::kOverCapacity);
  EXPECT_EQ(a.counters().frames_stray, 52u);
}

TEST(ScanAssembler, UnknownProtocolVersionIsRefused) {
  lp::StaticScanAssembler<50> a(kCfg);
  auto frames = scan_frames(make_points(5, 27), 1, false);
  frames.front().data[6] = 2;
  expect_dropped_then_recovers(a, frames, lp::DropReason::kUnsupported);
}

TEST(ScanAssembler, FramesThatStopAreATimeoutOnPoll) {
  lp::StaticScanAssembler<100> a(kCfg, 10'000);
  auto frames = scan_frames(make_points(20, 28), 4, false);
  frames.resize(8);
  Feed f;
  f.t_us = 1'000'000;
  feed(a, frames, f);
  EXPECT_TRUE(a.receiving());
  EXPECT_TRUE(a.poll(f.t_us + 10'000).empty()) << "exactly the timeout is not yet late";
  EXPECT_TRUE(a.poll(f.t_us - 5'000).empty()) << "a clock stepping back is no time passing";
  const lp::AssemblerEvents ev = a.poll(f.t_us + 10'001);
  ASSERT_EQ(ev.count, 1);
  ASSERT_NE(ev.dropped(), nullptr);
  EXPECT_EQ(ev.dropped()->reason, lp::DropReason::kTimeout);
  EXPECT_EQ(ev.dropped()->scan_seq, 4);
  EXPECT_FALSE(a.receiving());
  EXPECT_TRUE(a.poll(f.t_us + 100'000).empty()) << "dropped once only";
  const auto good = make_points(10, 29);
  Feed g;
  g.t_us = f.t_us + 200'000;
  feed(a, scan_frames(good, 5, false), g);
  EXPECT_EQ(g.completed, 1);
  expect_scan_is(a, good, 5);
}

TEST(ScanAssembler, LateFrameIsATimeoutThenStray) {
  lp::StaticScanAssembler<100> a(kCfg, 10'000);
  auto frames = scan_frames(make_points(20, 30), 4, false);
  Feed f;
  feed(a, std::vector<CanFrame>(frames.begin(), frames.begin() + 8), f);
  const lp::AssemblerEvents ev = a.consume(frames[8], f.t_us + 50'000);
  ASSERT_EQ(ev.count, 1);
  EXPECT_EQ(ev.events[0].reason, lp::DropReason::kTimeout);
  EXPECT_EQ(a.counters().frames_stray, 1u);
}

TEST(ScanAssembler, TwoEventsInOneCall) {
  lp::StaticScanAssembler<10> a(kCfg, 10'000);
  auto frames = scan_frames(make_points(5, 31), 1, false);
  Feed f;
  feed(a, std::vector<CanFrame>(frames.begin(), frames.begin() + 3), f);
  lp::ScanStart big;
  big.scan_seq = 2;
  big.point_count = 11;
  // A restart whose new scan is refused: both are reported, in order.
  lp::AssemblerEvents ev = a.consume(lp::encode_scan_start(kCfg, big), f.t_us + 1);
  ASSERT_EQ(ev.count, 2);
  EXPECT_EQ(ev.events[0].reason, lp::DropReason::kRestart);
  EXPECT_EQ(ev.events[0].scan_seq, 1);
  EXPECT_EQ(ev.events[1].reason, lp::DropReason::kOverCapacity);
  EXPECT_EQ(ev.events[1].scan_seq, 2);
  // A timeout, then a refused start.
  feed(a, std::vector<CanFrame>(frames.begin(), frames.begin() + 3), f);
  ev = a.consume(lp::encode_scan_start(kCfg, big), f.t_us + 20'000);
  ASSERT_EQ(ev.count, 2);
  EXPECT_EQ(ev.events[0].reason, lp::DropReason::kTimeout);
  EXPECT_EQ(ev.events[1].reason, lp::DropReason::kOverCapacity);
  expect_invariant(a);
}

TEST(ScanAssembler, ANewStartInvalidatesThePreviousScanView) {
  lp::StaticScanAssembler<100> a(kCfg);
  Feed f;
  feed(a, scan_frames(make_points(5, 32), 1, false), f);
  EXPECT_EQ(a.scan().count, 5u);
  feed(a, {lp::encode_scan_start(kCfg, lp::ScanStart{2, 3, false, lp::AxisHint::kNone, 1})}, f);
  EXPECT_EQ(a.scan().count, 0u);
  EXPECT_EQ(a.scan().xyz, nullptr);
}

TEST(ScanAssembler, OtherNodesAndIdFormatsAreForeign) {
  lp::StaticScanAssembler<100> a(lp::ProtocolConfig{0x300, 2, true, true, false});
  Feed f;
  feed(a, scan_frames(make_points(5, 33), 1, false), f);  // node 0's ids
  EXPECT_EQ(f.completed, 0);
  EXPECT_EQ(a.counters().frames_unknown, 7u);
  const lp::ProtocolConfig ext{0x18DA0000, 2, true, true, true};
  lp::StaticScanAssembler<100> b(ext);
  const auto pts = make_points(25, 34);
  Feed g;
  feed(b, scan_frames(pts, 9, true, ext), g);
  EXPECT_EQ(g.completed, 1);
  expect_scan_is(b, pts, 9);
}

TEST(ScanAssembler, FdFramesAreForeignWhenFdIsOff) {
  lp::ProtocolConfig classic = kCfg;
  classic.fd = false;
  lp::StaticScanAssembler<100> a(classic);
  Feed f;
  feed(a, scan_frames(make_points(12, 35), 1, true), f);
  EXPECT_EQ(f.completed, 0);
  EXPECT_EQ(a.counters().frames_unknown, 2u);
  ASSERT_EQ(f.drops.size(), 1u);
  EXPECT_EQ(f.drops[0].reason, lp::DropReason::kCountMismatch);
}

TEST(ScanAssembler, InvalidSetupIgnoresEverything) {
  lp::ScanAssembler null_buffer(kCfg, nullptr, 100);
  EXPECT_EQ(null_buffer.status(), Status::kInvalidArgument);
  EXPECT_EQ(null_buffer.capacity_points(), 0u);
  float buf[30];
  lp::ScanAssembler bad_cfg(lp::ProtocolConfig{0x7F0, 1, false, true, false}, buf, 10);
  EXPECT_EQ(bad_cfg.status(), Status::kInvalidArgument);
  lp::ScanAssembler zero(kCfg, buf, 0);
  EXPECT_EQ(zero.status(), Status::kInvalidArgument);
  Feed f;
  feed(null_buffer, scan_frames(make_points(5, 36), 1, false), f);
  EXPECT_EQ(f.completed, 0);
  EXPECT_EQ(null_buffer.counters().frames_unknown, 7u);
  EXPECT_TRUE(null_buffer.poll(1'000'000'000).empty());
}

TEST(ScanAssembler, CallerBufferIsWhereThePointsGo) {
  std::vector<float> buf(3 * 64);
  lp::ScanAssembler a(kCfg, buf.data(), 64);
  const auto pts = make_points(64, 37);
  Feed f;
  feed(a, scan_frames(pts, 1, true), f);
  EXPECT_EQ(f.completed, 1);
  EXPECT_EQ(a.scan().xyz, buf.data());
  expect_scan_is(a, pts, 1);
}

TEST(ScanAssembler, HeartbeatCountersComeFromTheAssembler) {
  lp::StaticScanAssembler<100> a(kCfg);
  auto gap = scan_frames(make_points(20, 38), 1, false);
  gap.erase(gap.begin() + 3);
  auto crc = scan_frames(make_points(20, 39), 2, false);
  crc.back().data[5] ^= 1;
  Feed f;
  feed(a, gap, f);
  feed(a, crc, f);
  feed(a, scan_frames(make_points(20, 40), 3, false), f);
  lp::HeartbeatCounters hb;
  hb.bus_errors = 77;  // bus-side counters stay the firmware's
  a.fill(hb);
  EXPECT_EQ(hb.scans_completed, 1u);
  EXPECT_EQ(hb.scans_dropped, 2u);
  EXPECT_EQ(hb.drop_index_gap, 1u);
  EXPECT_EQ(hb.crc_mismatch, 1u);
  EXPECT_EQ(hb.frames_stray, a.counters().frames_stray);
  EXPECT_GT(hb.frames_stray, 0u);
  EXPECT_EQ(hb.bus_errors, 77u);
  a.reset_counters();
  EXPECT_EQ(a.counters().frames_in, 0u);
}

TEST(ScanAssembler, ConsumeAllocatesNothing) {
  static lp::StaticScanAssembler<5000> a(kCfg);
  std::vector<std::vector<CanFrame>> scans;
  for (std::uint32_t i = 0; i < 4; ++i) {
    scans.push_back(scan_frames(make_points(4000, 41 + i), 1, i % 2 == 1));
  }
  scans[2][100].len = 3;  // and a broken one
  const std::size_t before = levelscan::test::allocation_count();
  std::uint64_t t = 0;
  int completed = 0;
  for (const auto& s : scans) {
    for (const CanFrame& fr : s) {
      const lp::AssemblerEvents ev = a.consume(fr, t += 50);
      if (ev.completed() != nullptr) ++completed;
    }
  }
  EXPECT_EQ(levelscan::test::allocation_count() - before, 0u);
  EXPECT_EQ(completed, 3);
}

TEST(ScanAssembler, RandomGarbageNeverStopsTheNextGoodScan) {
  static lp::StaticScanAssembler<2000> a(kCfg, 50'000);
  for (std::uint32_t seed = 0; seed < 300; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> byte(0, 255);
    std::vector<CanFrame> junk(400);
    for (CanFrame& f : junk) {
      // Mostly our own ids, so the garbage hits every decoder.
      f.id = (rng() % 4 != 0) ? 0x300u + rng() % 0x20 : static_cast<std::uint32_t>(rng() % 0x800);
      f.fd = rng() % 2 == 0;
      const std::uint8_t lens[] = {0, 1, 3, 7, 8, 8, 8, 12, 16, 20, 24, 32, 48, 64, 64, 64};
      f.len = lens[rng() % 16];
      if (!f.fd && f.len > 8) f.len = 8;
      f.remote = rng() % 20 == 0;
      f.error = rng() % 25 == 0;
      f.extended = rng() % 15 == 0;
      for (std::uint8_t i = 0; i < f.len; ++i) f.data[i] = static_cast<std::uint8_t>(byte(rng));
      // Often a plausible small point count and index so scans get some way before breaking.
      if (rng() % 2 == 0) {
        f.data[2] = static_cast<std::uint8_t>(rng() % 8);
        f.data[3] = 0;
        f.data[4] = 0;
        f.data[6] = 1;
        f.data[0] = static_cast<std::uint8_t>(rng() % 4);
        f.data[1] = 0;
      }
    }
    Feed f;
    f.t_us = std::uint64_t{seed} * 10'000'000u;
    feed(a, junk, f, 1 + rng() % 30'000);
    const auto good = make_points(1 + rng() % 1500, seed + 1000);
    const auto seq = static_cast<std::uint16_t>(rng());
    Feed g;
    g.t_us = f.t_us + 1000;
    feed(a, scan_frames(good, seq, seed % 2 == 0), g);
    ASSERT_EQ(g.completed, 1) << "seed " << seed;
    expect_scan_is(a, good, seq);
    expect_invariant(a);
  }
  EXPECT_GT(a.counters().frames_malformed, 0u);
  EXPECT_GT(a.counters().scans_dropped, 0u);
}
