#include "levelscan/sim/lzf.hpp"

#include <cstring>

namespace levelscan::sim::lzf {

namespace {
constexpr std::size_t kMaxLiteral = 32;
constexpr std::size_t kMaxOffset = 1u << 13;  // 13 offset bits
constexpr std::size_t kMaxMatch = 264;        // 7 + 255 + 2
constexpr unsigned kHashBits = 14;

std::uint32_t hash3(const std::uint8_t* p) {
  const std::uint32_t v = (std::uint32_t{p[0]} << 16) | (std::uint32_t{p[1]} << 8) | p[2];
  return (v * 2654435761u) >> (32 - kHashBits);
}

void flush_literals(const std::uint8_t* in, std::size_t start, std::size_t end,
                    std::vector<std::uint8_t>* out) {
  while (start < end) {
    const std::size_t n = end - start < kMaxLiteral ? end - start : kMaxLiteral;
    out->push_back(static_cast<std::uint8_t>(n - 1));
    out->insert(out->end(), in + start, in + start + n);
    start += n;
  }
}
}  // namespace

const char* to_string(Error e) {
  switch (e) {
    case Error::kNone:
      return "ok";
    case Error::kTruncated:
      return "run needs more input than the stream has";
    case Error::kOutputOverflow:
      return "run writes past the declared uncompressed size";
    case Error::kBadBackReference:
      return "back reference before the start of the output";
    case Error::kShortOutput:
      return "stream ends before the declared uncompressed size";
  }
  return "unknown";
}

DecodeResult decompress(const std::uint8_t* in, std::size_t in_size, std::uint8_t* out,
                        std::size_t out_size) {
  std::size_t ip = 0;
  std::size_t op = 0;
  while (ip < in_size) {
    const std::size_t run = ip;
    const std::size_t ctrl = in[ip++];
    if (ctrl < kMaxLiteral) {
      const std::size_t len = ctrl + 1;
      if (len > in_size - ip) return {Error::kTruncated, run};
      if (len > out_size - op) return {Error::kOutputOverflow, run};
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
      continue;
    }
    std::size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_size) return {Error::kTruncated, run};
      len += in[ip++];
    }
    if (ip >= in_size) return {Error::kTruncated, run};
    const std::size_t back = ((ctrl & 0x1f) << 8) + in[ip++] + 1;
    len += 2;
    if (back > op) return {Error::kBadBackReference, run};
    if (len > out_size - op) return {Error::kOutputOverflow, run};
    const std::size_t ref = op - back;
    for (std::size_t i = 0; i < len; ++i) out[op + i] = out[ref + i];  // may overlap
    op += len;
  }
  if (op != out_size) return {Error::kShortOutput, ip};
  return {Error::kNone, ip};
}

std::vector<std::uint8_t> compress(const std::uint8_t* in, std::size_t size) {
  std::vector<std::uint8_t> out;
  out.reserve(size + size / kMaxLiteral + 1);
  std::vector<std::size_t> table(std::size_t{1} << kHashBits, 0);  // position + 1, 0 = empty
  std::size_t ip = 0;
  std::size_t lit = 0;  // start of the pending literal run
  while (ip + 2 < size) {
    const std::uint32_t h = hash3(in + ip);
    const std::size_t cand = table[h];
    table[h] = ip + 1;
    if (cand != 0) {
      const std::size_t ref = cand - 1;
      const std::size_t back = ip - ref;  // >= 1
      if (back <= kMaxOffset && std::memcmp(in + ref, in + ip, 3) == 0) {
        const std::size_t limit = size - ip < kMaxMatch ? size - ip : kMaxMatch;
        std::size_t len = 3;
        while (len < limit && in[ref + len] == in[ip + len]) ++len;
        flush_literals(in, lit, ip, &out);
        const std::size_t off = back - 1;
        const std::size_t l = len - 2;
        const auto hi = static_cast<std::uint8_t>(off >> 8);
        if (l < 7) {
          out.push_back(static_cast<std::uint8_t>((l << 5) | hi));
        } else {
          out.push_back(static_cast<std::uint8_t>((7u << 5) | hi));
          out.push_back(static_cast<std::uint8_t>(l - 7));
        }
        out.push_back(static_cast<std::uint8_t>(off & 0xff));
        const std::size_t end = ip + len;
        for (++ip; ip < end && ip + 2 < size; ++ip) table[hash3(in + ip)] = ip + 1;
        ip = end;
        lit = ip;
        continue;
      }
    }
    ++ip;
  }
  flush_literals(in, lit, size, &out);
  return out;
}

}  // namespace levelscan::sim::lzf
