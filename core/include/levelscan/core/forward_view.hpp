#pragma once
/// The forward view (DESIGN.md, "Forward view"): from one scan looking along +X with the scanner
/// at the origin, the wall in front (the largest accepted plane of the X scan) and a door in it:
///  - leaf: a door-sized region at the wall's level cut off by the frame gap (flush), or a
///    door-sized plane a little behind the wall (recessed), standing on the wall's lower edge;
///  - opening: a door-sized notch in the wall's image reaching its lower edge, through which the
///    scanner sees past the wall. A notch that closer objects shadow is not a door.
///
/// Where the wall meets the floor, ceiling or a side wall, that surface's points at the wall's
/// level merge into the wall's image as a thin strip beyond the corner; the wall is clipped at
/// the corner line, found from that surface's points just in front of the wall.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "levelscan/core/bit_image.hpp"
#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/config.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "levelscan/core/results.hpp"
#include "levelscan/core/scan_params.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan {

/// Plausible door sizes and placement; every limit is a parameter.
struct DoorLimits {
  float min_width_m = 0.5f, max_width_m = 2.6f;
  float min_height_m = 1.6f, max_height_m = 3.2f;
  float max_recess_m = 0.4f;       ///< how far behind the wall a leaf may stand
  float floor_tolerance_m = 0.2f;  ///< a door's lower edge lies this close to the wall's
  float margin_m = 0.15f;          ///< a leaf lies inside the wall's box grown by this
  float max_shadowed = 0.3f;       ///< an opening is a shadow when more of it is occluded
};

struct ForwardParams {
  ScanParams scan;  ///< axis is forced to X
  /// Derive qD, kernels, hole filling and the sample footprint from the scan itself (a coarse
  /// first pass); false uses scan.* exactly as given.
  bool auto_tune = true;
  /// Self-alignment: a scanner is rarely square to the wall. Before the scan, search yaw and
  /// pitch within these limits (coarse to fine) for the rotation of the cloud about the scanner
  /// that maximises the wall's area, and analyse the rotated cloud.
  bool self_align = true;
  float max_yaw_deg = 20.0f, max_pitch_deg = 10.0f;
  /// Then roll about the wall's normal, from the horizontal surfaces (floor, ceiling, box tops)
  /// seen in the aligned cloud, within +-this (0: none); smaller rolls than
  /// kMinRollCorrection_deg are left alone. A fit up to kRollLimitMargin_deg beyond the limit is
  /// kept (a scanner rolled by the limit itself), one further out is a fit gone wrong and none is
  /// corrected. Part of the self-alignment: off with it, and when the yaw and pitch limits are
  /// both 0.
  float max_roll_deg = 8.0f;
  /// The search's last step (at least 0.5); the plane fits do the rest (from 1 deg as well as
  /// from 0.5 in the generated-scene sweeps, for four coarse scans fewer).
  float align_resolution_deg = 1.0f;
  DoorLimits door;
};

/// Sides of the wall, as bits of ForwardResult::wall_corners.
enum CornerSide : std::uint32_t { kCornerBottom = 1, kCornerTop = 2, kCornerLeft = 4, kCornerRight = 8 };

