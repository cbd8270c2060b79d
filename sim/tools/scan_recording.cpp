#include "scan_recording.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bus_timing.hpp"
#include "levelscan/protocol/codec.hpp"
#include "levelscan/protocol/crc32.hpp"

namespace levelscan::tools {

namespace {

/// Stamps frames: each when its last bit has gone (bus timing) or at a fixed rate.
class Clock {
 public:
  explicit Clock(const RecordOptions& o) : o_(o), t_ns_(o.t0_us * 1000u) {}
  std::uint64_t stamp(const bus::CanFrame& f) {
    if (o_.rate_hz > 0) {
      ++frames_;
      t_ns_ = o_.t0_us * 1000u +
              static_cast<std::uint64_t>(std::llround(static_cast<double>(frames_) * 1e9 / o_.rate_hz));
    } else {
      t_ns_ += frame_time_ns(f, o_.nominal_bps, o_.data_bps);
    }
    return t_ns_ / 1000u;
  }

 private:
  const RecordOptions& o_;
  std::uint64_t t_ns_;
  std::uint64_t frames_ = 0;
};

}  // namespace

Status record_scan(const CloudView& cloud, const RecordOptions& opt, const RecordSink& sink,
                   RecordSummary& out, std::string& error) {
  out = RecordSummary{};
  if (protocol::validate(opt.cfg) != Status::kOk) {
    error = "--base-id/--node: the node's ids do not fit " +
            std::string(opt.cfg.extended_ids ? "29" : "11") + " bits";
    return Status::kInvalidArgument;
  }
  if (opt.decimate == 0 || !(opt.rate_hz >= 0) || !std::isfinite(opt.rate_hz) ||
      (opt.rate_hz == 0 && (opt.nominal_bps == 0 || (opt.cfg.fd && opt.data_bps == 0)))) {
    error = "bad --decimate, --rate-hz or bit rate";
    return Status::kInvalidArgument;
  }
  sim::LogRecord rec;
  if (rec.set_interface(opt.interface) != Status::kOk) {
    error = "--iface '" + opt.interface + "': not a valid interface name (1-15 characters)";
    return Status::kInvalidArgument;
  }
  const std::size_t kept = (cloud.size() + opt.decimate - 1) / opt.decimate;
  if (kept > protocol::kMaxPointCount) {
    error = std::to_string(kept) + " points: more than ScanStart can announce (" +
            std::to_string(protocol::kMaxPointCount) + ")";
    return Status::kOutOfRange;
  }
  // Quantise first: a point the wire cannot carry fails the whole recording before any output.
  std::vector<protocol::PointMm> wire;
  wire.reserve(kept);
  for (std::size_t i = 0; i < cloud.size(); i += opt.decimate) {
    const Result<protocol::PointMm> q = protocol::quantise_point(cloud.x(i), cloud.y(i), cloud.z(i));
    if (!q.ok()) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "point %zu (%g, %g, %g m) is outside the wire's +-32.767 m",
                    i, static_cast<double>(cloud.x(i)), static_cast<double>(cloud.y(i)),
                    static_cast<double>(cloud.z(i)));
      error = buf;
      return Status::kOutOfRange;
    }
    wire.push_back(*q);
  }
  const auto n = static_cast<std::uint32_t>(wire.size());

  Clock clock(opt);
  protocol::Crc32 crc;
  const auto send = [&](const bus::CanFrame& f) {
    rec.frame = f;
    rec.t_us = clock.stamp(f);
    if (out.frames == 0) out.first_us = rec.t_us;
    out.last_us = rec.t_us;
    ++out.frames;
    return sink(rec);
  };

  protocol::ScanStart start;
  start.scan_seq = opt.scan_seq;
  start.point_count = n;
  start.points_fd = opt.cfg.fd;
  start.axis_hint = opt.axis_hint;
  LEVELSCAN_TRY(send(protocol::encode_scan_start(opt.cfg, start)));

  std::uint8_t bytes[protocol::kPointBytes];
  if (opt.cfg.fd) {
    for (std::uint32_t i = 0; i < n; i += protocol::kPointsPerFdFrame) {
      protocol::PointsFdFrame m;
      m.start_index = i;
      m.count = static_cast<std::uint8_t>(std::min<std::uint32_t>(protocol::kPointsPerFdFrame, n - i));
      for (std::uint8_t k = 0; k < m.count; ++k) {
        m.points[k] = wire[i + k];
        protocol::point_bytes(wire[i + k], bytes);
        crc.update(bytes, sizeof bytes);
      }
      const Result<bus::CanFrame> f = protocol::encode_points_fd(opt.cfg, m);
      if (!f.ok()) {
        error = "cannot encode PointsFd at point " + std::to_string(i);
        return f.status();
      }
      LEVELSCAN_TRY(send(*f));
      ++out.point_frames;
    }
  } else {
    for (std::uint32_t i = 0; i < n; ++i) {
      protocol::PointFrame m;
      m.point_index = static_cast<std::uint16_t>(i & 0xFFFFu);
      m.point = wire[i];
      protocol::point_bytes(wire[i], bytes);
      crc.update(bytes, sizeof bytes);
      LEVELSCAN_TRY(send(protocol::encode_points(opt.cfg, m)));
      ++out.point_frames;
    }
  }

  protocol::ScanEnd end;
  end.scan_seq_lo = static_cast<std::uint8_t>(opt.scan_seq & 0xFFu);
  end.point_count = n;
  end.points_crc32 = crc.value();
  LEVELSCAN_TRY(send(protocol::encode_scan_end(opt.cfg, end)));
  out.points = n;
  out.crc32 = end.points_crc32;
  return Status::kOk;
}

}  // namespace levelscan::tools
