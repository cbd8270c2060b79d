// The LZF codec on its own: hand-made streams from the format description, each error kind with
// its offset, and encoder/decoder round trips over many kinds of data.
#include <random>
#include <string>
#include <vector>

#include "levelscan/sim/lzf.hpp"
#include "pointio_test_files.hpp"

namespace levelscan::sim {
namespace {

using Bytes = std::vector<std::uint8_t>;

lzf::DecodeResult decode(const Bytes& in, std::size_t out_size, Bytes* out) {
  out->assign(out_size, 0xAA);
  return lzf::decompress(in.data(), in.size(), out->data(), out->size());
}

TEST(Lzf, HandMadeStreams) {
  Bytes out;
  // Literal run "abc".
  ASSERT_EQ(decode({0x02, 'a', 'b', 'c'}, 3, &out).error, lzf::Error::kNone);
  EXPECT_EQ(out, (Bytes{'a', 'b', 'c'}));
  // "ab", then 4 bytes from 2 back (overlapping copy): "ababab".
  ASSERT_EQ(decode({0x01, 'a', 'b', 0x40, 0x01}, 6, &out).error, lzf::Error::kNone);
  EXPECT_EQ(out, (Bytes{'a', 'b', 'a', 'b', 'a', 'b'}));
  // "a", then the longest run: 7 + 255 + 2 = 264 bytes from 1 back.
  ASSERT_EQ(decode({0x00, 'a', 0xE0, 0xFF, 0x00}, 265, &out).error, lzf::Error::kNone);
  EXPECT_EQ(out, Bytes(265, 'a'));
  // A 13-bit offset: 0x1f00 + 0xff + 1 = 8192 back.
  Bytes far = {0x1f};
  for (int i = 0; i < 32; ++i) far.push_back(static_cast<std::uint8_t>(i));
  for (int k = 1; k < 256; ++k) {  // 8160 more literal bytes, 32 per run
    far.push_back(0x1f);
    for (int i = 0; i < 32; ++i) far.push_back(static_cast<std::uint8_t>(i + k));
  }
  far.insert(far.end(), {0x3f, 0xff});  // 3 bytes from 8192 back
  ASSERT_EQ(decode(far, 8195, &out).error, lzf::Error::kNone);
  EXPECT_EQ(out[8192], 0);
  EXPECT_EQ(out[8193], 1);
  EXPECT_EQ(out[8194], 2);
  // Empty stream, empty output.
  EXPECT_EQ(decode({}, 0, &out).error, lzf::Error::kNone);
}

TEST(Lzf, ErrorsAndWhereTheyStop) {
  Bytes out;
  const struct {
    Bytes in;
    std::size_t out_size;
    lzf::Error error;
    std::size_t at;
  } cases[] = {
      {{0x02, 'a', 'b'}, 3, lzf::Error::kTruncated, 0},
      {{0x00, 'a', 0x20}, 4, lzf::Error::kTruncated, 2},
      {{0x00, 'a', 0xE0}, 4, lzf::Error::kTruncated, 2},
      {{0x00, 'a', 0xE0, 0x01}, 4, lzf::Error::kTruncated, 2},
      {{0x00, 'a', 0x20, 0x01}, 4, lzf::Error::kBadBackReference, 2},
      {{0x20, 0x00}, 4, lzf::Error::kBadBackReference, 0},
      {{0x02, 'a', 'b', 'c'}, 2, lzf::Error::kOutputOverflow, 0},
      {{0x00, 'a', 0x20, 0x00}, 3, lzf::Error::kOutputOverflow, 2},
      {{0x00, 'a', 0x20, 0x00}, 5, lzf::Error::kShortOutput, 4},
      {{}, 1, lzf::Error::kShortOutput, 0},
  };
  for (const auto& c : cases) {
    const lzf::DecodeResult d = decode(c.in, c.out_size, &out);
    EXPECT_EQ(d.error, c.error) << lzf::to_string(d.error);
    EXPECT_EQ(d.in_offset, c.at);
  }
}

Bytes sample(int kind, std::size_t n, std::mt19937* rng) {
  Bytes b(n);
  for (std::size_t i = 0; i < n; ++i) {
    switch (kind) {
      case 0:
        b[i] = static_cast<std::uint8_t>((*rng)());
        break;  // incompressible
      case 1:
        b[i] = 0;
        break;  // one long run
      case 2:
        b[i] = static_cast<std::uint8_t>(i % 7);
        break;  // short period
      case 3:
        b[i] = static_cast<std::uint8_t>((*rng)() % 3);
        break;  // small alphabet
      default:
        b[i] = static_cast<std::uint8_t>((i / 300) % 2 ? (*rng)() : 'x');
        break;
    }
  }
  return b;
}

TEST(Lzf, RoundTripsManyInputs) {
  std::mt19937 rng(99);
  for (int kind = 0; kind < 5; ++kind) {
    for (std::size_t n : {0u, 1u, 2u, 3u, 4u, 31u, 32u, 33u, 264u, 265u, 1000u, 8193u, 100000u}) {
      SCOPED_TRACE("kind " + std::to_string(kind) + " size " + std::to_string(n));
      const Bytes in = sample(kind, n, &rng);
      const Bytes packed = lzf::compress(in.data(), in.size());
      EXPECT_LE(packed.size(), n + n / 32 + 1);
      if (kind == 1 && n >= 1000) {
        EXPECT_LT(packed.size(), n / 50);
      }
      Bytes out;
      const lzf::DecodeResult d = decode(packed, n, &out);
      ASSERT_EQ(d.error, lzf::Error::kNone) << lzf::to_string(d.error);
      EXPECT_EQ(d.in_offset, packed.size());
      EXPECT_EQ(out, in);
      // The same stream against a wrong size must fail, not succeed partially.
      if (n > 0) {
        EXPECT_NE(decode(packed, n - 1, &out).error, lzf::Error::kNone);
      }
      EXPECT_NE(decode(packed, n + 1, &out).error, lzf::Error::kNone);
    }
  }
}

}  // namespace
}  // namespace levelscan::sim
