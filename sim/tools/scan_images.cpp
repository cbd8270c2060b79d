#include "scan_images.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Geometry>

#include "canvas.hpp"
#include "levelscan/core/forward_view.hpp"
#include "png_image.hpp"

namespace levelscan::tools {

namespace {

/// The level image of plane `p` (all components) and the plane's own mask, same size.
struct PlaneMasks {
  std::vector<std::uint64_t> level_words, plane_words;
  BitImage level, plane;
};

bool render(LevelScanner& scanner, const PlaneStats& p, PlaneMasks& m) {
  const std::uint32_t n = BitImage::words_for(p.image_width, p.image_height);
  m.level_words.assign(n, 0);
  m.plane_words.assign(n, 0);
  return scanner.render_level(p.id, Span<std::uint64_t>(m.level_words), m.level) == Status::kOk &&
         scanner.render_plane(p.id, Span<std::uint64_t>(m.plane_words), m.plane) == Status::kOk;
}

double d(float v) { return static_cast<double>(v); }

/// The physical (u, v) box of plane `p`'s pixels.
void plane_box(const PlaneStats& p, float qd, double& u0, double& u1, double& v0, double& v1) {
  u0 = d(p.origin_m.x()) + p.px_min_u * d(qd);
  v0 = d(p.origin_m.y()) + p.px_min_v * d(qd);
  u1 = d(p.origin_m.x()) + (p.px_max_u + 1) * d(qd);
  v1 = d(p.origin_m.y()) + (p.px_max_v + 1) * d(qd);
}

int axis_u(Axis k) { return k == Axis::kX ? 1 : 0; }
int axis_v(Axis k) { return k == Axis::kZ ? 1 : 2; }

/// Physical (u, v) to canvas pixels: `cell` metres a cell, `zoom` pixels a cell, a title band.
struct CanvasFrame {
  double u0 = 0, u1 = 0, v0 = 0, v1 = 0, cell = 0;
  int zoom = 1, top = 0;
  bool mirror_u = false;
  std::uint32_t cells_u = 0, cells_v = 0;

  int x(double u) const {
    const double c = mirror_u ? (u1 - u) / cell : (u - u0) / cell;
    return static_cast<int>(std::floor(c)) * zoom;
  }
  int y(double v) const { return top + static_cast<int>(std::floor((v1 - v) / cell)) * zoom; }
  std::uint32_t width() const { return cells_u * static_cast<std::uint32_t>(zoom); }
  std::uint32_t height() const {
    return cells_v * static_cast<std::uint32_t>(zoom) + static_cast<std::uint32_t>(top);
  }
};

constexpr Rgb kPalette[] = {{230, 159, 0},  {86, 180, 233}, {204, 121, 167}, {240, 228, 66},
                            {213, 94, 0},   {160, 160, 255}, {255, 170, 170}, {170, 255, 170}};
constexpr Rgb kWallColour{40, 90, 230}, kDoorColour{40, 200, 80};
constexpr Rgb kWallLine{230, 40, 40}, kDoorLine{255, 230, 0};
constexpr Rgb kWhite{255, 255, 255}, kBlack{0, 0, 0};

/// Tints the cells of plane `p`'s mask.
void paint_mask(RgbImage& img, const CanvasFrame& f, const PlaneStats& p, const BitImage& mask,
                float qd, Rgb c, float alpha) {
  for (std::uint32_t j = 0; j < mask.height(); ++j) {
    for (std::uint32_t i = 0; i < mask.width(); ++i) {
      if (!mask.get(i, j)) continue;
      const double u = d(p.origin_m.x()) + (i + 0.5) * d(qd);
      const double v = d(p.origin_m.y()) + (j + 0.5) * d(qd);
      const int x = f.x(u), y = f.y(v);
      for (int dy = 0; dy < f.zoom; ++dy) {
        for (int dx = 0; dx < f.zoom; ++dx) blend(img, x + dx, y + dy, c, alpha);
      }
    }
  }
}

/// Outlines the physical box [u0, u1] x [v0, v1] and writes `label` at its top-left inside.
void mark_box(RgbImage& img, const CanvasFrame& f, double u0, double u1, double v0, double v1,
              Rgb line, const std::string& label, int scale, bool label_below) {
  const int xa = f.x(u0), xb = f.x(u1), ya = f.y(v1), yb = f.y(v0);
  const int x0 = std::min(xa, xb), x1 = std::max(xa, xb) + f.zoom - 1;
  const int y0 = std::min(ya, yb), y1 = std::max(ya, yb) + f.zoom - 1;
  outline_box(img, x0, y0, x1, y1, std::max(2, scale), line);
  const int ty = label_below ? y1 - (kGlyphHeight + 3) * scale : y0 + 4 * scale;
  draw_text(img, x0 + 4 * scale, ty, label, scale, kBlack, &line);
}

std::string area_text(const char* what, float area_m2) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%s %.3f m2", what, static_cast<double>(area_m2));
  return buf;
}

}  // namespace

