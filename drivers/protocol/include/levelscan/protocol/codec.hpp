#pragma once
/// Pure encode/decode of every levelscan message (layouts in messages.hpp and levelscan.dbc).
/// Encoders never fail on values: they round and saturate. Decoders check the frame (data frame,
/// exact length, known enum values) and return kDataLoss with no value when it is malformed.
#include <cstdint>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/core/results.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/protocol/messages.hpp"
#include "levelscan/protocol/protocol_config.hpp"

namespace levelscan::protocol {

/// Which of our messages a frame's id names; kUnknown for foreign ids, error frames, a frame whose
/// id format (11/29 bit) differs from the config, and PointsFd when cfg.fd is off.
MessageKind classify(const ProtocolConfig& cfg, const bus::CanFrame& frame);

/// Rounds metres to the wire's 1 mm; kOutOfRange for NaN/Inf or beyond [-32.768, 32.767] m.
Result<PointMm> quantise_point(float x_m, float y_m, float z_m);
/// The wire point as metres, written to xyz[0..2].
void point_to_metres(const PointMm& p, float* xyz);
/// The 6 bytes the CRC runs over: x, y, z as little-endian int16.
void point_bytes(const PointMm& p, std::uint8_t* out6);

bus::CanFrame encode_scan_start(const ProtocolConfig& cfg, const ScanStart& msg);
bus::CanFrame encode_scan_end(const ProtocolConfig& cfg, const ScanEnd& msg);
bus::CanFrame encode_points(const ProtocolConfig& cfg, const PointFrame& msg);
/// kInvalidArgument unless 1 <= msg.count <= 10 and start_index fits 24 bits. The frame's length
/// is the smallest FD length holding 4 + 6 * count bytes (padding zero).
Result<bus::CanFrame> encode_points_fd(const ProtocolConfig& cfg, const PointsFdFrame& msg);

Result<ScanStart> decode_scan_start(const bus::CanFrame& frame);
Result<ScanEnd> decode_scan_end(const bus::CanFrame& frame);
Result<PointFrame> decode_points(const bus::CanFrame& frame);
/// Also checks points_in_frame is 1..10 and the length is exactly fd_len_for(4 + 6 * count).
Result<PointsFdFrame> decode_points_fd(const bus::CanFrame& frame);

bus::CanFrame encode_summary(const ProtocolConfig& cfg, const Summary& msg);
/// wall_found, area, level, width, height (the plane index is not carried).
bus::CanFrame encode_wall_result(const ProtocolConfig& cfg, const WallReport& wall);
/// One of the door's two pages; door_kind is on both.
bus::CanFrame encode_door_result(const ProtocolConfig& cfg, const DoorReport& door, DoorPage page);
bus::CanFrame encode_plane_result(const ProtocolConfig& cfg, const PlaneRow& row);
bus::CanFrame encode_plane_detail(const ProtocolConfig& cfg, const PlaneDetail& detail);
bus::CanFrame encode_plane_extent(const ProtocolConfig& cfg, const PlaneExtent& extent);
/// kInvalidArgument for a page beyond 5 or a state beyond kFault.
Result<bus::CanFrame> encode_heartbeat(const ProtocolConfig& cfg, const Heartbeat& msg);

Result<Summary> decode_summary(const bus::CanFrame& frame);
Result<WallReport> decode_wall_result(const bus::CanFrame& frame);
Result<DoorFrame> decode_door_result(const bus::CanFrame& frame);
Result<PlaneRow> decode_plane_result(const bus::CanFrame& frame);
Result<PlaneDetail> decode_plane_detail(const bus::CanFrame& frame);
Result<PlaneExtent> decode_plane_extent(const bus::CanFrame& frame);
Result<Heartbeat> decode_heartbeat(const bus::CanFrame& frame);

/// The plane-table messages' content, taken from the core's per-plane statistics.
PlaneRow plane_row(const PlaneStats& plane);
PlaneDetail plane_detail(const PlaneStats& plane);
PlaneExtent plane_extent(const PlaneStats& plane);

}  // namespace levelscan::protocol
