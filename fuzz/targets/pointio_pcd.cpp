// Bytes as a PCD file (header, ascii / binary / binary_compressed data with LZF).
#include "pointio_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  levelscan::fuzz::read_and_check(data, size, levelscan::sim::PointFormat::kPcd,
                                  levelscan::sim::Units::kMetres, "fuzz.pcd");
  return 0;
}
