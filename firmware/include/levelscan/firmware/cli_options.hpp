#pragma once
/// levelscan-fw's command line: flags into a FirmwareConfig plus where the frames come from and
/// go to. Pure (no I/O), so every flag and every bad value is unit-tested.
#include <cstddef>
#include <cstdint>

#include "levelscan/core/status.hpp"
#include "levelscan/firmware/config.hpp"
#include "levelscan/gpio/gpio.hpp"

namespace levelscan::firmware {

struct CliOptions {
  const char* can_iface = nullptr;    ///< --can IFACE
  const char* replay_path = nullptr;  ///< --replay FILE.log
  bool realtime = false;              ///< --realtime: replay with the recorded timing
  const char* emit_path = nullptr;    ///< --emit FILE.log
  bool fd = false;                    ///< --fd: CAN FD required (PointsFd accepted)
  const char* gpio_chip = nullptr;    ///< --gpio-chip LABEL
  const char* trigger_line = nullptr;  ///< --trigger-line NAME
  const char* status_line = nullptr;   ///< --status-line NAME (busy)
  const char* ready_line = nullptr;    ///< --ready-line NAME (result ready; optional)
  bool active_low = false;             ///< --active-low: every line is active when low
  gpio::EdgeSelect trigger_edge = gpio::EdgeSelect::kRising;  ///< --trigger-edge
  const char* faults = nullptr;        ///< --faults SPEC (replay only; parsed by sim/replay)
  std::uint64_t fault_seed = 1;        ///< --fault-seed N
  /// --rx-buffer-kb: the socket's receive buffer, so frames wait in the kernel while a scan is
  /// analysed (capped by net.core.rmem_max); 0 keeps the kernel default.
  std::uint32_t rx_buffer_kb = 4096;
  bool quiet = false;                  ///< --quiet: no per-scan lines
  bool help = false;                   ///< --help / -h
  FirmwareConfig config{};             ///< --node, --base-id, timers, capacities, ...
};

/// Parses argv[1..argc). kOk, or kInvalidArgument with a one-line message in error[0..cap).
/// Exactly one of --can and --replay is required (unless --help).
Status parse_cli(int argc, const char* const* argv, CliOptions& out, char* error,
                 std::size_t error_cap);

/// The usage text --help prints.
const char* usage_text();

}  // namespace levelscan::firmware
