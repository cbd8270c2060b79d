#pragma once
/// The values each levelscan message carries, in physical units. Wire layouts (all little-endian,
/// Intel bit numbering, bit = byte * 8 + bit-in-byte) are in levelscan.dbc and restated here.
/// Encoders round to the resolution and saturate at the range ends; NaN encodes as 0.
///
/// | offset | message     | len   | signals (start|bits, resolution, range)                      |
/// |--------|-------------|-------|--------------------------------------------------------------|
/// | 0x00   | ScanStart   | 8     | scan_seq 0|16; point_count 16|24 [0, 16777215];              |
/// |        |             |       | points_fd 40|1; axis_hint 41|2 (0 X, 1 Y, 2 Z, 3 none);       |
/// |        |             |       | protocol_version 48|8 (must be 1)                            |
/// | 0x01   | ScanEnd     | 8     | point_count 0|24; scan_seq_lo 24|8; points_crc32 32|32       |
/// | 0x02   | Points      | 8     | point_index 0|16 (index mod 65536); point_x/y/z 16/32/48|16  |
/// |        |             |       | signed, 1 mm, [-32.768, 32.767] m                            |
/// | 0x03   | PointsFd    | 12-64 | start_index 0|24; points_in_frame 24|8 [1, 10];              |
/// |        |             |       | pointK_x/y/z at 32 + 48 K (+0/+16/+32), 16 signed, 1 mm      |
/// | 0x10   | Summary     | 8     | scan_seq 0|16; scan_status 16|8; flags 24..30;               |
/// |        |             |       | plane_count 32|12; drop_reason 44|4; processing_time 48|16   |
/// |        |             |       | 0.1 ms [0, 6553.5] ms                                         |
/// | 0x11   | WallResult  | 8     | wall_found 0|1; wall_area 1|20 0.001 m2 [0, 1048.575];       |
/// |        |             |       | wall_level 21|16 s 1 mm; wall_width 37|13, wall_height 50|13 |
/// |        |             |       | 0.01 m [0, 81.91]                                            |
/// | 0x12   | DoorResult  | 8     | door_page 0|4 (mux); door_kind 4|2; page 0: door_area 8|20   |
/// |        |             |       | 0.001 m2, door_level 28|16 s 1 mm, door_width 44|10,         |
/// |        |             |       | door_height 54|10 0.01 m [0, 10.23]; page 1: door_center_u   |
/// |        |             |       | 8|16 s 1 mm, door_center_v 24|16 s 1 mm, door_plane 40|16     |
/// | 0x13   | PlaneResult | 8     | plane_index 0|12; plane_axis 12|2; plane_area 14|20 0.001 m2 |
/// |        |             |       | plane_level 34|16 s 1 mm; plane_std 50|14 0.1 mm [0, 1.6383] |
/// | 0x14   | PlaneDetail | 8     | plane_index 0|12; plane_points 12|24; plane_mean 36|16 s 1 mm|
/// | 0x15   | PlaneExtent | 8     | plane_index 0|12; plane_u_min 12|13, plane_v_min 25|13,      |
/// |        |             |       | plane_u_max 38|13, plane_v_max 51|13 s 0.01 m [-40.96, 40.95]|
/// | 0x1F   | Heartbeat   | 8     | hb_page 0|4 (mux 0..5); node_state 4|4; alive_counter 8|8;   |
/// |        |             |       | three saturating u16 counters per page at 16, 32, 48         |
#include <array>
#include <cstdint>

#include "levelscan/core/results.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/protocol/protocol_config.hpp"

