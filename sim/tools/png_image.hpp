#pragma once
/// PNG files of images for a person to look at: 8-bit RGB canvases and the core's BitImages.
#include <cstdint>
#include <string>
#include <vector>

#include "levelscan/core/bit_image.hpp"

namespace levelscan::tools {

/// An 8-bit RGB image, row 0 at the top.
struct RgbImage {
  std::uint32_t width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< 3 * width * height bytes

  RgbImage() = default;
  RgbImage(std::uint32_t w, std::uint32_t h, std::uint8_t fill = 0)
      : width(w), height(h), rgb(std::size_t{3} * w * h, fill) {}
  std::uint8_t* at(std::uint32_t x, std::uint32_t y) { return rgb.data() + offset(x, y); }
  const std::uint8_t* at(std::uint32_t x, std::uint32_t y) const {
    return rgb.data() + offset(x, y);
  }
  /// Byte index of pixel (x, y)'s red value.
  std::size_t offset(std::uint32_t x, std::uint32_t y) const {
    return 3 * (std::size_t{y} * width + x);
  }
};

/// Creates the --images folder `dir` (and its parents). False with "--images DIR: cannot create
/// the directory: why" in `error`.
bool create_images_dir(const std::string& dir, std::string& error);

/// Writes `img` as an RGB PNG. False with a one-line message naming the file.
bool write_png(const std::string& path, const RgbImage& img, std::string& error);

/// Writes a BitImage as a grey PNG, set pixels white. Image row r is drawn at the bottom (the v
/// axis points up); `mirror_u` also flips left and right (for the forward view, where +Y is left).
bool write_png(const std::string& path, const BitImage& img, bool mirror_u, std::string& error);

}  // namespace levelscan::tools
