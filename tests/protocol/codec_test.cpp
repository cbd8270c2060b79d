#include "levelscan/protocol/codec.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace lp = levelscan::protocol;
using levelscan::Status;
using levelscan::bus::CanFrame;

namespace {

const lp::ProtocolConfig kCfg{};
const lp::ProtocolConfig kFdCfg{lp::kDefaultBaseId, 0, true, true, false};

CanFrame with_len(CanFrame f, std::uint8_t len) {
  f.len = len;
  return f;
}

}  // namespace

TEST(ProtocolConfig, IdsAreBasePlusNodeBlockPlusOffset) {
  EXPECT_EQ(lp::message_id(kCfg, lp::MessageKind::kScanStart), 0x300u);
  EXPECT_EQ(lp::message_id(kCfg, lp::MessageKind::kPointsFd), 0x303u);
  EXPECT_EQ(lp::message_id(kCfg, lp::MessageKind::kHeartbeat), 0x31Fu);
  lp::ProtocolConfig node3{0x400, 3, false, true, false};
  EXPECT_EQ(lp::message_id(node3, lp::MessageKind::kWallResult), 0x400u + 3 * 0x20 + 0x11);
  EXPECT_EQ(lp::validate(node3), Status::kOk);
}

TEST(ProtocolConfig, RejectsIdsBeyondTheirWidth) {
  EXPECT_EQ(lp::validate(lp::ProtocolConfig{0x7E0, 0, false, true, false}), Status::kOk);
  EXPECT_EQ(lp::validate(lp::ProtocolConfig{0x7E1, 0, false, true, false}),
            Status::kInvalidArgument);
  EXPECT_EQ(lp::validate(lp::ProtocolConfig{0x700, 8, false, true, false}),
            Status::kInvalidArgument);
  EXPECT_EQ(lp::validate(lp::ProtocolConfig{0x18FF0000, 200, false, true, true}), Status::kOk);
  EXPECT_EQ(lp::validate(lp::ProtocolConfig{0x1FFFFFF0, 0, false, true, true}),
            Status::kInvalidArgument);
}

TEST(Classify, NamesOurIdsAndNothingElse) {
  CanFrame f;
  f.len = 8;
  const std::pair<std::uint32_t, lp::MessageKind> ours[] = {
      {0x300, lp::MessageKind::kScanStart},   {0x301, lp::MessageKind::kScanEnd},
      {0x302, lp::MessageKind::kPoints},      {0x303, lp::MessageKind::kPointsFd},
      {0x310, lp::MessageKind::kSummary},     {0x311, lp::MessageKind::kWallResult},
      {0x312, lp::MessageKind::kDoorResult},  {0x313, lp::MessageKind::kPlaneResult},
      {0x314, lp::MessageKind::kPlaneDetail}, {0x315, lp::MessageKind::kPlaneExtent},
      {0x31F, lp::MessageKind::kHeartbeat}};
  for (const auto& [id, kind] : ours) {
    f.id = id;
    EXPECT_EQ(lp::classify(kFdCfg, f), kind) << std::hex << id;
  }
  for (std::uint32_t id : {0x2FFu, 0x304u, 0x30Fu, 0x316u, 0x31Eu, 0x320u, 0x000u, 0x7FFu}) {
    f.id = id;
    EXPECT_EQ(lp::classify(kFdCfg, f), lp::MessageKind::kUnknown) << std::hex << id;
  }
  f.id = 0x303;
  EXPECT_EQ(lp::classify(kCfg, f), lp::MessageKind::kUnknown) << "PointsFd needs cfg.fd";
  f.id = 0x300;
  f.extended = true;
  EXPECT_EQ(lp::classify(kCfg, f), lp::MessageKind::kUnknown) << "29-bit frame, 11-bit config";
  f.extended = false;
  f.error = true;
  EXPECT_EQ(lp::classify(kCfg, f), lp::MessageKind::kUnknown) << "error frame";
}

TEST(Classify, ExtendedConfigMatchesOnlyExtendedFrames) {
  const lp::ProtocolConfig ext{0x18DA0000, 1, false, true, true};
  CanFrame f = lp::encode_scan_start(ext, lp::ScanStart{});
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x18DA0020u);
  EXPECT_EQ(lp::classify(ext, f), lp::MessageKind::kScanStart);
  f.extended = false;
  EXPECT_EQ(lp::classify(ext, f), lp::MessageKind::kUnknown);
}

