#pragma once
/// Bit-packed binary images (64 pixels a word), square-kernel morphology, and run-based
/// 8-connected component labelling. Memory is the caller's: nothing here allocates.
#include <cstdint>

#include "levelscan/core/config.hpp"
#include "levelscan/core/span.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan {

/// A width x height binary image over caller-owned words; row r starts at word r * stride.
class BitImage {
 public:
  BitImage() = default;
  BitImage(std::uint64_t* words, std::uint32_t width, std::uint32_t height)
      : words_(words), width_(width), height_(height), stride_((width + 63u) / 64u) {}

  static constexpr std::uint32_t words_for(std::uint32_t width, std::uint32_t height) {
    return ((width + 63u) / 64u) * height;
  }
  std::uint32_t width() const { return width_; }
  std::uint32_t height() const { return height_; }
  std::uint32_t stride() const { return stride_; }
  std::uint64_t* row(std::uint32_t r) const { return words_ + static_cast<std::size_t>(r) * stride_; }
  bool get(std::uint32_t x, std::uint32_t y) const { return (row(y)[x >> 6] >> (x & 63u)) & 1u; }
  void set(std::uint32_t x, std::uint32_t y) const { row(y)[x >> 6] |= std::uint64_t{1} << (x & 63u); }
  void reset(std::uint32_t x, std::uint32_t y) const { row(y)[x >> 6] &= ~(std::uint64_t{1} << (x & 63u)); }
  /// Sets pixels x0..x1 (inclusive) of row y.
  void set_span(std::uint32_t x0, std::uint32_t x1, std::uint32_t y) const {
    std::uint64_t* r = row(y);
    const std::uint32_t w0 = x0 >> 6, w1 = x1 >> 6;
    const std::uint64_t m0 = ~std::uint64_t{0} << (x0 & 63u);
    const std::uint64_t m1 = ~std::uint64_t{0} >> (63u - (x1 & 63u));
    if (w0 == w1) {
      r[w0] |= m0 & m1;
      return;
    }
    r[w0] |= m0;
    for (std::uint32_t i = w0 + 1; i < w1; ++i) r[i] = ~std::uint64_t{0};
    r[w1] |= m1;
  }
  void clear() const;
  /// Mask of the valid bits of a row's last word (bits past the width stay zero).
  std::uint64_t last_word_mask() const {
    const std::uint32_t rem = width_ & 63u;
    return rem == 0 ? ~std::uint64_t{0} : (std::uint64_t{1} << rem) - 1u;
  }
  std::uint32_t count() const;
  std::uint32_t count_row(std::uint32_t y) const;  ///< set pixels in row y

 private:
  std::uint64_t* words_ = nullptr;
  std::uint32_t width_ = 0, height_ = 0, stride_ = 0;
};

/// Dilation and erosion with a (2r+1) x (2r+1) square; pixels outside the image count as unset.
/// `out` must have the same size as `in` and may not alias it. r is at most kMaxKernelRadius.
/// For r > 1 `in` is scratch: it is left holding the row pass (dilated or eroded along x only).
inline constexpr int kMaxKernelRadius = 31;
void dilate(const BitImage& in, const BitImage& out, int radius_px);
void erode(const BitImage& in, const BitImage& out, int radius_px);
/// Close (fill holes up to ~2r pixels) then open (remove specks thinner than 2r+1), in place,
/// using `scratch` of the same size.
void close_image(const BitImage& img, const BitImage& scratch, int radius_px);
void open_image(const BitImage& img, const BitImage& scratch, int radius_px);
/// close_image(close_px) then open_image(open_px), the same pixels; radius 1 for both costs three
/// passes instead of four (erosion twice by radius 1 is erosion by radius 2).
void close_open_image(const BitImage& img, const BitImage& scratch, int close_px, int open_px);

/// Largest row, column or run end a Run holds, and most components one labelling numbers: a
/// Run's fields are 16 bits (images stay below kMaxImageSideLimit = 2^15 on a side, labels below
/// kMaxComponentsLimit); label_components() refuses larger images and stops at that many labels.
inline constexpr std::uint32_t kMaxRunCoordinate = 0xFFFFu;
inline constexpr std::uint32_t kMaxRunLabels = 0x10000u;

/// A maximal horizontal run of set pixels [begin, end) in one row, and its component. Eight
/// bytes: a labelling holds up to max_image_pixels / 8 of them.
struct Run {
  std::uint16_t row = 0;
  std::uint16_t begin = 0;
  std::uint16_t end = 0;
  std::uint16_t label = 0;  ///< component index, 0-based, in raster order of first pixel
};
static_assert(sizeof(Run) == 8, "Run is four 16-bit fields");
static_assert(kMaxImageSideLimit <= kMaxRunCoordinate, "image sides must fit a Run");
static_assert(kMaxComponentsLimit <= kMaxRunLabels, "component labels must fit a Run");

/// Per-component pixel geometry gathered while labelling.
struct ComponentShape {
  std::uint32_t pixels = 0;
  std::uint32_t boundary_edges = 0;  ///< pixel edges between the component and unset pixels
  std::uint32_t min_x = 0, min_y = 0, max_x = 0, max_y = 0;
  std::uint32_t first_run = 0;
};

struct Labelling {
  std::uint32_t runs = 0;
  std::uint32_t components = 0;
};

/// 8-connected labelling of `img`. Runs come out in raster order; `row_first_run` (height + 1
/// entries) indexes them by row. `parent` needs one entry per run. kResourceExhausted when runs
/// or components exceed the spans given.
Status label_components(const BitImage& img, Span<Run> runs, Span<std::uint32_t> parent,
                        Span<std::uint32_t> row_first_run, Span<ComponentShape> shapes,
                        Labelling& out);

/// Sets every background part of `img` that touches no image edge and has at most `max_pixels`
/// pixels: sampling holes. Background parts are 8-connected, so a hole that meets the outside only
/// at a corner counts as outside and stays (the conservative side). The spans are
/// label_components()'s; `inverted` is left alone (the background is labelled from img's words
/// directly). kResourceExhausted, img unchanged, when the background is too fragmented to label.
Status fill_enclosed_holes(const BitImage& img, const BitImage& inverted, double max_pixels,
                           Span<Run> runs, Span<std::uint32_t> parent,
                           Span<std::uint32_t> row_first_run, Span<ComponentShape> shapes);

/// The component at pixel (x, y), or -1 when the pixel is unset. O(log runs in that row).
std::int32_t component_at(Span<const Run> runs, Span<const std::uint32_t> row_first_run,
                          std::uint32_t x, std::uint32_t y);

/// The index of the run holding pixel (x, y), or -1 when the pixel is unset.
std::int32_t run_at(Span<const Run> runs, Span<const std::uint32_t> row_first_run,
                    std::uint32_t x, std::uint32_t y);

}  // namespace levelscan
