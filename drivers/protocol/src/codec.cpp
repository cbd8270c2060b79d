#include "levelscan/protocol/codec.hpp"

#include <cmath>

#include "signal_packing.hpp"

namespace levelscan::protocol {
namespace {

using bus::CanFrame;
using detail::get_int;
using detail::get_phys;
using detail::put_int;
using detail::put_phys;
using detail::SignalSpec;

// Every signal of levelscan.dbc: {start bit, length, signed, factor}. Keep in step with the DBC;
// tests/protocol/check_dbc.py proves they agree.
namespace scan_start {
constexpr SignalSpec kScanSeq{0, 16, false, 1};
constexpr SignalSpec kPointCount{16, 24, false, 1};
constexpr SignalSpec kPointsFd{40, 1, false, 1};
constexpr SignalSpec kAxisHint{41, 2, false, 1};
constexpr SignalSpec kProtocolVersion{48, 8, false, 1};
}  // namespace scan_start
namespace scan_end {
constexpr SignalSpec kPointCount{0, 24, false, 1};
constexpr SignalSpec kScanSeqLo{24, 8, false, 1};
constexpr SignalSpec kPointsCrc32{32, 32, false, 1};
}  // namespace scan_end
namespace points {
constexpr SignalSpec kPointIndex{0, 16, false, 1};
constexpr std::uint16_t kFirstPointBit = 16;
}  // namespace points
namespace points_fd {
constexpr SignalSpec kStartIndex{0, 24, false, 1};
constexpr SignalSpec kPointsInFrame{24, 8, false, 1};
constexpr std::uint8_t kHeaderBytes = 4;
}  // namespace points_fd
namespace summary {
constexpr SignalSpec kScanSeq{0, 16, false, 1};
constexpr SignalSpec kScanStatus{16, 8, false, 1};
constexpr std::uint16_t kFlagsBit = 24;  // wall_found .. rx_overflow_seen at 24..30
constexpr SignalSpec kPlaneCount{32, 12, false, 1};
constexpr SignalSpec kDropReason{44, 4, false, 1};
constexpr SignalSpec kProcessingTime{48, 16, false, 0.1};  // ms
}  // namespace summary
namespace wall {
constexpr SignalSpec kFound{0, 1, false, 1};
constexpr SignalSpec kArea{1, 20, false, 0.001};
constexpr SignalSpec kLevel{21, 16, true, 0.001};
constexpr SignalSpec kWidth{37, 13, false, 0.01};
constexpr SignalSpec kHeight{50, 13, false, 0.01};
}  // namespace wall
namespace door {
constexpr SignalSpec kPage{0, 4, false, 1};
constexpr SignalSpec kKind{4, 2, false, 1};
constexpr SignalSpec kArea{8, 20, false, 0.001};
constexpr SignalSpec kLevel{28, 16, true, 0.001};
constexpr SignalSpec kWidth{44, 10, false, 0.01};
constexpr SignalSpec kHeight{54, 10, false, 0.01};
constexpr SignalSpec kCenterU{8, 16, true, 0.001};
constexpr SignalSpec kCenterV{24, 16, true, 0.001};
constexpr SignalSpec kPlane{40, 16, false, 1};
}  // namespace door
namespace plane {
constexpr SignalSpec kIndex{0, 12, false, 1};
constexpr SignalSpec kAxis{12, 2, false, 1};
constexpr SignalSpec kArea{14, 20, false, 0.001};
constexpr SignalSpec kLevel{34, 16, true, 0.001};
constexpr SignalSpec kStd{50, 14, false, 0.0001};
constexpr SignalSpec kPoints{12, 24, false, 1};
constexpr SignalSpec kMean{36, 16, true, 0.001};
constexpr SignalSpec kUMin{12, 13, true, 0.01};
constexpr SignalSpec kVMin{25, 13, true, 0.01};
constexpr SignalSpec kUMax{38, 13, true, 0.01};
constexpr SignalSpec kVMax{51, 13, true, 0.01};
}  // namespace plane
namespace heartbeat {
constexpr SignalSpec kPage{0, 4, false, 1};
constexpr SignalSpec kState{4, 4, false, 1};
constexpr SignalSpec kAlive{8, 8, false, 1};
constexpr SignalSpec kCounter[3] = {{16, 16, false, 1}, {32, 16, false, 1}, {48, 16, false, 1}};
}  // namespace heartbeat

constexpr std::uint8_t kClassicLen = 8;

CanFrame make_frame(const ProtocolConfig& cfg, MessageKind kind, std::uint8_t len) {
  CanFrame f;
  f.id = message_id(cfg, kind);
  f.extended = cfg.extended_ids;
  f.len = len;
  return f;
}

bool is_data_frame_of_len(const CanFrame& f, std::uint8_t len) {
  return !f.error && !f.remote && f.len == len;
}

std::uint32_t get_u32(const CanFrame& f, const SignalSpec& s) {
  return static_cast<std::uint32_t>(get_int(f.data.data(), s));
}

void put_u(CanFrame& f, const SignalSpec& s, std::uint64_t v) {
  put_int(f.data.data(), s, v > 0xFFFFFFFFu ? std::int64_t{0xFFFFFFFF} : static_cast<std::int64_t>(v));
}

void put_point(std::uint8_t* data, std::uint16_t start_bit, const PointMm& p) {
  put_int(data, SignalSpec{start_bit, 16, true, 1}, p.x_mm);
  put_int(data, SignalSpec{static_cast<std::uint16_t>(start_bit + 16), 16, true, 1}, p.y_mm);
  put_int(data, SignalSpec{static_cast<std::uint16_t>(start_bit + 32), 16, true, 1}, p.z_mm);
}

PointMm get_point(const std::uint8_t* data, std::uint16_t start_bit) {
  PointMm p;
  p.x_mm = static_cast<std::int16_t>(get_int(data, SignalSpec{start_bit, 16, true, 1}));
  p.y_mm = static_cast<std::int16_t>(
      get_int(data, SignalSpec{static_cast<std::uint16_t>(start_bit + 16), 16, true, 1}));
  p.z_mm = static_cast<std::int16_t>(
      get_int(data, SignalSpec{static_cast<std::uint16_t>(start_bit + 32), 16, true, 1}));
  return p;
}

bool quantise_axis(float v_m, std::int16_t& out_mm) {
  if (!std::isfinite(v_m)) return false;
  const double mm = std::nearbyint(static_cast<double>(v_m) * 1000.0);
  if (mm < -32768.0 || mm > 32767.0) return false;
  out_mm = static_cast<std::int16_t>(mm);
  return true;
}

constexpr std::uint8_t kSummaryFlagCount = 7;

}  // namespace

MessageKind classify(const ProtocolConfig& cfg, const CanFrame& frame) {
  if (frame.error || frame.extended != cfg.extended_ids) return MessageKind::kUnknown;
  const std::uint32_t first = message_id(cfg, MessageKind::kScanStart);
  if (frame.id < first || frame.id - first >= kNodeIdStride) return MessageKind::kUnknown;
  switch (frame.id - first) {
    case 0x00: return MessageKind::kScanStart;
    case 0x01: return MessageKind::kScanEnd;
    case 0x02: return MessageKind::kPoints;
    case 0x03: return cfg.fd ? MessageKind::kPointsFd : MessageKind::kUnknown;
    case 0x10: return MessageKind::kSummary;
    case 0x11: return MessageKind::kWallResult;
    case 0x12: return MessageKind::kDoorResult;
    case 0x13: return MessageKind::kPlaneResult;
    case 0x14: return MessageKind::kPlaneDetail;
    case 0x15: return MessageKind::kPlaneExtent;
    case 0x1F: return MessageKind::kHeartbeat;
    default: return MessageKind::kUnknown;
  }
}

Result<PointMm> quantise_point(float x_m, float y_m, float z_m) {
  PointMm p;
  if (!quantise_axis(x_m, p.x_mm) || !quantise_axis(y_m, p.y_mm) || !quantise_axis(z_m, p.z_mm)) {
    return Status::kOutOfRange;
  }
  return p;
}

void point_to_metres(const PointMm& p, float* xyz) {
  xyz[0] = static_cast<float>(p.x_mm) * 0.001f;
  xyz[1] = static_cast<float>(p.y_mm) * 0.001f;
  xyz[2] = static_cast<float>(p.z_mm) * 0.001f;
}

void point_bytes(const PointMm& p, std::uint8_t* out6) {
  put_point(out6, 0, p);
}

CanFrame encode_scan_start(const ProtocolConfig& cfg, const ScanStart& msg) {
  CanFrame f = make_frame(cfg, MessageKind::kScanStart, kClassicLen);
  put_u(f, scan_start::kScanSeq, msg.scan_seq);
  put_u(f, scan_start::kPointCount, msg.point_count);
  put_u(f, scan_start::kPointsFd, msg.points_fd ? 1u : 0u);
  put_u(f, scan_start::kAxisHint, static_cast<std::uint8_t>(msg.axis_hint) & 3u);
  put_u(f, scan_start::kProtocolVersion, msg.protocol_version);
  return f;
}

CanFrame encode_scan_end(const ProtocolConfig& cfg, const ScanEnd& msg) {
  CanFrame f = make_frame(cfg, MessageKind::kScanEnd, kClassicLen);
  put_u(f, scan_end::kPointCount, msg.point_count);
  put_u(f, scan_end::kScanSeqLo, msg.scan_seq_lo);
  put_u(f, scan_end::kPointsCrc32, msg.points_crc32);
  return f;
}

CanFrame encode_points(const ProtocolConfig& cfg, const PointFrame& msg) {
  CanFrame f = make_frame(cfg, MessageKind::kPoints, kClassicLen);
  put_u(f, points::kPointIndex, msg.point_index);
  put_point(f.data.data(), points::kFirstPointBit, msg.point);
  return f;
}

Result<CanFrame> encode_points_fd(const ProtocolConfig& cfg, const PointsFdFrame& msg) {
  if (msg.count < 1 || msg.count > kPointsPerFdFrame || msg.start_index > kMaxPointCount) {
    return Status::kInvalidArgument;
  }
  const auto used = static_cast<std::uint8_t>(points_fd::kHeaderBytes + kPointBytes * msg.count);
  CanFrame f = make_frame(cfg, MessageKind::kPointsFd, bus::fd_len_for(used));
  f.fd = true;
  f.brs = cfg.brs;
  put_u(f, points_fd::kStartIndex, msg.start_index);
  put_u(f, points_fd::kPointsInFrame, msg.count);
  for (std::uint8_t k = 0; k < msg.count; ++k) {
    put_point(f.data.data(), static_cast<std::uint16_t>(32 + 48 * k), msg.points[k]);
  }
  return f;
}

Result<ScanStart> decode_scan_start(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  ScanStart m;
  m.scan_seq = static_cast<std::uint16_t>(get_u32(frame, scan_start::kScanSeq));
  m.point_count = get_u32(frame, scan_start::kPointCount);
  m.points_fd = get_u32(frame, scan_start::kPointsFd) != 0;
  m.axis_hint = static_cast<AxisHint>(get_u32(frame, scan_start::kAxisHint));
  m.protocol_version = static_cast<std::uint8_t>(get_u32(frame, scan_start::kProtocolVersion));
  return m;
}

Result<ScanEnd> decode_scan_end(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  ScanEnd m;
  m.point_count = get_u32(frame, scan_end::kPointCount);
  m.scan_seq_lo = static_cast<std::uint8_t>(get_u32(frame, scan_end::kScanSeqLo));
  m.points_crc32 = get_u32(frame, scan_end::kPointsCrc32);
  return m;
}

Result<PointFrame> decode_points(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  PointFrame m;
  m.point_index = static_cast<std::uint16_t>(get_u32(frame, points::kPointIndex));
  m.point = get_point(frame.data.data(), points::kFirstPointBit);
  return m;
}

Result<PointsFdFrame> decode_points_fd(const CanFrame& frame) {
  if (frame.error || frame.remote || !frame.fd || frame.len < points_fd::kHeaderBytes ||
      frame.len > bus::kFdMaxLen) {
    return Status::kDataLoss;
  }
  PointsFdFrame m;
  m.start_index = get_u32(frame, points_fd::kStartIndex);
  const std::uint32_t count = get_u32(frame, points_fd::kPointsInFrame);
  if (count < 1 || count > kPointsPerFdFrame) return Status::kDataLoss;
  m.count = static_cast<std::uint8_t>(count);
  const auto used = static_cast<std::uint8_t>(points_fd::kHeaderBytes + kPointBytes * m.count);
  if (frame.len != bus::fd_len_for(used)) return Status::kDataLoss;
  for (std::uint8_t k = 0; k < m.count; ++k) {
    m.points[k] = get_point(frame.data.data(), static_cast<std::uint16_t>(32 + 48 * k));
  }
  return m;
}

CanFrame encode_summary(const ProtocolConfig& cfg, const Summary& msg) {
  CanFrame f = make_frame(cfg, MessageKind::kSummary, kClassicLen);
  put_u(f, summary::kScanSeq, msg.scan_seq);
  put_u(f, summary::kScanStatus, static_cast<std::uint8_t>(msg.scan_status));
  const bool flags[kSummaryFlagCount] = {msg.flags.wall_found,       msg.flags.door_found,
                                         msg.flags.scan_dropped,     msg.flags.planes_truncated,
                                         msg.flags.points_rejected,  msg.flags.bus_errors_seen,
                                         msg.flags.rx_overflow_seen};
  for (std::uint8_t i = 0; i < kSummaryFlagCount; ++i) {
    put_u(f, SignalSpec{static_cast<std::uint16_t>(summary::kFlagsBit + i), 1, false, 1},
          flags[i] ? 1u : 0u);
  }
  put_u(f, summary::kPlaneCount, msg.plane_count);
  put_u(f, summary::kDropReason, static_cast<std::uint8_t>(msg.drop_reason));
  put_u(f, summary::kProcessingTime, (std::uint64_t{msg.processing_time_us} + 50u) / 100u);
  return f;
}

Result<Summary> decode_summary(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  Summary m;
  m.scan_seq = static_cast<std::uint16_t>(get_u32(frame, summary::kScanSeq));
  const std::uint32_t status = get_u32(frame, summary::kScanStatus);
  if (status > static_cast<std::uint32_t>(Status::kNotFound)) return Status::kDataLoss;
  m.scan_status = static_cast<Status>(status);
  bool flags[kSummaryFlagCount] = {};
  for (std::uint8_t i = 0; i < kSummaryFlagCount; ++i) {
    flags[i] = get_u32(frame, SignalSpec{static_cast<std::uint16_t>(summary::kFlagsBit + i), 1,
                                         false, 1}) != 0;
  }
  m.flags = SummaryFlags{flags[0], flags[1], flags[2], flags[3], flags[4], flags[5], flags[6]};
  m.plane_count = static_cast<std::uint16_t>(get_u32(frame, summary::kPlaneCount));
  const std::uint32_t reason = get_u32(frame, summary::kDropReason);
  if (reason >= kDropReasonCount) return Status::kDataLoss;
  m.drop_reason = static_cast<DropReason>(reason);
  m.processing_time_us = get_u32(frame, summary::kProcessingTime) * 100u;
  return m;
}

CanFrame encode_wall_result(const ProtocolConfig& cfg, const WallReport& wall) {
  CanFrame f = make_frame(cfg, MessageKind::kWallResult, kClassicLen);
  std::uint8_t* d = f.data.data();
  put_u(f, wall::kFound, wall.found ? 1u : 0u);
  put_phys(d, wall::kArea, wall.area_m2);
  put_phys(d, wall::kLevel, wall.level_m);
  put_phys(d, wall::kWidth, wall.width_m);
  put_phys(d, wall::kHeight, wall.height_m);
  return f;
}

Result<WallReport> decode_wall_result(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  const std::uint8_t* d = frame.data.data();
  WallReport w;
  w.found = get_u32(frame, wall::kFound) != 0;
  w.area_m2 = get_phys(d, wall::kArea);
  w.level_m = get_phys(d, wall::kLevel);
  w.width_m = get_phys(d, wall::kWidth);
  w.height_m = get_phys(d, wall::kHeight);
  return w;
}

CanFrame encode_door_result(const ProtocolConfig& cfg, const DoorReport& d, DoorPage page) {
  CanFrame f = make_frame(cfg, MessageKind::kDoorResult, kClassicLen);
  std::uint8_t* p = f.data.data();
  put_u(f, door::kPage, static_cast<std::uint8_t>(page));
  put_u(f, door::kKind, static_cast<std::uint8_t>(d.kind) & 3u);
  if (page == DoorPage::kSize) {
    put_phys(p, door::kArea, d.area_m2);
    put_phys(p, door::kLevel, d.level_m);
    put_phys(p, door::kWidth, d.width_m);
    put_phys(p, door::kHeight, d.height_m);
  } else {
    put_phys(p, door::kCenterU, d.center_m.x());
    put_phys(p, door::kCenterV, d.center_m.y());
    put_u(f, door::kPlane, d.plane);
  }
  return f;
}

Result<DoorFrame> decode_door_result(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  const std::uint8_t* p = frame.data.data();
  const std::uint32_t page = get_u32(frame, door::kPage);
  const std::uint32_t kind = get_u32(frame, door::kKind);
  if (page > 1 || kind > 2) return Status::kDataLoss;
  DoorFrame m;
  m.page = static_cast<DoorPage>(page);
  m.door.kind = static_cast<DoorKind>(kind);
  if (m.page == DoorPage::kSize) {
    m.door.area_m2 = get_phys(p, door::kArea);
    m.door.level_m = get_phys(p, door::kLevel);
    m.door.width_m = get_phys(p, door::kWidth);
    m.door.height_m = get_phys(p, door::kHeight);
  } else {
    m.door.center_m = Eigen::Vector2f(get_phys(p, door::kCenterU), get_phys(p, door::kCenterV));
    m.door.plane = static_cast<std::uint16_t>(get_u32(frame, door::kPlane));
  }
  return m;
}

CanFrame encode_plane_result(const ProtocolConfig& cfg, const PlaneRow& row) {
  CanFrame f = make_frame(cfg, MessageKind::kPlaneResult, kClassicLen);
  std::uint8_t* d = f.data.data();
  put_u(f, plane::kIndex, row.index);
  put_u(f, plane::kAxis, static_cast<std::uint8_t>(row.axis) & 3u);
  put_phys(d, plane::kArea, row.area_m2);
  put_phys(d, plane::kLevel, row.level_m);
  put_phys(d, plane::kStd, row.std_m);
  return f;
}

Result<PlaneRow> decode_plane_result(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  const std::uint8_t* d = frame.data.data();
  const std::uint32_t axis = get_u32(frame, plane::kAxis);
  if (axis > 2) return Status::kDataLoss;
  PlaneRow r;
  r.index = static_cast<std::uint16_t>(get_u32(frame, plane::kIndex));
  r.axis = static_cast<Axis>(axis);
  r.area_m2 = get_phys(d, plane::kArea);
  r.level_m = get_phys(d, plane::kLevel);
  r.std_m = get_phys(d, plane::kStd);
  return r;
}

CanFrame encode_plane_detail(const ProtocolConfig& cfg, const PlaneDetail& detail) {
  CanFrame f = make_frame(cfg, MessageKind::kPlaneDetail, kClassicLen);
  put_u(f, plane::kIndex, detail.index);
  put_u(f, plane::kPoints, detail.points);
  put_phys(f.data.data(), plane::kMean, detail.mean_m);
  return f;
}

Result<PlaneDetail> decode_plane_detail(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  PlaneDetail r;
  r.index = static_cast<std::uint16_t>(get_u32(frame, plane::kIndex));
  r.points = get_u32(frame, plane::kPoints);
  r.mean_m = get_phys(frame.data.data(), plane::kMean);
  return r;
}

CanFrame encode_plane_extent(const ProtocolConfig& cfg, const PlaneExtent& e) {
  CanFrame f = make_frame(cfg, MessageKind::kPlaneExtent, kClassicLen);
  std::uint8_t* d = f.data.data();
  put_u(f, plane::kIndex, e.index);
  put_phys(d, plane::kUMin, e.u_min_m);
  put_phys(d, plane::kVMin, e.v_min_m);
  put_phys(d, plane::kUMax, e.u_max_m);
  put_phys(d, plane::kVMax, e.v_max_m);
  return f;
}

Result<PlaneExtent> decode_plane_extent(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  const std::uint8_t* d = frame.data.data();
  PlaneExtent e;
  e.index = static_cast<std::uint16_t>(get_u32(frame, plane::kIndex));
  e.u_min_m = get_phys(d, plane::kUMin);
  e.v_min_m = get_phys(d, plane::kVMin);
  e.u_max_m = get_phys(d, plane::kUMax);
  e.v_max_m = get_phys(d, plane::kVMax);
  return e;
}

namespace {

// The three counters each heartbeat page carries, in wire order.
struct PageCounters {
  std::uint32_t HeartbeatCounters::*fields[3];
};
constexpr PageCounters kPages[kHeartbeatPages] = {
    {{&HeartbeatCounters::frames_malformed, &HeartbeatCounters::frames_unknown,
      &HeartbeatCounters::frames_stray}},
    {{&HeartbeatCounters::scans_completed, &HeartbeatCounters::scans_dropped,
      &HeartbeatCounters::crc_mismatch}},
    {{&HeartbeatCounters::drop_index_gap, &HeartbeatCounters::drop_index_repeat,
      &HeartbeatCounters::drop_restart}},
    {{&HeartbeatCounters::drop_count_mismatch, &HeartbeatCounters::drop_over_capacity,
      &HeartbeatCounters::drop_timeout}},
    {{&HeartbeatCounters::bus_errors, &HeartbeatCounters::rx_overflow,
      &HeartbeatCounters::tx_dropped}},
    {{&HeartbeatCounters::drop_malformed, &HeartbeatCounters::drop_seq_mismatch,
      &HeartbeatCounters::drop_unsupported}},
};

}  // namespace

Result<CanFrame> encode_heartbeat(const ProtocolConfig& cfg, const Heartbeat& msg) {
  if (msg.page >= kHeartbeatPages || msg.state > NodeState::kFault) {
    return Status::kInvalidArgument;
  }
  CanFrame f = make_frame(cfg, MessageKind::kHeartbeat, kClassicLen);
  put_u(f, heartbeat::kPage, msg.page);
  put_u(f, heartbeat::kState, static_cast<std::uint8_t>(msg.state));
  put_u(f, heartbeat::kAlive, msg.alive_counter);
  for (int i = 0; i < 3; ++i) {
    put_u(f, heartbeat::kCounter[i], msg.counters.*(kPages[msg.page].fields[i]));
  }
  return f;
}

Result<Heartbeat> decode_heartbeat(const CanFrame& frame) {
  if (!is_data_frame_of_len(frame, kClassicLen)) return Status::kDataLoss;
  const std::uint32_t page = get_u32(frame, heartbeat::kPage);
  const std::uint32_t state = get_u32(frame, heartbeat::kState);
  if (page >= kHeartbeatPages || state > static_cast<std::uint32_t>(NodeState::kFault)) {
    return Status::kDataLoss;
  }
  Heartbeat m;
  m.page = static_cast<std::uint8_t>(page);
  m.state = static_cast<NodeState>(state);
  m.alive_counter = static_cast<std::uint8_t>(get_u32(frame, heartbeat::kAlive));
  for (int i = 0; i < 3; ++i) {
    m.counters.*(kPages[m.page].fields[i]) = get_u32(frame, heartbeat::kCounter[i]);
  }
  return m;
}

PlaneRow plane_row(const PlaneStats& p) {
  PlaneRow r;
  r.index = p.id;
  r.axis = p.axis;
  r.area_m2 = p.area_m2;
  r.level_m = p.level_m;
  r.std_m = p.std_m[static_cast<int>(p.axis)];
  return r;
}

PlaneDetail plane_detail(const PlaneStats& p) {
  PlaneDetail d;
  d.index = p.id;
  d.points = p.points;
  d.mean_m = p.mean_m[static_cast<int>(p.axis)];
  return d;
}

PlaneExtent plane_extent(const PlaneStats& p) {
  // (u, v) are the two non-scan axes in order: X scan -> (Y, Z), Y -> (X, Z), Z -> (X, Y).
  const int k = static_cast<int>(p.axis);
  const int u = k == 0 ? 1 : 0;
  const int v = k == 2 ? 1 : 2;
  PlaneExtent e;
  e.index = p.id;
  e.u_min_m = p.bbox_min_m[u];
  e.v_min_m = p.bbox_min_m[v];
  e.u_max_m = p.bbox_max_m[u];
  e.v_max_m = p.bbox_max_m[v];
  return e;
}

}  // namespace levelscan::protocol
