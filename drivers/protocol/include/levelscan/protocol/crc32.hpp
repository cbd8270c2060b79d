#pragma once
/// CRC-32 as in IEEE 802.3 / zlib (reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF):
/// the ScanEnd check over the points' encoded bytes. crc32("123456789") == 0xCBF43926.
#include <cstddef>
#include <cstdint>

namespace levelscan::protocol {

/// An incremental CRC-32; feed bytes in order, read value() at any time.
class Crc32 {
 public:
  void update(const std::uint8_t* data, std::size_t size);
  std::uint32_t value() const { return state_ ^ 0xFFFFFFFFu; }
  void reset() { state_ = 0xFFFFFFFFu; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};

/// The CRC-32 of one buffer.
std::uint32_t crc32(const std::uint8_t* data, std::size_t size);

}  // namespace levelscan::protocol
