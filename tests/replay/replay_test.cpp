// sim/replay: candump logs onto the CanBus interface (pacing, filters, bad lines), the fault
// injector's spec, determinism and each fault on its own.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

#include "levelscan/protocol/codec.hpp"
#include "levelscan/sim/candump.hpp"
#include "levelscan/sim/fault_injector.hpp"
#include "levelscan/sim/replay.hpp"
#include "support/scan_frames.hpp"

namespace levelscan::sim {
namespace {

protocol::ProtocolConfig kDefaultCfg() {
  protocol::ProtocolConfig c;
  c.fd = true;
  return c;
}

std::vector<float> small_points(std::uint32_t n) {
  std::vector<float> xyz;
  for (std::uint32_t i = 0; i < n; ++i) {
    xyz.push_back(3.0f);
    xyz.push_back(static_cast<float>(i % 50) * 0.02f);
    xyz.push_back(static_cast<float>(i / 50) * 0.02f);
  }
  return xyz;
}

std::vector<can::TimedCanFrame> stream(std::uint16_t scans, std::uint32_t points, bool fd) {
  std::vector<can::TimedCanFrame> out;
  std::uint64_t t = 1'000'000;
  for (std::uint16_t s = 0; s < scans; ++s) {
    const auto e = fwtest::encode_scan(kDefaultCfg(), s,
                                       small_points(points), fd, t, 100);
    out.insert(out.end(), e.frames.begin(), e.frames.end());
    t = out.back().t_us + 10'000;
  }
  return out;
}

std::vector<can::TimedCanFrame> drain(FrameSource& src) {
  std::vector<can::TimedCanFrame> out;
  can::TimedCanFrame f;
  while (src.next(f) == Status::kOk) out.push_back(f);
  return out;
}

bool same(const bus::CanFrame& a, const bus::CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.fd == b.fd && a.error == b.error &&
         std::equal(a.data.begin(), a.data.begin() + a.len, b.data.begin());
}

TEST(FaultSpec, ParsesEveryNameAndRefusesBadOnes) {
  FaultRates r;
  char err[200];
  ASSERT_EQ(parse_fault_spec("drop=0.01,dup=0.02,reorder=0.03,corrupt=0.04,error=0.001,"
                             "busoff=0.0005,cut=0.05",
                             r, err, sizeof err),
            Status::kOk)
      << err;
  EXPECT_DOUBLE_EQ(r.drop, 0.01);
  EXPECT_DOUBLE_EQ(r.dup, 0.02);
  EXPECT_DOUBLE_EQ(r.reorder, 0.03);
  EXPECT_DOUBLE_EQ(r.corrupt, 0.04);
  EXPECT_DOUBLE_EQ(r.error, 0.001);
  EXPECT_DOUBLE_EQ(r.busoff, 0.0005);
  EXPECT_DOUBLE_EQ(r.cut, 0.05);
  EXPECT_TRUE(r.any());
  ASSERT_EQ(parse_fault_spec("", r, err, sizeof err), Status::kOk);
  EXPECT_FALSE(r.any());
  ASSERT_EQ(parse_fault_spec("cut=1", r, err, sizeof err), Status::kOk);
  EXPECT_DOUBLE_EQ(r.cut, 1.0);
  const struct {
    const char* spec;
    const char* says;
  } bad[] = {{"drop", "missing '='"},        {"drop=", "bad rate"},
             {"drop=x", "not a number"},     {"drop=0.1x", "not a number"},
             {"drop=1.5", "outside [0, 1]"}, {"drop=-0.1", "outside [0, 1]"},
             {"lose=0.1", "unknown fault"},  {"drop=0.1,,dup=0.1", "empty item"},
             {"drop=nan", "not a number"},   {"drop=0.1,", "empty item"}};
  for (const auto& b : bad) {
    FaultRates keep;
    keep.drop = 0.5;
    EXPECT_EQ(parse_fault_spec(b.spec, keep, err, sizeof err), Status::kInvalidArgument) << b.spec;
    EXPECT_NE(std::string(err).find(b.says), std::string::npos) << b.spec << ": " << err;
    EXPECT_DOUBLE_EQ(keep.drop, 0.5) << "untouched on error";
  }
}

TEST(FaultInjector, ZeroRatesPassEverythingThrough) {
  const auto in = stream(3, 120, false);
  SpanFrameSource src(in);
  FaultInjector inj(src, kDefaultCfg(), FaultRates{}, 1);
  const auto out = drain(inj);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_TRUE(same(in[i].frame, out[i].frame));
    EXPECT_EQ(in[i].t_us, out[i].t_us);
  }
  EXPECT_EQ(inj.counters().scans, 3u);
  EXPECT_EQ(inj.counters().scans_damaged, 0u);
  ASSERT_EQ(inj.scans().size(), 3u);
  EXPECT_EQ(inj.scans()[2].scan_seq, 2);
}

TEST(FaultInjector, SameSeedSameFaultsOtherSeedOthers) {
  const auto in = stream(6, 200, true);
  FaultRates r;
  r.drop = r.dup = r.reorder = r.corrupt = 0.05;
  r.error = r.busoff = 0.01;
  r.cut = 0.3;
  std::vector<can::TimedCanFrame> out[3];
  const std::uint64_t seeds[3] = {5, 5, 6};
  for (int k = 0; k < 3; ++k) {
    SpanFrameSource src(in);
    FaultInjector inj(src, kDefaultCfg(), r, seeds[k]);
    out[k] = drain(inj);
  }
  ASSERT_EQ(out[0].size(), out[1].size());
  for (std::size_t i = 0; i < out[0].size(); ++i) EXPECT_TRUE(same(out[0][i].frame, out[1][i].frame));
  bool differ = out[0].size() != out[2].size();
  for (std::size_t i = 0; !differ && i < out[0].size(); ++i) differ = !same(out[0][i].frame, out[2][i].frame);
  EXPECT_TRUE(differ);
}

TEST(FaultInjector, EachFaultAlone) {
  const auto in = stream(2, 50, false);  // 2 x 52 frames
  const auto run = [&in](FaultRates r, std::uint64_t seed = 3) {
    SpanFrameSource src(in);
    FaultInjector inj(src, kDefaultCfg(), r, seed);
    auto out = drain(inj);
    return std::make_pair(out, inj.counters());
  };
  FaultRates r;
  r.drop = 1;
  auto [dropped, cd] = run(r);
  EXPECT_TRUE(dropped.empty());
  EXPECT_EQ(cd.dropped, in.size());
  EXPECT_EQ(cd.scans_damaged, 2u);

  r = {};
  r.dup = 1;
  auto [dup, cdup] = run(r);
  ASSERT_EQ(dup.size(), 2 * in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_TRUE(same(dup[2 * i].frame, in[i].frame));
    EXPECT_TRUE(same(dup[2 * i + 1].frame, in[i].frame));
  }
  EXPECT_EQ(cdup.duplicated, in.size());

  r = {};
  r.reorder = 1;  // every held frame goes out after the next: pairs swapped
  auto [ro, cro] = run(r);
  ASSERT_EQ(ro.size(), in.size());
  EXPECT_TRUE(same(ro[0].frame, in[1].frame));
  EXPECT_TRUE(same(ro[1].frame, in[0].frame));
  EXPECT_TRUE(same(ro[2].frame, in[3].frame));
  for (std::size_t i = 1; i < ro.size(); ++i) EXPECT_GE(ro[i].t_us, ro[i - 1].t_us) << "time order kept";

  r = {};
  r.corrupt = 1;
  auto [co, cco] = run(r);
  ASSERT_EQ(co.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(co[i].frame.id, in[i].frame.id);
    EXPECT_FALSE(same(co[i].frame, in[i].frame)) << "bits flipped in frame " << i;
  }
  EXPECT_EQ(cco.corrupted, in.size());

  r = {};
  r.error = 1;
  auto [er, cer] = run(r);
  ASSERT_EQ(er.size(), 2 * in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_TRUE(er[2 * i].frame.error);
    EXPECT_TRUE(same(er[2 * i + 1].frame, in[i].frame));
  }
  EXPECT_EQ(cer.scans_damaged, 0u) << "error frames alone damage nothing";

  r = {};
  r.cut = 1;
  auto [cu, ccu] = run(r);
  EXPECT_EQ(ccu.scans_cut, 2u);
  for (const auto& f : cu) {
    EXPECT_NE(protocol::classify(kDefaultCfg(), f.frame), protocol::MessageKind::kScanEnd);
  }
  EXPECT_EQ(cu.size() + ccu.frames_cut, in.size());

  r = {};
  r.busoff = 1;  // every frame starts a bus-off episode: nothing but error frames get through
  auto [bo, cbo] = run(r);
  for (const auto& f : bo) EXPECT_TRUE(f.frame.error);
  EXPECT_GT(cbo.bus_offs, 0u);
  EXPECT_EQ(cbo.frames_lost_bus_off, in.size());
}

TEST(FaultInjector, RecordsWhichScansItTouched) {
  const auto in = stream(40, 30, false);
  FaultRates r;
  r.drop = 0.01;
  SpanFrameSource src(in);
  FaultInjector inj(src, kDefaultCfg(), r, 9);
  const auto out = drain(inj);
  ASSERT_EQ(inj.scans().size(), 40u);
  std::uint32_t damaged = 0;
  for (const ScanFaults& s : inj.scans()) damaged += (s.faults & fault::kDropped) ? 1u : 0u;
  EXPECT_EQ(damaged, inj.counters().scans_damaged);
  EXPECT_GT(damaged, 0u);
  EXPECT_EQ(out.size() + inj.counters().dropped, in.size());
}

TEST(ReplayCanBus, AsFastAsPossibleMovesTheClockToEachFrame) {
  const auto in = stream(1, 5, false);
  SpanFrameSource src(in);
  bus::ManualClock clock;
  ReplayCanBus bus(src, clock);
  ASSERT_EQ(bus.prime(), Status::kOk);
  EXPECT_EQ(bus.next_recorded_us(), in[0].t_us);
  for (const auto& want : in) {
    bus::CanFrame f;
    std::uint64_t t = 0;
    ASSERT_EQ(bus.receive(f, t), Status::kOk);
    EXPECT_TRUE(same(f, want.frame));
    EXPECT_EQ(t, want.t_us);
    EXPECT_EQ(clock.now_us(), want.t_us);
  }
  bus::CanFrame f;
  std::uint64_t t = 0;
  EXPECT_EQ(bus.receive(f, t), Status::kWouldBlock);
  EXPECT_TRUE(bus.finished());
  EXPECT_EQ(bus.source_status(), Status::kOk);
  EXPECT_EQ(bus.counters().rx_frames, in.size());
  EXPECT_EQ(bus.send(f), Status::kOk);
}

TEST(ReplayCanBus, RecordedPacingWaitsForEachFrame) {
  const auto in = stream(1, 3, false);  // frames 100 us apart
  SpanFrameSource src(in);
  bus::ManualClock wall(50'000'000);
  ReplayCanBus bus(src, wall, Pacing::kRecorded);
  bus::CanFrame f;
  std::uint64_t t = 0;
  ASSERT_EQ(bus.receive(f, t), Status::kOk);  // the first frame sets the offset
  EXPECT_EQ(t, 50'000'000u);
  EXPECT_EQ(bus.receive(f, t), Status::kWouldBlock);
  EXPECT_EQ(bus.next_due_us(), 50'000'100u);
  wall.advance_us(99);
  EXPECT_EQ(bus.receive(f, t), Status::kWouldBlock);
  wall.advance_us(1);
  ASSERT_EQ(bus.receive(f, t), Status::kOk);
  EXPECT_TRUE(same(f, in[1].frame));
  EXPECT_EQ(t, 50'000'100u);
}

TEST(ReplayCanBus, FiltersLikeARealBus) {
  std::vector<can::TimedCanFrame> in = stream(1, 3, false);
  bus::CanFrame foreign;
  foreign.id = 0x123;
  foreign.len = 1;
  in.insert(in.begin() + 1, {foreign, in[0].t_us});
  in.insert(in.begin() + 2, {can::make_error_frame(can::err::kProt), in[0].t_us});
  SpanFrameSource src(in);
  bus::ManualClock clock;
  ReplayCanBus bus(src, clock);
  const can::CanFilter ours{0x300, 0x7FC, false};
  ASSERT_EQ(bus.set_filters(Span<const can::CanFilter>(&ours, 1)), Status::kOk);
  std::vector<bus::CanFrame> got;
  bus::CanFrame f;
  std::uint64_t t;
  while (bus.receive(f, t) == Status::kOk) got.push_back(f);
  EXPECT_EQ(got.size(), in.size() - 1);
  EXPECT_EQ(bus.filtered(), 1u);
  EXPECT_EQ(bus.counters().error_frames, 1u) << "error frames bypass filters";
}

class LogFiles : public ::testing::Test {
 protected:
  std::string path(const char* name) {
    return ::testing::TempDir() + "levelscan_replay_" + name;
  }
  void write(const std::string& p, const char* text) {
    std::FILE* f = std::fopen(p.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(text, f);
    std::fclose(f);
  }
};

TEST_F(LogFiles, ReadsWhatLogWriterWrote) {
  const auto in = stream(2, 20, true);
  const std::string p = path("rt.log");
  LogWriter w;
  ASSERT_EQ(w.open(p.c_str()), Status::kOk);
  LogRecord rec;
  ASSERT_EQ(rec.set_interface("vcan3"), Status::kOk);
  for (const auto& f : in) {
    rec.frame = f.frame;
    rec.t_us = f.t_us;
    ASSERT_EQ(w.write(rec), Status::kOk);
  }
  ASSERT_EQ(w.close(), Status::kOk);
  std::size_t records = 0;
  char err[300];
  ASSERT_EQ(check_log(p.c_str(), records, err, sizeof err), Status::kOk) << err;
  EXPECT_EQ(records, in.size());
  LogFrameSource src;
  ASSERT_EQ(src.open(p.c_str()), Status::kOk);
  const auto out = drain(src);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_TRUE(same(out[i].frame, in[i].frame));
    EXPECT_EQ(out[i].t_us, in[i].t_us);
  }
  EXPECT_STREQ(src.interface_name(), "vcan3");
}

TEST_F(LogFiles, ABadLineIsReportedWithItsNumberAndStopsTheSource) {
  const std::string p = path("bad.log");
  write(p, "# a comment\n(1.000000) can0 300#0000000000000100\n(1.000100) can0 302#00zz\n"
           "(1.000200) can0 302#0000000000000000\n");
  std::size_t records = 0;
  char err[300];
  EXPECT_EQ(check_log(p.c_str(), records, err, sizeof err), Status::kDataLoss);
  EXPECT_NE(std::string(err).find("line 3"), std::string::npos) << err;
  LogFrameSource src;
  ASSERT_EQ(src.open(p.c_str()), Status::kOk);
  can::TimedCanFrame f;
  EXPECT_EQ(src.next(f), Status::kOk);
  EXPECT_EQ(src.next(f), Status::kDataLoss);
  EXPECT_NE(std::string(src.error()).find("line 3"), std::string::npos) << src.error();
  EXPECT_EQ(src.next(f), Status::kDataLoss) << "stays failed";
  // Through the bus: the replay ends and says why.
  LogFrameSource src2;
  ASSERT_EQ(src2.open(p.c_str()), Status::kOk);
  bus::ManualClock clock;
  ReplayCanBus bus(src2, clock);
  bus::CanFrame fr;
  std::uint64_t t;
  while (bus.receive(fr, t) == Status::kOk) {
  }
  EXPECT_TRUE(bus.finished());
  EXPECT_EQ(bus.source_status(), Status::kDataLoss);
}

TEST_F(LogFiles, MissingFileIsNotFound) {
  std::size_t records = 0;
  char err[300];
  EXPECT_EQ(check_log(path("none.log").c_str(), records, err, sizeof err), Status::kNotFound);
  EXPECT_NE(std::string(err).find("cannot open"), std::string::npos);
  LogFrameSource src;
  EXPECT_EQ(src.open(path("none.log").c_str()), Status::kNotFound);
  bus::ManualClock clock;
  ReplayCanBus bus(src, clock);
  EXPECT_EQ(bus.prime(), Status::kDataLoss);
}

TEST_F(LogFiles, EmptyLogIsAnEmptyReplay) {
  const std::string p = path("empty.log");
  write(p, "");
  LogFrameSource src;
  ASSERT_EQ(src.open(p.c_str()), Status::kOk);
  bus::ManualClock clock;
  ReplayCanBus bus(src, clock);
  EXPECT_EQ(bus.prime(), Status::kOutOfRange);
  EXPECT_TRUE(bus.finished());
  EXPECT_EQ(bus.source_status(), Status::kOk);
}

}  // namespace
}  // namespace levelscan::sim
