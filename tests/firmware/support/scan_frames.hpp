#pragma once
// Test support for tests/firmware and tests/replay: scenes as the rangefinder would send them
// (frames made with the protocol encoder), the firmware's output decoded back per scan, and the
// reference analysis (ForwardView run directly on the same quantised points).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "levelscan/can/fake_can_bus.hpp"
#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/protocol/messages.hpp"
#include "levelscan/protocol/protocol_config.hpp"

namespace levelscan::fwtest {

/// Points of a generated forward-view scene (sim/scene), quantised to the wire's 1 mm, so they
/// are exactly what the firmware assembles. `door`: 0 none, 1 recessed, 2 flush, 3 opening.
std::vector<float> scene_points(std::uint64_t seed, int door, double spacing_m);

/// Points quantised to the wire's resolution (out-of-range points are left out).
std::vector<float> quantised(const std::vector<float>& xyz);

/// One scan on the wire.
struct EncodedScan {
  std::uint16_t seq = 0;
  std::vector<can::TimedCanFrame> frames;  // ScanStart, points, ScanEnd
};

/// ScanStart, Points (or PointsFd, 10 a frame), ScanEnd with the right count and CRC; frame i is
/// stamped t0_us + i * dt_us.
EncodedScan encode_scan(const protocol::ProtocolConfig& cfg, std::uint16_t seq,
                        const std::vector<float>& xyz, bool fd, std::uint64_t t0_us,
                        std::uint32_t dt_us);

/// What the firmware said about one scan, decoded from its frames.
struct ScanOutcome {
  std::uint16_t seq = 0;
  bool dropped = false;
  protocol::DropReason reason = protocol::DropReason::kNone;
  protocol::Summary summary{};
  bool have_wall = false, have_door_size = false, have_door_position = false;
  WallReport wall{};
  DoorReport door{};  // both pages merged
  std::vector<protocol::PlaneRow> rows;
  std::vector<protocol::PlaneDetail> details;
  std::vector<protocol::PlaneExtent> extents;
};

/// Everything decoded from a run's sent frames.
struct Outputs {
  std::vector<ScanOutcome> scans;  // in the order their Summaries were sent
  std::uint32_t heartbeat_frames = 0;
  protocol::HeartbeatCounters last_heartbeat{};  // each page's latest values
  protocol::NodeState last_state = protocol::NodeState::kBoot;
  std::uint32_t undecodable = 0;  // frames of ours the decoder refused, or foreign ids
  std::uint32_t out_of_order = 0;  // result frames without a Summary before them
  /// The published (not dropped) outcome of seq, or nullptr.
  const ScanOutcome* published(std::uint16_t seq) const;
  std::uint32_t dropped_count() const;
  std::uint32_t published_count() const;
};

Outputs decode_outputs(const protocol::ProtocolConfig& cfg, Span<const can::TimedCanFrame> sent);

/// The direct analysis of the same points, with the firmware's default parameters.
struct Reference {
  Status status = Status::kOk;
  ForwardResult result;
  std::vector<PlaneStats> planes;
  ScanSummary summary;
};
Reference reference_analysis(const std::vector<float>& xyz_q,
                             const ForwardParams& params = ForwardParams{});

/// Empty string when `got` carries `ref` within the protocol's resolution (areas 0.001 m2,
/// lengths 0.01 m / 1 mm, as each signal has); otherwise what differs.
std::string compare(const ScanOutcome& got, const Reference& ref);

}  // namespace levelscan::fwtest