TEST(Quantise, RoundsToMillimetresAndRefusesWhatDoesNotFit) {
  auto p = lp::quantise_point(1.2344f, -0.0016f, 32.767f);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->x_mm, 1234);
  EXPECT_EQ(p->y_mm, -2);
  EXPECT_EQ(p->z_mm, 32767);
  EXPECT_TRUE(lp::quantise_point(-32.768f, 0, 0).ok());
  EXPECT_EQ(lp::quantise_point(32.768f, 0, 0).status(), Status::kOutOfRange);
  EXPECT_EQ(lp::quantise_point(0, -32.7695f, 0).status(), Status::kOutOfRange);
  EXPECT_EQ(lp::quantise_point(0, 0, std::nanf("")).status(), Status::kOutOfRange);
  EXPECT_EQ(lp::quantise_point(std::numeric_limits<float>::infinity(), 0, 0).status(),
            Status::kOutOfRange);
  float xyz[3];
  lp::point_to_metres(lp::PointMm{-32768, 1, 32767}, xyz);
  EXPECT_FLOAT_EQ(xyz[0], -32.768f);
  EXPECT_FLOAT_EQ(xyz[1], 0.001f);
  EXPECT_FLOAT_EQ(xyz[2], 32.767f);
}

TEST(ScanStart, GoldenBytesAndRoundTrip) {
  lp::ScanStart s{0xBEEF, 0x123456, true, lp::AxisHint::kZ, 1};
  const CanFrame f = lp::encode_scan_start(kCfg, s);
  EXPECT_EQ(f.id, 0x300u);
  EXPECT_EQ(f.len, 8);
  EXPECT_FALSE(f.fd);
  const std::uint8_t want[8] = {0xEF, 0xBE, 0x56, 0x34, 0x12, 0x01 | (2 << 1), 0x01, 0x00};
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(f.data[i], want[i]) << i;
  auto d = lp::decode_scan_start(f);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->scan_seq, 0xBEEF);
  EXPECT_EQ(d->point_count, 0x123456u);
  EXPECT_TRUE(d->points_fd);
  EXPECT_EQ(d->axis_hint, lp::AxisHint::kZ);
  EXPECT_EQ(d->protocol_version, 1);
  s.point_count = 0xFFFFFFFF;  // beyond 24 bits: saturates
  EXPECT_EQ(lp::decode_scan_start(lp::encode_scan_start(kCfg, s))->point_count, lp::kMaxPointCount);
}

TEST(ScanEnd, RoundTrip) {
  const lp::ScanEnd e{0xA5, 0xFFFFFF, 0xDEADBEEF};
  auto d = lp::decode_scan_end(lp::encode_scan_end(kCfg, e));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->scan_seq_lo, 0xA5);
  EXPECT_EQ(d->point_count, 0xFFFFFFu);
  EXPECT_EQ(d->points_crc32, 0xDEADBEEFu);
}

TEST(Points, GoldenBytesAndRoundTrip) {
  const lp::PointFrame p{0x1234, {-1, 32767, -32768}};
  const CanFrame f = lp::encode_points(kCfg, p);
  const std::uint8_t want[8] = {0x34, 0x12, 0xFF, 0xFF, 0xFF, 0x7F, 0x00, 0x80};
  for (std::size_t i = 0; i < 8; ++i) EXPECT_EQ(f.data[i], want[i]) << i;
  auto d = lp::decode_points(f);
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->point_index, 0x1234);
  EXPECT_EQ(d->point, p.point);
  std::uint8_t bytes[6];
  lp::point_bytes(p.point, bytes);
  for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(bytes[i], want[2 + i]) << "CRC bytes are the wire bytes";
}

