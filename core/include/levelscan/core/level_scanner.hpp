#pragma once
/// One level scan along an axis (paper 2.1-2.3) over a fixed-capacity workspace.
///
///   LevelScanner scanner(Capacities{});          // allocates once, here
///   Status s = scanner.scan(CloudView::interleaved(xyz, n), ScanParams{});
///   for (const PlaneStats& p : scanner.planes()) ...
///
/// scan() never allocates. Results are deterministic and independent of the input order: the
/// scan axis is quantised to exact integer ticks and every statistic is an exact integer sum.
#include <cstdint>
#include <vector>

#include "levelscan/core/bit_image.hpp"
#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/config.hpp"
#include "levelscan/core/results.hpp"
#include "levelscan/core/scan_params.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan {

inline constexpr std::int16_t kNoLabel = -1;

class LevelScanner {
 public:
  /// Sizes every buffer from `caps` (clamped to valid values; see ok()).
  explicit LevelScanner(const Capacities& caps = Capacities{});
  ~LevelScanner();
  LevelScanner(const LevelScanner&) = delete;
  LevelScanner& operator=(const LevelScanner&) = delete;

  /// False when the capacities given were invalid; scan() then returns kInvalidArgument.
  bool ok() const { return caps_ok_; }
  const Capacities& capacities() const { return caps_; }
  /// Bytes held by this workspace (fixed at construction).
  std::size_t workspace_bytes() const;

  /// Scans `cloud`. On kOk or kResourceExhausted (a capacity ran out, counted in the summary)
  /// planes() and labels() are valid; on other errors they are empty.
  Status scan(const CloudView& cloud, const ScanParams& params);
  /// Scans the points R p of `cloud` without copying it: the rotation is applied inside the
  /// scan's passes, each coordinate computed in float as r(i,0) * x + r(i,1) * y + r(i,2) * z
  /// (in that order), so the result equals scanning a copy rotated with that expression.
  /// Statistics, boxes, levels and image origins are in the rotated frame; labels() and
  /// plane_points() still index the input points.
  Status scan(const CloudView& cloud, const ScanParams& params, const Eigen::Matrix3f& rotation);

  Span<const PlaneStats> planes() const { return {planes_.data(), summary_.planes}; }
  const ScanSummary& summary() const { return summary_; }
  const ScanParams& params() const { return params_; }
  /// Per input point (index as given): the plane id of the largest plane it is part of, or kNoLabel.
  Span<const std::int16_t> labels() const { return {labels_.data(), label_count_}; }

  /// Renders plane `id`'s pixel mask (after morphology) into `out` sized image_width x
  /// image_height of its level. Uses the workspace of the last scan; `words` needs
  /// BitImage::words_for(width, height) entries.
  Status render_plane(std::uint16_t id, Span<std::uint64_t> words, BitImage& out);
  /// Renders the whole level image of plane `id`'s level (all components), same sizes.
  Status render_level(std::uint16_t id, Span<std::uint64_t> words, BitImage& out);
  /// Lends `words` for the level image of the largest plane: each later scan() copies into them
  /// the image of the level where it found the largest plane so far (when it fits), and a render
  /// of a plane of that level takes it from there instead of building it again (the same image).
  /// The caller leaves the words alone meanwhile; rendering into them uses the kept image up.
  /// An empty span (the default) keeps nothing; any call drops the image kept.
  void keep_largest_level(Span<std::uint64_t> words) {
    keep_words_ = words;
    kept_ = false;
  }
  /// Appends the input indices of plane `id`'s points to `out` (up to its size); returns count.
  std::uint32_t plane_points(std::uint16_t id, Span<std::uint32_t> out) const;

  /// The labelling and image scratch of this workspace, lent to its owner so that it need not
  /// hold copies of its own (e.g. to label or render images between scans). Overwritten by
  /// scan(), render_plane() and render_level(); planes(), labels() and summary() are not.
  struct LabelScratch {
    Span<Run> runs;
    Span<std::uint32_t> parent, row_first_run;
    Span<ComponentShape> shapes;       ///< max_components_per_level of them
    Span<ComponentShape> hole_shapes;  ///< those and more, for a hole fill's background labelling
    Span<std::uint64_t> image_words;   ///< BitImage words (the morphology scratch image)
  };
  LabelScratch label_scratch();

  /// Whether every level image of the last scan would fit this workspace if it were scanned
  /// again with `trial`: the same levels (trial differs from the scan's parameters only in qD,
  /// the morphology, the footprints and spacing), and frames as scan() would make them. Needs a
  /// last scan in float mode (project_from_origin or footprints): kInvalidArgument otherwise,
  /// or when trial differs elsewhere or is invalid. Cheap: a pass over the buckets per level, no
  /// point is read.
  Status levels_fit(const ScanParams& trial, bool& fit);
  /// Scans the points of the last scan again with `params`, which may differ from its
  /// parameters only as levels_fit's trial may: the points' sort into levels is kept, so the
  /// result equals scan() of the same, unchanged points with `params`, without their passes.
  /// kInvalidArgument (nothing scanned) when params differ elsewhere or are invalid, or when the
  /// last scan was not in float mode or did not sort its points.
  Status rescan(const ScanParams& params);

