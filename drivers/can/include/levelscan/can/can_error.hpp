#pragma once
/// CAN error frames as SocketCAN reports them (linux/can/error.h), decoded into counters and an
/// error state. Pure and platform-free so fakes, replay and the SocketCAN backend agree.
#include <cstdint>

#include "levelscan/bus/can_frame.hpp"

namespace levelscan::can {

/// Error classes carried in an error frame's `id` (same values as linux/can/error.h CAN_ERR_*).
namespace err {
inline constexpr std::uint32_t kTxTimeout = 0x001;   ///< TX timeout (by the netdevice driver)
inline constexpr std::uint32_t kLostArb = 0x002;     ///< lost arbitration, bit in data[0]
inline constexpr std::uint32_t kCrtl = 0x004;        ///< controller problems, data[1]
inline constexpr std::uint32_t kProt = 0x008;        ///< protocol violations, data[2..3]
inline constexpr std::uint32_t kTrx = 0x010;         ///< transceiver status, data[4]
inline constexpr std::uint32_t kAck = 0x020;         ///< no ACK received on transmission
inline constexpr std::uint32_t kBusOff = 0x040;      ///< bus off
inline constexpr std::uint32_t kBusError = 0x080;    ///< bus error (may flood)
inline constexpr std::uint32_t kRestarted = 0x100;   ///< controller restarted
inline constexpr std::uint32_t kCnt = 0x200;         ///< TX/RX error counters in data[6]/data[7]
inline constexpr std::uint32_t kAllClasses = 0x3FF;  ///< every class above

/// Controller status bits in data[1] of a kCrtl error frame.
inline constexpr std::uint8_t kCrtlRxOverflow = 0x01;
inline constexpr std::uint8_t kCrtlTxOverflow = 0x02;
inline constexpr std::uint8_t kCrtlRxWarning = 0x04;
inline constexpr std::uint8_t kCrtlTxWarning = 0x08;
inline constexpr std::uint8_t kCrtlRxPassive = 0x10;
inline constexpr std::uint8_t kCrtlTxPassive = 0x20;
inline constexpr std::uint8_t kCrtlActive = 0x40;  ///< recovered to error-active
}  // namespace err

/// Fault confinement state of the controller as last reported by error frames.
enum class CanErrorState : std::uint8_t {
  kErrorActive = 0,  ///< normal operation (also the state before any error frame)
  kErrorWarning,     ///< an error counter reached the warning level (96)
  kErrorPassive,     ///< an error counter reached 128
  kBusOff,           ///< TX error counter beyond 255: the controller left the bus
};

/// A stable short name for heartbeat/status reporting.
constexpr const char* to_string(CanErrorState s) {
  switch (s) {
    case CanErrorState::kErrorActive:
      return "error_active";
    case CanErrorState::kErrorWarning:
      return "error_warning";
    case CanErrorState::kErrorPassive:
      return "error_passive";
    case CanErrorState::kBusOff:
      return "bus_off";
  }
  return "unknown";
}

/// One error frame, decoded. Fields beyond the frame's `len` read as zero.
struct ErrorFrameInfo {
  std::uint32_t classes = 0;           ///< err::k* bits present
  std::uint8_t controller = 0;         ///< data[1] when kCrtl
  std::uint8_t protocol_type = 0;      ///< data[2] when kProt
  std::uint8_t protocol_location = 0;  ///< data[3] when kProt
  std::uint8_t transceiver = 0;        ///< data[4] when kTrx
  bool has_counters = false;           ///< kCnt present
  std::uint8_t tx_error_count = 0;     ///< data[6] when kCnt
  std::uint8_t rx_error_count = 0;     ///< data[7] when kCnt
};

/// Decodes an error frame (frame.error must be true; otherwise returns an empty info).
ErrorFrameInfo decode_error_frame(const bus::CanFrame& frame);

/// Builds the error frame a SocketCAN driver would report (for fakes, replay and tests).
bus::CanFrame make_error_frame(std::uint32_t classes, std::uint8_t controller = 0,
                               std::uint8_t tx_error_count = 0, std::uint8_t rx_error_count = 0);

/// The state after `info`: bus-off wins, a restart or kCrtlActive returns to error-active,
/// passive beats warning; frames that say nothing about the state keep `previous`.
CanErrorState next_error_state(CanErrorState previous, const ErrorFrameInfo& info);

}  // namespace levelscan::can