TEST(PointsFd, EveryCountRoundTripsWithTheSmallestFdLength) {
  const std::uint8_t lens[11] = {0, 12, 16, 24, 32, 48, 48, 48, 64, 64, 64};
  for (std::uint8_t n = 1; n <= lp::kPointsPerFdFrame; ++n) {
    lp::PointsFdFrame m;
    m.start_index = 0xABCDEF;
    m.count = n;
    for (std::uint8_t k = 0; k < n; ++k) {
      m.points[k] = {static_cast<std::int16_t>(k * 1000 - 32768), static_cast<std::int16_t>(-k),
                     static_cast<std::int16_t>(32767 - k)};
    }
    auto f = lp::encode_points_fd(kFdCfg, m);
    ASSERT_TRUE(f.ok());
    EXPECT_TRUE(f->fd);
    EXPECT_TRUE(f->brs);
    EXPECT_EQ(f->len, lens[n]) << int{n};
    EXPECT_EQ(f->id, 0x303u);
    auto d = lp::decode_points_fd(*f);
    ASSERT_TRUE(d.ok()) << int{n};
    EXPECT_EQ(d->start_index, 0xABCDEFu);
    EXPECT_EQ(d->count, n);
    for (std::uint8_t k = 0; k < n; ++k) EXPECT_EQ(d->points[k], m.points[k]);
  }
}

TEST(PointsFd, EncoderRefusesBadCounts) {
  lp::PointsFdFrame m;
  m.count = 0;
  EXPECT_EQ(lp::encode_points_fd(kFdCfg, m).status(), Status::kInvalidArgument);
  m.count = 11;
  EXPECT_EQ(lp::encode_points_fd(kFdCfg, m).status(), Status::kInvalidArgument);
  m.count = 1;
  m.start_index = 0x1000000;
  EXPECT_EQ(lp::encode_points_fd(kFdCfg, m).status(), Status::kInvalidArgument);
}

TEST(PointsFd, DecoderRefusesMalformedFrames) {
  lp::PointsFdFrame m;
  m.count = 2;
  const CanFrame good = *lp::encode_points_fd(kFdCfg, m);
  ASSERT_EQ(good.len, 16);
  EXPECT_TRUE(lp::decode_points_fd(good).ok());
  EXPECT_EQ(lp::decode_points_fd(with_len(good, 64)).status(), Status::kDataLoss)
      << "2 points must come in 16 bytes";
  EXPECT_EQ(lp::decode_points_fd(with_len(good, 12)).status(), Status::kDataLoss);
  EXPECT_EQ(lp::decode_points_fd(with_len(good, 3)).status(), Status::kDataLoss);
  CanFrame f = good;
  f.fd = false;
  EXPECT_EQ(lp::decode_points_fd(f).status(), Status::kDataLoss) << "classic frame";
  f = good;
  f.data[3] = 0;
  EXPECT_EQ(lp::decode_points_fd(f).status(), Status::kDataLoss) << "zero points";
  f.data[3] = 11;
  EXPECT_EQ(lp::decode_points_fd(f).status(), Status::kDataLoss) << "eleven points";
  f = good;
  f.remote = true;
  EXPECT_EQ(lp::decode_points_fd(f).status(), Status::kDataLoss);
}

TEST(ClassicDecoders, RefuseWrongLengthRemoteAndErrorFrames) {
  const CanFrame frames[] = {
      lp::encode_scan_start(kCfg, {}),      lp::encode_scan_end(kCfg, {}),
      lp::encode_points(kCfg, {}),          lp::encode_summary(kCfg, {}),
      lp::encode_wall_result(kCfg, {}),     lp::encode_door_result(kCfg, {}, lp::DoorPage::kSize),
      lp::encode_plane_result(kCfg, {}),    lp::encode_plane_detail(kCfg, {}),
      lp::encode_plane_extent(kCfg, {}),    *lp::encode_heartbeat(kCfg, {})};
  auto all_ok = [](const CanFrame& f) {
    return std::array<bool, 10>{
        lp::decode_scan_start(f).ok(),   lp::decode_scan_end(f).ok(),
        lp::decode_points(f).ok(),       lp::decode_summary(f).ok(),
        lp::decode_wall_result(f).ok(),  lp::decode_door_result(f).ok(),
        lp::decode_plane_result(f).ok(), lp::decode_plane_detail(f).ok(),
        lp::decode_plane_extent(f).ok(), lp::decode_heartbeat(f).ok()};
  };
  for (const CanFrame& good : frames) {
    EXPECT_EQ(good.len, 8);
    for (bool ok : all_ok(good)) EXPECT_TRUE(ok);
    for (std::uint8_t len : {std::uint8_t{0}, std::uint8_t{1}, std::uint8_t{7}, std::uint8_t{12},
                             std::uint8_t{64}}) {
      for (bool ok : all_ok(with_len(good, len))) EXPECT_FALSE(ok) << int{len};
    }
    CanFrame r = good;
    r.remote = true;
    for (bool ok : all_ok(r)) EXPECT_FALSE(ok);
    CanFrame e = good;
    e.error = true;
    for (bool ok : all_ok(e)) EXPECT_FALSE(ok);
  }
}