bool write_plane_images(LevelScanner& scanner, const std::string& dir,
                        std::vector<std::string>& written, std::string& error) {
  PlaneMasks m;
  const bool mirror = scanner.params().axis == Axis::kX;
  for (const PlaneStats& p : scanner.planes()) {
    if (!render(scanner, p, m)) {
      error = dir + ": cannot render plane " + std::to_string(p.id);
      return false;
    }
    RgbImage img(m.level.width(), m.level.height());
    for (std::uint32_t y = 0; y < img.height; ++y) {
      const std::uint32_t r = img.height - 1u - y;
      for (std::uint32_t x = 0; x < img.width; ++x) {
        const std::uint32_t u = mirror ? img.width - 1u - x : x;
        const std::uint8_t g = m.plane.get(u, r) ? 255 : m.level.get(u, r) ? 90 : 0;
        std::uint8_t* px = img.at(x, y);
        px[0] = px[1] = px[2] = g;
      }
    }
    char name[32];
    std::snprintf(name, sizeof name, "/plane_%03u.png", static_cast<unsigned>(p.id));
    const std::string path = dir + name;
    if (!write_png(path, img, error)) return false;
    written.push_back(path);
  }
  return true;
}

bool write_overview(LevelScanner& scanner, const CloudView& cloud, const OverviewMarks& marks,
                    const std::string& path, std::string& error) {
  const ScanParams& sp = scanner.params();
  const Span<const PlaneStats> planes = scanner.planes();
  const int ku = axis_u(sp.axis), kv = axis_v(sp.axis), kk = static_cast<int>(sp.axis);
  const float qd = sp.qD_m;

  // Points seen from the scanner: with projection along rays, scaled onto the reference level.
  float ref = 0;
  if (marks.wall != nullptr && marks.wall->found) {
    ref = planes[marks.wall->plane].level_m;
  } else if (!planes.empty()) {
    ref = std::max_element(planes.begin(), planes.end(), [](const PlaneStats& a, const PlaneStats& b) {
            return a.area_m2 < b.area_m2;
          })->level_m;
  }
  const bool project = sp.project_from_origin && ref > 0;
  const Eigen::Matrix3f rot =
      forward_rotation(marks.rotation_deg.h_deg, marks.rotation_deg.v_deg, marks.rotation_deg.roll_deg);
  const auto seen = [&](std::size_t i, double& u, double& v) {
    const Eigen::Vector3f p = rot * cloud.point(i);
    u = static_cast<double>(p[ku]);
    v = static_cast<double>(p[kv]);
    if (!project) return true;
    if (p[kk] <= 1e-3f) return false;
    const double s = static_cast<double>(ref) / static_cast<double>(p[kk]);
    u *= s;
    v *= s;
    return std::abs(u) < 1e3 && std::abs(v) < 1e3;
  };

  CanvasFrame f;
  f.mirror_u = sp.axis == Axis::kX;
  double u0 = std::numeric_limits<double>::max(), u1 = -u0, v0 = u0, v1 = -u0;
  for (const PlaneStats& p : planes) {
    u0 = std::min(u0, static_cast<double>(p.origin_m.x()));
    v0 = std::min(v0, static_cast<double>(p.origin_m.y()));
    u1 = std::max(u1, static_cast<double>(p.origin_m.x()) + p.image_width * static_cast<double>(qd));
    v1 = std::max(v1, static_cast<double>(p.origin_m.y()) + p.image_height * static_cast<double>(qd));
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    double u = 0, v = 0;
    if (!seen(i, u, v)) continue;
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  if (!(u1 > u0) || !(v1 > v0) || !(qd > 0)) {
    error = path + ": nothing to draw";
    return false;
  }
  // About 1600 pixels on the longer side: coarser cells for big views, zoom for small ones.
  constexpr double kTarget = 1600;
  const double span = std::max(u1 - u0, v1 - v0);
  f.cell = std::max(static_cast<double>(qd), span / kTarget);
  f.zoom = std::clamp(static_cast<int>(kTarget / (span / f.cell)), 1, 8);
  f.u0 = u0;
  f.u1 = u1;
  f.v0 = v0;
  f.v1 = v1;
  f.cells_u = static_cast<std::uint32_t>(std::ceil((u1 - u0) / f.cell)) + 1u;
  f.cells_v = static_cast<std::uint32_t>(std::ceil((v1 - v0) / f.cell)) + 1u;
  const int scale = std::max(2, static_cast<int>(f.width()) / 500);
  f.top = (kGlyphHeight + 6) * scale;
  RgbImage img(f.width(), f.height(), 20);

  // Background: point density per cell, grey.
  std::vector<std::uint32_t> hits(std::size_t{f.cells_u} * f.cells_v, 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    double u = 0, v = 0;
    if (!seen(i, u, v)) continue;
    const int cx = f.x(u) / f.zoom, cy = (f.y(v) - f.top) / f.zoom;
    if (cx < 0 || cy < 0 || cx >= static_cast<int>(f.cells_u) || cy >= static_cast<int>(f.cells_v)) {
      continue;
    }
    ++hits[static_cast<std::size_t>(cy) * f.cells_u + static_cast<std::size_t>(cx)];
  }
  for (std::uint32_t cy = 0; cy < f.cells_v; ++cy) {
    for (std::uint32_t cx = 0; cx < f.cells_u; ++cx) {
      const std::uint32_t h = hits[std::size_t{cy} * f.cells_u + cx];
      if (h == 0) continue;
      const auto g = static_cast<std::uint8_t>(std::min(200u, 80u + 20u * h));
      const int x = static_cast<int>(cx) * f.zoom, y = f.top + static_cast<int>(cy) * f.zoom;
      fill_box(img, x, y, x + f.zoom - 1, y + f.zoom - 1, Rgb{g, g, g});
    }
  }

  const std::uint16_t wall_id =
      marks.wall != nullptr && marks.wall->found ? marks.wall->plane : kNoPlane;
  const std::uint16_t door_id = marks.door != nullptr ? marks.door->plane : kNoPlane;
  PlaneMasks m;
  for (const PlaneStats& p : planes) {
    if (!render(scanner, p, m)) {
      error = path + ": cannot render plane " + std::to_string(p.id);
      return false;
    }
    if (p.id == wall_id) {
      const bool clipped = marks.wall_mask != nullptr && marks.wall_mask->width() == p.image_width &&
                           marks.wall_mask->height() == p.image_height;
      paint_mask(img, f, p, clipped ? *marks.wall_mask : m.plane, qd, kWallColour, 0.55f);
    } else if (p.id == door_id) {
      paint_mask(img, f, p, m.plane, qd, kDoorColour, 0.65f);
    } else {
      paint_mask(img, f, p, m.plane, qd, kPalette[p.id % 8], 0.35f);
    }
  }
  // Plain scans: label the largest planes with their number and area.
  if (marks.wall == nullptr) {
    std::vector<const PlaneStats*> order;
    for (const PlaneStats& p : planes) order.push_back(&p);
    std::sort(order.begin(), order.end(),
              [](const PlaneStats* a, const PlaneStats* b) { return a->area_m2 > b->area_m2; });
    for (std::size_t n = 0; n < order.size() && n < 12; ++n) {
      const PlaneStats& p = *order[n];
      double pu0 = 0, pu1 = 0, pv0 = 0, pv1 = 0;
      plane_box(p, qd, pu0, pu1, pv0, pv1);
      char label[32];
      std::snprintf(label, sizeof label, "#%u", static_cast<unsigned>(p.id));
      mark_box(img, f, pu0, pu1, pv0, pv1, kPalette[p.id % 8], area_text(label, p.area_m2),
               scale, false);
    }
  }
  if (wall_id != kNoPlane) {
    const PlaneStats& w = planes[wall_id];
    double wu0 = 0, wu1 = 0, wv0 = 0, wv1 = 0;
    plane_box(w, qd, wu0, wu1, wv0, wv1);
    mark_box(img, f, wu0, wu1, wv0, wv1, kWallLine, area_text("WALL", marks.wall->area_m2), scale,
             false);
  }
  if (marks.door != nullptr && marks.door->kind != DoorKind::kNone) {
    const DoorReport& d = *marks.door;
    const double cu = static_cast<double>(d.center_m.x());
    const double cv = static_cast<double>(d.center_m.y());
    const double hw = 0.5 * static_cast<double>(d.width_m), hh = 0.5 * static_cast<double>(d.height_m);
    const std::string what = std::string("DOOR ") + to_string(d.kind);
    mark_box(img, f, cu - hw, cu + hw, cv - hh, cv + hh, kDoorLine, area_text(what.c_str(), d.area_m2),
             scale, true);
  }
  if (!marks.title.empty()) draw_text(img, 3 * scale, 3 * scale, marks.title, scale, kWhite);
  return write_png(path, img, error);
}

}  // namespace levelscan::tools