struct ForwardResult {
  WallReport wall;
  DoorReport door;
  float spacing_m = 0;             ///< sample spacing on the wall straight ahead
  float step_rad = 0;              ///< the scanner's angular step, as estimated
  /// The ratio of its tilt (row) step to its pan (column) step, as estimated (1: a square grid,
  /// or none found); step_rad is their geometric mean.
  float tilt_per_pan_step = 1;
  /// How well the sample cells tile the wall: the share of a patch of it their cells cover over
  /// the share their areas add up to (1 for a grid, about 0.63 for samples in random directions;
  /// 0: not measured), and the factor the cells' sides were scaled by for it (1 for a grid).
  float cell_tiling = 0;
  float cell_scale = 1;
  ScanParams used;                 ///< the parameters of the final scan
  std::uint32_t wall_corners = 0;  ///< sides where the wall meets a perpendicular surface
  float corner_line_m[4] = {0, 0, 0, 0};  ///< z bottom, z top, y left, y right of those sides
  /// Self-alignment: the cloud was rotated by Rz(yaw) * Ry(pitch) (standard right-handed
  /// matrices, about the scanner), then by Rx(roll), before the analysis; planes and the door
  /// centre are in that rotated frame (forward_rotation). Zero when self_align is off.
  float yaw_deg = 0, pitch_deg = 0;
  /// Then Rx(roll) about the wall's normal: the full rotation is Rx(roll) Rz(yaw) Ry(pitch)
  /// (forward_rotation). Zero when self_align is off or the roll was too small to correct.
  float roll_deg = 0;
  std::uint32_t align_scans = 0;   ///< coarse scans the search ran (angles seen before are not rescanned)
  std::uint32_t notches = 0;       ///< door-sized notches examined
  std::uint32_t shadowed = 0;      ///< of which rejected as shadows
  /// Pixels of the wall's mask cleared beyond the field of view: the cells of the outermost
  /// rays reach half a step past them, where the scan covers nothing.
  std::uint32_t fov_clipped_px = 0;
};

/// Rolls smaller than this are not corrected: at 0.15 deg a 5 m wall's edge moves by under a
/// quarter of a 2 cm pixel, and leaving them keeps square scans exactly as they were.
inline constexpr float kMinRollCorrection_deg = 0.15f;
/// The fits find a roll within +-0.025 deg (595 generated scenes rolled by 0.15-8 deg): a scanner
/// rolled by max_roll_deg is found up to this far beyond it, still no fit gone wrong.
inline constexpr float kRollLimitMargin_deg = 0.1f;

/// The rotation the forward view analysed the cloud in: Rx(roll) Rz(yaw) Ry(pitch), applied to
/// the input (sensor-frame) points; its transpose takes the result's positions back.
Eigen::Matrix3f forward_rotation(const ForwardResult& r);
/// The same from the angles (degrees).
Eigen::Matrix3f forward_rotation(float yaw_deg, float pitch_deg, float roll_deg);

