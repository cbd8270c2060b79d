#pragma once
/// Decomposition of a whole cloud into planes over many orientations (paper 2.4).
///
/// Orientations: h over [0, 360) in steps of step_h, v over [0, 180) in steps of step_v, and
/// R(h; v) = Rz(h) * Ry(v) (Eq. 11, standard right-handed rotation matrices). R is the scan
/// frame: its columns are the frame's axes in the input frame, so the cloud is scanned as
/// p' = R^T p along Z' (the paper's scan dimension), the scan direction in the input frame is
/// d = R e_z = (sin v cos h, sin v sin h, cos v), and results map back with p = R p'.
/// (Applying R itself to the cloud would make h a rotation about the scan axis, which changes no
/// level; the paper's Table 1 values, e.g. plane 4 at (0; 79) with negative Iphys x, fit R^T.)
///
///   Decomposer d(caps);                       // allocates once, here
///   d.begin(cloud, params);                   // no allocation from here on
///   d.scan_orientations(0, d.orientation_count());
///   d.finish();                               // merged planes, per-point labels
///
/// Threads (host side): one Decomposer per thread, each begin()s the same cloud and scans a
/// disjoint range of orientations; then one absorb()s the others and finish()es. The result is
/// identical for any split: every point keeps the candidate with the largest area (Eq. 10), ties
/// going to the lower orientation index and then the lower plane id, a strict total order.
///
/// Merging: the candidates that still own points after Eq. 10 are taken in that order; one whose
/// points lie mostly (merge_overlap) on a larger plane kept before it -- within merge_slab_m of
/// its fitted plane and inside its dilated pixel mask, in that plane's orientation -- and whose
/// normal is within merge_angle_deg of it, joins that plane (the same surface seen from a
/// neighbouring orientation, or the tail of its noise beyond the level window). Every final
/// plane's statistics are then recomputed from all its points in the orientation it was found.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "levelscan/core/bit_image.hpp"
#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/config.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "levelscan/core/results.hpp"
#include "levelscan/core/scan_params.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan {

/// Most orientations one decomposition may have (a 0.1 degree grid is 648,000).
inline constexpr std::uint32_t kMaxOrientations = 1u << 24;
/// Vertices of a plane's convex outline (more are thinned evenly, staying convex).
inline constexpr std::uint32_t kMaxOutlinePoints = 64;

struct DecomposeParams {
  float step_h_deg = 5.0f;  ///< horizontal step over [0, 360), (0, 360]
  float step_v_deg = 5.0f;  ///< vertical step over [0, 180), (0, 180]
  /// The level scan run at every orientation. axis is forced to Z, label_points on, and the
  /// range and origin projection off (they mean nothing in a rotated frame).
  ScanParams scan;
  float merge_angle_deg = 10.0f;  ///< normals further apart than this never merge, [0, 90]
  float merge_overlap = 0.8f;     ///< share of a candidate's points on the larger plane, (0, 1]
  float merge_slab_m = 0;         ///< half-width of that plane's slab; 0 = lvlS
};

/// kInvalidArgument for steps <= 0, NaN or beyond a half/full turn, a grid of more than
/// kMaxOrientations, merge parameters out of range, or invalid scan parameters.
Status validate(const DecomposeParams& p);

/// One orientation of the grid, index = iv * nh + ih.
struct Orientation {
  float h_deg = 0, v_deg = 0;
};

struct OrientationGrid {
  std::uint32_t nh = 0, nv = 0;
  float step_h_deg = 0, step_v_deg = 0;
  std::uint32_t count() const { return nh * nv; }
  Orientation at(std::uint32_t index) const;
};

/// The grid for the given steps (validated as in validate()).
Result<OrientationGrid> make_orientation_grid(float step_h_deg, float step_v_deg);

/// R(h; v) = Rz(h) * Ry(v), computed in double and rounded once, so every thread gets the same.
Eigen::Matrix3f decompose_rotation(float h_deg, float v_deg);

