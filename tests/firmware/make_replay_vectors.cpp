// Writes a candump log of four generated scans as a rangefinder would send them (classic and FD,
// one with a broken CRC), and the JSON of what levelscan-fw must send back for it, signal by
// signal, from a direct ForwardView run on the same points (for tests/protocol/check_dbc.py).
//   firmware_make_replay_vectors SCAN.log EXPECT.json
// levelscan-fw must run with --deterministic --heartbeat-ms 0 (so Summary.processing_time is 0
// and the only heartbeat is the last one).
#include <cstdio>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "levelscan/protocol/codec.hpp"
#include "levelscan/sim/candump.hpp"
#include "support/scan_frames.hpp"

using namespace levelscan;  // NOLINT(google-build-using-namespace)
using nlohmann::json;

namespace {

struct Planned {
  std::uint16_t seq;
  int door;
  bool fd;
  bool break_crc;
};

json summary_json(std::uint16_t seq, const fwtest::Reference* ref, protocol::DropReason reason) {
  const bool dropped = ref == nullptr;
  const bool wall = !dropped && ref->result.wall.found;
  const bool door = !dropped && ref->result.door.kind != DoorKind::kNone;
  const std::size_t planes = dropped ? 0 : ref->planes.size();
  const bool truncated = !dropped && (planes > 256 || ref->summary.planes_dropped > 0);
  const bool rejected = !dropped && (ref->summary.points_rejected + ref->summary.points_over_capacity +
                                     ref->summary.points_unscanned) > 0;
  return {{"scan_seq", seq},
          {"scan_status", dropped ? static_cast<int>(Status::kDataLoss)
                                  : static_cast<int>(ref->status)},
          {"wall_found", wall ? 1 : 0}, {"door_found", door ? 1 : 0},
          {"scan_dropped", dropped ? 1 : 0}, {"planes_truncated", truncated ? 1 : 0},
          {"points_rejected", rejected ? 1 : 0}, {"bus_errors_seen", 0}, {"rx_overflow_seen", 0},
          {"plane_count", planes}, {"drop_reason", static_cast<int>(reason)},
          {"processing_time", 0}};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SCAN.log EXPECT.json\n", argv[0]);
    return 2;
  }
  const protocol::ProtocolConfig cfg{};
  const Planned plan[] = {{1, 1, false, false}, {2, 3, true, false}, {3, 0, false, true},
                          {4, 0, true, false}};
  sim::LogWriter writer;
  if (writer.open(argv[1]) != Status::kOk) {
    std::fprintf(stderr, "cannot create %s\n", argv[1]);
    return 1;
  }
  sim::LogRecord rec;
  (void)rec.set_interface("can0");
  std::uint64_t t = 1'700'000'000'000'000ull;
  json frames = json::array();
  std::size_t n = 0;
  const auto expect = [&](const char* message, json signals) {
    frames.push_back({{"frame", n++}, {"message", message}, {"signals", std::move(signals)}});
  };
  std::uint32_t completed = 0, dropped = 0, crc = 0;
  for (const Planned& p : plan) {
    const std::vector<float> pts = fwtest::scene_points(40 + p.seq, p.door, 0.03);
    fwtest::EncodedScan scan = fwtest::encode_scan(cfg, p.seq, pts, p.fd, t, p.fd ? 40 : 130);
    if (p.break_crc) {
      bus::CanFrame& f = scan.frames[scan.frames.size() / 2].frame;
      f.data[3] = static_cast<std::uint8_t>(f.data[3] ^ 0x10);  // a point's x: only the CRC sees it
    }
    for (const can::TimedCanFrame& f : scan.frames) {
      rec.frame = f.frame;
      rec.t_us = f.t_us;
      if (writer.write(rec) != Status::kOk) return 1;
    }
    t = scan.frames.back().t_us + 100'000;
    if (p.break_crc) {
      ++dropped;
      ++crc;
      expect("Summary", summary_json(p.seq, nullptr, protocol::DropReason::kCrcMismatch));
      continue;
    }
    ++completed;
    const fwtest::Reference ref = fwtest::reference_analysis(pts);
    const WallReport& w = ref.result.wall;
    const DoorReport& d = ref.result.door;
    expect("Summary", summary_json(p.seq, &ref, protocol::DropReason::kNone));
    expect("WallResult", {{"wall_found", w.found ? 1 : 0}, {"wall_area", w.area_m2},
                          {"wall_level", w.level_m}, {"wall_width", w.width_m},
                          {"wall_height", w.height_m}});
    expect("DoorResult", {{"door_page", 0}, {"door_kind", static_cast<int>(d.kind)},
                          {"door_area", d.area_m2}, {"door_level", d.level_m},
                          {"door_width", d.width_m}, {"door_height", d.height_m}});
    expect("DoorResult", {{"door_page", 1}, {"door_kind", static_cast<int>(d.kind)},
                          {"door_center_u", d.center_m.x()}, {"door_center_v", d.center_m.y()},
                          {"door_plane", d.plane}});
    for (const PlaneStats& pl : ref.planes) {
      const auto k = static_cast<int>(pl.axis);
      const int u = k == 0 ? 1 : 0, v = k == 2 ? 1 : 2;
      expect("PlaneResult", {{"plane_index", pl.id}, {"plane_axis", k}, {"plane_area", pl.area_m2},
                             {"plane_level", pl.level_m}, {"plane_std", pl.std_m[k]}});
      expect("PlaneDetail", {{"plane_index", pl.id}, {"plane_points", pl.points},
                             {"plane_mean", pl.mean_m[k]}});
      expect("PlaneExtent", {{"plane_index", pl.id}, {"plane_u_min", pl.bbox_min_m[u]},
                             {"plane_v_min", pl.bbox_min_m[v]}, {"plane_u_max", pl.bbox_max_m[u]},
                             {"plane_v_max", pl.bbox_max_m[v]}});
    }
  }
  if (writer.close() != Status::kOk) return 1;
  // The last heartbeat (levelscan-fw --heartbeat-ms 0 sends only that one): node idle.
  const std::uint32_t page_values[6][3] = {{0, 0, 0},       {completed, dropped, crc}, {0, 0, 0},
                                           {0, 0, 0},       {0, 0, 0},                 {0, 0, 0}};
  static const char* const kNames[6][3] = {
      {"frames_malformed", "frames_unknown", "frames_stray"},
      {"scans_completed", "scans_dropped", "crc_mismatch"},
      {"drop_index_gap", "drop_index_repeat", "drop_restart"},
      {"drop_count_mismatch", "drop_over_capacity", "drop_timeout"},
      {"bus_errors", "rx_overflow", "tx_dropped"},
      {"drop_malformed", "drop_seq_mismatch", "drop_unsupported"}};
  for (int page = 0; page < 6; ++page) {
    json s = {{"hb_page", page}, {"node_state", static_cast<int>(protocol::NodeState::kIdle)},
              {"alive_counter", page}};
    for (int i = 0; i < 3; ++i) s[kNames[page][i]] = page_values[page][i];
    expect("Heartbeat", s);
  }
  std::FILE* f = std::fopen(argv[2], "w");
  if (f == nullptr) return 1;
  const std::string text = json{{"frames", frames}}.dump(1);
  std::fputs(text.c_str(), f);
  std::fclose(f);
  std::printf("%zu scans, %zu expected frames\n", sizeof plan / sizeof plan[0], n);
  return 0;
}
