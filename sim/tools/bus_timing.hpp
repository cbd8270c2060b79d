#pragma once
/// How long a frame occupies a CAN bus, bit stuffing included: the spacing of a recorded scan's
/// timestamps, and the bus's capacity when comparing with the firmware's throughput.
///
/// Classic frames are exact: SOF through CRC (CRC-15 computed) stuffed after five equal bits, then
/// CRC delimiter, ACK slot and delimiter, 7-bit EOF and the 3-bit interframe space. CAN FD
/// frames: dynamic stuffing exact from SOF to the last data bit; the stuff-count and CRC-17/21
/// field with its fixed stuff bits (ISO 11898-1:2015); bits from ESI to the CRC delimiter at the
/// data rate when BRS is set, the rest at the nominal rate.
#include <cstdint>

#include "levelscan/bus/can_frame.hpp"

namespace levelscan::tools {

/// Bits of a frame: at the nominal rate and, for FD with BRS, at the data rate.
struct FrameBits {
  std::uint32_t nominal = 0, data = 0;
};

/// The bits `frame` takes on the wire (data frames; a remote frame counts as classic, no data).
FrameBits frame_bits(const bus::CanFrame& frame);

/// Nanoseconds `frame` takes at `nominal_bps` (arbitration) and `data_bps` (FD data phase).
std::uint64_t frame_time_ns(const bus::CanFrame& frame, std::uint32_t nominal_bps,
                            std::uint32_t data_bps);

}  // namespace levelscan::tools
