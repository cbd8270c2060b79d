#pragma once
/// LZF (Marc Lehmann's liblzf format, as used by PCD binary_compressed), written from the format:
/// a stream of runs, each starting with a control byte c.
///   c <  32: literal run of c + 1 bytes that follow.
///   c >= 32: back reference; len = c >> 5 (7 means "add the next byte"), then one more byte;
///            copy len + 2 bytes from `out - ((c & 31) << 8 | byte) - 1` (overlap allowed).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace levelscan::sim::lzf {

/// An LZF stream never expands more than this (3 input bytes yield at most 264).
inline constexpr std::size_t kMaxExpansion = 88;

enum class Error : std::uint8_t {
  kNone,
  kTruncated,         ///< a run needs more input bytes than there are
  kOutputOverflow,    ///< a run writes past the expected output size
  kBadBackReference,  ///< a back reference points before the start of the output
  kShortOutput,       ///< the input ended before the expected output size was reached
};

const char* to_string(Error e);

struct DecodeResult {
  Error error = Error::kNone;
  std::size_t in_offset = 0;  ///< offset of the run where decoding stopped (error) or input size
};

/// Decodes exactly out_size bytes from exactly in_size bytes; anything else is an error.
DecodeResult decompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                        std::size_t out_size);

/// Encodes `size` bytes (greedy, hash of three bytes); output is at most size + size / 32 + 1.
std::vector<std::uint8_t> compress(const std::uint8_t* in, std::size_t size);

}  // namespace levelscan::sim::lzf