TEST(Summary, RoundTripAndSaturation) {
  lp::Summary s;
  s.scan_seq = 65535;
  s.scan_status = Status::kDataLoss;
  s.flags = {true, false, true, false, true, false, true};
  s.plane_count = 4095;
  s.drop_reason = lp::DropReason::kUnsupported;
  s.processing_time_us = 123456;
  auto d = lp::decode_summary(lp::encode_summary(kCfg, s));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->scan_seq, 65535);
  EXPECT_EQ(d->scan_status, Status::kDataLoss);
  EXPECT_TRUE(d->flags.wall_found);
  EXPECT_FALSE(d->flags.door_found);
  EXPECT_TRUE(d->flags.scan_dropped);
  EXPECT_FALSE(d->flags.planes_truncated);
  EXPECT_TRUE(d->flags.points_rejected);
  EXPECT_FALSE(d->flags.bus_errors_seen);
  EXPECT_TRUE(d->flags.rx_overflow_seen);
  EXPECT_EQ(d->plane_count, 4095);
  EXPECT_EQ(d->drop_reason, lp::DropReason::kUnsupported);
  EXPECT_EQ(d->processing_time_us, 123500u) << "0.1 ms resolution, rounded";
  s.plane_count = 5000;
  s.processing_time_us = 100'000'000;
  d = lp::decode_summary(lp::encode_summary(kCfg, s));
  EXPECT_EQ(d->plane_count, 4095);
  EXPECT_EQ(d->processing_time_us, 6553500u);
}

TEST(Summary, RefusesUnknownEnumValues) {
  CanFrame f = lp::encode_summary(kCfg, {});
  f.data[2] = 200;  // scan_status
  EXPECT_EQ(lp::decode_summary(f).status(), Status::kDataLoss);
  f = lp::encode_summary(kCfg, {});
  f.data[5] = 0xF0;  // drop_reason 15
  EXPECT_EQ(lp::decode_summary(f).status(), Status::kDataLoss);
}

TEST(WallResult, RoundTripWithinResolutionAndSaturates) {
  levelscan::WallReport w;
  w.found = true;
  w.area_m2 = 12.3456f;
  w.level_m = -3.2104f;
  w.width_m = 4.567f;
  w.height_m = 2.704f;
  auto d = lp::decode_wall_result(lp::encode_wall_result(kCfg, w));
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(d->found);
  EXPECT_NEAR(d->area_m2, 12.346f, 1e-5f);
  EXPECT_NEAR(d->level_m, -3.210f, 1e-5f);
  EXPECT_NEAR(d->width_m, 4.57f, 1e-5f);
  EXPECT_NEAR(d->height_m, 2.70f, 1e-5f);
  EXPECT_EQ(d->plane, levelscan::kNoPlane);
  w.area_m2 = 5000;
  w.level_m = -100;
  w.width_m = -1;
  w.height_m = std::nanf("");
  d = lp::decode_wall_result(lp::encode_wall_result(kCfg, w));
  EXPECT_NEAR(d->area_m2, 1048.575f, 1e-3f);
  EXPECT_NEAR(d->level_m, -32.768f, 1e-5f);
  EXPECT_EQ(d->width_m, 0.0f);
  EXPECT_EQ(d->height_m, 0.0f) << "NaN encodes as 0";
}

