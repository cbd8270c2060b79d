#include "scan_frames.hpp"

#include <cmath>
#include <cstdio>

#include "levelscan/protocol/codec.hpp"
#include "levelscan/protocol/crc32.hpp"
#include "levelscan/sim/scene.hpp"

namespace levelscan::fwtest {

std::vector<float> quantised(const std::vector<float>& xyz) {
  std::vector<float> out;
  out.reserve(xyz.size());
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Result<protocol::PointMm> p = protocol::quantise_point(xyz[i], xyz[i + 1], xyz[i + 2]);
    if (!p.ok()) continue;
    float m[3];
    protocol::point_to_metres(*p, m);
    out.insert(out.end(), m, m + 3);
  }
  return out;
}

std::vector<float> scene_points(std::uint64_t seed, int door, double spacing_m) {
  sim::RandomSceneOptions opt;
  opt.random_door = false;
  static constexpr sim::DoorKind kKinds[] = {sim::DoorKind::kNone, sim::DoorKind::kLeafRecessed,
                                             sim::DoorKind::kLeafFlush, sim::DoorKind::kOpening};
  opt.door = kKinds[door & 3];
  opt.spacing_m = spacing_m;
  opt.yaw_deg = 0.0;  // square to the wall (self-alignment is the core's business, issue 6)
  opt.pitch_deg = 0.0;
  const sim::RandomScene rs = sim::draw_scene(seed, opt);
  std::vector<float> xyz;
  sim::SceneTruth truth;
  if (sim::generate(rs.scene, rs.scanner, seed, xyz, truth) != Status::kOk) return {};
  return quantised(xyz);
}

EncodedScan encode_scan(const protocol::ProtocolConfig& cfg, std::uint16_t seq,
                        const std::vector<float>& xyz, bool fd, std::uint64_t t0_us,
                        std::uint32_t dt_us) {
  EncodedScan s;
  s.seq = seq;
  const auto n = static_cast<std::uint32_t>(xyz.size() / 3);
  std::uint64_t t = t0_us;
  const auto add = [&](const bus::CanFrame& f) {
    s.frames.push_back(can::TimedCanFrame{f, t});
    t += dt_us;
  };
  protocol::ScanStart start;
  start.scan_seq = seq;
  start.point_count = n;
  start.points_fd = fd;
  start.axis_hint = protocol::AxisHint::kX;
  add(protocol::encode_scan_start(cfg, start));
  protocol::Crc32 crc;
  protocol::PointsFdFrame fdf;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Result<protocol::PointMm> p =
        protocol::quantise_point(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    std::uint8_t bytes[6];
    protocol::point_bytes(*p, bytes);
    crc.update(bytes, 6);
    if (!fd) {
      add(protocol::encode_points(cfg, protocol::PointFrame{static_cast<std::uint16_t>(i), *p}));
      continue;
    }
    if (fdf.count == 0) fdf.start_index = i;
    fdf.points[fdf.count++] = *p;
    if (fdf.count == protocol::kPointsPerFdFrame || i + 1 == n) {
      add(*protocol::encode_points_fd(cfg, fdf));
      fdf = protocol::PointsFdFrame{};
    }
  }
  protocol::ScanEnd end;
  end.scan_seq_lo = static_cast<std::uint8_t>(seq & 0xFF);
  end.point_count = n;
  end.points_crc32 = crc.value();
  add(protocol::encode_scan_end(cfg, end));
  return s;
}

const ScanOutcome* Outputs::published(std::uint16_t seq) const {
  const ScanOutcome* found = nullptr;
  for (const ScanOutcome& s : scans) {
    if (!s.dropped && s.seq == seq) found = &s;
  }
  return found;
}

std::uint32_t Outputs::dropped_count() const {
  std::uint32_t n = 0;
  for (const ScanOutcome& s : scans) n += s.dropped ? 1u : 0u;
  return n;
}

std::uint32_t Outputs::published_count() const {
  return static_cast<std::uint32_t>(scans.size()) - dropped_count();
}

