#pragma once
/// Turns the rangefinder's ScanStart / Points / PointsFd / ScanEnd frames into one complete scan of
/// float xyz metres in a caller-given fixed buffer, or drops a broken scan whole and counts why.
/// It never allocates, never blocks, and recovers at the next ScanStart.
///
/// Rules (each broken rule drops the running scan with the DropReason in brackets):
///  - ScanStart begins a scan; one arriving mid-scan drops the old scan [kRestart] and begins anew.
///    A start announcing more points than the buffer holds [kOverCapacity] or an unknown protocol
///    version [kUnsupported] is refused; its frames are then counted as stray.
///  - Points must arrive in index order: index mod 65536 (classic) or start_index (FD) must equal
///    the number of points received so far; ahead [kIndexGap], behind [kIndexRepeat]; more points
///    than announced [kCountMismatch].
///  - A frame of ours with a wrong length or bad field mid-scan [kMalformedFrame].
///  - ScanEnd: scan_seq_lo must match [kSeqMismatch]; its count must equal the start's and the
///    points received [kCountMismatch]; its CRC-32 must match the bytes received [kCrcMismatch].
///  - No frame of the scan for timeout_us (checked on every consume() and poll()) [kTimeout].
/// Foreign ids are counted (frames_unknown) and ignored; error frames are counted (frames_bus_error);
/// input frames outside a scan are counted (frames_stray); none of these touch a running scan.
#include <array>
#include <cstdint>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/protocol/crc32.hpp"
#include "levelscan/protocol/messages.hpp"
#include "levelscan/protocol/protocol_config.hpp"

namespace levelscan::protocol {

/// A scan whose frames stop for this long is dropped (kTimeout).
inline constexpr std::uint32_t kDefaultScanTimeoutUs = 250'000;

/// What the assembler has seen since start-up (or reset_counters()).
struct AssemblerCounters {
  std::uint32_t frames_in = 0;         ///< every frame offered to consume()
  std::uint32_t frames_unknown = 0;    ///< foreign ids and our own output ids (ignored)
  std::uint32_t frames_malformed = 0;  ///< our input ids with wrong length, remote, bad fields
  std::uint32_t frames_stray = 0;      ///< well-formed Points/PointsFd/ScanEnd outside a scan
  std::uint32_t frames_bus_error = 0;  ///< error frames
  std::uint32_t scans_started = 0;
  std::uint32_t scans_completed = 0;
  std::uint32_t scans_dropped = 0;
  std::array<std::uint32_t, kDropReasonCount> drops{};  ///< scans_dropped by DropReason

  std::uint32_t dropped(DropReason r) const { return drops[static_cast<std::uint8_t>(r)]; }
};

/// One thing that happened to a scan.
struct AssemblerEvent {
  enum class Kind : std::uint8_t { kScanComplete, kScanDropped };
  Kind kind = Kind::kScanDropped;
  DropReason reason = DropReason::kNone;  ///< kNone for kScanComplete
  std::uint16_t scan_seq = 0;
  std::uint32_t points_received = 0;  ///< points accepted before completion or drop
};

/// What one consume()/poll() produced: at most two events (e.g. a timeout drop, then a refused
/// start), in the order they happened.
struct AssemblerEvents {
  std::uint8_t count = 0;
  std::array<AssemblerEvent, 2> events{};

  bool empty() const { return count == 0; }
  /// The completion among them, or nullptr.
  const AssemblerEvent* completed() const;
  /// The first drop among them, or nullptr.
  const AssemblerEvent* dropped() const;
};

/// The last completed scan; valid until the next ScanStart is consumed.
struct ScanView {
  std::uint16_t scan_seq = 0;
  AxisHint axis_hint = AxisHint::kNone;
  bool points_fd = false;
  const float* xyz = nullptr;  ///< 3 * count floats, metres, interleaved x y z
  std::uint32_t count = 0;

  CloudView cloud() const { return CloudView::interleaved(xyz, count); }
};

class ScanAssembler {
 public:
  /// xyz_buffer holds 3 * capacity_points floats, owned by the caller for the assembler's life.
  ScanAssembler(const ProtocolConfig& cfg, float* xyz_buffer, std::uint32_t capacity_points,
                std::uint32_t timeout_us = kDefaultScanTimeoutUs);
  ScanAssembler(const ScanAssembler&) = delete;
  ScanAssembler& operator=(const ScanAssembler&) = delete;

  /// kInvalidArgument for an invalid config, a null buffer or zero capacity (then every frame is
  /// counted as unknown and ignored).
  Status status() const { return status_; }

  /// Feeds one received frame at monotonic time t_us.
  AssemblerEvents consume(const bus::CanFrame& frame, std::uint64_t t_us);
  /// Checks the timeout without a frame (call from the poll loop's timer).
  AssemblerEvents poll(std::uint64_t t_us);

  bool receiving() const { return receiving_; }
  /// The last completed scan (count 0 before the first, and once a new ScanStart arrives).
  ScanView scan() const;
  const AssemblerCounters& counters() const { return counters_; }
  void reset_counters() { counters_ = AssemblerCounters{}; }
  /// Copies the assembler's counters into a heartbeat's (leaves the bus-side ones alone).
  void fill(HeartbeatCounters& hb) const;
  std::uint32_t capacity_points() const { return capacity_; }
  const ProtocolConfig& config() const { return cfg_; }

 private:
  void begin(const ScanStart& start, std::uint64_t t_us, AssemblerEvents& out);
  void drop(DropReason reason, AssemblerEvents& out);
  void append(const PointMm& p);
  void on_points(const PointFrame& msg, AssemblerEvents& out);
  void on_points_fd(const PointsFdFrame& msg, AssemblerEvents& out);
  void on_scan_end(const ScanEnd& msg, AssemblerEvents& out);
  void check_timeout(std::uint64_t t_us, AssemblerEvents& out);

  ProtocolConfig cfg_;
  float* xyz_;
  std::uint32_t capacity_;
  std::uint32_t timeout_us_;
  Status status_;

  bool receiving_ = false;
  ScanStart current_{};
  std::uint32_t received_ = 0;
  Crc32 crc_{};
  std::uint64_t last_t_us_ = 0;
  bool have_scan_ = false;
  ScanView done_{};
  AssemblerCounters counters_{};
};

/// The buffer, held before the assembler is built (base-from-member).
template <std::uint32_t kPoints>
struct ScanStorage {
  std::array<float, 3 * std::size_t{kPoints}> xyz{};
};

/// An assembler owning a kPoints buffer (3 * 4 * kPoints bytes: make it static, not on a stack).
template <std::uint32_t kPoints>
class StaticScanAssembler : private ScanStorage<kPoints>, public ScanAssembler {
 public:
  explicit StaticScanAssembler(const ProtocolConfig& cfg,
                               std::uint32_t timeout_us = kDefaultScanTimeoutUs)
      : ScanStorage<kPoints>(),
        ScanAssembler(cfg, ScanStorage<kPoints>::xyz.data(), kPoints, timeout_us) {}
  StaticScanAssembler(const StaticScanAssembler&) = delete;
  StaticScanAssembler& operator=(const StaticScanAssembler&) = delete;
};

}  // namespace levelscan::protocol