/// One plane of the decomposition: the paper's Table 1 row plus its pose in the input frame.
struct DecomposedPlane {  // NOLINT(bugprone-reserved-identifier): clang's implicit array copy
  std::uint16_t number = 0;       ///< 1-based, by decreasing area
  float h_deg = 0, v_deg = 0;     ///< R(h; v) of the orientation it was found at
  std::uint32_t orientation = 0;  ///< that orientation's grid index
  std::uint16_t scan_plane = 0;   ///< its plane id in that orientation's scan
  Eigen::Matrix3f rotation = Eigen::Matrix3f::Identity();  ///< R: p' = R^T p, p = R p'
  /// Recomputed from all its points in that frame: area (boundary-corrected, as the core),
  /// raster area, mean/var/std/mode per axis (x', y', z'), bbox, points, pixels; level_m is the
  /// dL it was found at; origin_m is Iphys, the corner of its own image's first pixel.
  PlaneStats stats;
  /// Unit, input frame, from a fit of all its points; facing the origin (the sensor), or along
  /// R e_z for a plane through the origin.
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  Eigen::Vector3f centroid_m = Eigen::Vector3f::Zero();  ///< input frame
  float rms_m = 0;               ///< rms distance of its points from their fitted plane
  std::uint16_t candidates = 1;  ///< orientation-planes merged into it (itself included)
  /// Convex outline of its pixel mask (pixel corners, so up to a pixel outside its points) on
  /// the fitted plane, input frame, counter-clockwise seen from the side the normal points to;
  /// outline_count vertices, the polygon closing on the first.
  std::uint16_t outline_count = 0;
  Eigen::Vector3f outline_m[kMaxOutlinePoints];
};

/// Counters of one decomposition. Nothing is dropped without being counted here.
struct DecomposeSummary {
  Status status = Status::kOk;
  std::uint32_t orientations = 0;          ///< in the grid
  std::uint32_t orientations_scanned = 0;  ///< by this workspace and those it absorbed
  std::uint32_t scans_exhausted = 0;       ///< scans that hit a core capacity (partial results used)
  std::uint64_t levels = 0;                ///< levels over all scans
  std::uint64_t candidates_seen = 0;       ///< accepted planes over all scans
  std::uint32_t candidates_dropped = 0;    ///< that won points but found the pool full
  std::uint32_t candidates_kept = 0;       ///< owning points after Eq. 10 (at finish)
  std::uint32_t candidates_merged = 0;     ///< joined a larger plane
  std::uint32_t planes = 0;                ///< final planes
  std::uint32_t planes_small = 0;          ///< final candidates below min_points / min_area
  std::uint32_t planes_dropped = 0;        ///< beyond the plane capacity or the image capacity
  std::uint32_t masks_dropped = 0;         ///< planes that could absorb nothing (mask pool full)
  std::uint32_t points_in = 0;             ///< offered
  std::uint32_t points_rejected = 0;       ///< NaN or Inf
  std::uint32_t points_over_capacity = 0;  ///< beyond the point capacity, not decomposed
  std::uint32_t points_in_planes = 0;      ///< carrying a final plane label
};

struct DecomposeCapacities {
  Capacities scan;                    ///< of the level scanner; max_points bounds the cloud
  std::uint32_t max_candidates = 4096;  ///< candidates owning points at any one time
  std::uint16_t max_planes = 256;       ///< final planes
  std::uint32_t max_mask_words = 1u << 18;  ///< 64-pixel words for the merge masks (2 MB)
};

class Decomposer {
 public:
  /// Sizes every buffer from `caps` (see ok()).
  explicit Decomposer(const DecomposeCapacities& caps = DecomposeCapacities{});
  ~Decomposer();
  Decomposer(const Decomposer&) = delete;
  Decomposer& operator=(const Decomposer&) = delete;

  /// False when the capacities were invalid; every call then returns kInvalidArgument.
  bool ok() const { return ok_; }
  const DecomposeCapacities& capacities() const { return caps_; }
  std::size_t workspace_bytes() const;

  /// Starts a decomposition of `cloud`, which must stay valid until finish(). Points beyond the
  /// point capacity are counted and left out (status kResourceExhausted at the end).
  Status begin(const CloudView& cloud, const DecomposeParams& params);
  std::uint32_t orientation_count() const { return grid_.count(); }
  const OrientationGrid& grid() const { return grid_; }

  /// Level-scans orientations [first, first + count) and applies Eq. 10 to every point.
  /// kOutOfRange past the grid; kOutOfRange/kInvalidArgument from the core stop the call.
  Status scan_orientations(std::uint32_t first, std::uint32_t count);

  /// Takes over `other`'s point labels where they beat this one's (same cloud, parameters and
  /// capacities, else kInvalidArgument). Order of absorbing never changes the result.
  Status absorb(const Decomposer& other);

  /// Merges near-duplicates, recomputes statistics, numbers the planes and labels the points.
  Status finish();

  /// Convenience for one thread: begin, every orientation, finish.
  Status run(const CloudView& cloud, const DecomposeParams& params);

