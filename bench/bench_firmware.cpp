// The firmware's throughput (issue 4): a 200k-point scan pushed as CAN frames through the App's
// receive path (firmware/throughput.hpp: feed_frames, a bus that discards what is sent), as
// classic Points frames (1 point each) and as full PointsFd frames (10 points each):
//   firmware_assemble/*     every frame but ScanEnd: the scan assembler alone
//   firmware_scan_end/*     the ScanEnd frame alone, the rest fed untimed: from the scan-end frame
//                           to the last result frame handed to the bus (analysis + encoding)
//   firmware_total/*        the whole scan
// compared with what classic CAN at 1 Mbit/s and CAN FD at 1 / 5 Mbit/s can carry.
#include <cstdio>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "levelscan/bus/clock.hpp"
#include "levelscan/firmware/app.hpp"
#include "levelscan/firmware/system_clock.hpp"
#include "levelscan/firmware/throughput.hpp"
#include "levelscan/protocol/codec.hpp"
#include "levelscan/protocol/crc32.hpp"
#include "support/bench_report.hpp"
#include "support/can_bus_rate.hpp"
#include "support/plain_pass.hpp"
#include "support/room_scan.hpp"

namespace levelscan::bench {
namespace {

constexpr std::size_t kPoints = 200'000;

/// One scan on the wire: ScanStart, points, ScanEnd (count and CRC-32), all stamped t = 0.
std::vector<can::TimedCanFrame> scan_frames(const CloudView& cloud, bool fd,
                                            const protocol::ProtocolConfig& cfg) {
  std::vector<protocol::PointMm> pts;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    Result<protocol::PointMm> p = protocol::quantise_point(cloud.x(i), cloud.y(i), cloud.z(i));
    if (p.ok()) pts.push_back(p.value());
  }
  std::vector<can::TimedCanFrame> frames;
  const auto n = static_cast<std::uint32_t>(pts.size());
  protocol::ScanStart start;
  start.scan_seq = 1;
  start.point_count = n;
  start.points_fd = fd;
  start.axis_hint = protocol::AxisHint::kX;
  frames.push_back({protocol::encode_scan_start(cfg, start), 0});
  protocol::Crc32 crc;
  for (const protocol::PointMm& p : pts) {
    std::uint8_t b[6];
    protocol::point_bytes(p, b);
    crc.update(b, sizeof b);
  }
  if (fd) {
    for (std::uint32_t i = 0; i < n; i += protocol::kPointsPerFdFrame) {
      protocol::PointsFdFrame f;
      f.start_index = i;
      f.count = static_cast<std::uint8_t>(std::min<std::uint32_t>(protocol::kPointsPerFdFrame, n - i));
      for (std::uint8_t k = 0; k < f.count; ++k) f.points[k] = pts[i + k];
      frames.push_back({protocol::encode_points_fd(cfg, f).value(), 0});
    }
  } else {
    for (std::uint32_t i = 0; i < n; ++i) {
      frames.push_back({protocol::encode_points(cfg, {static_cast<std::uint16_t>(i & 0xFFFFu), pts[i]}), 0});
    }
  }
  protocol::ScanEnd end;
  end.scan_seq_lo = 1;
  end.point_count = n;
  end.points_crc32 = crc.value();
  frames.push_back({protocol::encode_scan_end(cfg, end), 0});
  return frames;
}

firmware::FirmwareConfig config() {
  firmware::FirmwareConfig cfg;  // 256k-point capacities, FD accepted, default forward view
  cfg.heartbeat_period_us = 0;
  return cfg;
}

enum class Part { kAssemble, kScanEnd, kTotal };

void feed(benchmark::State& state, const std::string& name, bool fd, Part part) {
  const firmware::FirmwareConfig cfg = config();
  const std::vector<can::TimedCanFrame> frames =
      scan_frames(cached_room_scan(kPoints).view(), fd, cfg.protocol);
  const Span<const can::TimedCanFrame> all{frames.data(), frames.size()};
  const Span<const can::TimedCanFrame> body{frames.data(), frames.size() - 1};
  const Span<const can::TimedCanFrame> end{frames.data() + frames.size() - 1, 1};
  firmware::DiscardingCanBus bus(true);
  bus::ManualClock clock(0);
  firmware::MonotonicClock stopwatch;
  firmware::App app(cfg, bus, clock);
  app.set_stopwatch(&stopwatch);
  if (app.start() != Status::kOk) {
    state.SkipWithError("App::start failed");
    return;
  }
  const firmware::FeedReport warm = firmware::feed_frames(app, all);
  if (warm.scans_published != 1) {
    state.SkipWithError("the scan was not published");
    return;
  }
  IterationTimes times(name);
  firmware::FeedReport r;
  for (auto _ : state) {
    if (part == Part::kScanEnd) {
      state.PauseTiming();
      (void)firmware::feed_frames(app, body);
      state.ResumeTiming();
    }
    times.start();
    r = firmware::feed_frames(app, part == Part::kAssemble ? body : part == Part::kScanEnd ? end : all);
    times.stop();
    if (part == Part::kAssemble) {  // complete the scan untimed, so the next one starts clean
      state.PauseTiming();
      (void)firmware::feed_frames(app, end);
      state.ResumeTiming();
    }
  }
  state.counters["frames"] = static_cast<double>(part == Part::kScanEnd ? 1 : r.frames);
  state.counters["sent"] = static_cast<double>(r.frames_sent);
  state.counters["max_latency_ms_wall"] = app.counters().max_latency_us * 1e-3;
  state.counters["fw_ws_MiB"] = static_cast<double>(app.workspace_bytes()) / (1024.0 * 1024.0);
  times.publish(state, frames.size() > 2 ? cached_room_scan(kPoints).size() : 0);
}

void register_all() {
  const std::string base = "plain/points:200000";
  add(base, "", [base](benchmark::State& st) {
    time_plain_pass(st, base, cached_room_scan(kPoints).view());
  });
  for (bool fd : {false, true}) {
    const std::string tag = fd ? "fd:200000" : "classic:200000";
    const struct {
      const char* what;
      Part part;
    } parts[] = {{"firmware_assemble/", Part::kAssemble},
                 {"firmware_scan_end/", Part::kScanEnd},
                 {"firmware_total/", Part::kTotal}};
    for (const auto& p : parts) {
      const std::string name = p.what + tag;
      const Part part = p.part;
      add(name, base, [name, fd, part](benchmark::State& st) { feed(st, name, fd, part); });
    }
  }
  const FrameRate classic = classic_rate(8, 1e6);
  const FrameRate fd = fd_rate(64, 1e6, 5e6);
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "bus capacity (points/s, no stuff bits .. most stuff bits): classic CAN 1 Mbit/s, "
                "Points 1 point/8-byte frame: %.0f .. %.0f; CAN FD 1/5 Mbit/s, PointsFd 10 "
                "points/64-byte frame: %.0f .. %.0f. A 200k-point scan takes %.1f .. %.1f s "
                "(classic) or %.2f .. %.2f s (FD) on the bus.",
                classic.best_per_s, classic.worst_per_s, 10 * fd.best_per_s, 10 * fd.worst_per_s,
                2e5 / classic.best_per_s, 2e5 / classic.worst_per_s, 2e5 / (10 * fd.best_per_s),
                2e5 / (10 * fd.worst_per_s));
  add_note(buf);
  add_note("firmware_*: Mpoints/s of firmware_assemble is the assembler's rate; firmware_scan_end "
           "is the time from the ScanEnd frame to the last result frame handed to the bus.");
}

}  // namespace
}  // namespace levelscan::bench

LEVELSCAN_BENCH_MAIN(register_all, "bench_firmware")
