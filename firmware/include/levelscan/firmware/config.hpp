#pragma once
/// The firmware's configuration: where it sits on the bus, its capacities, timers, what the GPIO
/// trigger does, and the forward-view parameters. Filled from flags by levelscan-fw (see
/// cli_options.hpp); validated once at start-up.
#include <cstdint>

#include "levelscan/core/config.hpp"
#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/protocol/protocol_config.hpp"
#include "levelscan/protocol/scan_assembler.hpp"

namespace levelscan::firmware {

/// What a (selected) trigger edge does when a trigger input is given. Without one the firmware
/// runs free: every completed scan is analysed and published.
enum class TriggerAction : std::uint8_t {
  /// The edge arms the firmware: the next scan whose ScanStart arrives after it is analysed and
  /// published (one scan per edge). Scans that start while disarmed are assembled and counted
  /// (scans_ignored) but not analysed.
  kStart,
  /// The edge closes the measurement: the most recent scan completed before it, already analysed
  /// in the background, is published. An edge with no new scan publishes nothing (counted).
  kClose,
};

constexpr const char* to_string(TriggerAction a) {
  return a == TriggerAction::kStart ? "start" : "close";
}

/// Most planes' rows the firmware sends per scan (the PlaneResult index has 12 bits).
inline constexpr std::uint16_t kMaxPublishedPlanes = 4095;

struct FirmwareConfig {
  /// PointsFd accepted by default: on a classic bus none arrive, and a replay may carry them.
  protocol::ProtocolConfig protocol{protocol::kDefaultBaseId, 0, /*fd=*/true, /*brs=*/true,
                                    /*extended_ids=*/false};
  /// Workspace capacities. capacities.max_points also sizes the scan assembler's buffer.
  Capacities capacities{};
  /// A scan whose frames stop for this long is dropped (DropReason::kTimeout).
  std::uint32_t scan_timeout_us = protocol::kDefaultScanTimeoutUs;
  /// Heartbeat period (all six pages each time); 0: no periodic heartbeat. One last heartbeat is
  /// always sent by App::finish().
  std::uint32_t heartbeat_period_us = 1'000'000;
  /// Send PlaneDetail and PlaneExtent after each PlaneResult (three frames per plane).
  bool plane_details = true;
  /// Cap on plane rows per scan (the largest planes are not preferred: rows go in table order).
  std::uint16_t max_published_planes = 256;
  TriggerAction trigger_action = TriggerAction::kStart;
  /// Summary.processing_time is sent as 0, so replays are reproducible byte for byte.
  bool deterministic = false;
  /// Most received frames handled per App::step() before timers and transmission get a turn.
  std::uint32_t rx_batch = 64;
  ForwardParams forward{};
};

/// kInvalidArgument for a protocol config whose ids do not fit, invalid capacities, a zero
/// timeout, zero rx_batch, invalid forward-view scan parameters, or more plane rows than 4095.
Status validate(const FirmwareConfig& cfg);

/// The frames one scan's results take: Summary, WallResult, two DoorResult pages, then one or
/// three frames per plane row.
constexpr std::uint32_t result_frames(std::uint32_t planes, bool plane_details) {
  return 4u + planes * (plane_details ? 3u : 1u);
}

}  // namespace levelscan::firmware