 private:
  struct Bucket {
    std::uint32_t begin = 0, count = 0;  // its points are pts_[begin, begin + count)
    std::int64_t tick_sum = 0;
    float u_min = 0, u_max = 0, v_min = 0, v_max = 0;  // float mode
  };
  struct PixelBox {  // tick mode: a bucket's box in absolute pixels
    std::int32_t u_min = 0, u_max = 0, v_min = 0, v_max = 0;
  };
  /// Per bucket: while sorting, four partial counts (point i counts in lane i % 4, so that the
  /// increments of consecutive points never wait on each other's store), then in tick mode the
  /// four lanes' fill positions; after the sort, its pixel box.
  union BucketSlot {
    BucketSlot() : lane{0, 0, 0, 0} {}
    std::uint32_t lane[4];
    PixelBox box;
  };
  struct LevelWindow {
    std::int32_t lo_tick = 0, hi_tick = 0;  // inclusive
    double level_tick = 0;
  };
  struct LevelFrame {  // one level image's geometry
    float u0 = 0, v0 = 0;  // Iphys
    std::int64_t grid_u = 0, grid_v = 0;  // Iphys in whole pixels: Iphys = grid * qD
    std::uint32_t width = 0, height = 0;
  };
  struct Accum;  // per-component sums (defined in the .cpp)
  struct PartialSums;  // sums over consecutive points of one component

  Status scan_points(const CloudView& cloud, const Eigen::Matrix3f* rotation);
  bool same_levels(const ScanParams& trial) const;
  Status sweep_prepared();
  template <class Points>
  Status prepare(const Points& points, std::size_t n_in);
  template <class Points>
  void count_outside(const Points& points, std::uint32_t n, std::uint32_t& rejected,
                     std::uint32_t& outside, float& reach);
  template <class Points>
  void count_buckets(const Points& points, double lo, bool all_valid);
  void count_ticks();
  void bucket_starts(std::uint32_t scale);
  template <class Points>
  void scatter_into_buckets(const Points& points, bool all_valid);
  template <class Points>
  void scatter_sub_pixel_ticks(const Points& points, bool all_valid);
  void bucket_sums_and_boxes();
  void bucket_pixel_boxes();
  Status sweep();
  /// Calls f(window) for each level of the sweep (Eq. 6-8) in order while f returns true.
  template <class F>
  void for_each_level_window(F&& f) const;
  Status scan_level(const LevelWindow& w, std::uint32_t level_index);
  void window_sum(std::int32_t lo, std::int32_t hi, std::uint32_t& count, std::int64_t& sum) const;
  bool next_tick_after(std::int32_t t, std::int32_t& next) const;
  /// Sorted positions [begin, end) of the buckets a tick window [lo, lo + span] touches; the end
  /// buckets also hold points outside it, which contains() tells apart (one unsigned compare).
  struct PointRange {
    std::uint32_t begin = 0, end = 0;
    std::int32_t lo = 0;
    std::uint32_t span = 0;
    std::uint32_t inner_begin = 0, inner_end = 0;  // the positions of the buckets between the ends
    bool contains(std::int32_t tick) const { return static_cast<std::uint32_t>(tick - lo) <= span; }
  };
  PointRange window_range(std::int32_t lo, std::int32_t hi) const;
  Status level_frame(const LevelWindow& w, LevelFrame& f) const;
  Status grid_frame(double gu, double gv, double wd, double hd, LevelFrame& f) const;
  Status build_level_image(const LevelWindow& w, const LevelFrame& f, std::uint32_t& npts);
  std::uint32_t plot_points(const LevelWindow& w, const LevelFrame& f, const BitImage& img);
  std::uint32_t plot_tick_points(const LevelWindow& w, const LevelFrame& f, const BitImage& img);
  Status fill_small_holes(const BitImage& img, const BitImage& inverted);
  void accumulate(const LevelWindow& w, const LevelFrame& f);
  const std::uint64_t* single_candidate_mask(const LevelFrame& f, std::uint32_t& only);
  void accumulate_ticks(const LevelWindow& w, const LevelFrame& f);
  void accumulate_ticks_by_image(const LevelWindow& w, const LevelFrame& f);
  template <bool kPointLabels, bool kFloatOrder>
  void accumulate_ticks_by_image(const LevelWindow& w, const LevelFrame& f);
  static void add_partial(Accum& a, PartialSums part);
  struct PartialTicks;  // the same in tick mode
  static void add_partial_ticks(Accum& a, std::int32_t base, PartialTicks part);
  /// The level image's words, and per word the first run of its row reaching into it (null when
  /// they do not fit the idle union-find words: find_run then searches the row).
  struct RunIndex {
    const std::uint64_t* words = nullptr;
    const std::uint32_t* first = nullptr;
    const Run* runs = nullptr;
    std::size_t stride = 0;
  };
  RunIndex index_runs(const LevelFrame& f);
  bool find_run(const RunIndex& index, std::uint32_t x, std::uint32_t y, std::uint32_t height, Run& run) const;
  std::uint32_t partial_sum_limit(const LevelWindow& w, const LevelFrame& f) const;
  static std::uint32_t partial_tick_limit(const LevelFrame& f);
  void label_points(const LevelWindow& w, const LevelFrame& f);
  void label_points_by_runs(const LevelWindow& w);
  /// The first sorted position of `range` beyond every window labelled so far in this scan.
  std::uint32_t first_unlabelled(const PointRange& range) const;
  bool paint_label_image(const LevelFrame& f);
  void label_points_by_image(const LevelWindow& w, const LevelFrame& f);
  void finish_plane(const Accum& a, const ComponentShape& sh, const LevelWindow& w,
                    const LevelFrame& f, std::uint32_t level_index, PlaneStats& ps) const;
  float to_axis_m(double tick) const;
  bool projects(const LevelWindow& w) const;
  bool projects_footprint(const LevelWindow& w) const;

