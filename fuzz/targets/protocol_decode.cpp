// Bytes -> CAN frames -> classify() under several configs and every decode_*(). A frame a decoder
// accepts must survive encode(decode(f)): decoding that frame succeeds and encoding it again gives
// the same bytes (the codec's quantisation is idempotent; no decoded value is out of its range).
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdint>
#include <cstring>

#include "../fuzz_check.hpp"
#include "frame_source.hpp"
#include "levelscan/protocol/codec.hpp"

namespace {

using levelscan::bus::CanFrame;
using namespace levelscan::protocol;

bool same_frame(const CanFrame& a, const CanFrame& b) {
  return a.id == b.id && a.len == b.len && a.extended == b.extended && a.fd == b.fd &&
         a.remote == b.remote && a.error == b.error &&
         std::memcmp(a.data.data(), b.data.data(), a.len) == 0;
}

/// decode, encode, decode, encode: both encodings equal.
template <typename Decode, typename Encode>
void round_trip(const CanFrame& f, Decode decode, Encode encode, const char* what) {
  const auto first = decode(f);
  if (!first.ok()) {
    FUZZ_CHECK(first.status() == levelscan::Status::kDataLoss, what);
    return;
  }
  const CanFrame f1 = encode(*first);
  const auto second = decode(f1);
  FUZZ_CHECK(second.ok(), what);
  const CanFrame f2 = encode(*second);
  FUZZ_CHECK(same_frame(f1, f2), what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  ProtocolConfig cfg;
  cfg.fd = in.ConsumeBool();
  cfg.extended_ids = in.ConsumeBool();
  cfg.node_id = in.ConsumeIntegralInRange<std::uint8_t>(0, 3);
  while (in.remaining_bytes() > 0) {
    const CanFrame f = levelscan::fuzz::take_frame(in);
    const MessageKind kind = classify(cfg, f);
    if (kind != MessageKind::kUnknown) {
      FUZZ_CHECK(!f.error && f.extended == cfg.extended_ids, "only our data frames classify");
      FUZZ_CHECK(f.id == message_id(cfg, kind), "classified id is the kind's id");
    }
    round_trip(f, decode_scan_start, [&](const ScanStart& m) { return encode_scan_start(cfg, m); },
               "ScanStart");
    round_trip(f, decode_scan_end, [&](const ScanEnd& m) { return encode_scan_end(cfg, m); },
               "ScanEnd");
    round_trip(f, decode_points, [&](const PointFrame& m) { return encode_points(cfg, m); },
               "Points");
    round_trip(
        f, decode_points_fd,
        [&](const PointsFdFrame& m) {
          const levelscan::Result<CanFrame> r = encode_points_fd(cfg, m);
          FUZZ_CHECK(r.ok(), "a decoded PointsFd encodes");
          return *r;
        },
        "PointsFd");
    round_trip(f, decode_summary, [&](const Summary& m) { return encode_summary(cfg, m); },
               "Summary");
    round_trip(f, decode_wall_result,
               [&](const levelscan::WallReport& m) { return encode_wall_result(cfg, m); },
               "WallResult");
    round_trip(f, decode_door_result,
               [&](const DoorFrame& m) { return encode_door_result(cfg, m.door, m.page); },
               "DoorResult");
    round_trip(f, decode_plane_result,
               [&](const PlaneRow& m) { return encode_plane_result(cfg, m); }, "PlaneResult");
    round_trip(f, decode_plane_detail,
               [&](const PlaneDetail& m) { return encode_plane_detail(cfg, m); }, "PlaneDetail");
    round_trip(f, decode_plane_extent,
               [&](const PlaneExtent& m) { return encode_plane_extent(cfg, m); }, "PlaneExtent");
    round_trip(
        f, decode_heartbeat,
        [&](const Heartbeat& m) {
          const levelscan::Result<CanFrame> r = encode_heartbeat(cfg, m);
          FUZZ_CHECK(r.ok(), "a decoded Heartbeat encodes");
          return *r;
        },
        "Heartbeat");
  }
  return 0;
}
