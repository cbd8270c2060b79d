#include "result_printer.hpp"

#include "levelscan/protocol/codec.hpp"

namespace levelscan::firmware {

void ResultPrinter::on_sent(const bus::CanFrame& frame) {
  using protocol::MessageKind;
  switch (protocol::classify(cfg_, frame)) {
    case MessageKind::kSummary: {
      const Result<protocol::Summary> s = protocol::decode_summary(frame);
      if (!s.ok()) break;
      have_summary_ = false;
      if (s->flags.scan_dropped) {
        ++scans_printed_;
        if (out_ != nullptr) {
          std::fprintf(out_, "scan %u: dropped (%s)\n", static_cast<unsigned>(s->scan_seq),
                       protocol::to_string(s->drop_reason));
        }
        return;
      }
      if (s->scan_status != Status::kOk && s->scan_status != Status::kResourceExhausted) {
        ++scans_printed_;
        if (out_ != nullptr) {
          std::fprintf(out_, "scan %u: analysis failed (%s)\n",
                       static_cast<unsigned>(s->scan_seq), to_string(s->scan_status));
        }
        return;
      }
      summary_ = *s;
      have_summary_ = true;
      wall_ = WallReport{};
      door_ = DoorReport{};
      return;
    }
    case MessageKind::kWallResult: {
      const Result<WallReport> w = protocol::decode_wall_result(frame);
      if (!w.ok()) break;
      wall_ = *w;
      return;
    }
    case MessageKind::kDoorResult: {
      const Result<protocol::DoorFrame> d = protocol::decode_door_result(frame);
      if (!d.ok()) break;
      if (d->page == protocol::DoorPage::kSize) {
        door_ = d->door;
        return;
      }
      if (!have_summary_) return;
      have_summary_ = false;
      ++scans_printed_;
      if (out_ == nullptr) return;
      std::fprintf(out_, "scan %u: ", static_cast<unsigned>(summary_.scan_seq));
      if (wall_.found) {
        std::fprintf(out_, "wall %.3f m2 at %.3f m (%.2f x %.2f m)",
                     static_cast<double>(wall_.area_m2), static_cast<double>(wall_.level_m),
                     static_cast<double>(wall_.width_m), static_cast<double>(wall_.height_m));
      } else {
        std::fprintf(out_, "no wall");
      }
      if (door_.kind != DoorKind::kNone) {
        std::fprintf(out_, ", door %s %.3f m2 (%.2f x %.2f m) at %.3f m", to_string(door_.kind),
                     static_cast<double>(door_.area_m2), static_cast<double>(door_.width_m),
                     static_cast<double>(door_.height_m), static_cast<double>(door_.level_m));
      } else {
        std::fprintf(out_, ", no door");
      }
      std::fprintf(out_, ", %u planes%s, %.1f ms\n", static_cast<unsigned>(summary_.plane_count),
                   summary_.flags.planes_truncated ? " (truncated)" : "",
                   static_cast<double>(summary_.processing_time_us) / 1000.0);
      return;
    }
    case MessageKind::kPlaneResult:
      if (!protocol::decode_plane_result(frame).ok()) break;
      return;
    case MessageKind::kPlaneDetail:
      if (!protocol::decode_plane_detail(frame).ok()) break;
      return;
    case MessageKind::kPlaneExtent:
      if (!protocol::decode_plane_extent(frame).ok()) break;
      return;
    case MessageKind::kHeartbeat:
      if (!protocol::decode_heartbeat(frame).ok()) break;
      return;
    default:
      break;
  }
  ++decode_failures_;
}

}  // namespace levelscan::firmware
