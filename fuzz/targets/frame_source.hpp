#pragma once
/// Turns fuzz bytes into CAN frames: any id, length, flags and payload, including the ones no
/// driver should deliver (len 9..255, FD remote, error frames with data), because a decoder must
/// not trust its caller.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>

#include "levelscan/bus/can_frame.hpp"

namespace levelscan::fuzz {

inline bus::CanFrame take_frame(FuzzedDataProvider& in) {
  bus::CanFrame f;
  const auto flags = in.ConsumeIntegral<std::uint8_t>();
  f.extended = (flags & 0x01u) != 0;
  f.fd = (flags & 0x02u) != 0;
  f.brs = (flags & 0x04u) != 0;
  f.esi = (flags & 0x08u) != 0;
  f.remote = (flags & 0x10u) != 0;
  f.error = (flags & 0x20u) != 0;
  // Mostly ids near the default block (0x300..0x33F) so the decoders are reached often.
  if ((flags & 0xC0u) == 0xC0u) {
    f.id = in.ConsumeIntegral<std::uint32_t>();
  } else {
    f.id = 0x300u + in.ConsumeIntegralInRange<std::uint32_t>(0, 0x3F);
  }
  const auto len = in.ConsumeIntegral<std::uint8_t>();
  // Lengths that decoders accept most of the time; sometimes anything.
  f.len = (len & 0x80u) != 0 ? len : static_cast<std::uint8_t>(len % (bus::kFdMaxLen + 1));
  for (std::uint8_t i = 0; i < bus::kFdMaxLen && in.remaining_bytes() > 0; ++i) {
    if (i >= (f.len > bus::kFdMaxLen ? bus::kFdMaxLen : f.len)) break;
    f.data[i] = in.ConsumeIntegral<std::uint8_t>();
  }
  return f;
}

}  // namespace levelscan::fuzz
