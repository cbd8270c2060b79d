#include "plane_table.hpp"

namespace levelscan::tools {

void print_plane_table(std::FILE* out, Span<const PlaneStats> planes,
                       Span<const RotationDeg> rotations) {
  std::fprintf(out, "%4s %9s %11s %17s %8s %26s %23s %8s\n", "#", "area_m2", "R(h;v)_deg",
               "Iphys(u;v)_m", "dL_m", "mean(x;y;z)_m", "std(x;y;z)_m", "points");
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const PlaneStats& p = planes[i];
    const RotationDeg r = i < rotations.size() ? rotations[i] : RotationDeg{};
    char rot[32], iphys[40], mean[64], sd[64];
    std::snprintf(rot, sizeof rot, "%g;%g", static_cast<double>(r.h_deg),
                  static_cast<double>(r.v_deg));
    std::snprintf(iphys, sizeof iphys, "%.3f;%.3f", static_cast<double>(p.origin_m.x()),
                  static_cast<double>(p.origin_m.y()));
    std::snprintf(mean, sizeof mean, "%.3f;%.3f;%.3f", static_cast<double>(p.mean_m.x()),
                  static_cast<double>(p.mean_m.y()), static_cast<double>(p.mean_m.z()));
    std::snprintf(sd, sizeof sd, "%.4f;%.4f;%.4f", static_cast<double>(p.std_m.x()),
                  static_cast<double>(p.std_m.y()), static_cast<double>(p.std_m.z()));
    std::fprintf(out, "%4u %9.4f %11s %17s %8.3f %26s %23s %8u\n", static_cast<unsigned>(p.id),
                 static_cast<double>(p.area_m2), rot, iphys, static_cast<double>(p.level_m), mean,
                 sd, static_cast<unsigned>(p.points));
  }
}

}  // namespace levelscan::tools