  Capacities caps_;
  bool caps_ok_ = false;
  ScanParams params_;
  ScanSummary summary_;

  // Sorted (bucketed) copy of the scanned points. Packed, because every pass reads tick, u and v
  // together and the bucket scatter then writes one 16-byte record instead of four streams.
  //
  // Tick mode (plain scans: no projection, no footprints, |c / qD| < 2^15) keeps each in-plane
  // coordinate as su = floor(fl(c / qD) * 2^16), fl(c / qD) the same float product that places
  // a point in its pixel: su >> 16 is then exactly that pixel on the absolute grid, and su the
  // sub-pixel position the statistics need, both computed once per scan instead of per level.
  // Float mode keeps the coordinates as given (projection and footprints need them).
  struct SortedPoint {
    std::int32_t tick;  // scan-axis tick from the range's low end
    union {
      float u;  // float mode: in-plane coordinates as given
      std::int32_t su;  // tick mode: sub-pixel ticks on the absolute grid
    };
    union {
      float v;
      std::int32_t sv;
    };
    std::uint32_t index;  // input index
  };
  /// Points are sorted into buckets by integer sub-pixel ticks (tick mode) only when nothing is
  /// projected and there are no footprints; float mode otherwise.
  static bool may_tick(const ScanParams& p) { return !p.project_from_origin && p.footprint_rad <= 0; }
  bool tick_mode_ = false;
  bool sorted_ = false;  // the last scan sorted its points (rescan() may sweep them again)
  bool label_image_ = false;  // this level's components are in a label image in scratch_
  bool point_labels_ = false;  // and its window points' candidate numbers after the image
  /// Candidates a byte label image numbers (kNoImageLabel marks the other pixels), and the
  /// component of each number.
  static constexpr std::uint32_t kMaxImageLabels = 255, kNoImageLabel = 255;
  std::uint32_t image_labels_[kMaxImageLabels] = {};
  float inv_q_ = 0;  // 1 / qD in float: the pixel mapping's factor
  std::vector<SortedPoint> pts_;
  std::vector<std::uint32_t> scratch_;  // per input point bucket, then per level point pixel/label
  std::vector<Bucket> buckets_;
  std::vector<BucketSlot> bucket_slots_;  // one per bucket
  std::uint32_t nbuckets_ = 0, bucket_shift_ = 0, npoints_ = 0;
  std::int32_t max_tick_ = 0;
  double lo_m_ = 0, tick_m_ = 0;
  Axis ua_ = Axis::kY, va_ = Axis::kZ;

  // Level image, morphology scratch, labelling.
  std::vector<std::uint64_t> image_, image_scratch_;
  std::vector<Run> runs_;
  std::vector<std::uint32_t> parent_, row_first_run_;
  /// A level's components (the first max_components_per_level: level_shapes()) or its holes.
  std::vector<ComponentShape> shapes_;
  Span<ComponentShape> level_shapes() { return Span<ComponentShape>(shapes_.data(), caps_.max_components_per_level); }
  std::vector<Accum> accums_;
  std::vector<std::uint32_t> mode_bins_;
  Labelling labelling_;

  std::vector<PlaneStats> planes_;
  std::vector<LevelWindow> plane_windows_;  // each plane's level, to render it again
  // keep_largest_level: the image of level window kept_window_ is in keep_words_ when kept_.
  Span<std::uint64_t> keep_words_;
  bool kept_ = false;
  float kept_area_m2_ = 0;  // the largest plane's area of this scan so far
  LevelWindow kept_window_;
  void keep_level(const LevelWindow& w, const LevelFrame& f, float area_m2);
  bool kept(const LevelWindow& w) const;
  std::vector<std::int16_t> labels_;
  std::uint32_t label_count_ = 0;
  std::uint32_t labelled_ = 0;  // points with a label (summary_.points_in_planes)
  std::int32_t labelled_hi_tick_ = -1;  // the highest tick of a window labelled so far, -1 for none
};

}  // namespace levelscan
