#pragma once
/// What a CAN bus can carry, from the frame formats (ISO 11898-1), to compare the firmware's
/// throughput with: bits per frame without stuffing and with the most stuff bits possible.
///
/// Classic data frame, 11-bit id, n bytes: SOF 1 + id 11 + RTR 1 + IDE 1 + r0 1 + DLC 4 + data 8n
/// + CRC 15 + CRC delimiter 1 + ACK 2 + EOF 7 + interframe space 3 = 47 + 8n bits; stuffing (a bit
/// after five equal ones, SOF..CRC, 34 + 8n bits) adds at most (34 + 8n - 1) / 4.
/// n = 8 (a Points frame): 111..135 bits.
///
/// CAN FD frame, 11-bit id, BRS, n > 16 bytes: at the nominal rate SOF 1 + id 11 + RRS 1 + IDE 1
/// + FDF 1 + res 1 + BRS 1 = 17 and ACK 2 + EOF 7 + IFS 3 = 12; at the data rate ESI 1 + DLC 4 +
/// data 8n + stuff count 4 + CRC-21 21 + fixed stuff bits 6 + CRC delimiter 1 = 37 + 8n. Dynamic
/// stuffing (SOF..data) adds at most (22 + 8n - 1) / 4, at most 4 of them in the nominal phase.
/// n = 64 (a full PointsFd frame, 10 points) at 1 / 5 Mbit/s: 138.8..168.6 us.
#include <cstdint>

namespace levelscan::bench {

/// Frames per second a saturated bus carries, best (no stuff bits) and worst (most stuff bits).
struct FrameRate {
  double best_per_s = 0, worst_per_s = 0;
};

constexpr FrameRate classic_rate(std::uint32_t bytes, double bps) {
  const double bits = 47.0 + 8.0 * bytes;
  const double stuff = static_cast<double>((34u + 8u * bytes - 1u) / 4u);
  return {bps / bits, bps / (bits + stuff)};
}

constexpr FrameRate fd_rate(std::uint32_t bytes, double nominal_bps, double data_bps) {
  const double nominal_bits = 17.0 + 12.0;
  const double data_bits = 37.0 + 8.0 * bytes;
  const double stuff = static_cast<double>((22u + 8u * bytes - 1u) / 4u);
  const double nominal_stuff = 4.0;
  const double best_s = nominal_bits / nominal_bps + data_bits / data_bps;
  const double worst_s = (nominal_bits + nominal_stuff) / nominal_bps +
                         (data_bits + stuff - nominal_stuff) / data_bps;
  return {1.0 / best_s, 1.0 / worst_s};
}

}  // namespace levelscan::bench