TEST(DoorResult, BothPagesRoundTrip) {
  levelscan::DoorReport door;
  door.kind = levelscan::DoorKind::kLeaf;
  door.plane = 17;
  door.area_m2 = 1.893f;
  door.width_m = 0.91f;
  door.height_m = 2.08f;
  door.level_m = 4.125f;
  door.center_m = Eigen::Vector2f(-0.75f, 1.04f);
  const CanFrame size = lp::encode_door_result(kCfg, door, lp::DoorPage::kSize);
  const CanFrame pos = lp::encode_door_result(kCfg, door, lp::DoorPage::kPosition);
  EXPECT_EQ(size.id, pos.id);
  auto s = lp::decode_door_result(size);
  auto p = lp::decode_door_result(pos);
  ASSERT_TRUE(s.ok());
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(s->page, lp::DoorPage::kSize);
  EXPECT_EQ(s->door.kind, levelscan::DoorKind::kLeaf);
  EXPECT_NEAR(s->door.area_m2, 1.893f, 1e-5f);
  EXPECT_NEAR(s->door.width_m, 0.91f, 1e-5f);
  EXPECT_NEAR(s->door.height_m, 2.08f, 1e-5f);
  EXPECT_NEAR(s->door.level_m, 4.125f, 1e-5f);
  EXPECT_EQ(p->page, lp::DoorPage::kPosition);
  EXPECT_EQ(p->door.kind, levelscan::DoorKind::kLeaf);
  EXPECT_NEAR(p->door.center_m.x(), -0.75f, 1e-5f);
  EXPECT_NEAR(p->door.center_m.y(), 1.04f, 1e-5f);
  EXPECT_EQ(p->door.plane, 17);
  door.kind = levelscan::DoorKind::kOpening;
  door.plane = levelscan::kNoPlane;
  p = lp::decode_door_result(lp::encode_door_result(kCfg, door, lp::DoorPage::kPosition));
  EXPECT_EQ(p->door.kind, levelscan::DoorKind::kOpening);
  EXPECT_EQ(p->door.plane, levelscan::kNoPlane);
}

TEST(DoorResult, RefusesUnknownPageAndKind) {
  CanFrame f = lp::encode_door_result(kCfg, {}, lp::DoorPage::kSize);
  f.data[0] = 0x02;  // page 2
  EXPECT_EQ(lp::decode_door_result(f).status(), Status::kDataLoss);
  f.data[0] = 0x30;  // page 0, kind 3
  EXPECT_EQ(lp::decode_door_result(f).status(), Status::kDataLoss);
}

TEST(PlaneMessages, RoundTripFromCoreStats) {
  levelscan::PlaneStats ps;
  ps.id = 4095;
  ps.axis = levelscan::Axis::kY;
  ps.area_m2 = 3.1416f;
  ps.level_m = -2.5f;
  ps.std_m = Eigen::Vector3f(0.5f, 0.00123f, 0.7f);
  ps.mean_m = Eigen::Vector3f(1.0f, -2.4987f, 3.0f);
  ps.points = 123456;
  ps.bbox_min_m = Eigen::Vector3f(-1.234f, -2.5f, 0.05f);
  ps.bbox_max_m = Eigen::Vector3f(1.5f, -2.49f, 2.75f);
  auto r = lp::decode_plane_result(lp::encode_plane_result(kCfg, lp::plane_row(ps)));
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->index, 4095);
  EXPECT_EQ(r->axis, levelscan::Axis::kY);
  EXPECT_NEAR(r->area_m2, 3.142f, 1e-5f);
  EXPECT_NEAR(r->level_m, -2.5f, 1e-5f);
  EXPECT_NEAR(r->std_m, 0.0012f, 1e-6f) << "std along the scan axis (Y), 0.1 mm";
  auto d = lp::decode_plane_detail(lp::encode_plane_detail(kCfg, lp::plane_detail(ps)));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->index, 4095);
  EXPECT_EQ(d->points, 123456u);
  EXPECT_NEAR(d->mean_m, -2.499f, 1e-5f);
  auto e = lp::decode_plane_extent(lp::encode_plane_extent(kCfg, lp::plane_extent(ps)));
  ASSERT_TRUE(e.ok());
  EXPECT_NEAR(e->u_min_m, -1.23f, 1e-5f) << "Y scan: u is X";
  EXPECT_NEAR(e->v_min_m, 0.05f, 1e-5f) << "Y scan: v is Z";
  EXPECT_NEAR(e->u_max_m, 1.5f, 1e-5f);
  EXPECT_NEAR(e->v_max_m, 2.75f, 1e-5f);
  CanFrame bad = lp::encode_plane_result(kCfg, lp::plane_row(ps));
  bad.data[1] = static_cast<std::uint8_t>(bad.data[1] | 0x30);  // axis 3
  EXPECT_EQ(lp::decode_plane_result(bad).status(), Status::kDataLoss);
}

