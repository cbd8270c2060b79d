#include "plane_json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace levelscan::tools {

using nlohmann::json;

json json_number(float v) {
  if (!std::isfinite(v)) return nullptr;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", static_cast<double>(v));
  return std::strtod(buf, nullptr);
}

json json_vec3(const Eigen::Vector3f& v) {
  return json::array({json_number(v.x()), json_number(v.y()), json_number(v.z())});
}

json input_json(const LoadedCloud& in, std::uint64_t core_rejected) {
  json j = {
      {"path", in.path},
      {"units", sim::to_string(in.units)},
      {"points", in.cloud.size()},
      {"rejected", in.stats.nan_skipped + core_rejected},
      {"records_read", in.stats.points_read},
      {"nan_skipped", in.stats.nan_skipped},
  };
  if (in.decimate > 1) {  // (absent unless --decimate kept fewer points than the file has)
    j["decimate"] = in.decimate;
    j["decimated_out"] = in.decimated_out;
  }
  if (in.viewpoint.given()) {  // (absent for the usual sensor-frame file, as before)
    const sim::Viewpoint& v = in.viewpoint;
    j["viewpoint"] = {{"origin_m", {v.origin_m[0], v.origin_m[1], v.origin_m[2]}},
                      {"q_wxyz", {v.q_wxyz[0], v.q_wxyz[1], v.q_wxyz[2], v.q_wxyz[3]}},
                      {"applied", in.in_sensor_frame}};
  }
  return j;
}

namespace {

json vec2(const Eigen::Vector2f& v) { return json::array({json_number(v.x()), json_number(v.y())}); }

}  // namespace

json plane_json(const PlaneStats& p, RotationDeg rotation) {
  return {
      {"id", p.id},
      {"axis", to_string(p.axis)},
      {"level_index", p.level_index},
      {"level_m", json_number(p.level_m)},
      {"area_m2", json_number(p.area_m2)},
      {"raster_area_m2", json_number(p.raster_area_m2)},
      {"perimeter_m", json_number(p.perimeter_m)},
      {"spacing_m", json_number(p.spacing_m)},
      {"origin_m", vec2(p.origin_m)},
      {"mean_m", json_vec3(p.mean_m)},
      {"var_m2", json_vec3(p.var_m2)},
      {"std_m", json_vec3(p.std_m)},
      {"mode_m", json_vec3(p.mode_m)},
      {"points", p.points},
      {"pixels", p.pixels},
      {"bbox_min_m", json_vec3(p.bbox_min_m)},
      {"bbox_max_m", json_vec3(p.bbox_max_m)},
      {"rotation_deg",
       {{"h", json_number(rotation.h_deg)}, {"v", json_number(rotation.v_deg)}, {"roll", json_number(rotation.roll_deg)}}},
      {"image",
       {{"width", p.image_width},
        {"height", p.image_height},
        {"px_min", json::array({p.px_min_u, p.px_min_v})},
        {"px_max", json::array({p.px_max_u, p.px_max_v})}}},
  };
}

json summary_json(const ScanSummary& s) {
  return {
      {"status", to_string(s.status)},
      {"points_in", s.points_in},
      {"points_rejected", s.points_rejected},
      {"points_over_capacity", s.points_over_capacity},
      {"points_outside_range", s.points_outside_range},
      {"points_unscanned", s.points_unscanned},
      {"points_scanned", s.points_scanned},
      {"points_in_planes", s.points_in_planes},
      {"levels", s.levels},
      {"components", s.components},
      {"planes", s.planes},
      {"planes_dropped", s.planes_dropped},
      {"range_m", json::array({json_number(s.range_lo_m), json_number(s.range_hi_m)})},
  };
}

json scan_params_json(const ScanParams& p) {
  json j = {
      {"axis", to_string(p.axis)},
      {"lvlS", json_number(p.lvlS_m)},
      {"lvlRS", json_number(p.lvlRS)},
      {"qD", json_number(p.qD_m)},
      {"close", p.close_px},
      {"open", p.open_px},
      {"fill_holes_m2", json_number(p.fill_holes_max_m2)},
      {"min_area_m2", json_number(p.min_area_m2)},
      {"min_points", p.min_points},
      {"spacing_m", json_number(p.spacing_m)},
      {"project_from_origin", p.project_from_origin},
      {"footprint_rad", json_number(p.footprint_rad)},
      {"footprint_tilt_rad", json_number(p.footprint_tilt_rad)},
      {"cells", p.cells == CellModel::kPinhole ? "pinhole" : "pan_tilt"},
      {"cell_roll_deg", json_number(p.cell_roll_rad * 57.29578f)},
  };
  j["range_m"] = p.has_range ? json::array({json_number(p.range_lo_m), json_number(p.range_hi_m)})
                             : json(nullptr);
  return j;
}

json wall_json(const WallReport& w) {
  if (!w.found) return nullptr;
  return {
      {"plane", w.plane},
      {"area_m2", json_number(w.area_m2)},
      {"level_m", json_number(w.level_m)},
      {"width_m", json_number(w.width_m)},
      {"height_m", json_number(w.height_m)},
  };
}

json door_json(const DoorReport& d) {
  if (d.kind == DoorKind::kNone) return nullptr;
  return {
      {"kind", to_string(d.kind)},
      {"plane", d.plane == kNoPlane ? json(nullptr) : json(d.plane)},
      {"area_m2", json_number(d.area_m2)},
      {"width_m", json_number(d.width_m)},
      {"height_m", json_number(d.height_m)},
      {"hidden_m2", json_number(d.hidden_m2)},
      {"level_m", json_number(d.level_m)},
      {"center_m", vec2(d.center_m)},
  };
}

json capacities_json(const Capacities& c) {
  return {
      {"max_points", c.max_points},
      {"max_image_pixels", c.max_image_pixels},
      {"max_image_side", c.max_image_side},
      {"max_planes", c.max_planes},
      {"max_levels", c.max_levels},
      {"max_components_per_level", c.max_components_per_level},
  };
}

}  // namespace levelscan::tools