namespace levelscan::protocol {

/// Points carried per PointsFd frame (4 header bytes + 10 * 6 = 64).
inline constexpr std::uint8_t kPointsPerFdFrame = 10;
/// Bytes of one encoded point (x, y, z as little-endian int16 mm); the CRC runs over these.
inline constexpr std::uint8_t kPointBytes = 6;
/// The largest point count ScanStart/ScanEnd can carry (24 bits).
inline constexpr std::uint32_t kMaxPointCount = 0xFFFFFFu;

/// Which axis the rangefinder suggests scanning along (ScanStart.axis_hint).
enum class AxisHint : std::uint8_t { kX = 0, kY = 1, kZ = 2, kNone = 3 };

/// ScanStart: a scan of point_count points follows.
struct ScanStart {
  std::uint16_t scan_seq = 0;
  std::uint32_t point_count = 0;  ///< [0, 16777215]
  bool points_fd = false;         ///< informational: the sender will use PointsFd frames
  AxisHint axis_hint = AxisHint::kNone;
  std::uint8_t protocol_version = kProtocolVersion;
};

/// ScanEnd: closes the scan; point_count must match ScanStart and points_crc32 the received bytes.
struct ScanEnd {
  std::uint8_t scan_seq_lo = 0;   ///< low 8 bits of ScanStart.scan_seq
  std::uint32_t point_count = 0;  ///< [0, 16777215]
  std::uint32_t points_crc32 = 0;  ///< CRC-32 (IEEE) over every point's 6 bytes, index order
};

/// A point as carried on the wire: 1 mm, [-32.768, 32.767] m per axis.
struct PointMm {
  std::int16_t x_mm = 0, y_mm = 0, z_mm = 0;
  friend constexpr bool operator==(const PointMm& a, const PointMm& b) {
    return a.x_mm == b.x_mm && a.y_mm == b.y_mm && a.z_mm == b.z_mm;
  }
};

/// Points (classic): one point; point_index is the point's index modulo 65536.
struct PointFrame {
  std::uint16_t point_index = 0;
  PointMm point;
};

/// PointsFd: count points starting at start_index (exact, 24 bits).
struct PointsFdFrame {
  std::uint32_t start_index = 0;
  std::uint8_t count = 0;  ///< [1, 10]
  std::array<PointMm, kPointsPerFdFrame> points{};
};

/// Why a scan was dropped whole (Summary.drop_reason, Heartbeat counters). Values are on the wire.
enum class DropReason : std::uint8_t {
  kNone = 0,
  kMalformedFrame = 1,  ///< a frame of the scan had a wrong length or bad field
  kIndexGap = 2,        ///< a point index skipped ahead (lost or reordered frame)
  kIndexRepeat = 3,     ///< a point index went back (duplicated or reordered frame)
  kRestart = 4,         ///< a ScanStart arrived before the previous scan ended
  kCrcMismatch = 5,     ///< ScanEnd's CRC-32 disagrees with the received points
  kCountMismatch = 6,   ///< ScanEnd's count, ScanStart's count and points received disagree
  kSeqMismatch = 7,     ///< ScanEnd's scan_seq_lo is not the running scan's
  kOverCapacity = 8,    ///< more points announced than the assembler's buffer holds
  kTimeout = 9,         ///< frames stopped arriving mid-scan
  kUnsupported = 10,    ///< ScanStart with an unknown protocol_version
};
inline constexpr std::uint8_t kDropReasonCount = 11;

constexpr const char* to_string(DropReason r) {
  switch (r) {
    case DropReason::kNone: return "none";
    case DropReason::kMalformedFrame: return "malformed_frame";
    case DropReason::kIndexGap: return "index_gap";
    case DropReason::kIndexRepeat: return "index_repeat";
    case DropReason::kRestart: return "restart";
    case DropReason::kCrcMismatch: return "crc_mismatch";
    case DropReason::kCountMismatch: return "count_mismatch";
    case DropReason::kSeqMismatch: return "seq_mismatch";
    case DropReason::kOverCapacity: return "over_capacity";
    case DropReason::kTimeout: return "timeout";
    case DropReason::kUnsupported: return "unsupported";
  }
  return "unknown";
}

/// Summary status bits (each its own 1-bit signal, bits 24..30).
struct SummaryFlags {
  bool wall_found = false;
  bool door_found = false;
  bool scan_dropped = false;      ///< this summary reports a scan dropped whole (see drop_reason)
  bool planes_truncated = false;  ///< the plane table hit its capacity or not every row was sent
  bool points_rejected = false;   ///< some points were NaN/Inf, over capacity or unscanned
  bool bus_errors_seen = false;   ///< error frames were seen since the previous summary
  bool rx_overflow_seen = false;  ///< the receive queue overflowed since the previous summary
};

/// Summary: sent once per scan, completed or dropped, before its result frames.
struct Summary {
  std::uint16_t scan_seq = 0;
  Status scan_status = Status::kOk;  ///< the core's (or kDataLoss for a dropped scan)
  SummaryFlags flags;
  std::uint16_t plane_count = 0;         ///< [0, 4095], saturating
  DropReason drop_reason = DropReason::kNone;
  std::uint32_t processing_time_us = 0;  ///< on the wire in 0.1 ms, [0, 6553.5] ms, saturating
};

/// DoorResult pages: size (area, level, width, height) and position (centre, plane).
enum class DoorPage : std::uint8_t { kSize = 0, kPosition = 1 };

/// A decoded DoorResult frame: the page and the fields it carries (others stay default).
struct DoorFrame {
  DoorPage page = DoorPage::kSize;
  DoorReport door;
};

/// PlaneResult: the plane-table row any node wants (paper Table 1).
struct PlaneRow {
  std::uint16_t index = 0;  ///< [0, 4095]
  Axis axis = Axis::kX;     ///< scan axis of the level the plane came from
  float area_m2 = 0;        ///< 0.001 m2, [0, 1048.575]
  float level_m = 0;        ///< 1 mm, [-32.768, 32.767]
  float std_m = 0;          ///< std along the scan axis, 0.1 mm, [0, 1.6383]
};

/// PlaneDetail: how many points and their mean along the scan axis.
struct PlaneDetail {
  std::uint16_t index = 0;
  std::uint32_t points = 0;  ///< [0, 16777215], saturating
  float mean_m = 0;          ///< 1 mm, [-32.768, 32.767]
};

/// PlaneExtent: bounding box in the image axes (u, v) = the two non-scan axes in order.
struct PlaneExtent {
  std::uint16_t index = 0;
  float u_min_m = 0, v_min_m = 0, u_max_m = 0, v_max_m = 0;  ///< 0.01 m, [-40.96, 40.95]
};

/// Heartbeat.node_state.
enum class NodeState : std::uint8_t { kBoot = 0, kIdle = 1, kReceiving = 2, kProcessing = 3,
                                      kFault = 4 };

/// Every counter the heartbeat reports (the firmware fills the bus-side ones). On the wire each is
/// a u16 that saturates at 65535.
struct HeartbeatCounters {
  std::uint32_t frames_malformed = 0, frames_unknown = 0, frames_stray = 0;        // page 0
  std::uint32_t scans_completed = 0, scans_dropped = 0, crc_mismatch = 0;          // page 1
  std::uint32_t drop_index_gap = 0, drop_index_repeat = 0, drop_restart = 0;       // page 2
  std::uint32_t drop_count_mismatch = 0, drop_over_capacity = 0, drop_timeout = 0;  // page 3
  std::uint32_t bus_errors = 0, rx_overflow = 0, tx_dropped = 0;                   // page 4
  std::uint32_t drop_malformed = 0, drop_seq_mismatch = 0, drop_unsupported = 0;   // page 5
};
inline constexpr std::uint8_t kHeartbeatPages = 6;

/// A Heartbeat frame's content: state, alive counter, and the counters of its page.
struct Heartbeat {
  std::uint8_t page = 0;  ///< [0, 5]
  NodeState state = NodeState::kBoot;
  std::uint8_t alive_counter = 0;  ///< +1 per heartbeat, wraps
  HeartbeatCounters counters;      ///< on decode only the page's three are filled
};

}  // namespace levelscan::protocol