Outputs decode_outputs(const protocol::ProtocolConfig& cfg, Span<const can::TimedCanFrame> sent) {
  using protocol::MessageKind;
  Outputs out;
  ScanOutcome* cur = nullptr;
  for (const can::TimedCanFrame& t : sent) {
    const bus::CanFrame& f = t.frame;
    switch (protocol::classify(cfg, f)) {
      case MessageKind::kSummary: {
        const auto s = protocol::decode_summary(f);
        if (!s.ok()) break;
        ScanOutcome o;
        o.seq = s->scan_seq;
        o.summary = *s;
        o.dropped = s->flags.scan_dropped;
        o.reason = s->drop_reason;
        out.scans.push_back(o);
        cur = o.dropped ? nullptr : &out.scans.back();
        continue;
      }
      case MessageKind::kWallResult: {
        const auto w = protocol::decode_wall_result(f);
        if (!w.ok()) break;
        if (cur == nullptr) {
          ++out.out_of_order;
          continue;
        }
        cur->wall = *w;
        cur->have_wall = true;
        continue;
      }
      case MessageKind::kDoorResult: {
        const auto d = protocol::decode_door_result(f);
        if (!d.ok()) break;
        if (cur == nullptr) {
          ++out.out_of_order;
          continue;
        }
        if (d->page == protocol::DoorPage::kSize) {
          cur->door.kind = d->door.kind;
          cur->door.area_m2 = d->door.area_m2;
          cur->door.level_m = d->door.level_m;
          cur->door.width_m = d->door.width_m;
          cur->door.height_m = d->door.height_m;
          cur->have_door_size = true;
        } else {
          cur->door.center_m = d->door.center_m;
          cur->door.plane = d->door.plane;
          cur->have_door_position = true;
        }
        continue;
      }
      case MessageKind::kPlaneResult: {
        const auto r = protocol::decode_plane_result(f);
        if (!r.ok()) break;
        if (cur == nullptr) {
          ++out.out_of_order;
        } else {
          cur->rows.push_back(*r);
        }
        continue;
      }
      case MessageKind::kPlaneDetail: {
        const auto r = protocol::decode_plane_detail(f);
        if (!r.ok()) break;
        if (cur == nullptr) {
          ++out.out_of_order;
        } else {
          cur->details.push_back(*r);
        }
        continue;
      }
      case MessageKind::kPlaneExtent: {
        const auto r = protocol::decode_plane_extent(f);
        if (!r.ok()) break;
        if (cur == nullptr) {
          ++out.out_of_order;
        } else {
          cur->extents.push_back(*r);
        }
        continue;
      }
      case MessageKind::kHeartbeat: {
        const auto h = protocol::decode_heartbeat(f);
        if (!h.ok()) break;
        ++out.heartbeat_frames;
        out.last_state = h->state;
        protocol::HeartbeatCounters& c = out.last_heartbeat;
        const protocol::HeartbeatCounters& g = h->counters;
        switch (h->page) {
          case 0: c.frames_malformed = g.frames_malformed; c.frames_unknown = g.frames_unknown;
                  c.frames_stray = g.frames_stray; break;
          case 1: c.scans_completed = g.scans_completed; c.scans_dropped = g.scans_dropped;
                  c.crc_mismatch = g.crc_mismatch; break;
          case 2: c.drop_index_gap = g.drop_index_gap; c.drop_index_repeat = g.drop_index_repeat;
                  c.drop_restart = g.drop_restart; break;
          case 3: c.drop_count_mismatch = g.drop_count_mismatch;
                  c.drop_over_capacity = g.drop_over_capacity; c.drop_timeout = g.drop_timeout;
                  break;
          case 4: c.bus_errors = g.bus_errors; c.rx_overflow = g.rx_overflow;
                  c.tx_dropped = g.tx_dropped; break;
          case 5: c.drop_malformed = g.drop_malformed; c.drop_seq_mismatch = g.drop_seq_mismatch;
                  c.drop_unsupported = g.drop_unsupported; break;
          default: break;
        }
        continue;
      }
      default:
        break;
    }
    ++out.undecodable;
  }
  return out;
}