  Span<const DecomposedPlane> planes() const { return {planes_.data(), summary_.planes}; }
  /// Per point (input index): index into planes() (number - 1), or kNoLabel.
  Span<const std::int16_t> labels() const { return {labels_.data(), finished_ ? npoints_ : 0u}; }
  const DecomposeSummary& summary() const { return summary_; }
  const DecomposeParams& params() const { return params_; }

  /// Renders plane `index`'s mask (its image in its own frame, image_width x image_height).
  Status render_plane(std::uint16_t index, Span<std::uint64_t> words, BitImage& out);
  /// Appends the input indices of plane `index`'s points to `out` (up to its size); returns count.
  std::uint32_t plane_points(std::uint16_t index, Span<std::uint32_t> out) const;

 private:
  struct Candidate {  // one orientation-plane that owns points
    std::uint32_t orientation = 0;
    std::uint16_t plane = 0;
    float area_m2 = 0;
    float level_m = 0;
    std::uint32_t level_index = 0;
  };
  struct Fit {
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    double rms = 0;
    bool planar = false;  // enough points spread in two directions for its normal to mean something
  };
  struct Mask {  // a plane's pixel mask in its frame
    std::int64_t gx = 0, gy = 0;
    std::uint32_t width = 0, height = 0;
    std::uint32_t word0 = 0;  // in mask_words_
    bool valid = false;
  };
  struct Raster {  // a rasterised point set
    std::int64_t gx = 0, gy = 0;
    std::uint32_t width = 0, height = 0;
  };

  static bool better(float area, std::uint32_t o, std::uint16_t plane, const Candidate& c);
  std::uint32_t alloc_slot();
  void release(std::uint32_t slot);
  template <typename F>
  void for_each_root_point(std::uint32_t root, F&& f) const;
  Fit fit_points(std::uint32_t root, const Eigen::Vector3f& dir) const;
  Status raster_points(std::uint32_t root, const Eigen::Matrix3f& r, bool only_root, Raster& out,
                       float dx = 0, float dy = 0);
  double corrected_area(std::uint64_t pixels, std::uint64_t edges, std::uint32_t points,
                        double& spacing) const;
  void fill_small_holes(const BitImage& img, const BitImage& inverted);
  void build_roots(std::uint32_t nroots);
  bool on_plane(std::uint32_t cand, std::uint32_t root) const;
  Status make_plane(std::uint32_t root, DecomposedPlane& out);
  void make_outline(const BitImage& img, const Raster& ras, const Eigen::Matrix3f& r,
                    const Fit& fit, DecomposedPlane& out);

  DecomposeCapacities caps_;
  bool ok_ = false;
  bool begun_ = false, finished_ = false;
  DecomposeParams params_;
  ScanParams scan_;
  OrientationGrid grid_;
  DecomposeSummary summary_;
  CloudView cloud_;
  std::uint32_t npoints_ = 0;

  LevelScanner scanner_;
  /// The scanner's labelling buffers and morphology scratch image: finish() and render_plane()
  /// label and close images only after the last scan, so they borrow them.
  LevelScanner::LabelScratch lent_;
  std::vector<std::uint32_t> best_slot_;   // per point: owning candidate slot
  /// Per point: its candidate's area, -inf without one, so that the Eq. 10 pass skips a point
  /// its scan cannot improve with one compare instead of a lookup in the pool.
  std::vector<float> best_area_;
  /// Per plane of the current scan, shifted by one: entry 0 (no label) is NaN, which no compare
  /// passes, so unlabelled points need no branch of their own.
  std::vector<float> plane_area_;
  std::vector<std::int16_t> labels_;       // per point: final plane index
  std::vector<Candidate> pool_;
  std::vector<std::uint32_t> owners_, free_, slot_of_plane_, map_;
  std::uint32_t nfree_ = 0;
  std::vector<std::uint8_t> dropped_plane_;  // per scan plane: counted as dropped already

  // finish(): candidates in Eq. 10 order, their points, fits, roots and masks.
  std::vector<std::uint32_t> order_, offsets_, members_, root_of_, next_member_, point_idx_;
  std::vector<Fit> fits_;
  std::vector<Mask> masks_;
  std::vector<std::uint64_t> mask_words_;
  std::uint32_t ncand_ = 0, mask_used_ = 0;
  std::vector<std::uint32_t> plane_root_;  // final plane -> root (position in order_)

  // Rasters, labelling and outline scratch.
  std::vector<std::uint64_t> image_;
  std::vector<std::int32_t> hull_x_, hull_y_, line_x_, line_y_;
  std::vector<std::uint32_t> mode_bins_;

  std::vector<DecomposedPlane> planes_, staging_;
  std::vector<std::uint32_t> staging_root_;
};

}  // namespace levelscan
