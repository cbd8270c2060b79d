#include "png_image.hpp"

#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>

#include <png.h>

namespace levelscan::tools {

namespace {

/// Writes rows of `channels` bytes per pixel; `row(y)` gives row y (top first).
template <typename RowFn>
bool write_rows(const std::string& path, std::uint32_t width, std::uint32_t height, int color_type,
                RowFn&& row, std::string& error) {
  if (width == 0 || height == 0) {
    error = path + ": cannot write an empty image";
    return false;
  }
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    error = path + ": cannot create: " + std::strerror(errno);
    return false;
  }
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  if (png == nullptr || info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    std::fclose(f);
    error = path + ": libpng could not start";
    return false;
  }
  // libpng reports errors by longjmp; nothing with a destructor lives between here and there.
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    error = path + ": libpng failed to write the image";
    return false;
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, width, height, 8, color_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (std::uint32_t y = 0; y < height; ++y) png_write_row(png, row(y));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(f) != 0) {
    error = path + ": write failed: " + std::strerror(errno);
    return false;
  }
  return true;
}

}  // namespace

bool create_images_dir(const std::string& dir, std::string& error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!ec) return true;
  error = "--images " + dir + ": cannot create the directory: " + ec.message();
  return false;
}

bool write_png(const std::string& path, const RgbImage& img, std::string& error) {
  if (img.rgb.size() != std::size_t{3} * img.width * img.height) {
    error = path + ": image buffer does not match its size";
    return false;
  }
  return write_rows(
      path, img.width, img.height, PNG_COLOR_TYPE_RGB,
      [&img](std::uint32_t y) { return const_cast<png_bytep>(img.at(0, y)); }, error);
}

bool write_png(const std::string& path, const BitImage& img, bool mirror_u, std::string& error) {
  std::vector<std::uint8_t> line(img.width());
  const std::uint32_t w = img.width(), h = img.height();
  return write_rows(
      path, w, h, PNG_COLOR_TYPE_GRAY,
      [&](std::uint32_t y) {
        const std::uint32_t r = h - 1u - y;
        for (std::uint32_t x = 0; x < w; ++x) {
          const std::uint32_t u = mirror_u ? w - 1u - x : x;
          line[x] = img.get(u, r) ? 255 : 0;
        }
        return line.data();
      },
      error);
}

}  // namespace levelscan::tools
