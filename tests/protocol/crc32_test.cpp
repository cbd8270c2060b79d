#include "levelscan/protocol/crc32.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace lp = levelscan::protocol;

TEST(Crc32, CheckValueOfTheStandard) {
  const char* s = "123456789";
  EXPECT_EQ(lp::crc32(reinterpret_cast<const std::uint8_t*>(s), std::strlen(s)), 0xCBF43926u);
}

TEST(Crc32, EmptyIsZero) { EXPECT_EQ(lp::crc32(nullptr, 0), 0u); }

TEST(Crc32, IncrementalEqualsOneShot) {
  std::uint8_t buf[300];
  for (int i = 0; i < 300; ++i) buf[i] = static_cast<std::uint8_t>(i * 7 + 3);
  lp::Crc32 crc;
  crc.update(buf, 1);
  crc.update(buf + 1, 100);
  crc.update(buf + 101, 199);
  EXPECT_EQ(crc.value(), lp::crc32(buf, 300));
  crc.reset();
  EXPECT_EQ(crc.value(), 0u);
}

TEST(Crc32, DetectsASingleBitFlip) {
  std::uint8_t buf[64] = {};
  const std::uint32_t clean = lp::crc32(buf, sizeof(buf));
  for (int bit = 0; bit < 64 * 8; ++bit) {
    buf[bit / 8] = static_cast<std::uint8_t>(buf[bit / 8] ^ (1u << (bit % 8)));
    EXPECT_NE(lp::crc32(buf, sizeof(buf)), clean) << bit;
    buf[bit / 8] = static_cast<std::uint8_t>(buf[bit / 8] ^ (1u << (bit % 8)));
  }
}