namespace detail {
class TilingProbe;
}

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
  /// The wall's clipped mask of the last analysis (in the wall plane's level-image frame).
  const BitImage& wall_mask() const { return mask_; }
  std::size_t workspace_bytes() const;

 private:
  struct Region {  // a labelled part of a mask, in that mask's pixels
    std::uint32_t pixels = 0, edges = 0;
    std::uint32_t min_x = 0, min_y = 0, max_x = 0, max_y = 0;
    double corner_share_px = 0;  // the pixels' share up to clipped corner lines (corner_share)
  };
  struct Notch {
    std::uint32_t col0 = 0, col1 = 0;  // inclusive pixel columns
    float height_px = 0;               // median notch height above the lower edge
    double pixels = 0;
  };

  /// The points analysed: the caller's cloud or, after the self-alignment, that cloud turned by
  /// `r`. Turned coordinates are computed where they are used (no rotated copy is kept), each
  /// as r(i,0) x + (r(i,1) y + r(i,2) z): the order in which Eigen evaluates r * p, which the
  /// earlier rotated copy was made with.
  struct Points {
    CloudView cloud;
    Eigen::Matrix3f r = Eigen::Matrix3f::Identity();
    bool turned = false;
    std::size_t size() const { return cloud.size(); }
    float x(std::size_t i) const { return turned ? turn(0, i) : cloud.x(i); }
    float y(std::size_t i) const { return turned ? turn(1, i) : cloud.y(i); }
    float z(std::size_t i) const { return turned ? turn(2, i) : cloud.z(i); }
    float turn(Eigen::Index row, std::size_t i) const {
      return r(row, 0) * cloud.x(i) + (r(row, 1) * cloud.y(i) + r(row, 2) * cloud.z(i));
    }
  };

  Status scan(const Points& pts, const ScanParams& params);
  /// scan(pts, params) of the points this call's coarse pass scanned last (`sorted`, which
  /// auto_params sets): their sort into levels is swept again when it holds (the same lvlS and
  /// range), else a full scan, after which `sorted` is false.
  Status scan_sorted(const Points& pts, const ScanParams& params, bool& sorted);
  Status analyse_view(const Points& cloud, const ForwardParams& params, ForwardResult& out);
  Status find_wall_and_door(const Points& cloud, const ForwardParams& params, ForwardResult& out);
  Status align(const CloudView& cloud, const ForwardParams& params, ForwardResult& out,
               Points& aligned);
  CloudView align_subsample(const CloudView& cloud);
  float wall_area_at(const Points& sub, const ScanParams& coarse, std::optional<PlaneStats>& wall);
  struct WallFit {
    Eigen::Vector3d coef = Eigen::Vector3d::Zero();  // x = coef . (1, y, z)
    double sigma_m = 0;                               // robust sigma of the residuals
  };
  bool fit_wall_plane(const Points& pts, const PlaneStats& wall, const BitImage& img, float qd_m,
                      float lvls_m, WallFit& fit, bool search_tilt = false);
  bool fit_wall_normal(const Points& sub, const PlaneStats& wall, const ScanParams& coarse,
                       Eigen::Vector3f& normal, double& sigma_m, bool search_tilt = false);
  bool fit_roll(const Points& sub, const ScanParams& coarse, bool agree, float search_deg,
                float& roll_deg, bool& searched);
  float search_roll(const Points& up, const PlaneStats& pivot, float lvls_m, float max_deg) const;
  /// (door_height_m: DoorLimits::min_height_m; parts that tall are left to the door search)
  /// trim_share > 0: cells were scaled by cell_scale, and trim_by_rays trims them back.
  Status redraw_wall_mask(const Points& pts, const PlaneStats& wall, const ScanParams& sp, float door_height_m,
                          float trim_share, float cell_scale);
  void trim_by_rays(const Points& pts, const PlaneStats& wall, const BitImage& img, float share, float cell_scale) const;
  double trim_off_m() const;  ///< how far off the wall's plane a point's ray missed it
  float rays_per_outline_spacing(const Points& pts, const ForwardResult& r) const;
  /// The scanner's field of view from its points (sensor frame), as a pan/tilt grid's and as a
  /// pinhole's: the extreme y/x of the rays, the extreme signed squares of their tilts'
  /// tangents z|z| / (x^2 + y^2), and the extreme z/x; infinite where there is no edge.
  struct FieldOfView {  // (by default without edges)
    static constexpr float kInf = std::numeric_limits<float>::infinity();
    float pan_lo = -kInf, pan_hi = kInf, tilt2_lo = -kInf, tilt2_hi = kInf, v_lo = -kInf, v_hi = kInf;
  };
  static FieldOfView field_of_view(const CloudView& raw);
  static FieldOfView shrink(const FieldOfView& f, float by_rad);  ///< each edge inwards by by_rad
  /// The rays of the wall mask's pixels against a field of view: pixel centre (u, v) of the level
  /// plane x = L is the ray r^T (L, u, v) in the scanner's frame.
  struct ViewRays {
    FieldOfView fov;
    Eigen::Vector3f c0 = Eigen::Vector3f::Zero(), c1 = Eigen::Vector3f::Zero(), c2 = Eigen::Vector3f::Zero();
    Eigen::Vector2f origin_m = Eigen::Vector2f::Zero();  // the mask's (u, v) origin
    float qd_m = 0;
    ViewRays() = default;  // a view without edges
    bool edged() const;    ///< some side of the view is an edge
    ViewRays(const FieldOfView& f, const Eigen::Matrix3f& r, const PlaneStats& wall, float qd);
    bool outside(const FieldOfView& g, float u, float v) const;
    bool outside(float u, float v) const { return outside(fov, u, v); }
    /// Whether pixel (x, y)'s centre, x and y as signed pixel indices, is outside.
    bool outside_px(std::int64_t x, std::int64_t y) const {
      return outside(origin_m.x() + (static_cast<float>(x) + 0.5f) * qd_m,
                     origin_m.y() + (static_cast<float>(y) + 0.5f) * qd_m);
    }
  };
  std::uint32_t clip_to_fov(const PlaneStats& wall);
  bool continues_past_view(std::uint32_t x, int dir) const;
  /// `sorted`: the scanner's last scan is this call's coarse pass (false when untuned).
  /// Also sets res's step_rad, tilt_per_pan_step, cell_tiling and cell_scale.
  Status auto_params(const Points& cloud, const ForwardParams& params, ScanParams& out, ForwardResult& res,
                     bool& sorted);
  /// Starts probe_ on a square of the wall's coarse image (img, pixels kCoarseQd_m) near the
  /// plane's middle that is wall all over, for samples about spacing_m apart; none when the
  /// wall has no such square.
  void place_tiling_probe(const PlaneStats& wall, const BitImage& img, float spacing_m);
  void fit_image_capacity(float extent_u, float extent_v, ScanParams& sp);
  struct Corners {
    std::uint32_t sides = 0;             // CornerSide bits
    float line_m[4] = {0, 0, 0, 0};      // z bottom, z top, y left, y right
  };
  Corners find_corners(const Points& cloud, const PlaneStats& p, float spacing_m, float x_near,
                       float x_far, bool recentre) const;
  void clip_to_corners(const BitImage& img, const PlaneStats& frame, const Corners& r,
                       std::uint32_t sides) const;
  double corner_share_px(const BitImage& img, const PlaneStats& frame, const Corners& r,
                         std::uint32_t sides) const;
  double corner_share_px(std::uint32_t label, const BitImage& img, const PlaneStats& frame, const Corners& r,
                         std::uint32_t sides) const;
  template <class RowPx, class ColumnPx>
  double corner_share(const BitImage& img, const PlaneStats& frame, const Corners& r, std::uint32_t sides,
                      RowPx row_px, ColumnPx column_px) const;
  Status label(const BitImage& img, std::uint32_t& count);
  float region_area(const Region& g, float spacing_m) const;
  void find_leaf(const Points& cloud, const ForwardParams& params, const Region& body,
                 ForwardResult& out, bool flush_only = false);
  void split_leaf_by_depth(const Points& cloud, const ForwardParams& params, const Region& body,
                           ForwardResult& out);
  Status find_opening(const Points& cloud, const ForwardParams& params, const Region& body,
                      ForwardResult& out);
  std::uint32_t find_notches(const Region& body, float floor_px, const DoorLimits& lim,
                             float spacing_m, Span<Notch> best);
  std::uint32_t complete_frame_gaps(const BitImage& sep, const DoorLimits& lim, float spacing_m,
                                    std::uint32_t floor_row, bool carry_slits);
  /// The wall's mask told apart into parts: the body (largest), whether there are parts at all,
  /// and the pixels of the moat complete_frame_gaps cut round a leaf (0: it cut none).
  struct Parts {
    Region body;
    bool any = false;
    std::uint32_t moat_px = 0;
  };
  Status separate_parts(const PlaneStats& wall, const Corners& wc, const DoorLimits& lim, bool carry_slits,
                        ForwardResult& out, Parts& parts);
  float part_depth(const Points& cloud, const PlaneStats& wall, std::uint32_t c) const;
  float covers_body(const PlaneStats& p, std::uint32_t c, const PlaneStats& wall) const;
  /// f(x, y, pixel) for each pixel of part c of p's image (the last labelling): the wall body's
  /// pixel its centre meets along its ray, if any.
  template <class F>
  void for_part_on_wall(const PlaneStats& p, std::uint32_t c, const PlaneStats& wall, F&& f) const;
  /// Clears the pixels of part c of p's image that lie on the wall's body along the rays
  /// (kLeafOverBodyDepth_px within it); how many.
  std::uint32_t clear_over_body(const BitImage& img, const PlaneStats& p, std::uint32_t c, const PlaneStats& wall) const;
  std::uint32_t clear_reveal_spill(const PlaneStats& wall, const Corners& reveal,
                                   const ForwardResult& out);
  double hole_pixels_in_column(std::uint32_t x, float floor_px, std::uint32_t top) const;
  /// What closer objects hide of the wall: their points projected onto its level, in blocks of
  /// `block` mask pixels (block 0: none projected).
  struct Occluders {
    BitImage blocks;
    std::uint32_t block = 0;
    bool covers(std::uint32_t x, std::uint32_t y) const { return blocks.get(x / block, y / block); }
  };
  /// What stands well in front of the wall, projected along its rays onto the wall's level in
  /// blocks; rays that meet the wall's plane below floor_m (the floor line) pass nothing they
  /// could hide above it (the floor before the wall) and are left out.
  Occluders project_occluders(const Points& cloud, const PlaneStats& wall,
                              float floor_m = -std::numeric_limits<float>::infinity());
  float shadowed_fraction(const Occluders& occ, const Notch& n, float floor_px) const;
  /// The median of column_bottom_ over columns c0..c1 (in heights_).
  std::uint32_t median_bottom(std::uint32_t c0, std::uint32_t c1);
  /// The widest run of n's columns that the scan sees through (kMinSeenThroughShare), as a notch,
  /// when it is wide and tall enough for a doorway a box hides beside it.
  bool seen_through(const BitImage& hid, const Notch& n, float floor_px, const DoorLimits& lim, Notch& seen);
  /// Whether the rays through the notch n meet the room beyond a doorway (kMinSeenBeyond), not a
  /// recessed leaf (kMaxLeafBehindOpening).
  bool seen_beyond(const Points& cloud, const PlaneStats& wall, const BitImage& hid, const Notch& n, float floor_px,
                   float spacing_m, const DoorLimits& lim) const;
  /// The pixels of the wall's mask that closer objects hide, at the mask's resolution (in the
  /// idle other_words_).
  BitImage hidden_image(const Points& cloud, const PlaneStats& wall, const ScanParams& sp);

  LevelScanner scanner_;
  /// The scanner's labelling buffers and morphology scratch image, lent for the mask work
  /// between its scans: every scanner_.scan() and render_*() overwrites them, so a labelling
  /// is read before the next render (the wall mask's parts before find_leaf renders planes).
  /// split_leaf_by_depth keeps its points' pixels and residuals in runs and parent;
  /// fit_wall_plane stages its points' turned coordinates in runs (read back within the call).
  LevelScanner::LabelScratch lent_;
  std::unique_ptr<detail::TilingProbe> probe_;  // (made at construction)
  /// The image words below, in one block: between analyses (and so during the self-alignment,
  /// which renders no image) the block holds the alignment's subsample as floats (align).
  std::vector<std::uint64_t> image_words_;
  Span<std::uint64_t> mask_words_, body_words_, other_words_, occluder_words_;
  std::vector<std::uint32_t> column_bottom_, heights_;
  /// split_leaf_by_depth's profiles: residual sums and point counts per column, then per row.
  std::vector<double> profile_sum_;
  std::vector<std::uint32_t> profile_n_;
  WallFit wall_fit_;          // the wall's plane of the current analysis (redraw_wall_mask)
  bool wall_fitted_ = false;
  BitImage mask_, body_;
  float qd_ = 0, lvls_ = 0, footprint_ = 0, footprint_tilt_ = 0;  // of the current analysis
  CellModel cell_model_ = CellModel::kPanTilt;
  float cell_roll_ = 0;
  ViewRays view_;  // the current analysis's field of view, on its wall's level plane
  double qd2() const { return static_cast<double>(qd_) * static_cast<double>(qd_); }
  std::uint32_t notches_ = 0;
  std::uint32_t mask_regions_ = 0;  // parts of the wall's clipped mask, labelled in lent_.shapes
  std::uint32_t labelled_runs_ = 0;  // runs of the last label()
  std::uint32_t band_px_ = 0;  // height of the floor band above the floor line
};

}  // namespace levelscan
