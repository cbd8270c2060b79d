#pragma once
/// Every fixed capacity of levelscan, in one place. A Workspace is sized from a Capacities value
/// (defaults below) once, at start-up; nothing allocates after that.
#include <cstddef>
#include <cstdint>

namespace levelscan {

/// Default capacities: a 256k-point scan, images up to 1024 x 1024 pixels, 256 planes per scan.
inline constexpr std::uint32_t kDefaultMaxPoints = 256u * 1024u;
inline constexpr std::uint32_t kDefaultMaxImagePixels = 1024u * 1024u;
inline constexpr std::uint32_t kDefaultMaxImageSide = 4096u;
inline constexpr std::uint16_t kDefaultMaxPlanes = 256u;
inline constexpr std::uint32_t kDefaultMaxLevels = 4096u;
/// Components (8-connected parts of one level image, and of its background when small holes are
/// filled) per level. Noisy fine forward passes (qD ~4 mm, ~8 mm range noise) need more than 2048;
/// each costs ~236 bytes in a LevelScanner.
inline constexpr std::uint32_t kDefaultMaxComponentsPerLevel = 4096u;
/// Holes (background components) the small-hole fill labels in one level image, at least. A
/// noisy wall at fine pixels has more than 4,096 (the bundled office_door_flush at qD 3.2 mm:
/// 10 mm range noise, 1% dropouts), and a level whose holes overflow goes unscanned (counted),
/// which made the forward view scan again with coarser pixels. 28 bytes each.
inline constexpr std::uint32_t kMinHoleComponents = 16384u;

/// Hard upper bounds: they keep every index in its integer type and every exact sum in range.
inline constexpr std::uint32_t kMaxPointsLimit = 1u << 22;        // 4M: labels fit int32, sums fit int64
inline constexpr std::uint32_t kMaxImagePixelsLimit = 1u << 26;   // 64M pixels: pixel index fits uint32
inline constexpr std::uint32_t kMaxImageSideLimit = 1u << 15;     // row/column fits uint16 arithmetic
inline constexpr std::uint16_t kMaxPlanesLimit = 4096u;           // plane ids fit the CAN plane index
inline constexpr std::uint32_t kMaxLevelsLimit = 1u << 20;
inline constexpr std::uint32_t kMaxComponentsLimit = 1u << 16;  // labels fit a Run's 16 bits

/// The scan-axis coordinate is kept as an integer tick of lvlS / kTicksPerLevelStep, so level
/// windows and means are exact and independent of the order of the input points.
inline constexpr std::int32_t kTicksPerLevelStep = 1 << 12;
/// In-plane coordinates are kept as ticks of qD / kSubPixelTicks for exact per-plane statistics
/// (squares fit int64, their sums an int128).
inline constexpr std::int32_t kSubPixelTicks = 1 << 16;  // with kMaxImageSideLimit: < 2^31
/// Bin width of the scan-axis mode, as a fraction of lvlS (the in-plane mode bins are pixels).
inline constexpr std::int32_t kModeBinsPerLevelStep = 8;
/// In-plane mode bins of one level, per pixel of max_image_side: a candidate plane takes one per
/// pixel column and row of its box, so this is room for 8 candidates spanning a square image
/// each (a plane beyond it is counted in ScanSummary::planes_dropped).
inline constexpr std::uint32_t kModeBinsPerImageSide = 16u;
/// The forward view's tiling probe (how well the sample cells tile the wall): points it keeps
/// from a patch of the wall (a grid's patch of 40 spacings and its margin hold about 1,850; its
/// side shrinks to fit more, as a spacing from the coarse plane, whose points range noise can
/// split between two level windows, makes it) and the side of its count image in pixels (about 5 to a
/// spacing). Fixed: 32 KB and 36 KB of the workspace.
inline constexpr std::uint32_t kTilingProbePoints = 4096u;
inline constexpr std::uint32_t kTilingProbeSide_px = 192u;

static_assert(kDefaultMaxPoints <= kMaxPointsLimit, "points capacity out of range");
static_assert(kDefaultMaxImagePixels <= kMaxImagePixelsLimit, "image capacity out of range");
static_assert(kDefaultMaxImageSide <= kMaxImageSideLimit, "image side out of range");
static_assert(kDefaultMaxPlanes <= kMaxPlanesLimit, "planes capacity out of range");
static_assert(kDefaultMaxLevels <= kMaxLevelsLimit, "levels capacity out of range");
static_assert(kDefaultMaxComponentsPerLevel <= kMaxComponentsLimit, "components capacity out of range");
static_assert(kTicksPerLevelStep % kModeBinsPerLevelStep == 0, "mode bins must divide ticks");

/// The capacities one Workspace is built with; check() tells whether they are within the limits.
struct Capacities {
  std::uint32_t max_points = kDefaultMaxPoints;
  std::uint32_t max_image_pixels = kDefaultMaxImagePixels;
  std::uint32_t max_image_side = kDefaultMaxImageSide;
  std::uint16_t max_planes = kDefaultMaxPlanes;
  std::uint32_t max_levels = kDefaultMaxLevels;
  std::uint32_t max_components_per_level = kDefaultMaxComponentsPerLevel;

  constexpr bool valid() const {
    return max_points >= 1 && max_points <= kMaxPointsLimit && max_image_pixels >= 1 &&
           max_image_pixels <= kMaxImagePixelsLimit && max_image_side >= 1 &&
           max_image_side <= kMaxImageSideLimit && max_planes >= 1 && max_planes <= kMaxPlanesLimit &&
           max_levels >= 1 && max_levels <= kMaxLevelsLimit && max_components_per_level >= 1 &&
           max_components_per_level <= kMaxComponentsLimit;
  }
};

}  // namespace levelscan
