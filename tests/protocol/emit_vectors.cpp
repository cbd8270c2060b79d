// Encodes every levelscan message type with many varied values (edges, negatives, maxima, random)
// and writes a candump log of the frames plus a JSON file of the intended physical signal values,
// for check_dbc.py to decode with cantools. Usage: emit_vectors LOG JSON
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "levelscan/protocol/codec.hpp"
#include "levelscan/sim/candump.hpp"

namespace lp = levelscan::protocol;
using levelscan::Status;
using levelscan::bus::CanFrame;
using nlohmann::json;

namespace {

struct Vector {
  CanFrame frame;
  std::string message;
  json signals;
};

std::vector<Vector> g_vectors;
std::mt19937 g_rng(20240611u);
const lp::ProtocolConfig kCfg{lp::kDefaultBaseId, 0, true, true, false};

void add(const CanFrame& f, const char* message, json signals) {
  g_vectors.push_back({f, message, std::move(signals)});
}

// Physical values exactly on the wire grid, so the intended value is unambiguous.
double grid(double lo, double hi, double step) {
  std::uniform_int_distribution<long long> d(static_cast<long long>(lo / step + (lo < 0 ? -0.5 : 0.5)),
                                             static_cast<long long>(hi / step + (hi < 0 ? -0.5 : 0.5)));
  return static_cast<double>(d(g_rng)) * step;
}
// Off-grid values (the encoder must round to the nearest step), as the floats the encoder sees.
double any(double lo, double hi) {
  return static_cast<double>(static_cast<float>(std::uniform_real_distribution<double>(lo, hi)(g_rng)));
}
unsigned uint_in(unsigned lo, unsigned hi) {
  return std::uniform_int_distribution<unsigned>(lo, hi)(g_rng);
}
float f(double v) { return static_cast<float>(v); }
void emit_scan_side() {
  for (int i = 0; i < 12; ++i) {
    lp::ScanStart s;
    s.scan_seq = static_cast<std::uint16_t>(i == 0 ? 0 : i == 1 ? 65535 : uint_in(0, 65535));
    s.point_count = i == 0 ? 0 : i == 1 ? lp::kMaxPointCount : uint_in(0, lp::kMaxPointCount);
    s.points_fd = (i % 2) == 1;
    s.axis_hint = static_cast<lp::AxisHint>(i % 4);
    s.protocol_version = static_cast<std::uint8_t>(i == 2 ? 255 : i == 3 ? 0 : 1);
    add(lp::encode_scan_start(kCfg, s), "ScanStart",
        {{"scan_seq", s.scan_seq}, {"point_count", s.point_count}, {"points_fd", s.points_fd ? 1 : 0},
         {"axis_hint", i % 4}, {"protocol_version", s.protocol_version}});
    lp::ScanEnd e;
    e.point_count = s.point_count;
    e.scan_seq_lo = static_cast<std::uint8_t>(s.scan_seq & 0xFF);
    e.points_crc32 = i == 0 ? 0u : i == 1 ? 0xFFFFFFFFu : static_cast<std::uint32_t>(g_rng());
    add(lp::encode_scan_end(kCfg, e), "ScanEnd",
        {{"point_count", e.point_count}, {"scan_seq_lo", e.scan_seq_lo},
         {"points_crc32", e.points_crc32}});
  }
  const double kEdges[] = {-32.768, 32.767, 0.0, -0.001, 0.001};
  for (int i = 0; i < 40; ++i) {
    double x = grid(-32.768, 32.767, 0.001), y = grid(-32.768, 32.767, 0.001),
           z = grid(-32.768, 32.767, 0.001);
    if (i < 5) x = y = z = kEdges[i];
    if (i == 5) x = -32.768, y = 32.767, z = 0;
    const levelscan::Result<lp::PointMm> p = lp::quantise_point(f(x), f(y), f(z));
    if (!p.ok()) std::abort();
    lp::PointFrame m{static_cast<std::uint16_t>(i == 0 ? 0 : i == 1 ? 65535 : uint_in(0, 65535)), *p};
    add(lp::encode_points(kCfg, m), "Points",
        {{"point_index", m.point_index}, {"point_x", x}, {"point_y", y}, {"point_z", z}});
  }
  for (unsigned n = 1; n <= lp::kPointsPerFdFrame; ++n) {
    for (int rep = 0; rep < 2; ++rep) {
      lp::PointsFdFrame m;
      m.start_index = rep == 0 && n == 1 ? lp::kMaxPointCount : uint_in(0, lp::kMaxPointCount);
      m.count = static_cast<std::uint8_t>(n);
      json sig = {{"start_index", m.start_index}, {"points_in_frame", n}};
      double v[lp::kPointsPerFdFrame][3] = {};
      for (unsigned k = 0; k < n; ++k) {
        for (double& c : v[k]) c = grid(-32.768, 32.767, 0.001);
        if (rep == 1 && k == 0) v[k][0] = -32.768, v[k][1] = 32.767, v[k][2] = -0.001;
        m.points[k] = *lp::quantise_point(f(v[k][0]), f(v[k][1]), f(v[k][2]));
      }
      const levelscan::Result<CanFrame> fr = lp::encode_points_fd(kCfg, m);
      if (!fr.ok()) std::abort();
      // Every signal that lies wholly inside the frame is decoded; padding points are zero.
      for (unsigned k = 0; k < lp::kPointsPerFdFrame; ++k) {
        const char* axes[3] = {"x", "y", "z"};
        for (unsigned a = 0; a < 3; ++a) {
          if (32 + 48 * k + 16 * a + 16 <= 8u * fr->len) {
            sig["point" + std::to_string(k) + "_" + axes[a]] = v[k][a];
          }
        }
      }
      add(*fr, "PointsFd", sig);
    }
  }
}

void emit_results() {
  for (int i = 0; i < 20; ++i) {
    lp::Summary s;
    s.scan_seq = static_cast<std::uint16_t>(i == 1 ? 65535 : uint_in(0, 65535));
    s.scan_status = static_cast<Status>(i % 8);
    s.flags = lp::SummaryFlags{(i & 1) != 0, (i & 2) != 0, (i & 4) != 0, (i & 8) != 0,
                               (i & 16) != 0, i % 3 == 0, i % 5 == 0};
    s.plane_count = static_cast<std::uint16_t>(i == 1 ? 4095 : uint_in(0, 4095));
    s.drop_reason = static_cast<lp::DropReason>(i % lp::kDropReasonCount);
    s.processing_time_us = i == 1 ? 6553500u : i == 0 ? 0u : uint_in(0, 6553549);
    add(lp::encode_summary(kCfg, s), "Summary",
        {{"scan_seq", s.scan_seq}, {"scan_status", i % 8}, {"wall_found", s.flags.wall_found},
         {"door_found", s.flags.door_found}, {"scan_dropped", s.flags.scan_dropped},
         {"planes_truncated", s.flags.planes_truncated},
         {"points_rejected", s.flags.points_rejected},
         {"bus_errors_seen", s.flags.bus_errors_seen},
         {"rx_overflow_seen", s.flags.rx_overflow_seen}, {"plane_count", s.plane_count},
         {"drop_reason", i % lp::kDropReasonCount},
         {"processing_time", s.processing_time_us / 1000.0}});
  }
  for (int i = 0; i < 20; ++i) {
    levelscan::WallReport w;
    w.found = i != 2;
    double area = any(0, 1048.575), level = any(-32.768, 32.767), width = any(0, 81.91),
           height = any(0, 81.91);
    if (i == 0) area = 1048.575, level = -32.768, width = 81.91, height = 81.91;
    if (i == 1) area = 0, level = 32.767, width = 0, height = 0;
    w.area_m2 = f(area), w.level_m = f(level), w.width_m = f(width), w.height_m = f(height);
    add(lp::encode_wall_result(kCfg, w), "WallResult",
        {{"wall_found", w.found ? 1 : 0}, {"wall_area", area}, {"wall_level", level},
         {"wall_width", width}, {"wall_height", height}});
  }
  for (int i = 0; i < 20; ++i) {
    levelscan::DoorReport d;
    d.kind = static_cast<levelscan::DoorKind>(i % 3);
    double area = any(0, 1048.575), level = any(-32.768, 32.767), width = any(0, 10.23),
           height = any(0, 10.23), cu = any(-32.768, 32.767), cv = any(-32.768, 32.767);
    if (i == 0) area = 1048.575, level = -32.768, width = 10.23, height = 10.23, cu = -32.768,
                cv = 32.767;
    d.area_m2 = f(area), d.level_m = f(level), d.width_m = f(width), d.height_m = f(height);
    d.center_m = Eigen::Vector2f(f(cu), f(cv));
    d.plane = static_cast<std::uint16_t>(i == 0 ? levelscan::kNoPlane : uint_in(0, 4095));
    add(lp::encode_door_result(kCfg, d, lp::DoorPage::kSize), "DoorResult",
        {{"door_page", 0}, {"door_kind", i % 3}, {"door_area", area}, {"door_level", level},
         {"door_width", width}, {"door_height", height}});
    add(lp::encode_door_result(kCfg, d, lp::DoorPage::kPosition), "DoorResult",
        {{"door_page", 1}, {"door_kind", i % 3}, {"door_center_u", cu}, {"door_center_v", cv},
         {"door_plane", d.plane}});
  }
  for (int i = 0; i < 30; ++i) {
    lp::PlaneRow r;
    r.index = static_cast<std::uint16_t>(i == 0 ? 4095 : uint_in(0, 4095));
    r.axis = static_cast<levelscan::Axis>(i % 3);
    double area = any(0, 1048.575), level = any(-32.768, 32.767), stdv = any(0, 1.6383);
    if (i == 0) area = 1048.575, level = 32.767, stdv = 1.6383;
    if (i == 1) area = 0, level = -32.768, stdv = 0;
    r.area_m2 = f(area), r.level_m = f(level), r.std_m = f(stdv);
    add(lp::encode_plane_result(kCfg, r), "PlaneResult",
        {{"plane_index", r.index}, {"plane_axis", i % 3}, {"plane_area", area},
         {"plane_level", level}, {"plane_std", stdv}});
    lp::PlaneDetail d;
    d.index = r.index;
    d.points = i == 0 ? lp::kMaxPointCount : uint_in(0, lp::kMaxPointCount);
    double mean = i == 0 ? -32.768 : any(-32.768, 32.767);
    d.mean_m = f(mean);
    add(lp::encode_plane_detail(kCfg, d), "PlaneDetail",
        {{"plane_index", d.index}, {"plane_points", d.points}, {"plane_mean", mean}});
    lp::PlaneExtent e;
    e.index = r.index;
    double b[4];
    for (double& c : b) c = any(-40.96, 40.95);
    if (i == 0) b[0] = -40.96, b[1] = -40.96, b[2] = 40.95, b[3] = 40.95;
    e.u_min_m = f(b[0]), e.v_min_m = f(b[1]), e.u_max_m = f(b[2]), e.v_max_m = f(b[3]);
    add(lp::encode_plane_extent(kCfg, e), "PlaneExtent",
        {{"plane_index", e.index}, {"plane_u_min", b[0]}, {"plane_v_min", b[1]},
         {"plane_u_max", b[2]}, {"plane_v_max", b[3]}});
  }
  const char* names[lp::kHeartbeatPages][3] = {
      {"frames_malformed", "frames_unknown", "frames_stray"},
      {"scans_completed", "scans_dropped", "crc_mismatch"},
      {"drop_index_gap", "drop_index_repeat", "drop_restart"},
      {"drop_count_mismatch", "drop_over_capacity", "drop_timeout"},
      {"bus_errors", "rx_overflow", "tx_dropped"},
      {"drop_malformed", "drop_seq_mismatch", "drop_unsupported"}};
  for (int i = 0; i < 24; ++i) {
    lp::Heartbeat h;
    h.page = static_cast<std::uint8_t>(i % lp::kHeartbeatPages);
    h.state = static_cast<lp::NodeState>(i % 5);
    h.alive_counter = static_cast<std::uint8_t>(i == 0 ? 255 : uint_in(0, 255));
    std::uint32_t c[3] = {uint_in(0, 65535), uint_in(0, 65535), uint_in(0, 65535)};
    if (i < 6) c[0] = 65535, c[1] = 0, c[2] = 1;
    std::uint32_t* fields[lp::kHeartbeatPages][3] = {
        {&h.counters.frames_malformed, &h.counters.frames_unknown, &h.counters.frames_stray},
        {&h.counters.scans_completed, &h.counters.scans_dropped, &h.counters.crc_mismatch},
        {&h.counters.drop_index_gap, &h.counters.drop_index_repeat, &h.counters.drop_restart},
        {&h.counters.drop_count_mismatch, &h.counters.drop_over_capacity,
         &h.counters.drop_timeout},
        {&h.counters.bus_errors, &h.counters.rx_overflow, &h.counters.tx_dropped},
        {&h.counters.drop_malformed, &h.counters.drop_seq_mismatch,
         &h.counters.drop_unsupported}};
    json sig = {{"hb_page", h.page}, {"node_state", i % 5}, {"alive_counter", h.alive_counter}};
    for (int k = 0; k < 3; ++k) {
      *fields[h.page][k] = c[k];
      sig[names[h.page][k]] = c[k];
    }
    const levelscan::Result<CanFrame> fr = lp::encode_heartbeat(kCfg, h);
    if (!fr.ok()) std::abort();
    add(*fr, "Heartbeat", sig);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: emit_vectors OUT.log OUT.json\n");
    return 2;
  }
  emit_scan_side();
  emit_results();
  levelscan::sim::LogWriter writer;
  if (writer.open(argv[1]) != Status::kOk) {
    std::fprintf(stderr, "emit_vectors: cannot write %s\n", argv[1]);
    return 1;
  }
  json out = json::array();
  std::uint64_t t_us = 1700000000000000ull;
  for (std::size_t i = 0; i < g_vectors.size(); ++i) {
    levelscan::sim::LogRecord rec;
    rec.t_us = t_us + 250u * i;
    static_cast<void>(rec.set_interface("vcan0"));
    rec.frame = g_vectors[i].frame;
    if (writer.write(rec) != Status::kOk) {
      std::fprintf(stderr, "emit_vectors: cannot format frame %zu\n", i);
      return 1;
    }
    out.push_back({{"frame", i}, {"message", g_vectors[i].message},
                   {"signals", g_vectors[i].signals}});
  }
  if (writer.close() != Status::kOk) return 1;
  std::FILE* jf = std::fopen(argv[2], "w");
  if (jf == nullptr) return 1;
  const std::string text = json{{"frames", out}}.dump(1);
  std::fwrite(text.data(), 1, text.size(), jf);
  std::fclose(jf);
  std::printf("emit_vectors: %zu frames\n", g_vectors.size());
  return 0;
}
