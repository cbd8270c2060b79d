#pragma once
/// The one CAN frame type every layer shares: protocol codec, SocketCAN backend, candump logs.
#include <array>
#include <cstdint>

namespace levelscan::bus {

inline constexpr std::uint8_t kClassicMaxLen = 8;
inline constexpr std::uint8_t kFdMaxLen = 64;
inline constexpr std::uint32_t kStdIdMask = 0x7FFu;
inline constexpr std::uint32_t kExtIdMask = 0x1FFFFFFFu;

/// A classic or FD data frame, or an error frame as SocketCAN reports it (error class in `id`).
struct CanFrame {
  std::uint32_t id = 0;     ///< 11- or 29-bit identifier (error class bits for error frames)
  std::uint8_t len = 0;     ///< payload bytes: 0..8 classic, one of the FD lengths up to 64
  bool extended = false;    ///< 29-bit identifier
  bool fd = false;          ///< CAN FD frame
  bool brs = false;         ///< FD bit-rate switch
  bool esi = false;         ///< FD error state indicator
  bool remote = false;      ///< classic remote request (no payload)
  bool error = false;       ///< error frame (SocketCAN CAN_ERR_FLAG)
  std::array<std::uint8_t, kFdMaxLen> data{};
};

/// Valid CAN FD payload lengths are 0..8, 12, 16, 20, 24, 32, 48, 64.
constexpr bool is_valid_fd_len(std::uint8_t len) {
  return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 ||
         len == 64;
}

/// The smallest valid FD length that holds `len` bytes (64 for anything larger).
constexpr std::uint8_t fd_len_for(std::uint8_t len) {
  constexpr std::uint8_t kLens[] = {8, 12, 16, 20, 24, 32, 48, 64};
  if (len <= 8) return len;
  for (std::uint8_t l : kLens) {
    if (len <= l) return l;
  }
  return 64;
}

}  // namespace levelscan::bus
