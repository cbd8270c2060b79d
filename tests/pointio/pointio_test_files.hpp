#pragma once
// Test fixtures for the point-file suite: a scratch directory, byte-level file helpers and
// random clouds.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "levelscan/sim/point_io.hpp"

namespace levelscan::sim::testing {

/// A fresh directory under the test temp dir, removed with its files at the end of the test.
class ScratchDir {
 public:
  ScratchDir() {
    std::string tmpl = ::testing::TempDir() + "pointio_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    const char* made = ::mkdtemp(buf.data());
    path_ = made != nullptr ? made : "";
  }
  ~ScratchDir() {
    for (const std::string& f : files_) std::remove(f.c_str());
    ::rmdir(path_.c_str());
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;

  /// Path of a file in the directory (registered for removal).
  std::string file(const std::string& name) {
    files_.push_back(path_ + "/" + name);
    return files_.back();
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::vector<std::string> files_;
};

inline std::string read_bytes(const std::string& path) {
  std::string out;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return out;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) out.append(buf, n);
  std::fclose(f);
  return out;
}

inline bool write_bytes(const std::string& path, const std::string& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return false;
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  return std::fclose(f) == 0 && ok;
}

/// Parses bytes held in a string, as read_points_from_memory.
inline ReadResult parse(const std::string& bytes, PointFormat format = PointFormat::kAuto,
                        Units units = Units::kMetres, const std::string& name = "mem") {
  return read_points_from_memory(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(),
                                 format, units, name);
}

/// n random points over several magnitudes, with a few hand-picked awkward values first.
inline std::vector<float> random_cloud(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  std::uniform_int_distribution<int> expo(-6, 6);
  const float awkward[] = {0.0f,       -0.0f,    1.0f,    -1.0f,       0.1f,
                           1e-30f,     -3.4e38f, 3.4e38f, 123456.789f, 1.17549435e-38f,
                           0.3333333f, -7.5e-5f, 1e-45f,  -1e-40f,     2.5e-39f};
  std::vector<float> xyz(3 * n);
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    xyz[i] = i < sizeof awkward / sizeof awkward[0]
                 ? awkward[i]
                 : unit(rng) * std::pow(10.0f, static_cast<float>(expo(rng)));
  }
  return xyz;
}

/// True when two float arrays are equal bit for bit.
inline bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

/// Appends the bytes of a trivially copyable value; big_endian swaps them (hosts are little
/// endian).
template <typename T>
void put(std::string* out, T v, bool big_endian = false) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  out->append(b, sizeof(T));
}

/// The error must name the file and be one line.
inline ::testing::AssertionResult is_clean_error(const ReadResult& r, const std::string& name) {
  if (r.ok()) return ::testing::AssertionFailure() << "read succeeded";
  if (!r.cloud.xyz.empty()) return ::testing::AssertionFailure() << "partial cloud on error";
  if (r.error.rfind(name + ": ", 0) != 0) {
    return ::testing::AssertionFailure() << "error does not start with the name: " << r.error;
  }
  if (r.error.find('\n') != std::string::npos) {
    return ::testing::AssertionFailure() << "error spans lines: " << r.error;
  }
  return ::testing::AssertionSuccess();
}

}  // namespace levelscan::sim::testing
