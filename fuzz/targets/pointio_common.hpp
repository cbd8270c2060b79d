#pragma once
/// Shared by the three point-file targets: read bytes as a point file and check what the reader
/// promises in sim/pointio/include/levelscan/sim/point_io.hpp.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include "../fuzz_check.hpp"
#include "levelscan/sim/point_io.hpp"

namespace levelscan::fuzz {

inline bool known_read_status(Status s) {
  return s == Status::kOk || s == Status::kNotFound || s == Status::kDataLoss ||
         s == Status::kInvalidArgument || s == Status::kResourceExhausted;
}

inline void read_and_check(const std::uint8_t* data, std::size_t size, sim::PointFormat format,
                           sim::Units units, const std::string& name) {
  const sim::ReadResult r = sim::read_points_from_memory(data, size, format, units, name);
  FUZZ_CHECK(known_read_status(r.status), "status is one the header documents");
  if (!r.ok()) {
    FUZZ_CHECK(r.cloud.xyz.empty(), "no partial cloud on error");
    FUZZ_CHECK(!r.error.empty(), "an error has a message");
    FUZZ_CHECK(r.error.find('\n') == std::string::npos, "the message is one line");
    FUZZ_CHECK(r.error.compare(0, name.size(), name) == 0, "the message names the file");
    return;
  }
  FUZZ_CHECK(r.error.empty(), "no message when ok");
  FUZZ_CHECK(r.cloud.xyz.size() % 3 == 0, "whole points");
  FUZZ_CHECK(r.stats.nan_skipped <= r.stats.points_read, "skipped <= read");
  FUZZ_CHECK(r.cloud.size() == r.stats.points_read - r.stats.nan_skipped,
             "cloud.size() == points_read - nan_skipped");
  for (float c : r.cloud.xyz) FUZZ_CHECK(std::isfinite(c), "finite points only");
}

}  // namespace levelscan::fuzz
