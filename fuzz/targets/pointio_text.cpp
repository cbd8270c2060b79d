// Bytes as XYZ / CSV text, or sniffed (kAuto, which may pick any reader). The first byte picks
// the format and the units, the rest is the file.
#include "pointio_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using levelscan::sim::PointFormat;
  using levelscan::sim::Units;
  if (size < 1) return 0;
  static constexpr PointFormat kFormats[] = {PointFormat::kXyz, PointFormat::kCsv,
                                             PointFormat::kAuto};
  static constexpr Units kUnits[] = {Units::kMetres, Units::kCentimetres, Units::kMillimetres};
  static const char* const kNames[] = {"fuzz.xyz", "fuzz.csv", "fuzz.txt"};
  const unsigned pick = data[0] % 3u;
  const unsigned unit = (data[0] / 3u) % 3u;
  levelscan::fuzz::read_and_check(data + 1, size - 1, kFormats[pick], kUnits[unit], kNames[pick]);
  return 0;
}
