#pragma once
/// Where levelscan's messages live on the bus: message id = base_id + node_id * kNodeIdStride +
/// the message's offset (MessageKind). drivers/protocol/levelscan.dbc is the default config.
#include <cstdint>

#include "levelscan/core/status.hpp"

namespace levelscan::protocol {

/// Each node owns a block of 32 consecutive ids (offsets 0x00..0x1F).
inline constexpr std::uint32_t kNodeIdStride = 0x20;
/// The default base id; with node_id 0 these are the ids in levelscan.dbc.
inline constexpr std::uint32_t kDefaultBaseId = 0x300;
/// Version carried in ScanStart.protocol_version; other versions are refused (counted).
inline constexpr std::uint8_t kProtocolVersion = 1;

/// The bus contract's knobs. One value serves the encoder, the decoder and the assembler.
struct ProtocolConfig {
  std::uint32_t base_id = kDefaultBaseId;  ///< id of offset 0x00 for node 0
  std::uint8_t node_id = 0;                ///< shifts every id by node_id * kNodeIdStride
  bool fd = false;          ///< accept PointsFd frames (CAN FD bus); result frames stay classic
  bool brs = true;          ///< set the bit-rate switch on the FD frames we encode
  bool extended_ids = false;  ///< 29-bit ids (then frames must be extended to match)
};

/// The message types; the value is the id offset inside the node's block.
enum class MessageKind : std::uint8_t {
  kScanStart = 0x00,    ///< rangefinder -> levelscan: a scan begins
  kScanEnd = 0x01,      ///< rangefinder -> levelscan: count and CRC-32 of the scan
  kPoints = 0x02,       ///< rangefinder -> levelscan: one point per classic frame
  kPointsFd = 0x03,     ///< rangefinder -> levelscan: up to 10 points per CAN FD frame
  kSummary = 0x10,      ///< levelscan -> bus: one per scan (completed or dropped)
  kWallResult = 0x11,   ///< levelscan -> bus: the wall in front
  kDoorResult = 0x12,   ///< levelscan -> bus: the door (two pages)
  kPlaneResult = 0x13,  ///< levelscan -> bus: one per plane of the table
  kPlaneDetail = 0x14,  ///< levelscan -> bus: points and mean of one plane
  kPlaneExtent = 0x15,  ///< levelscan -> bus: bounding box of one plane in the image axes
  kHeartbeat = 0x1F,    ///< levelscan -> bus: state and error counters (six pages)
  kUnknown = 0xFF,      ///< not one of ours
};

/// kOk when every id of the node's block fits 11 bits (or 29 with extended_ids).
constexpr Status validate(const ProtocolConfig& cfg) {
  const std::uint64_t last = std::uint64_t{cfg.base_id} +
                             std::uint64_t{cfg.node_id} * kNodeIdStride + (kNodeIdStride - 1);
  const std::uint64_t limit = cfg.extended_ids ? 0x1FFFFFFFu : 0x7FFu;
  return last <= limit ? Status::kOk : Status::kInvalidArgument;
}

/// The CAN id of a message kind under this config (masked to 11/29 bits).
constexpr std::uint32_t message_id(const ProtocolConfig& cfg, MessageKind kind) {
  const std::uint32_t id = cfg.base_id + std::uint32_t{cfg.node_id} * kNodeIdStride +
                           static_cast<std::uint32_t>(kind);
  return id & (cfg.extended_ids ? 0x1FFFFFFFu : 0x7FFu);
}

/// Short stable names, as in the DBC.
constexpr const char* to_string(MessageKind k) {
  switch (k) {
    case MessageKind::kScanStart: return "ScanStart";
    case MessageKind::kScanEnd: return "ScanEnd";
    case MessageKind::kPoints: return "Points";
    case MessageKind::kPointsFd: return "PointsFd";
    case MessageKind::kSummary: return "Summary";
    case MessageKind::kWallResult: return "WallResult";
    case MessageKind::kDoorResult: return "DoorResult";
    case MessageKind::kPlaneResult: return "PlaneResult";
    case MessageKind::kPlaneDetail: return "PlaneDetail";
    case MessageKind::kPlaneExtent: return "PlaneExtent";
    case MessageKind::kHeartbeat: return "Heartbeat";
    case MessageKind::kUnknown: return "Unknown";
  }
  return "Unknown";
}

}  // namespace levelscan::protocol
