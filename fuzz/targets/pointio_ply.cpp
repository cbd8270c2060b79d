// Bytes as a PLY file (ascii, binary little and big endian, extra elements and list properties).
#include "pointio_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  levelscan::fuzz::read_and_check(data, size, levelscan::sim::PointFormat::kPly,
                                  levelscan::sim::Units::kMetres, "fuzz.ply");
  return 0;
}
