#pragma once
/// One scan as the rangefinder sends it on the bus: ScanStart, the points (one per classic Points
/// frame, or ten per PointsFd frame), ScanEnd with the count and the CRC-32 of the points' wire
/// bytes; each frame stamped when it has gone over the bus (bus_timing.hpp) or at a fixed rate.
#include <cstdint>
#include <functional>
#include <string>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/protocol/messages.hpp"
#include "levelscan/protocol/protocol_config.hpp"
#include "levelscan/sim/candump.hpp"

namespace levelscan::tools {

struct RecordOptions {
  protocol::ProtocolConfig cfg;  ///< cfg.fd: points in PointsFd frames
  std::uint16_t scan_seq = 0;
  protocol::AxisHint axis_hint = protocol::AxisHint::kX;
  std::string interface = "can0";
  std::uint64_t t0_us = 0;               ///< timestamp of the start of ScanStart
  std::uint32_t nominal_bps = 1'000'000;  ///< arbitration (classic) bit rate
  std::uint32_t data_bps = 5'000'000;     ///< CAN FD data-phase bit rate (with BRS)
  double rate_hz = 0;                     ///< > 0: frames at this fixed rate instead
  std::uint32_t decimate = 1;             ///< keep every Nth point
};

/// What was sent.
struct RecordSummary {
  std::uint32_t points = 0, frames = 0, point_frames = 0;
  std::uint32_t crc32 = 0;
  std::uint64_t first_us = 0, last_us = 0;  ///< timestamps of the first and last frame
};

/// Receives each log line's record in order; a non-kOk return stops the recording.
using RecordSink = std::function<Status(const sim::LogRecord&)>;

/// Sends `cloud` (metres) to `sink`. kOutOfRange with `error` naming the point when one lies
/// beyond the wire's +-32.767 m or the cloud has more points than ScanStart can announce;
/// kInvalidArgument for a bad config, interface name or rate.
Status record_scan(const CloudView& cloud, const RecordOptions& opt, const RecordSink& sink,
                   RecordSummary& out, std::string& error);

}  // namespace levelscan::tools
