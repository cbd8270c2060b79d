#pragma once
/// Drawing on an RgbImage for the overview pictures: filled and outlined boxes, and text in a
/// built-in 5x7 bitmap font (digits, letters - lowercase drawn as capitals except 'm' -, and
/// . , : ; - + = ( ) / % _ # ' [ ] and space; other characters draw as a box).
#include <cstdint>
#include <string_view>

#include "png_image.hpp"

namespace levelscan::tools {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

/// Pixel boxes are inclusive and clipped to the image; coordinates may lie outside it.
void fill_box(RgbImage& img, int x0, int y0, int x1, int y1, Rgb c);
/// A box outline `thickness` pixels wide, drawn inwards from the box's edge.
void outline_box(RgbImage& img, int x0, int y0, int x1, int y1, int thickness, Rgb c);
/// Blends `c` over a pixel with weight alpha in [0, 1].
void blend(RgbImage& img, int x, int y, Rgb c, float alpha);

/// Width and height of `text` drawn at `scale` (each font pixel is scale x scale).
int text_width(std::string_view text, int scale);
inline constexpr int kGlyphHeight = 7;
/// Draws `text` with its top-left corner at (x, y), on a filled background box when `bg` is given.
void draw_text(RgbImage& img, int x, int y, std::string_view text, int scale, Rgb fg,
               const Rgb* bg = nullptr);

}  // namespace levelscan::tools
