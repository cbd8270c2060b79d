#include "levelscan/firmware/cli_options.hpp"

#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace levelscan::firmware {
namespace {

const char kUsage[] =
    "usage: levelscan-fw (--can IFACE | --replay FILE.log [--realtime]) [options]\n"
    "\n"
    "Assembles the rangefinder's scans from CAN frames, finds the wall and the door in each, and\n"
    "sends the results back on the bus (drivers/protocol/levelscan.dbc).\n"
    "\n"
    "Frames in and out:\n"
    "  --can IFACE           a SocketCAN interface (can0, vcan0)\n"
    "  --replay FILE.log     a candump -l log through the same code path, as fast as possible\n"
    "                        (timers run on the recorded time)\n"
    "  --realtime            with --replay: deliver frames with their recorded timing\n"
    "  --emit FILE.log       write every frame sent as a candump -l log\n"
    "  --fd                  CAN FD: require it on --can (PointsFd frames; replay accepts both)\n"
    "  --rx-buffer-kb KB     socket receive buffer, default 4096: frames wait there while a scan\n"
    "                        is analysed (capped by net.core.rmem_max); 0: kernel default\n"
    "  --node N              node id 0..63 (ids = base + 0x20 * N + offset), default 0\n"
    "  --base-id ID          base id (decimal or 0x hex), default 0x300\n"
    "  --extended-ids        29-bit ids\n"
    "Faults (with --replay, see sim/replay):\n"
    "  --faults SPEC         e.g. drop=0.01,dup=0.01,reorder=0.01,corrupt=0.01,error=0.001,\n"
    "                        busoff=0.0005,cut=0.05 (per frame; cut per scan)\n"
    "  --fault-seed N        seed of the fault draws, default 1 (same seed, same faults)\n"
    "GPIO (libgpiod; lines by chip label and line name):\n"
    "  --gpio-chip LABEL     the gpiochip's label (gpiodetect)\n"
    "  --trigger-line NAME   trigger input; without one every scan is analysed and published\n"
    "  --trigger-edge E      rising (default), falling or both: the edges that count\n"
    "  --trigger-action A    start (default): an edge arms, the next scan starting after it is\n"
    "                        published; close: an edge publishes the last scan completed before it\n"
    "  --status-line NAME    busy output: high from a scan's start through its analysis\n"
    "  --ready-line NAME     result-ready output: high once the results are on the bus\n"
    "                        (busy and ready both high: the last scan failed)\n"
    "  --active-low          every line is active when electrically low\n"
    "Timers and limits:\n"
    "  --heartbeat-ms MS     heartbeat period (six pages each), default 1000; 0: only at exit\n"
    "  --scan-timeout-ms MS  drop a scan whose frames stop for this long, default 250\n"
    "  --max-points N        scan buffer and workspace capacity, default 262144\n"
    "  --max-planes N        plane rows sent per scan (0..4095), default 256\n"
    "  --no-plane-details    send PlaneResult only (no PlaneDetail / PlaneExtent)\n"
    "  --deterministic       Summary.processing_time = 0: replays reproduce byte for byte\n"
    "  --quiet               no per-scan lines on stdout\n"
    "  -h, --help            this text\n"
    "\n"
    "Prints one line per scan (decoded from the frames it sent) and a final counters line.\n"
    "Exit status: 0 done (SIGINT/SIGTERM, or the end of a replay), 1 an interface, device or\n"
    "file failed (the message says which), 2 bad usage.\n";

Status fail(char* error, std::size_t cap, const char* fmt, ...) {
  if (error != nullptr && cap > 0) {
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(error, cap, fmt, ap);
    va_end(ap);
  }
  return Status::kInvalidArgument;
}

/// A whole unsigned number (decimal, or 0x hex) within [lo, hi].
bool parse_u64(const char* text, std::uint64_t lo, std::uint64_t hi, std::uint64_t& out) {
  if (text == nullptr || *text == '\0' || *text == '-' || *text == '+') return false;
  errno = 0;
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 0);
  if (errno != 0 || end == text || *end != '\0') return false;
  if (v < lo || v > hi) return false;
  out = v;
  return true;
}

}  // namespace

const char* usage_text() { return kUsage; }

