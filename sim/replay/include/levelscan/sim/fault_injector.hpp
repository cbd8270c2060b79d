#pragma once
/// Faults on a replayed bus, at given rates, seeded and deterministic (issue 8): a FrameSource
/// that wraps another and drops, duplicates, reorders and corrupts frames, injects error frames
/// and bus-off episodes, and cuts scans short. It knows the levelscan protocol only to tell scans
/// apart (for cut and for its per-scan record of what it did).
///
/// Per input frame, in this order, each with its own probability:
///   busoff   an error frame (kBusOff) is delivered and the controller is off the bus: this
///            frame and the next 0..31 are lost, then a kRestarted error frame follows;
///   error    an error frame (a controller or protocol problem) is delivered before the frame;
///   drop     the frame is lost;
///   corrupt  1..3 random bits of its payload are flipped;
///   dup      it is delivered twice;
///   reorder  it is held back and delivered after the next frame.
/// Per ScanStart, with probability `cut`: the scan is cut after a random number of its point
/// frames (0..all): the rest of them and its ScanEnd are lost.
///
/// Spec strings: "drop=0.01,dup=0.01,reorder=0.01,corrupt=0.01,error=0.001,busoff=0.0005,cut=0.05"
/// (any subset, any order; each rate in [0, 1]).
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "levelscan/can/fake_can_bus.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"
#include "levelscan/protocol/protocol_config.hpp"
#include "levelscan/sim/replay.hpp"

namespace levelscan::sim {

/// Probabilities per frame (cut: per scan).
struct FaultRates {
  double drop = 0, dup = 0, reorder = 0, corrupt = 0, error = 0, busoff = 0, cut = 0;
  bool any() const {
    return drop > 0 || dup > 0 || reorder > 0 || corrupt > 0 || error > 0 || busoff > 0 || cut > 0;
  }
};

/// Parses a spec string (see above). kInvalidArgument with a one-line message in error[0..cap)
/// for an unknown name, a missing '=', a number that is not one, or a rate outside [0, 1].
Status parse_fault_spec(std::string_view spec, FaultRates& out, char* error, std::size_t cap);

/// Bits of ScanFaults::faults: what happened to a scan's frames.
namespace fault {
inline constexpr std::uint32_t kDropped = 1u << 0;
inline constexpr std::uint32_t kDuplicated = 1u << 1;
inline constexpr std::uint32_t kReordered = 1u << 2;
inline constexpr std::uint32_t kCorrupted = 1u << 3;
inline constexpr std::uint32_t kErrorFrame = 1u << 4;  ///< an error frame arrived during it
inline constexpr std::uint32_t kBusOffLoss = 1u << 5;  ///< frames lost while off the bus
inline constexpr std::uint32_t kCut = 1u << 6;
/// Faults that change the scan's own frames (error frames alone do not).
inline constexpr std::uint32_t kDamaging = kDropped | kDuplicated | kReordered | kCorrupted |
                                           kBusOffLoss | kCut;
}  // namespace fault

/// One input scan (from its ScanStart to the next) and the faults that touched its frames.
struct ScanFaults {
  std::uint32_t ordinal = 0;  ///< 0 for the first ScanStart of the input, 1 for the next...
  std::uint16_t scan_seq = 0;  ///< as the input's ScanStart said
  std::uint32_t faults = 0;    ///< fault::k* bits
};

struct FaultCounters {
  std::uint64_t frames_in = 0, frames_out = 0;
  std::uint64_t dropped = 0, duplicated = 0, reordered = 0, corrupted = 0;
  std::uint64_t error_frames = 0;  ///< error frames injected (bus-off ones included)
  std::uint64_t bus_offs = 0, frames_lost_bus_off = 0;
  std::uint64_t scans = 0, scans_cut = 0, frames_cut = 0;
  std::uint64_t scans_damaged = 0;    ///< scans with any fault::kDamaging bit
  std::uint64_t scans_unrecorded = 0;  ///< beyond kMaxRecordedScans
};

class FaultInjector final : public FrameSource {
 public:
  /// Scans recorded in scans(); later ones are only counted.
  static constexpr std::size_t kMaxRecordedScans = 4096;

  FaultInjector(FrameSource& inner, const protocol::ProtocolConfig& cfg, const FaultRates& rates,
                std::uint64_t seed);

  const FaultCounters& counters() const { return counters_; }
  /// The scans seen so far, in input order, with what was done to them.
  Span<const ScanFaults> scans() const {
    return {scans_.data(), static_cast<std::size_t>(recorded_)};
  }

 private:
  Status do_next(can::TimedCanFrame& out) override;
  const char* do_error() const override { return inner_.error(); }
  /// Takes one input frame and queues what it turns into.
  void process(const can::TimedCanFrame& in);
  void emit(const can::TimedCanFrame& f);
  void emit_error(std::uint32_t classes, std::uint8_t controller, std::uint64_t t_us);
  void mark(std::uint32_t bits);
  void begin_scan(const can::TimedCanFrame& in);
  bool is_scan_frame(const bus::CanFrame& f) const;
  std::uint64_t next_u64();
  double uniform();

  FrameSource& inner_;
  protocol::ProtocolConfig cfg_;
  FaultRates rates_;
  std::uint64_t rng_;
  FaultCounters counters_{};

  std::array<can::TimedCanFrame, 8> out_{};
  std::size_t out_head_ = 0, out_count_ = 0;
  bool held_ = false;  // a reordered frame waits for the next one
  can::TimedCanFrame held_frame_{};
  bool ended_ = false;
  std::uint64_t last_out_us_ = 0;

  bool in_scan_ = false;
  std::uint32_t scan_ordinal_ = 0;  // of the current scan (valid when in_scan_)
  bool cutting_ = false;            // the current scan is being cut
  std::uint32_t cut_after_ = 0;     // point frames still let through before the cut
  std::uint32_t lost_left_ = 0;     // bus-off: frames still to lose
  bool restart_due_ = false;        // bus-off: a kRestarted error frame is owed

  std::array<ScanFaults, kMaxRecordedScans> scans_{};
  std::uint32_t recorded_ = 0;
};

}  // namespace levelscan::sim
