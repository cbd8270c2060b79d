#pragma once
/// The forward view (DESIGN.md, "Forward view"): from one scan looking along +X with the scanner
/// at the origin, the wall in front (the largest accepted plane of the X scan) and a door in it:
///  - leaf: a door-sized plane at the wall's level (flush, cut off by the frame gap) or a little
///    behind it (recessed), standing on the wall's lower edge;
///  - opening: a door-sized notch in the wall's image reaching its lower edge, through which the
///    scanner sees past the wall. A notch that closer objects shadow is not a door.
#include <cstdint>
#include <vector>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/config.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "levelscan/core/results.hpp"
#include "levelscan/core/scan_params.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan {

/// Plausible door sizes and placement; every limit is a parameter.
struct DoorLimits {
  float min_width_m = 0.6f, max_width_m = 2.6f;
  float min_height_m = 1.6f, max_height_m = 3.2f;
  float max_recess_m = 0.4f;       ///< how far behind the wall a leaf may stand
  float floor_tolerance_m = 0.2f;  ///< a door's lower edge lies this close to the wall's
  float margin_m = 0.15f;          ///< a leaf lies inside the wall's box grown by this
  float max_shadowed = 0.3f;       ///< an opening is a shadow when more of it is occluded
};

struct ForwardParams {
  ScanParams scan;  ///< axis is forced to X
  /// Derive qD, kernels and hole filling from the wall's sample spacing (a coarse first pass);
  /// set false to use scan.qD_m / close_px / open_px / fill_holes_max_m2 exactly as given.
  bool auto_tune = true;
  DoorLimits door;
};

struct ForwardResult {
  WallReport wall;
  DoorReport door;
  float spacing_m = 0;         ///< the wall's sample spacing (estimated)
  ScanParams used;             ///< the parameters of the final scan
  std::uint32_t notches = 0;   ///< door-sized notches examined
  std::uint32_t shadowed = 0;  ///< of which rejected as shadows
  std::uint32_t wall_corners = 0;  ///< sides where the wall meets a perpendicular surface
};

class ForwardView {
 public:
  explicit ForwardView(const Capacities& caps = Capacities{});
  ~ForwardView();
  ForwardView(const ForwardView&) = delete;
  ForwardView& operator=(const ForwardView&) = delete;

  /// Scans `cloud` along X and finds wall and door. kOk also when there is no wall (wall.found is
  /// false); errors as LevelScanner::scan.
  Status analyse(const CloudView& cloud, const ForwardParams& params, ForwardResult& out);
  /// The scanner of the final pass: its planes, labels and summary.
  const LevelScanner& scanner() const { return scanner_; }
  LevelScanner& scanner() { return scanner_; }
  std::size_t workspace_bytes() const;

 private:
  struct Notch {
    std::uint32_t col0 = 0, col1 = 0;  // inclusive pixel columns
    std::uint32_t height_px = 0;       // median notch height in pixels
    std::uint64_t pixels = 0;
  };
  /// Which sides of a plane meet a perpendicular surface (floor, ceiling, side wall), as
  /// bits 1 bottom, 2 top, 4 left (-Y), 8 right (+Y).
  std::uint32_t corner_sides(const CloudView& cloud, const PlaneStats& p, float qd, float lvls) const;
  void correct_corners(const CloudView& cloud, const PlaneStats& p, float qd, float lvls,
                       float& area, float& width, float& height, std::uint32_t& sides) const;
  Status auto_params(const CloudView& cloud, const ForwardParams& params, ScanParams& out,
                     float& spacing_m);
  void find_wall(ForwardResult& out) const;
  void find_leaf(const ForwardParams& params, ForwardResult& out) const;
  Status find_opening(const CloudView& cloud, const ForwardParams& params, ForwardResult& out);
  bool find_notch(const BitImage& mask, const PlaneStats& wall, const DoorLimits& lim, Notch& n);
  float shadowed_fraction(const CloudView& cloud, const PlaneStats& wall, const BitImage& mask,
                          const Notch& n);

  LevelScanner scanner_;
  std::vector<std::uint64_t> mask_words_, occluder_words_, scratch_words_;
  std::vector<std::uint32_t> column_bottom_, heights_;
  float params_qd_ = 0, params_lvls_ = 0;  // of the current analysis
  std::uint32_t notches_ = 0;
};

}  // namespace levelscan