Reference reference_analysis(const std::vector<float>& xyz_q, const ForwardParams& params) {
  Reference r;
  ForwardView fv;
  r.status = fv.analyse(CloudView::interleaved(xyz_q.data(), xyz_q.size() / 3), params, r.result);
  for (const PlaneStats& p : fv.scanner().planes()) r.planes.push_back(p);
  r.summary = fv.scanner().summary();
  return r;
}

namespace {

/// Within half a step of `res` (the encoder rounds), or both beyond the saturation point.
bool near(float got, float want, float res) {
  return std::fabs(got - want) <= 0.5f * res * 1.001f + 1e-6f;
}

void check(std::string& diff, const char* what, float got, float want, float res) {
  if (near(got, want, res)) return;
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s: got %.6f, want %.6f (resolution %g); ", what,
                static_cast<double>(got), static_cast<double>(want), static_cast<double>(res));
  diff += buf;
}

}  // namespace

std::string compare(const ScanOutcome& got, const Reference& ref) {
  std::string d;
  if (got.dropped) return "the scan was dropped";
  if (got.summary.scan_status != ref.status) d += "scan_status differs; ";
  if (!got.have_wall || !got.have_door_size || !got.have_door_position) d += "frames missing; ";
  const WallReport& w = ref.result.wall;
  if (got.wall.found != w.found) d += "wall_found differs; ";
  if (got.summary.flags.wall_found != w.found) d += "Summary.wall_found differs; ";
  if (w.found) {
    check(d, "wall_area", got.wall.area_m2, w.area_m2, 0.001f);
    check(d, "wall_level", got.wall.level_m, w.level_m, 0.001f);
    check(d, "wall_width", got.wall.width_m, w.width_m, 0.01f);
    check(d, "wall_height", got.wall.height_m, w.height_m, 0.01f);
  }
  const DoorReport& door = ref.result.door;
  if (got.door.kind != door.kind) d += "door_kind differs; ";
  if (got.summary.flags.door_found != (door.kind != DoorKind::kNone)) d += "door_found differs; ";
  if (door.kind != DoorKind::kNone) {
    check(d, "door_area", got.door.area_m2, door.area_m2, 0.001f);
    check(d, "door_level", got.door.level_m, door.level_m, 0.001f);
    check(d, "door_width", got.door.width_m, door.width_m, 0.01f);
    check(d, "door_height", got.door.height_m, door.height_m, 0.01f);
    check(d, "door_center_u", got.door.center_m.x(), door.center_m.x(), 0.001f);
    check(d, "door_center_v", got.door.center_m.y(), door.center_m.y(), 0.001f);
    if (got.door.plane != door.plane) d += "door_plane differs; ";
  }
  if (got.summary.plane_count != ref.planes.size()) d += "plane_count differs; ";
  if (got.rows.size() != ref.planes.size()) {
    d += "plane rows: " + std::to_string(got.rows.size()) + " sent, " +
         std::to_string(ref.planes.size()) + " planes; ";
    return d;
  }
  for (std::size_t i = 0; i < ref.planes.size(); ++i) {
    const PlaneStats& p = ref.planes[i];
    const auto k = static_cast<int>(p.axis);
    if (got.rows[i].index != p.id) d += "plane_index differs; ";
    check(d, "plane_area", got.rows[i].area_m2, p.area_m2, 0.001f);
    check(d, "plane_level", got.rows[i].level_m, p.level_m, 0.001f);
    check(d, "plane_std", got.rows[i].std_m, p.std_m[k], 0.0001f);
    if (i < got.details.size()) {
      if (got.details[i].points != p.points) d += "plane_points differs; ";
      check(d, "plane_mean", got.details[i].mean_m, p.mean_m[k], 0.001f);
    }
  }
  return d;
}

}  // namespace levelscan::fwtest
