// Bytes -> a timed sequence of frames and polls -> ScanAssembler. The bytes drive a small sender
// that mostly speaks the protocol (starts, in-order points, ends with the right CRC) and mixes in
// what a bad bus does: gaps, repeats, wrong counts and CRCs, foreign ids, raw garbage frames,
// error frames, silence, clock steps back. After every call:
//  - at most two events; a completion carries exactly the announced count, <= capacity;
//  - the completed scan's points are the ones sent (their CRC-32 is the one ScanEnd carried);
//  - every scan started is completed, dropped (counted by reason), or still receiving;
//  - every frame offered is counted (frames_in).
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <cstdint>
#include <vector>

#include "../fuzz_check.hpp"
#include "frame_source.hpp"
#include "levelscan/protocol/codec.hpp"
#include "levelscan/protocol/crc32.hpp"
#include "levelscan/protocol/scan_assembler.hpp"

namespace {

using levelscan::bus::CanFrame;
using namespace levelscan::protocol;

constexpr std::uint32_t kMaxCapacity = 256;

struct Sender {  // what a well-behaved rangefinder would send next
  std::uint16_t seq = 0;
  std::uint32_t announced = 0;
  std::uint32_t sent = 0;
  Crc32 crc;
};

PointMm take_point(FuzzedDataProvider& in) {
  PointMm p;
  p.x_mm = in.ConsumeIntegral<std::int16_t>();
  p.y_mm = in.ConsumeIntegral<std::int16_t>();
  p.z_mm = in.ConsumeIntegral<std::int16_t>();
  return p;
}

void crc_point(Crc32& crc, const PointMm& p) {
  std::uint8_t b[kPointBytes];
  point_bytes(p, b);
  crc.update(b, kPointBytes);
}

/// The CRC the assembler's scan must carry: recomputed from the metres it hands out.
std::uint32_t crc_of_view(const ScanView& v) {
  Crc32 crc;
  for (std::uint32_t i = 0; i < v.count; ++i) {
    const levelscan::Result<PointMm> p =
        quantise_point(v.xyz[3 * i], v.xyz[3 * i + 1], v.xyz[3 * i + 2]);
    FUZZ_CHECK(p.ok(), "scan points are on the wire grid");
    crc_point(crc, *p);
  }
  return crc.value();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  ProtocolConfig cfg;
  cfg.fd = in.ConsumeBool();
  cfg.extended_ids = in.ConsumeBool();
  const std::uint32_t capacity = in.ConsumeIntegralInRange<std::uint32_t>(1, kMaxCapacity);
  const std::uint32_t timeout_us = in.ConsumeIntegralInRange<std::uint32_t>(1, 500'000);
  static std::array<float, 3 * kMaxCapacity> buffer;
  ScanAssembler a(cfg, buffer.data(), capacity, timeout_us);
  FUZZ_CHECK(a.status() == levelscan::Status::kOk, "valid config");

  Sender s;
  std::uint64_t t_us = 1'000'000;
  std::uint32_t offered = 0;
  ScanEnd last_end;
  while (in.remaining_bytes() > 0) {
    const auto op = in.ConsumeIntegral<std::uint8_t>();
    // Time: mostly small steps, sometimes a long silence, sometimes a step back.
    const auto dt = in.ConsumeIntegral<std::uint16_t>();
    if ((op & 0xF0u) == 0xF0u) {
      t_us -= dt < t_us ? dt : 0;
    } else {
      t_us += (op & 0x80u) != 0 ? std::uint64_t{dt} * 16u : dt / 64u;
    }
    CanFrame f;
    bool have_frame = true;
    switch (op % 9u) {
      case 0: {  // ScanStart, small counts mostly
        ScanStart m;
        m.scan_seq = ++s.seq;
        m.point_count = in.ConsumeBool() ? in.ConsumeIntegralInRange<std::uint32_t>(0, 40)
                                         : in.ConsumeIntegralInRange<std::uint32_t>(0, kMaxPointCount);
        m.points_fd = cfg.fd;
        m.axis_hint = static_cast<AxisHint>(in.ConsumeIntegralInRange<std::uint8_t>(0, 3));
        m.protocol_version = in.ConsumeProbability<float>() < 0.9f ? kProtocolVersion
                                                                    : in.ConsumeIntegral<std::uint8_t>();
        s.announced = m.point_count;
        s.sent = 0;
        s.crc.reset();
        f = encode_scan_start(cfg, m);
        break;
      }
      case 1:
      case 2: {  // Points: the next index, or a deliberately wrong one
        PointFrame m;
        const auto skew = in.ConsumeIntegralInRange<std::int8_t>(-2, 2);
        const bool exact = in.ConsumeBool() || skew == 0;
        m.point_index = static_cast<std::uint16_t>(exact ? s.sent : s.sent + static_cast<std::uint32_t>(skew));
        m.point = take_point(in);
        if (exact) {
          ++s.sent;
          crc_point(s.crc, m.point);
        }
        f = encode_points(cfg, m);
        break;
      }
      case 3: {  // PointsFd (only meaningful when cfg.fd; otherwise it is a foreign frame)
        PointsFdFrame m;
        m.start_index = in.ConsumeBool() ? s.sent : in.ConsumeIntegralInRange<std::uint32_t>(0, 300);
        m.count = in.ConsumeIntegralInRange<std::uint8_t>(1, kPointsPerFdFrame);
        const bool exact = m.start_index == s.sent;
        for (std::uint8_t k = 0; k < m.count; ++k) {
          m.points[k] = take_point(in);
          if (exact) crc_point(s.crc, m.points[k]);
        }
        if (exact) s.sent += m.count;
        const levelscan::Result<CanFrame> r = encode_points_fd(cfg, m);
        FUZZ_CHECK(r.ok(), "PointsFd encodes");
        f = *r;
        break;
      }
      case 4: {  // ScanEnd: right, or with one field wrong
        ScanEnd m;
        m.scan_seq_lo = static_cast<std::uint8_t>(s.seq & 0xFFu);
        m.point_count = s.announced;
        m.points_crc32 = s.crc.value();
        switch (in.ConsumeIntegralInRange<int>(0, 5)) {
          case 1: m.scan_seq_lo = in.ConsumeIntegral<std::uint8_t>(); break;
          case 2: m.point_count = in.ConsumeIntegralInRange<std::uint32_t>(0, kMaxPointCount); break;
          case 3: m.points_crc32 = in.ConsumeIntegral<std::uint32_t>(); break;
          default: break;
        }
        f = encode_scan_end(cfg, m);
        break;
      }
      case 5:  // any frame at all
        f = levelscan::fuzz::take_frame(in);
        break;
      case 6:  // an error frame
        f.error = true;
        f.id = in.ConsumeIntegral<std::uint32_t>() & levelscan::bus::kExtIdMask;
        f.len = 8;
        break;
      case 7: {  // one of our frames with one byte changed (corruption the CRC or checks catch)
        f = encode_points(cfg, PointFrame{static_cast<std::uint16_t>(s.sent), take_point(in)});
        f.data[in.ConsumeIntegralInRange<std::size_t>(0, 7)] ^= in.ConsumeIntegral<std::uint8_t>();
        f.len = in.ConsumeBool() ? f.len : in.ConsumeIntegralInRange<std::uint8_t>(0, 8);
        break;
      }
      default:  // the poll loop's timer
        have_frame = false;
        break;
    }
    if (have_frame && classify(cfg, f) == MessageKind::kScanEnd) {
      const levelscan::Result<ScanEnd> end = decode_scan_end(f);  // whichever op made it
      if (end.ok()) last_end = *end;
    }
    const AssemblerEvents ev = have_frame ? a.consume(f, t_us) : a.poll(t_us);
    if (have_frame) ++offered;

    FUZZ_CHECK(ev.count <= ev.events.size(), "at most two events");
    const AssemblerCounters& c = a.counters();
    FUZZ_CHECK(c.frames_in == offered, "every frame counted in frames_in");
    std::uint64_t by_reason = 0;
    for (std::uint32_t d : c.drops) by_reason += d;
    FUZZ_CHECK(by_reason == c.scans_dropped, "drops by reason add up to scans_dropped");
    FUZZ_CHECK(c.drops[0] == 0, "no drop without a reason");
    FUZZ_CHECK(std::uint64_t{c.scans_started} ==
                   std::uint64_t{c.scans_completed} + c.scans_dropped + (a.receiving() ? 1u : 0u),
               "every scan started is completed, dropped or still receiving");
    FUZZ_CHECK(std::uint64_t{c.frames_unknown} + c.frames_malformed + c.frames_stray +
                       c.frames_bus_error <=
                   c.frames_in,
               "frame counters never exceed frames_in");
    for (std::uint8_t i = 0; i < ev.count; ++i) {
      const AssemblerEvent& e = ev.events[i];
      if (e.kind == AssemblerEvent::Kind::kScanDropped) {
        FUZZ_CHECK(e.reason != DropReason::kNone, "a drop has a reason");
        FUZZ_CHECK(e.points_received <= capacity, "never more points than capacity");
      } else {
        FUZZ_CHECK(e.reason == DropReason::kNone, "a completion has no drop reason");
        const ScanView v = a.scan();
        FUZZ_CHECK(v.count == e.points_received, "view count is the event's");
        FUZZ_CHECK(v.count <= capacity, "never more points than capacity");
        FUZZ_CHECK(v.count == last_end.point_count, "complete scans hold the announced count");
        FUZZ_CHECK(v.scan_seq == e.scan_seq && (v.scan_seq & 0xFFu) == last_end.scan_seq_lo,
                   "the completed scan is the one ScanEnd named");
        FUZZ_CHECK(v.xyz == buffer.data(), "the scan lives in the caller's buffer");
        FUZZ_CHECK(crc_of_view(v) == last_end.points_crc32, "the completed points are the ones sent");
      }
    }
    if (a.receiving()) FUZZ_CHECK(a.scan().count == 0, "no stale scan while a new one runs");
  }
  HeartbeatCounters hb;
  a.fill(hb);
  FUZZ_CHECK(hb.scans_dropped == a.counters().scans_dropped, "heartbeat mirrors counters");
  return 0;
}
