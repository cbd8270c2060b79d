// Issue 8's claim, proven over many seeds: with the fault injector between a recording and the
// firmware, every scan the faults broke is detected (dropped whole and reported, or never
// started), no broken data is ever published, every scan that reached the firmware intact is
// published and exactly right, and the counters on the bus agree with what happened.
//
// "Intact" is judged here, independently of the injector and of the firmware: the frames the
// firmware received contain the scan's original frames as one contiguous run (error frames in
// between are allowed: they do not touch a scan).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "levelscan/protocol/codec.hpp"
#include "levelscan/sim/fault_injector.hpp"
#include "levelscan/sim/replay.hpp"
#include "support/rig.hpp"
#include "support/scan_frames.hpp"

namespace levelscan::sim {
namespace {

bool same(const bus::CanFrame& a, const bus::CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.fd == b.fd && a.error == b.error &&
         a.extended == b.extended && std::equal(a.data.begin(), a.data.begin() + a.len, b.data.begin());
}

/// True when `got` holds `want` as one run, error frames allowed in between.
bool contains_run(const std::vector<can::TimedCanFrame>& got,
                  const std::vector<can::TimedCanFrame>& want) {
  for (std::size_t start = 0; start < got.size(); ++start) {
    if (!same(got[start].frame, want[0].frame)) continue;
    std::size_t i = start + 1, j = 1;
    while (j < want.size() && i < got.size()) {
      if (got[i].frame.error) {
        ++i;
        continue;
      }
      if (!same(got[i].frame, want[j].frame)) break;
      ++i;
      ++j;
    }
    if (j == want.size()) return true;
  }
  return false;
}

/// Every k-th point of a generated scene: small scans, so some survive the faults' rates.
std::vector<float> thinned(const std::vector<float>& xyz, std::size_t keep) {
  std::vector<float> out;
  const std::size_t n = xyz.size() / 3, step = std::max<std::size_t>(1, n / keep);
  for (std::size_t i = 0; i < n; i += step) out.insert(out.end(), &xyz[3 * i], &xyz[3 * i] + 3);
  return out;
}

struct Scans {
  std::vector<std::vector<float>> points;    // per scene
  std::vector<fwtest::Reference> refs;       // per scene
  std::vector<std::vector<can::TimedCanFrame>> frames;  // per scan (seq = index)
  std::vector<int> scene_of;
  std::vector<can::TimedCanFrame> stream;
};

Scans make_scans(std::size_t points_per_scan, int count) {
  Scans s;
  const protocol::ProtocolConfig cfg = firmware::FirmwareConfig{}.protocol;
  for (int d = 0; d < 4; ++d) {
    std::vector<float> p = fwtest::scene_points(70 + static_cast<std::uint64_t>(d), d, 0.035);
    if (points_per_scan > 0) p = thinned(p, points_per_scan);
    s.refs.push_back(fwtest::reference_analysis(p));
    s.points.push_back(std::move(p));
  }
  std::uint64_t t = 5'000'000;
  for (int k = 0; k < count; ++k) {
    const int scene = k % 4;
    const bool fd = (k / 4) % 2 == 0;
    auto e = fwtest::encode_scan(cfg, static_cast<std::uint16_t>(k), s.points[static_cast<std::size_t>(scene)], fd, t,
                                 fd ? 40 : 130);
    s.stream.insert(s.stream.end(), e.frames.begin(), e.frames.end());
    // Mostly back to back; every fifth gap is longer than the scan timeout.
    t = e.frames.back().t_us + (k % 5 == 4 ? 400'000 : 2'000);
    s.frames.push_back(std::move(e.frames));
    s.scene_of.push_back(scene);
  }
  return s;
}

struct Tally {
  std::uint32_t scans = 0, intact = 0, broken = 0, broken_dropped = 0, broken_never_started = 0;
  std::uint32_t broken_but_harmless = 0, mislabelled = 0, injector_damaged = 0;
};

void run_seed(const Scans& s, const FaultRates& rates, std::uint64_t seed, Tally& tally) {
  firmware::FirmwareConfig cfg;
  cfg.heartbeat_period_us = 0;
  SpanFrameSource src(s.stream);
  FaultInjector inj(src, cfg.protocol, rates, seed);
  std::vector<can::TimedCanFrame> delivered;
  can::TimedCanFrame f;
  while (inj.next(f) == Status::kOk) delivered.push_back(f);

  fwtest::Rig rig(cfg);
  ASSERT_EQ(rig.start(), Status::kOk);
  rig.feed(delivered);
  rig.idle_us(cfg.scan_timeout_us + 50'000, 10'000);  // a scan cut at the very end times out
  ASSERT_EQ(rig.app->finish(), Status::kOk);
  rig.collect();
  const fwtest::Outputs out = fwtest::decode_outputs(cfg.protocol, rig.sent);
  const int n = static_cast<int>(s.frames.size());
  const std::string where = "seed " + std::to_string(seed);
  ASSERT_EQ(out.undecodable, 0u) << where;
  ASSERT_EQ(out.out_of_order, 0u) << where;
  tally.injector_damaged += static_cast<std::uint32_t>(inj.counters().scans_damaged);

  // No broken data is ever published: every published result is some scan's, exactly.
  std::vector<bool> published(static_cast<std::size_t>(n), false);
  for (const fwtest::ScanOutcome& o : out.scans) {
    if (o.dropped) continue;
    if (o.seq < n) {
      const int k = o.seq;
      EXPECT_EQ(fwtest::compare(o, s.refs[static_cast<std::size_t>(s.scene_of[static_cast<std::size_t>(k)])]), "")
          << where << ": scan " << k << " published with wrong content";
      published[static_cast<std::size_t>(k)] = true;
      continue;
    }
    // A seq we never sent: only possible when a corrupted ScanStart changed the seq's high byte
    // (ScanEnd carries only its low byte); the content must still be exactly that scan's.
    const int k = o.seq & 0xFF;
    ASSERT_LT(k, n) << where << ": published unknown seq " << o.seq;
    EXPECT_NE(inj.scans()[static_cast<std::size_t>(k)].faults & fault::kCorrupted, 0u) << where;
    EXPECT_EQ(fwtest::compare(o, s.refs[static_cast<std::size_t>(s.scene_of[static_cast<std::size_t>(k)])]), "")
        << where << ": relabelled scan " << k;
    ++tally.mislabelled;
  }

  for (int k = 0; k < n; ++k) {
    ++tally.scans;
    const auto& orig = s.frames[static_cast<std::size_t>(k)];
    if (contains_run(delivered, orig)) {
      // No good scan lost.
      ++tally.intact;
      EXPECT_TRUE(published[static_cast<std::size_t>(k)]) << where << ": intact scan " << k << " lost";
      continue;
    }
    ++tally.broken;
    if (published[static_cast<std::size_t>(k)]) {  // damage the protocol cannot see and need not
      ++tally.broken_but_harmless;                 // (a duplicated ScanStart, say): content exact
      continue;
    }
    bool reported = false;
    for (const fwtest::ScanOutcome& o : out.scans) {
      reported = reported || (o.dropped && (o.seq & 0xFF) == (k & 0xFF));
    }
    bool start_arrived = false;
    for (const auto& d : delivered) start_arrived = start_arrived || same(d.frame, orig[0].frame);
    if (reported) {
      ++tally.broken_dropped;
    } else {
      EXPECT_FALSE(start_arrived) << where << ": broken scan " << k
                                  << " started but was neither published nor reported";
      ++tally.broken_never_started;
    }
  }

  // The counters on the bus agree with the frames.
  const protocol::AssemblerCounters& a = rig.app->assembler_counters();
  EXPECT_EQ(out.dropped_count(), a.scans_dropped) << where;
  EXPECT_EQ(out.published_count(), a.scans_completed) << where;
  EXPECT_EQ(out.last_heartbeat.scans_dropped, a.scans_dropped) << where;
  EXPECT_EQ(out.last_heartbeat.scans_completed, a.scans_completed) << where;
  std::uint32_t by_reason = 0;
  for (std::uint8_t r = 1; r < protocol::kDropReasonCount; ++r) by_reason += a.drops[r];
  EXPECT_EQ(by_reason, a.scans_dropped) << where;
  EXPECT_EQ(out.last_heartbeat.bus_errors, rig.bus->counters().error_frames) << where;
  EXPECT_EQ(rig.bus->counters().error_frames, inj.counters().error_frames) << where;
}

void print(const char* name, const Tally& t) {
  std::printf("%s: %u scans, %u intact (all published exactly), %u broken: %u dropped and reported, "
              "%u never started, %u harmless (published exactly); %u relabelled by a corrupted "
              "seq high byte; injector says %u damaged\n",
              name, t.scans, t.intact, t.broken, t.broken_dropped, t.broken_never_started,
              t.broken_but_harmless, t.mislabelled, t.injector_damaged);
}

TEST(FaultInjectedReplay, IssueRatesOnSmallScansOverManySeeds) {
  const Scans s = make_scans(240, 24);
  FaultRates r;
  char err[100];
  ASSERT_EQ(parse_fault_spec("drop=0.01,dup=0.01,reorder=0.01,corrupt=0.01,error=0.001,"
                             "busoff=0.0005,cut=0.05",
                             r, err, sizeof err),
            Status::kOk);
  Tally t;
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    run_seed(s, r, seed, t);
    if (::testing::Test::HasFatalFailure()) return;
  }
  print("issue rates", t);
  EXPECT_GT(t.intact, t.scans / 10) << "the test must see good scans";
  EXPECT_GT(t.broken_dropped, t.scans / 10) << "and broken ones";
}

TEST(FaultInjectedReplay, HeavyFaultsOnFullScans) {
  const Scans s = make_scans(0, 8);  // whole generated scans, thousands of points
  FaultRates r;
  r.drop = r.dup = r.reorder = r.corrupt = 0.0002;
  r.error = 0.0005;
  r.busoff = 0.00005;
  r.cut = 0.2;
  Tally t;
  for (std::uint64_t seed = 100; seed < 112; ++seed) {
    run_seed(s, r, seed, t);
    if (::testing::Test::HasFatalFailure()) return;
  }
  print("full scans", t);
  EXPECT_GT(t.intact, 0u);
  EXPECT_GT(t.broken_dropped, 0u);
}

TEST(FaultInjectedReplay, EachFaultAloneIsAlwaysCaught) {
  const Scans s = make_scans(240, 16);
  const char* specs[] = {"drop=0.02", "dup=0.02", "reorder=0.02", "corrupt=0.02",
                         "busoff=0.01", "cut=0.3", "error=0.05"};
  for (const char* spec : specs) {
    FaultRates r;
    char err[100];
    ASSERT_EQ(parse_fault_spec(spec, r, err, sizeof err), Status::kOk);
    Tally t;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
      run_seed(s, r, seed, t);
      if (::testing::Test::HasFatalFailure()) return;
    }
    print(spec, t);
    if (r.error > 0) {
      EXPECT_EQ(t.broken, 0u) << "error frames alone break no scan";
    } else {
      EXPECT_GT(t.broken, 0u) << spec;
    }
  }
}

}  // namespace
}  // namespace levelscan::sim
