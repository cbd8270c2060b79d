#include "bus_timing.hpp"

#include <vector>

namespace levelscan::tools {

namespace {

/// Collects a frame's bits before stuffing, with CRC-15 over them for classic frames.
class BitStream {
 public:
  void push(std::uint32_t value, int bits) {
    for (int i = bits - 1; i >= 0; --i) push_bit(((value >> i) & 1u) != 0);
  }
  void push_bit(bool b) {
    bits_[n_++] = b;
    const unsigned crc = crc_;  // unsigned arithmetic: a uint16_t operand promotes to int
    const bool top = ((crc >> 14) & 1u) != 0;
    crc_ = static_cast<std::uint16_t>((crc << 1) & 0x7FFFu);
    if (top != b) crc_ ^= 0x4599u;
  }
  std::uint16_t crc15() const { return crc_; }
  /// Bits after dynamic stuffing (a complement after five equal bits, stuff bits counted too).
  std::uint32_t stuffed_length() const {
    std::uint32_t out = 0, run = 0;
    bool last = false;
    for (std::uint32_t i = 0; i < n_; ++i) {
      if (run == 5) {  // insert the stuff bit, which starts a new run
        ++out;
        last = !last;
        run = 1;
      }
      if (i > 0 && bits_[i] == last) {
        ++run;
      } else {
        run = 1;
      }
      last = bits_[i];
      ++out;
    }
    if (run == 5) ++out;  // a stuff bit follows the last five equal bits too
    return out;
  }

 private:
  bool bits_[64 * 8 + 64] = {};
  std::uint32_t n_ = 0;
  std::uint16_t crc_ = 0;
};

std::uint8_t dlc_for(std::uint8_t len) {
  if (len <= 8) return len;
  if (len <= 12) return 9;
  if (len <= 16) return 10;
  if (len <= 20) return 11;
  if (len <= 24) return 12;
  if (len <= 32) return 13;
  if (len <= 48) return 14;
  return 15;
}

void push_id(BitStream& s, const bus::CanFrame& f, bool fd) {
  s.push_bit(false);  // SOF
  if (f.extended) {
    s.push((f.id >> 18) & 0x7FFu, 11);
    s.push_bit(true);  // SRR
    s.push_bit(true);  // IDE
    s.push(f.id & 0x3FFFFu, 18);
    s.push_bit(!fd && f.remote);  // RTR (RRS in FD)
    if (fd) {
      s.push_bit(true);  // FDF
    } else {
      s.push_bit(false);  // r1
    }
    s.push_bit(false);  // r0 (res in FD)
  } else {
    s.push(f.id & 0x7FFu, 11);
    s.push_bit(!fd && f.remote);  // RTR / RRS
    s.push_bit(false);            // IDE
    s.push_bit(fd);               // r0 / FDF
    if (fd) s.push_bit(false);    // res
  }
}

}  // namespace

FrameBits frame_bits(const bus::CanFrame& f) {
  constexpr std::uint32_t kTail = 1 + 1 + 1 + 7 + 3;  // CRC delim, ACK, ACK delim, EOF, IFS
  const std::uint8_t len = f.remote ? 0 : f.len;
  BitStream s;
  push_id(s, f, f.fd);
  FrameBits out;
  if (!f.fd) {
    s.push(f.remote ? f.len : dlc_for(len), 4);
    for (std::uint8_t i = 0; i < len && i < bus::kClassicMaxLen; ++i) s.push(f.data[i], 8);
    s.push(s.crc15(), 15);
    out.nominal = s.stuffed_length() + kTail;
    return out;
  }
  // Arbitration phase: SOF .. BRS at the nominal rate (its stuffing is counted with the rest).
  const std::uint32_t arbitration = f.extended ? 1 + 11 + 1 + 1 + 18 + 1 + 1 + 1 : 1 + 11 + 1 + 1 + 1 + 1;
  s.push_bit(f.brs);
  s.push_bit(f.esi);
  s.push(dlc_for(len), 4);
  for (std::uint8_t i = 0; i < len; ++i) s.push(f.data[i], 8);
  const std::uint32_t stuffed = s.stuffed_length();
  const std::uint32_t unstuffed_head = arbitration + 1;  // through BRS
  const std::uint32_t crc_bits = len > 16 ? 21 : 17;
  const std::uint32_t crc_field = 4 + crc_bits + (4 + crc_bits + 3) / 4;  // + fixed stuff bits
  // Stuff bits are spread over the frame: charge them to each phase by its share of bits.
  const std::uint32_t raw = unstuffed_head + 1 + 4 + 8u * len;
  const std::uint32_t head = unstuffed_head + (stuffed - raw) * unstuffed_head / raw;
  const std::uint32_t data_phase = (stuffed - head) + crc_field + 1;  // + CRC delimiter
  if (f.brs) {
    out.nominal = head + (kTail - 1);
    out.data = data_phase;
  } else {
    out.nominal = head + data_phase + (kTail - 1);
  }
  return out;
}

std::uint64_t frame_time_ns(const bus::CanFrame& frame, std::uint32_t nominal_bps,
                            std::uint32_t data_bps) {
  const FrameBits b = frame_bits(frame);
  const auto ns = [](std::uint32_t bits, std::uint32_t bps) {
    return bps == 0 ? 0 : (std::uint64_t{bits} * 1'000'000'000u + bps - 1u) / bps;
  };
  return ns(b.nominal, nominal_bps) + ns(b.data, data_bps);
}

}  // namespace levelscan::tools
