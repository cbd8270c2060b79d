#pragma once
/// levelscan-fw's per-scan printout, decoded from the frames it sent (so the printout proves the
/// frames): one line per scan with the wall and door, or why the scan was dropped.
#include <cstdint>
#include <cstdio>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/protocol/messages.hpp"
#include "levelscan/protocol/protocol_config.hpp"

namespace levelscan::firmware {

class ResultPrinter {
 public:
  ResultPrinter(const protocol::ProtocolConfig& cfg, std::FILE* out) : cfg_(cfg), out_(out) {}

  /// Feeds one sent frame; prints a line when a scan's wall and door are complete.
  void on_sent(const bus::CanFrame& frame);
  /// Frames sent that our own decoder refused (must stay 0).
  std::uint32_t decode_failures() const { return decode_failures_; }
  std::uint32_t scans_printed() const { return scans_printed_; }

 private:
  protocol::ProtocolConfig cfg_;
  std::FILE* out_;
  bool have_summary_ = false;
  protocol::Summary summary_{};
  WallReport wall_{};
  DoorReport door_{};
  std::uint32_t decode_failures_ = 0;
  std::uint32_t scans_printed_ = 0;
};

}  // namespace levelscan::firmware
