// Bytes -> ForwardParams and points -> ForwardView::analyse (auto-tuned or not). Invariants: a
// known status, the scan's own invariants, a wall and door that refer to real planes, finite
// reports, and the same report from a fresh view as from the static one (no state carried over).
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "cloud_source.hpp"
#include "core_checks.hpp"
#include "levelscan/core/forward_view.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace levelscan;
  FuzzedDataProvider in(data, size);
  static const Capacities caps{2048, 1u << 16, 512, 16, 64, 64};
  static ForwardView view(caps);
  static std::vector<float> xyz;
  ForwardParams params;
  params.scan = fuzz::take_params(in);
  params.auto_tune = in.ConsumeBool();
  params.door.min_width_m = fuzz::take_float(in, {0.6f, 0.3f, 0.0f});
  params.door.max_width_m = fuzz::take_float(in, {2.6f, 1.0f, 0.5f});
  params.door.min_height_m = fuzz::take_float(in, {1.6f, 0.5f, 0.0f});
  params.door.max_height_m = fuzz::take_float(in, {3.2f, 1.0f});
  params.door.max_recess_m = fuzz::take_float(in, {0.4f, 0.0f, 1.0f});
  // Never a null data(): CloudView::interleaved(nullptr, 0) is its own finding (see
  // tests/robustness/core_robustness_test.cpp); here the fuzzer looks past it.
  xyz.reserve(3 * 2300);
  fuzz::take_points(in, 2300, xyz);
  const std::size_t n = xyz.size() / 3;
  ForwardResult out;
  const Status s = view.analyse(CloudView::interleaved(xyz.data(), n), params, out);
  FUZZ_CHECK(fuzz::known_status(s), "status is a known value");
  const LevelScanner& sc = view.scanner();
  if (s != Status::kOk) return 0;
  FUZZ_CHECK(out.used.axis == Axis::kX, "forward view scans along X");
  fuzz::check_scan(sc, sc.summary().status, n, out.used, true);
  const std::size_t planes = sc.planes().size();
  if (out.wall.found) {
    FUZZ_CHECK(out.wall.plane < planes, "the wall is a plane of the table");
    FUZZ_CHECK(std::isfinite(out.wall.area_m2) && std::isfinite(out.wall.level_m) &&
                   std::isfinite(out.wall.width_m) && std::isfinite(out.wall.height_m),
               "finite wall report");
    FUZZ_CHECK(out.wall.area_m2 >= 0 && out.wall.width_m >= 0 && out.wall.height_m >= 0,
               "wall sizes are not negative");
  } else {
    FUZZ_CHECK(out.door.kind == DoorKind::kNone, "no door without a wall");
  }
  if (out.door.kind == DoorKind::kLeaf) {
    FUZZ_CHECK(out.door.plane < planes || out.door.plane == kNoPlane, "leaf plane in the table");
  }
  if (out.door.kind == DoorKind::kOpening) {
    FUZZ_CHECK(out.door.plane == kNoPlane, "an opening has no plane");
  }
  FUZZ_CHECK(out.door.hidden_m2 >= 0 && (out.door.kind != DoorKind::kNone || out.door.hidden_m2 == 0),
             "a door's hidden area is not negative, and no door has none");
  FUZZ_CHECK(std::isfinite(out.door.area_m2) && std::isfinite(out.door.width_m) &&
                 std::isfinite(out.door.height_m) && std::isfinite(out.door.level_m) &&
                 out.door.center_m.allFinite(),
             "finite door report");
  FUZZ_CHECK(std::fabs(out.roll_deg) <= params.max_roll_deg + kRollLimitMargin_deg &&
                 (out.roll_deg == 0 || std::fabs(out.roll_deg) >= kMinRollCorrection_deg),
             "a corrected roll is within its limit (and margin) and above the threshold");
  FUZZ_CHECK(out.shadowed <= out.notches, "shadowed notches are among those examined");
  FUZZ_CHECK(out.cell_tiling >= 0 && out.cell_tiling <= 1 && out.cell_scale >= 1 && out.cell_scale <= 2 &&
                 (out.cell_scale == 1 || out.cell_tiling > 0),
             "the cells' tiling is a share, their scale within [1, 2] and 1 unless measured");
  // (the scan's parameters are the caller's unless tuned; none are reported for a refusal)
  const bool given = !params.auto_tune && s == Status::kOk;
  FUZZ_CHECK((out.used.cells == CellModel::kPanTilt || out.used.cells == CellModel::kPinhole) &&
                 (!given || out.used.cells == params.scan.cells),
             "the cells are a pan/tilt grid's or a pinhole's, the caller's unless tuned");
  FUZZ_CHECK(std::fabs(out.used.cell_roll_rad) <= kMaxCellRoll_rad && (!given || out.used.cell_roll_rad == params.scan.cell_roll_rad),
             "the cells' roll is within a right angle's half, the caller's unless tuned");
  // A fresh view gives the same report: nothing carries over from the inputs before (the view
  // above is static; session 14 found its fine pass sweeping the previous input's points).
  ForwardView fresh(caps);
  ForwardResult again;
  FUZZ_CHECK(fresh.analyse(CloudView::interleaved(xyz.data(), n), params, again) == s,
             "a fresh view gives the same status");
  FUZZ_CHECK(again.wall.found == out.wall.found && again.wall.area_m2 == out.wall.area_m2 &&
                 again.wall.level_m == out.wall.level_m && again.door.kind == out.door.kind &&
                 again.door.area_m2 == out.door.area_m2 && again.roll_deg == out.roll_deg &&
                 again.yaw_deg == out.yaw_deg && again.pitch_deg == out.pitch_deg &&
                 again.cell_tiling == out.cell_tiling && again.cell_scale == out.cell_scale &&
                 again.used.cells == out.used.cells && again.used.cell_roll_rad == out.used.cell_roll_rad,
             "a fresh view gives the same report");
  return 0;
}