Status parse_cli(int argc, const char* const* argv, CliOptions& out, char* error,
                 std::size_t error_cap) {
  out = CliOptions{};
  if (error != nullptr && error_cap > 0) error[0] = '\0';
  FirmwareConfig& cfg = out.config;
  for (int i = 1; i < argc; ++i) {
    const char* flag = argv[i];
    const auto is = [flag](const char* name) { return std::strcmp(flag, name) == 0; };
    // Flags that take a value.
    const char* value = nullptr;
    const auto take = [&](const char*& v) {
      if (i + 1 >= argc) return false;
      v = argv[++i];
      return true;
    };
    std::uint64_t n = 0;
    if (is("-h") || is("--help")) {
      out.help = true;
    } else if (is("--realtime")) {
      out.realtime = true;
    } else if (is("--fd")) {
      out.fd = true;
    } else if (is("--extended-ids")) {
      cfg.protocol.extended_ids = true;
    } else if (is("--active-low")) {
      out.active_low = true;
    } else if (is("--no-plane-details")) {
      cfg.plane_details = false;
    } else if (is("--deterministic")) {
      cfg.deterministic = true;
    } else if (is("--quiet")) {
      out.quiet = true;
    } else if (is("--can") || is("--replay") || is("--emit") || is("--gpio-chip") ||
               is("--trigger-line") || is("--status-line") || is("--ready-line") ||
               is("--faults") || is("--trigger-edge") || is("--trigger-action") ||
               is("--node") || is("--base-id") || is("--heartbeat-ms") ||
               is("--scan-timeout-ms") || is("--max-points") || is("--max-planes") ||
               is("--fault-seed") || is("--rx-buffer-kb")) {
      if (!take(value)) return fail(error, error_cap, "%s needs a value", flag);
      if (is("--can")) {
        out.can_iface = value;
      } else if (is("--replay")) {
        out.replay_path = value;
      } else if (is("--emit")) {
        out.emit_path = value;
      } else if (is("--gpio-chip")) {
        out.gpio_chip = value;
      } else if (is("--trigger-line")) {
        out.trigger_line = value;
      } else if (is("--status-line")) {
        out.status_line = value;
      } else if (is("--ready-line")) {
        out.ready_line = value;
      } else if (is("--faults")) {
        out.faults = value;
      } else if (is("--trigger-edge")) {
        if (std::strcmp(value, "rising") == 0) {
          out.trigger_edge = gpio::EdgeSelect::kRising;
        } else if (std::strcmp(value, "falling") == 0) {
          out.trigger_edge = gpio::EdgeSelect::kFalling;
        } else if (std::strcmp(value, "both") == 0) {
          out.trigger_edge = gpio::EdgeSelect::kBoth;
        } else {
          return fail(error, error_cap, "--trigger-edge: '%s' is not rising, falling or both",
                      value);
        }
      } else if (is("--trigger-action")) {
        if (std::strcmp(value, "start") == 0) {
          cfg.trigger_action = TriggerAction::kStart;
        } else if (std::strcmp(value, "close") == 0) {
          cfg.trigger_action = TriggerAction::kClose;
        } else {
          return fail(error, error_cap, "--trigger-action: '%s' is not start or close", value);
        }
      } else if (is("--node")) {
        if (!parse_u64(value, 0, 63, n)) {
          return fail(error, error_cap, "--node: '%s' is not a node id 0..63", value);
        }
        cfg.protocol.node_id = static_cast<std::uint8_t>(n);
      } else if (is("--base-id")) {
        if (!parse_u64(value, 0, bus::kExtIdMask, n)) {
          return fail(error, error_cap, "--base-id: '%s' is not a CAN id", value);
        }
        cfg.protocol.base_id = static_cast<std::uint32_t>(n);
      } else if (is("--heartbeat-ms")) {
        if (!parse_u64(value, 0, 3'600'000, n)) {
          return fail(error, error_cap, "--heartbeat-ms: '%s' is not 0..3600000", value);
        }
        cfg.heartbeat_period_us = static_cast<std::uint32_t>(n * 1000u);
      } else if (is("--scan-timeout-ms")) {
        if (!parse_u64(value, 1, 3'600'000, n)) {
          return fail(error, error_cap, "--scan-timeout-ms: '%s' is not 1..3600000", value);
        }
        cfg.scan_timeout_us = static_cast<std::uint32_t>(n * 1000u);
      } else if (is("--max-points")) {
        if (!parse_u64(value, 1, kMaxPointsLimit, n)) {
          return fail(error, error_cap, "--max-points: '%s' is not 1..%u", value,
                      static_cast<unsigned>(kMaxPointsLimit));
        }
        cfg.capacities.max_points = static_cast<std::uint32_t>(n);
      } else if (is("--max-planes")) {
        if (!parse_u64(value, 0, kMaxPublishedPlanes, n)) {
          return fail(error, error_cap, "--max-planes: '%s' is not 0..4095", value);
        }
        cfg.max_published_planes = static_cast<std::uint16_t>(n);
      } else if (is("--rx-buffer-kb")) {
        if (!parse_u64(value, 0, std::uint64_t{1024} * 1024, n)) {
          return fail(error, error_cap, "--rx-buffer-kb: '%s' is not 0..1048576", value);
        }
        out.rx_buffer_kb = static_cast<std::uint32_t>(n);
      } else if (is("--fault-seed")) {
        if (!parse_u64(value, 0, UINT64_MAX, n)) {
          return fail(error, error_cap, "--fault-seed: '%s' is not a number", value);
        }
        out.fault_seed = n;
      }
    } else {
      return fail(error, error_cap, "unknown argument '%s'", flag);
    }
  }
  if (out.help) return Status::kOk;
  if ((out.can_iface == nullptr) == (out.replay_path == nullptr)) {
    return fail(error, error_cap, "give exactly one of --can IFACE and --replay FILE.log");
  }
  if (out.realtime && out.replay_path == nullptr) {
    return fail(error, error_cap, "--realtime needs --replay");
  }
  if (out.faults != nullptr && out.replay_path == nullptr) {
    return fail(error, error_cap, "--faults needs --replay");
  }
  if ((out.trigger_line != nullptr || out.status_line != nullptr || out.ready_line != nullptr) &&
      out.gpio_chip == nullptr) {
    return fail(error, error_cap, "--trigger-line/--status-line/--ready-line need --gpio-chip");
  }
  if (out.ready_line != nullptr && out.status_line == nullptr) {
    return fail(error, error_cap, "--ready-line needs --status-line");
  }
  if (out.gpio_chip != nullptr && out.trigger_line == nullptr && out.status_line == nullptr) {
    return fail(error, error_cap, "--gpio-chip needs --trigger-line and/or --status-line");
  }
  cfg.protocol.fd = out.fd || out.replay_path != nullptr;
  if (protocol::validate(cfg.protocol) != Status::kOk) {
    return fail(error, error_cap,
                "--base-id 0x%X with --node %u: the node's ids do not fit %s", cfg.protocol.base_id,
                static_cast<unsigned>(cfg.protocol.node_id),
                cfg.protocol.extended_ids ? "29 bits" : "11 bits (try --extended-ids)");
  }
  return Status::kOk;
}

}  // namespace levelscan::firmware