TEST(PlaneMessages, ExtentAxesFollowTheScanAxis) {
  levelscan::PlaneStats ps;
  ps.bbox_min_m = Eigen::Vector3f(1, 2, 3);
  ps.bbox_max_m = Eigen::Vector3f(4, 5, 6);
  ps.axis = levelscan::Axis::kX;
  EXPECT_EQ(lp::plane_extent(ps).u_min_m, 2);
  EXPECT_EQ(lp::plane_extent(ps).v_max_m, 6);
  ps.axis = levelscan::Axis::kZ;
  EXPECT_EQ(lp::plane_extent(ps).u_min_m, 1);
  EXPECT_EQ(lp::plane_extent(ps).v_max_m, 5);
}

using Field = std::uint32_t lp::HeartbeatCounters::*;
// Every heartbeat counter in wire order: page p carries fields 3p, 3p+1, 3p+2.
const Field kHeartbeatFields[18] = {
    &lp::HeartbeatCounters::frames_malformed,    &lp::HeartbeatCounters::frames_unknown,
    &lp::HeartbeatCounters::frames_stray,        &lp::HeartbeatCounters::scans_completed,
    &lp::HeartbeatCounters::scans_dropped,       &lp::HeartbeatCounters::crc_mismatch,
    &lp::HeartbeatCounters::drop_index_gap,      &lp::HeartbeatCounters::drop_index_repeat,
    &lp::HeartbeatCounters::drop_restart,        &lp::HeartbeatCounters::drop_count_mismatch,
    &lp::HeartbeatCounters::drop_over_capacity,  &lp::HeartbeatCounters::drop_timeout,
    &lp::HeartbeatCounters::bus_errors,          &lp::HeartbeatCounters::rx_overflow,
    &lp::HeartbeatCounters::tx_dropped,          &lp::HeartbeatCounters::drop_malformed,
    &lp::HeartbeatCounters::drop_seq_mismatch,   &lp::HeartbeatCounters::drop_unsupported};

TEST(Heartbeat, EveryPageRoundTripsItsCountersAndSaturates) {
  for (std::uint8_t page = 0; page < lp::kHeartbeatPages; ++page) {
    lp::Heartbeat h;
    h.page = page;
    h.state = lp::NodeState::kReceiving;
    h.alive_counter = static_cast<std::uint8_t>(250 + page);
    for (std::uint32_t i = 0; i < 18; ++i) h.counters.*kHeartbeatFields[i] = 1000u * i + 7u;
    h.counters.*kHeartbeatFields[3 * page] = 70000;  // saturates at 65535
    auto f = lp::encode_heartbeat(kCfg, h);
    ASSERT_TRUE(f.ok());
    auto d = lp::decode_heartbeat(*f);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->page, page);
    EXPECT_EQ(d->state, lp::NodeState::kReceiving);
    EXPECT_EQ(d->alive_counter, h.alive_counter);
    for (std::uint32_t i = 0; i < 18; ++i) {
      const std::uint32_t want = i / 3 != page ? 0u : i == 3u * page ? 65535u : 1000u * i + 7u;
      EXPECT_EQ(d->counters.*kHeartbeatFields[i], want) << "page " << int{page} << " field " << i;
    }
  }
}

TEST(Heartbeat, RefusesBadPageAndState) {
  lp::Heartbeat h;
  h.page = 6;
  EXPECT_EQ(lp::encode_heartbeat(kCfg, h).status(), Status::kInvalidArgument);
  h.page = 0;
  h.state = static_cast<lp::NodeState>(9);
  EXPECT_EQ(lp::encode_heartbeat(kCfg, h).status(), Status::kInvalidArgument);
  CanFrame f = *lp::encode_heartbeat(kCfg, lp::Heartbeat{});
  f.data[0] = 0x06;
  EXPECT_EQ(lp::decode_heartbeat(f).status(), Status::kDataLoss);
  f.data[0] = 0x90;
  EXPECT_EQ(lp::decode_heartbeat(f).status(), Status::kDataLoss);
}
